//! Splitting the factor's elimination tree into two groups of subtrees for two threads.
//!
//! A supernode's updates reach only its ancestors, and the supernodes of a subtree are one
//! contiguous range (children are numbered before their parents). So two sets of disjoint
//! subtrees can be solved side by side, each on its own rows, as long as their updates to the
//! supernodes above them all (the *top*) are collected apart and added in a fixed order. The
//! split is made once per factor and used whatever the thread count, so one thread and two give
//! the same bits.

use std::ops::Range;

/// One subtree of the elimination tree: its supernodes and the columns they span.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct Subtree {
    pub(crate) nodes: Range<usize>,
    pub(crate) cols: Range<usize>,
}

/// The two groups and the top.
#[derive(Debug, Default)]
pub(crate) struct Partition {
    /// Each group's subtrees, in increasing order.
    pub(crate) groups: [Vec<Subtree>; 2],
    /// The supernodes in no group, after all of theirs; every one is an ancestor of a group's
    /// subtree or of another top supernode.
    pub(crate) top: Range<usize>,
    /// The columns of the top supernodes, the last ones: row r's offset from the start is where
    /// groups collect their updates to it.
    pub(crate) top_rows: Range<usize>,
}

/// Work of a supernode: its stored values (one multiply-add per right-hand side and pass), plus
/// its pattern (one row gathered or scattered each).
fn work(width: usize, pattern: usize) -> usize {
    width * (width + pattern) + pattern
}

/// Expanding subtrees stops once the top holds this share of the work or after this many
/// expansions; the best split seen so far is kept.
const MAX_TOP_SHARE: f64 = 0.5;
const MAX_EXPANSIONS: usize = 4096;

/// Which subtrees go to which group, and which supernodes form the top, in the factor's own
/// numbering (children before parents, subtrees not necessarily together).
#[derive(Debug, Default)]
pub(crate) struct Plan {
    /// Each group's subtree roots, in increasing order.
    groups: [Vec<usize>; 2],
    top: Vec<usize>,
}

/// A renumbering of the supernodes that keeps each subtree together: the first group's
/// subtrees, the second's, then the top, each in the factor's order.
#[derive(Debug)]
pub(crate) struct Arrangement {
    /// The supernode at each new position.
    pub(crate) order: Vec<usize>,
    /// Each group's subtrees, as ranges of new positions.
    groups: [Vec<Range<usize>>; 2],
    top: Range<usize>,
}

impl Plan {
    /// Splits the tree given each supernode's parent (`None` at a root), columns and pattern
    /// lengths. Greedy: the heaviest subtree not yet placed is opened up (it joins the top, its
    /// children become candidates) until the candidates fill two groups evenly; the split with
    /// the least `top + max(group)` work seen is kept.
    pub(crate) fn new(parent: &[Option<usize>], starts: &[usize], pattern_len: &[usize]) -> Plan {
        let ns = parent.len();
        let mut total: Vec<usize> = (0..ns)
            .map(|s| work(starts[s + 1] - starts[s], pattern_len[s]))
            .collect();
        let mut children = vec![Vec::new(); ns];
        for s in 0..ns {
            if let Some(p) = parent[s] {
                total[p] += total[s];
                children[p].push(s);
            }
        }
        let mut candidates: Vec<usize> = (0..ns).filter(|&s| parent[s].is_none()).collect();
        let whole: usize = candidates.iter().map(|&s| total[s]).sum();
        let mut top = Vec::new();
        let mut top_work = 0usize;
        let mut best: Option<(usize, Plan)> = None;
        for _ in 0..=MAX_EXPANSIONS {
            candidates.sort_by(|&a, &b| total[b].cmp(&total[a]).then(a.cmp(&b)));
            let (groups, heavier) = fill_two(&candidates, &total);
            let cost = top_work + heavier;
            if best.as_ref().is_none_or(|b| cost < b.0) {
                let plan = Plan {
                    groups,
                    top: top.clone(),
                };
                best = Some((cost, plan));
            }
            let Some(&heaviest) = candidates.first() else {
                break;
            };
            if top_work as f64 > MAX_TOP_SHARE * whole as f64 {
                break;
            }
            candidates.remove(0);
            top.push(heaviest);
            let below: usize = children[heaviest].iter().map(|&c| total[c]).sum();
            top_work += total[heaviest] - below;
            candidates.extend_from_slice(&children[heaviest]);
        }
        let mut plan = best.map(|b| b.1).unwrap_or_default();
        for g in &mut plan.groups {
            g.sort_unstable();
        }
        plan.top.sort_unstable();
        plan
    }

    /// Everything in the top: one sequential pass.
    pub(crate) fn sequential(ns: usize) -> Plan {
        Plan {
            groups: [Vec::new(), Vec::new()],
            top: (0..ns).collect(),
        }
    }

    /// The renumbering; `None` if the plan does not cover the tree as [`Plan::new`] makes it
    /// (every supernode below a root of a group, or in the top).
    pub(crate) fn arrange(&self, parent: &[Option<usize>]) -> Option<Arrangement> {
        const TOP: usize = usize::MAX;
        let ns = parent.len();
        let roots: Vec<usize> = self.groups.iter().flatten().copied().collect();
        let mut owner = vec![None; ns];
        for &s in &self.top {
            owner[s] = Some(TOP);
        }
        for (k, &r) in roots.iter().enumerate() {
            owner[r] = Some(k);
        }
        // Parents come after their children, so a backward sweep sees each parent's owner first.
        for s in (0..ns).rev() {
            if owner[s].is_none() {
                owner[s] = match parent[s].and_then(|p| owner[p]) {
                    Some(TOP) | None => return None,
                    inherited => inherited,
                };
            }
        }
        let mut buckets = vec![Vec::new(); roots.len() + 1];
        for (s, o) in owner.iter().enumerate() {
            let o = o.unwrap_or(TOP);
            buckets[if o == TOP { roots.len() } else { o }].push(s);
        }
        let mut order = Vec::with_capacity(ns);
        let mut ranges = Vec::with_capacity(roots.len());
        for b in &buckets {
            let at = order.len();
            order.extend_from_slice(b);
            ranges.push(at..order.len());
        }
        let top = ranges.pop()?;
        let second = ranges.split_off(self.groups[0].len());
        Some(Arrangement {
            order,
            groups: [ranges, second],
            top,
        })
    }
}

impl Partition {
    /// The partition in the arrangement's numbering, `starts` the new column starts.
    pub(crate) fn new(arrangement: &Arrangement, starts: &[usize]) -> Partition {
        let groups = arrangement.groups.clone().map(|g| {
            g.into_iter()
                .map(|nodes| Subtree {
                    cols: starts[nodes.start]..starts[nodes.end],
                    nodes,
                })
                .collect()
        });
        let top = arrangement.top.clone();
        Partition {
            groups,
            top_rows: starts[top.start]..starts[top.end],
            top,
        }
    }
}

/// Longest-processing-time assignment of subtrees (heaviest first) to two groups; returns the
/// groups and the heavier group's work.
fn fill_two(sorted: &[usize], total: &[usize]) -> ([Vec<usize>; 2], usize) {
    let mut groups = [Vec::new(), Vec::new()];
    let mut load = [0usize; 2];
    for &s in sorted {
        let g = usize::from(load[1] < load[0]);
        groups[g].push(s);
        load[g] += total[s];
    }
    (groups, load[0].max(load[1]))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two chains of three single-column supernodes under one root.
    #[test]
    fn two_equal_branches_go_one_to_each_group_under_their_root() {
        let parent = [Some(1), Some(2), Some(6), Some(4), Some(5), Some(6), None];
        let starts: Vec<usize> = (0..=7).collect();
        let pattern = [1, 1, 1, 1, 1, 1, 0];
        let plan = Plan::new(&parent, &starts, &pattern);
        let arrangement = plan.arrange(&parent).unwrap();
        assert_eq!(arrangement.order, (0..7).collect::<Vec<_>>());
        let p = Partition::new(&arrangement, &starts);
        assert_eq!(p.top, 6..7);
        assert_eq!(p.top_rows, 6..7);
        let mut groups = p.groups.clone();
        groups.sort_by_key(|g| g.first().map(|s| s.nodes.start));
        assert_eq!(
            groups,
            [
                vec![Subtree {
                    nodes: 0..3,
                    cols: 0..3
                }],
                vec![Subtree {
                    nodes: 3..6,
                    cols: 3..6
                }]
            ]
        );
    }

    /// Every supernode is placed once, subtrees together, children before parents.
    #[test]
    fn a_partition_covers_every_supernode_once() {
        let mut state = 12345u64;
        let mut next = |m: usize| {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 33) as usize) % m
        };
        for _ in 0..50 {
            // A random forest in postorder: each new node adopts some of the subtrees made
            // just before it (or none: a leaf); what is left open at the end are roots.
            let ns = 1 + next(60);
            let mut parent = vec![None; ns];
            let mut open: Vec<usize> = Vec::new();
            for s in 0..ns {
                for _ in 0..next(open.len() + 1).min(3) {
                    if let Some(c) = open.pop() {
                        parent[c] = Some(s);
                    }
                }
                open.push(s);
            }
            let starts: Vec<usize> = (0..=ns).map(|s| 2 * s).collect();
            let pattern: Vec<usize> = (0..ns).map(|_| next(4)).collect();
            let plan = Plan::new(&parent, &starts, &pattern);
            let arrangement = plan.arrange(&parent).unwrap();
            let mut seen = vec![0; ns];
            for &s in &arrangement.order {
                seen[s] += 1;
            }
            assert!(seen.iter().all(|&c| c == 1), "{parent:?}: {seen:?}");
            // Each subtree's positions hold exactly one root and its descendants, children
            // before parents; the top holds the rest.
            let position: Vec<usize> = {
                let mut p = vec![0; ns];
                for (i, &s) in arrangement.order.iter().enumerate() {
                    p[s] = i;
                }
                p
            };
            for range in arrangement.groups.iter().flatten() {
                let inside = |s: usize| range.contains(&position[s]);
                let roots = range
                    .clone()
                    .filter(|&i| !parent[arrangement.order[i]].is_some_and(inside))
                    .count();
                assert_eq!(roots, 1, "{parent:?}");
            }
            for (i, &s) in arrangement.order.iter().enumerate() {
                if let Some(p) = parent[s] {
                    assert!(position[p] > i, "{parent:?}");
                }
            }
        }
    }
}
