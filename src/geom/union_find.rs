//! Union-find over `0..n`, with path halving; a set's root is its smallest member, so
//! the grouping does not depend on the order of the unions.

/// Disjoint sets of `0..n`.
#[derive(Debug, Clone)]
pub struct UnionFind(Vec<usize>);

impl UnionFind {
    /// `n` singletons.
    pub fn new(n: usize) -> Self {
        UnionFind((0..n).collect())
    }

    /// The root (smallest member) of `a`'s set.
    pub fn find(&mut self, mut a: usize) -> usize {
        while self.0[a] != a {
            self.0[a] = self.0[self.0[a]];
            a = self.0[a];
        }
        a
    }

    /// Joins the sets of `a` and `b`.
    pub fn union(&mut self, a: usize, b: usize) {
        let (a, b) = (self.find(a), self.find(b));
        if a != b {
            self.0[a.max(b)] = a.min(b);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn joined_sets_share_their_smallest_member_as_root() {
        let mut uf = UnionFind::new(5);
        uf.union(4, 2);
        uf.union(2, 3);
        assert_eq!((uf.find(4), uf.find(3), uf.find(2)), (2, 2, 2));
        assert_eq!((uf.find(0), uf.find(1)), (0, 1));
        uf.union(1, 3);
        assert_eq!(uf.find(4), 1);
    }
}
