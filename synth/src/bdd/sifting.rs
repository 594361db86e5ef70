//! [`Engine`] on our own BDD package, with dynamic variable reordering by sifting.
//!
//! [`super::Biodivine`] and [`super::Oxidd`] keep the static order the encoder chose. On the
//! hard SYNTCOMP games none of our static orders is good enough (README, "Why the remaining
//! games stay out of reach"), and oxidd 0.13 exposes level swaps only through `unsafe` code.
//! This engine owns its node store, so it can swap adjacent levels in place (Rudell 1993):
//!
//! - nodes live in one `Vec`, addressed by small [`Id`]s (0 is false, 1 is true); every
//!   variable has its own unique table (open hashing, chains through the nodes), and one
//!   direct-mapped computed table serves all operations across calls;
//! - a handle ([`SiftingBdd`]) is a reference-counted root; garbage collection marks from
//!   the live roots, between operations only;
//! - when the store grows past a threshold *during* an operation, the operation is abandoned,
//!   garbage is collected, every variable is sifted (moved through all levels and left where
//!   the diagrams were smallest) and the operation restarts, as in CUDD. A swap rewrites the
//!   nodes of the two levels in place, so every handle keeps its function.
//!
//! There are no complement edges, so `not` builds a copy. The node limit bounds the live
//! nodes of the store (all diagrams together), as for oxidd.

use super::{Budget, Dag, DagNode, Engine, Exhausted, NodeRef, Op, Var};
use std::cell::{Cell, RefCell};
use std::collections::HashMap;
use std::rc::{Rc, Weak};

/// A node of the store: 0 is the constant false, 1 the constant true.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
struct Id(u32);

const FALSE: Id = Id(0);
const TRUE: Id = Id(1);
/// End of a unique-table chain.
const NIL: u32 = u32::MAX;
/// The variable field of the two terminals.
const TERMINAL: u32 = u32::MAX;
/// The variable field of a free slot.
const FREE: u32 = u32::MAX - 1;

/// Nodes before the first reordering (CUDD starts at about 4,000).
const FIRST_REORDER: usize = 1 << 12;
/// Nodes before the first garbage collection between operations.
const FIRST_GC: usize = 1 << 16;
/// Sifting stops moving a variable once the diagrams grew by this factor over the best,
/// in the dynamic reordering of a synthesis run: CUDD uses 1.2; here 1.05 solved the
/// SYNTCOMP suite faster (docs/engines.md, "Round 8").
const MAX_GROWTH: f64 = 1.05;
/// The same bound where sifting is the goal rather than a means (`Dag::sifted`, which
/// sifts a finished controller for the smallest circuit, sets it with
/// [`Sifting::set_max_growth`]): a sift that looks further finds smaller diagrams
/// (`collab3`'s mission controller: 16,531 nodes at 1.2, 20,380 at 1.05).
pub(crate) const THOROUGH_GROWTH: f64 = 1.2;
/// Computed-table entries (a power of two): at least `CACHE_MIN` once the store has
/// `CACHE_MIN / 4` nodes, at most `CACHE_MAX`. A fresh store starts at `CACHE_START` and the
/// table grows with the store (before an operation), so that a small game does not pay for
/// a 1.3 MB table (`aiger`'s `auto` order builds several engines per game).
const CACHE_START: usize = 1 << 11;
const CACHE_MIN: usize = 1 << 16;
const CACHE_MAX: usize = 1 << 22;

#[derive(Copy, Clone, Debug)]
struct Node {
    var: u32,
    lo: Id,
    hi: Id,
    /// Next node of the same unique-table bucket.
    next: u32,
}

/// One variable's unique table.
#[derive(Clone, Debug)]
struct Table {
    heads: Vec<u32>,
    len: usize,
}

impl Table {
    fn new() -> Self {
        Table {
            heads: vec![NIL; 8],
            len: 0,
        }
    }
}

/// A full 64-bit mix (the splitmix64 finalizer), so that the low bits used as the bucket
/// index depend on every input bit.
#[inline]
fn mix(mut x: u64) -> u64 {
    x ^= x >> 30;
    x = x.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x ^= x >> 27;
    x = x.wrapping_mul(0x94D0_49BB_1331_11EB);
    x ^ (x >> 31)
}

#[inline]
fn hash2(a: u32, b: u32) -> u64 {
    mix((u64::from(a) << 32) | u64::from(b))
}

#[inline]
fn hash4(t: u32, a: u32, b: u32, c: u32) -> u64 {
    mix(((u64::from(a) << 32) | u64::from(b))
        ^ ((u64::from(c) << 8) | u64::from(t)).rotate_left(23))
}

/// Computed-table operation tags (0 marks an empty entry).
mod tag {
    pub const ITE: u32 = 7;
    pub const NOT: u32 = 8;
    pub const EXISTS: u32 = 9;
    pub const FORALL: u32 = 10;
    pub const AND_EXISTS: u32 = 11;
    pub const SIMPLIFY: u32 = 12;
}

fn op_tag(op: Op) -> u32 {
    match op {
        Op::And => 1,
        Op::Or => 2,
        Op::Xor => 3,
        Op::Iff => 4,
        Op::Imp => 5,
        Op::AndNot => 6,
    }
}

fn commutative(op: Op) -> bool {
    matches!(op, Op::And | Op::Or | Op::Xor | Op::Iff)
}

#[derive(Copy, Clone, Debug, Default)]
struct Entry {
    tag: u32,
    a: u32,
    b: u32,
    c: u32,
    r: u32,
}

/// Why an operation stopped before its result.
#[derive(Debug)]
enum Stop {
    /// The store grew past the threshold: collect, maybe reorder, and restart.
    Grow,
    /// The budget ran out.
    Out(Exhausted),
}

type R = Result<Id, Stop>;

/// A root: what a handle points to. Garbage collection keeps every node reachable from a
/// root some handle still holds.
#[derive(Debug)]
struct Root(Id);

/// Reordering statistics, for reports.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SiftStats {
    /// Reorderings done.
    pub reorders: usize,
    /// Adjacent-level swaps done.
    pub swaps: usize,
    /// Garbage collections done.
    pub collections: usize,
}

/// The node store and everything that changes with it.
#[derive(Debug)]
struct Store {
    nodes: Vec<Node>,
    free: Vec<u32>,
    tables: Vec<Table>,
    /// Variable → level.
    level: Vec<u32>,
    /// Level → variable.
    var_at: Vec<u32>,
    num_vars: u32,
    cache: Vec<Entry>,
    /// Nodes in the unique tables (live or not yet collected), terminals excluded.
    live: usize,
    /// Interned quantification sets: flags per variable.
    cubes: HashMap<Vec<u32>, u32>,
    cube_sets: Vec<Vec<bool>>,
    roots: Vec<Weak<Root>>,
    /// Reference counts, kept only while reordering.
    rc: Vec<u32>,
    /// The interaction matrix, kept only while reordering: row `v` (`words` bits per row)
    /// marks the variables that occur together with `v` in the support of some root.
    inter: Vec<u64>,
    words: usize,
    /// Whether [`Store::mk`] may stop the running operation.
    stoppable: bool,
    /// Stop with [`Stop::Grow`] when `live` reaches this.
    stop_at: usize,
    /// Nodes created since the last time check.
    ticks: u32,
    budget: Budget,
    limit: Option<usize>,
    /// Collect garbage before the next operation once `live` passes this.
    gc_at: usize,
    /// Reorder once an operation grows `live` past this.
    reorder_at: usize,
    reorder: bool,
    /// The smallest reordering threshold.
    first_reorder: usize,
    /// Sifting's growth bound ([`MAX_GROWTH`] or [`THOROUGH_GROWTH`]).
    max_growth: f64,
    peak: usize,
    stats: SiftStats,
    /// Reused buffers of [`Store::swap`] and [`Store::dec`].
    scratch_moved: Vec<u32>,
    scratch_dead: Vec<Id>,
    /// When the store was made, and the time spent sifting since.
    created: std::time::Instant,
    sift_time: std::time::Duration,
}

impl Store {
    fn new(num_vars: u32, budget: Budget, first_reorder: usize) -> Self {
        let term = Node {
            var: TERMINAL,
            lo: FALSE,
            hi: FALSE,
            next: NIL,
        };
        Store {
            nodes: vec![
                term,
                Node {
                    lo: TRUE,
                    hi: TRUE,
                    ..term
                },
            ],
            free: Vec::new(),
            tables: vec![Table::new(); num_vars as usize],
            level: (0..num_vars).collect(),
            var_at: (0..num_vars).collect(),
            num_vars,
            cache: vec![Entry::default(); CACHE_START],
            live: 0,
            cubes: HashMap::new(),
            cube_sets: Vec::new(),
            roots: Vec::new(),
            rc: Vec::new(),
            inter: Vec::new(),
            words: (num_vars as usize).div_ceil(64),
            stoppable: false,
            stop_at: usize::MAX,
            ticks: 0,
            budget,
            limit: budget.max_nodes,
            gc_at: FIRST_GC,
            reorder_at: first_reorder,
            first_reorder,
            max_growth: MAX_GROWTH,
            reorder: true,
            peak: 0,
            stats: SiftStats::default(),
            scratch_moved: Vec::new(),
            scratch_dead: Vec::new(),
            created: std::time::Instant::now(),
            sift_time: std::time::Duration::ZERO,
        }
    }

    #[inline]
    fn node(&self, id: Id) -> Node {
        self.nodes[id.0 as usize]
    }

    /// The level of a node; the terminals are below every variable.
    #[inline]
    fn lvl(&self, id: Id) -> u32 {
        let v = self.nodes[id.0 as usize].var;
        if v == TERMINAL {
            self.num_vars
        } else {
            self.level[v as usize]
        }
    }

    #[inline]
    fn is_term(id: Id) -> bool {
        id.0 < 2
    }

    /// The cofactors of `id` with respect to the variable at level `l`.
    #[inline]
    fn cof(&self, id: Id, l: u32) -> (Id, Id) {
        if self.lvl(id) == l {
            let n = self.node(id);
            (n.lo, n.hi)
        } else {
            (id, id)
        }
    }

    // ----- the computed table -------------------------------------------------------------

    #[inline]
    fn slot(&self, t: u32, a: u32, b: u32, c: u32) -> usize {
        (hash4(t, a, b, c) as usize) & (self.cache.len() - 1)
    }

    #[inline]
    fn lookup(&self, t: u32, a: Id, b: Id, c: u32) -> Option<Id> {
        let e = self.cache[self.slot(t, a.0, b.0, c)];
        (e.tag == t && e.a == a.0 && e.b == b.0 && e.c == c).then_some(Id(e.r))
    }

    #[inline]
    fn insert(&mut self, t: u32, a: Id, b: Id, c: u32, r: Id) {
        let s = self.slot(t, a.0, b.0, c);
        self.cache[s] = Entry {
            tag: t,
            a: a.0,
            b: b.0,
            c,
            r: r.0,
        };
    }

    /// The computed-table size for the current store: half the nodes, at least
    /// `CACHE_MIN`, but never more than four times the nodes.
    fn cache_size(&self) -> usize {
        let small = (self.live * 4).next_power_of_two().min(CACHE_MIN);
        (self.live / 2)
            .next_power_of_two()
            .max(small)
            .clamp(CACHE_START, CACHE_MAX)
    }

    /// Grow the computed table to [`Store::cache_size`], keeping its entries.
    fn grow_cache(&mut self) {
        let want = self.cache_size();
        if want <= self.cache.len() {
            return;
        }
        let old = std::mem::replace(&mut self.cache, vec![Entry::default(); want]);
        for e in old {
            if e.tag != 0 {
                let s = self.slot(e.tag, e.a, e.b, e.c);
                self.cache[s] = e;
            }
        }
    }

    fn clear_cache(&mut self) {
        let want = self.cache_size();
        if want > self.cache.len() {
            self.cache = vec![Entry::default(); want];
        } else {
            self.cache.fill(Entry::default());
        }
    }

    /// After a collection: drop the entries that name a freed node (`alive` by id), keep
    /// the others (a node id keeps its function until it is freed).
    fn sweep_cache(&mut self, alive: &[bool]) {
        if self.cache_size() > self.cache.len() {
            self.clear_cache();
            return;
        }
        let ok = |id: u32| alive.get(id as usize).copied().unwrap_or(false);
        for e in self.cache.iter_mut() {
            if e.tag == 0 {
                continue;
            }
            // `c` is a node only for ITE; otherwise a cube id or 0.
            let c_ok = e.tag != tag::ITE || ok(e.c);
            if !(ok(e.a) && ok(e.b) && ok(e.r) && c_ok) {
                *e = Entry::default();
            }
        }
    }

    // ----- the unique tables --------------------------------------------------------------

    #[inline]
    fn bucket(t: &Table, lo: Id, hi: Id) -> usize {
        (hash2(lo.0, hi.0) as usize) & (t.heads.len() - 1)
    }

    fn find(&self, var: u32, lo: Id, hi: Id) -> Option<Id> {
        let t = &self.tables[var as usize];
        let mut p = t.heads[Self::bucket(t, lo, hi)];
        while p != NIL {
            let n = &self.nodes[p as usize];
            if n.lo == lo && n.hi == hi {
                return Some(Id(p));
            }
            p = n.next;
        }
        None
    }

    /// Put a node (whose fields are set) into its variable's table.
    fn link(&mut self, id: u32) {
        let n = self.nodes[id as usize];
        let t = &mut self.tables[n.var as usize];
        let b = Self::bucket(t, n.lo, n.hi);
        self.nodes[id as usize].next = t.heads[b];
        t.heads[b] = id;
        t.len += 1;
        if t.len > t.heads.len() {
            self.grow_table(n.var);
        }
    }

    fn grow_table(&mut self, var: u32) {
        let size = self.tables[var as usize].heads.len() * 4;
        self.rehash(var as usize, size, None);
    }

    /// Rebuild `var`'s table with `size` buckets (a power of two). With `keep`, the nodes it
    /// does not mark are freed instead.
    fn rehash(&mut self, var: usize, size: usize, keep: Option<&[bool]>) {
        let old = std::mem::take(&mut self.tables[var].heads);
        let mut t = Table {
            heads: vec![NIL; size],
            len: 0,
        };
        let mask = size - 1;
        for mut p in old {
            while p != NIL {
                let n = self.nodes[p as usize];
                if keep.is_none_or(|k| k[p as usize]) {
                    let b = (hash2(n.lo.0, n.hi.0) as usize) & mask;
                    self.nodes[p as usize].next = t.heads[b];
                    t.heads[b] = p;
                    t.len += 1;
                } else {
                    self.nodes[p as usize].var = FREE;
                    self.free.push(p);
                    self.live -= 1;
                }
                p = n.next;
            }
        }
        self.tables[var] = t;
    }

    /// Free the nodes of `var`'s table that `keep` does not mark, in place.
    fn sweep_table(&mut self, var: usize, keep: &[bool]) {
        let mut t = std::mem::replace(
            &mut self.tables[var],
            Table {
                heads: Vec::new(),
                len: 0,
            },
        );
        for b in 0..t.heads.len() {
            let mut prev = NIL;
            let mut p = t.heads[b];
            while p != NIL {
                let next = self.nodes[p as usize].next;
                if keep[p as usize] {
                    prev = p;
                } else {
                    if prev == NIL {
                        t.heads[b] = next;
                    } else {
                        self.nodes[prev as usize].next = next;
                    }
                    self.nodes[p as usize].var = FREE;
                    self.free.push(p);
                    self.live -= 1;
                    t.len -= 1;
                }
                p = next;
            }
        }
        self.tables[var] = t;
    }

    /// Take a node out of its variable's table.
    fn unlink(&mut self, id: u32) {
        let n = self.nodes[id as usize];
        let t = &self.tables[n.var as usize];
        let b = Self::bucket(t, n.lo, n.hi);
        let mut p = t.heads[b];
        let mut prev = NIL;
        while p != NIL && p != id {
            prev = p;
            p = self.nodes[p as usize].next;
        }
        if p == NIL {
            return;
        }
        if prev == NIL {
            self.tables[n.var as usize].heads[b] = n.next;
        } else {
            self.nodes[prev as usize].next = n.next;
        }
        self.tables[n.var as usize].len -= 1;
    }

    fn alloc(&mut self, var: u32, lo: Id, hi: Id) -> u32 {
        let n = Node {
            var,
            lo,
            hi,
            next: NIL,
        };
        let id = match self.free.pop() {
            Some(id) => {
                self.nodes[id as usize] = n;
                id
            }
            None => {
                self.nodes.push(n);
                (self.nodes.len() - 1) as u32
            }
        };
        self.live += 1;
        if self.live > self.peak {
            self.peak = self.live;
        }
        id
    }

    /// The node `if var then hi else lo`, reduced and shared.
    #[inline]
    fn mk(&mut self, var: u32, lo: Id, hi: Id) -> R {
        if lo == hi {
            return Ok(lo);
        }
        if let Some(id) = self.find(var, lo, hi) {
            return Ok(id);
        }
        if self.stoppable {
            if self.live >= self.stop_at {
                return Err(Stop::Grow);
            }
            self.ticks += 1;
            if self.ticks >= 4096 {
                self.ticks = 0;
                self.budget.check_time().map_err(Stop::Out)?;
            }
        }
        let id = self.alloc(var, lo, hi);
        self.link(id);
        Ok(Id(id))
    }

    fn literal(&mut self, v: u32, positive: bool) -> R {
        if positive {
            self.mk(v, FALSE, TRUE)
        } else {
            self.mk(v, TRUE, FALSE)
        }
    }

    // ----- operations ---------------------------------------------------------------------

    fn terminal(op: Op, a: Id, b: Id) -> Option<Id> {
        let c = |x: bool| if x { TRUE } else { FALSE };
        if Self::is_term(a) && Self::is_term(b) {
            return Some(c(op.apply(a == TRUE, b == TRUE)));
        }
        match op {
            Op::And if a == FALSE || b == FALSE => Some(FALSE),
            Op::And if a == TRUE => Some(b),
            Op::And if b == TRUE || a == b => Some(a),
            Op::Or if a == TRUE || b == TRUE => Some(TRUE),
            Op::Or if a == FALSE => Some(b),
            Op::Or if b == FALSE || a == b => Some(a),
            Op::Xor if a == FALSE => Some(b),
            Op::Xor if b == FALSE => Some(a),
            Op::Xor if a == b => Some(FALSE),
            Op::Iff if a == TRUE => Some(b),
            Op::Iff if b == TRUE => Some(a),
            Op::Iff if a == b => Some(TRUE),
            Op::Imp if a == FALSE || b == TRUE || a == b => Some(TRUE),
            Op::Imp if a == TRUE => Some(b),
            Op::AndNot if a == FALSE || b == TRUE || a == b => Some(FALSE),
            Op::AndNot if b == FALSE => Some(a),
            _ => None,
        }
    }

    fn apply(&mut self, op: Op, a: Id, b: Id) -> R {
        if let Some(r) = Self::terminal(op, a, b) {
            return Ok(r);
        }
        let (a, b) = if commutative(op) && a > b {
            (b, a)
        } else {
            (a, b)
        };
        let t = op_tag(op);
        if let Some(r) = self.lookup(t, a, b, 0) {
            return Ok(r);
        }
        let l = self.lvl(a).min(self.lvl(b));
        let (a0, a1) = self.cof(a, l);
        let (b0, b1) = self.cof(b, l);
        let r0 = self.apply(op, a0, b0)?;
        let r1 = self.apply(op, a1, b1)?;
        let r = self.mk(self.var_at[l as usize], r0, r1)?;
        self.insert(t, a, b, 0, r);
        Ok(r)
    }

    fn not(&mut self, a: Id) -> R {
        if Self::is_term(a) {
            return Ok(if a == TRUE { FALSE } else { TRUE });
        }
        if let Some(r) = self.lookup(tag::NOT, a, FALSE, 0) {
            return Ok(r);
        }
        let n = self.node(a);
        let r0 = self.not(n.lo)?;
        let r1 = self.not(n.hi)?;
        let r = self.mk(n.var, r0, r1)?;
        self.insert(tag::NOT, a, FALSE, 0, r);
        Ok(r)
    }

    fn ite(&mut self, c: Id, t: Id, e: Id) -> R {
        if c == TRUE || t == e {
            return Ok(t);
        }
        if c == FALSE {
            return Ok(e);
        }
        let t = if t == c { TRUE } else { t };
        let e = if e == c { FALSE } else { e };
        if t == TRUE && e == FALSE {
            return Ok(c);
        }
        if t == TRUE {
            return self.apply(Op::Or, c, e);
        }
        if e == FALSE {
            return self.apply(Op::And, c, t);
        }
        if t == FALSE {
            return self.apply(Op::AndNot, e, c);
        }
        if e == TRUE {
            return self.apply(Op::Imp, c, t);
        }
        if let Some(r) = self.lookup(tag::ITE, c, t, e.0) {
            return Ok(r);
        }
        let l = self.lvl(c).min(self.lvl(t)).min(self.lvl(e));
        let (c0, c1) = self.cof(c, l);
        let (t0, t1) = self.cof(t, l);
        let (e0, e1) = self.cof(e, l);
        let r0 = self.ite(c0, t0, e0)?;
        let r1 = self.ite(c1, t1, e1)?;
        let r = self.mk(self.var_at[l as usize], r0, r1)?;
        self.insert(tag::ITE, c, t, e.0, r);
        Ok(r)
    }

    /// Intern a set of variables for quantification.
    fn cube(&mut self, vars: &[Var]) -> u32 {
        let mut key: Vec<u32> = vars.iter().map(|v| v.0).collect();
        key.sort_unstable();
        key.dedup();
        if let Some(&c) = self.cubes.get(&key) {
            return c;
        }
        let mut flags = vec![false; self.num_vars as usize];
        for &v in &key {
            if let Some(f) = flags.get_mut(v as usize) {
                *f = true;
            }
        }
        let id = self.cube_sets.len() as u32;
        self.cube_sets.push(flags);
        self.cubes.insert(key, id);
        id
    }

    /// The deepest level of a quantified variable (`None`: nothing to quantify).
    fn cube_bottom(&self, cube: u32) -> Option<u32> {
        self.cube_sets[cube as usize]
            .iter()
            .enumerate()
            .filter(|(_, q)| **q)
            .map(|(v, _)| self.level[v])
            .max()
    }

    #[inline]
    fn quantified(&self, cube: u32, var: u32) -> bool {
        self.cube_sets[cube as usize][var as usize]
    }

    /// `exists` (`forall` when `!ex`) over the cube's variables.
    fn quant(&mut self, f: Id, cube: u32, bottom: u32, ex: bool) -> R {
        if Self::is_term(f) || self.lvl(f) > bottom {
            return Ok(f);
        }
        let t = if ex { tag::EXISTS } else { tag::FORALL };
        if let Some(r) = self.lookup(t, f, FALSE, cube) {
            return Ok(r);
        }
        let n = self.node(f);
        let stop = if ex { TRUE } else { FALSE };
        let r = if self.quantified(cube, n.var) {
            let r0 = self.quant(n.lo, cube, bottom, ex)?;
            if r0 == stop {
                stop
            } else {
                let r1 = self.quant(n.hi, cube, bottom, ex)?;
                self.apply(if ex { Op::Or } else { Op::And }, r0, r1)?
            }
        } else {
            let r0 = self.quant(n.lo, cube, bottom, ex)?;
            let r1 = self.quant(n.hi, cube, bottom, ex)?;
            self.mk(n.var, r0, r1)?
        };
        self.insert(t, f, FALSE, cube, r);
        Ok(r)
    }

    /// `exists cube. f and g` (the relational product).
    fn and_exists(&mut self, f: Id, g: Id, cube: u32, bottom: u32) -> R {
        if f == FALSE || g == FALSE {
            return Ok(FALSE);
        }
        if f == TRUE || f == g {
            return self.quant(g, cube, bottom, true);
        }
        if g == TRUE {
            return self.quant(f, cube, bottom, true);
        }
        let (f, g) = if f > g { (g, f) } else { (f, g) };
        let l = self.lvl(f).min(self.lvl(g));
        if l > bottom {
            return self.apply(Op::And, f, g);
        }
        if let Some(r) = self.lookup(tag::AND_EXISTS, f, g, cube) {
            return Ok(r);
        }
        let v = self.var_at[l as usize];
        let (f0, f1) = self.cof(f, l);
        let (g0, g1) = self.cof(g, l);
        let r = if self.quantified(cube, v) {
            let r0 = self.and_exists(f0, g0, cube, bottom)?;
            if r0 == TRUE {
                TRUE
            } else {
                let r1 = self.and_exists(f1, g1, cube, bottom)?;
                self.apply(Op::Or, r0, r1)?
            }
        } else {
            let r0 = self.and_exists(f0, g0, cube, bottom)?;
            let r1 = self.and_exists(f1, g1, cube, bottom)?;
            self.mk(v, r0, r1)?
        };
        self.insert(tag::AND_EXISTS, f, g, cube, r);
        Ok(r)
    }

    /// Coudert and Madre's `restrict`: a function that agrees with `f` wherever `care`
    /// holds, usually smaller. Where `care` tests a variable that `f` does not, the
    /// variable is quantified out of `care`; where one branch of `care` is false, the
    /// result is the other branch's.
    fn simplify(&mut self, f: Id, care: Id) -> R {
        if care == FALSE {
            return Ok(FALSE);
        }
        if care == TRUE || Self::is_term(f) {
            return Ok(f);
        }
        if f == care {
            return Ok(TRUE);
        }
        if let Some(r) = self.lookup(tag::SIMPLIFY, f, care, 0) {
            return Ok(r);
        }
        let (lf, lc) = (self.lvl(f), self.lvl(care));
        let r = if lc < lf {
            let n = self.node(care);
            let c = self.apply(Op::Or, n.lo, n.hi)?;
            self.simplify(f, c)?
        } else {
            let (f0, f1) = self.cof(f, lf);
            let (c0, c1) = self.cof(care, lf);
            if c0 == FALSE {
                self.simplify(f1, c1)?
            } else if c1 == FALSE {
                self.simplify(f0, c0)?
            } else {
                let r0 = self.simplify(f0, c0)?;
                let r1 = self.simplify(f1, c1)?;
                self.mk(self.var_at[lf as usize], r0, r1)?
            }
        };
        self.insert(tag::SIMPLIFY, f, care, 0, r);
        Ok(r)
    }

    /// Cofactor by a partial assignment (`fix[var]`), memoized per call.
    fn restrict(
        &mut self,
        f: Id,
        fix: &[Option<bool>],
        bottom: u32,
        memo: &mut HashMap<Id, Id>,
    ) -> R {
        if Self::is_term(f) || self.lvl(f) > bottom {
            return Ok(f);
        }
        if let Some(&r) = memo.get(&f) {
            return Ok(r);
        }
        let n = self.node(f);
        let r = match fix.get(n.var as usize).copied().flatten() {
            Some(true) => self.restrict(n.hi, fix, bottom, memo)?,
            Some(false) => self.restrict(n.lo, fix, bottom, memo)?,
            None => {
                let r0 = self.restrict(n.lo, fix, bottom, memo)?;
                let r1 = self.restrict(n.hi, fix, bottom, memo)?;
                self.mk(n.var, r0, r1)?
            }
        };
        memo.insert(f, r);
        Ok(r)
    }

    /// Simultaneous substitution (`sub[var]`), memoized per call.
    fn compose(&mut self, f: Id, sub: &[Option<Id>], bottom: u32, memo: &mut HashMap<Id, Id>) -> R {
        if Self::is_term(f) || self.lvl(f) > bottom {
            return Ok(f);
        }
        if let Some(&r) = memo.get(&f) {
            return Ok(r);
        }
        let n = self.node(f);
        let r0 = self.compose(n.lo, sub, bottom, memo)?;
        let r1 = self.compose(n.hi, sub, bottom, memo)?;
        let g = match sub.get(n.var as usize).copied().flatten() {
            Some(g) => g,
            None => self.literal(n.var, true)?,
        };
        let r = self.ite(g, r1, r0)?;
        memo.insert(f, r);
        Ok(r)
    }

    // ----- garbage collection -------------------------------------------------------------

    /// Mark every node reachable from a live root; free the others. Returns the live roots.
    fn collect(&mut self) -> Vec<Id> {
        self.roots.retain(|w| w.strong_count() > 0);
        let roots: Vec<Id> = self
            .roots
            .iter()
            .filter_map(|w| w.upgrade().map(|r| r.0))
            .collect();
        let mut mark = vec![false; self.nodes.len()];
        mark[0] = true;
        mark[1] = true;
        let mut stack: Vec<Id> = roots.clone();
        while let Some(id) = stack.pop() {
            if mark[id.0 as usize] {
                continue;
            }
            mark[id.0 as usize] = true;
            let n = self.node(id);
            stack.push(n.lo);
            stack.push(n.hi);
        }
        for v in 0..self.num_vars as usize {
            if self.tables[v].len == 0 {
                continue;
            }
            // Shrink a table that outgrew its live nodes (a swap walks every bucket);
            // otherwise unlink the dead nodes in place.
            let fit = self.tables[v].len.max(8).next_power_of_two();
            let size = self.tables[v].heads.len();
            if size > 4 * fit {
                self.rehash(v, fit, Some(&mark));
            } else {
                self.sweep_table(v, &mark);
            }
        }
        self.sweep_cache(&mark);
        self.stats.collections += 1;
        roots
    }

    /// The next between-operations collection: when the store has doubled, but before
    /// garbage alone could reach the reordering threshold.
    fn set_gc_at(&mut self) {
        let mut at = self.live + self.live.max(FIRST_GC);
        if self.reorder && self.reorder_at > self.live {
            at = at.min(self.live + (self.reorder_at - self.live) / 2);
        }
        self.gc_at = at;
    }

    // ----- reordering ---------------------------------------------------------------------

    fn inc(&mut self, id: Id) {
        if !Self::is_term(id) {
            self.rc[id.0 as usize] += 1;
        }
    }

    /// Drop one reference; free nodes that lose their last one.
    fn dec(&mut self, id: Id) {
        if Self::is_term(id) {
            return;
        }
        let c = &mut self.rc[id.0 as usize];
        *c -= 1;
        if *c != 0 {
            return;
        }
        let mut stack = std::mem::take(&mut self.scratch_dead);
        stack.push(id);
        while let Some(id) = stack.pop() {
            let n = self.node(id);
            self.unlink(id.0);
            self.nodes[id.0 as usize].var = FREE;
            self.free.push(id.0);
            self.live -= 1;
            for ch in [n.lo, n.hi] {
                if !Self::is_term(ch) {
                    let c = &mut self.rc[ch.0 as usize];
                    *c -= 1;
                    if *c == 0 {
                        stack.push(ch);
                    }
                }
            }
        }
        self.scratch_dead = stack;
    }

    /// `mk` during a swap: counts the new reference.
    fn mk_ref(&mut self, var: u32, lo: Id, hi: Id) -> Id {
        let id = if lo == hi {
            lo
        } else if let Some(id) = self.find(var, lo, hi) {
            id
        } else {
            let id = self.alloc(var, lo, hi);
            if self.rc.len() < self.nodes.len() {
                self.rc.resize(self.nodes.len(), 0);
            }
            self.rc[id as usize] = 0;
            self.link(id);
            self.inc(lo);
            self.inc(hi);
            Id(id)
        };
        self.inc(id);
        id
    }

    /// Swap the variables at levels `i` and `i + 1`, rewriting nodes in place.
    ///
    /// Only the upper variable's nodes with a child at the lower variable change; the others
    /// stay where they are in their table. When either level is empty (e.g. the next-state
    /// bits while the substituted pre-image never builds them) or the two variables do not
    /// interact, no node has to change and the swap is a relabelling.
    fn swap(&mut self, i: usize) {
        let x = self.var_at[i];
        let y = self.var_at[i + 1];
        self.stats.swaps += 1;
        if self.tables[x as usize].len == 0
            || self.tables[y as usize].len == 0
            || !self.interact(x, y)
        {
            self.var_at.swap(i, i + 1);
            self.level[x as usize] = (i + 1) as u32;
            self.level[y as usize] = i as u32;
            return;
        }
        let mut moved = std::mem::take(&mut self.scratch_moved);
        moved.clear();
        {
            let nodes = &mut self.nodes;
            let t = &mut self.tables[x as usize];
            for b in 0..t.heads.len() {
                let mut prev = NIL;
                let mut p = t.heads[b];
                while p != NIL {
                    let n = nodes[p as usize];
                    if nodes[n.lo.0 as usize].var == y || nodes[n.hi.0 as usize].var == y {
                        // Out of the chain.
                        if prev == NIL {
                            t.heads[b] = n.next;
                        } else {
                            nodes[prev as usize].next = n.next;
                        }
                        moved.push(p);
                    } else {
                        prev = p;
                    }
                    p = n.next;
                }
            }
            t.len -= moved.len();
        }
        // Keep the bucket array proportional to the nodes: a swap walks all of it.
        let fit = self.tables[x as usize].len.max(8).next_power_of_two();
        if self.tables[x as usize].heads.len() > 4 * fit {
            self.rehash(x as usize, fit, None);
        }
        // From here on x is below y.
        self.var_at.swap(i, i + 1);
        self.level[x as usize] = (i + 1) as u32;
        self.level[y as usize] = i as u32;
        for &p in &moved {
            let n = self.nodes[p as usize];
            let (f0, f1) = (n.lo, n.hi);
            let (f00, f01) = self.ycof(f0, y);
            let (f10, f11) = self.ycof(f1, y);
            let hi = self.mk_ref(x, f01, f11);
            let lo = self.mk_ref(x, f00, f10);
            let node = &mut self.nodes[p as usize];
            node.var = y;
            node.lo = lo;
            node.hi = hi;
            self.link(p);
            self.dec(f0);
            self.dec(f1);
        }
        self.scratch_moved = moved;
    }

    /// Whether `a` and `b` occur in the support of one root (always true outside sifting).
    /// No node of one can have a child at the other unless they do, and since every node is
    /// a cofactor of a root, this stays true while swaps rewrite the nodes.
    #[inline]
    fn interact(&self, a: u32, b: u32) -> bool {
        let (a, b) = (a as usize, b as usize);
        self.inter
            .get(a * self.words + b / 64)
            .is_none_or(|w| (w >> (b % 64)) & 1 == 1)
    }

    /// Fill [`Store::inter`] from the supports of `roots`: one pass over the nodes, deepest
    /// level first, each node's support the union of its children's and its own variable.
    fn build_interactions(&mut self, roots: &[Id]) {
        let w = self.words;
        let mut sup = vec![0u64; self.nodes.len() * w];
        for l in (0..self.num_vars as usize).rev() {
            let v = self.var_at[l] as usize;
            let t = &self.tables[v];
            for &h in &t.heads {
                let mut p = h;
                while p != NIL {
                    let n = self.nodes[p as usize];
                    let (lo, hi, me) = (n.lo.0 as usize * w, n.hi.0 as usize * w, p as usize * w);
                    for k in 0..w {
                        let bits = sup[lo + k] | sup[hi + k];
                        sup[me + k] = bits;
                    }
                    sup[me + v / 64] |= 1 << (v % 64);
                    p = n.next;
                }
            }
        }
        let mut inter = vec![0u64; self.num_vars as usize * w];
        let mut seen: std::collections::HashSet<&[u64]> = std::collections::HashSet::new();
        for r in roots {
            let i = r.0 as usize * w;
            let Some(s) = sup.get(i..i + w) else { continue };
            if !seen.insert(s) {
                continue;
            }
            for v in 0..self.num_vars as usize {
                if (s[v / 64] >> (v % 64)) & 1 == 1 {
                    for (row, bits) in inter[v * w..(v + 1) * w].iter_mut().zip(s) {
                        *row |= bits;
                    }
                }
            }
        }
        self.inter = inter;
    }

    /// A lower bound on the store size while `v` keeps moving the same way, so that sifting
    /// can stop early with the same result. Nodes of variables that do not interact with
    /// `v` never change (their swaps with `v` are relabellings). Moving down, the levels above
    /// `v` are not touched again, and every node of `v`'s level keeps its id (it stays a `v`
    /// node or becomes a node of the variable passed, still referenced from above), so only
    /// the interacting levels below can shrink. Moving up, a node below can lose its last
    /// reference, so only the non-interacting nodes count. (CUDD's bound for the upward
    /// direction also counts the interacting nodes below; measured here, that cuts sifting
    /// short and leaves worse orders.) `partners` are the variables interacting with `v`
    /// (`v` included), `l` is `v`'s level.
    fn sift_bound(&self, partners: &[u32], l: usize, down: bool) -> usize {
        let movable: usize = partners
            .iter()
            .filter(|&&y| !down || self.level[y as usize] as usize > l)
            .map(|&y| self.tables[y as usize].len)
            .sum();
        self.live.saturating_sub(movable)
    }

    fn ycof(&self, f: Id, y: u32) -> (Id, Id) {
        let n = self.node(f);
        if n.var == y {
            (n.lo, n.hi)
        } else {
            (f, f)
        }
    }

    /// Collect garbage and count every node's references (from nodes and live roots), as
    /// swaps need; returns the live roots.
    fn count_refs(&mut self) -> Vec<Id> {
        let roots = self.collect();
        self.rc = vec![0; self.nodes.len()];
        for p in 2..self.nodes.len() {
            let n = self.nodes[p];
            if n.var != FREE {
                self.inc(n.lo);
                self.inc(n.hi);
            }
        }
        for &r in &roots {
            self.inc(r);
        }
        roots
    }

    /// Rudell's sifting over all variables with nodes, largest tables first.
    fn sift(&mut self) {
        let began = std::time::Instant::now();
        let roots = self.count_refs();
        let before = self.live;
        self.build_interactions(&roots);
        let mut vars: Vec<u32> = (0..self.num_vars)
            .filter(|&v| self.tables[v as usize].len > 0)
            .collect();
        vars.sort_by_key(|&v| std::cmp::Reverse(self.tables[v as usize].len));
        let bottom = (self.num_vars as usize).saturating_sub(1);
        for v in vars {
            if self.budget.check_time().is_err() {
                break;
            }
            let start = self.level[v as usize] as usize;
            let mut best = self.live;
            let mut best_at = start;
            let growth = self.max_growth;
            let limit = |best: usize| (best as f64 * growth) as usize + 1;
            // The variables interacting with `v` (for the bound of `sift_bound`).
            let partners: Vec<u32> = (0..self.num_vars)
                .filter(|&y| self.interact(v, y))
                .collect();
            let sweep = |s: &mut Store, down: bool, best: &mut usize, best_at: &mut usize| loop {
                let l = s.level[v as usize] as usize;
                if (down && l == bottom) || (!down && l == 0) {
                    break;
                }
                // Nothing further this way can beat the best size.
                if s.sift_bound(&partners, l, down) >= *best {
                    break;
                }
                s.swap(if down { l } else { l - 1 });
                let nl = s.level[v as usize] as usize;
                if s.live < *best {
                    *best = s.live;
                    *best_at = nl;
                }
                if s.live > limit(*best) {
                    break;
                }
            };
            let down_first = start > bottom / 2;
            sweep(self, down_first, &mut best, &mut best_at);
            sweep(self, !down_first, &mut best, &mut best_at);
            while (self.level[v as usize] as usize) < best_at {
                let l = self.level[v as usize] as usize;
                self.swap(l);
            }
            while (self.level[v as usize] as usize) > best_at {
                let l = self.level[v as usize] as usize;
                self.swap(l - 1);
            }
        }
        self.rc = Vec::new();
        self.inter = Vec::new();
        self.clear_cache();
        self.stats.reorders += 1;
        self.sift_time += began.elapsed();
        // The next reordering: when the store has doubled; later when this one gained
        // little, or when sifting has taken more time than everything else.
        let mut factor = 2;
        if self.live * 10 > before * 9 {
            factor *= 2;
        }
        if self.sift_time * 2 > self.created.elapsed() {
            factor *= 2;
        }
        self.reorder_at = (factor * self.live).max(self.first_reorder);
    }
}

/// A diagram of the [`Sifting`] engine: a counted root in the engine's store.
#[derive(Clone)]
pub struct SiftingBdd(Rc<Root>);

impl SiftingBdd {
    fn id(&self) -> Id {
        self.0 .0
    }
}

impl PartialEq for SiftingBdd {
    fn eq(&self, other: &Self) -> bool {
        self.id() == other.id()
    }
}
impl Eq for SiftingBdd {}
impl std::hash::Hash for SiftingBdd {
    fn hash<H: std::hash::Hasher>(&self, state: &mut H) {
        self.id().hash(state)
    }
}
impl std::fmt::Debug for SiftingBdd {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "SiftingBdd(#{})", self.id().0)
    }
}

/// Our own BDD package: a shared store with per-variable unique tables, a computed table
/// kept across operations, garbage collection from the live handles, and dynamic variable
/// reordering by sifting (module docs). `FIRST` is the store size (nodes) that triggers the
/// first reordering; tests use tiny values so that every operation reorders.
pub struct Sifting<const FIRST: usize = FIRST_REORDER> {
    store: RefCell<Store>,
    budget: Budget,
    /// Set when an infallible operation could not finish (never in practice): every later
    /// fallible operation reports the node limit instead of a wrong diagram.
    poisoned: Cell<bool>,
}

impl<const FIRST: usize> std::fmt::Debug for Sifting<FIRST> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Sifting")
            .field("budget", &self.budget)
            .field("stats", &self.stats())
            .finish()
    }
}

impl<const FIRST: usize> Sifting<FIRST> {
    /// Reordering and collection counts so far.
    pub fn stats(&self) -> SiftStats {
        self.store.borrow().stats
    }

    /// Turn dynamic reordering on or off (on by default).
    pub fn set_reordering(&self, on: bool) {
        self.store.borrow_mut().reorder = on;
    }

    /// Sifting's growth bound: a variable stops moving once the diagrams grew by this
    /// factor over the best size seen (default 1.05, for speed during synthesis; 1.2, as
    /// in CUDD, where the smallest diagrams are the goal, as in `Dag::sifted`).
    pub fn set_max_growth(&self, growth: f64) {
        self.store.borrow_mut().max_growth = growth.max(1.0);
    }

    /// Sift now (between operations): collect garbage, then move every variable to the
    /// level where the live diagrams are smallest.
    pub fn reorder(&self) {
        let mut s = self.store.borrow_mut();
        s.sift();
        s.set_gc_at();
    }

    /// The current order: the variable at each level, top first.
    pub fn order(&self) -> Vec<Var> {
        self.store.borrow().var_at.iter().map(|&v| Var(v)).collect()
    }

    fn nodes_limit(&self) -> Exhausted {
        Exhausted::Nodes {
            limit: self.budget.max_nodes.unwrap_or(usize::MAX),
        }
    }

    fn handle(s: &mut Store, id: Id) -> SiftingBdd {
        let r = Rc::new(Root(id));
        if !Store::is_term(id) {
            s.roots.push(Rc::downgrade(&r));
        }
        SiftingBdd(r)
    }

    /// Run a fallible operation: collect garbage when the store grew, restart it after a
    /// reordering when it grows past the threshold, and enforce the budget.
    fn run(&self, mut f: impl FnMut(&mut Store) -> R) -> Result<SiftingBdd, Exhausted> {
        if self.poisoned.get() {
            return Err(self.nodes_limit());
        }
        self.budget.check_time()?;
        let mut s = self.store.borrow_mut();
        s.grow_cache();
        if s.live > s.gc_at {
            s.collect();
            if s.reorder && s.live >= s.reorder_at {
                s.sift();
            }
            s.set_gc_at();
        }
        let mut sifted = false;
        let mut collected = false;
        loop {
            let limit = s.limit.unwrap_or(usize::MAX);
            s.stop_at = if s.reorder && !sifted {
                s.reorder_at.min(limit)
            } else {
                limit
            };
            s.stoppable = true;
            let r = f(&mut s);
            s.stoppable = false;
            match r {
                Ok(id) => {
                    let h = Self::handle(&mut s, id);
                    if let Some(l) = s.limit {
                        if s.live > l {
                            s.collect();
                            s.set_gc_at();
                            if s.live > l {
                                return Err(self.nodes_limit());
                            }
                        }
                    }
                    return Ok(h);
                }
                Err(Stop::Out(e)) => {
                    s.collect();
                    return Err(e);
                }
                Err(Stop::Grow) => {
                    let at_limit = s.live >= limit;
                    if s.reorder && !sifted && !at_limit {
                        s.sift();
                        sifted = true;
                        s.set_gc_at();
                    } else if !collected {
                        // At the node limit: retry once without the garbage.
                        s.collect();
                        s.set_gc_at();
                        collected = true;
                        sifted = true;
                    } else {
                        s.collect();
                        return Err(self.nodes_limit());
                    }
                }
            }
        }
    }

    /// Run an operation that cannot fail (it never stops: no reordering, no limit).
    fn run_total(&self, mut f: impl FnMut(&mut Store) -> R) -> SiftingBdd {
        let mut s = self.store.borrow_mut();
        s.stoppable = false;
        match f(&mut s) {
            Ok(id) => Self::handle(&mut s, id),
            Err(_) => {
                self.poisoned.set(true);
                Self::handle(&mut s, FALSE)
            }
        }
    }

    /// Run `f` on the store, borrowed read-only.
    fn walk<T>(&self, f: impl FnOnce(&Store) -> T) -> T {
        f(&self.store.borrow())
    }

    /// `exists vars. a` (`forall` when `!ex`).
    fn quantify(&self, a: &SiftingBdd, vars: &[Var], ex: bool) -> Result<SiftingBdd, Exhausted> {
        let a = a.id();
        self.run(|s| {
            let c = s.cube(vars);
            match s.cube_bottom(c) {
                Some(b) => s.quant(a, c, b, ex),
                None => Ok(a),
            }
        })
    }

    fn reachable(s: &Store, roots: &[Id]) -> Vec<Id> {
        let mut seen = std::collections::HashSet::new();
        let mut out = Vec::new();
        let mut stack: Vec<Id> = roots
            .iter()
            .copied()
            .filter(|r| !Store::is_term(*r))
            .collect();
        while let Some(id) = stack.pop() {
            if Store::is_term(id) || !seen.insert(id) {
                continue;
            }
            out.push(id);
            let n = s.node(id);
            stack.push(n.lo);
            stack.push(n.hi);
        }
        out
    }
}

impl<const FIRST: usize> Engine for Sifting<FIRST> {
    type Bdd = SiftingBdd;
    const NAME: &'static str = "sifting";
    const REORDERS: bool = true;

    fn new(num_vars: u32, budget: Budget) -> Self {
        Sifting {
            store: RefCell::new(Store::new(num_vars, budget, FIRST)),
            budget,
            poisoned: Cell::new(false),
        }
    }

    fn num_vars(&self) -> u32 {
        self.store.borrow().num_vars
    }

    fn budget(&self) -> &Budget {
        &self.budget
    }

    fn set_max_nodes(&mut self, max_nodes: Option<usize>) -> bool {
        self.budget.max_nodes = max_nodes;
        let s = self.store.get_mut();
        s.budget.max_nodes = max_nodes;
        s.limit = max_nodes;
        true
    }

    fn peak_nodes(&self) -> usize {
        self.store.borrow().peak
    }

    fn constant(&self, value: bool) -> SiftingBdd {
        SiftingBdd(Rc::new(Root(if value { TRUE } else { FALSE })))
    }

    fn literal(&self, v: Var, positive: bool) -> SiftingBdd {
        self.run_total(|s| s.literal(v.0, positive))
    }

    fn not(&self, a: &SiftingBdd) -> SiftingBdd {
        let a = a.id();
        self.run_total(|s| s.not(a))
    }

    fn apply(&self, op: Op, a: &SiftingBdd, b: &SiftingBdd) -> Result<SiftingBdd, Exhausted> {
        let (a, b) = (a.id(), b.id());
        self.run(|s| s.apply(op, a, b))
    }

    fn ite(&self, c: &SiftingBdd, t: &SiftingBdd, e: &SiftingBdd) -> Result<SiftingBdd, Exhausted> {
        let (c, t, e) = (c.id(), t.id(), e.id());
        self.run(|s| s.ite(c, t, e))
    }

    fn exists(&self, a: &SiftingBdd, vars: &[Var]) -> Result<SiftingBdd, Exhausted> {
        self.quantify(a, vars, true)
    }

    fn forall(&self, a: &SiftingBdd, vars: &[Var]) -> Result<SiftingBdd, Exhausted> {
        self.quantify(a, vars, false)
    }

    fn apply_exists(
        &self,
        op: Op,
        a: &SiftingBdd,
        b: &SiftingBdd,
        vars: &[Var],
    ) -> Result<SiftingBdd, Exhausted> {
        if op != Op::And {
            let t = self.apply(op, a, b)?;
            return self.exists(&t, vars);
        }
        let (a, b) = (a.id(), b.id());
        self.run(|s| {
            let c = s.cube(vars);
            match s.cube_bottom(c) {
                Some(bot) => s.and_exists(a, b, c, bot),
                None => s.apply(Op::And, a, b),
            }
        })
    }

    fn apply_forall(
        &self,
        op: Op,
        a: &SiftingBdd,
        b: &SiftingBdd,
        vars: &[Var],
    ) -> Result<SiftingBdd, Exhausted> {
        // forall v. (a op b) = not exists v. not (a op b); fused when not(a op b) is a
        // conjunction of (possibly negated) operands.
        let fused = match op {
            Op::Or => Some((self.not(a), self.not(b))),
            Op::Imp => Some((a.clone(), self.not(b))),
            _ => None,
        };
        match fused {
            Some((x, y)) => {
                let e = self.apply_exists(Op::And, &x, &y, vars)?;
                Ok(self.not(&e))
            }
            None => {
                let t = self.apply(op, a, b)?;
                self.forall(&t, vars)
            }
        }
    }

    fn simplify(&self, a: &SiftingBdd, care: &SiftingBdd) -> Result<SiftingBdd, Exhausted> {
        let (a, c) = (a.id(), care.id());
        self.run(|s| s.simplify(a, c))
    }

    fn restrict(&self, a: &SiftingBdd, assignment: &[(Var, bool)]) -> SiftingBdd {
        let a = a.id();
        self.run_total(|s| {
            let mut fix = vec![None; s.num_vars as usize];
            let mut bottom = None;
            for &(v, b) in assignment {
                if let Some(f) = fix.get_mut(v.index()) {
                    *f = Some(b);
                    bottom = bottom.max(Some(s.level[v.index()]));
                }
            }
            match bottom {
                Some(bot) => s.restrict(a, &fix, bot, &mut HashMap::new()),
                None => Ok(a),
            }
        })
    }

    fn compose(
        &self,
        a: &SiftingBdd,
        subst: &[(Var, SiftingBdd)],
    ) -> Result<SiftingBdd, Exhausted> {
        let a = a.id();
        let subst: Vec<(u32, Id)> = subst.iter().map(|(v, g)| (v.0, g.id())).collect();
        self.run(|s| {
            let mut sub = vec![None; s.num_vars as usize];
            let mut bottom = None;
            for &(v, g) in &subst {
                if let Some(slot) = sub.get_mut(v as usize) {
                    *slot = Some(g);
                    bottom = bottom.max(Some(s.level[v as usize]));
                }
            }
            match bottom {
                Some(bot) => s.compose(a, &sub, bot, &mut HashMap::new()),
                None => Ok(a),
            }
        })
    }

    fn is_const(&self, a: &SiftingBdd, value: bool) -> bool {
        a.id() == if value { TRUE } else { FALSE }
    }

    fn node_count(&self, a: &SiftingBdd) -> usize {
        self.walk(|s| Self::reachable(s, &[a.id()]).len())
    }

    fn support(&self, a: &SiftingBdd) -> Vec<Var> {
        self.walk(|s| {
            let mut vars: Vec<Var> = Self::reachable(s, &[a.id()])
                .into_iter()
                .map(|id| Var(s.node(id).var))
                .collect();
            vars.sort();
            vars.dedup();
            vars
        })
    }

    fn eval(&self, a: &SiftingBdd, assignment: &[bool]) -> bool {
        self.walk(|s| {
            let mut cur = a.id();
            while !Store::is_term(cur) {
                let n = s.node(cur);
                cur = if assignment.get(n.var as usize).copied().unwrap_or(false) {
                    n.hi
                } else {
                    n.lo
                };
            }
            cur == TRUE
        })
    }

    fn sat_count(&self, a: &SiftingBdd) -> f64 {
        self.walk(|s| {
            // The fraction of satisfying assignments does not depend on the order.
            let mut memo: HashMap<Id, f64> = HashMap::new();
            let nodes = Self::reachable(s, &[a.id()]);
            let frac = |id: Id, memo: &HashMap<Id, f64>| match id {
                FALSE => 0.0,
                TRUE => 1.0,
                _ => memo.get(&id).copied().unwrap_or(0.0),
            };
            // Children before parents: sort by level, deepest first.
            let mut order = nodes;
            order.sort_by_key(|&id| std::cmp::Reverse(s.lvl(id)));
            for id in order {
                let n = s.node(id);
                let f = (frac(n.lo, &memo) + frac(n.hi, &memo)) / 2.0;
                memo.insert(id, f);
            }
            frac(a.id(), &memo) * 2f64.powi(s.num_vars as i32)
        })
    }

    fn pick_cube(&self, a: &SiftingBdd) -> Option<Vec<(Var, bool)>> {
        self.walk(|s| {
            let mut cur = a.id();
            if cur == FALSE {
                return None;
            }
            let mut cube = Vec::new();
            while !Store::is_term(cur) {
                let n = s.node(cur);
                if n.lo != FALSE {
                    cube.push((Var(n.var), false));
                    cur = n.lo;
                } else {
                    cube.push((Var(n.var), true));
                    cur = n.hi;
                }
            }
            cube.sort();
            Some(cube)
        })
    }

    fn to_dag(&self, roots: &[SiftingBdd]) -> Dag {
        self.walk(|s| {
            let ids: Vec<Id> = roots.iter().map(|r| r.id()).collect();
            let mut order = Self::reachable(s, &ids);
            order.sort_by_key(|&id| std::cmp::Reverse(s.lvl(id)));
            let mut index: HashMap<Id, u32> = HashMap::new();
            let mut dag = Dag::default();
            let r = |id: Id, index: &HashMap<Id, u32>| match id {
                FALSE => NodeRef::False,
                TRUE => NodeRef::True,
                _ => index.get(&id).map_or(NodeRef::False, |&i| NodeRef::Node(i)),
            };
            for id in order {
                let n = s.node(id);
                let node = DagNode {
                    var: Var(n.var),
                    lo: r(n.lo, &index),
                    hi: r(n.hi, &index),
                };
                index.insert(id, dag.nodes.len() as u32);
                dag.nodes.push(node);
            }
            dag.roots = ids.iter().map(|&id| r(id, &index)).collect();
            dag
        })
    }

    fn import_dag(&self, dag: &Dag, root: NodeRef) -> Result<SiftingBdd, Exhausted> {
        let start = match root {
            NodeRef::False => return Ok(self.constant(false)),
            NodeRef::True => return Ok(self.constant(true)),
            NodeRef::Node(i) => i,
        };
        self.run(|s| {
            // Children first (iteratively), each node as `ite(var, hi, lo)` so any order works.
            let mut memo: HashMap<u32, Id> = HashMap::new();
            let mut stack = vec![start];
            let get = |r: NodeRef, memo: &HashMap<u32, Id>| match r {
                NodeRef::False => Some(FALSE),
                NodeRef::True => Some(TRUE),
                NodeRef::Node(j) => memo.get(&j).copied(),
            };
            while let Some(&i) = stack.last() {
                if memo.contains_key(&i) {
                    stack.pop();
                    continue;
                }
                let Some(n) = dag.nodes.get(i as usize) else {
                    return Err(Stop::Out(Exhausted::Nodes {
                        limit: dag.nodes.len(),
                    }));
                };
                if n.var.0 >= s.num_vars {
                    return Err(Stop::Out(Exhausted::Nodes {
                        limit: dag.nodes.len(),
                    }));
                }
                match (get(n.lo, &memo), get(n.hi, &memo)) {
                    (Some(lo), Some(hi)) => {
                        let v = s.literal(n.var.0, true)?;
                        let r = s.ite(v, hi, lo)?;
                        memo.insert(i, r);
                        stack.pop();
                    }
                    (lo, hi) => {
                        for (c, got) in [(n.lo, lo), (n.hi, hi)] {
                            if let (NodeRef::Node(j), None) = (c, got) {
                                if j >= i {
                                    return Err(Stop::Out(Exhausted::Nodes {
                                        limit: dag.nodes.len(),
                                    }));
                                }
                                stack.push(j);
                            }
                        }
                    }
                }
            }
            Ok(memo.get(&start).copied().unwrap_or(FALSE))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::super::{Biodivine, Budget, Engine, Op, Var};
    use super::Sifting;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Reorders as soon as the store holds 8 nodes.
    type Eager = Sifting<8>;

    fn table<E: Engine>(e: &E, f: &E::Bdd, n: u32) -> Vec<bool> {
        (0..1usize << n)
            .map(|r| e.eval(f, &(0..n).map(|v| (r >> v) & 1 == 1).collect::<Vec<_>>()))
            .collect()
    }

    /// `and_i (x_i <-> y_i)` with all `x` above all `y`: exponential under this order,
    /// linear (3 nodes per pair) when the pairs are interleaved.
    fn comparator<E: Engine>(e: &E, n: u32) -> E::Bdd {
        let mut f = e.tt();
        for i in 0..n {
            let eq = e.iff(&e.var(Var(i)), &e.var(Var(n + i))).unwrap();
            f = e.and(&f, &eq).unwrap();
        }
        f
    }

    #[test]
    fn sifting_finds_the_interleaved_order() {
        let n = 8;
        let e: Sifting = Sifting::new(2 * n, Budget::unlimited());
        e.set_reordering(false);
        let f = comparator(&e, n);
        assert!(e.node_count(&f) >= 1 << n, "{}", e.node_count(&f));
        let before = table(&e, &f, 2 * n);
        e.reorder();
        assert_eq!(e.node_count(&f), 3 * n as usize);
        assert_eq!(table(&e, &f, 2 * n), before);
        // Each x sits next to its y.
        let order = e.order();
        let pos = |v: u32| order.iter().position(|w| w.0 == v).unwrap_or(0) as i64;
        for i in 0..n {
            assert_eq!((pos(i) - pos(n + i)).abs(), 1, "{order:?}");
        }
        assert!(e.stats().swaps > 0);
    }

    #[test]
    fn automatic_reordering_keeps_the_comparator_small() {
        let n = 10;
        let e: Sifting<64> = Sifting::new(2 * n, Budget::unlimited());
        let f = comparator(&e, n);
        assert!(e.stats().reorders > 0);
        // Far from the 2^n nodes of the initial order (sifting is a local search: not always
        // the optimal 3n).
        assert!(e.node_count(&f) <= 6 * n as usize, "{}", e.node_count(&f));
    }

    /// The interaction matrix against its definition (two variables interact when one live
    /// handle's support holds both), and its invariant after a sift: no node has a child at
    /// a variable it does not interact with (so the relabelling swaps were exact). Mutant: a
    /// matrix that forgets a pair fails the first check.
    #[test]
    fn interactions_match_the_supports() {
        let n = 10u32;
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for _round in 0..20 {
            let e: Sifting = Sifting::new(n, Budget::unlimited());
            e.set_reordering(false);
            // Functions over small random groups of variables, so that many pairs do not
            // interact.
            let mut fs = Vec::new();
            for _ in 0..6 {
                let vs: Vec<u32> = (0..3).map(|_| rng.gen_range(0..n)).collect();
                let mut f = e.var(Var(vs[0]));
                for &v in &vs[1..] {
                    let op = [Op::And, Op::Or, Op::Xor][rng.gen_range(0..3)];
                    f = e.apply(op, &f, &e.var(Var(v))).unwrap();
                }
                fs.push(f);
            }
            let supports: Vec<Vec<Var>> = fs.iter().map(|f| e.support(f)).collect();
            let expect = |a: u32, b: u32| {
                supports
                    .iter()
                    .any(|s| s.contains(&Var(a)) && s.contains(&Var(b)))
            };
            let check = |e: &Sifting| {
                let mut s = e.store.borrow_mut();
                let roots = s.collect();
                s.build_interactions(&roots);
                for a in 0..n {
                    for b in 0..n {
                        assert_eq!(s.interact(a, b), expect(a, b), "{a} {b}");
                    }
                }
                for nd in s.nodes.iter().skip(2) {
                    if nd.var == super::FREE {
                        continue;
                    }
                    for c in [nd.lo, nd.hi] {
                        let cv = s.nodes[c.0 as usize].var;
                        if cv != super::TERMINAL {
                            assert!(s.interact(nd.var, cv), "{} -> {cv}", nd.var);
                        }
                    }
                }
                s.inter = Vec::new();
            };
            check(&e);
            let before: Vec<Vec<bool>> = fs.iter().map(|f| table(&e, f, n)).collect();
            e.reorder();
            check(&e);
            let after: Vec<Vec<bool>> = fs.iter().map(|f| table(&e, f, n)).collect();
            assert_eq!(before, after);
        }
    }

    /// The computed table starts small and grows with the store, keeping its entries; every
    /// result stays right (against biodivine's truth tables). Mutant: a growth that moved
    /// the entries to the wrong slots would drop them (the lookup check fails).
    #[test]
    fn the_computed_table_grows_with_the_store() {
        let n = 16u32;
        let e: Sifting = Sifting::new(n, Budget::unlimited());
        e.set_reordering(false);
        let b = Biodivine::new(n, Budget::unlimited());
        let start = e.store.borrow().cache.len();
        assert_eq!(start, super::CACHE_START);
        let (mut f, mut g) = (e.ff(), b.ff());
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for _ in 0..400 {
            let (x, y) = (rng.gen_range(0..n), rng.gen_range(0..n));
            let op = [Op::Xor, Op::Or, Op::And][rng.gen_range(0..3)];
            let (lx, ly) = (e.var(Var(x)), e.var(Var(y)));
            f = e.apply(op, &f, &e.xor(&lx, &ly).unwrap()).unwrap();
            let (bx, by) = (b.var(Var(x)), b.var(Var(y)));
            g = b.apply(op, &g, &b.xor(&bx, &by).unwrap()).unwrap();
        }
        assert_eq!(table(&e, &f, n), table(&b, &g, n));
        let mut s = e.store.borrow_mut();
        // Force a growth past the current size and check that an entry survives it.
        s.live = 4 * s.cache.len();
        let (tag, a, c) = (super::tag::NOT, super::Id(2), 0);
        s.insert(tag, a, super::FALSE, c, super::TRUE);
        let before = s.cache.len();
        s.grow_cache();
        assert!(s.cache.len() > before);
        assert_eq!(s.lookup(tag, a, super::FALSE, c), Some(super::TRUE));
    }

    /// Collection frees exactly the nodes no handle reaches, in place, and leaves the
    /// others findable in their unique tables.
    #[test]
    fn collection_keeps_exactly_the_reachable_nodes() {
        let n = 12u32;
        let e: Sifting = Sifting::new(n, Budget::unlimited());
        e.set_reordering(false);
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let mut keep = Vec::new();
        for round in 0..60 {
            let x = e.var(Var(rng.gen_range(0..n)));
            let y = e.var(Var(rng.gen_range(0..n)));
            let f = e
                .and(&e.xor(&x, &y).unwrap(), &e.var(Var(round % n)))
                .unwrap();
            if round % 3 == 0 {
                keep.push(f);
            }
        }
        let tables: Vec<Vec<bool>> = keep.iter().map(|f| table(&e, f, n)).collect();
        let mut s = e.store.borrow_mut();
        let roots = s.collect();
        let reach = Sifting::<{ super::FIRST_REORDER }>::reachable(&s, &roots);
        assert_eq!(s.live, reach.len());
        for id in reach {
            let nd = s.node(id);
            assert_eq!(s.find(nd.var, nd.lo, nd.hi), Some(id));
        }
        drop(s);
        let after: Vec<Vec<bool>> = keep.iter().map(|f| table(&e, f, n)).collect();
        assert_eq!(tables, after);
    }

    /// `set_max_nodes` lifts the node limit of a live engine, keeping its diagrams (the
    /// `auto` AIGER order keeps the winning candidate's engine this way).
    #[test]
    fn the_node_limit_can_be_lifted() {
        let n = 8;
        let mut e: Sifting = Sifting::new(
            2 * n,
            Budget {
                max_nodes: Some(40),
                ..Budget::unlimited()
            },
        );
        e.set_reordering(false);
        let small = e.iff(&e.var(Var(0)), &e.var(Var(n))).unwrap();
        let mut f = e.tt();
        let mut failed = false;
        for i in 0..n {
            let eq = e.iff(&e.var(Var(i)), &e.var(Var(n + i))).unwrap();
            match e.and(&f, &eq) {
                Ok(g) => f = g,
                Err(_) => {
                    failed = true;
                    break;
                }
            }
        }
        assert!(failed, "the comparator fits 40 nodes under the bad order");
        assert!(e.set_max_nodes(None));
        assert_eq!(e.budget().max_nodes, None);
        let g = comparator(&e, n);
        assert!(e.node_count(&g) >= 1 << n);
        assert_eq!(
            table(&e, &small, 2 * n),
            table(&e, &e.iff(&e.var(Var(0)), &e.var(Var(n))).unwrap(), 2 * n)
        );
        // An engine without the method keeps its limit.
        let mut b = Biodivine::new(4, Budget::unlimited());
        assert!(!b.set_max_nodes(Some(3)));
    }

    /// A swap of two levels one of which holds no node is a relabelling: the store keeps
    /// every node id and its function.
    #[test]
    fn swaps_with_an_empty_level_only_relabel() {
        let e: Sifting = Sifting::new(4, Budget::unlimited());
        e.set_reordering(false);
        // Variables 0 and 2 only; 1 and 3 stay empty.
        let f = e.xor(&e.var(Var(0)), &e.var(Var(2))).unwrap();
        let before = table(&e, &f, 4);
        let nodes = e.node_count(&f);
        {
            let mut s = e.store.borrow_mut();
            s.count_refs();
            assert_eq!(s.live, 3);
            let nodes_before: Vec<(u32, u32, u32)> =
                s.nodes.iter().map(|n| (n.var, n.lo.0, n.hi.0)).collect();
            s.swap(0); // 0 <-> 1 (empty): nothing but the labels changes
            let nodes_after: Vec<(u32, u32, u32)> =
                s.nodes.iter().map(|n| (n.var, n.lo.0, n.hi.0)).collect();
            assert_eq!(nodes_before, nodes_after);
            assert_eq!(s.var_at, vec![1, 0, 2, 3]);
            s.swap(1); // 0 <-> 2: a real swap (x2 on top, two x0 nodes below)
            assert_eq!(s.var_at, vec![1, 2, 0, 3]);
            assert_eq!(s.live, 3);
            assert_eq!(s.tables[0].len, 2);
            s.rc = Vec::new();
        }
        assert_eq!(table(&e, &f, 4), before);
        assert_eq!(e.node_count(&f), nodes);
    }

    /// `simplify` is Coudert and Madre's `restrict`: it drops the tests that the care set
    /// decides (mutant: a `simplify` that returns `f` unchanged fails both checks).
    #[test]
    fn simplify_drops_what_the_care_set_decides() {
        let e: Sifting = Sifting::new(3, Budget::unlimited());
        e.set_reordering(false);
        let (x0, x1, x2) = (e.var(Var(0)), e.var(Var(1)), e.var(Var(2)));
        let f = e.and(&x0, &x1).unwrap();
        // On x0, x0 ∧ x1 is x1; on x1 it is x0.
        assert_eq!(e.simplify(&f, &x0).unwrap(), x1);
        assert_eq!(e.simplify(&f, &x1).unwrap(), x0);
        // A care variable that f does not test is quantified away: on x0 ∧ x2, still x1.
        let care = e.and(&x0, &x2).unwrap();
        assert_eq!(e.simplify(&f, &care).unwrap(), x1);
        // Where f is the care set, it is true.
        assert!(e.is_const(&e.simplify(&f, &f).unwrap(), true));
    }

    /// Seeded random operations under constant reordering against biodivine, by truth table.
    #[test]
    fn every_operation_survives_reordering() {
        let n = 7u32;
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for _round in 0..40 {
            let s: Eager = Eager::new(n, Budget::unlimited());
            let b = Biodivine::new(n, Budget::unlimited());
            let mut fs = vec![(s.tt(), b.tt())];
            for v in 0..n {
                fs.push((s.var(Var(v)), b.var(Var(v))));
            }
            for _ in 0..60 {
                let i = rng.gen_range(0..fs.len());
                let j = rng.gen_range(0..fs.len());
                let k = rng.gen_range(0..fs.len());
                let vars: Vec<Var> = (0..n).filter(|_| rng.gen_bool(0.3)).map(Var).collect();
                let (si, bi) = fs[i].clone();
                let (sj, bj) = fs[j].clone();
                let (sk, bk) = fs[k].clone();
                let op =
                    [Op::And, Op::Or, Op::Xor, Op::Iff, Op::Imp, Op::AndNot][rng.gen_range(0..6)];
                let pair = match rng.gen_range(0..9) {
                    0 => (
                        s.apply(op, &si, &sj).unwrap(),
                        b.apply(op, &bi, &bj).unwrap(),
                    ),
                    1 => (s.ite(&si, &sj, &sk).unwrap(), b.ite(&bi, &bj, &bk).unwrap()),
                    2 => (s.exists(&si, &vars).unwrap(), b.exists(&bi, &vars).unwrap()),
                    3 => (s.forall(&si, &vars).unwrap(), b.forall(&bi, &vars).unwrap()),
                    4 => (
                        s.apply_exists(op, &si, &sj, &vars).unwrap(),
                        b.apply_exists(op, &bi, &bj, &vars).unwrap(),
                    ),
                    5 => (
                        s.apply_forall(op, &si, &sj, &vars).unwrap(),
                        b.apply_forall(op, &bi, &bj, &vars).unwrap(),
                    ),
                    6 => {
                        let v = Var(rng.gen_range(0..n));
                        (
                            s.compose(&si, &[(v, sj.clone())]).unwrap(),
                            b.compose(&bi, &[(v, bj.clone())]).unwrap(),
                        )
                    }
                    7 => {
                        let fix: Vec<(Var, bool)> =
                            vars.iter().map(|v| (*v, rng.gen_bool(0.5))).collect();
                        (s.restrict(&si, &fix), b.restrict(&bi, &fix))
                    }
                    _ => (s.not(&si), b.not(&bi)),
                };
                assert_eq!(table(&s, &pair.0, n), table(&b, &pair.1, n));
                assert_eq!(s.sat_count(&pair.0), b.sat_count(&pair.1));
                assert_eq!(s.support(&pair.0), b.support(&pair.1));
                if rng.gen_bool(0.3) && fs.len() > n as usize + 1 {
                    // Drop a handle so that collections free something.
                    let d = rng.gen_range(n as usize + 1..fs.len());
                    fs.swap_remove(d);
                }
                fs.push(pair);
            }
            // Canonical under the final order: rebuilding each function from its DAG gives
            // the same handle.
            for (f, _) in &fs {
                let dag = s.to_dag(std::slice::from_ref(f));
                assert_eq!(&s.import_dag(&dag, dag.roots[0]).unwrap(), f);
            }
            assert!(s.stats().reorders > 0);
        }
    }
}
