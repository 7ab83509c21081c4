//! Inputs OpenSubdiv would abort on, read out of bounds for, or refuse with only a line on
//! stdout: each is an error here (or, for topology OpenSubdiv handles, a result), never an
//! abort. The guards are in `osd.rs`, `refine.rs` and `limit.rs`, each saying what the C shim
//! would do without it.

use super::*;
use curvenet_testkit as testkit;

fn mesh(points: Vec<Vec3>, face_counts: Vec<u32>, face_indices: Vec<u32>) -> SubdivMesh {
    SubdivMesh {
        mesh: PolyMesh {
            points,
            face_counts,
            face_indices,
        },
        ..SubdivMesh::default()
    }
}

/// `n` points, none three of them collinear in the first few (a bumpy sheet).
fn points(n: usize) -> Vec<Vec3> {
    (0..n)
        .map(|i| {
            let (x, y) = ((i % 5) as f32, (i / 5 % 5) as f32);
            Vec3::new(x, y, (i as f32 * 0.37).sin() + (i / 25) as f32 * 0.3)
        })
        .collect()
}

fn refine_err(m: &SubdivMesh, level: u32) -> SubdivError {
    Refinement::new(m, level).unwrap_err()
}

#[test]
fn a_face_beyond_opensubdivs_valence_limit_is_an_error() {
    let n = MAX_VALENCE + 1;
    let m = mesh(points(n), vec![n as u32], (0..n as u32).collect());
    let want = SubdivError::FaceTooLarge { face: 0, count: n };
    assert_eq!(refine_err(&m, 1), want);
    assert_eq!(refine_uniform(&m, 0).unwrap_err(), want);
    assert_eq!(
        LimitSurface::new(&m, &LimitOptions::default()).unwrap_err(),
        want
    );
}

#[test]
fn a_vertex_beyond_opensubdivs_valence_limit_is_an_error() {
    // A fan of MAX_VALENCE + 1 triangles around vertex 0, closed into a disc.
    let k = MAX_VALENCE as u32 + 1;
    let mut idx = Vec::new();
    for i in 1..=k {
        idx.extend([0, i, if i < k { i + 1 } else { 1 }]);
    }
    let m = mesh(points(k as usize + 1), vec![3; k as usize], idx);
    assert_eq!(
        refine_err(&m, 1),
        SubdivError::ValenceTooHigh {
            vertex: 0,
            valence: k as usize
        }
    );
}

#[test]
fn a_nan_sharpness_is_an_error() {
    let mut m = SubdivMesh {
        mesh: testkit::cube(1),
        ..SubdivMesh::default()
    };
    m.tags.creases = vec![
        CreaseEdge {
            vertices: [m.mesh.face_indices[0], m.mesh.face_indices[1]],
            sharpness: 2.0,
        },
        CreaseEdge {
            vertices: [m.mesh.face_indices[1], m.mesh.face_indices[2]],
            sharpness: f32::NAN,
        },
    ];
    let want = SubdivError::SharpnessNaN {
        what: "crease edge",
        index: 1,
    };
    assert_eq!(refine_err(&m, 1), want);
    assert_eq!(
        LimitSurface::new(&m, &LimitOptions::default()).unwrap_err(),
        want
    );
    m.tags.creases.clear();
    m.tags.corners = vec![Corner {
        vertex: 3,
        sharpness: f32::NAN,
    }];
    assert_eq!(
        refine_err(&m, 2),
        SubdivError::SharpnessNaN {
            what: "corner",
            index: 0
        }
    );
}

/// OpenSubdiv ignores a crease that is not an edge of the cage, printing a warning on stdout
/// (into `curvenet refine --json`'s output); such creases are left out before it sees them,
/// which gives the same surface.
#[test]
fn creases_off_the_cage_edges_are_left_out() {
    let plain = SubdivMesh {
        mesh: testkit::cube(1),
        ..SubdivMesh::default()
    };
    let f = &plain.mesh.face_indices;
    let mut tagged = plain.clone();
    tagged.tags.creases = vec![
        // A face diagonal, a degenerate pair, and one real edge.
        CreaseEdge {
            vertices: [f[0], f[2]],
            sharpness: 3.0,
        },
        CreaseEdge {
            vertices: [f[1], f[1]],
            sharpness: 3.0,
        },
        CreaseEdge {
            vertices: [f[0], f[1]],
            sharpness: 3.0,
        },
    ];
    let mut edge_only = plain.clone();
    edge_only.tags.creases = vec![tagged.tags.creases[2]];
    for level in 1..=2 {
        let (a, _) = refine_uniform(&tagged, level).unwrap();
        let (b, _) = refine_uniform(&edge_only, level).unwrap();
        assert_eq!(a, b);
        let (c, _) = refine_uniform(&plain, level).unwrap();
        assert_ne!(
            a.mesh.points, c.mesh.points,
            "the real edge's crease is kept"
        );
    }
}

/// OpenSubdiv's refiner cannot fail an allocation gracefully (`std::bad_alloc` through the C
/// shim terminates the process) and counts in C `int`s.
#[test]
fn a_refinement_beyond_the_face_budget_is_an_error() {
    let m = SubdivMesh {
        mesh: testkit::cube(41),
        ..SubdivMesh::default()
    };
    let faces = refined_face_count(&m.mesh, m.scheme, 8);
    assert!(faces > MAX_REFINED_FACES);
    assert_eq!(
        refine_err(&m, 8),
        SubdivError::TooManyFaces { level: 8, faces }
    );
    assert_eq!(
        refine_uniform(&m, 8).unwrap_err(),
        SubdivError::TooManyFaces { level: 8, faces }
    );
    // The count itself saturates rather than overflowing.
    assert_eq!(refined_face_count(&m.mesh, m.scheme, 40), usize::MAX);
}

/// A width whose product with the point count wraps round to the buffer's length would pass an
/// unchecked length test and have the shim read floats from an empty buffer.
#[test]
fn a_vertex_data_width_that_overflows_is_an_error() {
    let m = SubdivMesh {
        mesh: testkit::cube(1),
        ..SubdivMesh::default()
    };
    assert_eq!(m.mesh.points.len(), 8);
    let r = Refinement::new(&m, 1).unwrap();
    for varying in [false, true] {
        let err = r.vertex_data(1 << 63, Vec::new(), varying).unwrap_err();
        assert_eq!(
            err,
            SubdivError::DataLength {
                expected: usize::MAX,
                actual: 0
            }
        );
    }
    // Zero channels refine to zero channels.
    assert_eq!(
        r.vertex_data(0, Vec::new(), false).unwrap(),
        Vec::<f32>::new()
    );
}

/// A refined mesh OpenSubdiv returned: every index in range, every point finite, one cage face
/// per refined face.
fn well_formed(m: &SubdivMesh, r: &Refinement) {
    let refined = &r.mesh.mesh;
    let n = refined.points.len();
    let total: usize = refined.face_counts.iter().map(|&c| c as usize).sum();
    assert_eq!(total, refined.face_indices.len());
    assert!(refined.face_indices.iter().all(|&i| (i as usize) < n));
    assert!(refined.points.iter().all(|p| p.is_finite()));
    assert_eq!(r.cage_faces.len(), refined.face_counts.len());
    let cage_faces = m.mesh.face_counts.len() as u32;
    assert!(r.cage_faces.iter().all(|&f| f < cage_faces));
    let wide = r
        .vertex_data(6, vec![0.5; 6 * m.mesh.points.len()], false)
        .unwrap();
    assert_eq!(wide.len(), 6 * n);
}

/// Non-manifold and degenerate topology is OpenSubdiv's to handle (it makes non-manifold
/// features sharp): refinement succeeds, and the limit surface answers or errs, never aborts.
#[test]
fn non_manifold_and_degenerate_topology_refines() {
    use Scheme::*;
    let cases: Vec<(&str, SubdivMesh)> = vec![
        (
            "three quads on one edge",
            mesh(
                points(8),
                vec![4; 3],
                vec![0, 1, 2, 3, 1, 0, 4, 5, 0, 1, 6, 7],
            ),
        ),
        (
            "twenty triangles on one edge",
            mesh(
                points(22),
                vec![3; 20],
                (0..20).flat_map(|i| [0, 1, i + 2]).collect(),
            ),
        ),
        (
            "the same quad twice",
            mesh(points(4), vec![4; 2], vec![0, 1, 2, 3, 0, 1, 2, 3]),
        ),
        (
            "a quad three times, once reversed",
            mesh(
                points(4),
                vec![4; 3],
                vec![0, 1, 2, 3, 0, 1, 2, 3, 3, 2, 1, 0],
            ),
        ),
        (
            "a repeated vertex",
            mesh(points(4), vec![4; 2], vec![0, 1, 1, 2, 0, 2, 3, 0]),
        ),
        ("one vertex thrice", mesh(points(3), vec![3], vec![0, 0, 0])),
        (
            "a vertex twice, apart",
            mesh(points(4), vec![4], vec![0, 1, 0, 2]),
        ),
        (
            "an edge twice in a face",
            mesh(points(4), vec![6], vec![0, 1, 2, 0, 1, 3]),
        ),
        (
            "a bowtie",
            mesh(points(5), vec![3; 2], vec![0, 1, 2, 0, 3, 4]),
        ),
        (
            "opposite windings",
            mesh(points(6), vec![4; 2], vec![0, 1, 2, 3, 1, 2, 4, 5]),
        ),
        (
            "a Möbius band",
            mesh(
                points(8),
                vec![4; 4],
                vec![0, 1, 5, 4, 1, 2, 6, 5, 2, 3, 7, 6, 3, 4, 0, 7],
            ),
        ),
        ("unused points", mesh(points(10), vec![4], vec![0, 1, 2, 3])),
        (
            "coincident points",
            mesh(vec![Vec3::ONE; 4], vec![4; 2], vec![0, 1, 2, 3, 3, 2, 1, 0]),
        ),
    ];
    let mut all = Vec::new();
    for (name, m) in cases {
        for scheme in [CatmullClark, Bilinear] {
            all.push((
                name,
                SubdivMesh {
                    scheme,
                    ..m.clone()
                },
            ));
        }
        let mut open = m.clone();
        open.tags.boundary = Boundary::None;
        all.push((name, open));
    }
    all.push((
        "Loop: three triangles on one edge",
        SubdivMesh {
            scheme: Loop,
            ..mesh(points(5), vec![3; 3], vec![0, 1, 2, 1, 0, 3, 0, 1, 4])
        },
    ));
    all.push((
        "Loop: a degenerate triangle",
        SubdivMesh {
            scheme: Loop,
            ..mesh(points(3), vec![3; 2], vec![0, 1, 1, 0, 1, 2])
        },
    ));
    for (name, m) in &all {
        for level in 0..=3 {
            let r = Refinement::new(m, level).unwrap_or_else(|e| panic!("{name}: {e}"));
            well_formed(m, &r);
        }
        // Degenerate cages may have no surface to project onto; either answer is fine.
        if let Ok(limit) = LimitSurface::new(m, &LimitOptions::default()) {
            for q in [Vec3::ZERO, Vec3::splat(0.5), Vec3::new(3.0, -1.0, 2.0)] {
                if let Ok(at) = limit.closest(q) {
                    assert!(at.position.is_finite(), "{name}");
                    assert!(at.patch_face < limit.num_patches(), "{name}");
                }
            }
            for f in 0..limit.num_patches() {
                let _ = limit.evaluate(f, 0.25, 0.25);
            }
        }
    }
}

/// Evaluation outside a patch's domain, at NaN, or on a patch that does not exist is an error,
/// not a point Bfr extrapolates to or an index past its tables.
#[test]
fn evaluation_outside_the_patches_is_an_error() {
    let quads = SubdivMesh {
        mesh: testkit::cube(1),
        ..SubdivMesh::default()
    };
    let tris = SubdivMesh {
        mesh: testkit::octahedron(1.0),
        scheme: Scheme::Loop,
        ..SubdivMesh::default()
    };
    for m in [&quads, &tris] {
        let limit = LimitSurface::new(m, &LimitOptions::default()).unwrap();
        let np = limit.num_patches();
        assert!(limit.evaluate(0, 0.25, 0.25).is_ok());
        for (face, u, v) in [
            (np, 0.25, 0.25),
            (usize::MAX, 0.25, 0.25),
            (0, -0.1, 0.5),
            (0, 0.5, 1.5),
            (0, f32::NAN, 0.5),
            (0, 0.5, f32::INFINITY),
        ] {
            assert_eq!(
                limit.evaluate(face, u, v).unwrap_err(),
                SubdivError::Evaluation { face },
                "{face} {u} {v}"
            );
        }
        // Past the Loop triangle's hypotenuse.
        if m.scheme == Scheme::Loop {
            assert!(limit.evaluate(0, 0.7, 0.7).is_err());
        }
        assert!(limit.closest(Vec3::NAN).is_err());
        assert!(limit.closest(Vec3::new(f32::INFINITY, 0.0, 0.0)).is_err());
    }
}
