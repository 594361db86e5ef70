//! Multi-terminal block tables: every output of a controller (component) from one walk.
//!
//! A [`BlockTable`](super::BlockTable) walks once per output bit. A [`VectorTable`] walks
//! the product of the outputs' diagrams instead: an entry is a tuple of BDD nodes, one per
//! output, and a walk ends at a terminal that holds every output bit of the tick (a row).
//! The product can be larger than the shared DAG (it is bounded by a link budget), but a
//! tick takes about levels / k steps instead of outputs × levels / k.

use super::{longest_walks, BlockEntry, Levels};
use crate::bdd::{Dag, NodeRef, Var};
use std::collections::HashMap;

/// A k-ary decision table over the product of several roots of a shared DAG, with
/// multi-bit terminals.
///
/// Ids `0..rows.len()` are terminals (terminal `t`'s outputs are the bits of `rows[t]`:
/// bit `j` is root `j`); id `rows.len() + e` is `entries[e]`, whose children are ids. The
/// tested variables are renumbered by level as in [`BlockTable`](super::BlockTable).
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct VectorTable {
    /// Variables per step (1 to [`MAX_BLOCK_VARS`](super::MAX_BLOCK_VARS)).
    pub k: u32,
    /// The tested variables, in level order (level `q` is variable `levels[q]`).
    pub levels: Vec<Var>,
    /// The output bits of each terminal (bit `j` = root `j`), distinct.
    pub rows: Vec<u32>,
    /// The decision entries, breadth first from the root.
    pub entries: Vec<BlockEntry>,
    /// The id the walk starts from (a terminal when every root is constant).
    pub root: u32,
}

/// The most roots of a [`VectorTable`] (a terminal's row is a `u32`).
pub const VECTOR_ROOTS: usize = 32;

/// A child during construction: a terminal row or an entry, by discovery index.
#[derive(Copy, Clone, PartialEq, Eq)]
enum Slot {
    Row(u32),
    Entry(u32),
}

impl VectorTable {
    /// The table of every root of `dag` (at most `VECTOR_ROOTS`) with `k` variables per
    /// step (clamped to 1..=[`MAX_BLOCK_VARS`](super::MAX_BLOCK_VARS)), or None when it
    /// would take more than `max_links` child links (`entries × 2^k`) or `dag` has more
    /// roots. Links
    /// that do not point to an earlier node (a malformed DAG) are the constant false.
    pub fn new(dag: &Dag, k: u32, max_links: usize) -> Option<Self> {
        if dag.roots.len() > VECTOR_ROOTS {
            return None;
        }
        let k = k.clamp(1, super::MAX_BLOCK_VARS);
        let width = 1usize << k;
        let lv = Levels::of(dag);
        let fix = Levels::fix;
        let level_of = |r: NodeRef| match r {
            NodeRef::Node(i) => lv.level.get(i as usize).copied(),
            _ => None,
        };
        // The window of a tuple starts at its smallest level.
        let start = |t: &[NodeRef]| t.iter().filter_map(|r| level_of(*r)).min();
        let len = dag.nodes.len();
        let mut rows: Vec<u32> = Vec::new();
        let mut row_of: HashMap<u32, u32> = HashMap::new();
        let mut entry_of: HashMap<Vec<NodeRef>, u32> = HashMap::new();
        let mut order: Vec<Vec<NodeRef>> = Vec::new();
        let mut slot =
            |t: Vec<NodeRef>, rows: &mut Vec<u32>, order: &mut Vec<Vec<NodeRef>>| -> Slot {
                if start(&t).is_none() {
                    let row = t
                        .iter()
                        .enumerate()
                        .filter(|(_, r)| **r == NodeRef::True)
                        .fold(0u32, |acc, (j, _)| acc | (1 << j));
                    let id = *row_of.entry(row).or_insert_with(|| {
                        rows.push(row);
                        rows.len() as u32 - 1
                    });
                    return Slot::Row(id);
                }
                let id = *entry_of.entry(t).or_insert_with_key(|t| {
                    order.push(t.clone());
                    order.len() as u32 - 1
                });
                Slot::Entry(id)
            };
        let root_tuple: Vec<NodeRef> = dag.roots.iter().map(|r| fix(*r, len)).collect();
        let root = slot(root_tuple, &mut rows, &mut order);
        let mut raw: Vec<(u32, Vec<Slot>)> = Vec::new();
        let mut next = 0;
        while let Some(t) = order.get(next).cloned() {
            next += 1;
            if (raw.len() + 1).saturating_mul(width) > max_links {
                return None;
            }
            let p = start(&t).unwrap_or(0);
            let children = (0..width as u32)
                .map(|idx| {
                    let child: Vec<NodeRef> =
                        t.iter().map(|r| lv.follow(dag, *r, p, k, idx)).collect();
                    slot(child, &mut rows, &mut order)
                })
                .collect();
            raw.push((p, children));
        }
        let terms = rows.len() as u32;
        let id = |s: Slot| match s {
            Slot::Row(r) => r,
            Slot::Entry(e) => terms + e,
        };
        let entries = raw
            .into_iter()
            .map(|(start, children)| BlockEntry {
                start,
                children: children.into_iter().map(id).collect(),
            })
            .collect();
        Some(VectorTable {
            k,
            levels: lv.vars.into_iter().map(Var).collect(),
            rows,
            entries,
            root: id(root),
        })
    }

    /// Table size in child links (`entries × 2^k`).
    pub fn links(&self) -> usize {
        self.entries.len() << self.k
    }

    /// The longest walk, in steps (0 when the root is a terminal).
    pub fn steps(&self) -> usize {
        let terms = self.rows.len();
        let depth = longest_walks(&self.entries, 0, |c| (c as usize).checked_sub(terms));
        (self.root as usize)
            .checked_sub(terms)
            .and_then(|e| depth.get(e))
            .copied()
            .unwrap_or(0)
    }

    /// The fewest steps within `max_links` over block sizes
    /// [`BLOCK_VARS`](super::BLOCK_VARS)..=[`MAX_BLOCK_VARS`](super::MAX_BLOCK_VARS), then
    /// the smallest table; None when no size fits.
    pub fn choose(dag: &Dag, max_links: usize) -> Option<Self> {
        let mut best: Option<(usize, usize, VectorTable)> = None;
        for k in super::BLOCK_VARS..=super::MAX_BLOCK_VARS {
            let Some(t) = VectorTable::new(dag, k, max_links) else {
                continue;
            };
            let key = (t.steps(), t.links());
            if best.as_ref().is_none_or(|(s, l, _)| key < (*s, *l)) {
                best = Some((key.0, key.1, t));
            }
        }
        best.map(|(_, _, t)| t)
    }

    /// The row a walk reaches under a compact word `c` of the tested bits (bit `q` = level
    /// `q`; levels beyond 64 read as false). Bounded by the number of entries, so it ends
    /// even on a corrupted table (row 0 then).
    pub fn eval_word(&self, c: u64) -> u32 {
        let terms = self.rows.len() as u32;
        let mask = (1u64 << self.k) - 1;
        let mut at = self.root;
        for _ in 0..=self.entries.len() {
            if at < terms {
                return self.rows.get(at as usize).copied().unwrap_or(0);
            }
            let Some(e) = self.entries.get((at - terms) as usize) else {
                return 0;
            };
            let idx = if e.start < 64 {
                ((c >> e.start) & mask) as usize
            } else {
                0
            };
            at = e.children.get(idx).copied().unwrap_or(0);
        }
        0
    }

    /// The table as one array of `u32` for a walk over a compact word, placed at position
    /// `base` of a larger array and with its levels at `level_offset..` of the word:
    /// positions `0..rows.len()` hold the rows, then each entry's `2^k` children. A link is
    /// `(base + position) << 8 | start`: `link >> 8` is where the entry's first child (or the
    /// terminal's row) is, the low 8 bits the level of the word where its window starts. A
    /// walk from [`VectorTable::flat_root`] steps while `link >= (base + rows.len()) << 8`
    /// and ends at the row `array[link >> 8]`. None when the links do not fit (positions
    /// from 2^24 on, or a level from 256 on).
    ///
    /// ```
    /// use synth::{Dag, DagNode, NodeRef, Var, VectorTable};
    /// // Roots: x0 ∧ x1, x0 ∨ x1.
    /// let node = |v, lo, hi| DagNode { var: Var(v), lo, hi };
    /// let dag = Dag {
    ///     nodes: vec![
    ///         node(1, NodeRef::False, NodeRef::True),
    ///         node(0, NodeRef::False, NodeRef::Node(0)),
    ///         node(0, NodeRef::Node(0), NodeRef::True),
    ///     ],
    ///     roots: vec![NodeRef::Node(1), NodeRef::Node(2)],
    /// };
    /// let t = VectorTable::new(&dag, 2, 1 << 10).unwrap();
    /// let array = t.flat_links(0, 0).unwrap();
    /// let end = (t.rows.len() as u32) << 8;
    /// for c in 0..4u64 {
    ///     let mut at = t.flat_root(0, 0).unwrap();
    ///     while at >= end {
    ///         at = array[(at >> 8) as usize + ((c >> (at & 63)) & 3) as usize];
    ///     }
    ///     let (x0, x1) = (c & 1 == 1, c & 2 == 2);
    ///     assert_eq!(array[(at >> 8) as usize], u32::from(x0 && x1) | u32::from(x0 || x1) << 1);
    /// }
    /// ```
    pub fn flat_links(&self, base: u32, level_offset: u32) -> Option<Vec<u32>> {
        let mut out = Vec::with_capacity(self.rows.len() + self.links());
        out.extend(self.rows.iter().copied());
        for e in &self.entries {
            for c in &e.children {
                out.push(self.flat_link(*c, base, level_offset)?);
            }
        }
        Some(out)
    }

    /// The link of the walk's start in [`VectorTable::flat_links`]'s layout.
    pub fn flat_root(&self, base: u32, level_offset: u32) -> Option<u32> {
        self.flat_link(self.root, base, level_offset)
    }

    /// Length of [`VectorTable::flat_links`]: the rows and the links.
    pub fn flat_len(&self) -> usize {
        self.rows.len() + self.links()
    }

    fn flat_link(&self, id: u32, base: u32, level_offset: u32) -> Option<u32> {
        let terms = self.rows.len() as u32;
        let (pos, start) = match id.checked_sub(terms) {
            None => (id, 0),
            Some(e) => (
                terms.checked_add(e.checked_mul(1 << self.k)?)?,
                self.entries
                    .get(e as usize)?
                    .start
                    .checked_add(level_offset)?,
            ),
        };
        let at = base.checked_add(pos)?;
        (at < 1 << 24 && start < 256).then_some(at << 8 | start)
    }
}

#[cfg(test)]
mod tests {
    use super::VectorTable;
    use crate::bdd::{Biodivine, Budget, Dag, Engine, Var};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Seeded random functions (xors of random cubes) over `n` variables, as one DAG.
    fn random_dag(seed: u64, n: u32) -> Dag {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let e = Biodivine::new(n, Budget::unlimited());
        let roots: Vec<_> = (0..rng.gen_range(1..=5))
            .map(|_| {
                let mut f = if rng.gen_bool(0.1) { e.tt() } else { e.ff() };
                for _ in 0..rng.gen_range(0..6) {
                    let mut cube = e.tt();
                    for _ in 0..rng.gen_range(1..4) {
                        let lit = e.var(Var(rng.gen_range(0..n)));
                        let lit = if rng.gen_bool(0.5) { lit } else { e.not(&lit) };
                        cube = e.and(&cube, &lit).expect("and");
                    }
                    f = e.xor(&f, &cube).expect("xor");
                }
                f
            })
            .collect();
        e.to_dag(&roots)
    }

    /// The row under compact word `c`, computed from the DAG itself.
    fn truth(dag: &Dag, t: &VectorTable, c: u64, n: u32) -> u32 {
        let mut a = vec![false; n as usize];
        for (q, v) in t.levels.iter().enumerate() {
            a[v.0 as usize] = (c >> q) & 1 == 1;
        }
        dag.roots
            .iter()
            .enumerate()
            .filter(|(_, r)| dag.eval(**r, &a))
            .fold(0, |acc, (j, _)| acc | (1 << j))
    }

    /// Every block size, every compact word: the table (and its flat layout, placed at an
    /// offset) computes the DAG's roots; a corrupted row is seen, so the check can fail.
    #[test]
    fn vector_tables_compute_every_root_on_random_dags() {
        let n = 9;
        let mut mutants = 0;
        for seed in 0..200 {
            let dag = random_dag(seed, n);
            for k in 1..=8 {
                let t = VectorTable::new(&dag, k, 1 << 20).expect("fits");
                let l = t.levels.len();
                let (base, offset) = (seed as u32 % 7, seed as u32 % 3);
                let flat = t.flat_links(base, offset).expect("flat");
                assert_eq!(flat.len(), t.flat_len());
                let end = (base + t.rows.len() as u32) << 8;
                let mut longest = 0;
                for c in 0..1u64 << l {
                    let want = truth(&dag, &t, c, n);
                    assert_eq!(t.eval_word(c), want, "seed {seed}, k {k}, c {c:b}");
                    let (mut at, mut steps) = (t.flat_root(base, offset).expect("root"), 0);
                    while at >= end {
                        let idx = ((c << offset) >> (at & 63)) & ((1 << t.k) - 1);
                        at = flat[(at >> 8) as usize - base as usize + idx as usize];
                        steps += 1;
                    }
                    assert_eq!(flat[(at >> 8) as usize - base as usize], want);
                    longest = longest.max(steps);
                }
                assert_eq!(longest, t.steps(), "seed {seed}, k {k}");
                assert!(t.steps() <= l.div_ceil(k as usize).max(usize::from(l > 0)) * 2);
                // A flipped row bit.
                let mut bad = t.clone();
                if let Some(r) = bad.rows.first_mut() {
                    *r ^= 1;
                    assert!(
                        (0..1u64 << l).any(|c| bad.eval_word(c) != truth(&dag, &t, c, n)),
                        "seed {seed}, k {k}: the mutant went unnoticed"
                    );
                    mutants += 1;
                }
            }
        }
        assert!(mutants >= 1000);
    }

    #[test]
    fn vector_tables_respect_the_link_budget() {
        let (dag, t) = (0..)
            .map(|seed| random_dag(seed, 9))
            .map(|d| (d.clone(), VectorTable::new(&d, 4, 1 << 20).expect("fits")))
            .find(|(_, t)| t.entries.len() > 2)
            .expect("a table with entries");
        assert!(VectorTable::new(&dag, 4, t.links() - 1).is_none());
        assert_eq!(VectorTable::new(&dag, 4, t.links()), Some(t));
    }
}
