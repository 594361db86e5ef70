//! Compiled software evaluation of BDDs and controllers: a flat array of decision nodes
//! with `u32` links, shared across outputs, walked over a bit-packed assignment. Building
//! goes once through [`Engine::to_dag`]; evaluating never allocates and never touches the
//! BDD library, so it is the fast step function for simulation loops (`dcs run`,
//! `dcs sim`). [`Controller::apply`] stays the reference it is tested against.

use crate::bdd::{Dag, Engine, NodeRef, Var};
use crate::game::Signal;
use crate::solve::Controller;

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
#[derive(Clone, Debug, PartialEq, Eq, Hash, Default)]
pub struct Packed {
    words: Vec<u64>,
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
            let m = 1u64 << (v.0 & 63);
            if value {
                *w |= m;
            } else {
                *w &= !m;
            }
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

/// A triangulated [`Controller`] compiled for fast software evaluation: one shared node
/// array, one root per controllable bit, evaluated in triangulation order.
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct CompiledController {
    dag: CompiledDag,
    outputs: Vec<u32>,
}

impl CompiledController {
    /// Compile `ctl`, whose diagrams live in `engine`.
    pub fn new<E: Engine>(ctl: &Controller<E>, engine: &E) -> Self {
        let roots: Vec<E::Bdd> = ctl.funcs.iter().map(|(_, f)| f.clone()).collect();
        CompiledController {
            dag: CompiledDag::new(engine, &roots),
            outputs: ctl.funcs.iter().map(|(v, _)| v.0).collect(),
        }
    }

    /// One tick: read state and input bits of `a`, write every controllable bit, in order
    /// (later bits may read earlier ones). Same contract as [`Controller::apply`].
    #[inline]
    pub fn apply(&self, a: &mut Packed) {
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

    /// Steps of one tick's walks: the sum over the controllable bits of the depth (longest
    /// path) of their BDDs.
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
}
