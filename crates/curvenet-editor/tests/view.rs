//! The view on its own, without a server.

use curvenet_editor::view::{Pose, View};
use curvenet_eval::BindCache;
use std::path::PathBuf;

fn arm() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples/arm/shot.usda")
}

#[test]
fn prefetch_evaluates_the_frame_playback_asks_for_next() {
    let mut view = View::open(&arm(), &[], &mut BindCache::new()).unwrap();
    assert!(!view.prefetch(), "nothing asked for, nothing to prefetch");
    view.frame(24.0, Pose::Deformed).unwrap();
    assert!(view.prefetch(), "frame 25");
    assert!(!view.prefetch(), "one frame ahead is enough");
    // From the range's end (the arm's is 1..48), playback wraps to its start.
    view.frame(48.0, Pose::Deformed).unwrap();
    assert!(view.prefetch(), "frame 1");
    assert!(!view.prefetch());
    // What it cached is what evaluating the frame afresh gives.
    let mut fresh = View::open(&arm(), &[], &mut BindCache::new()).unwrap();
    for t in [25.0, 1.0] {
        let prefetched = view.frame(t, Pose::Deformed).unwrap();
        assert_eq!(
            *prefetched,
            *fresh.frame(t, Pose::Deformed).unwrap(),
            "frame {t}"
        );
    }
    // Asking for a frame of the other pose prefetches that pose.
    view.frame(10.0, Pose::Skinning).unwrap();
    assert!(view.prefetch());
}
