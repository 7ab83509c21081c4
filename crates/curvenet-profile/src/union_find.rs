//! Union–find over `0..n` with path halving: mesh components in the solver, islands in a cut
//! face's arrangement, seams in the weld.

/// Disjoint sets of `0..n`. The root of a set is its smallest member, so roots do not depend on
/// the order of the unions.
#[derive(Clone, Debug)]
pub(crate) struct UnionFind {
    parent: Vec<usize>,
}

impl UnionFind {
    /// `n` singletons.
    pub(crate) fn new(n: usize) -> UnionFind {
        UnionFind {
            parent: (0..n).collect(),
        }
    }

    /// The root of `v`'s set.
    pub(crate) fn find(&mut self, mut v: usize) -> usize {
        while self.parent[v] != v {
            let up = self.parent[self.parent[v]];
            self.parent[v] = up;
            v = up;
        }
        v
    }

    /// Joins the sets of `a` and `b`; whether they were apart.
    pub(crate) fn union(&mut self, a: usize, b: usize) -> bool {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra == rb {
            return false;
        }
        self.parent[ra.max(rb)] = ra.min(rb);
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unions_join_sets_under_their_smallest_member() {
        let mut sets = UnionFind::new(6);
        assert!(sets.union(4, 2));
        assert!(sets.union(5, 4));
        assert!(!sets.union(2, 5), "already one set");
        assert!(sets.union(1, 3));
        assert_eq!(
            (0..6).map(|v| sets.find(v)).collect::<Vec<_>>(),
            [0, 1, 2, 1, 2, 2]
        );
    }
}
