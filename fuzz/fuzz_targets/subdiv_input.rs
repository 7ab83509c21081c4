//! Decoding fuzz bytes into a subdivision mesh, shared by `subdiv_refine` and `subdiv_limit`:
//! points, face counts and indices (some out of range, some faces too small), scheme, boundary
//! and triangle rules, creases and corners (some off the cage's edges, some NaN, infinite or
//! negative), all small so each input runs in milliseconds.
use curvenet_geom::PolyMesh;
use curvenet_subdiv::{Boundary, Corner, CreaseEdge, Scheme, SubdivMesh, Tags, TriangleRule};
use glam::Vec3;

/// Reads the bytes front to back; zeros once they run out.
pub struct Bytes<'a>(pub &'a [u8]);

impl Bytes<'_> {
    pub fn u8(&mut self) -> u8 {
        match self.0.split_first() {
            Some((&b, rest)) => {
                self.0 = rest;
                b
            }
            None => 0,
        }
    }

    /// A value below `n` (`n` > 0).
    pub fn below(&mut self, n: usize) -> usize {
        self.u8() as usize % n
    }

    /// A coordinate in [-8, 8) in steps of 1/16, or (when `huge`) near f32's limit.
    pub fn coord(&mut self, huge: bool) -> f32 {
        let c = (self.u8() as i8) as f32 / 16.0;
        if huge {
            c * 2e37
        } else {
            c
        }
    }

    /// A sharpness: mostly 0..10 in quarters, sometimes NaN, infinite or negative.
    pub fn sharpness(&mut self) -> f32 {
        match self.u8() {
            255 => f32::NAN,
            254 => f32::INFINITY,
            253 => -1.0,
            b => (b % 44) as f32 / 4.0,
        }
    }
}

pub struct Input {
    pub mesh: SubdivMesh,
    /// Points were scaled towards f32's limit: refinement may overflow.
    pub huge: bool,
}

pub fn subdiv_mesh(b: &mut Bytes<'_>) -> Input {
    let flags = b.u8();
    let scheme = [
        Scheme::CatmullClark,
        Scheme::Loop,
        Scheme::Bilinear,
        Scheme::None,
    ][b.below(4)];
    let boundary = [Boundary::EdgeAndCorner, Boundary::EdgeOnly, Boundary::None][b.below(3)];
    let triangle_rule = [TriangleRule::CatmullClark, TriangleRule::Smooth][b.below(2)];
    let huge = flags & 1 != 0;
    let np = b.below(24) + 1;
    let points: Vec<Vec3> = (0..np)
        .map(|_| Vec3::new(b.coord(huge), b.coord(huge), b.coord(huge)))
        .collect();
    // One index in 64 names a point past the end; face sizes run 1..=7 (1 and 2 are errors).
    let index = |b: &mut Bytes<'_>| match b.u8() {
        0xff => np as u32,
        v => v as u32 % np as u32,
    };
    let nf = b.below(12) + 1;
    let (mut face_counts, mut face_indices) = (Vec::new(), Vec::new());
    for _ in 0..nf {
        let c = match b.below(16) {
            0 => 1,
            1 => 2,
            k if k < 10 => 4,
            k if k < 14 => 3,
            k => k - 9,
        };
        face_counts.push(c as u32);
        for _ in 0..c {
            face_indices.push(index(b));
        }
    }
    // Sometimes one index too many or too few.
    match flags >> 6 {
        1 => face_indices.push(0),
        2 => {
            face_indices.pop();
        }
        _ => {}
    }
    let creases = (0..b.below(6))
        .map(|_| CreaseEdge {
            vertices: [index(b), index(b)],
            sharpness: b.sharpness(),
        })
        .collect();
    let corners = (0..b.below(4))
        .map(|_| Corner {
            vertex: index(b),
            sharpness: b.sharpness(),
        })
        .collect();
    Input {
        mesh: SubdivMesh {
            mesh: PolyMesh {
                points,
                face_counts,
                face_indices,
            },
            scheme,
            tags: Tags {
                boundary,
                triangle_rule,
                creases,
                corners,
            },
        },
        huge,
    }
}
