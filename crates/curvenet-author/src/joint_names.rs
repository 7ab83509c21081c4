//! Joint names as riggers type them.
//!
//! UsdSkel names a joint by its path in the skeleton's hierarchy
//! (`mixamorig_Hips/mixamorig_LeftUpLeg/mixamorig_LeftLeg/mixamorig_LeftFoot`), and a rigger types
//! the joint's own name (`mixamorig_LeftFoot`), or as much of the path as tells two joints apart
//! (`LeftArm/Hand` where both arms have a `Hand`). [`resolve_joint`] takes any of these: the full
//! path, or a *suffix* of it — one or more whole trailing components, so `Foot` names `Leg/Foot`
//! but not `Leg/LeftFoot`. A full path always names its own joint, even when it is also the
//! suffix of another joint's path (`Hand` beside `Arm/Hand`). A suffix that ends more than one
//! joint's path is refused with the candidates ([`AuthorError::AmbiguousJoint`]); a name that
//! ends none is refused with the joints it looks like ([`AuthorError::UnknownJoint`]).
//!
//! Every face takes joint names through here — the CLI's `--joint`, the editor's bind panel and
//! Python's `bind` / `unbind` — so a name resolves to the same joint everywhere, and what is
//! reported back is the full path. [`search_joints`] is the looser match of a search box as the
//! rigger types.

use crate::error::AuthorError;
use crate::influences::PointInfluences;

/// How many near names an unknown joint's message suggests at most.
const MAX_SUGGESTIONS: usize = 5;

/// The index in `joints` (UsdSkel joint paths) of the joint `name` names: the joint whose path
/// is `name`, else the one joint whose path ends with `name` at a `/` boundary. Whitespace
/// around the name and slashes at its ends are ignored; matching is case-sensitive, as joint
/// names are.
pub fn resolve_joint(joints: &[String], name: &str) -> Result<usize, AuthorError> {
    if let Some(i) = joints.iter().position(|j| j == name) {
        return Ok(i);
    }
    let key = name.trim().trim_matches('/');
    if let Some(i) = joints.iter().position(|j| j == key) {
        return Ok(i);
    }
    let ends: Vec<usize> = if key.is_empty() || key.split('/').any(str::is_empty) {
        Vec::new()
    } else {
        (0..joints.len())
            .filter(|&i| ends_with_components(&joints[i], key))
            .collect()
    };
    match ends.as_slice() {
        [i] => Ok(*i),
        [] => Err(AuthorError::UnknownJoint {
            joint: name.to_string(),
            near: near_names(joints, key),
        }),
        many => Err(AuthorError::AmbiguousJoint {
            joint: name.to_string(),
            candidates: many.iter().map(|&i| joints[i].clone()).collect(),
        }),
    }
}

/// The joints a search for `query` finds, best first: the joint whose path it is, those whose
/// path ends with it at a `/` boundary (exactly, then ignoring case), those with a trailing run
/// of components that starts with it (a name being typed), then those whose own name contains
/// it; ties keep the skeleton's order. Case is ignored except for the first two. An empty
/// query finds every joint.
pub fn search_joints(joints: &[String], query: &str) -> Vec<usize> {
    let key = query.trim().trim_matches('/');
    if key.is_empty() {
        return (0..joints.len()).collect();
    }
    let lower = key.to_lowercase();
    let rank = |j: &str| -> Option<u8> {
        if j == key {
            return Some(0);
        }
        if ends_with_components(j, key) {
            return Some(1);
        }
        let jl = j.to_lowercase();
        if ends_with_components(&jl, &lower) {
            return Some(2);
        }
        if suffixes(&jl).any(|s| s.starts_with(&lower)) {
            return Some(3);
        }
        leaf(&jl).contains(&lower).then_some(4)
    };
    let mut found: Vec<(u8, usize)> = joints
        .iter()
        .enumerate()
        .filter_map(|(i, j)| rank(j).map(|r| (r, i)))
        .collect();
    found.sort();
    found.into_iter().map(|(_, i)| i).collect()
}

impl PointInfluences {
    /// The index of the joint `name` names, as [`resolve_joint`] reads it.
    pub fn resolve_joint(&self, name: &str) -> Result<u32, AuthorError> {
        resolve_joint(&self.joints, name).map(|i| i as u32)
    }

    /// The full path of the joint `name` names, as [`resolve_joint`] reads it.
    pub fn joint_path(&self, name: &str) -> Result<&str, AuthorError> {
        resolve_joint(&self.joints, name).map(|i| self.joints[i].as_str())
    }
}

/// Whether `path` is `suffix` or ends with `/` followed by it.
fn ends_with_components(path: &str, suffix: &str) -> bool {
    path == suffix
        || path
            .strip_suffix(suffix)
            .is_some_and(|head| head.ends_with('/'))
}

/// The path's trailing runs of components, longest first: `a/b/c`, `b/c`, `c`.
fn suffixes(path: &str) -> impl Iterator<Item = &str> {
    std::iter::once(path).chain(path.match_indices('/').map(move |(i, _)| &path[i + 1..]))
}

/// The last component of a joint path: the joint's own name.
fn leaf(path: &str) -> &str {
    path.rsplit('/').next().unwrap_or(path)
}

/// The joints (full paths) an unknown `key` looks like, nearest first: a suffix equal to it but
/// for case, then a name that contains its last component or is contained in it (ignoring
/// case), then a name within a few edits of it (one per four characters, two at most: joint
/// names often share a long prefix, `mixamorig_`, which says nothing about likeness).
fn near_names(joints: &[String], key: &str) -> Vec<String> {
    let lower = key.to_lowercase();
    let want = leaf(&lower);
    if want.is_empty() {
        return Vec::new();
    }
    let budget = (want.chars().count() / 4).min(2);
    let mut near: Vec<(usize, usize)> = joints
        .iter()
        .enumerate()
        .filter_map(|(i, j)| {
            let jl = j.to_lowercase();
            let name = leaf(&jl);
            let score = if ends_with_components(&jl, &lower) {
                0
            } else if name.contains(want) || (name.len() >= 3 && want.contains(name)) {
                1
            } else {
                let d = edit_distance(name, want);
                if d > budget {
                    return None;
                }
                1 + d
            };
            Some((score, i))
        })
        .collect();
    near.sort();
    near.into_iter()
        .take(MAX_SUGGESTIONS)
        .map(|(_, i)| joints[i].clone())
        .collect()
}

/// Levenshtein distance over characters.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diagonal = row[0];
        row[0] = i + 1;
        for (k, &cb) in b.iter().enumerate() {
            let next = (diagonal + usize::from(ca != cb))
                .min(row[k] + 1)
                .min(row[k + 1] + 1);
            diagonal = row[k + 1];
            row[k + 1] = next;
        }
    }
    row[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    const FOOT: &str = "mixamorig_Hips/mixamorig_LeftUpLeg/mixamorig_LeftLeg/mixamorig_LeftFoot";

    /// A Mixamo-style leg pair, a hand on each arm and a joint whose path is another's suffix.
    fn skeleton() -> Vec<String> {
        names(&[
            "mixamorig_Hips",
            "mixamorig_Hips/mixamorig_LeftUpLeg",
            "mixamorig_Hips/mixamorig_LeftUpLeg/mixamorig_LeftLeg",
            FOOT,
            "mixamorig_Hips/mixamorig_RightUpLeg",
            "mixamorig_Hips/mixamorig_RightUpLeg/mixamorig_RightLeg",
            "mixamorig_Hips/mixamorig_RightUpLeg/mixamorig_RightLeg/mixamorig_RightFoot",
            "Hand",
            "Hips/L_Arm/Hand",
            "Hips/R_Arm/Hand",
        ])
    }

    fn path(j: &[String], name: &str) -> Result<String, AuthorError> {
        resolve_joint(j, name).map(|i| j[i].clone())
    }

    #[test]
    fn a_leaf_name_or_any_unique_suffix_names_the_joint() {
        let j = skeleton();
        assert_eq!(path(&j, "mixamorig_LeftFoot").unwrap(), FOOT);
        assert_eq!(
            path(&j, "mixamorig_LeftLeg/mixamorig_LeftFoot").unwrap(),
            FOOT
        );
        assert_eq!(path(&j, FOOT).unwrap(), FOOT);
        assert_eq!(path(&j, &format!("/{FOOT}")).unwrap(), FOOT);
        assert_eq!(path(&j, " mixamorig_LeftFoot ").unwrap(), FOOT);
        assert_eq!(path(&j, "L_Arm/Hand").unwrap(), "Hips/L_Arm/Hand");
        // The full path wins over the suffixes of longer paths.
        assert_eq!(path(&j, "Hand").unwrap(), "Hand");
        assert_eq!(path(&j, "mixamorig_Hips").unwrap(), "mixamorig_Hips");
    }

    #[test]
    fn a_suffix_is_whole_components() {
        let j = skeleton();
        // `LeftFoot` is part of `mixamorig_LeftFoot`, not a component of the path.
        let e = path(&j, "LeftFoot").unwrap_err();
        assert_eq!(
            e,
            AuthorError::UnknownJoint {
                joint: "LeftFoot".into(),
                near: vec![FOOT.into()],
            }
        );
        assert_eq!(
            e.to_string(),
            format!("unknown joint \"LeftFoot\"; did you mean {FOOT}?")
        );
        assert!(path(&j, "Leg/mixamorig_LeftFoot").is_err());
        assert!(path(&j, "").is_err());
        assert!(path(&j, "a//Hand").is_err());
        // Case matters for binding (joint names are tokens); the message offers the right case.
        let e = path(&j, "MIXAMORIG_LEFTFOOT").unwrap_err();
        assert!(
            matches!(&e, AuthorError::UnknownJoint { near, .. } if near == &vec![FOOT.to_string()]),
            "{e}"
        );
    }

    #[test]
    fn an_ambiguous_suffix_is_refused_with_its_candidates() {
        let j = names(&["Hips/L_Arm/Hand", "Hips/R_Arm/Hand"]);
        let e = path(&j, "Hand").unwrap_err();
        assert_eq!(
            e,
            AuthorError::AmbiguousJoint {
                joint: "Hand".into(),
                candidates: j.clone(),
            }
        );
        let text = e.to_string();
        assert!(
            text.contains("ambiguous")
                && text.contains("Hips/L_Arm/Hand")
                && text.contains("Hips/R_Arm/Hand"),
            "{text}"
        );
        assert_eq!(path(&j, "R_Arm/Hand").unwrap(), "Hips/R_Arm/Hand");
    }

    #[test]
    fn an_unknown_name_suggests_near_names() {
        let j = skeleton();
        match path(&j, "mixamorig_LeftFot") {
            Err(AuthorError::UnknownJoint { near, .. }) => assert_eq!(near, vec![FOOT]),
            other => panic!("{other:?}"),
        }
        match path(&j, "Leg") {
            Err(AuthorError::UnknownJoint { near, .. }) => assert_eq!(
                near,
                vec![
                    "mixamorig_Hips/mixamorig_LeftUpLeg",
                    "mixamorig_Hips/mixamorig_LeftUpLeg/mixamorig_LeftLeg",
                    "mixamorig_Hips/mixamorig_RightUpLeg",
                    "mixamorig_Hips/mixamorig_RightUpLeg/mixamorig_RightLeg",
                ]
            ),
            other => panic!("{other:?}"),
        }
        let e = path(&j, "Tail").unwrap_err();
        assert_eq!(e.to_string(), "unknown joint \"Tail\"");
    }

    #[test]
    fn the_search_finds_leaves_suffixes_and_names_being_typed() {
        let j = skeleton();
        let found = |q: &str| -> Vec<&str> {
            search_joints(&j, q)
                .into_iter()
                .map(|i| j[i].as_str())
                .collect()
        };
        assert_eq!(found("mixamorig_LeftFoot"), vec![FOOT]);
        assert_eq!(found("leftfoot"), vec![FOOT]);
        assert_eq!(found("mixamorig_LeftF"), vec![FOOT]);
        assert_eq!(
            found("Hand"),
            vec!["Hand", "Hips/L_Arm/Hand", "Hips/R_Arm/Hand"]
        );
        assert_eq!(found("l_arm"), vec!["Hips/L_Arm/Hand"]);
        assert_eq!(found("").len(), j.len());
        assert!(found("nothing").is_empty());
        // What the search puts first for a unique name is what binding resolves it to.
        for q in ["mixamorig_LeftFoot", "L_Arm/Hand", "Hand", FOOT] {
            assert_eq!(found(q)[0], path(&j, q).unwrap(), "{q}");
        }
    }

    #[test]
    fn edit_distance_counts_single_character_edits() {
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert_eq!(edit_distance("", "abc"), 3);
        assert_eq!(edit_distance("foot", "foot"), 0);
    }
}
