use super::*;
use crate::laplacian::tests::mixed_planar_patch;
use curvenet_testkit::{Rng, Tube};
use glam::DQuat;

/// A grid of nx × ny vertices (spacing h) cut by a straight curve at height y0, strictly between
/// rows `row` and `row + 1`. Samples sit on every `stride`-th vertical edge; crossings of the
/// edges between them interpolate (t = k / stride). Sample s has constraint 2s below the curve
/// and 2s + 1 above. `wrap` rolls the grid into a cylinder of circumference nx·h around z
/// (then the crossings of a stride > 1 are off the chord, so only stride 1 is exact there unless
/// the corners carry their offsets).
struct CutGrid {
    mesh: CutMesh,
    /// Rest position of each constraint.
    constraint_rest: Vec<DVec3>,
    nx: usize,
}

fn cut_grid(nx: usize, ny: usize, row: usize, stride: usize, wrap: bool) -> CutGrid {
    let h = 1.0;
    let y0 = (row as f64 + 0.4) * h;
    let radius = nx as f64 * h / std::f64::consts::TAU;
    let place = |x: f64, y: f64| {
        if wrap {
            let a = x / radius;
            DVec3::new(radius * a.cos(), radius * a.sin(), y)
        } else {
            DVec3::new(x, y, 0.0)
        }
    };
    let cols = if wrap { nx } else { nx - 1 }; // cells per row
    let edges = nx; // vertical edges the curve crosses (the last one wraps onto the first)
    let n_samples = if wrap {
        edges / stride
    } else {
        (edges - 1) / stride + 1
    };
    let mut vertex_rest = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            vertex_rest.push(place(i as f64 * h, j as f64 * h));
        }
    }
    let mut constraint_rest = Vec::new();
    for s in 0..n_samples {
        let p = place((s * stride) as f64 * h, y0);
        constraint_rest.push(p);
        constraint_rest.push(p);
    }
    let mut mesh = CutMesh::new(vertex_rest, 2 * n_samples);
    let vid = |i: usize, j: usize| (j * nx + i % nx) as u32;
    let v = |mesh: &CutMesh, i: usize, j: usize| {
        Corner::vertex(vid(i, j), mesh.vertex_rest[vid(i, j) as usize])
    };
    // The crossing of vertical edge i, on side 0 (below) or 1 (above).
    let crossing = |i: usize, side: u32| {
        let i = if wrap { i % nx } else { i };
        let s = i / stride;
        let k = i % stride;
        let rest = place(i as f64 * h, y0);
        if k == 0 {
            Corner::sample(2 * s as u32 + side, rest)
        } else {
            let next = if wrap { (s + 1) % n_samples } else { s + 1 };
            Corner::crossing(
                2 * s as u32 + side,
                2 * next as u32 + side,
                k as f64 / stride as f64,
                rest,
            )
        }
    };
    for j in 0..ny - 1 {
        for i in 0..cols {
            if j == row {
                let below = [
                    v(&mesh, i, j),
                    v(&mesh, i + 1, j),
                    crossing(i + 1, 0),
                    crossing(i, 0),
                ];
                let above = [
                    crossing(i, 1),
                    crossing(i + 1, 1),
                    v(&mesh, i + 1, j + 1),
                    v(&mesh, i, j + 1),
                ];
                mesh.push_face(below);
                mesh.push_face(above);
            } else {
                let quad = [
                    v(&mesh, i, j),
                    v(&mesh, i + 1, j),
                    v(&mesh, i + 1, j + 1),
                    v(&mesh, i, j + 1),
                ];
                mesh.push_face(quad);
            }
        }
    }
    CutGrid {
        mesh,
        constraint_rest,
        nx,
    }
}

/// The mixed planar patch with every boundary vertex replaced by a constraint (one per boundary
/// vertex, the curvenet winning there), tilted into 3D.
fn dirichlet_patch(m: usize) -> (CutMesh, Vec<DVec3>, Vec<bool>) {
    let patch = mixed_planar_patch(m, 4);
    let rot = DQuat::from_euler(glam::EulerRot::XYZ, 0.3, 0.5, -0.2);
    let points: Vec<DVec3> = patch
        .points
        .iter()
        .map(|p| rot * *p + DVec3::new(1.0, 2.0, 3.0))
        .collect();
    let mut constraint_of = vec![None; points.len()];
    let mut constraint_rest = Vec::new();
    for (v, &b) in patch.boundary.iter().enumerate() {
        if b {
            constraint_of[v] = Some(constraint_rest.len() as u32);
            constraint_rest.push(points[v]);
        }
    }
    let mut mesh = CutMesh::new(points.clone(), constraint_rest.len());
    for f in &patch.faces {
        mesh.push_face(f.iter().map(|&v| match constraint_of[v as usize] {
            Some(c) => Corner::sample(c, points[v as usize]).on_vertex(v),
            None => Corner::vertex(v, points[v as usize]),
        }));
    }
    (mesh, constraint_rest, patch.boundary)
}

fn bbox_diag(points: &[DVec3]) -> f64 {
    let (lo, hi) = points.iter().fold(
        (DVec3::splat(f64::MAX), DVec3::splat(f64::MIN)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    );
    (hi - lo).length()
}

/// Solves one frame and returns the positions.
fn run(solver: &ProfileSolver, f_c: &[DMat3], x_c: &[DVec3]) -> (Vec<DVec3>, FrameWorkspace) {
    let mut ws = solver.workspace().unwrap();
    solver.deform(f_c, x_c, None, &mut ws).unwrap();
    (ws.positions().to_vec(), ws)
}

/// Every non-held vertex must sit at `expected(rest)` to `tol` relative to the mesh size.
fn assert_moved(
    solver: &ProfileSolver,
    mesh: &CutMesh,
    got: &[DVec3],
    expected: impl Fn(DVec3) -> DVec3,
    tol: f64,
    what: &str,
) {
    let scale = bbox_diag(&mesh.vertex_rest);
    let mut worst = 0.0f64;
    for (v, (p, rest)) in got.iter().zip(&mesh.vertex_rest).enumerate() {
        let want = match solver.vertex_role(v).unwrap() {
            VertexRole::Held => *rest,
            _ => expected(*rest),
        };
        worst = worst.max((*p - want).length());
    }
    assert!(
        worst <= tol * scale,
        "{what}: worst error {worst:e} (scale {scale})"
    );
}

fn meshes() -> Vec<(&'static str, CutMesh, Vec<DVec3>)> {
    let mut out = Vec::new();
    let g = cut_grid(9, 7, 3, 2, false);
    out.push(("planar grid, stride 2", g.mesh, g.constraint_rest));
    let g = cut_grid(16, 8, 2, 1, true);
    out.push(("cylinder", g.mesh, g.constraint_rest));
    let (m, c, _) = dirichlet_patch(6);
    out.push(("mixed patch with constrained boundary", m, c));
    out
}

#[test]
fn partition_of_unity_and_disjoint_maps() {
    for (name, mesh, _) in meshes() {
        let v = mesh.vertex_map().unwrap();
        let c = mesh.constraint_map().unwrap();
        let n_h = mesh.corners.len();
        let mut row_sum = vec![0.0; n_h];
        let mut v_rows = vec![false; n_h];
        let mut c_rows = vec![false; n_h];
        for j in 0..v.ncols() {
            for (&r, &x) in v
                .as_ref()
                .row_idx_of_col_raw(j)
                .iter()
                .zip(v.as_ref().val_of_col(j))
            {
                row_sum[r] += x;
                v_rows[r] |= x != 0.0;
            }
        }
        for j in 0..c.ncols() {
            for (&r, &x) in c
                .as_ref()
                .row_idx_of_col_raw(j)
                .iter()
                .zip(c.as_ref().val_of_col(j))
            {
                row_sum[r] += x;
                c_rows[r] |= x != 0.0;
            }
        }
        for (h, sum) in row_sum.iter().enumerate() {
            assert!((sum - 1.0).abs() < 1e-15, "{name}: (V1 + C1)[{h}] = {sum}");
        }
        // VᵀC = 0: no corner is fed by both maps, so the product vanishes identically.
        assert!(v_rows.iter().zip(&c_rows).all(|(a, b)| !(a & b)), "{name}");
        let vtc = v.as_ref().to_dense().transpose() * c.as_ref().to_dense();
        assert_eq!(vtc.norm_max(), 0.0, "{name}: VᵀC ≠ 0");
    }
}

fn identity(n: usize) -> Vec<DMat3> {
    vec![DMat3::IDENTITY; n]
}

#[test]
fn identity_reproduces_the_rest_pose() {
    for (name, mesh, xc) in meshes() {
        let solver = ProfileSolver::new(&mesh, &SolveOptions::default()).unwrap();
        assert!(solver.held_vertices().is_empty(), "{name}");
        let (got, ws) = run(&solver, &identity(xc.len()), &xc);
        assert_moved(&solver, &mesh, &got, |p| p, 1e-9, name);
        for g in ws.vertex_gradients().iter().chain(ws.face_gradients()) {
            assert!(
                (*g - DMat3::IDENTITY).abs_diff_eq(DMat3::ZERO, 1e-9),
                "{name}: {g}"
            );
        }
    }
}

#[test]
fn rigid_motion_moves_every_vertex_rigidly() {
    let mut rng = Rng::lcg(21);
    for (name, mesh, xc) in meshes() {
        let solver = ProfileSolver::new(&mesh, &SolveOptions::default()).unwrap();
        for _ in 0..3 {
            let r = DMat3::from_quat(DQuat::from_scaled_axis(2.0 * rng.dvec3(-1.0, 1.0)));
            let t = 5.0 * rng.dvec3(-1.0, 1.0);
            let x: Vec<DVec3> = xc.iter().map(|p| r * *p + t).collect();
            let (got, ws) = run(&solver, &vec![r; xc.len()], &x);
            assert_moved(&solver, &mesh, &got, |p| r * p + t, 1e-9, name);
            for g in ws.vertex_gradients() {
                assert!(g.abs_diff_eq(r, 1e-9), "{name}");
            }
        }
    }
}

#[test]
fn uniform_scale_and_general_affine_maps_are_exact() {
    let mut rng = Rng::lcg(22);
    for (name, mesh, xc) in meshes() {
        let solver = ProfileSolver::new(&mesh, &SolveOptions::default()).unwrap();
        let mut maps = vec![
            DMat3::from_diagonal(DVec3::splat(2.5)),
            DMat3::from_diagonal(DVec3::splat(0.3)),
        ];
        // A general affine map (shear and non-uniform stretch); exact on any mesh because the
        // targets are X̆F and L kills constants.
        maps.push(DMat3::from_cols(
            DVec3::new(1.2, 0.3, -0.1),
            DVec3::new(-0.4, 0.8, 0.2),
            DVec3::new(0.1, 0.5, 1.7),
        ));
        for m in maps {
            let t = rng.dvec3(-1.0, 1.0);
            let x: Vec<DVec3> = xc.iter().map(|p| m * *p + t).collect();
            let (got, _) = run(&solver, &vec![m; xc.len()], &x);
            assert_moved(&solver, &mesh, &got, |p| m * p + t, 1e-9, name);
        }
    }
}

#[test]
fn harmonic_step_is_linear_precise_on_a_planar_mesh() {
    // Boundary all constrained (Dirichlet), mixed polygons: a deformation gradient field that
    // varies linearly over the plane is reproduced exactly at the interior vertices.
    let (mesh, xc, boundary) = dirichlet_patch(7);
    let solver = ProfileSolver::new(&mesh, &SolveOptions::default()).unwrap();
    let m0 = DMat3::from_cols_array(&[1.0, 0.2, -0.3, 0.4, 0.9, 0.1, -0.2, 0.5, 1.3]);
    let m1 = DMat3::from_cols_array(&[0.3, -0.1, 0.7, 0.2, 0.4, -0.6, 0.5, 0.1, 0.2]);
    let g = DVec3::new(0.7, -1.1, 0.4);
    let field = |p: DVec3| m0 + m1 * g.dot(p);
    let f_c: Vec<DMat3> = xc.iter().map(|p| field(*p)).collect();
    let mut ws = solver.workspace().unwrap();
    solver.harmonic(&f_c, &mut ws).unwrap();
    for (v, fv) in ws.vertex_gradients().iter().enumerate() {
        let want = field(mesh.vertex_rest[v]);
        assert!(
            fv.abs_diff_eq(want, 1e-10),
            "vertex {v} (boundary {}): {fv} vs {want}",
            boundary[v]
        );
    }
    // And linear in the position step too: with f ≡ M the positions are M x̆ + t.
    assert!(solver.num_unknowns() > 20);
}

#[test]
fn the_two_sides_of_a_curve_keep_their_own_gradients() {
    let g = cut_grid(9, 7, 3, 2, false);
    let solver = ProfileSolver::new(&g.mesh, &SolveOptions::default()).unwrap();
    let below = DMat3::IDENTITY;
    let above = DMat3::from_diagonal(DVec3::new(2.0, 2.0, 2.0));
    let f_c: Vec<DMat3> = (0..g.mesh.num_constraints)
        .map(|c| if c % 2 == 0 { below } else { above })
        .collect();
    let mut ws = solver.workspace().unwrap();
    solver.harmonic(&f_c, &mut ws).unwrap();
    for (v, fv) in ws.vertex_gradients().iter().enumerate() {
        let want = if v / g.nx <= 3 { below } else { above };
        assert!(fv.abs_diff_eq(want, 1e-10), "vertex {v}: {fv}");
    }
    for (f, ff) in ws.face_gradients().iter().enumerate() {
        let face = g.mesh.face(f).unwrap();
        let want = if face.iter().map(|c| c.rest.y).sum::<f64>() / (face.len() as f64) < 3.4 {
            below
        } else {
            above
        };
        assert!(ff.abs_diff_eq(want, 1e-10), "face {f}: {ff}");
    }
}

#[test]
fn stiffness_is_symmetric_one_ring_and_balanced_by_the_coupling() {
    let g = cut_grid(9, 7, 3, 2, false);
    let solver = ProfileSolver::new(&g.mesh, &SolveOptions::default()).unwrap();
    let k = solver.stiffness().to_dense();
    let b = solver.coupling().to_dense();
    let n = solver.num_unknowns();
    assert_eq!(n, 9 * 7);
    let scale = k.norm_max();
    let verts = solver.unknown_vertices();
    for i in 0..n {
        let mut row = 0.0;
        for j in 0..n {
            assert_eq!(k[(i, j)], k[(j, i)]);
            let (vi, vj) = (verts[i] as usize, verts[j] as usize);
            let (di, dj) = ((vi % 9).abs_diff(vj % 9), (vi / 9).abs_diff(vj / 9));
            if di > 1 || dj > 1 {
                assert_eq!(k[(i, j)], 0.0, "K[{vi}][{vj}] outside the one-ring");
            }
            row += k[(i, j)];
        }
        // K1 + B1 = VᵀL(V1 + C1) = VᵀL1 = 0: the constraints carry exactly what K misses.
        for c in 0..b.ncols() {
            row += b[(i, c)];
        }
        assert!(row.abs() < 1e-12 * scale, "row {i}: K1 + B1 = {row}");
        assert!(k[(i, i)] > 0.0);
    }
    let stats = solver.build_stats();
    assert_eq!(stats.k_nnz, solver.stiffness().compute_nnz());
    assert!(stats.factor_nnz >= n);
}

#[test]
fn components_without_constraints_are_held_at_rest() {
    let g = cut_grid(9, 7, 3, 2, false);
    let mut mesh = g.mesh.clone();
    // A detached 3 × 3 patch far away and one vertex in no face at all.
    let base = mesh.vertex_rest.len() as u32;
    for j in 0..3 {
        for i in 0..3 {
            mesh.vertex_rest
                .push(DVec3::new(20.0 + i as f64, j as f64, 1.0));
        }
    }
    mesh.vertex_rest.push(DVec3::new(-5.0, -5.0, -5.0));
    for j in 0..2u32 {
        for i in 0..2u32 {
            let ids = [
                base + j * 3 + i,
                base + j * 3 + i + 1,
                base + (j + 1) * 3 + i + 1,
                base + (j + 1) * 3 + i,
            ];
            mesh.push_face(ids.map(|v| Corner::vertex(v, mesh.vertex_rest[v as usize])));
        }
    }
    let solver = ProfileSolver::new(&mesh, &SolveOptions::default()).unwrap();
    let held: Vec<u32> = (base..base + 10).collect();
    assert_eq!(solver.held_vertices(), &held[..]);
    assert_eq!(solver.num_unknowns(), 9 * 7);
    let r = DMat3::from_quat(DQuat::from_rotation_z(0.8));
    let t = DVec3::new(1.0, 2.0, 3.0);
    let x: Vec<DVec3> = g.constraint_rest.iter().map(|p| r * *p + t).collect();
    let (got, ws) = run(&solver, &vec![r; x.len()], &x);
    assert_moved(&solver, &mesh, &got, |p| r * p + t, 1e-9, "with held patch");
    for &v in &held {
        assert_eq!(got[v as usize], mesh.vertex_rest[v as usize]);
        assert_eq!(ws.vertex_gradients()[v as usize], DMat3::IDENTITY);
    }
}

#[test]
fn a_mesh_without_constraints_stays_at_rest() {
    let g = cut_grid(4, 4, 1, 1, false);
    let mut mesh = CutMesh::new(g.mesh.vertex_rest.clone(), 0);
    for j in 0..3u32 {
        for i in 0..3u32 {
            let ids = [
                j * 4 + i,
                j * 4 + i + 1,
                (j + 1) * 4 + i + 1,
                (j + 1) * 4 + i,
            ];
            mesh.push_face(ids.map(|v| Corner::vertex(v, mesh.vertex_rest[v as usize])));
        }
    }
    let solver = ProfileSolver::new(&mesh, &SolveOptions::default()).unwrap();
    assert_eq!(solver.num_unknowns(), 0);
    let (got, _) = run(&solver, &[], &[]);
    assert_eq!(got, mesh.vertex_rest);
}

#[test]
fn a_per_frame_rest_pose_replaces_the_projection_pose() {
    let g = cut_grid(16, 8, 2, 1, true);
    let solver = ProfileSolver::new(&g.mesh, &SolveOptions::default()).unwrap();
    // The rest surface has turned and moved (say, by skinning) and the curvenet with it; the
    // rest frames then match the posed ones, so f_c = I.
    let r = DMat3::from_quat(DQuat::from_rotation_x(1.1) * DQuat::from_rotation_y(-0.4));
    let t = DVec3::new(-3.0, 0.5, 2.0);
    let corners: Vec<DVec3> = g.mesh.corners.iter().map(|c| r * c.rest + t).collect();
    let vertices: Vec<DVec3> = g.mesh.vertex_rest.iter().map(|p| r * *p + t).collect();
    let x: Vec<DVec3> = g.constraint_rest.iter().map(|p| r * *p + t).collect();
    let mut ws = solver.workspace().unwrap();
    let rest = RestGeometry {
        corners: &corners,
        vertices: &vertices,
    };
    solver
        .deform(&identity(x.len()), &x, Some(rest), &mut ws)
        .unwrap();
    assert_moved(
        &solver,
        &g.mesh,
        ws.positions(),
        |p| r * p + t,
        1e-9,
        "rest override",
    );
    // Without the override the rest polygons stay unrotated: the result is not the rigid motion.
    solver
        .deform(&identity(x.len()), &x, None, &mut ws)
        .unwrap();
    let off = ws
        .positions()
        .iter()
        .zip(&vertices)
        .map(|(a, b)| (*a - *b).length())
        .fold(0.0, f64::max);
    assert!(off > 1e-3);
}

#[test]
fn degenerate_faces_fall_back_without_nans() {
    let g = cut_grid(9, 7, 3, 2, false);
    let mut mesh = g.mesh.clone();
    // A collinear "face" along the bottom row and one collapsed onto a point.
    mesh.push_face([0u32, 1, 2].map(|v| Corner::vertex(v, mesh.vertex_rest[v as usize])));
    let p = mesh.vertex_rest[10];
    mesh.push_face([
        Corner::vertex(10, p),
        Corner::vertex(10, p),
        Corner::vertex(10, p),
    ]);
    let solver = ProfileSolver::new(&mesh, &SolveOptions::default()).unwrap();
    assert_eq!(
        solver.degenerate_faces(),
        &[mesh.num_faces() - 2, mesh.num_faces() - 1]
    );
    let r = DMat3::from_quat(DQuat::from_rotation_y(0.3));
    let x: Vec<DVec3> = g.constraint_rest.iter().map(|p| r * *p).collect();
    let (got, _) = run(&solver, &vec![r; x.len()], &x);
    assert!(got.iter().all(|p| p.is_finite()));
    assert_moved(
        &solver,
        &mesh,
        &got,
        |p| r * p,
        1e-9,
        "with degenerate faces",
    );
}

/// The identity plus a random matrix of entries in `[-scale, scale)`.
fn near_identity(rng: &mut Rng, scale: f64) -> DMat3 {
    let cols = [
        rng.dvec3(-1.0, 1.0),
        rng.dvec3(-1.0, 1.0),
        rng.dvec3(-1.0, 1.0),
    ];
    DMat3::IDENTITY + DMat3::from_cols(cols[0], cols[1], cols[2]) * scale
}

#[test]
fn workspaces_are_reusable_across_frames() {
    let g = cut_grid(9, 7, 3, 2, false);
    let solver = ProfileSolver::new(&g.mesh, &SolveOptions::default()).unwrap();
    let mut rng = Rng::lcg(5);
    let frames: Vec<(Vec<DMat3>, Vec<DVec3>)> = (0..3)
        .map(|_| {
            let f: Vec<DMat3> = (0..g.constraint_rest.len())
                .map(|_| near_identity(&mut rng, 0.2))
                .collect();
            let x: Vec<DVec3> = g
                .constraint_rest
                .iter()
                .map(|p| *p + 0.3 * rng.dvec3(-1.0, 1.0))
                .collect();
            (f, x)
        })
        .collect();
    let mut shared = solver.workspace().unwrap();
    for (f, x) in &frames {
        solver.deform(f, x, None, &mut shared).unwrap();
        let (fresh, _) = run(&solver, f, x);
        assert_eq!(shared.positions(), &fresh[..]);
    }
}

#[test]
fn bad_cut_meshes_are_refused() {
    let g = cut_grid(5, 5, 2, 1, false);
    let ok = g.mesh;
    let opts = SolveOptions::default();
    assert!(ProfileSolver::new(&ok, &opts).is_ok());
    let refuse = |m: &CutMesh| ProfileSolver::new(m, &opts).err().unwrap();

    let mut m = ok.clone();
    m.face_starts.push(m.corners.len() + 1);
    assert!(matches!(refuse(&m), SolveError::BadFaceStarts { .. }));
    let mut m = ok.clone();
    m.face_starts[0] = 1;
    assert!(matches!(refuse(&m), SolveError::BadFaceStarts { .. }));
    let mut m = ok.clone();
    m.face_starts.insert(1, 2);
    assert!(matches!(
        refuse(&m),
        SolveError::FaceTooSmall { face: 0, count: 2 }
    ));
    let mut m = ok.clone();
    m.corners[3].source = CornerSource::Vertex(1000);
    assert!(matches!(
        refuse(&m),
        SolveError::VertexOutOfRange { vertex: 1000, .. }
    ));
    let mut m = ok.clone();
    m.corners[3].source = CornerSource::Constraint {
        a: 0,
        b: 99,
        t: 0.5,
    };
    assert!(matches!(
        refuse(&m),
        SolveError::ConstraintOutOfRange { constraint: 99, .. }
    ));
    for t in [-0.1, 1.5, f64::NAN] {
        let mut m = ok.clone();
        m.corners[3].source = CornerSource::Constraint { a: 0, b: 1, t };
        assert!(matches!(refuse(&m), SolveError::BadInterpolation { .. }));
    }
    let mut m = ok.clone();
    m.corners[5].rest.x = f64::INFINITY;
    assert!(matches!(refuse(&m), SolveError::NonFiniteCorner { .. }));
    let mut m = ok.clone();
    m.vertex_rest[2].z = f64::NAN;
    assert!(matches!(
        refuse(&m),
        SolveError::NonFiniteVertex { vertex: 2 }
    ));
    let mut m = ok.clone();
    m.corners[0].on_vertex = Some(4);
    assert!(matches!(refuse(&m), SolveError::OnVertexMismatch { .. }));
    // A constrained corner standing on a vertex that other corners still treat as an unknown.
    let mut m = ok.clone();
    let at = m
        .corners
        .iter()
        .position(|c| matches!(c.source, CornerSource::Constraint { .. }))
        .unwrap();
    m.corners[at].on_vertex = Some(0);
    assert!(matches!(refuse(&m), SolveError::MixedVertex { vertex: 0 }));
    for lambda in [0.0, -1.0, f64::NAN] {
        assert!(matches!(
            ProfileSolver::new(
                &ok,
                &SolveOptions {
                    lambda,
                    ..SolveOptions::default()
                }
            ),
            Err(SolveError::InvalidLambda { .. })
        ));
    }
}

#[test]
fn bad_frames_are_refused() {
    let g = cut_grid(5, 5, 2, 1, false);
    let solver = ProfileSolver::new(&g.mesh, &SolveOptions::default()).unwrap();
    let n_c = g.constraint_rest.len();
    let mut ws = solver.workspace().unwrap();
    // Poisson needs this workspace's harmonic step first.
    assert_eq!(
        solver.poisson(&g.constraint_rest, None, &mut ws),
        Err(SolveError::WorkspaceMismatch)
    );
    assert!(matches!(
        solver.harmonic(&identity(n_c - 1), &mut ws),
        Err(SolveError::InputLength { what: "f_c", .. })
    ));
    let mut f = identity(n_c);
    f[2].x_axis.y = f64::NAN;
    assert_eq!(
        solver.harmonic(&f, &mut ws),
        Err(SolveError::NonFiniteInput {
            what: "f_c",
            index: 2
        })
    );
    solver.harmonic(&identity(n_c), &mut ws).unwrap();
    assert!(matches!(
        solver.poisson(&g.constraint_rest[1..], None, &mut ws),
        Err(SolveError::InputLength { what: "x_c", .. })
    ));
    let short = RestGeometry {
        corners: &[],
        vertices: &g.mesh.vertex_rest,
    };
    assert!(matches!(
        solver.poisson(&g.constraint_rest, Some(short), &mut ws),
        Err(SolveError::InputLength {
            what: "rest corners",
            ..
        })
    ));
    let other =
        ProfileSolver::new(&cut_grid(6, 5, 2, 1, false).mesh, &SolveOptions::default()).unwrap();
    let mut foreign = other.workspace().unwrap();
    assert_eq!(
        solver.harmonic(&identity(n_c), &mut foreign),
        Err(SolveError::WorkspaceMismatch)
    );
}

#[test]
fn two_threads_give_the_same_bits() {
    let mut rng = Rng::lcg(8);
    for (name, mesh, xc) in meshes() {
        let one = ProfileSolver::new(&mesh, &SolveOptions::default()).unwrap();
        let two = ProfileSolver::new(
            &mesh,
            &SolveOptions {
                threads: 2,
                ..SolveOptions::default()
            },
        )
        .unwrap();
        let f: Vec<DMat3> = xc.iter().map(|_| near_identity(&mut rng, 0.3)).collect();
        let x: Vec<DVec3> = xc.iter().map(|p| *p + 0.2 * rng.dvec3(-1.0, 1.0)).collect();
        let (a, wa) = run(&one, &f, &x);
        let (b, wb) = run(&two, &f, &x);
        assert_eq!(a, b, "{name}");
        assert_eq!(wa.vertex_gradients(), wb.vertex_gradients(), "{name}");
        // And the split solver is exact too.
        let r = DMat3::from_quat(DQuat::from_scaled_axis(rng.dvec3(-1.0, 1.0)));
        let moved: Vec<DVec3> = xc.iter().map(|p| r * *p).collect();
        let (c, _) = run(&two, &vec![r; xc.len()], &moved);
        assert_moved(&two, &mesh, &c, |p| r * p, 1e-9, name);
    }
}

#[test]
fn twisting_one_end_of_a_cylinder_twists_smoothly_in_between() {
    // Bottom and top rings on the curvenet (one side each: the mesh's), the rest free.
    let (around, rows) = (24usize, 13usize);
    let tube = Tube::new_f64(around as u32, rows as u32 - 1).span(0.0, 3.0);
    let vertex_rest = tube.points();
    let ring = |v: usize| match v / around {
        0 => Some((v % around) as u32),
        j if j == rows - 1 => Some((around + v % around) as u32),
        _ => None,
    };
    let mut mesh = CutMesh::new(vertex_rest.clone(), 2 * around);
    for quad in tube.quads() {
        mesh.push_face(quad.map(|v| match ring(v as usize) {
            Some(c) => Corner::sample(c, vertex_rest[v as usize]).on_vertex(v),
            None => Corner::vertex(v, vertex_rest[v as usize]),
        }));
    }
    let solver = ProfileSolver::new(&mesh, &SolveOptions::default()).unwrap();
    let theta = std::f64::consts::FRAC_PI_2;
    let r = DMat3::from_rotation_z(theta);
    let f_c: Vec<DMat3> = (0..2 * around)
        .map(|c| if c < around { DMat3::IDENTITY } else { r })
        .collect();
    let x_c: Vec<DVec3> = (0..2 * around)
        .map(|c| {
            if c < around {
                vertex_rest[c]
            } else {
                r * vertex_rest[(rows - 1) * around + c - around]
            }
        })
        .collect();
    let (got, ws) = run(&solver, &f_c, &x_c);
    // The harmonic gradients are linear in height, F(s) = (1 − s) I + s R, a rotation by
    // arg w scaled by |w| for w = (1 − s) + s e^{iθ}; the rings follow exactly that. (|w| falls
    // to cos 45° mid-way here, with only the two ends constrained: the componentwise blending of
    // rotations that costs the method volume under twist, as the paper reports.)
    for j in 0..rows {
        let s = j as f64 / (rows - 1) as f64;
        let (wx, wy) = ((1.0 - s) + s * theta.cos(), s * theta.sin());
        let (turn, scale) = (wy.atan2(wx), (wx * wx + wy * wy).sqrt());
        let f = (1.0 - s) * DMat3::IDENTITY + s * r;
        for i in 0..around {
            let v = j * around + i;
            let want = DMat3::from_rotation_z(turn)
                * (scale * vertex_rest[v] * DVec3::new(1.0, 1.0, 0.0))
                + DVec3::Z * vertex_rest[v].z;
            assert!(
                (got[v] - want).length() < 1e-9,
                "ring {j}: {} vs {want}",
                got[v]
            );
            assert!(ws.vertex_gradients()[v].abs_diff_eq(f, 1e-9), "ring {j}");
        }
    }
}

/// The solve kernel on its own: the SIMD and plain builds, and one thread and two, give the same
/// bits, and the result solves K x = b. The patch is one component, so its tree is split below a
/// top, whose rows both groups update.
#[test]
fn the_simd_and_plain_solves_agree_to_the_bit_and_solve_k() {
    let meshes = [
        ("cylinder", cut_grid(16, 8, 2, 1, true).mesh),
        ("patch", dirichlet_patch(14).0),
    ];
    for (name, mesh) in meshes {
        let solver = ProfileSolver::new(&mesh, &SolveOptions::default()).unwrap();
        let factor = solver.factor.as_ref().unwrap();
        let layout = &factor.layout;
        let (groups, top) = layout.split_sizes();
        assert!(groups.iter().all(|&g| g > 0), "{name}: {groups:?}");
        assert!(top > 0 || name != "patch", "{name}: no top");
        let n = solver.num_unknowns();
        let mut rng = Rng::lcg(17);
        let b: Vec<[f64; 9]> = (0..n)
            .map(|_| std::array::from_fn(|_| rng.range_f64(-1.0, 1.0)))
            .collect();
        let scratch = || vec![[0.0; 9]; layout.scratch_rows()];
        let top = || vec![[0.0; 9]; layout.top_rows()];
        let (mut tmp, mut out) = ([scratch(), scratch()], [top(), top()]);
        let (mut x, mut y, mut z) = (b.clone(), b.clone(), b.clone());
        layout.solve(&factor.values, &mut x, &mut tmp, &mut out, true);
        layout.solve(&factor.values, &mut z, &mut tmp, &mut out, false);
        layout.solve_scalar(&factor.values, &mut y, &mut tmp, &mut out);
        assert_eq!(x, y, "{name}");
        assert_eq!(x, z, "{name}");
        // In the caller's order, K x = b: check against K itself.
        let mut rows = b.clone();
        let mut lane = kernel::Lane::<9>::new(layout);
        assert!(layout.solve_unpermuted(&factor.values, &mut rows, &mut lane, true));
        let k = solver.stiffness().to_dense();
        for i in 0..n {
            for c in 0..9 {
                let kx: f64 = (0..n).map(|j| k[(i, j)] * rows[j][c]).sum();
                assert!(
                    (kx - b[i][c]).abs() < 1e-10,
                    "{name}: row {i}, column {c}: {kx} vs {}",
                    b[i][c]
                );
            }
        }
    }
}

/// The wrapped grid with samples on every third edge: its crossings stand off their chords, and
/// only their offsets make the rest pose, a rigid motion and a moved rest pose exact.
#[test]
fn corner_offsets_make_crossings_off_the_chord_exact() {
    let g = cut_grid(12, 6, 2, 3, true);
    let mut with_offsets = g.mesh.clone();
    let mut off_chord = 0.0f64;
    for c in &mut with_offsets.corners {
        if let CornerSource::Constraint { a, b, t } = c.source {
            let chord = g.constraint_rest[a as usize].lerp(g.constraint_rest[b as usize], t);
            c.offset = c.rest - chord;
            off_chord = off_chord.max(c.offset.length());
        }
    }
    let scale = bbox_diag(&g.mesh.vertex_rest);
    assert!(
        off_chord > 1e-2 * scale,
        "the crossings lie on their chords"
    );
    let n = g.constraint_rest.len();

    // Without offsets the identity is off by about the chords' sagitta.
    let plain = ProfileSolver::new(&g.mesh, &SolveOptions::default()).unwrap();
    let (got, _) = run(&plain, &identity(n), &g.constraint_rest);
    let worst = got
        .iter()
        .zip(&g.mesh.vertex_rest)
        .map(|(a, b)| (*a - *b).length())
        .fold(0.0, f64::max);
    assert!(worst > 1e-4 * scale, "{worst:e}");

    let solver = ProfileSolver::new(&with_offsets, &SolveOptions::default()).unwrap();
    let (got, _) = run(&solver, &identity(n), &g.constraint_rest);
    assert_moved(
        &solver,
        &g.mesh,
        &got,
        |p| p,
        1e-12,
        "identity with offsets",
    );
    let r = DMat3::from_quat(DQuat::from_rotation_x(0.7) * DQuat::from_rotation_z(-1.3));
    let t = DVec3::new(0.5, -2.0, 1.0);
    let x: Vec<DVec3> = g.constraint_rest.iter().map(|p| r * *p + t).collect();
    let (got, _) = run(&solver, &vec![r; n], &x);
    assert_moved(
        &solver,
        &g.mesh,
        &got,
        |p| r * p + t,
        1e-12,
        "rigid with offsets",
    );

    // A moved rest pose: the offsets are measured again there, not carried from the projection.
    let corners: Vec<DVec3> = with_offsets
        .corners
        .iter()
        .map(|c| r * c.rest + t)
        .collect();
    let vertices: Vec<DVec3> = g.mesh.vertex_rest.iter().map(|p| r * *p + t).collect();
    let mut ws = solver.workspace().unwrap();
    let rest = RestGeometry {
        corners: &corners,
        vertices: &vertices,
    };
    solver
        .deform(&identity(n), &x, Some(rest), &mut ws)
        .unwrap();
    assert_moved(
        &solver,
        &g.mesh,
        ws.positions(),
        |p| r * p + t,
        1e-12,
        "moved rest pose with offsets",
    );
}
