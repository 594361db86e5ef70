//! Compiled software evaluation of BDDs and controllers: a flat array of decision nodes
//! with `u32` links, shared across outputs, walked over a bit-packed assignment. Building
//! goes once through [`Engine::to_dag`]; evaluating never allocates and never touches the
//! BDD library, so it is the fast step function for simulation loops (`dcs run`,
//! `dcs sim`). [`Controller::apply`] stays the reference it is tested against.
//!
//! [`CompiledController`] walks a [`BlockTable`]: the same BDDs as a k-ary decision table
//! that consumes [`BLOCK_VARS`] consecutive tested variables per step (one table load per
//! step instead of one per variable), over a compact copy of the tested bits.

use crate::bdd::{Dag, Engine, NodeRef, Var};
use crate::game::Signal;
use crate::solve::Controller;
use std::collections::HashMap;

/// A link inside a [`CompiledDag`]: 0 is false, 1 is true, `n + 2` is node `n`.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub struct Link(u32);

impl Link {
    /// The constant false.
    pub const FALSE: Link = Link(0);
    /// The constant true.
    pub const TRUE: Link = Link(1);

    fn of(r: NodeRef) -> Link {
        match r {
            NodeRef::False => Link::FALSE,
            NodeRef::True => Link::TRUE,
            NodeRef::Node(i) => Link(i.saturating_add(2)),
        }
    }
}

/// One decision node: test bit `var`, go to `lo` or `hi`.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
struct Node {
    var: u32,
    lo: Link,
    hi: Link,
}

/// An assignment of Booleans to BDD variables, 64 to a word.
#[derive(Debug, PartialEq, Eq, Hash, Default)]
pub struct Packed {
    words: Vec<u64>,
}

impl Clone for Packed {
    fn clone(&self) -> Self {
        Packed {
            words: self.words.clone(),
        }
    }

    /// Reuses the buffer (the derived `clone_from` allocates a new one: 10–20 ns per tick
    /// in the loops that copy an assignment in).
    fn clone_from(&mut self, source: &Self) {
        // Word by word for the short assignments of the simulation loops (a `memcpy` call
        // costs more than the copy), else `Vec::clone_from`.
        match (self.words.as_mut_slice(), source.words.as_slice()) {
            ([d], [s]) => *d = *s,
            ([d0, d1], [s0, s1]) => (*d0, *d1) = (*s0, *s1),
            _ => self.words.clone_from(&source.words),
        }
    }
}

impl Packed {
    /// All-false over `num_vars` variables.
    pub fn new(num_vars: usize) -> Self {
        Packed {
            words: vec![0; num_vars.div_ceil(64)],
        }
    }

    /// Pack a `bool` slice indexed by variable.
    pub fn from_bools(bits: &[bool]) -> Self {
        let mut p = Packed::new(bits.len());
        for (i, &b) in bits.iter().enumerate() {
            p.set(Var(i as u32), b);
        }
        p
    }

    /// Unpack into `out` (indexed by variable; extra entries are left alone).
    pub fn write_bools(&self, out: &mut [bool]) {
        for (i, o) in out.iter_mut().enumerate() {
            *o = self.get(Var(i as u32));
        }
    }

    /// The value of `v` (false beyond the packed range).
    #[inline]
    pub fn get(&self, v: Var) -> bool {
        self.bit(v.0)
    }

    #[inline]
    fn bit(&self, v: u32) -> bool {
        self.words
            .get((v >> 6) as usize)
            .is_some_and(|w| (w >> (v & 63)) & 1 == 1)
    }

    /// Set `v` (ignored beyond the packed range).
    #[inline]
    pub fn set(&mut self, v: Var, value: bool) {
        if let Some(w) = self.words.get_mut((v.0 >> 6) as usize) {
            // Branch-free: a controller output is a coin flip for the branch predictor.
            let sh = v.0 & 63;
            *w = (*w & !(1u64 << sh)) | (u64::from(value) << sh);
        }
    }

    /// Write a raw value of a model variable (like [`Signal::encode`]).
    #[inline]
    pub fn encode(&mut self, s: &Signal, value: i64) {
        let u = value - s.offset;
        for (i, v) in s.bits.iter().enumerate() {
            self.set(*v, (u >> i) & 1 == 1);
        }
    }

    /// Read a raw value of a model variable (like [`Signal::decode`]).
    #[inline]
    pub fn decode(&self, s: &Signal) -> i64 {
        let mut u: i64 = 0;
        for (i, v) in s.bits.iter().enumerate() {
            if self.get(*v) {
                u |= 1 << i;
            }
        }
        s.offset + u
    }
}

/// Several BDDs compiled into one shared flat node array.
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct CompiledDag {
    nodes: Vec<Node>,
    roots: Vec<Link>,
}

impl CompiledDag {
    /// Compile `roots` of `engine` (shared nodes appear once).
    pub fn new<E: Engine>(engine: &E, roots: &[E::Bdd]) -> Self {
        Self::from_dag(&engine.to_dag(roots))
    }

    /// Compile an exported DAG. Links that do not point to an earlier node (a malformed
    /// DAG) become the constant false, so evaluation always terminates.
    pub fn from_dag(dag: &Dag) -> Self {
        let mut nodes = Vec::with_capacity(dag.nodes.len());
        let fix = |r: NodeRef, here: usize| match r {
            NodeRef::Node(i) if i as usize >= here => Link::FALSE,
            r => Link::of(r),
        };
        for (k, n) in dag.nodes.iter().enumerate() {
            nodes.push(Node {
                var: n.var.0,
                lo: fix(n.lo, k),
                hi: fix(n.hi, k),
            });
        }
        let len = nodes.len();
        let roots = dag.roots.iter().map(|r| fix(*r, len)).collect();
        CompiledDag { nodes, roots }
    }

    /// Number of decision nodes.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// True when every root is a constant.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// Number of roots.
    pub fn root_count(&self) -> usize {
        self.roots.len()
    }

    /// The link of root `i` (false when there is no such root).
    pub fn root(&self, i: usize) -> Link {
        self.roots.get(i).copied().unwrap_or(Link::FALSE)
    }

    /// Evaluate root `i` (false when there is no such root).
    #[inline]
    pub fn eval(&self, i: usize, a: &Packed) -> bool {
        self.eval_link(self.root(i), a)
    }

    /// Evaluate from a link. Children come before parents, so every step goes to a lower
    /// index and the walk ends after at most `len()` steps.
    #[inline]
    pub fn eval_link(&self, mut at: Link, a: &Packed) -> bool {
        while at.0 >= 2 {
            match self.nodes.get((at.0 - 2) as usize) {
                Some(n) => at = if a.bit(n.var) { n.hi } else { n.lo },
                None => return false,
            }
        }
        at.0 == 1
    }
}

/// A compiled single BDD (a winning region, a guard).
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct CompiledBdd {
    dag: CompiledDag,
}

impl CompiledBdd {
    /// Compile one BDD of `engine`.
    pub fn new<E: Engine>(engine: &E, f: &E::Bdd) -> Self {
        CompiledBdd {
            dag: CompiledDag::new(engine, std::slice::from_ref(f)),
        }
    }

    /// Evaluate under a packed assignment.
    #[inline]
    pub fn eval(&self, a: &Packed) -> bool {
        self.dag.eval(0, a)
    }

    /// Number of decision nodes.
    pub fn node_count(&self) -> usize {
        self.dag.len()
    }
}

/// The smallest block size [`CompiledController::new`] considers (it takes the fewest
/// steps from here to [`MAX_BLOCK_VARS`]) and the block size of `hdlgen --c-lowering table`
/// (chosen by measurement: README "Cosimulation", docs/cosim.md).
pub const BLOCK_VARS: u32 = 6;

/// The largest supported block (2^8 children per entry).
pub const MAX_BLOCK_VARS: u32 = 8;

/// One entry of a [`BlockTable`]: a decision on the `k` tested variables from level
/// `start` on.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct BlockEntry {
    /// The first level of the window (an index into [`BlockTable::levels`]).
    pub start: u32,
    /// `2^k` entry indices: child `i` is taken when the window's bits are `i` (bit `j` of `i`
    /// is the variable at level `start + j`). Entries 0 and 1 are the constants false and
    /// true (their children point to themselves).
    pub children: Vec<u32>,
}

/// A k-ary decision table derived from a shared BDD DAG: the tested variables sorted by
/// level (the BDD order) are renumbered `0..levels.len()` ("levels"); an entry for a BDD node
/// at level `p` has `2^k` children, one per assignment of levels `p..p + k`, each the first
/// node reached below the window (nodes skipped inside the window are expanded). A walk
/// takes one step per window, so about depth / k steps instead of depth.
///
/// Entries are the BDD nodes at which a window starts (the roots and the nodes reached from
/// a window), so there are at most as many as BDD nodes; the DAG is reduced, so no two
/// entries are equal.
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct BlockTable {
    /// Variables per step (1 to [`MAX_BLOCK_VARS`]).
    pub k: u32,
    /// The tested variables, in level order (level `q` is variable `levels[q]`).
    pub levels: Vec<Var>,
    /// Entries 0 (false) and 1 (true), then one per window start, in discovery order from
    /// the roots (breadth first).
    pub entries: Vec<BlockEntry>,
    /// The entry of each root.
    pub roots: Vec<u32>,
}

/// The tested variables of `dag` in the order its paths test them: the smallest topological
/// order of "tested above" (Kahn's algorithm, smallest variable first), so an index-ordered
/// DAG keeps the index order and a DAG in another variable order (`Dag::sifted`, `hdlgen
/// --mux-order sifted`) gets its own, and windows of `k` levels follow its paths. Variables
/// on a cycle of that relation (no single order, a malformed DAG) follow in index order.
fn path_order(dag: &Dag) -> Vec<u32> {
    use std::cmp::Reverse;
    use std::collections::{BTreeMap, BTreeSet, BinaryHeap};
    let mut below: BTreeMap<u32, BTreeSet<u32>> = BTreeMap::new();
    for n in &dag.nodes {
        below.entry(n.var.0).or_default();
    }
    for n in &dag.nodes {
        for c in [n.lo, n.hi] {
            if let NodeRef::Node(i) = c {
                if let Some(m) = dag.nodes.get(i as usize) {
                    if m.var != n.var {
                        below.entry(n.var.0).or_default().insert(m.var.0);
                    }
                }
            }
        }
    }
    let mut above: HashMap<u32, usize> = below.keys().map(|v| (*v, 0)).collect();
    for set in below.values() {
        for v in set {
            *above.entry(*v).or_default() += 1;
        }
    }
    let mut ready: BinaryHeap<Reverse<u32>> = above
        .iter()
        .filter(|(_, n)| **n == 0)
        .map(|(v, _)| Reverse(*v))
        .collect();
    let mut order = Vec::with_capacity(below.len());
    while let Some(Reverse(v)) = ready.pop() {
        order.push(v);
        for w in below.get(&v).into_iter().flatten() {
            if let Some(n) = above.get_mut(w) {
                *n -= 1;
                if *n == 0 {
                    ready.push(Reverse(*w));
                }
            }
        }
    }
    if order.len() < below.len() {
        let placed: BTreeSet<u32> = order.iter().copied().collect();
        order.extend(below.keys().filter(|v| !placed.contains(v)));
    }
    order
}

/// The longest walk (in steps) from each of `entries` to a terminal: 1 + the deepest child,
/// where `entry(c)` is the index in `entries` of child id `c` (None: a terminal, 0 steps);
/// the first `skip` entries (constants) stay at 0. Children come after their entry in
/// breadth-first order only for an ordered DAG, so this iterates to a fixpoint (bounded by
/// the number of entries).
fn longest_walks(
    entries: &[BlockEntry],
    skip: usize,
    entry: impl Fn(u32) -> Option<usize>,
) -> Vec<usize> {
    let mut depth = vec![0usize; entries.len()];
    for _ in 0..=entries.len() {
        let mut changed = false;
        for (i, e) in entries.iter().enumerate().skip(skip).rev() {
            let d = 1 + e
                .children
                .iter()
                .filter_map(|c| entry(*c))
                .map(|c| depth.get(c).copied().unwrap_or(0))
                .max()
                .unwrap_or(0);
            if let Some(slot) = depth.get_mut(i) {
                if *slot != d {
                    *slot = d;
                    changed = true;
                }
            }
        }
        if !changed {
            break;
        }
    }
    depth
}

/// The levels of a DAG's nodes for the k-ary tables: its tested variables in path order and
/// each node's rank in it.
struct Levels {
    /// The tested variables, level by level ([`path_order`]).
    vars: Vec<u32>,
    /// The level of each node.
    level: Vec<u32>,
}

impl Levels {
    fn of(dag: &Dag) -> Self {
        let vars = path_order(dag);
        let rank: HashMap<u32, u32> = vars
            .iter()
            .enumerate()
            .map(|(q, v)| (*v, q as u32))
            .collect();
        let level = dag
            .nodes
            .iter()
            .map(|n| rank.get(&n.var.0).copied().unwrap_or(0))
            .collect();
        Levels { vars, level }
    }

    /// `r`, or false when it does not point below node `here` (a malformed DAG).
    fn fix(r: NodeRef, here: usize) -> NodeRef {
        match r {
            NodeRef::Node(i) if i as usize >= here => NodeRef::False,
            r => r,
        }
    }

    /// The node reached from `from` when the bits of the window of `k` levels from `p` on
    /// are `idx` (nodes inside the window are decided; one outside it, above or below, ends
    /// the walk).
    fn follow(&self, dag: &Dag, from: NodeRef, p: u32, k: u32, idx: u32) -> NodeRef {
        let mut x = from;
        while let NodeRef::Node(i) = x {
            let (Some(n), Some(&q)) = (dag.nodes.get(i as usize), self.level.get(i as usize))
            else {
                return NodeRef::False;
            };
            if q < p || q >= p + k {
                break;
            }
            let c = if (idx >> (q - p)) & 1 == 1 {
                n.hi
            } else {
                n.lo
            };
            x = Self::fix(c, i as usize);
        }
        x
    }
}

impl BlockTable {
    /// Build the table of every root of `dag` with `k` variables per step (clamped to
    /// 1..=[`MAX_BLOCK_VARS`]). Links that do not point to an earlier node (a malformed DAG)
    /// are the constant false, as in [`CompiledDag::from_dag`]. The DAG need not be ordered:
    /// a node above its window starts an entry of its own.
    pub fn new(dag: &Dag, k: u32) -> Self {
        let k = k.clamp(1, MAX_BLOCK_VARS);
        let lv = Levels::of(dag);
        let fix = Levels::fix;
        // The node reached from `start` when the window's bits are `idx`.
        let follow = |start: u32, idx: u32| -> NodeRef {
            let p = lv.level.get(start as usize).copied().unwrap_or(0);
            lv.follow(dag, NodeRef::Node(start), p, k, idx)
        };
        let width = 1u32 << k;
        let mut entry_of: HashMap<u32, u32> = HashMap::new();
        let mut order: Vec<u32> = Vec::new();
        let id = |r: NodeRef, entry_of: &mut HashMap<u32, u32>, order: &mut Vec<u32>| match r {
            NodeRef::False => 0,
            NodeRef::True => 1,
            NodeRef::Node(i) => *entry_of.entry(i).or_insert_with(|| {
                order.push(i);
                order.len() as u32 + 1
            }),
        };
        let len = dag.nodes.len();
        let roots: Vec<u32> = dag
            .roots
            .iter()
            .map(|r| id(fix(*r, len), &mut entry_of, &mut order))
            .collect();
        let mut entries = vec![
            BlockEntry {
                start: 0,
                children: vec![0; width as usize],
            },
            BlockEntry {
                start: 0,
                children: vec![1; width as usize],
            },
        ];
        let mut next = 0;
        while let Some(&node) = order.get(next) {
            next += 1;
            let children = (0..width)
                .map(|idx| id(follow(node, idx), &mut entry_of, &mut order))
                .collect();
            entries.push(BlockEntry {
                start: lv.level.get(node as usize).copied().unwrap_or(0),
                children,
            });
        }
        BlockTable {
            k,
            levels: lv.vars.into_iter().map(Var).collect(),
            entries,
            roots,
        }
    }

    /// Steps of a walk from every root, summed (the longest path in entries).
    pub fn steps(&self) -> usize {
        self.depths().iter().sum()
    }

    /// Longest path in entries from each root.
    fn depths(&self) -> Vec<usize> {
        let depth = self.entry_depths();
        self.roots
            .iter()
            .map(|r| depth.get(*r as usize).copied().unwrap_or(0))
            .collect()
    }

    /// The longest path (in steps) from each entry to a terminal (0 for the constant
    /// entries 0 and 1). Children of an entry come later in breadth-first order only if
    /// the DAG is ordered, so this iterates to a fixpoint (bounded by the number of entries).
    pub fn entry_depths(&self) -> Vec<usize> {
        longest_walks(&self.entries, 2, |c| (c >= 2).then_some(c as usize))
    }

    /// Table size in child links (`entries × 2^k`).
    pub fn links(&self) -> usize {
        self.entries.len() << self.k
    }

    /// The table [`CompiledController::new`] builds for `dag`: block size from
    /// [`BLOCK_VARS`] to [`MAX_BLOCK_VARS`], the fewest steps per tick within
    /// [`TABLE_BUDGET`] links, then the smallest table (the smallest block size when none
    /// fits). Also what `hdlgen --c-lowering composed` emits.
    pub fn choose(dag: &Dag) -> Self {
        let mut best: Option<(usize, usize, BlockTable)> = None;
        for k in BLOCK_VARS..=MAX_BLOCK_VARS {
            // Entries are at most the nodes: skip sizes that cannot fit.
            if (dag.nodes.len() + 2) << k > TABLE_BUDGET.saturating_mul(4) {
                break;
            }
            let t = BlockTable::new(dag, k);
            if t.links() > TABLE_BUDGET && best.is_some() {
                continue;
            }
            let key = (t.steps(), t.links());
            if best.as_ref().is_none_or(|(s, l, _)| key < (*s, *l)) {
                best = Some((key.0, key.1, t));
            }
        }
        best.map_or_else(|| BlockTable::new(dag, BLOCK_VARS), |(_, _, t)| t)
    }

    /// Walk from entry `at` over a compact word `c` of the tested bits (bit `q` = level `q`,
    /// so at most 64 levels; levels beyond read as false). Bounded by the number of entries,
    /// so it ends even on a corrupted table (false then).
    pub fn eval_word(&self, mut at: u32, c: u64) -> bool {
        let mask = (1u64 << self.k) - 1;
        for _ in 0..=self.entries.len() {
            if at < 2 {
                return at == 1;
            }
            let Some(e) = self.entries.get(at as usize) else {
                return false;
            };
            let idx = if e.start < 64 {
                ((c >> e.start) & mask) as usize
            } else {
                0
            };
            at = e.children.get(idx).copied().unwrap_or(0);
        }
        false
    }

    /// The truth-table form of a composed controller's table ([`CompiledController`] uses it
    /// for ticks; `hdlgen --c-lowering composed` emits it): bit `i << levels | c` is root `i`
    /// under the compact word `c` of the tested bits (bit `q` = level `q`). Only valid when
    /// the roots read no output of the table (composed). None over [`TRUTH_LEVELS`] levels
    /// or [`TRUTH_BITS`] bits.
    pub fn truth_table(&self) -> Option<Vec<u64>> {
        let l = self.levels.len();
        if l > TRUTH_LEVELS || self.roots.len() << l > TRUTH_BITS {
            return None;
        }
        let mut truth = vec![0u64; (self.roots.len() << l).div_ceil(64)];
        for (i, r) in self.roots.iter().enumerate() {
            for c in 0..1u64 << l {
                if self.eval_word(*r, c) {
                    let bit = (i << l) | c as usize;
                    if let Some(w) = truth.get_mut(bit >> 6) {
                        *w |= 1 << (bit & 63);
                    }
                }
            }
        }
        Some(truth)
    }
}

mod vector;
pub use vector::VectorTable;

/// Low bits of a [`Flat`] link: the start level of the entry it points to.
const START_BITS: u32 = 8;
/// At most this many levels (a start must fit [`START_BITS`]).
const MAX_LEVELS: usize = 1 << START_BITS;
/// Compact words: up to 64 levels in one word, else word `j` holds levels `32j..32j + 64`
/// (so a window never crosses a word).
const MAX_WORDS: usize = MAX_LEVELS / 32;

/// One copy of a run of assignment bits into the compact words.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
struct Move {
    src: u32,
    src_shift: u32,
    mask: u64,
    dst: u32,
    dst_shift: u32,
}

/// One output of a [`Flat`] walk.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
struct Out {
    /// The controllable variable written.
    var: u32,
    /// The link of its root entry.
    root: u32,
    /// Its bit in the single compact word when a later walk tests it (feedback), else 0.
    cmask: u64,
}

/// The outputs of a [`Flat`] that live in one word of the assignment: a truth-table row is
/// spread into a register and written with one read-modify-write (a chain of single-bit
/// writes to one word costs a store-forwarding round trip each: 20 of `uav_mutex`'s 29 ns
/// per tick).
#[derive(Clone, Debug, PartialEq, Eq)]
struct Deposit {
    /// The assignment word.
    word: u32,
    /// Its bits that are outputs.
    mask: u64,
    /// Runs of outputs in it: `(i, sh, mask)` moves row bits `i..` (output `i` at row bit
    /// `i`) to word bits `sh..` (`mask`: as many ones as the run is long). Consecutive
    /// outputs of consecutive variables (a multi-bit controllable variable, with the rows
    /// in variable order as [`Flat::vector`] builds them) are one run: one shift and mask.
    bits: Vec<(u32, u32, u64)>,
}

impl Deposit {
    /// Outputs (assignment variables, output `i` at bit `i` of a row) grouped by
    /// assignment word, in order of first appearance.
    fn of(vars: impl Iterator<Item = u32>) -> Vec<Deposit> {
        let mut deps: Vec<Deposit> = Vec::new();
        for (i, var) in vars.enumerate() {
            let word = var >> 6;
            let at = match deps.iter().position(|d| d.word == word) {
                Some(at) => at,
                None => {
                    deps.push(Deposit {
                        word,
                        mask: 0,
                        bits: Vec::new(),
                    });
                    deps.len() - 1
                }
            };
            if let Some(d) = deps.get_mut(at) {
                d.mask |= 1u64 << (var & 63);
                let (i, sh) = (i as u32, var & 63);
                match d.bits.last_mut() {
                    Some((ri, rsh, m))
                        if *m < u32::MAX as u64
                            && i.checked_sub(*ri) == Some(m.count_ones())
                            && sh.checked_sub(*rsh) == Some(m.count_ones()) =>
                    {
                        *m = (*m << 1) | 1;
                    }
                    _ => d.bits.push((i, sh, 1)),
                }
            }
        }
        deps
    }
}

/// Assignment bits per lookup of the single-word gather.
const GATHER_BITS: u32 = 8;
/// Entries of one gather lookup table.
const GATHER_VALUES: usize = 1 << GATHER_BITS;

/// The single-word gather of `levels` (at most 64) into a compact word (bit `q` = level
/// `q`): per assignment byte that holds one of them, its (word, shift) and the compact bits
/// of each of its 256 values.
fn byte_gather(levels: &[Var]) -> (Vec<(u32, u32)>, Vec<[u64; GATHER_VALUES]>) {
    let mut bytes: Vec<(u32, u32)> = Vec::new();
    let mut lut: Vec<[u64; GATHER_VALUES]> = Vec::new();
    for (q, v) in levels.iter().enumerate().take(64) {
        let key = (v.0 >> 6, (v.0 & 63) & !(GATHER_BITS - 1));
        let i = match bytes.iter().position(|n| *n == key) {
            Some(i) => i,
            None => {
                bytes.push(key);
                lut.push([0; GATHER_VALUES]);
                bytes.len() - 1
            }
        };
        if let Some(row) = lut.get_mut(i) {
            for (x, slot) in row.iter_mut().enumerate() {
                if (x >> (v.0 & (GATHER_BITS - 1))) & 1 == 1 {
                    *slot |= 1u64 << q;
                }
            }
        }
    }
    (bytes, lut)
}

/// One walk of the vector form of a [`Flat`]: every output of one independent part of the
/// composed controller ([`VectorTable`], laid out by [`VectorTable::flat_links`] in
/// [`Flat::links`]).
#[derive(Clone, Debug, PartialEq, Eq)]
struct Sweep {
    /// The link the walk starts from.
    root: u32,
    /// Links from this one on are entries; below it, terminals (their row is
    /// `links[link >> START_BITS]`).
    end: u32,
    /// The window mask (`2^k - 1`).
    mask: u64,
    /// The part's outputs by assignment word (bit `i` of a row is output `i`).
    deposits: Vec<Deposit>,
}

/// A [`BlockTable`] flattened for evaluation: link = `entry << (START_BITS + k) | start`,
/// so `link >> START_BITS` indexes the entry's first child and the low bits say where its
/// window is; no other load per step.
#[derive(Clone, Debug, PartialEq, Eq, Default)]
struct Flat {
    k: u32,
    links: Vec<u32>,
    outs: Vec<Out>,
    /// One compact word (≤ 64 levels) or overlapping words.
    single: bool,
    /// Multi-word gather: runs of bits.
    moves: Vec<Move>,
    /// Single-word gather: per assignment byte that holds a tested bit, its (word, shift)
    /// and the compact bits of each of its 256 values.
    bytes: Vec<(u32, u32)>,
    lut: Vec<[u64; GATHER_VALUES]>,
    /// Multi-word feedback: per output (in evaluation order) its (word, bit) positions in
    /// the compact words, when a later walk tests it.
    updates: Vec<Vec<(u32, u32)>>,
    /// Truth-table form (composed, at most [`TRUTH_LEVELS`] levels and 16 outputs): bit `i`
    /// of row `c` is output `i` under compact word `c`; one load per tick, no walk. Empty
    /// otherwise.
    rows: Vec<u16>,
    /// The outputs grouped by assignment word, for the truth-table form (empty otherwise).
    deposits: Vec<Deposit>,
    /// Vector form (composed, one compact word): one walk per independent part yields all
    /// of its outputs. Empty otherwise.
    sweeps: Vec<Sweep>,
    /// Steps of the vector form's walks, summed (their longest paths).
    sweep_steps: usize,
    levels: u32,
    /// Single word: some output is fed back into the compact word (an output's `cmask`
    /// is set). When none is (composed), the walks of a tick are independent and run
    /// without the update, so none waits for an earlier one's last load.
    feedback: bool,
}

/// Composed controllers over at most this many tested variables (and with at most 16
/// outputs) are evaluated as truth tables (one 16-bit row per value of the tested bits), if
/// [`BlockTable::truth_table`] takes at most [`TRUTH_BITS`] bits.
pub const TRUTH_LEVELS: usize = 16;
/// The most bits (outputs × 2^levels) of a truth table: 2^21 = 256 KB.
pub const TRUTH_BITS: usize = 1 << 21;

impl Flat {
    /// None when the table does not fit the link format (over 256 levels or too many
    /// entries); the caller falls back to the binary walk. `composed`: the roots read only
    /// the assignment as it was before the tick (every earlier output substituted in), so
    /// no output is written back into the compact words; otherwise an output is written
    /// back when a walk after it tests it.
    fn new(t: &BlockTable, outputs: &[u32], composed: bool) -> Option<Self> {
        let k = t.k;
        let shift = START_BITS + k;
        if t.levels.len() > MAX_LEVELS || t.entries.len() >= (1usize << (32 - shift)) {
            return None;
        }
        let link = |e: u32| -> u32 {
            let start = t.entries.get(e as usize).map_or(0, |x| x.start);
            (e << shift) | start
        };
        let mut links = Vec::with_capacity(t.links());
        for e in &t.entries {
            links.extend(e.children.iter().map(|c| link(*c)));
        }
        let single = t.levels.len() <= 64;
        // Where level q goes: (word, bit).
        let places = |q: u32| -> Vec<(u32, u32)> {
            if single {
                vec![(0, q)]
            } else {
                let j = q >> 5;
                let mut v = vec![(j, q & 31)];
                if j > 0 {
                    v.push((j - 1, (q & 31) + 32));
                }
                v
            }
        };
        // Levels some walk after output `i` really tests (the entry's children differ
        // with the bit), so `i` must be written back before it.
        let tested_after = if composed {
            vec![Vec::new(); outputs.len()]
        } else {
            let tested = tested_levels(t);
            let mut after = vec![Vec::new(); outputs.len()];
            let mut acc: Vec<bool> = vec![false; t.levels.len()];
            for i in (0..outputs.len()).rev() {
                if let Some(slot) = after.get_mut(i) {
                    *slot = acc.clone();
                }
                if let Some(r) = t.roots.get(i) {
                    for (q, b) in tested.reach(*r).iter().enumerate() {
                        if *b {
                            if let Some(a) = acc.get_mut(q) {
                                *a = true;
                            }
                        }
                    }
                }
            }
            after
        };
        let level_of = |o: u32| t.levels.iter().position(|v| v.0 == o);
        let fed = |i: usize, q: usize| {
            tested_after
                .get(i)
                .and_then(|a| a.get(q))
                .copied()
                .unwrap_or(false)
        };
        let outs: Vec<Out> = outputs
            .iter()
            .zip(&t.roots)
            .enumerate()
            .map(|(i, (o, r))| Out {
                var: *o,
                root: link(*r),
                cmask: match level_of(*o) {
                    Some(q) if single && fed(i, q) => 1u64 << q,
                    _ => 0,
                },
            })
            .collect();
        let updates = outputs
            .iter()
            .enumerate()
            .map(|(i, o)| match level_of(*o) {
                Some(q) if !single && fed(i, q) => places(q as u32),
                _ => Vec::new(),
            })
            .collect();
        let mut moves: Vec<Move> = Vec::new();
        let mut bytes: Vec<(u32, u32)> = Vec::new();
        let mut lut: Vec<[u64; GATHER_VALUES]> = Vec::new();
        if single {
            (bytes, lut) = byte_gather(&t.levels);
        } else {
            // Runs of consecutive variables going to consecutive bits of one word.
            let mut runs: Vec<(u32, u32, u32, u32)> = Vec::new(); // (var, word, bit, len)
            for (q, v) in t.levels.iter().enumerate() {
                for (w, b) in places(q as u32) {
                    match runs.iter_mut().find(|r| {
                        r.1 == w && r.0 + r.3 == v.0 && r.2 + r.3 == b && (r.0 >> 6) == (v.0 >> 6)
                    }) {
                        Some(r) => r.3 += 1,
                        None => runs.push((v.0, w, b, 1)),
                    }
                }
            }
            for (v, w, b, len) in runs {
                moves.push(Move {
                    src: v >> 6,
                    src_shift: v & 63,
                    mask: if len >= 64 {
                        u64::MAX
                    } else {
                        (1u64 << len) - 1
                    },
                    dst: w,
                    dst_shift: b,
                });
            }
        }
        let mut flat = Flat {
            k,
            links,
            outs,
            single,
            moves,
            bytes,
            lut,
            updates,
            rows: Vec::new(),
            deposits: Vec::new(),
            sweeps: Vec::new(),
            sweep_steps: 0,
            levels: t.levels.len() as u32,
            feedback: false,
        };
        flat.feedback = flat.outs.iter().any(|o| o.cmask != 0);
        if composed {
            // Rows of 16 bits: a controller with more outputs walks its table.
            if let Some(truth) = (flat.outs.len() <= 16).then(|| t.truth_table()).flatten() {
                let l = flat.levels;
                let bit = |b: usize| truth.get(b >> 6).is_some_and(|w| (w >> (b & 63)) & 1 == 1);
                // Row bit `j` is output `order[j]`, in variable order, so a multi-bit
                // variable's bits are one run ([`Deposit`]).
                let mut order: Vec<usize> = (0..flat.outs.len()).collect();
                order.sort_by_key(|&i| flat.outs.get(i).map(|o| o.var));
                flat.rows = (0..1usize << l)
                    .map(|c| {
                        order
                            .iter()
                            .enumerate()
                            .filter(|(_, i)| bit((**i << l) | c))
                            .fold(0u16, |r, (j, _)| r | (1 << j))
                    })
                    .collect();
                flat.deposits = Deposit::of(
                    order
                        .iter()
                        .filter_map(|&i| flat.outs.get(i))
                        .map(|o| o.var),
                );
            }
        }
        Some(flat)
    }

    /// The vector form of a composed controller whose DAG is `dag` (root `i` is output
    /// variable `outputs[i]`): one [`VectorTable`] per independent part (`k` variables per
    /// step, or chosen by [`VectorTable::choose`]), all within `budget` links and one
    /// compact word (the parts' levels side by side, at most 64). None when it does not fit.
    fn vector(dag: &Dag, outputs: &[u32], k: Option<u32>, budget: usize) -> Option<Self> {
        let mut levels: Vec<Var> = Vec::new();
        let mut links: Vec<u32> = Vec::new();
        let mut sweeps = Vec::new();
        let mut sweep_steps = 0;
        let mut consts: Vec<(u32, bool)> = Vec::new();
        for (r, v) in dag.roots.iter().zip(outputs) {
            match r {
                NodeRef::False => consts.push((*v, false)),
                NodeRef::True => consts.push((*v, true)),
                NodeRef::Node(_) => {}
            }
        }
        for mut part in dag.independent_parts()? {
            // Rows in variable order, so the bits of a multi-bit variable are one run of a
            // row ([`Deposit`]); the table does not depend on the order of the roots.
            let mut order: Vec<usize> = (0..part.members.len()).collect();
            order.sort_by_key(|&j| part.members.get(j).and_then(|i| outputs.get(*i)).copied());
            let members = order
                .iter()
                .filter_map(|&j| part.members.get(j).copied())
                .collect();
            let roots = order
                .iter()
                .filter_map(|&j| part.dag.roots.get(j).copied())
                .collect();
            (part.members, part.dag.roots) = (members, roots);
            let left = budget.checked_sub(links.len())?;
            let t = match k {
                Some(k) => VectorTable::new(&part.dag, k, left)?,
                None => VectorTable::choose(&part.dag, left)?,
            };
            if t.flat_len() > left || levels.len() + t.levels.len() > 64 {
                return None;
            }
            let base = u32::try_from(links.len()).ok()?;
            let offset = levels.len() as u32;
            let root = t.flat_root(base, offset)?;
            links.extend(t.flat_links(base, offset)?);
            levels.extend(t.levels.iter().copied());
            sweep_steps += t.steps();
            let vars: Vec<u32> = part
                .members
                .iter()
                .map(|i| outputs.get(*i).copied())
                .collect::<Option<_>>()?;
            sweeps.push(Sweep {
                root,
                end: base.checked_add(t.rows.len() as u32)? << START_BITS,
                mask: (1u64 << t.k) - 1,
                deposits: Deposit::of(vars.into_iter()),
            });
        }
        // Constant outputs: a part of their own, a terminal root.
        if !consts.is_empty() {
            let base = u32::try_from(links.len()).ok()?;
            let row = consts
                .iter()
                .enumerate()
                .filter(|(_, (_, b))| *b)
                .fold(0u32, |r, (i, _)| r | (1 << i));
            links.push(row);
            sweeps.push(Sweep {
                root: base << START_BITS,
                end: (base + 1) << START_BITS,
                mask: 0,
                deposits: Deposit::of(consts.iter().map(|(v, _)| *v)),
            });
        }
        let (bytes, lut) = byte_gather(&levels);
        Some(Flat {
            k: 0,
            links,
            outs: Vec::new(),
            single: true,
            moves: Vec::new(),
            bytes,
            lut,
            updates: Vec::new(),
            rows: Vec::new(),
            deposits: Vec::new(),
            sweeps,
            sweep_steps,
            levels: levels.len() as u32,
            feedback: false,
        })
    }

    #[inline]
    fn apply(&self, a: &mut Packed) {
        if self.single {
            return self.apply1(a);
        }
        let mut c = [0u64; MAX_WORDS];
        for m in &self.moves {
            let w = a.words.get(m.src as usize).copied().unwrap_or(0);
            c[m.dst as usize % MAX_WORDS] |= ((w >> m.src_shift) & m.mask) << m.dst_shift;
        }
        let term = 2u32 << (START_BITS + self.k);
        let one = 1u32 << (START_BITS + self.k);
        let mask = (1u64 << self.k) - 1;
        for (o, up) in self.outs.iter().zip(&self.updates) {
            let mut at = o.root;
            while at >= term {
                let p = at & (MAX_LEVELS as u32 - 1);
                let w = c[(p >> 5) as usize % MAX_WORDS];
                let idx = ((w >> (p & 31)) & mask) as usize;
                at = self
                    .links
                    .get((at >> START_BITS) as usize + idx)
                    .copied()
                    .unwrap_or(0);
            }
            let b = at >= one;
            a.set(Var(o.var), b);
            for (w, bit) in up {
                let slot = &mut c[*w as usize % MAX_WORDS];
                *slot = (*slot & !(1u64 << bit)) | (u64::from(b) << bit);
            }
        }
    }

    /// [`Flat::apply`] with one compact word (kept in a register).
    #[inline]
    fn apply1(&self, a: &mut Packed) {
        let mut c = 0u64;
        for ((w, sh), t) in self.bytes.iter().zip(&self.lut) {
            let x = a.words.get(*w as usize).copied().unwrap_or(0);
            c |= t[((x >> sh) & (GATHER_VALUES as u64 - 1)) as usize];
        }
        if !self.rows.is_empty() {
            let r = u64::from(self.rows.get(c as usize).copied().unwrap_or(0));
            Self::deposit(&self.deposits, a, r);
            return;
        }
        if !self.sweeps.is_empty() {
            for w in &self.sweeps {
                let mut at = w.root;
                while at >= w.end {
                    let idx = ((c >> (at & 63)) & w.mask) as usize;
                    at = self
                        .links
                        .get((at >> START_BITS) as usize + idx)
                        .copied()
                        .unwrap_or(0);
                }
                let row = self
                    .links
                    .get((at >> START_BITS) as usize)
                    .copied()
                    .unwrap_or(0);
                Self::deposit(&w.deposits, a, u64::from(row));
            }
            return;
        }
        let one = 1u32 << (START_BITS + self.k);
        // (Measured: a fixed-length walk of each root's depth, terminals looping to
        // themselves, and collecting the outputs of a word before one write were slower.)
        if !self.feedback {
            // `c` stays as gathered: the next walk's first load does not depend on this
            // walk's result (with the update below it would, even with a zero mask).
            // (Measured: advancing up to 8 walks together, one step each per round, was
            // no faster.)
            // (Measured: depositing the walks' results a word at a time, as the truth
            // table does, was 6 % slower on `uav_attitude`.)
            for o in &self.outs {
                a.set(Var(o.var), self.walk1(o.root, c) >= one);
            }
            return;
        }
        for o in &self.outs {
            let b = self.walk1(o.root, c) >= one;
            a.set(Var(o.var), b);
            c = (c & !o.cmask) | (o.cmask & u64::from(b).wrapping_neg());
        }
    }

    /// Write every output from a truth-table row (bit `i` = output `i`), one assignment word
    /// at a time.
    #[inline(always)]
    fn deposit(deposits: &[Deposit], a: &mut Packed, row: u64) {
        for d in deposits {
            let mut v = 0u64;
            for &(i, sh, m) in &d.bits {
                v |= ((row >> i) & m) << sh;
            }
            if let Some(w) = a.words.get_mut(d.word as usize) {
                *w = (*w & !d.mask) | v;
            }
        }
    }

    /// The terminal link a single-word walk from link `at` reaches under compact word `c`.
    #[inline(always)]
    fn walk1(&self, mut at: u32, c: u64) -> u32 {
        let term = 2u32 << (START_BITS + self.k);
        let mask = (1u64 << self.k) - 1;
        while at >= term {
            let idx = ((c >> (at & 63)) & mask) as usize;
            at = self
                .links
                .get((at >> START_BITS) as usize + idx)
                .copied()
                .unwrap_or(0);
        }
        at
    }
}

/// Per entry, the levels of its window its children really depend on.
struct Tested<'a> {
    t: &'a BlockTable,
    bits: Vec<u64>,
}

fn tested_levels(t: &BlockTable) -> Tested<'_> {
    let bits = t
        .entries
        .iter()
        .map(|e| {
            let mut m = 0u64;
            for j in 0..t.k {
                let f = 1usize << j;
                if e.children
                    .iter()
                    .enumerate()
                    .any(|(i, c)| e.children.get(i ^ f).is_some_and(|d| d != c))
                {
                    m |= 1 << j;
                }
            }
            m
        })
        .collect();
    Tested { t, bits }
}

impl Tested<'_> {
    /// The levels tested by the entries reachable from `root`.
    fn reach(&self, root: u32) -> Vec<bool> {
        let mut out = vec![false; self.t.levels.len()];
        let mut seen = vec![false; self.t.entries.len()];
        let mut stack = vec![root];
        while let Some(x) = stack.pop() {
            match seen.get_mut(x as usize) {
                Some(s) if !*s => *s = true,
                _ => continue,
            }
            let (Some(e), Some(m)) = (self.t.entries.get(x as usize), self.bits.get(x as usize))
            else {
                continue;
            };
            for j in 0..self.t.k {
                if (m >> j) & 1 == 1 {
                    if let Some(o) = out.get_mut((e.start + j) as usize) {
                        *o = true;
                    }
                }
            }
            stack.extend(e.children.iter().copied());
        }
        out
    }
}

/// A triangulated [`Controller`] compiled for fast software evaluation: one shared node
/// array, one root per controllable bit, evaluated in triangulation order, through a
/// [`BlockTable`] (the binary node walk when the table does not fit its link format, or
/// with one variable per step).
///
/// The table is built from the controller with every earlier controllable bit substituted
/// into the later ones ([`Engine::compose`]), when that does not grow the diagrams more than
/// [`COMPOSE_GROWTH`] times: then each walk reads only the assignment as it was before the
/// tick, so the walks of a tick are independent of each other (the processor overlaps them)
/// and nothing is written back between them. [`CompiledController::new`] chooses the block
/// size per controller: from [`BLOCK_VARS`] to [`MAX_BLOCK_VARS`], the fewest steps per
/// tick within [`TABLE_BUDGET`] links, then the smallest table.
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct CompiledController {
    dag: CompiledDag,
    outputs: Vec<u32>,
    table: BlockTable,
    composed: bool,
    flat: Option<Flat>,
}

/// The composed table of a [`CompiledController`] is used when its DAG has at most this
/// many times the nodes of the controller's own (plus 1,024).
pub const COMPOSE_GROWTH: usize = 4;

/// The most links (4 bytes each) [`CompiledController::new`] spends on a table: 2^21 = 8 MB.
pub const TABLE_BUDGET: usize = 1 << 21;

/// The most links the vector form may take where the block table takes `block_links`:
/// twice as many, at least 2^16, at most [`TABLE_BUDGET`]. The product of the outputs'
/// diagrams stays near the shared DAG's size for controllers (collab3's manager: 1.8 times
/// the block table at 8 bits per step), but explodes for next-state functions, whose rows
/// are about the states (`hdlgen --style seq`: 265,208 rows for 18 state bits).
///
/// ```
/// assert_eq!(synth::vector_budget(1_000), 1 << 16);
/// assert_eq!(synth::vector_budget(100_000), 200_000);
/// assert_eq!(synth::vector_budget(usize::MAX), synth::TABLE_BUDGET);
/// ```
pub fn vector_budget(block_links: usize) -> usize {
    block_links.saturating_mul(2).clamp(1 << 16, TABLE_BUDGET)
}

/// The controller with every earlier output substituted into the later ones, as one DAG;
/// None when the engine runs out of budget or the diagrams grow too much.
fn composed_dag<E: Engine>(ctl: &Controller<E>, engine: &E, base: usize) -> Option<Dag> {
    let mut subst: Vec<(Var, E::Bdd)> = Vec::with_capacity(ctl.funcs.len());
    let limit = base.saturating_mul(COMPOSE_GROWTH).saturating_add(1024);
    let mut total = 0usize;
    for (v, f) in &ctl.funcs {
        let g = if subst.is_empty() {
            f.clone()
        } else {
            engine.compose(f, &subst).ok()?
        };
        total = total.saturating_add(engine.node_count(&g));
        if total > limit {
            return None;
        }
        subst.push((*v, g));
    }
    let roots: Vec<E::Bdd> = subst.into_iter().map(|(_, g)| g).collect();
    let dag = engine.to_dag(&roots);
    (dag.nodes.len() <= limit).then_some(dag)
}

impl CompiledController {
    /// Compile `ctl`, whose diagrams live in `engine`, with the block size chosen for it
    /// (see the type's documentation).
    pub fn new<E: Engine>(ctl: &Controller<E>, engine: &E) -> Self {
        Self::build(ctl, engine, None, true)
    }

    /// Compile with `k` variables per step (1 = the binary node walk; clamped to
    /// [`MAX_BLOCK_VARS`]).
    pub fn with_block_vars<E: Engine>(ctl: &Controller<E>, engine: &E, k: u32) -> Self {
        Self::build(ctl, engine, Some(k), true)
    }

    /// Compile with `k` variables per step (None: chosen as by [`CompiledController::new`]),
    /// from the composed controller when `compose` (and the composition stays within
    /// [`COMPOSE_GROWTH`]) or else from the controller as triangulated, whose walks read
    /// the outputs computed before them (for tests and measurements of both forms).
    pub fn with_form<E: Engine>(
        ctl: &Controller<E>,
        engine: &E,
        k: Option<u32>,
        compose: bool,
    ) -> Self {
        Self::build(ctl, engine, k, compose)
    }

    /// Compile the composed controller in the vector form (one walk per independent part
    /// of the outputs yields all of them, [`VectorTable`]) with `k` variables per step (None:
    /// chosen by [`VectorTable::choose`]), even where [`CompiledController::new`] would
    /// take a truth table; the form of [`CompiledController::new`] when the composition or
    /// the vector tables do not fit ([`CompiledController::uses_vector`] says which).
    pub fn with_vector<E: Engine>(ctl: &Controller<E>, engine: &E, k: Option<u32>) -> Self {
        Self::build_form(ctl, engine, k, true, true)
    }

    fn build<E: Engine>(ctl: &Controller<E>, engine: &E, k: Option<u32>, compose: bool) -> Self {
        Self::build_form(ctl, engine, k, compose, false)
    }

    fn build_form<E: Engine>(
        ctl: &Controller<E>,
        engine: &E,
        k: Option<u32>,
        compose: bool,
        vector: bool,
    ) -> Self {
        let roots: Vec<E::Bdd> = ctl.funcs.iter().map(|(_, f)| f.clone()).collect();
        let dag = engine.to_dag(&roots);
        let outputs: Vec<u32> = ctl.funcs.iter().map(|(v, _)| v.0).collect();
        let mut out = CompiledController {
            dag: CompiledDag::from_dag(&dag),
            outputs,
            table: BlockTable::default(),
            composed: false,
            flat: None,
        };
        if k == Some(1) || k == Some(0) {
            return out;
        }
        let composed = compose
            .then(|| composed_dag(ctl, engine, dag.nodes.len()))
            .flatten();
        out.composed = composed.is_some();
        let tdag = composed.as_ref().unwrap_or(&dag);
        // The table follows the DAG's own paths, so it is built in the order sifting finds
        // for these functions alone (the game's order serves the fixpoints, not the
        // controller: `uav_altitude` 23,436 -> 9,413 nodes); the smaller DAG wins.
        // Only for tables gathered into one word (at most 64 tested variables): sifting
        // costs about vars × nodes per pass (110 variables: over a second a DAG).
        let tested: std::collections::HashSet<u32> = tdag.nodes.iter().map(|n| n.var.0).collect();
        let sifted = (tested.len() <= 64)
            .then(|| tdag.sifted(*engine.budget()).ok())
            .flatten();
        let tdag = sifted.as_ref().unwrap_or(tdag);
        out.table = match k {
            Some(k) => BlockTable::new(tdag, k),
            None => BlockTable::choose(tdag),
        };
        out.flat = Flat::new(&out.table, &out.outputs, out.composed);
        // The vector form, when composed, the block size is left to us and it is not a truth
        // table (one load wins over any walk), or when asked for.
        let truth = out.flat.as_ref().is_some_and(|f| !f.rows.is_empty());
        if out.composed && (vector || (k.is_none() && !truth)) {
            let budget = vector_budget(out.table.links());
            if let Some(f) = Flat::vector(tdag, &out.outputs, k.filter(|_| vector), budget) {
                out.flat = Some(f);
            }
        }
        out
    }

    /// The same controller evaluated through `table` instead (which must compute the same
    /// functions in the same form as [`CompiledController::table`], one root per output:
    /// composed or not, see [`CompiledController::is_composed`]; for mutation tests of the
    /// table form).
    pub fn with_table(mut self, table: BlockTable) -> Self {
        self.flat = Flat::new(&table, &self.outputs, self.composed);
        self.table = table;
        self
    }

    /// The block table (empty when the binary walk is used).
    pub fn table(&self) -> &BlockTable {
        &self.table
    }

    /// True when the table's roots are the composed functions (every earlier output
    /// substituted into the later ones), false when a walk reads the outputs computed
    /// before it.
    pub fn is_composed(&self) -> bool {
        self.composed
    }

    /// True when ticks walk the block table or the vector tables (else the binary node
    /// walk).
    pub fn uses_table(&self) -> bool {
        self.flat.is_some()
    }

    /// True when ticks take the vector form: one walk of a [`VectorTable`] per independent
    /// part of the composed controller.
    pub fn uses_vector(&self) -> bool {
        self.flat.as_ref().is_some_and(|f| !f.sweeps.is_empty())
    }

    /// One tick: read state and input bits of `a`, write every controllable bit, in order
    /// (later bits may read earlier ones). Same contract as [`Controller::apply`].
    #[inline]
    pub fn apply(&self, a: &mut Packed) {
        if let Some(f) = &self.flat {
            f.apply(a);
            return;
        }
        for (v, r) in self.outputs.iter().zip(&self.dag.roots) {
            let b = self.dag.eval_link(*r, a);
            a.set(Var(*v), b);
        }
    }

    /// The same on a `bool` slice (packs and unpacks; allocates, for tests and tools).
    pub fn apply_bools(&self, a: &mut [bool]) {
        let mut p = Packed::from_bools(a);
        self.apply(&mut p);
        for v in &self.outputs {
            if let Some(x) = a.get_mut(*v as usize) {
                *x = p.get(Var(*v));
            }
        }
    }

    /// The controllable variables, in evaluation order.
    pub fn outputs(&self) -> impl Iterator<Item = Var> + '_ {
        self.outputs.iter().map(|v| Var(*v))
    }

    /// Number of shared decision nodes (of the controller's own diagrams).
    pub fn node_count(&self) -> usize {
        self.dag.len()
    }

    /// Steps of one tick's binary walks: the sum over the controllable bits of the depth
    /// (longest path) of their BDDs.
    pub fn walk_steps(&self) -> usize {
        let mut depth: Vec<usize> = Vec::with_capacity(self.dag.nodes.len());
        let d = |l: Link, depth: &[usize]| {
            l.0.checked_sub(2)
                .and_then(|i| depth.get(i as usize))
                .copied()
                .unwrap_or(0)
        };
        for n in &self.dag.nodes {
            let here = 1 + d(n.lo, &depth).max(d(n.hi, &depth));
            depth.push(here);
        }
        self.dag.roots.iter().map(|r| d(*r, &depth)).sum()
    }

    /// Steps of one tick through the block table (at most, summed over the controllable
    /// bits); [`CompiledController::walk_steps`] when the binary walk is used.
    pub fn table_steps(&self) -> usize {
        if let Some(f) = self.flat.as_ref().filter(|f| !f.sweeps.is_empty()) {
            f.sweep_steps
        } else if self.flat.is_some() {
            self.table.steps()
        } else {
            self.walk_steps()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deposits_merge_consecutive_outputs_into_runs_and_write_what_bit_moves_would() {
        // Outputs 0..3 of a row at variables 5, 6, 7 (one run), 64 (another word), 9, 10.
        let deps = Deposit::of([5u32, 6, 7, 64, 9, 10].into_iter());
        assert_eq!(deps.len(), 2);
        assert_eq!(deps[0].bits, vec![(0, 5, 0b111), (4, 9, 0b11)]);
        assert_eq!(deps[1].bits, vec![(3, 0, 1)]);
        // Out of order: no run.
        let back = Deposit::of([7u32, 6].into_iter());
        assert_eq!(back[0].bits, vec![(0, 7, 1), (1, 6, 1)]);
        // Every row, against one bit at a time, over a word that already holds ones.
        let vars = [5u32, 6, 7, 64, 9, 10, 63, 0];
        let deps = Deposit::of(vars.into_iter());
        for row in 0..256u64 {
            let mut a = Packed {
                words: vec![u64::MAX, u64::MAX],
            };
            Flat::deposit(&deps, &mut a, row);
            for (i, v) in vars.iter().enumerate() {
                let got = (a.words[(v >> 6) as usize] >> (v & 63)) & 1;
                assert_eq!(got, (row >> i) & 1, "row {row:08b}, output {i}");
            }
            // Bits that are no output are left alone.
            assert_eq!(a.words[0] | deps[0].mask, u64::MAX);
        }
    }
}
