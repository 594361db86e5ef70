//! A deliberately simple explicit-state game solver: the reference for the differential tests.
//!
//! It enumerates every state, input and control valuation of a small [`Model`], evaluates the
//! predicates of `docs/semantics.md` with the reference interpreter [`Model::eval`], and runs
//! the fixpoints of that page literally on plain `Vec<bool>` sets. No BDDs, no cleverness.
//!
//! Indexing: states, inputs and controls are numbered in mixed radix over their variables in
//! declaration order (first variable most significant). A move `(s, u, c)` has index
//! `(s * nu + u) * nc + c`.

#![allow(dead_code)]

pub mod optimal;

use synth::{Domain, ExprId, Goal, Model, Role, VarId};

/// Largest model the oracle accepts.
pub const MAX_STATES: usize = 4096;
/// Largest number of input valuations.
pub const MAX_INPUTS: usize = 64;
/// Largest number of control valuations.
pub const MAX_CONTROLS: usize = 64;

/// All values of a domain, ascending.
pub fn values(d: Domain) -> Vec<i64> {
    match d {
        Domain::Bool => vec![0, 1],
        Domain::Int { lo, hi } => (lo..=hi).collect(),
    }
}

/// Every valuation of `vars` (mixed radix, first variable most significant).
fn product(m: &Model, vars: &[VarId]) -> Vec<Vec<i64>> {
    let mut out: Vec<Vec<i64>> = vec![vec![]];
    for v in vars {
        let vals = values(m.var(*v).domain);
        let mut next = Vec::with_capacity(out.len() * vals.len());
        for prefix in &out {
            for x in &vals {
                let mut p = prefix.clone();
                p.push(*x);
                next.push(p);
            }
        }
        out = next;
    }
    out
}

/// The explicit game of a model.
pub struct Oracle<'m> {
    /// The model.
    pub m: &'m Model,
    /// State variables in declaration order.
    pub svars: Vec<VarId>,
    /// Input variables.
    pub ivars: Vec<VarId>,
    /// Control variables.
    pub cvars: Vec<VarId>,
    /// Every state (values of `svars`).
    pub states: Vec<Vec<i64>>,
    /// Every input valuation.
    pub inputs: Vec<Vec<i64>>,
    /// Every control valuation.
    pub controls: Vec<Vec<i64>>,
    /// `init(s)`.
    pub init: Vec<bool>,
    /// `assume(s, u)`, index `s * nu + u`.
    pub assume: Vec<bool>,
    /// `safe(s, u, c)` (invariants and range obligations).
    pub safe: Vec<bool>,
    /// `next(s, u, c)` when every transition is defined and in range.
    pub next: Vec<Option<usize>>,
    /// The liveness sections in solving order (recurrent, attractive, reachable).
    pub sections: Vec<(Goal, Vec<bool>)>,
}

/// What the oracle computes.
#[derive(Clone, Debug)]
pub struct OracleSolution {
    /// The winning region.
    pub region: Vec<bool>,
    /// The maximally permissive controller K(s, u, c).
    pub k: Vec<bool>,
    /// The safety region `W_s` (before any liveness section).
    pub safety: Vec<bool>,
    /// The attractor of the attractive section, when there is one.
    pub attractor: Option<Vec<bool>>,
    /// Realizability.
    pub realizable: bool,
}

/// Conjunction of clauses; undefined counts as false.
fn holds(m: &Model, clauses: &[ExprId], env: &dyn Fn(VarId) -> i64) -> bool {
    clauses
        .iter()
        .all(|c| m.eval(*c, env).map(|v| v.as_bool()).unwrap_or(false))
}

impl<'m> Oracle<'m> {
    /// Enumerate a model. Panics when it is too big for explicit enumeration.
    pub fn new(m: &'m Model) -> Self {
        let svars = m.vars_with(Role::State);
        let ivars = m.vars_with(Role::Input);
        let cvars = m.vars_with(Role::Controllable);
        let states = product(m, &svars);
        let inputs = product(m, &ivars);
        let controls = product(m, &cvars);
        assert!(states.len() <= MAX_STATES, "too many states for the oracle");
        assert!(inputs.len() <= MAX_INPUTS, "too many inputs for the oracle");
        assert!(
            controls.len() <= MAX_CONTROLS,
            "too many controls for the oracle"
        );
        let (ns, nu, nc) = (states.len(), inputs.len(), controls.len());
        let mut env = vec![0i64; m.vars.len()];
        let put = |env: &mut Vec<i64>, vars: &[VarId], vals: &[i64]| {
            for (v, x) in vars.iter().zip(vals) {
                env[v.0 as usize] = *x;
            }
        };
        let cl = |cs: &[synth::Clause]| cs.iter().map(|c| c.expr).collect::<Vec<_>>();
        let (ini, asm, inv) = (cl(&m.initial), cl(&m.assertions), cl(&m.invariants));

        let mut init = vec![false; ns];
        let mut assume = vec![false; ns * nu];
        let mut safe = vec![false; ns * nu * nc];
        let mut next = vec![None; ns * nu * nc];
        for (s, sv) in states.iter().enumerate() {
            put(&mut env, &svars, sv);
            init[s] = holds(m, &ini, &|v| env[v.0 as usize]);
            for (u, uv) in inputs.iter().enumerate() {
                put(&mut env, &ivars, uv);
                assume[s * nu + u] = holds(m, &asm, &|v| env[v.0 as usize]);
                for (c, cv) in controls.iter().enumerate() {
                    put(&mut env, &cvars, cv);
                    let i = (s * nu + u) * nc + c;
                    let inv_ok = holds(m, &inv, &|v| env[v.0 as usize]);
                    // Range obligations: every transition defined and inside the domain.
                    let mut nv = sv.clone();
                    let mut ok = true;
                    for (k, x) in svars.iter().enumerate() {
                        if let Some(e) = m.transition(*x) {
                            match m.eval(e, &|v| env[v.0 as usize]) {
                                Ok(val) => {
                                    let val = val.as_int();
                                    if values(m.var(*x).domain).contains(&val) {
                                        nv[k] = val;
                                    } else {
                                        ok = false;
                                    }
                                }
                                Err(_) => ok = false,
                            }
                        }
                    }
                    if ok {
                        next[i] = o_index(m, &svars, &nv);
                        assert!(next[i].is_some());
                    }
                    safe[i] = inv_ok && ok;
                }
            }
        }
        let mut sections = vec![];
        for (goal, cs) in [
            (Goal::Recurrent, &m.recurrent),
            (Goal::Attractive, &m.attractive),
            (Goal::Reachable, &m.reachable),
        ] {
            if cs.is_empty() {
                continue;
            }
            let cs = cl(cs);
            let t = states
                .iter()
                .map(|sv| {
                    put(&mut env, &svars, sv);
                    holds(m, &cs, &|v| env[v.0 as usize])
                })
                .collect();
            sections.push((goal, t));
        }
        Oracle {
            m,
            svars,
            ivars,
            cvars,
            states,
            inputs,
            controls,
            init,
            assume,
            safe,
            next,
            sections,
        }
    }

    /// Number of states.
    pub fn ns(&self) -> usize {
        self.states.len()
    }
    /// Number of input valuations.
    pub fn nu(&self) -> usize {
        self.inputs.len()
    }
    /// Number of control valuations.
    pub fn nc(&self) -> usize {
        self.controls.len()
    }
    /// Index of a move.
    pub fn idx(&self, s: usize, u: usize, c: usize) -> usize {
        (s * self.nu() + u) * self.nc() + c
    }
    /// Index of a state given by the values of its variables.
    pub fn state_index(&self, vals: &[i64]) -> Option<usize> {
        o_index(self.m, &self.svars, vals)
    }
    /// Index of a control valuation.
    pub fn control_index(&self, vals: &[i64]) -> Option<usize> {
        o_index(self.m, &self.cvars, vals)
    }
    /// Does `s` have an admissible input?
    pub fn has_admissible(&self, s: usize) -> bool {
        (0..self.nu()).any(|u| self.assume[s * self.nu() + u])
    }

    /// A state as `x0=1 x1=-1` text.
    pub fn show_state(&self, s: usize) -> String {
        show_vals(self.m, &self.svars, &self.states[s])
    }
    /// An input valuation as text.
    pub fn show_input(&self, u: usize) -> String {
        show_vals(self.m, &self.ivars, &self.inputs[u])
    }
    /// A control valuation as text.
    pub fn show_control(&self, c: usize) -> String {
        show_vals(self.m, &self.cvars, &self.controls[c])
    }

    /// `K₀ = assume ∧ safe`.
    pub fn k0(&self) -> Vec<bool> {
        let mut k = vec![false; self.safe.len()];
        for s in 0..self.ns() {
            for u in 0..self.nu() {
                for c in 0..self.nc() {
                    let i = self.idx(s, u, c);
                    k[i] = self.assume[s * self.nu() + u] && self.safe[i];
                }
            }
        }
        k
    }

    /// `K ∧ keep(s, u, c, next)`.
    fn restrict(&self, k: &[bool], keep: &dyn Fn(usize, usize, usize, usize) -> bool) -> Vec<bool> {
        let mut r = vec![false; k.len()];
        for s in 0..self.ns() {
            for u in 0..self.nu() {
                for c in 0..self.nc() {
                    let i = self.idx(s, u, c);
                    if let (true, Some(n)) = (k[i], self.next[i]) {
                        r[i] = keep(s, u, c, n);
                    }
                }
            }
        }
        r
    }

    /// `CPre_K(Y)`: some admissible input exists, and every admissible input has an allowed
    /// choice that lands in `Y`.
    pub fn cpre(&self, k: &[bool], y: &[bool]) -> Vec<bool> {
        (0..self.ns())
            .map(|s| {
                let mut any = false;
                for u in 0..self.nu() {
                    if !self.assume[s * self.nu() + u] {
                        continue;
                    }
                    any = true;
                    let ok = (0..self.nc()).any(|c| {
                        let i = self.idx(s, u, c);
                        k[i] && self.next[i].is_some_and(|n| y[n])
                    });
                    if !ok {
                        return false;
                    }
                }
                any
            })
            .collect()
    }

    /// `{ s | ∃u ∃c. K(s,u,c) ∧ next ∈ Y }`.
    fn epre(&self, k: &[bool], y: &[bool]) -> Vec<bool> {
        (0..self.ns())
            .map(|s| {
                (0..self.nu()).any(|u| {
                    (0..self.nc()).any(|c| {
                        let i = self.idx(s, u, c);
                        k[i] && self.next[i].is_some_and(|n| y[n])
                    })
                })
            })
            .collect()
    }

    /// Solve the game exactly as `docs/semantics.md` says.
    pub fn solve(&self) -> OracleSolution {
        let ns = self.ns();
        // 1. Safety.
        let k0 = self.k0();
        let mut w = vec![true; ns];
        loop {
            let z = self.cpre(&k0, &w);
            if z == w {
                break;
            }
            w = z;
        }
        let mut k = self.restrict(&k0, &|s, _, _, n| w[s] && w[n]);
        let safety = w.clone();
        let mut attractor = None;

        for (goal, t) in &self.sections {
            match goal {
                Goal::Recurrent => {
                    let mut z = w.clone();
                    let wb = loop {
                        let rz = and(t, &self.cpre(&k, &z));
                        let mut y = vec![false; ns];
                        loop {
                            let y2 = or(&rz, &self.cpre(&k, &y));
                            if y2 == y {
                                break;
                            }
                            y = y2;
                        }
                        let z2 = and(&y, &w);
                        if z2 == z {
                            break z;
                        }
                        z = z2;
                    };
                    let r1 = and(t, &self.cpre(&k, &wb));
                    let rank = layers(&r1, |l| and(&wb, &self.cpre(&k, l)));
                    for s in 0..ns {
                        assert_eq!(wb[s], rank[s] != usize::MAX, "Büchi layers cover W_b");
                    }
                    k = self.restrict(&k, &|s, _, _, n| {
                        wb[s] && wb[n] && (r1[s] || rank[n] < rank[s])
                    });
                    w = wb;
                }
                Goal::Attractive => {
                    let a0 = and(t, &w);
                    let rank = layers(&a0, |l| and(&w, &self.cpre(&k, l)));
                    let a: Vec<bool> = rank.iter().map(|r| *r != usize::MAX).collect();
                    k = self.restrict(&k, &|s, _, _, n| {
                        w[s] && w[n] && (t[s] || !a[s] || rank[n] < rank[s])
                    });
                    attractor = Some(a);
                }
                Goal::Reachable => {
                    let mut z = w.clone();
                    loop {
                        let tz = and(t, &z);
                        let rank = layers(&tz, |l| and(&z, &self.epre(&k, &and(l, &z))));
                        let e: Vec<bool> = rank.iter().map(|r| *r != usize::MAX).collect();
                        let mut v = z.clone();
                        loop {
                            let v2 = and(&and(&v, &e), &self.cpre(&k, &v));
                            if v2 == v {
                                break;
                            }
                            v = v2;
                        }
                        if v == z {
                            break;
                        }
                        z = v;
                    }
                    let tz = and(t, &z);
                    let rank = layers(&tz, |l| and(&z, &self.epre(&k, &and(l, &z))));
                    for s in 0..ns {
                        assert_eq!(z[s], rank[s] != usize::MAX, "EF layers cover Z");
                    }
                    let closer = |s: usize, u: usize| {
                        (0..self.nc()).any(|c| {
                            let i = self.idx(s, u, c);
                            k[i] && self.next[i].is_some_and(|n| z[n] && rank[n] < rank[s])
                        })
                    };
                    k = self.restrict(&k, &|s, u, _, n| {
                        z[s] && z[n] && (t[s] || rank[n] < rank[s] || !closer(s, u))
                    });
                    w = z;
                }
            }
        }
        let in_a = |s: usize| match &attractor {
            Some(a) => a[s],
            None => true,
        };
        let realizable = (0..ns).all(|s| !self.init[s] || (w[s] && in_a(s)));
        OracleSolution {
            region: w,
            k,
            safety,
            attractor,
            realizable,
        }
    }

    /// Check a deterministic controller `(s, u) -> c` (`None`: a value outside the control
    /// domains) on the explicit closed loop from the initial states: deadlock-freedom, safety
    /// and every liveness section, directly on the graph. Returns the violations found (empty
    /// means the controller is correct).
    pub fn closed_loop(&self, ctl: &dyn Fn(usize, usize) -> Option<usize>) -> Vec<String> {
        let ns = self.ns();
        let mut fails = vec![];
        let mut reach = vec![false; ns];
        let mut succ: Vec<Vec<usize>> = vec![vec![]; ns];
        let mut stack: Vec<usize> = (0..ns).filter(|s| self.init[*s]).collect();
        for s in &stack {
            reach[*s] = true;
        }
        while let Some(s) = stack.pop() {
            if !self.has_admissible(s) {
                fails.push(format!("deadlock in {}", self.show_state(s)));
            }
            for u in 0..self.nu() {
                if !self.assume[s * self.nu() + u] {
                    continue;
                }
                let Some(c) = ctl(s, u) else {
                    fails.push(format!(
                        "control outside its domain in {} / {}",
                        self.show_state(s),
                        self.show_input(u)
                    ));
                    continue;
                };
                let i = self.idx(s, u, c);
                match (self.safe[i], self.next[i]) {
                    (true, Some(n)) => {
                        succ[s].push(n);
                        if !reach[n] {
                            reach[n] = true;
                            stack.push(n);
                        }
                    }
                    _ => fails.push(format!(
                        "unsafe move in {} / {} / {}",
                        self.show_state(s),
                        self.show_input(u),
                        self.show_control(c)
                    )),
                }
            }
        }
        if !fails.is_empty() {
            return fails;
        }
        for (goal, t) in &self.sections {
            match goal {
                Goal::Recurrent => {
                    // No cycle among reachable non-target states.
                    let nodes: Vec<bool> = (0..ns).map(|s| reach[s] && !t[s]).collect();
                    if has_cycle(&nodes, &succ) {
                        fails.push("recurrent: a reachable cycle avoids the target".into());
                    }
                }
                Goal::Attractive => {
                    // States reachable from init through non-target states only: acyclic.
                    let mut seen = vec![false; ns];
                    let mut st: Vec<usize> = (0..ns).filter(|s| self.init[*s] && !t[*s]).collect();
                    for s in &st {
                        seen[*s] = true;
                    }
                    while let Some(s) = st.pop() {
                        for n in &succ[s] {
                            if !t[*n] && !seen[*n] {
                                seen[*n] = true;
                                st.push(*n);
                            }
                        }
                    }
                    if has_cycle(&seen, &succ) {
                        fails.push("attractive: a run never reaches the target".into());
                    }
                }
                Goal::Reachable => {
                    // Every reachable state can reach the target (backward closure).
                    let mut can = vec![false; ns];
                    for s in 0..ns {
                        can[s] = reach[s] && t[s];
                    }
                    loop {
                        let mut changed = false;
                        for s in 0..ns {
                            if reach[s] && !can[s] && succ[s].iter().any(|n| can[*n]) {
                                can[s] = true;
                                changed = true;
                            }
                        }
                        if !changed {
                            break;
                        }
                    }
                    if let Some(s) = (0..ns).find(|s| reach[*s] && !can[*s]) {
                        fails.push(format!(
                            "reachable: the target is unreachable from {}",
                            self.show_state(s)
                        ));
                    }
                }
            }
        }
        fails
    }
}

fn o_index(m: &Model, vars: &[VarId], vals: &[i64]) -> Option<usize> {
    let mut i = 0usize;
    for (v, x) in vars.iter().zip(vals) {
        let vs = values(m.var(*v).domain);
        let k = vs.iter().position(|y| y == x)?;
        i = i * vs.len() + k;
    }
    Some(i)
}

fn show_vals(m: &Model, vars: &[VarId], vals: &[i64]) -> String {
    vars.iter()
        .zip(vals)
        .map(|(v, x)| format!("{}={x}", m.var(*v).name))
        .collect::<Vec<_>>()
        .join(" ")
}

/// Pointwise and.
pub fn and(a: &[bool], b: &[bool]) -> Vec<bool> {
    a.iter().zip(b).map(|(x, y)| *x && *y).collect()
}

/// Pointwise or.
pub fn or(a: &[bool], b: &[bool]) -> Vec<bool> {
    a.iter().zip(b).map(|(x, y)| *x || *y).collect()
}

/// Layers `L₀ = base`, `L_{k+1} = L_k ∪ step(L_k)`; returns the rank of every state
/// (`usize::MAX` outside the union).
fn layers(base: &[bool], step: impl Fn(&[bool]) -> Vec<bool>) -> Vec<usize> {
    let mut rank: Vec<usize> = base
        .iter()
        .map(|b| if *b { 0 } else { usize::MAX })
        .collect();
    let mut l = base.to_vec();
    let mut k = 0;
    loop {
        k += 1;
        let l2 = or(&l, &step(&l));
        if l2 == l {
            return rank;
        }
        for s in 0..l.len() {
            if l2[s] && !l[s] {
                rank[s] = k;
            }
        }
        l = l2;
    }
}

/// Is there a cycle in the subgraph induced by `nodes`? (Kahn's algorithm.)
fn has_cycle(nodes: &[bool], succ: &[Vec<usize>]) -> bool {
    let n = nodes.len();
    let mut indeg = vec![0usize; n];
    for s in 0..n {
        if nodes[s] {
            for t in &succ[s] {
                if nodes[*t] {
                    indeg[*t] += 1;
                }
            }
        }
    }
    let mut queue: Vec<usize> = (0..n).filter(|s| nodes[*s] && indeg[*s] == 0).collect();
    let mut removed = 0;
    while let Some(s) = queue.pop() {
        removed += 1;
        for t in &succ[s] {
            if nodes[*t] {
                indeg[*t] -= 1;
                if indeg[*t] == 0 {
                    queue.push(*t);
                }
            }
        }
    }
    removed < nodes.iter().filter(|b| **b).count()
}

// ----- Bridge to the symbolic game (value encoding only; no BDD operations) ---------------

/// Where each model variable lives in a [`synth::Game`]: its [`synth::Signal`].
pub struct Layout {
    /// Number of BDD variables of the game.
    pub nvars: usize,
    /// For each model variable (by index), its signal in `game.signals`.
    pub sig: Vec<usize>,
}

impl Layout {
    /// Match every model variable with the signal of the same name and role.
    pub fn new<E: synth::Engine>(m: &Model, game: &synth::Game<E>) -> Result<Self, String> {
        let mut sig = vec![];
        for v in &m.vars {
            let role = match v.role {
                Role::State => synth::BitRole::State,
                Role::Input => synth::BitRole::Input,
                Role::Controllable => synth::BitRole::Control,
            };
            let i = game
                .signals
                .iter()
                .position(|s| s.name == v.name && s.role == role)
                .ok_or_else(|| format!("no signal for variable {} ({:?})", v.name, role))?;
            let s = &game.signals[i];
            let (lo, hi) = match v.domain {
                Domain::Bool => (0, 1),
                Domain::Int { lo, hi } => (lo, hi),
            };
            let top = s.offset + (1i64 << s.bits.len()) - 1;
            if s.offset > lo || s.max < hi || top < hi {
                return Err(format!(
                    "signal {} (offset {}, max {}, {} bits) cannot hold {lo}..{hi}",
                    s.name,
                    s.offset,
                    s.max,
                    s.bits.len()
                ));
            }
            sig.push(i);
        }
        Ok(Layout {
            nvars: game.engine.num_vars() as usize,
            sig,
        })
    }

    /// Write the values of `vars` into an assignment.
    pub fn write<E: synth::Engine>(
        &self,
        game: &synth::Game<E>,
        vars: &[VarId],
        vals: &[i64],
        a: &mut [bool],
    ) {
        for (v, x) in vars.iter().zip(vals) {
            game.signals[self.sig[v.0 as usize]].encode(*x, a);
        }
    }

    /// A full assignment for state `s`, input `u` and control `c` (absent parts and every
    /// other bit false).
    pub fn assignment<E: synth::Engine>(
        &self,
        game: &synth::Game<E>,
        o: &Oracle,
        s: usize,
        u: Option<usize>,
        c: Option<usize>,
    ) -> Vec<bool> {
        let mut a = vec![false; self.nvars];
        self.write(game, &o.svars, &o.states[s], &mut a);
        if let Some(u) = u {
            self.write(game, &o.ivars, &o.inputs[u], &mut a);
        }
        if let Some(c) = c {
            self.write(game, &o.cvars, &o.controls[c], &mut a);
        }
        a
    }

    /// Decode the controls of an assignment; `None` when some value is outside its domain.
    pub fn read_controls<E: synth::Engine>(
        &self,
        game: &synth::Game<E>,
        o: &Oracle,
        a: &[bool],
    ) -> Option<usize> {
        let vals: Vec<i64> = o
            .cvars
            .iter()
            .map(|v| game.signals[self.sig[v.0 as usize]].decode(a))
            .collect();
        o.control_index(&vals)
    }
}

/// The controller's choice for every valid (s, u), index `s * nu + u`: the control valuation
/// (`None` when outside the control domains) and the raw control bits in triangulation order.
pub fn choices<E: synth::Engine>(
    game: &synth::Game<E>,
    lay: &Layout,
    o: &Oracle,
    ctl: &synth::Controller<E>,
) -> Vec<(Option<usize>, Vec<bool>)> {
    let mut out = Vec::with_capacity(o.ns() * o.nu());
    for s in 0..o.ns() {
        for u in 0..o.nu() {
            let mut a = lay.assignment(game, o, s, Some(u), None);
            for (v, f) in &ctl.funcs {
                a[v.index()] = game.engine.eval(f, &a);
            }
            let bits = game.controls.iter().map(|c| a[c.var.index()]).collect();
            out.push((lay.read_controls(game, o, &a), bits));
        }
    }
    out
}

/// The bits (in triangulation order) of control valuation `c`.
pub fn control_bits<E: synth::Engine>(
    game: &synth::Game<E>,
    lay: &Layout,
    o: &Oracle,
    c: usize,
) -> Vec<bool> {
    let mut a = vec![false; lay.nvars];
    lay.write(game, &o.cvars, &o.controls[c], &mut a);
    game.controls.iter().map(|x| a[x.var.index()]).collect()
}

/// The greedy choice of `docs/semantics.md` among the allowed bit vectors.
pub fn greedy(allowed: &[Vec<bool>], prefer: &[bool]) -> Vec<bool> {
    let mut chosen: Vec<bool> = vec![];
    for (i, p) in prefer.iter().enumerate() {
        let fits = |b: bool| allowed.iter().any(|v| v[..i] == chosen[..] && v[i] == b);
        let bit = if fits(*p) {
            *p
        } else if fits(!*p) {
            !*p
        } else {
            *p
        };
        chosen.push(bit);
    }
    chosen
}
