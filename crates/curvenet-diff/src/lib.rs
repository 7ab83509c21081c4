//! `curvenet diff`: what changed between two rig layers or stages, in the rigger's terms.
//!
//! Curvenets are matched by prim path. Within one, splines and knots are compared by *where they
//! are*, not by their indices, so compacting the pool, reordering splines or reversing one is no
//! change; a knot that keeps its index and its splines but not its place is reported as moved.
//! Values are read raw from each stage (composed, with schema fallbacks), not through the
//! evaluator's scene, so a rig layer opened on its own — its mesh and skeleton in layers that
//! are not there — still diffs.

use curvenet_geom::Aabb;
use curvenet_usd::read::RawCurvenet;
use curvenet_usd::{StageReader, UsdError};
use glam::Vec3;
use serde::Serialize;
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// One difference, for people (`detail`) and scripts (`kind`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Change {
    pub curvenet: String,
    /// `added`, `removed`, `setting`, `relationship`, `spline-added`, `spline-removed`,
    /// `spline-repointed`,
    /// `knot-moved`, `handles-moved`, `knot-added`, `knot-removed`, `binding`.
    pub kind: &'static str,
    pub detail: String,
}

/// A curvenet as read for comparison.
struct Net {
    points: Vec<Vec3>,
    splines: Vec<[u32; 4]>,
    /// Settings and relationships by property name, in the reader's (reporting) order.
    settings: Vec<(&'static str, String)>,
    rels: Vec<(&'static str, Vec<String>)>,
    /// Per control point, its joints and weights (zero weights dropped, names sorted).
    bindings: Vec<BTreeMap<String, f32>>,
}

fn read_nets(path: &Path) -> Result<BTreeMap<String, Net>, UsdError> {
    // git hands an added or deleted file's other side over as /dev/null.
    if path == Path::new("/dev/null") {
        return Ok(BTreeMap::new());
    }
    nets_of(&StageReader::open(path)?)
}

fn nets_of(reader: &StageReader) -> Result<BTreeMap<String, Net>, UsdError> {
    Ok(reader
        .raw_curvenets()?
        .into_iter()
        .map(|(prim, raw)| (prim, Net::new(raw)))
        .collect())
}

impl Net {
    fn new(raw: RawCurvenet) -> Net {
        let RawCurvenet {
            points,
            splines,
            settings,
            relationships,
            joints,
            joint_indices: ji,
            joint_weights: jw,
        } = raw;
        let per = if points.is_empty() {
            0
        } else {
            ji.len() / points.len()
        };
        let bindings = (0..points.len())
            .map(|p| {
                let mut m = BTreeMap::new();
                for k in p * per..(p + 1) * per {
                    let (Some(&j), Some(&w)) = (ji.get(k), jw.get(k)) else {
                        continue;
                    };
                    if w != 0.0 {
                        let name = joints
                            .get(j as usize)
                            .cloned()
                            .unwrap_or_else(|| format!("joint {j}"));
                        *m.entry(name).or_insert(0.0) += w;
                    }
                }
                m
            })
            .collect();
        Net {
            points,
            splines,
            settings,
            rels: relationships,
            bindings,
        }
    }
}

/// Positions rounded to a grid of `step`, so equal-enough points compare equal and sort.
type Key = [i64; 3];

fn key(p: Vec3, step: f32) -> Key {
    [
        (p.x / step).round() as i64,
        (p.y / step).round() as i64,
        (p.z / step).round() as i64,
    ]
}

fn fmt(p: Vec3) -> String {
    format!("({:.4}, {:.4}, {:.4})", p.x, p.y, p.z)
}

impl Net {
    fn knots(&self) -> BTreeSet<u32> {
        self.splines.iter().flat_map(|s| [s[0], s[3]]).collect()
    }

    /// A spline by its control point positions, orientation normalised.
    fn spline_key(&self, s: &[u32; 4], step: f32) -> [Key; 4] {
        let k = s.map(|i| key(self.points[i as usize], step));
        let r = [k[3], k[2], k[1], k[0]];
        if r < k {
            r
        } else {
            k
        }
    }
}

/// The changes from `old` to `new` (empty when they are the same rig).
pub fn diff(old: &Path, new: &Path) -> Result<Vec<Change>, UsdError> {
    Ok(changes(&read_nets(old)?, &read_nets(new)?))
}

/// [`diff`] of the layer at `path` as two usda texts (an editor's layer as saved and as
/// edited), each read in place of the file: nothing is read from it or written.
pub fn diff_texts(path: &Path, old: &str, new: &str) -> Result<Vec<Change>, UsdError> {
    let read = |text: &str| {
        nets_of(&StageReader::open_with_overrides(
            path,
            &[(path.to_path_buf(), text.to_string())],
        )?)
    };
    Ok(changes(&read(old)?, &read(new)?))
}

fn changes(a: &BTreeMap<String, Net>, b: &BTreeMap<String, Net>) -> Vec<Change> {
    let mut out = Vec::new();
    let change = |curvenet: &str, kind, detail: String| Change {
        curvenet: curvenet.to_string(),
        kind,
        detail,
    };
    for path in a.keys().filter(|p| !b.contains_key(*p)) {
        out.push(change(path, "removed", "curvenet removed".into()));
    }
    for path in b.keys().filter(|p| !a.contains_key(*p)) {
        out.push(change(
            path,
            "added",
            format!("curvenet added ({} splines)", b[path].splines.len()),
        ));
    }
    for (path, x) in a.iter().filter_map(|(p, x)| b.get(p).map(|y| (p, (x, y)))) {
        let (x, y) = x;
        // Both sides list the same names in the same order (the reader's).
        for ((name, a), (_, b)) in x.settings.iter().zip(&y.settings) {
            if a != b {
                out.push(change(path, "setting", format!("{name}: {a} → {b}")));
            }
        }
        for ((name, a), (_, b)) in x.rels.iter().zip(&y.rels) {
            if a != b {
                out.push(change(
                    path,
                    "relationship",
                    format!("{name}: {a:?} → {b:?}"),
                ));
            }
        }
        out.extend(
            geometry(x, y)
                .into_iter()
                .map(|(kind, detail)| change(path, kind, detail)),
        );
    }
    out
}

fn geometry(x: &Net, y: &Net) -> Vec<(&'static str, String)> {
    let mut out = Vec::new();
    let diag = Aabb::from_points(&x.points)
        .union(Aabb::from_points(&y.points))
        .diagonal();
    let step = (1e-6 * diag).max(f32::MIN_POSITIVE);
    let same_structure = x.points.len() == y.points.len() && {
        let (mut s, mut t) = (x.splines.clone(), y.splines.clone());
        s.sort_unstable();
        t.sort_unstable();
        s == t
    };
    if same_structure {
        // Same topology, same numbering: report what moved, knot by knot.
        let knots = x.knots();
        let mut handles = 0;
        for i in 0..x.points.len() {
            let d = x.points[i].distance(y.points[i]);
            if d <= step {
                continue;
            }
            if knots.contains(&(i as u32)) {
                out.push((
                    "knot-moved",
                    format!("knot {i} moved by {d:.4} to {}", fmt(y.points[i])),
                ));
            } else {
                handles += 1;
            }
        }
        if handles > 0 {
            out.push((
                "handles-moved",
                format!("{handles} tangent handle(s) moved"),
            ));
        }
    } else {
        let count = |n: &Net| {
            let mut m: BTreeMap<[Key; 4], usize> = BTreeMap::new();
            for s in &n.splines {
                *m.entry(n.spline_key(s, step)).or_insert(0) += 1;
            }
            m
        };
        let (cx, cy) = (count(x), count(y));
        let pos = |k: &Key| fmt(Vec3::new(k[0] as f32, k[1] as f32, k[2] as f32) * step);
        let surplus =
            |a: &BTreeMap<[Key; 4], usize>, b: &BTreeMap<[Key; 4], usize>| -> Vec<[Key; 4]> {
                a.iter()
                    .flat_map(|(k, n)| {
                        std::iter::repeat_n(*k, n.saturating_sub(*b.get(k).unwrap_or(&0)))
                    })
                    .collect()
            };
        let (mut removed, mut added) = (surplus(&cx, &cy), surplus(&cy, &cx));
        // A spline that kept one end and changed the other was re-pointed (a merge, a split, a
        // knot replaced), not deleted and drawn anew.
        let mut i = 0;
        while i < removed.len() {
            let r = removed[i];
            // Same ends, other handles: the curve was reshaped in place.
            if let Some(j) = added
                .iter()
                .position(|a| (a[0], a[3]) == (r[0], r[3]) || (a[0], a[3]) == (r[3], r[0]))
            {
                added.remove(j);
                removed.remove(i);
                out.push((
                    "handles-moved",
                    format!(
                        "spline {} → {} reshaped (tangent handles moved)",
                        pos(&r[0]),
                        pos(&r[3])
                    ),
                ));
                continue;
            }
            let found = added.iter().position(|a| {
                [(r[0], a[0]), (r[0], a[3]), (r[3], a[0]), (r[3], a[3])]
                    .iter()
                    .any(|(p, q)| p == q)
            });
            match found {
                Some(j) => {
                    let a = added.remove(j);
                    let (kept, from, to) = if r[0] == a[0] || r[0] == a[3] {
                        (r[0], r[3], if r[0] == a[0] { a[3] } else { a[0] })
                    } else {
                        (r[3], r[0], if r[3] == a[0] { a[3] } else { a[0] })
                    };
                    out.push((
                        "spline-repointed",
                        format!(
                            "spline from {} re-pointed: end {} → {}",
                            pos(&kept),
                            pos(&from),
                            pos(&to)
                        ),
                    ));
                    removed.remove(i);
                }
                None => i += 1,
            }
        }
        for k in &removed {
            out.push((
                "spline-removed",
                format!("spline {} → {} removed", pos(&k[0]), pos(&k[3])),
            ));
        }
        for k in &added {
            out.push((
                "spline-added",
                format!("spline {} → {} added", pos(&k[0]), pos(&k[3])),
            ));
        }
        let knots = |n: &Net| -> BTreeSet<Key> {
            n.knots()
                .iter()
                .map(|&k| key(n.points[k as usize], step))
                .collect()
        };
        let (kx, ky) = (knots(x), knots(y));
        for k in kx.difference(&ky) {
            out.push(("knot-removed", format!("no knot at {} any more", pos(k))));
        }
        for k in ky.difference(&kx) {
            out.push(("knot-added", format!("new knot at {}", pos(k))));
        }
    }
    // Bindings of knots present in both, matched by position.
    fn by_pos(n: &Net, step: f32) -> BTreeMap<Key, &BTreeMap<String, f32>> {
        n.knots()
            .iter()
            .map(|&k| (key(n.points[k as usize], step), &n.bindings[k as usize]))
            .collect()
    }
    let (bx, by) = (by_pos(x, step), by_pos(y, step));
    let idx_by_pos: BTreeMap<Key, u32> = y
        .knots()
        .iter()
        .map(|&k| (key(y.points[k as usize], step), k))
        .collect();
    for (k, wx) in &bx {
        let Some(wy) = by.get(k) else { continue };
        let differs = wx.len() != wy.len()
            || wx
                .iter()
                .any(|(j, w)| wy.get(j).is_none_or(|v| (v - w).abs() > 1e-4));
        if differs {
            let show = |m: &BTreeMap<String, f32>| {
                if m.is_empty() {
                    "unbound".to_string()
                } else {
                    m.iter()
                        .map(|(j, w)| format!("{j}={w:.3}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                }
            };
            let at = idx_by_pos
                .get(k)
                .map_or(String::new(), |i| format!("knot {i} "));
            out.push((
                "binding",
                format!("{at}binding: {} → {}", show(wx), show(wy)),
            ));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    /// Two Bézier splines sharing knot 3 (`points` in pool order, `indices` four per spline),
    /// each knot bound to one joint with `weights[k]` of joint `a` (the rest to `b`).
    fn rig(dir: &Path, name: &str, points: &[[f32; 3]], indices: &[i32], a: &[f32]) -> PathBuf {
        let pts: Vec<String> = points
            .iter()
            .map(|p| format!("({}, {}, {})", p[0], p[1], p[2]))
            .collect();
        let idx: Vec<String> = indices.iter().map(i32::to_string).collect();
        let ji: Vec<String> = (0..points.len()).map(|_| "0, 1".to_string()).collect();
        let jw: Vec<String> = a.iter().map(|w| format!("{w}, {}", 1.0 - w)).collect();
        let path = dir.join(name);
        std::fs::write(
            &path,
            format!(
                r#"#usda 1.0
over "Arm"
{{
    def Curvenet "Net"
    {{
        point3f[] points = [{}]
        int[] curvenet:splineIndices = [{}]
        token[] skel:joints = ["a", "b"]
        int[] primvars:skel:jointIndices = [{}] (
            elementSize = 2
        )
        float[] primvars:skel:jointWeights = [{}] (
            elementSize = 2
        )
    }}
}}
"#,
                pts.join(", "),
                idx.join(", "),
                ji.join(", "),
                jw.join(", ")
            ),
        )
        .unwrap();
        path
    }

    const POOL: [[f32; 3]; 7] = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [2.0, 0.0, 0.0],
        [3.0, 0.0, 0.0],
        [3.0, 1.0, 0.0],
        [3.0, 2.0, 0.0],
        [3.0, 3.0, 0.0],
    ];
    const SPLINES: [i32; 8] = [0, 1, 2, 3, 3, 4, 5, 6];
    const WEIGHTS: [f32; 7] = [1.0; 7];

    fn kinds(changes: &[Change]) -> Vec<&'static str> {
        changes.iter().map(|c| c.kind).collect()
    }

    #[test]
    fn the_same_rig_reordered_and_reversed_is_no_change() {
        let dir = tempfile::tempdir().unwrap();
        let old = rig(dir.path(), "old.usda", &POOL, &SPLINES, &WEIGHTS);
        // The second spline first and drawn the other way, the pool renumbered to match.
        let order = [6, 5, 4, 3, 0, 1, 2];
        let pool: Vec<[f32; 3]> = order.iter().map(|&i| POOL[i]).collect();
        let new = rig(
            dir.path(),
            "new.usda",
            &pool,
            &[0, 1, 2, 3, 4, 5, 6, 3],
            &WEIGHTS,
        );
        assert_eq!(diff(&old, &new).unwrap(), vec![]);
        assert_eq!(diff(&old, &old).unwrap(), vec![]);
    }

    #[test]
    fn a_moved_knot_is_reported_with_its_distance() {
        let dir = tempfile::tempdir().unwrap();
        let old = rig(dir.path(), "old.usda", &POOL, &SPLINES, &WEIGHTS);
        let mut pool = POOL;
        pool[3][1] += 0.5;
        pool[4][2] += 0.25;
        let new = rig(dir.path(), "new.usda", &pool, &SPLINES, &WEIGHTS);
        let changes = diff(&old, &new).unwrap();
        assert_eq!(
            kinds(&changes),
            ["knot-moved", "handles-moved"],
            "{changes:?}"
        );
        assert_eq!(changes[0].curvenet, "/Arm/Net");
        assert_eq!(
            changes[0].detail,
            "knot 3 moved by 0.5000 to (3.0000, 0.5000, 0.0000)"
        );
        assert_eq!(changes[1].detail, "1 tangent handle(s) moved");
    }

    #[test]
    fn a_binding_change_names_the_knot_and_both_weights() {
        let dir = tempfile::tempdir().unwrap();
        let old = rig(dir.path(), "old.usda", &POOL, &SPLINES, &WEIGHTS);
        let mut weights = WEIGHTS;
        weights[6] = 0.25;
        let new = rig(dir.path(), "new.usda", &POOL, &SPLINES, &weights);
        let changes = diff(&old, &new).unwrap();
        assert_eq!(kinds(&changes), ["binding"], "{changes:?}");
        assert_eq!(
            changes[0].detail,
            "knot 6 binding: a=1.000 → a=0.250, b=0.750"
        );
    }

    #[test]
    fn settings_splines_and_whole_curvenets_are_compared() {
        let dir = tempfile::tempdir().unwrap();
        let old = rig(dir.path(), "old.usda", &POOL, &SPLINES, &WEIGHTS);
        let new = rig(dir.path(), "new.usda", &POOL, &SPLINES[..4], &WEIGHTS);
        let changes = diff(&old, &new).unwrap();
        assert_eq!(
            kinds(&changes),
            ["spline-removed", "knot-removed"],
            "{changes:?}"
        );
        let none = Path::new("/dev/null");
        assert_eq!(kinds(&diff(none, &old).unwrap()), ["added"]);
        assert_eq!(kinds(&diff(&old, none).unwrap()), ["removed"]);

        let text = std::fs::read_to_string(&old).unwrap().replace(
            "token[] skel:joints",
            "uniform token curvenet:deformer = \"wire\"\n        token[] skel:joints",
        );
        let wire = dir.path().join("wire.usda");
        std::fs::write(&wire, text).unwrap();
        let changes = diff(&old, &wire).unwrap();
        assert_eq!(kinds(&changes), ["setting"]);
        assert_eq!(
            changes[0].detail,
            r#"curvenet:deformer: "profile" → "wire""#
        );

        // Every setting the schema declares is compared, the profile's reach among them.
        let text = std::fs::read_to_string(&old).unwrap().replace(
            "token[] skel:joints",
            "float curvenet:profile:dropoffDistance = 0.5\n        token[] skel:joints",
        );
        let reach = dir.path().join("reach.usda");
        std::fs::write(&reach, text).unwrap();
        let changes = diff(&old, &reach).unwrap();
        assert_eq!(kinds(&changes), ["setting"]);
        assert_eq!(
            changes[0].detail,
            "curvenet:profile:dropoffDistance: 0.0 → 0.5"
        );
    }
}
