//! Union-find over small indices (variables, ports): the grouping behind every "independent
//! component" the toolchain computes (sub-games, table components, parts of a sequential
//! check).

/// Disjoint sets of `0..n`. The smaller index of two joined sets stays the root, so a set is
/// named by its first member.
///
/// ```
/// use synth::UnionFind;
/// let mut u = UnionFind::new(5);
/// u.union(3, 1);
/// u.link(&[4, 3]);
/// assert_eq!(u.find(4), 1);
/// assert_ne!(u.find(0), u.find(1));
/// ```
#[derive(Clone, Debug)]
pub struct UnionFind(Vec<usize>);

impl UnionFind {
    /// `n` singletons.
    pub fn new(n: usize) -> Self {
        UnionFind((0..n).collect())
    }

    /// The root of `i`'s set.
    pub fn find(&mut self, mut i: usize) -> usize {
        while self.0[i] != i {
            self.0[i] = self.0[self.0[i]];
            i = self.0[i];
        }
        i
    }

    /// Join the sets of `a` and `b`.
    pub fn union(&mut self, a: usize, b: usize) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra != rb {
            let (lo, hi) = if ra < rb { (ra, rb) } else { (rb, ra) };
            self.0[hi] = lo;
        }
    }

    /// Join the sets of all of `items`.
    pub fn link(&mut self, items: &[usize]) {
        if let Some((first, rest)) = items.split_first() {
            for v in rest {
                self.union(*first, *v);
            }
        }
    }
}
