//! [`Engine`] on `oxidd`: BDDs with complement edges (BCDDs) in one shared manager with a
//! unique table and an apply cache shared by all operations, fused and-exists, simultaneous
//! substitution, and (optionally) multi-threaded apply.
//!
//! Budget semantics differ slightly from [`super::Biodivine`]: the node limit bounds the
//! number of *live nodes in the manager* (all diagrams together, after garbage collection),
//! not the size of one result. The manager is created with a fixed node capacity (the limit
//! plus a small headroom for the operations that cannot fail, like `restrict`), so an
//! operation can never allocate past it: it stops with [`Exhausted::Nodes`] instead.

use super::{Budget, Dag, DagNode, Engine, Exhausted, NodeRef, Op, Var};
use oxidd::bcdd::{BCDDFunction, BCDDManagerRef};
use oxidd::util::num::F64;
use oxidd::util::{OptBool, SatCountCache};
use oxidd::{
    BooleanFunction, BooleanFunctionQuant, BooleanOperator, Function, FunctionSubst, HasLevel,
    HasWorkers, Manager, ManagerRef, Node, Subst, WorkerPool,
};
use std::cell::Cell;
use std::collections::hash_map::RandomState;
use std::collections::HashMap;

/// A diagram of the [`Oxidd`] engine: a reference-counted edge into the engine's manager.
#[derive(Clone, PartialEq, Eq, Hash)]
pub struct OxiddBdd(BCDDFunction);

impl std::fmt::Debug for OxiddBdd {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let id = self.0.with_manager_shared(|_, e| e.node_id());
        write!(f, "OxiddBdd(#{id})")
    }
}

/// Smallest node capacity a manager gets (small budgets still need the literals).
const MIN_CAPACITY: usize = 1 << 12;
/// Largest node capacity when no limit is given (the index-based manager stores 32-bit ids).
const UNLIMITED_CAPACITY: usize = 1 << 28;
/// Live nodes before the first explicit garbage collection.
const FIRST_GC: usize = 1 << 20;

/// The oxidd engine (complement-edge BDDs).
pub struct Oxidd {
    mgr: BCDDManagerRef,
    lits: Vec<BCDDFunction>,
    num_vars: u32,
    budget: Budget,
    /// Node limit enforced after each operation (live nodes in the manager).
    limit: Option<usize>,
    peak: Cell<usize>,
    /// Live-node count above which the next operation collects garbage first.
    gc_at: Cell<usize>,
    /// Set when an infallible operation (`restrict`) could not allocate: every later
    /// fallible operation reports the node limit (never a wrong diagram).
    poisoned: Cell<bool>,
}

impl std::fmt::Debug for Oxidd {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Oxidd")
            .field("num_vars", &self.num_vars)
            .field("budget", &self.budget)
            .field("peak", &self.peak.get())
            .finish()
    }
}

impl Oxidd {
    fn nodes_limit(&self) -> Exhausted {
        Exhausted::Nodes {
            limit: self.budget.max_nodes.unwrap_or(UNLIMITED_CAPACITY),
        }
    }

    fn live_nodes(&self) -> usize {
        // O(1): the store's counter (live nodes plus garbage not yet collected).
        self.mgr.with_manager_shared(|m| m.approx_num_inner_nodes())
    }

    fn collect(&self) -> usize {
        self.mgr.with_manager_shared(|m| {
            m.gc();
            // Exact (one lock per level), only after a collection.
            m.num_inner_nodes()
        })
    }

    /// Record a result, collect garbage when the manager grew, and enforce the budget.
    fn track(&self, r: oxidd::util::AllocResult<BCDDFunction>) -> Result<OxiddBdd, Exhausted> {
        let r = match r {
            Ok(r) => r,
            Err(_) => {
                // The manager is full of live and dead nodes: free the dead ones so the
                // caller can go on after the error (e.g. with a smaller problem).
                self.collect();
                return Err(self.nodes_limit());
            }
        };
        if self.poisoned.get() {
            return Err(self.nodes_limit());
        }
        let mut n = self.live_nodes();
        if n > self.gc_at.get() || self.limit.is_some_and(|l| n > l) {
            n = self.collect();
            // Grow the threshold when most nodes are alive (amortized, as in CUDD).
            if n > self.gc_at.get() / 2 {
                self.gc_at.set(self.gc_at.get().saturating_mul(2));
            }
        }
        let used = n.saturating_sub(self.num_vars as usize);
        if used > self.peak.get() {
            self.peak.set(used);
        }
        if self.limit.is_some_and(|l| n > l) {
            return Err(self.nodes_limit());
        }
        self.budget.check_time()?;
        Ok(OxiddBdd(r))
    }

    fn lit(&self, v: Var) -> BCDDFunction {
        match self.lits.get(v.index()) {
            Some(f) => f.clone(),
            // Out-of-range variables are a caller bug; the constant keeps us panic-free.
            None => self.constant(false).0,
        }
    }

    /// The positive cube of `vars` (the variable-set argument of oxidd's quantifiers).
    fn var_set(&self, vars: &[Var]) -> Result<BCDDFunction, Exhausted> {
        let mut sorted: Vec<Var> = vars.to_vec();
        sorted.sort();
        sorted.dedup();
        let mut acc = self.constant(true);
        for v in sorted.into_iter().rev() {
            acc = self.track(self.lit(v).and(&acc.0))?;
        }
        Ok(acc.0)
    }

    /// `(operator, swap operands)` for an [`Op`].
    fn op(op: Op) -> (BooleanOperator, bool) {
        match op {
            Op::And => (BooleanOperator::And, false),
            Op::Or => (BooleanOperator::Or, false),
            Op::Xor => (BooleanOperator::Xor, false),
            Op::Iff => (BooleanOperator::Equiv, false),
            Op::Imp => (BooleanOperator::Imp, false),
            // a & !b = b < a (oxidd's strict implication is `!lhs & rhs`).
            Op::AndNot => (BooleanOperator::ImpStrict, true),
        }
    }

    /// The decision variable of `f`'s root, `None` for a constant.
    fn top_var(f: &BCDDFunction) -> Option<Var> {
        f.with_manager_shared(|m, e| match m.get_node(e) {
            Node::Inner(n) => Some(Var(m.level_to_var(n.level()))),
            Node::Terminal(_) => None,
        })
    }
}

impl Engine for Oxidd {
    type Bdd = OxiddBdd;
    const NAME: &'static str = "oxidd";

    fn new(num_vars: u32, budget: Budget) -> Self {
        let limit = budget.max_nodes;
        let capacity = match limit {
            // Headroom for the operations that cannot report an error.
            Some(l) => l
                .saturating_add(l / 8)
                .saturating_add(num_vars as usize)
                .max(MIN_CAPACITY),
            None => UNLIMITED_CAPACITY,
        }
        .min(UNLIMITED_CAPACITY);
        let cache = capacity.clamp(1 << 12, 1 << 21);
        let threads = budget.threads.max(1);
        let mgr = oxidd::bcdd::new_manager(capacity, cache, threads as u32);
        if threads <= 1 {
            mgr.with_manager_shared(|m| m.workers().set_split_depth(Some(0)));
        }
        mgr.with_manager_exclusive(|m| {
            m.add_vars(num_vars);
        });
        let lits: Vec<BCDDFunction> = mgr.with_manager_shared(|m| {
            (0..num_vars)
                .filter_map(|v| BCDDFunction::var(m, v).ok())
                .collect()
        });
        let num_vars = lits.len() as u32;
        // The literals live in the manager from the start; they do not count.
        let limit = limit.map(|l| l.saturating_add(num_vars as usize));
        Oxidd {
            mgr,
            lits,
            num_vars,
            budget,
            limit,
            peak: Cell::new(0),
            gc_at: Cell::new(FIRST_GC.min(capacity / 2)),
            poisoned: Cell::new(false),
        }
    }

    fn num_vars(&self) -> u32 {
        self.num_vars
    }

    fn budget(&self) -> &Budget {
        &self.budget
    }

    fn peak_nodes(&self) -> usize {
        self.peak.get()
    }

    fn constant(&self, value: bool) -> OxiddBdd {
        self.mgr.with_manager_shared(|m| {
            OxiddBdd(if value {
                BCDDFunction::t(m)
            } else {
                BCDDFunction::f(m)
            })
        })
    }

    fn literal(&self, v: Var, positive: bool) -> OxiddBdd {
        let l = OxiddBdd(self.lit(v));
        if positive {
            l
        } else {
            self.not(&l)
        }
    }

    fn not(&self, a: &OxiddBdd) -> OxiddBdd {
        // Negation flips the complement tag of the root edge: it never allocates.
        #[allow(clippy::expect_used)]
        OxiddBdd(a.0.not().expect("BCDD negation never allocates"))
    }

    fn apply(&self, op: Op, a: &OxiddBdd, b: &OxiddBdd) -> Result<OxiddBdd, Exhausted> {
        let r = match op {
            Op::And => a.0.and(&b.0),
            Op::Or => a.0.or(&b.0),
            Op::Xor => a.0.xor(&b.0),
            Op::Iff => a.0.equiv(&b.0),
            Op::Imp => a.0.imp(&b.0),
            Op::AndNot => b.0.imp_strict(&a.0),
        };
        self.track(r)
    }

    fn ite(&self, c: &OxiddBdd, t: &OxiddBdd, e: &OxiddBdd) -> Result<OxiddBdd, Exhausted> {
        self.track(c.0.ite(&t.0, &e.0))
    }

    fn exists(&self, a: &OxiddBdd, vars: &[Var]) -> Result<OxiddBdd, Exhausted> {
        if vars.is_empty() {
            return Ok(a.clone());
        }
        let set = self.var_set(vars)?;
        self.track(a.0.exists(&set))
    }

    fn forall(&self, a: &OxiddBdd, vars: &[Var]) -> Result<OxiddBdd, Exhausted> {
        if vars.is_empty() {
            return Ok(a.clone());
        }
        let set = self.var_set(vars)?;
        self.track(a.0.forall(&set))
    }

    fn apply_exists(
        &self,
        op: Op,
        a: &OxiddBdd,
        b: &OxiddBdd,
        vars: &[Var],
    ) -> Result<OxiddBdd, Exhausted> {
        self.budget.check_time()?;
        let set = self.var_set(vars)?;
        let (o, swap) = Self::op(op);
        let (l, r) = if swap { (b, a) } else { (a, b) };
        self.track(l.0.apply_exists(o, &r.0, &set))
    }

    fn apply_forall(
        &self,
        op: Op,
        a: &OxiddBdd,
        b: &OxiddBdd,
        vars: &[Var],
    ) -> Result<OxiddBdd, Exhausted> {
        self.budget.check_time()?;
        let set = self.var_set(vars)?;
        let (o, swap) = Self::op(op);
        let (l, r) = if swap { (b, a) } else { (a, b) };
        self.track(l.0.apply_forall(o, &r.0, &set))
    }

    fn restrict(&self, a: &OxiddBdd, assignment: &[(Var, bool)]) -> OxiddBdd {
        if assignment.is_empty() {
            return a.clone();
        }
        let lits: Vec<(Var, bool)> = assignment.to_vec();
        let cube = match self.cube(&lits) {
            Ok(c) => c,
            Err(_) => {
                self.poisoned.set(true);
                return a.clone();
            }
        };
        match a.0.restrict(&cube.0) {
            Ok(r) => OxiddBdd(r),
            Err(_) => {
                self.poisoned.set(true);
                a.clone()
            }
        }
    }

    fn compose(&self, a: &OxiddBdd, subst: &[(Var, OxiddBdd)]) -> Result<OxiddBdd, Exhausted> {
        let support = self.support(a);
        let relevant: Vec<&(Var, OxiddBdd)> = subst
            .iter()
            .filter(|(v, _)| support.binary_search(v).is_ok())
            .collect();
        if relevant.is_empty() {
            return Ok(a.clone());
        }
        let vars: Vec<u32> = relevant.iter().map(|(v, _)| v.0).collect();
        let funcs: Vec<BCDDFunction> = relevant.iter().map(|(_, f)| f.0.clone()).collect();
        let s = Subst::new(vars, funcs);
        self.track(a.0.substitute(&s))
    }

    fn rename(&self, a: &OxiddBdd, map: &[(Var, Var)]) -> Result<OxiddBdd, Exhausted> {
        let subst: Vec<(Var, OxiddBdd)> = map
            .iter()
            .map(|(f, t)| (*f, OxiddBdd(self.lit(*t))))
            .collect();
        self.compose(a, &subst)
    }

    fn is_const(&self, a: &OxiddBdd, value: bool) -> bool {
        *a == self.constant(value)
    }

    fn node_count(&self, a: &OxiddBdd) -> usize {
        // oxidd counts the terminal too.
        if Self::top_var(&a.0).is_none() {
            0
        } else {
            a.0.node_count().saturating_sub(1)
        }
    }

    fn support(&self, a: &OxiddBdd) -> Vec<Var> {
        let mut levels: Vec<bool> = vec![false; self.num_vars as usize];
        a.0.with_manager_shared(|m, root| {
            let mut seen = std::collections::HashSet::new();
            let mut stack = vec![root];
            while let Some(e) = stack.pop() {
                if !seen.insert(e.node_id()) {
                    continue;
                }
                if let Node::Inner(n) = m.get_node(e) {
                    let v = m.level_to_var(n.level()) as usize;
                    if let Some(slot) = levels.get_mut(v) {
                        *slot = true;
                    }
                    if let Some((t, f)) = BCDDFunction::cofactors_edge(m, e) {
                        stack.push(t);
                        stack.push(f);
                    }
                }
            }
        });
        levels
            .iter()
            .enumerate()
            .filter(|(_, b)| **b)
            .map(|(i, _)| Var(i as u32))
            .collect()
    }

    fn eval(&self, a: &OxiddBdd, assignment: &[bool]) -> bool {
        a.0.eval(
            (0..self.num_vars).map(|v| (v, assignment.get(v as usize).copied().unwrap_or(false))),
        )
    }

    fn sat_count(&self, a: &OxiddBdd) -> f64 {
        let mut cache: SatCountCache<F64, RandomState> = SatCountCache::default();
        a.0.sat_count(self.num_vars, &mut cache).0
    }

    fn pick_cube(&self, a: &OxiddBdd) -> Option<Vec<(Var, bool)>> {
        let cube = a.0.pick_cube(|_, _, _| false)?;
        Some(
            cube.iter()
                .enumerate()
                .filter_map(|(i, b)| match b {
                    OptBool::True => Some((Var(i as u32), true)),
                    OptBool::False => Some((Var(i as u32), false)),
                    OptBool::None => None,
                })
                .collect(),
        )
    }

    fn to_dag(&self, roots: &[OxiddBdd]) -> Dag {
        let mut dag = Dag::default();
        let mut unique: HashMap<DagNode, u32> = HashMap::new();
        for f in roots {
            let root = f.0.with_manager_shared(|m, root| {
                // Complement edges are pushed down: a node reached with and without the tag
                // becomes two plain nodes (the DAG format has no complement edges).
                let mut memo = HashMap::new();
                let mut stack = vec![(root, false)];
                while let Some((e, expanded)) = stack.pop() {
                    if memo.contains_key(&e) {
                        continue;
                    }
                    let Some((t, el)) = BCDDFunction::cofactors_edge(m, e) else {
                        let value = BCDDFunction::eval_edge(m, e, std::iter::empty());
                        memo.insert(e, if value { NodeRef::True } else { NodeRef::False });
                        continue;
                    };
                    let (tk, ek) = (t, el);
                    if expanded {
                        let var = match m.get_node(e) {
                            Node::Inner(n) => Var(m.level_to_var(n.level())),
                            Node::Terminal(_) => Var(0),
                        };
                        let hi = memo.get(&tk).copied().unwrap_or(NodeRef::False);
                        let lo = memo.get(&ek).copied().unwrap_or(NodeRef::False);
                        let node = DagNode { var, lo, hi };
                        let id = *unique.entry(node).or_insert_with(|| {
                            dag.nodes.push(node);
                            (dag.nodes.len() - 1) as u32
                        });
                        memo.insert(e, NodeRef::Node(id));
                    } else {
                        stack.push((e, true));
                        if !memo.contains_key(&tk) {
                            stack.push((t, false));
                        }
                        if !memo.contains_key(&ek) {
                            stack.push((el, false));
                        }
                    }
                }
                memo.get(&root).copied().unwrap_or(NodeRef::False)
            });
            dag.roots.push(root);
        }
        dag
    }

    fn import_dag(&self, dag: &Dag, root: NodeRef) -> Result<OxiddBdd, Exhausted> {
        let mut built: Vec<Option<OxiddBdd>> = vec![None; dag.nodes.len()];
        let get = |built: &[Option<OxiddBdd>], r: NodeRef| -> Option<OxiddBdd> {
            match r {
                NodeRef::False => Some(self.constant(false)),
                NodeRef::True => Some(self.constant(true)),
                NodeRef::Node(j) => built.get(j as usize).cloned().flatten(),
            }
        };
        let start = match root {
            NodeRef::Node(i) => i as usize,
            other => return get(&built, other).ok_or_else(|| self.nodes_limit()),
        };
        // Children come before parents in a DAG, but import only the root's cone.
        let mut needed = vec![false; dag.nodes.len()];
        if let Some(slot) = needed.get_mut(start) {
            *slot = true;
        }
        for i in (0..=start.min(dag.nodes.len().saturating_sub(1))).rev() {
            if needed.get(i).copied().unwrap_or(false) {
                if let Some(n) = dag.nodes.get(i) {
                    for c in [n.lo, n.hi] {
                        if let NodeRef::Node(j) = c {
                            if let Some(slot) = needed.get_mut(j as usize) {
                                *slot = true;
                            }
                        }
                    }
                }
            }
        }
        for (i, n) in dag.nodes.iter().enumerate().take(start + 1) {
            if !needed[i] {
                continue;
            }
            let (Some(hi), Some(lo)) = (get(&built, n.hi), get(&built, n.lo)) else {
                // A child after its parent: not a DAG this crate wrote.
                return Err(self.nodes_limit());
            };
            built[i] = Some(self.ite(&OxiddBdd(self.lit(n.var)), &hi, &lo)?);
        }
        get(&built, root).ok_or_else(|| self.nodes_limit())
    }
}
