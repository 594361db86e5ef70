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
        self.words.clone_from(&source.words);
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

/// Tested variables a [`BlockTable`] step consumes in [`CompiledController`] (chosen by
/// measurement: README "Cosimulation", docs/cosim.md).
pub const BLOCK_VARS: u32 = 4;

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

impl BlockTable {
    /// Build the table of every root of `dag` with `k` variables per step (clamped to
    /// 1..=[`MAX_BLOCK_VARS`]). Links that do not point to an earlier node (a malformed DAG)
    /// are the constant false, as in [`CompiledDag::from_dag`]. The DAG need not be ordered:
    /// a node above its window starts an entry of its own.
    pub fn new(dag: &Dag, k: u32) -> Self {
        let k = k.clamp(1, MAX_BLOCK_VARS);
        let mut vars: Vec<u32> = dag.nodes.iter().map(|n| n.var.0).collect();
        vars.sort_unstable();
        vars.dedup();
        let level: Vec<u32> = dag
            .nodes
            .iter()
            .map(|n| vars.binary_search(&n.var.0).unwrap_or(0) as u32)
            .collect();
        let fix = |r: NodeRef, here: usize| match r {
            NodeRef::Node(i) if i as usize >= here => NodeRef::False,
            r => r,
        };
        // The node reached from `start` when the window's bits are `idx`.
        let follow = |start: u32, idx: u32| -> NodeRef {
            let p = level.get(start as usize).copied().unwrap_or(0);
            let mut x = NodeRef::Node(start);
            while let NodeRef::Node(i) = x {
                let (Some(n), Some(&q)) = (dag.nodes.get(i as usize), level.get(i as usize)) else {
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
                x = fix(c, i as usize);
            }
            x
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
                start: level.get(node as usize).copied().unwrap_or(0),
                children,
            });
        }
        BlockTable {
            k,
            levels: vars.into_iter().map(Var).collect(),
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
        // Children of an entry come later in breadth-first order only if the DAG is ordered,
        // so iterate to a fixpoint (bounded by the number of entries).
        let mut depth = vec![0usize; self.entries.len()];
        for _ in 0..self.entries.len() {
            let mut changed = false;
            for (i, e) in self.entries.iter().enumerate().skip(2).rev() {
                let d = 1 + e
                    .children
                    .iter()
                    .map(|c| depth.get(*c as usize).copied().unwrap_or(0))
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
        self.roots
            .iter()
            .map(|r| depth.get(*r as usize).copied().unwrap_or(0))
            .collect()
    }

    /// Table size in child links (`entries × 2^k`).
    pub fn links(&self) -> usize {
        self.entries.len() << self.k
    }
}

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

/// A [`BlockTable`] flattened for evaluation: link = `entry << (START_BITS + k) | start`,
/// so `link >> START_BITS` indexes the entry's first child and the low bits say where its
/// window is; no other load per step.
#[derive(Clone, Debug, PartialEq, Eq, Default)]
struct Flat {
    k: u32,
    links: Vec<u32>,
    roots: Vec<u32>,
    /// One compact word (≤ 64 levels) or overlapping words.
    single: bool,
    /// Multi-word gather: runs of bits.
    moves: Vec<Move>,
    /// Single-word gather: per assignment nibble that holds a tested bit, its (word, shift)
    /// and the compact bits of each of its 16 values.
    nibbles: Vec<(u32, u32)>,
    lut: Vec<[u64; 16]>,

    /// Per output (in evaluation order): its (word, bit) positions in the compact words,
    /// when some entry tests it.
    updates: Vec<Vec<(u32, u32)>>,
}

impl Flat {
    /// None when the table does not fit the link format (over 256 levels or too many
    /// entries); the caller falls back to the binary walk.
    fn new(t: &BlockTable, outputs: &[u32]) -> Option<Self> {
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
        // Runs of consecutive variables going to consecutive bits of one word.
        let mut moves: Vec<Move> = Vec::new();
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
        let updates = outputs
            .iter()
            .map(|o| {
                t.levels
                    .iter()
                    .position(|v| v.0 == *o)
                    .map(|q| places(q as u32))
                    .unwrap_or_default()
            })
            .collect();
        let mut nibbles: Vec<(u32, u32)> = Vec::new();
        let mut lut: Vec<[u64; 16]> = Vec::new();
        if single {
            for (q, v) in t.levels.iter().enumerate() {
                let key = (v.0 >> 6, (v.0 & 63) & !3);
                let i = match nibbles.iter().position(|n| *n == key) {
                    Some(i) => i,
                    None => {
                        nibbles.push(key);
                        lut.push([0; 16]);
                        nibbles.len() - 1
                    }
                };
                if let Some(row) = lut.get_mut(i) {
                    for (x, slot) in row.iter_mut().enumerate() {
                        if (x >> (v.0 & 3)) & 1 == 1 {
                            *slot |= 1u64 << q;
                        }
                    }
                }
            }
            moves.clear();
        }
        Some(Flat {
            nibbles,
            lut,
            k,
            roots: t.roots.iter().map(|r| link(*r)).collect(),
            links,
            single,
            moves,
            updates,
        })
    }

    #[inline]
    fn apply(&self, outputs: &[u32], a: &mut Packed) {
        if self.single {
            return self.apply1(outputs, a);
        }
        let mut c = [0u64; MAX_WORDS];
        for m in &self.moves {
            let w = a.words.get(m.src as usize).copied().unwrap_or(0);
            c[m.dst as usize % MAX_WORDS] |= ((w >> m.src_shift) & m.mask) << m.dst_shift;
        }
        let term = 2u32 << (START_BITS + self.k);
        let one = 1u32 << (START_BITS + self.k);
        let mask = (1u64 << self.k) - 1;
        for ((v, r), up) in outputs.iter().zip(&self.roots).zip(&self.updates) {
            let mut at = *r;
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
            a.set(Var(*v), b);
            for (w, bit) in up {
                let slot = &mut c[*w as usize % MAX_WORDS];
                *slot = (*slot & !(1u64 << bit)) | (u64::from(b) << bit);
            }
        }
    }
}

impl Flat {
    /// [`Flat::apply`] with one compact word (kept in a register).
    #[inline]
    fn apply1(&self, outputs: &[u32], a: &mut Packed) {
        let mut c = 0u64;
        for ((w, sh), t) in self.nibbles.iter().zip(&self.lut) {
            let x = a.words.get(*w as usize).copied().unwrap_or(0);
            c |= t[((x >> sh) & 15) as usize];
        }
        let term = 2u32 << (START_BITS + self.k);
        let one = 1u32 << (START_BITS + self.k);
        let mask = (1u64 << self.k) - 1;
        // (A fixed-length walk of each root's depth, terminals looping to themselves, was
        // measured: no faster on uav_altitude, slower on uav_mutex, whose depths vary.)
        for ((v, r), up) in outputs.iter().zip(&self.roots).zip(&self.updates) {
            let mut at = *r;
            while at >= term {
                let idx = ((c >> (at & 63)) & mask) as usize;
                at = self
                    .links
                    .get((at >> START_BITS) as usize + idx)
                    .copied()
                    .unwrap_or(0);
            }
            let b = at >= one;
            a.set(Var(*v), b);
            for (_, bit) in up {
                c = (c & !(1u64 << bit)) | (u64::from(b) << bit);
            }
        }
    }
}

/// A triangulated [`Controller`] compiled for fast software evaluation: one shared node
/// array, one root per controllable bit, evaluated in triangulation order, through a
/// [`BlockTable`] of [`BLOCK_VARS`] variables per step (the binary node walk when the table
/// does not fit its link format, or with one variable per step).
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct CompiledController {
    dag: CompiledDag,
    outputs: Vec<u32>,
    table: BlockTable,
    flat: Option<Flat>,
}

impl CompiledController {
    /// Compile `ctl`, whose diagrams live in `engine`.
    pub fn new<E: Engine>(ctl: &Controller<E>, engine: &E) -> Self {
        Self::with_block_vars(ctl, engine, BLOCK_VARS)
    }

    /// Compile with `k` variables per step (1 = the binary node walk; clamped to
    /// [`MAX_BLOCK_VARS`]).
    pub fn with_block_vars<E: Engine>(ctl: &Controller<E>, engine: &E, k: u32) -> Self {
        let roots: Vec<E::Bdd> = ctl.funcs.iter().map(|(_, f)| f.clone()).collect();
        let dag = engine.to_dag(&roots);
        let outputs: Vec<u32> = ctl.funcs.iter().map(|(v, _)| v.0).collect();
        let table = if k > 1 {
            BlockTable::new(&dag, k)
        } else {
            BlockTable::default()
        };
        let flat = (k > 1).then(|| Flat::new(&table, &outputs)).flatten();
        CompiledController {
            dag: CompiledDag::from_dag(&dag),
            outputs,
            table,
            flat,
        }
    }

    /// The same controller evaluated through `table` instead (which must compute the same
    /// functions, one root per output; for mutation tests of the table form).
    pub fn with_table(mut self, table: BlockTable) -> Self {
        self.flat = Flat::new(&table, &self.outputs);
        self.table = table;
        self
    }

    /// The block table (empty when the binary walk is used).
    pub fn table(&self) -> &BlockTable {
        &self.table
    }

    /// True when ticks walk the block table (else the binary node walk).
    pub fn uses_table(&self) -> bool {
        self.flat.is_some()
    }

    /// One tick: read state and input bits of `a`, write every controllable bit, in order
    /// (later bits may read earlier ones). Same contract as [`Controller::apply`].
    #[inline]
    pub fn apply(&self, a: &mut Packed) {
        if let Some(f) = &self.flat {
            f.apply(&self.outputs, a);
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

    /// Number of shared decision nodes.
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
        if self.flat.is_some() {
            self.table.steps()
        } else {
            self.walk_steps()
        }
    }
}
