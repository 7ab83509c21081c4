//! The default build (no OpenSubdiv): everything says so instead of failing obscurely.

use super::*;
use curvenet_testkit as testkit;

fn cube() -> SubdivMesh {
    SubdivMesh {
        mesh: testkit::cube(1),
        ..SubdivMesh::default()
    }
}

#[test]
fn limit_and_refinement_say_the_build_lacks_opensubdiv() {
    assert_eq!(OPENSUBDIV, cfg!(feature = "opensubdiv"));
    let err = LimitSurface::new(&cube(), &LimitOptions::default()).unwrap_err();
    assert_eq!(err, SubdivError::NotBuilt);
    assert!(err.to_string().contains("opensubdiv"), "{err}");
    assert_eq!(
        refine_uniform(&cube(), 2).unwrap_err(),
        SubdivError::NotBuilt
    );
    assert_eq!(
        Refinement::new(&cube(), 1).unwrap_err(),
        SubdivError::NotBuilt
    );
}

#[test]
fn drawing_falls_back_to_the_cage_with_a_warning() {
    let (surface, warning) = authoring_surface(&cube()).unwrap();
    let warning = warning.unwrap();
    assert!(
        warning.contains("no OpenSubdiv") && warning.contains("catmullClark"),
        "{warning}"
    );
    // The cage itself: a corner query lands on the cube's corner.
    let at = surface.closest(Vec3::splat(2.0)).unwrap();
    assert!(at.position.abs_diff_eq(Vec3::ONE, 1e-5));
    assert!(surface.exact().is_none());
    let none = SubdivMesh {
        scheme: Scheme::None,
        ..cube()
    };
    assert!(authoring_surface(&none).unwrap().1.is_none());
}

#[test]
fn refined_face_counts_follow_the_cage() {
    let cube = testkit::cube(1);
    assert_eq!(refined_face_count(&cube, Scheme::CatmullClark, 0), 6);
    assert_eq!(refined_face_count(&cube, Scheme::CatmullClark, 3), 6 * 64);
    let mixed = PolyMesh {
        points: vec![Vec3::ZERO; 5],
        face_counts: vec![3, 5],
        face_indices: vec![0, 1, 2, 0, 1, 2, 3, 4],
    };
    assert_eq!(refined_face_count(&mixed, Scheme::CatmullClark, 2), 8 * 4);
    assert_eq!(
        refined_face_count(&testkit::octahedron(1.0), Scheme::Loop, 2),
        8 * 16
    );
}

/// The OpenSubdiv tests (`tests.rs`, `tests_refine.rs`) are compiled out of this build: name
/// them rather than let them drop out of the count silently. Read from their source, so the
/// list cannot go stale.
#[test]
fn opensubdiv_tests_skipped() {
    use std::io::Write;
    let names: Vec<&str> = [include_str!("tests.rs"), include_str!("tests_refine.rs")]
        .into_iter()
        .flat_map(|src| src.split("#[test]\nfn ").skip(1))
        .filter_map(|rest| rest.split('(').next())
        .collect();
    assert!(!names.is_empty());
    assert!(
        names
            .iter()
            .all(|n| n.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')),
        "{names:?}"
    );
    // Straight to stderr, in one write: the test harness swallows `eprintln!` from passing
    // tests, and pieces would interleave with its own output.
    let line = format!(
        "\nskipped: {} tests need OpenSubdiv (run with --features curvenet-subdiv/opensubdiv): {}\n",
        names.len(),
        names.join(", ")
    );
    let _ = std::io::stderr().write_all(line.as_bytes());
}
