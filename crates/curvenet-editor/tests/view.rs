//! The view on its own, without a server.

use curvenet_editor::view::{Pose, View};
use std::path::PathBuf;

fn arm() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples/arm/shot.usda")
}

#[test]
fn prefetch_evaluates_the_frames_playback_asks_for_next_one_at_a_time() {
    let mut view = View::open(&arm(), &[]).unwrap();
    assert!(!view.prefetch(), "nothing asked for, nothing to prefetch");
    view.frame(24.0, Pose::Deformed).unwrap();
    // The arm's range is 1..48: from 24, playback goes 25..48 then wraps to 1..23.
    let mut done = 0;
    while view.prefetch() {
        done += 1;
        assert!(done <= 47, "prefetch does not stop");
    }
    assert_eq!(done, 47);
    // What it cached is what evaluating the frame afresh gives, wrapped frames included.
    let mut fresh = View::open(&arm(), &[]).unwrap();
    for t in [25.0, 48.0, 1.0, 23.0] {
        let prefetched = view.frame(t, Pose::Deformed).unwrap();
        assert_eq!(*prefetched, *fresh.frame(t, Pose::Deformed).unwrap(), "frame {t}");
    }
    // Asking for a frame of the other pose prefetches that pose.
    view.frame(10.0, Pose::Skinning).unwrap();
    assert!(view.prefetch());
}
