//! The default build (no OpenSubdiv): everything says so instead of failing obscurely.

use super::*;

fn cube() -> SubdivMesh {
    SubdivMesh {
        mesh: shapes::cube(1),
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
    let cube = shapes::cube(1);
    assert_eq!(refined_face_count(&cube, Scheme::CatmullClark, 0), 6);
    assert_eq!(refined_face_count(&cube, Scheme::CatmullClark, 3), 6 * 64);
    let mixed = PolyMesh {
        points: vec![Vec3::ZERO; 5],
        face_counts: vec![3, 5],
        face_indices: vec![0, 1, 2, 0, 1, 2, 3, 4],
    };
    assert_eq!(refined_face_count(&mixed, Scheme::CatmullClark, 2), 8 * 4);
    assert_eq!(
        refined_face_count(&shapes::octahedron(1.0), Scheme::Loop, 2),
        8 * 16
    );
}
