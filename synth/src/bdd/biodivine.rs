//! [`Engine`] on `biodivine-lib-bdd`: array-based BDDs, no shared unique table, canonical
//! node order (so structural equality is functional equality).

use super::{Budget, Dag, DagNode, Engine, Exhausted, NodeRef, Op, Var};
use biodivine_lib_bdd::{op_function, Bdd, BddNode, BddVariable, BddVariableSet};
use std::cell::Cell;
use std::collections::HashMap;

/// The biodivine-lib-bdd engine.
#[derive(Debug)]
pub struct Biodivine {
    set: BddVariableSet,
    budget: Budget,
    peak: Cell<usize>,
}

impl Biodivine {
    fn bvar(v: Var) -> BddVariable {
        BddVariable::from_index(v.index())
    }

    /// Record a result's size and enforce the budget.
    fn track(&self, b: Bdd) -> Result<Bdd, Exhausted> {
        let n = b.size();
        if n > self.peak.get() {
            self.peak.set(n);
        }
        if let Some(limit) = self.budget.max_nodes {
            if n > limit {
                return Err(Exhausted::Nodes { limit });
            }
        }
        self.budget.check_time()?;
        Ok(b)
    }

    fn bvars(vars: &[Var]) -> Vec<BddVariable> {
        vars.iter().map(|v| Self::bvar(*v)).collect()
    }

    fn op_fn(op: Op) -> fn(Option<bool>, Option<bool>) -> Option<bool> {
        match op {
            Op::And => op_function::and,
            Op::Or => op_function::or,
            Op::Xor => op_function::xor,
            Op::Iff => op_function::iff,
            Op::Imp => op_function::imp,
            Op::AndNot => op_function::and_not,
        }
    }

    /// Vector compose by one ITE per node, bottom-up. Always correct (simultaneous semantics),
    /// used when a substituted function mentions another substituted variable.
    fn compose_ite(&self, a: &Bdd, subst: &HashMap<Var, Bdd>) -> Result<Bdd, Exhausted> {
        let nodes = a.clone().to_nodes();
        let mut res: Vec<Bdd> = Vec::with_capacity(nodes.len());
        res.push(self.constant(false));
        res.push(self.constant(true));
        for n in nodes.iter().skip(2) {
            let v = Var(n.var.to_index() as u32);
            let f = subst
                .get(&v)
                .cloned()
                .unwrap_or_else(|| self.literal(v, true));
            let hi = &res[n.high_link.to_index()];
            let lo = &res[n.low_link.to_index()];
            let r = self.ite(&f, hi, lo)?;
            res.push(r);
        }
        Ok(res.pop().expect("root"))
    }
}

impl Engine for Biodivine {
    type Bdd = Bdd;
    const NAME: &'static str = "biodivine";

    fn new(num_vars: u32, budget: Budget) -> Self {
        let n = u16::try_from(num_vars).unwrap_or(u16::MAX - 1);
        Biodivine {
            set: BddVariableSet::new_anonymous(n),
            budget,
            peak: Cell::new(0),
        }
    }

    fn num_vars(&self) -> u32 {
        self.set.num_vars() as u32
    }

    fn budget(&self) -> &Budget {
        &self.budget
    }

    fn peak_nodes(&self) -> usize {
        self.peak.get()
    }

    fn constant(&self, value: bool) -> Bdd {
        if value {
            self.set.mk_true()
        } else {
            self.set.mk_false()
        }
    }

    fn literal(&self, v: Var, positive: bool) -> Bdd {
        self.set.mk_literal(Self::bvar(v), positive)
    }

    fn not(&self, a: &Bdd) -> Bdd {
        a.not()
    }

    fn apply(&self, op: Op, a: &Bdd, b: &Bdd) -> Result<Bdd, Exhausted> {
        let f = Self::op_fn(op);
        let r = match self.budget.max_nodes {
            Some(limit) => {
                Bdd::binary_op_with_limit(limit, a, b, f).ok_or(Exhausted::Nodes { limit })?
            }
            None => Bdd::binary_op(a, b, f),
        };
        self.track(r)
    }

    fn ite(&self, c: &Bdd, t: &Bdd, e: &Bdd) -> Result<Bdd, Exhausted> {
        if c.is_true() {
            return Ok(t.clone());
        }
        if c.is_false() {
            return Ok(e.clone());
        }
        self.track(Bdd::if_then_else(c, t, e))
    }

    fn exists(&self, a: &Bdd, vars: &[Var]) -> Result<Bdd, Exhausted> {
        if vars.is_empty() {
            return Ok(a.clone());
        }
        self.track(a.exists(&Self::bvars(vars)))
    }

    fn forall(&self, a: &Bdd, vars: &[Var]) -> Result<Bdd, Exhausted> {
        if vars.is_empty() {
            return Ok(a.clone());
        }
        self.track(a.for_all(&Self::bvars(vars)))
    }

    fn apply_exists(&self, op: Op, a: &Bdd, b: &Bdd, vars: &[Var]) -> Result<Bdd, Exhausted> {
        self.budget.check_time()?;
        let r = Bdd::binary_op_with_exists(a, b, Self::op_fn(op), &Self::bvars(vars));
        self.track(r)
    }

    fn apply_forall(&self, op: Op, a: &Bdd, b: &Bdd, vars: &[Var]) -> Result<Bdd, Exhausted> {
        self.budget.check_time()?;
        let r = Bdd::binary_op_with_for_all(a, b, Self::op_fn(op), &Self::bvars(vars));
        self.track(r)
    }

    fn restrict(&self, a: &Bdd, assignment: &[(Var, bool)]) -> Bdd {
        let vals: Vec<(BddVariable, bool)> = assignment
            .iter()
            .map(|(v, b)| (Self::bvar(*v), *b))
            .collect();
        a.restrict(&vals)
    }

    fn compose(&self, a: &Bdd, subst: &[(Var, Bdd)]) -> Result<Bdd, Exhausted> {
        let support = self.support(a);
        let relevant: Vec<&(Var, Bdd)> = subst
            .iter()
            .filter(|(v, _)| support.binary_search(v).is_ok())
            .collect();
        if relevant.is_empty() {
            return Ok(a.clone());
        }
        let substituted: Vec<Var> = relevant.iter().map(|(v, _)| *v).collect();
        let clash = relevant.iter().any(|(_, f)| {
            self.support(f)
                .iter()
                .any(|w| substituted.binary_search(w).is_ok() || substituted.contains(w))
        });
        if clash {
            let map: HashMap<Var, Bdd> = relevant.iter().map(|(v, f)| (*v, f.clone())).collect();
            return self.compose_ite(a, &map);
        }
        // Safe sequential substitution, deepest variable first: exists v. (a & (v <-> f)).
        let mut order = relevant;
        order.sort_by_key(|x| std::cmp::Reverse(x.0));
        let mut acc = a.clone();
        for (v, f) in order {
            let eq = self.iff(&self.literal(*v, true), f)?;
            acc = self.apply_exists(Op::And, &acc, &eq, &[*v])?;
        }
        Ok(acc)
    }

    fn rename(&self, a: &Bdd, map: &[(Var, Var)]) -> Result<Bdd, Exhausted> {
        // Structural relabelling is exact when the renamed support keeps its relative order
        // (e.g. current -> next with interleaved bits); otherwise fall back to composition.
        let lookup: HashMap<u32, u32> = map.iter().map(|(f, t)| (f.0, t.0)).collect();
        let support = self.support(a);
        let mapped: Vec<u32> = support
            .iter()
            .map(|v| *lookup.get(&v.0).unwrap_or(&v.0))
            .collect();
        let monotone = mapped.windows(2).all(|w| w[0] < w[1]);
        let in_range = mapped.iter().all(|v| *v < self.num_vars());
        if !monotone || !in_range {
            let subst: Vec<(Var, Bdd)> = map.iter().map(|(f, t)| (*f, self.var(*t))).collect();
            return self.compose(a, &subst);
        }
        let nodes: Vec<BddNode> = a
            .clone()
            .to_nodes()
            .into_iter()
            .enumerate()
            .map(|(i, n)| {
                if i < 2 {
                    n
                } else {
                    let v = *lookup
                        .get(&(n.var.to_index() as u32))
                        .unwrap_or(&(n.var.to_index() as u32));
                    BddNode::mk_node(BddVariable::from_index(v as usize), n.low_link, n.high_link)
                }
            })
            .collect();
        match Bdd::from_nodes(&nodes) {
            Ok(b) => Ok(b),
            Err(_) => {
                let subst: Vec<(Var, Bdd)> = map.iter().map(|(f, t)| (*f, self.var(*t))).collect();
                self.compose(a, &subst)
            }
        }
    }

    fn is_const(&self, a: &Bdd, value: bool) -> bool {
        if value {
            a.is_true()
        } else {
            a.is_false()
        }
    }

    fn node_count(&self, a: &Bdd) -> usize {
        a.size().saturating_sub(2)
    }

    fn support(&self, a: &Bdd) -> Vec<Var> {
        let mut s: Vec<Var> = a
            .support_set()
            .into_iter()
            .map(|v| Var(v.to_index() as u32))
            .collect();
        s.sort();
        s
    }

    fn eval(&self, a: &Bdd, assignment: &[bool]) -> bool {
        let mut p = a.root_pointer();
        loop {
            if p.is_zero() {
                return false;
            }
            if p.is_one() {
                return true;
            }
            let v = a.var_of(p).to_index();
            p = if assignment[v] {
                a.high_link_of(p)
            } else {
                a.low_link_of(p)
            };
        }
    }

    fn sat_count(&self, a: &Bdd) -> f64 {
        a.cardinality()
    }

    fn pick_cube(&self, a: &Bdd) -> Option<Vec<(Var, bool)>> {
        a.first_clause().map(|c| {
            c.to_values()
                .into_iter()
                .map(|(v, b)| (Var(v.to_index() as u32), b))
                .collect()
        })
    }

    fn to_dag(&self, roots: &[Bdd]) -> Dag {
        let mut dag = Dag::default();
        let mut unique: HashMap<DagNode, u32> = HashMap::new();
        for b in roots {
            let mut map: Vec<NodeRef> = vec![NodeRef::False, NodeRef::True];
            let nodes = b.clone().to_nodes();
            for n in nodes.iter().skip(2) {
                let node = DagNode {
                    var: Var(n.var.to_index() as u32),
                    lo: map[n.low_link.to_index()],
                    hi: map[n.high_link.to_index()],
                };
                let id = *unique.entry(node).or_insert_with(|| {
                    dag.nodes.push(node);
                    (dag.nodes.len() - 1) as u32
                });
                map.push(NodeRef::Node(id));
            }
            let root = if b.is_false() {
                NodeRef::False
            } else if b.is_true() {
                NodeRef::True
            } else {
                *map.last().expect("root")
            };
            dag.roots.push(root);
        }
        dag
    }

    fn import_dag(&self, dag: &Dag, root: NodeRef) -> Result<Bdd, Exhausted> {
        let start = match root {
            NodeRef::False => return Ok(self.constant(false)),
            NodeRef::True => return Ok(self.constant(true)),
            NodeRef::Node(i) => i,
        };
        if let Some(b) = self.import_ordered(dag, start) {
            return Ok(b);
        }
        // Rebuild through the engine's own operations so the result is canonical even if
        // the DAG was not reduced or not ordered like this engine expects.
        let mut memo: HashMap<u32, Bdd> = HashMap::new();
        let mut stack: Vec<u32> = vec![start];
        while let Some(&i) = stack.last() {
            if memo.contains_key(&i) {
                stack.pop();
                continue;
            }
            let n = dag.nodes[i as usize];
            let mut ready = true;
            for c in [n.hi, n.lo] {
                if let NodeRef::Node(j) = c {
                    if !memo.contains_key(&j) {
                        stack.push(j);
                        ready = false;
                    }
                }
            }
            if ready {
                let get = |r: NodeRef| match r {
                    NodeRef::False => self.constant(false),
                    NodeRef::True => self.constant(true),
                    NodeRef::Node(j) => memo[&j].clone(),
                };
                let (hi, lo) = (get(n.hi), get(n.lo));
                let r = self.ite(&self.literal(n.var, true), &hi, &lo)?;
                memo.insert(i, r);
                stack.pop();
            }
        }
        Ok(memo.remove(&start).expect("root built"))
    }
}

impl Biodivine {
    /// The fast path of [`Engine::import_dag`]: when every node of the DAG reachable from
    /// `root` has children strictly below it in this engine's order (`Dag` from `to_dag` or
    /// from the ADDs of optimal control), build the node array directly and canonicalize it
    /// with one apply (linear), instead of one `ite` per node. `None` sends the caller to the
    /// general path.
    fn import_ordered(&self, dag: &Dag, root: u32) -> Option<Bdd> {
        let n = self.set.num_vars();
        let num = BddVariable::from_index(n as usize);
        let mut nodes = vec![BddNode::mk_zero(n), BddNode::mk_one(n)];
        let mut at: HashMap<u32, u32> = HashMap::new();
        // Children first (explicit stack), checking the order on the way.
        let mut stack: Vec<(u32, bool)> = vec![(root, false)];
        while let Some((i, done)) = stack.pop() {
            if at.contains_key(&i) {
                continue;
            }
            let d = *dag.nodes.get(i as usize)?;
            if d.var.0 >= u32::from(n) {
                return None;
            }
            let var = BddVariable::from_index(d.var.0 as usize);
            if !done {
                stack.push((i, true));
                for c in [d.hi, d.lo] {
                    if let NodeRef::Node(j) = c {
                        // Strictly increasing variables along edges (so no cycles either).
                        if dag.nodes.get(j as usize)?.var.0 <= d.var.0 {
                            return None;
                        }
                        stack.push((j, false));
                    }
                }
                continue;
            }
            let link = |r: NodeRef| -> Option<(biodivine_lib_bdd::BddPointer, BddVariable)> {
                match r {
                    NodeRef::False => Some((biodivine_lib_bdd::BddPointer::zero(), num)),
                    NodeRef::True => Some((biodivine_lib_bdd::BddPointer::one(), num)),
                    NodeRef::Node(j) => {
                        let k = *at.get(&j)?;
                        let v = nodes.get(k as usize)?.var;
                        Some((biodivine_lib_bdd::BddPointer::from_index(k as usize), v))
                    }
                }
            };
            let (lo, lv) = link(d.lo)?;
            let (hi, hv) = link(d.hi)?;
            if lv <= var || hv <= var {
                return None;
            }
            at.insert(i, nodes.len() as u32);
            nodes.push(BddNode::mk_node(var, lo, hi));
        }
        let raw = Bdd::from_nodes(&nodes).ok()?;
        // One apply rebuilds it reduced and in the engine's canonical layout.
        Some(raw.and(&raw))
    }
}
