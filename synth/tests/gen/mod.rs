//! Seeded random generator of small [`Model`]s, built directly with the IR (no parser), and a
//! readable dump of a model for failure messages.
//!
//! The models are tiny (at most 3 state variables of at most 5 values, so at most 125 states)
//! so that the explicit-state oracle can enumerate them, but they exercise every expression
//! operator, undefined table look-ups, range obligations, environment assumptions (and
//! deadlocks), several initial states, preferred values and every objective section.

#![allow(dead_code)]

pub mod latched;

use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use synth::{
    Clause, Cmp, Domain, Expr, ExprId, Model, Role, Rounding, Span, Table, TableId, Ty, VarId,
    Variable, View,
};

/// The random model of one seed.
pub fn model(seed: u64) -> Model {
    let mut g = Gen {
        rng: ChaCha8Rng::seed_from_u64(seed),
        m: Model {
            name: format!("gen{seed}"),
            ..Model::default()
        },
    };
    g.build();
    g.m
}

/// The model of `seed` (unchanged: [`model`]) with a random `!minimize` cost drawn from a
/// second, independent stream: a declared horizon of 1 to 4 ticks (or none: until the target
/// when there is one, else greedy). Costs without a horizon are made non-negative (`abs`) so
/// that the until-target fixpoint converges.
pub fn model_with_cost(seed: u64) -> Model {
    let mut g = Gen {
        rng: ChaCha8Rng::seed_from_u64(seed ^ 0x6f70_7463_746c_0000),
        m: model(seed),
    };
    let all = [Role::State, Role::Input, Role::Controllable];
    let horizon = *[None, None, None, Some(1), Some(2), Some(3), Some(4)]
        .choose(&mut g.rng)
        .unwrap_or(&None);
    let depth = g.rng.gen_range(1..=3);
    let mut e = g.int_expr(depth, &all);
    if horizon.is_none() {
        e = g.push(Expr::Abs(e), Ty::Int);
    }
    g.m.minimize = Some(synth::Cost {
        expr: e,
        horizon,
        span: Span::default(),
    });
    g.m
}

/// The model of `seed` ([`model`]) turned into a game with a *winning sink*, the shape of
/// SYNTCOMP games translated from assumptions and guarantees: a Boolean state `viol` that
/// latches a random condition (over states and uncontrollable inputs, sometimes controls
/// too: `viol := viol | cond`), mostly starts false, and excuses every invariant
/// (`viol | inv`, mostly `viol | cond | inv`: the step that breaks the assumption too).
/// Half of the models keep their liveness sections, half are safety games (docs/engines.md,
/// "Winning sinks"). Drawn from a second stream, so `model(seed)` is unchanged.
pub fn model_with_sink(seed: u64) -> Model {
    let mut g = Gen {
        rng: ChaCha8Rng::seed_from_u64(seed ^ 0x7369_6e6b_0000_0000),
        m: model(seed),
    };
    if g.rng.gen_bool(0.5) {
        g.m.reachable.clear();
        g.m.attractive.clear();
        g.m.recurrent.clear();
    }
    let roles: &[Role] = if g.rng.gen_bool(0.3) {
        &[Role::State, Role::Input, Role::Controllable]
    } else {
        &[Role::State, Role::Input]
    };
    let cond = g.bool_expr(2, roles);
    let viol = g.add_var("viol".into(), Role::State, Domain::Bool);
    let v = g.var(viol);
    let next = g.push(Expr::Or(vec![v, cond]), Ty::Bool);
    g.m.transitions.push((viol, next));
    if g.rng.gen_bool(0.8) {
        let not_v = g.push(Expr::Not(v), Ty::Bool);
        g.clause(Section::Initial, not_v);
    }
    // Mostly, as in the SYNTCOMP games, the step that breaks the assumption is excused too.
    let excuse = if g.rng.gen_bool(0.7) {
        vec![v, cond]
    } else {
        vec![v]
    };
    let invariants = std::mem::take(&mut g.m.invariants);
    for c in invariants {
        let mut or = excuse.clone();
        or.push(c.expr);
        let e = g.push(Expr::Or(or), Ty::Bool);
        g.clause(Section::Invariant, e);
    }
    g.m
}

struct Gen {
    rng: ChaCha8Rng,
    m: Model,
}

const STATE_DOMAINS: [Domain; 5] = [
    Domain::Bool,
    Domain::Int { lo: 0, hi: 2 },
    Domain::Int { lo: -1, hi: 2 },
    Domain::Int { lo: 0, hi: 4 },
    Domain::Int { lo: 0, hi: 3 },
];
const INPUT_DOMAINS: [Domain; 3] = [
    Domain::Bool,
    Domain::Int { lo: 0, hi: 2 },
    Domain::Int { lo: -1, hi: 1 },
];
const CONTROL_DOMAINS: [Domain; 4] = [
    Domain::Bool,
    Domain::Bool,
    Domain::Int { lo: 0, hi: 2 },
    Domain::Int { lo: -1, hi: 1 },
];

const CMPS: [Cmp; 6] = [Cmp::Eq, Cmp::Ne, Cmp::Lt, Cmp::Le, Cmp::Gt, Cmp::Ge];

fn dom_values(d: Domain) -> Vec<i64> {
    match d {
        Domain::Bool => vec![0, 1],
        Domain::Int { lo, hi } => (lo..=hi).collect(),
    }
}

impl Gen {
    fn push(&mut self, e: Expr, ty: Ty) -> ExprId {
        self.m.push(e, ty, Span::default())
    }

    fn int(&mut self, k: i64) -> ExprId {
        self.push(Expr::Int(k), Ty::Int)
    }

    fn var(&mut self, v: VarId) -> ExprId {
        let ty = match self.m.var(v).domain {
            Domain::Bool => Ty::Bool,
            Domain::Int { .. } => Ty::Int,
        };
        self.push(Expr::Var(v), ty)
    }

    fn add_var(&mut self, name: String, role: Role, domain: Domain) -> VarId {
        let view = match domain {
            Domain::Bool => View::Bool,
            Domain::Int { .. } => View::Int,
        };
        let preferred = if role == Role::Controllable && self.rng.gen_bool(0.5) {
            dom_values(domain).choose(&mut self.rng).copied()
        } else {
            None
        };
        self.m.vars.push(Variable {
            name,
            role,
            domain,
            view,
            span: Span::default(),
            preferred,
        });
        VarId((self.m.vars.len() - 1) as u32)
    }

    /// Variables of the given roles and type.
    fn vars_of(&self, roles: &[Role], ty: Ty) -> Vec<VarId> {
        (0..self.m.vars.len() as u32)
            .map(VarId)
            .filter(|v| {
                let var = self.m.var(*v);
                roles.contains(&var.role)
                    && matches!(
                        (var.domain, ty),
                        (Domain::Bool, Ty::Bool) | (Domain::Int { .. }, Ty::Int)
                    )
            })
            .collect()
    }

    fn build(&mut self) {
        let ns = self.rng.gen_range(1..=3);
        for i in 0..ns {
            let d = *STATE_DOMAINS.choose(&mut self.rng).unwrap_or(&Domain::Bool);
            self.add_var(format!("x{i}"), Role::State, d);
        }
        let ni = *[0, 0, 1, 1, 2].choose(&mut self.rng).unwrap_or(&0);
        for i in 0..ni {
            let d = *INPUT_DOMAINS.choose(&mut self.rng).unwrap_or(&Domain::Bool);
            self.add_var(format!("u{i}"), Role::Input, d);
        }
        let nc = self.rng.gen_range(1..=2);
        for i in 0..nc {
            let d = *CONTROL_DOMAINS
                .choose(&mut self.rng)
                .unwrap_or(&Domain::Bool);
            self.add_var(format!("c{i}"), Role::Controllable, d);
        }
        for t in 0..self.rng.gen_range(1..=2) {
            let lo = self.rng.gen_range(-1..=1);
            let len = self.rng.gen_range(2..=4);
            let values = (0..len).map(|_| self.rng.gen_range(-2..=3)).collect();
            self.m.tables.push(Table {
                name: format!("tab{t}"),
                lo,
                values,
            });
        }

        let all = [Role::State, Role::Input, Role::Controllable];
        let su = [Role::State, Role::Input];
        let st = [Role::State];

        // Transitions.
        for x in self.m.vars_with(Role::State) {
            if self.rng.gen_bool(0.12) {
                continue; // keeps its value
            }
            let e = self.transition(x, &all);
            self.m.transitions.push((x, e));
        }

        // Initial states.
        let r: f64 = self.rng.gen();
        if r < 0.12 {
            // every state is initial
        } else if r < 0.6 {
            for x in self.m.vars_with(Role::State) {
                let e = self.eq_const(x);
                self.clause(Section::Initial, e);
            }
        } else if r < 0.85 {
            for x in self.m.vars_with(Role::State) {
                if self.rng.gen_bool(0.5) {
                    let e = self.eq_const(x);
                    self.clause(Section::Initial, e);
                }
            }
        } else {
            let e = self.bool_expr(2, &st);
            self.clause(Section::Initial, e);
        }

        // Environment assumption.
        if self.rng.gen_bool(0.3) {
            let e = if self.rng.gen_bool(0.6) {
                // when <state condition>, the inputs satisfy <input condition>
                let a = self.bool_expr(1, &st);
                let b = self.bool_expr(2, &[Role::Input]);
                self.push(Expr::Implies(a, b), Ty::Bool)
            } else {
                self.bool_expr(2, &su)
            };
            self.clause(Section::Assertion, e);
        }

        // Invariants.
        let n_inv = if self.rng.gen_bool(0.8) { 1 } else { 2 };
        for _ in 0..n_inv {
            let e = match self.rng.gen_range(0..10) {
                0..=3 => self.bound(),
                4..=7 => {
                    // a random formula the controller can often satisfy
                    let d = self.rng.gen_range(1..=3);
                    let a = self.bool_expr(d, &all);
                    let c = self.control_bool();
                    self.push(Expr::Or(vec![a, c]), Ty::Bool)
                }
                _ => {
                    let d = self.rng.gen_range(1..=3);
                    self.bool_expr(d, &all)
                }
            };
            self.clause(Section::Invariant, e);
        }

        // Liveness sections.
        let mut secs = vec![Section::Reachable, Section::Attractive, Section::Recurrent];
        secs.shuffle(&mut self.rng);
        let k = match self.rng.gen_range(0..10) {
            0..=2 => 0,
            3..=7 => 1,
            _ => 2,
        };
        for s in secs.into_iter().take(k) {
            for _ in 0..self.rng.gen_range(1..=2) {
                let e = if self.rng.gen_bool(0.5) {
                    self.bound_state()
                } else {
                    self.bool_expr(2, &st)
                };
                self.clause(s, e);
            }
        }
    }

    fn clause(&mut self, s: Section, expr: ExprId) {
        let c = Clause {
            expr,
            label: show(&self.m, expr),
            span: Span::default(),
        };
        match s {
            Section::Initial => self.m.initial.push(c),
            Section::Assertion => self.m.assertions.push(c),
            Section::Invariant => self.m.invariants.push(c),
            Section::Reachable => self.m.reachable.push(c),
            Section::Attractive => self.m.attractive.push(c),
            Section::Recurrent => self.m.recurrent.push(c),
        }
    }

    /// `x = k` for a value `k` in `x`'s domain.
    fn eq_const(&mut self, x: VarId) -> ExprId {
        let d = self.m.var(x).domain;
        let k = *dom_values(d).choose(&mut self.rng).unwrap_or(&0);
        let v = self.var(x);
        match d {
            Domain::Bool => {
                if k == 1 {
                    v
                } else {
                    self.push(Expr::Not(v), Ty::Bool)
                }
            }
            Domain::Int { .. } => {
                let c = self.int(k);
                self.push(Expr::Cmp(Cmp::Eq, v, c), Ty::Bool)
            }
        }
    }

    /// A simple bound on a state variable, possibly mentioning a control.
    fn bound(&mut self) -> ExprId {
        let b = self.bound_state();
        if self.rng.gen_bool(0.4) {
            let cs = self.vars_of(&[Role::Controllable], Ty::Bool);
            if let Some(c) = cs.choose(&mut self.rng).copied() {
                let c = self.var(c);
                return self.push(Expr::Or(vec![b, c]), Ty::Bool);
            }
        }
        b
    }

    fn bound_state(&mut self) -> ExprId {
        let xs = self.m.vars_with(Role::State);
        let x = *xs.choose(&mut self.rng).unwrap_or(&VarId(0));
        match self.m.var(x).domain {
            Domain::Bool => {
                let v = self.var(x);
                if self.rng.gen_bool(0.5) {
                    v
                } else {
                    self.push(Expr::Not(v), Ty::Bool)
                }
            }
            Domain::Int { lo, hi } => {
                let op = *[
                    Cmp::Le,
                    Cmp::Ge,
                    Cmp::Ne,
                    Cmp::Lt,
                    Cmp::Gt,
                    Cmp::Le,
                    Cmp::Eq,
                ]
                .choose(&mut self.rng)
                .unwrap_or(&Cmp::Le);
                // mostly loose bounds, so that both verdicts are common
                let mid = (lo + hi) / 2;
                let k = match op {
                    Cmp::Le => self.rng.gen_range(mid..=hi),
                    Cmp::Ge => self.rng.gen_range(lo..=mid),
                    Cmp::Lt => self.rng.gen_range(mid + 1..=hi),
                    Cmp::Gt => self.rng.gen_range(lo..mid.max(lo + 1)),
                    _ => self.rng.gen_range(lo..=hi),
                };
                let v = self.var(x);
                let c = self.int(k);
                self.push(Expr::Cmp(op, v, c), Ty::Bool)
            }
        }
    }

    fn transition(&mut self, x: VarId, roles: &[Role]) -> ExprId {
        let v = self.var(x);
        match self.m.var(x).domain {
            Domain::Bool => match self.rng.gen_range(0..4) {
                0 => {
                    let c = self.control_bool();
                    self.push(Expr::Xor(v, c), Ty::Bool)
                }
                1 => {
                    let c = self.control_bool();
                    let a = self.bool_expr(2, roles);
                    self.push(Expr::Ite(c, a, v), Ty::Bool)
                }
                _ => {
                    let d = self.rng.gen_range(1..=3);
                    self.bool_expr(d, roles)
                }
            },
            Domain::Int { lo, hi } => match self.rng.gen_range(0..10) {
                0..=3 => {
                    // if cond then x + d else x - d (may leave the range)
                    let c = if self.rng.gen_bool(0.6) {
                        self.control_bool()
                    } else {
                        self.bool_expr(2, roles)
                    };
                    let d1 = if self.rng.gen_bool(0.8) {
                        self.int(1)
                    } else {
                        self.int_expr(1, roles)
                    };
                    let up = self.push(Expr::Add(v, d1), Ty::Int);
                    let v2 = self.var(x);
                    let d2 = self.int(1);
                    let down = if self.rng.gen_bool(0.5) {
                        self.push(Expr::Sub(v2, d2), Ty::Int)
                    } else {
                        let lo = self.int(lo);
                        let s = self.push(Expr::Sub(v2, d2), Ty::Int);
                        self.push(Expr::Max(s, lo), Ty::Int)
                    };
                    self.push(Expr::Ite(c, up, down), Ty::Int)
                }
                4..=6 => {
                    // clamp(e, lo, hi)
                    let d = self.rng.gen_range(1..=3);
                    let e = self.int_expr(d, roles);
                    let l = self.int(lo);
                    let h = self.int(hi);
                    let e = self.push(Expr::Max(e, l), Ty::Int);
                    self.push(Expr::Min(e, h), Ty::Int)
                }
                7..=8 => {
                    // x + control-ish
                    let cs = self.vars_of(&[Role::Controllable], Ty::Int);
                    match cs.choose(&mut self.rng).copied() {
                        Some(c) => {
                            let c = self.var(c);
                            self.push(Expr::Add(v, c), Ty::Int)
                        }
                        None => {
                            let c = self.control_bool();
                            let e = self.int_expr(2, roles);
                            self.push(Expr::Ite(c, e, v), Ty::Int)
                        }
                    }
                }
                _ => {
                    // a raw expression: often out of range; sometimes the controller can
                    // avoid it
                    let d = self.rng.gen_range(1..=3);
                    let e = self.int_expr(d, roles);
                    if self.rng.gen_bool(0.5) {
                        let c = self.control_bool();
                        self.push(Expr::Ite(c, e, v), Ty::Int)
                    } else {
                        e
                    }
                }
            },
        }
    }

    /// A Boolean control literal, or a comparison of an integer control.
    fn control_bool(&mut self) -> ExprId {
        let bs = self.vars_of(&[Role::Controllable], Ty::Bool);
        if let Some(c) = bs.choose(&mut self.rng).copied() {
            return self.var(c);
        }
        let is = self.vars_of(&[Role::Controllable], Ty::Int);
        let c = *is.choose(&mut self.rng).unwrap_or(&VarId(0));
        let v = self.var(c);
        let k = self.int(0);
        let op = *CMPS.choose(&mut self.rng).unwrap_or(&Cmp::Gt);
        self.push(Expr::Cmp(op, v, k), Ty::Bool)
    }

    fn int_leaf(&mut self, roles: &[Role]) -> ExprId {
        let vs = self.vars_of(roles, Ty::Int);
        if !vs.is_empty() && self.rng.gen_bool(0.75) {
            let v = *vs.choose(&mut self.rng).unwrap_or(&vs[0]);
            self.var(v)
        } else {
            let k = self.rng.gen_range(-2..=3);
            self.int(k)
        }
    }

    fn bool_leaf(&mut self, roles: &[Role]) -> ExprId {
        let vs = self.vars_of(roles, Ty::Bool);
        let r = self.rng.gen_range(0..10);
        if !vs.is_empty() && r < 5 {
            let v = *vs.choose(&mut self.rng).unwrap_or(&vs[0]);
            self.var(v)
        } else if r < 9 {
            let a = self.int_leaf(roles);
            let k = self.rng.gen_range(-1..=3);
            let b = self.int(k);
            let op = *CMPS.choose(&mut self.rng).unwrap_or(&Cmp::Eq);
            self.push(Expr::Cmp(op, a, b), Ty::Bool)
        } else {
            let b = self.rng.gen_bool(0.5);
            self.push(Expr::Bool(b), Ty::Bool)
        }
    }

    fn int_expr(&mut self, depth: u32, roles: &[Role]) -> ExprId {
        if depth == 0 || self.rng.gen_bool(0.25) {
            return self.int_leaf(roles);
        }
        let d = depth - 1;
        match self.rng.gen_range(0..12) {
            0 => {
                let (a, b) = (self.int_expr(d, roles), self.int_expr(d, roles));
                self.push(Expr::Add(a, b), Ty::Int)
            }
            1 => {
                let (a, b) = (self.int_expr(d, roles), self.int_expr(d, roles));
                self.push(Expr::Sub(a, b), Ty::Int)
            }
            2 => {
                let a = self.int_expr(d, roles);
                self.push(Expr::Neg(a), Ty::Int)
            }
            3 => {
                let (a, b) = (self.int_expr(d, roles), self.int_expr(d, roles));
                self.push(Expr::Mul(a, b), Ty::Int)
            }
            4 => {
                let a = self.int_expr(d, roles);
                let k = self.rng.gen_range(2..=3);
                let r = if self.rng.gen_bool(0.5) {
                    Rounding::Floor
                } else {
                    Rounding::Nearest
                };
                self.push(Expr::Div(a, k, r), Ty::Int)
            }
            5 => {
                let (a, b) = (self.int_expr(d, roles), self.int_expr(d, roles));
                self.push(Expr::Min(a, b), Ty::Int)
            }
            6 => {
                let (a, b) = (self.int_expr(d, roles), self.int_expr(d, roles));
                self.push(Expr::Max(a, b), Ty::Int)
            }
            7 => {
                let a = self.int_expr(d, roles);
                self.push(Expr::Abs(a), Ty::Int)
            }
            8 | 9 => {
                let c = self.bool_expr(d, roles);
                let (a, b) = (self.int_expr(d, roles), self.int_expr(d, roles));
                self.push(Expr::Ite(c, a, b), Ty::Int)
            }
            _ => {
                let t = self.rng.gen_range(0..self.m.tables.len().max(1)) as u32;
                let i = self.int_expr(d, roles);
                self.push(Expr::Table(TableId(t), i), Ty::Int)
            }
        }
    }

    fn bool_expr(&mut self, depth: u32, roles: &[Role]) -> ExprId {
        if depth == 0 || self.rng.gen_bool(0.2) {
            return self.bool_leaf(roles);
        }
        let d = depth - 1;
        match self.rng.gen_range(0..11) {
            0 => {
                let a = self.bool_expr(d, roles);
                self.push(Expr::Not(a), Ty::Bool)
            }
            1 => {
                let n = self.rng.gen_range(0..=3);
                let xs = (0..n).map(|_| self.bool_expr(d, roles)).collect();
                self.push(Expr::And(xs), Ty::Bool)
            }
            2 => {
                let n = self.rng.gen_range(0..=3);
                let xs = (0..n).map(|_| self.bool_expr(d, roles)).collect();
                self.push(Expr::Or(xs), Ty::Bool)
            }
            3 => {
                let (a, b) = (self.bool_expr(d, roles), self.bool_expr(d, roles));
                self.push(Expr::Xor(a, b), Ty::Bool)
            }
            4 => {
                let (a, b) = (self.bool_expr(d, roles), self.bool_expr(d, roles));
                self.push(Expr::Implies(a, b), Ty::Bool)
            }
            5 => {
                let (a, b) = (self.bool_expr(d, roles), self.bool_expr(d, roles));
                self.push(Expr::Iff(a, b), Ty::Bool)
            }
            6 | 7 => {
                let (a, b) = (self.int_expr(d, roles), self.int_expr(d, roles));
                let op = *CMPS.choose(&mut self.rng).unwrap_or(&Cmp::Eq);
                self.push(Expr::Cmp(op, a, b), Ty::Bool)
            }
            8 => {
                let a = self.int_expr(d, roles);
                let n = self.rng.gen_range(1..=3);
                let set = (0..n).map(|_| self.rng.gen_range(-2..=4)).collect();
                self.push(Expr::In(a, set), Ty::Bool)
            }
            9 => {
                let c = self.bool_expr(d, roles);
                let (a, b) = (self.bool_expr(d, roles), self.bool_expr(d, roles));
                self.push(Expr::Ite(c, a, b), Ty::Bool)
            }
            _ => self.bool_leaf(roles),
        }
    }
}

#[derive(Copy, Clone)]
enum Section {
    Initial,
    Assertion,
    Invariant,
    Reachable,
    Attractive,
    Recurrent,
}

/// An expression in `.ctrln`-like syntax.
pub fn show(m: &Model, e: ExprId) -> String {
    let s = |x: &ExprId| show(m, *x);
    match &m.node(e).expr {
        Expr::Bool(b) => b.to_string(),
        Expr::Int(i) => i.to_string(),
        Expr::Var(v) => m.var(*v).name.clone(),
        Expr::Not(a) => format!("!{}", s(a)),
        Expr::And(xs) if xs.is_empty() => "true".into(),
        Expr::Or(xs) if xs.is_empty() => "false".into(),
        Expr::And(xs) => format!("({})", xs.iter().map(s).collect::<Vec<_>>().join(" & ")),
        Expr::Or(xs) => format!("({})", xs.iter().map(s).collect::<Vec<_>>().join(" | ")),
        Expr::Xor(a, b) => format!("({} ^ {})", s(a), s(b)),
        Expr::Implies(a, b) => format!("({} -> {})", s(a), s(b)),
        Expr::Iff(a, b) => format!("({} <-> {})", s(a), s(b)),
        Expr::Cmp(op, a, b) => {
            let o = match op {
                Cmp::Eq => "=",
                Cmp::Ne => "!=",
                Cmp::Lt => "<",
                Cmp::Le => "<=",
                Cmp::Gt => ">",
                Cmp::Ge => ">=",
            };
            format!("({} {o} {})", s(a), s(b))
        }
        Expr::Add(a, b) => format!("({} + {})", s(a), s(b)),
        Expr::Sub(a, b) => format!("({} - {})", s(a), s(b)),
        Expr::Neg(a) => format!("-{}", s(a)),
        Expr::Mul(a, b) => format!("({} * {})", s(a), s(b)),
        Expr::Div(a, d, Rounding::Floor) => format!("floor({} / {d})", s(a)),
        Expr::Div(a, d, Rounding::Nearest) => format!("round({} / {d})", s(a)),
        Expr::Min(a, b) => format!("min({}, {})", s(a), s(b)),
        Expr::Max(a, b) => format!("max({}, {})", s(a), s(b)),
        Expr::Abs(a) => format!("abs({})", s(a)),
        Expr::Ite(c, a, b) => format!("(if {} then {} else {})", s(c), s(a), s(b)),
        Expr::In(a, set) => format!(
            "({} in {{{}}})",
            s(a),
            set.iter()
                .map(|k| k.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
        Expr::Table(t, i) => {
            let name = m
                .tables
                .get(t.0 as usize)
                .map_or("<no table>", |t| t.name.as_str());
            format!("{name}[{}]", s(i))
        }
    }
}

/// The whole model in `.ctrln`-like syntax (for failure messages).
pub fn dump(m: &Model) -> String {
    let mut out = format!("// model {}\n", m.name);
    for t in &m.tables {
        out += &format!("!table {}[{}..] = {:?};\n", t.name, t.lo, t.values);
    }
    for v in &m.vars {
        let kw = match v.role {
            Role::State => "!state",
            Role::Input => "!input",
            Role::Controllable => "!controllable",
        };
        let ty = match v.domain {
            Domain::Bool => "bool".to_string(),
            Domain::Int { lo, hi } => format!("int[{lo}..{hi}]"),
        };
        let pref = v
            .preferred
            .map_or(String::new(), |p| format!(" prefer {p}"));
        out += &format!("{kw} {} : {ty}{pref};\n", v.name);
    }
    for (x, e) in &m.transitions {
        out += &format!("!transition {} := {};\n", m.var(*x).name, show(m, *e));
    }
    let sections: [(&str, &Vec<Clause>); 6] = [
        ("!initial", &m.initial),
        ("!assertion", &m.assertions),
        ("!invariant", &m.invariants),
        ("!reachable", &m.reachable),
        ("!attractive", &m.attractive),
        ("!recurrent", &m.recurrent),
    ];
    for (kw, cs) in sections {
        for c in cs {
            out += &format!("{kw} {};\n", show(m, c.expr));
        }
    }
    if let Some(c) = &m.minimize {
        let h = c.horizon.map_or(String::new(), |h| format!(" horizon {h}"));
        out += &format!("!minimize {}{h};\n", show(m, c.expr));
    }
    out
}
