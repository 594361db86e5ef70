//! Tests of the explicit-state oracle itself: hand-built models with answers worked out by
//! hand, and internal consistency on the random models (a controller read off the oracle's
//! permissive relation must pass the oracle's own closed-loop check).

mod gen;
mod oracle;

use oracle::Oracle;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use synth::{
    Clause, Cmp, Domain, Expr, ExprId, Model, Role, Span, Table, TableId, Ty, VarId, Variable, View,
};

/// A tiny hand-written model builder.
struct B {
    m: Model,
}

impl B {
    fn new() -> Self {
        B {
            m: Model::default(),
        }
    }
    fn var(&mut self, name: &str, role: Role, domain: Domain) -> VarId {
        let view = match domain {
            Domain::Bool => View::Bool,
            Domain::Int { .. } => View::Int,
        };
        self.m.vars.push(Variable {
            name: name.into(),
            role,
            domain,
            view,
            span: Span::default(),
            preferred: None,
        });
        VarId((self.m.vars.len() - 1) as u32)
    }
    fn e(&mut self, e: Expr, ty: Ty) -> ExprId {
        self.m.push(e, ty, Span::default())
    }
    fn v(&mut self, v: VarId) -> ExprId {
        let ty = match self.m.var(v).domain {
            Domain::Bool => Ty::Bool,
            Domain::Int { .. } => Ty::Int,
        };
        self.e(Expr::Var(v), ty)
    }
    fn k(&mut self, k: i64) -> ExprId {
        self.e(Expr::Int(k), Ty::Int)
    }
    fn cmp(&mut self, op: Cmp, a: ExprId, k: i64) -> ExprId {
        let k = self.k(k);
        self.e(Expr::Cmp(op, a, k), Ty::Bool)
    }
    fn var_cmp(&mut self, x: VarId, op: Cmp, k: i64) -> ExprId {
        let v = self.v(x);
        self.cmp(op, v, k)
    }
    fn add(&mut self, a: ExprId, k: i64) -> ExprId {
        let k = self.k(k);
        self.e(Expr::Add(a, k), Ty::Int)
    }
    fn ite(&mut self, c: ExprId, a: ExprId, b: ExprId, ty: Ty) -> ExprId {
        self.e(Expr::Ite(c, a, b), ty)
    }
    fn clause(e: ExprId) -> Clause {
        Clause {
            expr: e,
            label: String::new(),
            span: Span::default(),
        }
    }
}

const B2: Domain = Domain::Bool;
fn int(lo: i64, hi: i64) -> Domain {
    Domain::Int { lo, hi }
}

/// State index of `x = v` for a one-variable model.
fn st(o: &Oracle, v: i64) -> usize {
    o.state_index(&[v]).unwrap()
}

fn allowed(o: &Oracle, k: &[bool], s: usize, u: usize) -> Vec<Vec<i64>> {
    (0..o.nc())
        .filter(|c| k[o.idx(s, u, *c)])
        .map(|c| o.controls[c].clone())
        .collect()
}

/// x : 0..3, up : bool, x := if up then min(x+1,3) else max(x-1,0), init x = 0, inv x <= 2.
fn doc_example() -> Model {
    let mut b = B::new();
    let x = b.var("x", Role::State, int(0, 3));
    let up = b.var("up", Role::Controllable, B2);
    let (xv, upv) = (b.v(x), b.v(up));
    let inc = b.add(xv, 1);
    let three = b.k(3);
    let inc = b.e(Expr::Min(inc, three), Ty::Int);
    let dec = b.add(xv, -1);
    let zero = b.k(0);
    let dec = b.e(Expr::Max(dec, zero), Ty::Int);
    let t = b.ite(upv, inc, dec, Ty::Int);
    b.m.transitions.push((x, t));
    let i = b.var_cmp(x, Cmp::Eq, 0);
    b.m.initial.push(B::clause(i));
    let inv = b.var_cmp(x, Cmp::Le, 2);
    b.m.invariants.push(B::clause(inv));
    b.m
}

#[test]
fn doc_example_answer() {
    let m = doc_example();
    let o = Oracle::new(&m);
    let sol = o.solve();
    assert!(sol.realizable);
    assert_eq!(sol.region, vec![true, true, true, false]);
    assert_eq!(allowed(&o, &sol.k, st(&o, 0), 0), vec![vec![0], vec![1]]);
    assert_eq!(allowed(&o, &sol.k, st(&o, 1), 0), vec![vec![0], vec![1]]);
    assert_eq!(allowed(&o, &sol.k, st(&o, 2), 0), vec![vec![0]]);
    assert!(allowed(&o, &sol.k, st(&o, 3), 0).is_empty());
}

/// x : 0..2, c : bool, x := if c then x + 1 else x - 1 (range obligations only).
fn bounce() -> (B, VarId) {
    let mut b = B::new();
    let x = b.var("x", Role::State, int(0, 2));
    let c = b.var("c", Role::Controllable, B2);
    let (xv, cv) = (b.v(x), b.v(c));
    let up = b.add(xv, 1);
    let down = b.add(xv, -1);
    let t = b.ite(cv, up, down, Ty::Int);
    b.m.transitions.push((x, t));
    (b, x)
}

#[test]
fn range_obligations_and_buchi_ranks() {
    let (mut b, x) = bounce();
    let o = Oracle::new(&b.m);
    let sol = o.solve();
    assert!(sol.realizable, "no initial clause: every state initial");
    assert_eq!(sol.region, vec![true; 3]);
    assert_eq!(allowed(&o, &sol.k, 0, 0), vec![vec![1]]);
    assert_eq!(allowed(&o, &sol.k, 1, 0), vec![vec![0], vec![1]]);
    assert_eq!(allowed(&o, &sol.k, 2, 0), vec![vec![0]]);

    let r = b.var_cmp(x, Cmp::Eq, 2);
    b.m.recurrent.push(B::clause(r));
    let o = Oracle::new(&b.m);
    let sol = o.solve();
    assert!(sol.realizable);
    assert_eq!(sol.region, vec![true; 3]);
    // Ranks: 2 has rank 0, 1 rank 1, 0 rank 2: every move must go up, except in the target.
    assert_eq!(allowed(&o, &sol.k, 0, 0), vec![vec![1]]);
    assert_eq!(allowed(&o, &sol.k, 1, 0), vec![vec![1]]);
    assert_eq!(allowed(&o, &sol.k, 2, 0), vec![vec![0]]);

    // Closed-loop checks of hand-written controllers.
    let up_to_two = |s: usize, _u: usize| Some(usize::from(o.states[s][0] < 2));
    assert!(o.closed_loop(&up_to_two).is_empty());
    let always_down = |_s: usize, _u: usize| Some(0);
    assert!(o.closed_loop(&always_down)[0].contains("unsafe"));
    let zero_one = |s: usize, _u: usize| Some(usize::from(o.states[s][0] == 0));
    let f = o.closed_loop(&zero_one);
    assert_eq!(f.len(), 1, "{f:?}");
    assert!(f[0].contains("recurrent"));
    let invalid = |_s: usize, _u: usize| None;
    assert!(o.closed_loop(&invalid)[0].contains("outside"));
}

#[test]
fn environment_deadlock_loses() {
    // x : bool, i : input bool, c : bool; x := i & c; assertion !x.
    let mut b = B::new();
    let x = b.var("x", Role::State, B2);
    let i = b.var("i", Role::Input, B2);
    let c = b.var("c", Role::Controllable, B2);
    let (xv, iv, cv) = (b.v(x), b.v(i), b.v(c));
    let t = b.e(Expr::And(vec![iv, cv]), Ty::Bool);
    b.m.transitions.push((x, t));
    let a = b.e(Expr::Not(xv), Ty::Bool);
    b.m.assertions.push(B::clause(a));
    let o = Oracle::new(&b.m);
    let sol = o.solve();
    assert_eq!(sol.region, vec![true, false], "x = 1 is a deadlock");
    assert!(!sol.realizable, "x = 1 is initial");
    assert_eq!(allowed(&o, &sol.k, 0, 0), vec![vec![0], vec![1]]);
    assert_eq!(allowed(&o, &sol.k, 0, 1), vec![vec![0]]);
    let inx = b.e(Expr::Not(xv), Ty::Bool);
    b.m.initial.push(B::clause(inx));
    let o = Oracle::new(&b.m);
    let sol = o.solve();
    assert!(sol.realizable);
    let c_off = |_s: usize, _u: usize| Some(0);
    assert!(o.closed_loop(&c_off).is_empty());
    let c_on = |_s: usize, _u: usize| Some(1);
    assert!(o.closed_loop(&c_on)[0].contains("deadlock"));
}

/// x : bool, i : input bool, c : bool; x := i (the environment decides everything).
fn env_decides() -> (B, VarId) {
    let mut b = B::new();
    let x = b.var("x", Role::State, B2);
    let i = b.var("i", Role::Input, B2);
    b.var("c", Role::Controllable, B2);
    let iv = b.v(i);
    b.m.transitions.push((x, iv));
    (b, x)
}

#[test]
fn liveness_kinds_differ() {
    let (base, x) = env_decides();
    let any = |_s: usize, _u: usize| Some(0);

    let mut b = B { m: base.m.clone() };
    let xv = b.v(x);
    b.m.recurrent.push(B::clause(xv));
    let o = Oracle::new(&b.m);
    let sol = o.solve();
    assert_eq!(
        sol.region,
        vec![false, false],
        "Büchi: the environment avoids x"
    );
    assert!(!sol.realizable);
    assert!(!o.closed_loop(&any).is_empty());

    let mut b = B { m: base.m.clone() };
    let xv = b.v(x);
    b.m.reachable.push(B::clause(xv));
    let o = Oracle::new(&b.m);
    let sol = o.solve();
    assert_eq!(
        sol.region,
        vec![true, true],
        "EF: the environment may cooperate"
    );
    assert!(sol.realizable);
    assert_eq!(sol.k, o.k0());
    assert!(o.closed_loop(&any).is_empty());

    let mut b = B { m: base.m.clone() };
    let xv = b.v(x);
    b.m.attractive.push(B::clause(xv));
    let o = Oracle::new(&b.m);
    let sol = o.solve();
    assert_eq!(sol.region, vec![true, true], "attractive keeps the region");
    assert_eq!(sol.attractor, Some(vec![false, true]));
    assert!(!sol.realizable, "x = 0 is initial but not in the attractor");
    assert!(!o.closed_loop(&any).is_empty());
    b.m.initial.push(B::clause(xv));
    let o = Oracle::new(&b.m);
    let sol = o.solve();
    assert!(sol.realizable, "x = 1 is initial and in the target");
    assert!(o.closed_loop(&any).is_empty());
}

#[test]
fn reachable_forces_progress() {
    // x : 0..2, c : bool, x := if c then min(x+1, 2) else 0; reachable x = 2.
    let mut b = B::new();
    let x = b.var("x", Role::State, int(0, 2));
    let c = b.var("c", Role::Controllable, B2);
    let (xv, cv) = (b.v(x), b.v(c));
    let up = b.add(xv, 1);
    let two = b.k(2);
    let up = b.e(Expr::Min(up, two), Ty::Int);
    let zero = b.k(0);
    let t = b.ite(cv, up, zero, Ty::Int);
    b.m.transitions.push((x, t));
    let r = b.var_cmp(x, Cmp::Eq, 2);
    b.m.reachable.push(B::clause(r));
    let o = Oracle::new(&b.m);
    let sol = o.solve();
    assert!(sol.realizable);
    assert_eq!(sol.region, vec![true; 3]);
    assert_eq!(allowed(&o, &sol.k, 0, 0), vec![vec![1]]);
    assert_eq!(allowed(&o, &sol.k, 1, 0), vec![vec![1]]);
    assert_eq!(allowed(&o, &sol.k, 2, 0), vec![vec![0], vec![1]]);
    let never = |_s: usize, _u: usize| Some(0);
    assert!(o.closed_loop(&never)[0].contains("reachable"));
    let always = |_s: usize, _u: usize| Some(1);
    assert!(o.closed_loop(&always).is_empty());
}

#[test]
fn undefined_table_lookups_count_as_false() {
    // tab[0..] = [1, 0]; x : 0..3, c : bool; x := if c then x + 1 else x; inv tab[x] >= 0.
    let mut b = B::new();
    b.m.tables.push(Table {
        name: "tab".into(),
        lo: 0,
        values: vec![1, 0],
    });
    let x = b.var("x", Role::State, int(0, 3));
    let c = b.var("c", Role::Controllable, B2);
    let (xv, cv) = (b.v(x), b.v(c));
    let up = b.add(xv, 1);
    let t = b.ite(cv, up, xv, Ty::Int);
    b.m.transitions.push((x, t));
    let look = b.e(Expr::Table(TableId(0), xv), Ty::Int);
    let inv = b.cmp(Cmp::Ge, look, 0);
    b.m.invariants.push(B::clause(inv));
    // Initial: tab[x] = 1 (only x = 0; undefined for x >= 2 counts as false).
    let look2 = b.e(Expr::Table(TableId(0), xv), Ty::Int);
    let ini = b.cmp(Cmp::Eq, look2, 1);
    b.m.initial.push(B::clause(ini));
    let o = Oracle::new(&b.m);
    assert_eq!(o.init, vec![true, false, false, false]);
    let sol = o.solve();
    assert!(sol.realizable);
    assert_eq!(sol.region, vec![true, true, false, false]);
    assert_eq!(allowed(&o, &sol.k, 0, 0), vec![vec![0], vec![1]]);
    assert_eq!(allowed(&o, &sol.k, 1, 0), vec![vec![0]]);
}

/// Structural facts every oracle solution must have.
fn check_solution_shape(o: &Oracle, sol: &oracle::OracleSolution) {
    let k0 = o.k0();
    for s in 0..o.ns() {
        for u in 0..o.nu() {
            let adm = o.assume[s * o.nu() + u];
            let mut some = false;
            for c in 0..o.nc() {
                let i = o.idx(s, u, c);
                if sol.k[i] {
                    assert!(k0[i], "K within K0");
                    assert!(sol.region[s], "K only inside the region");
                    assert!(sol.region[o.next[i].unwrap()], "K stays in the region");
                    some = true;
                }
            }
            if sol.region[s] && adm {
                assert!(some, "every admissible input has an allowed choice");
            }
        }
        if sol.region[s] {
            assert!(o.has_admissible(s), "no deadlock in the region");
        }
    }
}

#[test]
fn random_models_oracle_is_self_consistent() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let (mut real, mut unreal, mut vacuous, mut with_live) = (0, 0, 0, 0);
    let mut states = 0;
    for seed in 0..1000 {
        let m = gen::model(seed);
        let o = Oracle::new(&m);
        states += o.ns();
        let sol = o.solve();
        check_solution_shape(&o, &sol);
        if !o.sections.is_empty() {
            with_live += 1;
        }
        if !o.init.iter().any(|b| *b) {
            vacuous += 1;
        }
        if !sol.realizable {
            unreal += 1;
            continue;
        }
        real += 1;
        // First allowed choice, and a random allowed choice: both must be correct.
        let first =
            |s: usize, u: usize| Some((0..o.nc()).find(|c| sol.k[o.idx(s, u, *c)]).unwrap_or(0));
        let f = o.closed_loop(&first);
        assert!(f.is_empty(), "seed {seed}: {f:?}\n{}", gen::dump(&m));
        let picks: Vec<usize> = (0..o.ns() * o.nu()).map(|_| rng.gen()).collect();
        let random = |s: usize, u: usize| {
            let cs: Vec<usize> = (0..o.nc()).filter(|c| sol.k[o.idx(s, u, *c)]).collect();
            Some(if cs.is_empty() {
                0
            } else {
                cs[picks[s * o.nu() + u] % cs.len()]
            })
        };
        let f = o.closed_loop(&random);
        assert!(f.is_empty(), "seed {seed}: {f:?}\n{}", gen::dump(&m));
    }
    println!(
        "oracle on 1000 random models: {real} realizable, {unreal} unrealizable, \
         {vacuous} without initial states, {with_live} with liveness, {states} states in all"
    );
    assert!(real >= 250 && unreal >= 250, "verdict split too lopsided");
}
