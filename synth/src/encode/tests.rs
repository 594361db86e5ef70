//! Tests of the bit-blaster against the reference interpreter `Model::eval`.

use super::*;
use crate::bdd::Biodivine;
use crate::model::{Clause, Cmp, Table, TableId, Value, Variable, View};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

type B = <Biodivine as Engine>::Bdd;

fn sp() -> Span {
    Span::new(0, 1)
}

fn int_var(m: &mut Model, name: &str, role: Role, lo: i64, hi: i64) -> ExprId {
    m.vars.push(Variable {
        name: name.to_string(),
        role,
        domain: Domain::Int { lo, hi },
        view: View::Int,
        span: sp(),
        preferred: None,
    });
    let v = VarId((m.vars.len() - 1) as u32);
    m.push(Expr::Var(v), Ty::Int, sp())
}

fn bool_var(m: &mut Model, name: &str, role: Role) -> ExprId {
    m.vars.push(Variable {
        name: name.to_string(),
        role,
        domain: Domain::Bool,
        view: View::Bool,
        span: sp(),
        preferred: None,
    });
    let v = VarId((m.vars.len() - 1) as u32);
    m.push(Expr::Var(v), Ty::Bool, sp())
}

fn clause(e: ExprId, label: &str) -> Clause {
    Clause {
        expr: e,
        label: label.to_string(),
        span: sp(),
    }
}

/// Every valuation of the model's variables (raw values), in their domains.
fn valuations(m: &Model) -> Vec<Vec<i64>> {
    let mut out = vec![vec![]];
    for v in &m.vars {
        let (lo, hi) = match v.domain {
            Domain::Bool => (0, 1),
            Domain::Int { lo, hi } => (lo, hi),
        };
        let mut next = Vec::new();
        for prefix in &out {
            for x in lo..=hi {
                let mut p = prefix.clone();
                p.push(x);
                next.push(p);
            }
        }
        out = next;
    }
    out
}

fn decode_bv(eng: &Biodivine, bv: &Bv<B>, asg: &[bool]) -> i128 {
    let w = bv.bits.len();
    let mut u: i128 = 0;
    for (i, b) in bv.bits.iter().enumerate() {
        if eng.eval(b, asg) {
            u |= 1 << i;
        }
    }
    if w < 128 && (u >> (w - 1)) & 1 == 1 {
        u -= 1 << w;
    }
    u
}

/// Encode `e` and compare with `Model::eval` on every valuation. Returns how many valuations
/// were defined.
fn check_expr(m: &Model, e: ExprId, order: VarOrder) -> usize {
    let lay = layout(m, &EncodeOptions { order }).unwrap();
    let eng = Biodivine::new(lay.bits.len() as u32, Budget::unlimited());
    let signals = lay.signals(m);
    let mut enc = Encoder::new(m, &eng, &lay);
    let val = enc.expr(e).unwrap();
    let mut defined = 0;
    for vals in valuations(m) {
        let mut asg = vec![false; lay.bits.len()];
        for (s, x) in signals.iter().zip(&vals) {
            s.encode(*x, &mut asg);
        }
        let env = |v: VarId| vals[v.0 as usize];
        let want = m.eval(e, &env);
        let def = eng.eval(&val.def, &asg);
        assert_eq!(
            def,
            want.is_ok(),
            "definedness at {vals:?} of {} in {m:?}",
            print::show(m, e)
        );
        if let Ok(w) = want {
            defined += 1;
            match (&val.kind, w) {
                (Kind::Bool(b), Value::Bool(wb)) => {
                    assert_eq!(eng.eval(b, &asg), wb, "bool value at {vals:?}")
                }
                (Kind::Int(bv), Value::Int(wi)) => {
                    let got = decode_bv(&eng, bv, &asg);
                    assert_eq!(got, wi as i128, "int value at {vals:?}");
                    assert!(bv.lo <= got && got <= bv.hi, "interval at {vals:?}");
                    assert_eq!(bv.bits.len(), bv::width_for(bv.lo, bv.hi));
                }
                (k, w) => panic!("kind mismatch {k:?} vs {w:?}"),
            }
        }
    }
    defined
}

/// A model with 2..=3 random small integer variables (possibly negative ranges) and the
/// expressions referring to them.
fn random_vars(rng: &mut ChaCha8Rng) -> (Model, Vec<ExprId>) {
    let mut m = Model::default();
    let n = rng.gen_range(2..=3);
    let mut xs = Vec::new();
    for i in 0..n {
        let lo = rng.gen_range(-9..=6);
        let size = rng.gen_range(1..=if n == 3 { 6 } else { 9 });
        xs.push(int_var(
            &mut m,
            &format!("v{i}"),
            Role::State,
            lo,
            lo + size - 1,
        ));
    }
    (m, xs)
}

/// A random integer operand: a variable, a constant, or a variable plus a constant.
fn operand(rng: &mut ChaCha8Rng, m: &mut Model, xs: &[ExprId]) -> ExprId {
    let x = xs[rng.gen_range(0..xs.len())];
    match rng.gen_range(0..5) {
        0 => m.push(Expr::Int(rng.gen_range(-12..=12)), Ty::Int, sp()),
        1 => {
            let k = m.push(Expr::Int(rng.gen_range(-7..=7)), Ty::Int, sp());
            m.push(Expr::Add(x, k), Ty::Int, sp())
        }
        _ => x,
    }
}

fn random_table(rng: &mut ChaCha8Rng, m: &mut Model) -> TableId {
    let lo = rng.gen_range(-6..=3);
    let len = rng.gen_range(1..=7);
    let values = (0..len).map(|_| rng.gen_range(-20..=20)).collect();
    m.tables.push(Table {
        name: format!("T{}", m.tables.len()),
        lo,
        values,
    });
    TableId((m.tables.len() - 1) as u32)
}

/// Run `cases` seeded cases of an operator test.
fn op_test(
    seed: u64,
    cases: usize,
    build: impl Fn(&mut ChaCha8Rng, &mut Model, &[ExprId]) -> ExprId,
) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    for _ in 0..cases {
        let (mut m, xs) = random_vars(&mut rng);
        let e = build(&mut rng, &mut m, &xs);
        let order = if rng.gen_bool(0.5) {
            VarOrder::Declaration
        } else {
            VarOrder::Interleaved
        };
        check_expr(&m, e, order);
    }
}

fn bin_test(seed: u64, mk: fn(ExprId, ExprId) -> Expr, ty: Ty) {
    op_test(seed, 256, |rng, m, xs| {
        let a = operand(rng, m, xs);
        let b = operand(rng, m, xs);
        m.push(mk(a, b), ty, sp())
    });
}

#[test]
fn add_matches_eval() {
    bin_test(1, Expr::Add, Ty::Int);
}

#[test]
fn sub_matches_eval() {
    bin_test(2, Expr::Sub, Ty::Int);
}

#[test]
fn mul_var_var_matches_eval() {
    op_test(3, 256, |rng, m, xs| {
        let a = xs[rng.gen_range(0..xs.len())];
        let b = operand(rng, m, xs);
        m.push(Expr::Mul(a, b), Ty::Int, sp())
    });
}

#[test]
fn mul_const_matches_eval() {
    op_test(4, 256, |rng, m, xs| {
        let a = operand(rng, m, xs);
        let k = m.push(Expr::Int(rng.gen_range(-40..=40)), Ty::Int, sp());
        if rng.gen_bool(0.5) {
            m.push(Expr::Mul(a, k), Ty::Int, sp())
        } else {
            m.push(Expr::Mul(k, a), Ty::Int, sp())
        }
    });
}

#[test]
fn min_max_match_eval() {
    bin_test(5, Expr::Min, Ty::Int);
    bin_test(6, Expr::Max, Ty::Int);
}

#[test]
fn neg_abs_match_eval() {
    op_test(7, 256, |rng, m, xs| {
        let a = operand(rng, m, xs);
        m.push(Expr::Neg(a), Ty::Int, sp())
    });
    op_test(8, 256, |rng, m, xs| {
        let a = operand(rng, m, xs);
        let b = operand(rng, m, xs);
        let d = m.push(Expr::Sub(a, b), Ty::Int, sp());
        m.push(Expr::Abs(d), Ty::Int, sp())
    });
}

#[test]
fn div_matches_eval() {
    for (seed, r) in [(9, Rounding::Floor), (10, Rounding::Nearest)] {
        op_test(seed, 256, |rng, m, xs| {
            let a = operand(rng, m, xs);
            let b = operand(rng, m, xs);
            let s = m.push(Expr::Sub(a, b), Ty::Int, sp());
            let d = rng.gen_range(1..=9);
            m.push(Expr::Div(s, d, r), Ty::Int, sp())
        });
    }
}

#[test]
fn comparisons_match_eval() {
    for (i, op) in [Cmp::Eq, Cmp::Ne, Cmp::Lt, Cmp::Le, Cmp::Gt, Cmp::Ge]
        .into_iter()
        .enumerate()
    {
        op_test(20 + i as u64, 256, |rng, m, xs| {
            let a = operand(rng, m, xs);
            let b = operand(rng, m, xs);
            m.push(Expr::Cmp(op, a, b), Ty::Bool, sp())
        });
    }
}

#[test]
fn ite_matches_eval() {
    op_test(11, 256, |rng, m, xs| {
        let a = operand(rng, m, xs);
        let b = operand(rng, m, xs);
        let c = m.push(Expr::Cmp(Cmp::Lt, a, b), Ty::Bool, sp());
        let t = operand(rng, m, xs);
        let e = operand(rng, m, xs);
        m.push(Expr::Ite(c, t, e), Ty::Int, sp())
    });
}

#[test]
fn ite_only_needs_the_taken_branch() {
    op_test(12, 256, |rng, m, xs| {
        let tab = random_table(rng, m);
        let a = operand(rng, m, xs);
        let b = operand(rng, m, xs);
        let c = m.push(Expr::Cmp(Cmp::Le, a, b), Ty::Bool, sp());
        let i = operand(rng, m, xs);
        let t = m.push(Expr::Table(tab, i), Ty::Int, sp());
        let e = operand(rng, m, xs);
        m.push(Expr::Ite(c, t, e), Ty::Int, sp())
    });
}

#[test]
fn membership_matches_eval() {
    op_test(13, 256, |rng, m, xs| {
        let a = operand(rng, m, xs);
        let n = rng.gen_range(0..5);
        let set = (0..n).map(|_| rng.gen_range(-12..=12)).collect();
        m.push(Expr::In(a, set), Ty::Bool, sp())
    });
}

#[test]
fn table_matches_eval_including_out_of_range() {
    let mut undefined_seen = 0;
    let mut rng = ChaCha8Rng::seed_from_u64(14);
    for _ in 0..256 {
        let (mut m, xs) = random_vars(&mut rng);
        let tab = random_table(&mut rng, &mut m);
        let i = operand(&mut rng, &mut m, &xs);
        let e = m.push(Expr::Table(tab, i), Ty::Int, sp());
        let total = valuations(&m).len();
        let defined = check_expr(&m, e, VarOrder::Interleaved);
        if defined < total {
            undefined_seen += 1;
        }
    }
    assert!(undefined_seen > 50, "out-of-range look-ups are exercised");
}

#[test]
fn bool_ops_match_eval() {
    op_test(15, 256, |rng, m, xs| {
        let mut atoms = Vec::new();
        for _ in 0..3 {
            let a = operand(rng, m, xs);
            let b = operand(rng, m, xs);
            atoms.push(m.push(Expr::Cmp(Cmp::Lt, a, b), Ty::Bool, sp()));
        }
        // one atom may be undefined (a table look-up)
        let tab = random_table(rng, m);
        let i = operand(rng, m, xs);
        let t = m.push(Expr::Table(tab, i), Ty::Int, sp());
        let z = m.push(Expr::Int(0), Ty::Int, sp());
        atoms.push(m.push(Expr::Cmp(Cmp::Ge, t, z), Ty::Bool, sp()));
        let pick = |rng: &mut ChaCha8Rng| atoms[rng.gen_range(0..atoms.len())];
        let (a, b) = (pick(rng), pick(rng));
        match rng.gen_range(0..7) {
            0 => m.push(Expr::Not(a), Ty::Bool, sp()),
            1 => m.push(Expr::And(vec![a, b, pick(rng)]), Ty::Bool, sp()),
            2 => m.push(Expr::Or(vec![a, b]), Ty::Bool, sp()),
            3 => m.push(Expr::Xor(a, b), Ty::Bool, sp()),
            4 => m.push(Expr::Implies(a, b), Ty::Bool, sp()),
            5 => m.push(Expr::Iff(a, b), Ty::Bool, sp()),
            _ => {
                let c = pick(rng);
                m.push(Expr::Ite(c, a, b), Ty::Bool, sp())
            }
        }
    });
}

/// A random integer expression of bounded depth over the variables.
fn rand_int(rng: &mut ChaCha8Rng, m: &mut Model, xs: &[ExprId], depth: u32) -> ExprId {
    if depth == 0 || rng.gen_bool(0.25) {
        return operand(rng, m, xs);
    }
    let d = depth - 1;
    let a = rand_int(rng, m, xs, d);
    match rng.gen_range(0..11) {
        0 => {
            let b = rand_int(rng, m, xs, d);
            m.push(Expr::Add(a, b), Ty::Int, sp())
        }
        1 => {
            let b = rand_int(rng, m, xs, d);
            m.push(Expr::Sub(a, b), Ty::Int, sp())
        }
        2 => {
            let b = operand(rng, m, xs);
            m.push(Expr::Mul(a, b), Ty::Int, sp())
        }
        3 => m.push(Expr::Neg(a), Ty::Int, sp()),
        4 => {
            let r = if rng.gen_bool(0.5) {
                Rounding::Floor
            } else {
                Rounding::Nearest
            };
            m.push(Expr::Div(a, rng.gen_range(1..=6), r), Ty::Int, sp())
        }
        5 => {
            let b = rand_int(rng, m, xs, d);
            m.push(Expr::Min(a, b), Ty::Int, sp())
        }
        6 => {
            let b = rand_int(rng, m, xs, d);
            m.push(Expr::Max(a, b), Ty::Int, sp())
        }
        7 => m.push(Expr::Abs(a), Ty::Int, sp()),
        8 => {
            let c = rand_bool(rng, m, xs, d);
            let b = rand_int(rng, m, xs, d);
            m.push(Expr::Ite(c, a, b), Ty::Int, sp())
        }
        9 => {
            let t = random_table(rng, m);
            m.push(Expr::Table(t, a), Ty::Int, sp())
        }
        _ => a,
    }
}

fn rand_bool(rng: &mut ChaCha8Rng, m: &mut Model, xs: &[ExprId], depth: u32) -> ExprId {
    let d = depth.saturating_sub(1);
    match rng.gen_range(0..6) {
        0 if depth > 0 => {
            let a = rand_bool(rng, m, xs, d);
            let b = rand_bool(rng, m, xs, d);
            m.push(Expr::And(vec![a, b]), Ty::Bool, sp())
        }
        1 if depth > 0 => {
            let a = rand_bool(rng, m, xs, d);
            m.push(Expr::Not(a), Ty::Bool, sp())
        }
        2 => {
            let a = rand_int(rng, m, xs, d);
            let set = (0..3).map(|_| rng.gen_range(-10..=10)).collect();
            m.push(Expr::In(a, set), Ty::Bool, sp())
        }
        _ => {
            let ops = [Cmp::Eq, Cmp::Ne, Cmp::Lt, Cmp::Le, Cmp::Gt, Cmp::Ge];
            let op = ops[rng.gen_range(0..ops.len())];
            let a = rand_int(rng, m, xs, d);
            let b = rand_int(rng, m, xs, d);
            m.push(Expr::Cmp(op, a, b), Ty::Bool, sp())
        }
    }
}

#[test]
fn nested_expressions_match_eval() {
    let mut rng = ChaCha8Rng::seed_from_u64(99);
    for i in 0..300 {
        let (mut m, xs) = random_vars(&mut rng);
        let e = if i % 2 == 0 {
            rand_int(&mut rng, &mut m, &xs, 3)
        } else {
            rand_bool(&mut rng, &mut m, &xs, 3)
        };
        check_expr(&m, e, VarOrder::Interleaved);
    }
}

#[test]
fn overflow_of_i64_is_undefined() {
    let mut m = Model::default();
    let x = int_var(&mut m, "x", Role::State, i64::MAX - 2, i64::MAX);
    let y = int_var(&mut m, "y", Role::State, -1, 1);
    let s = m.push(Expr::Add(x, y), Ty::Int, sp());
    check_expr(&m, s, VarOrder::Declaration);
    let n = m.push(Expr::Neg(x), Ty::Int, sp());
    let t = m.push(Expr::Sub(n, y), Ty::Int, sp());
    let t2 = m.push(Expr::Sub(t, y), Ty::Int, sp());
    let t3 = m.push(Expr::Sub(t2, y), Ty::Int, sp());
    check_expr(&m, t3, VarOrder::Declaration);
    let k = m.push(Expr::Int(2), Ty::Int, sp());
    let p = m.push(Expr::Mul(x, k), Ty::Int, sp());
    let d = check_expr(&m, p, VarOrder::Declaration);
    assert_eq!(d, 0);
    let mut m = Model::default();
    let z = int_var(&mut m, "z", Role::State, i64::MIN, i64::MIN + 2);
    let a = m.push(Expr::Abs(z), Ty::Int, sp());
    assert_eq!(check_expr(&m, a, VarOrder::Declaration), 2);
}

// ----- game level ---------------------------------------------------------------------------

/// Every assignment of all BDD variables (small games only).
fn all_assignments(n: usize) -> impl Iterator<Item = Vec<bool>> {
    (0u64..1 << n).map(move |k| (0..n).map(|i| (k >> i) & 1 == 1).collect())
}

fn raw_ok(m: &Model, v: usize, raw: i64) -> bool {
    match m.vars[v].domain {
        Domain::Bool => true,
        Domain::Int { lo, hi } => lo <= raw && raw <= hi,
    }
}

fn holds(m: &Model, e: ExprId, env: &dyn Fn(VarId) -> i64) -> bool {
    matches!(m.eval(e, env), Ok(Value::Bool(true)))
}

/// Brute-force comparison of a whole game with `Model::eval`.
fn check_game(m: &Model, order: VarOrder) -> Game<Biodivine> {
    let g: Game<Biodivine> = encode_with(m, &EncodeOptions { order }, Budget::unlimited()).unwrap();
    let n = g.bits.len();
    assert!(n <= 16, "test model too large");
    assert_eq!(g.signals.len(), m.vars.len());
    for l in &g.latches {
        assert_eq!(l.next.0, l.cur.0 + 1, "cur/next adjacent");
        assert_eq!(g.bits[l.next.index()].role, BitRole::Next);
    }
    for asg in all_assignments(n) {
        let raw: Vec<i64> = g.signals.iter().map(|s| s.decode(&asg)).collect();
        let ok: Vec<bool> = (0..raw.len()).map(|i| raw_ok(m, i, raw[i])).collect();
        let env = |v: VarId| raw[v.0 as usize];
        let role_ok = |r: Role| (0..raw.len()).all(|i| m.vars[i].role != r || ok[i]);
        // init
        let want_init = role_ok(Role::State) && m.initial.iter().all(|c| holds(m, c.expr, &env));
        assert_eq!(g.engine.eval(&g.init, &asg), want_init, "init at {raw:?}");
        if !role_ok(Role::State) {
            continue; // only valid states matter below
        }
        let want_assume =
            role_ok(Role::Input) && m.assertions.iter().all(|c| holds(m, c.expr, &env));
        assert_eq!(
            g.engine.eval(&g.assume, &asg),
            want_assume,
            "assume at {raw:?}"
        );
        if !role_ok(Role::Input) {
            continue;
        }
        // safe = invariants and range obligations and control validity
        let mut want_safe = role_ok(Role::Controllable);
        if want_safe {
            want_safe = m.invariants.iter().all(|c| holds(m, c.expr, &env));
            for (x, e) in &m.transitions {
                let r = m.eval(*e, &env);
                let fine = match (r, m.vars[x.0 as usize].domain) {
                    (Ok(v), Domain::Int { lo, hi }) => lo <= v.as_int() && v.as_int() <= hi,
                    (Ok(_), Domain::Bool) => true,
                    (Err(_), _) => false,
                };
                want_safe &= fine;
            }
        }
        let got_safe = g.safe.iter().all(|s| g.engine.eval(&s.bdd, &asg));
        assert_eq!(got_safe, want_safe, "safe at {raw:?}");
        if !want_safe {
            continue;
        }
        // next state
        let bits = g.step_bits(&asg);
        let mut next = asg.clone();
        for (l, b) in g.latches.iter().zip(&bits) {
            next[l.cur.index()] = *b;
        }
        for (i, s) in g.signals.iter().enumerate() {
            if m.vars[i].role != Role::State {
                continue;
            }
            let want = match m.transition(VarId(i as u32)) {
                Some(e) => m.eval(e, &env).unwrap().as_int(),
                None => raw[i],
            };
            assert_eq!(s.decode(&next), want, "next {} at {raw:?}", s.name);
        }
        // objectives
        for o in &g.objectives {
            let cls = match o.goal {
                Goal::Reachable => &m.reachable,
                Goal::Attractive => &m.attractive,
                Goal::Recurrent => &m.recurrent,
            };
            let want = cls.iter().all(|c| holds(m, c.expr, &env));
            assert_eq!(g.engine.eval(&o.target.bdd, &asg), want);
        }
    }
    g
}

fn two_var_model() -> Model {
    let mut m = Model {
        name: "two".into(),
        ..Model::default()
    };
    let x = int_var(&mut m, "x", Role::State, -2, 2);
    let u = int_var(&mut m, "u", Role::Input, 0, 2);
    let c = int_var(&mut m, "c", Role::Controllable, 0, 2);
    m.vars[2].preferred = Some(1);
    let s = m.push(Expr::Add(x, u), Ty::Int, sp());
    let t = m.push(Expr::Sub(s, c), Ty::Int, sp());
    m.transitions.push((VarId(0), t));
    let z = m.push(Expr::Int(0), Ty::Int, sp());
    let one = m.push(Expr::Int(1), Ty::Int, sp());
    let x0 = m.push(Expr::Cmp(Cmp::Eq, x, z), Ty::Bool, sp());
    let x1 = m.push(Expr::Cmp(Cmp::Gt, x, one), Ty::Bool, sp());
    let init = m.push(Expr::Or(vec![x0, x1]), Ty::Bool, sp());
    m.initial.push(clause(init, "x = 0 or x > 1"));
    let u1 = m.push(Expr::Cmp(Cmp::Ne, u, one), Ty::Bool, sp());
    let xn = m.push(Expr::Cmp(Cmp::Lt, x, z), Ty::Bool, sp());
    let asrt = m.push(Expr::Or(vec![u1, xn]), Ty::Bool, sp());
    m.assertions.push(clause(asrt, "u != 1 or x < 0"));
    let m2 = m.push(Expr::Int(-2), Ty::Int, sp());
    let inv = m.push(Expr::Cmp(Cmp::Ne, x, m2), Ty::Bool, sp());
    m.invariants.push(clause(inv, "x != -2"));
    m.reachable.push(clause(x0, "x = 0"));
    m.recurrent.push(clause(x1, "x > 1"));
    m.recurrent.push(clause(inv, "x != -2"));
    m
}

#[test]
fn two_var_game_matches_brute_force() {
    let m = two_var_model();
    for order in [
        VarOrder::Declaration,
        VarOrder::Interleaved,
        VarOrder::InterleavedLsbFirst,
    ] {
        let g = check_game(&m, order);
        let labels: Vec<&str> = g.safe.iter().map(|s| s.label.as_str()).collect();
        assert_eq!(
            labels,
            [
                "x != -2",
                "range: x := ((x + u) - c) stays in int[-2..2]",
                "controllable c has a valid code (int[0..2])"
            ]
        );
        assert_eq!(g.objectives.len(), 2);
        assert_eq!(g.objectives[0].goal, Goal::Reachable);
        assert_eq!(g.objectives[1].goal, Goal::Recurrent);
        assert_eq!(g.objectives[1].target.label, "x > 1 and x != -2");
        // controls: c MSB first, preferred raw 1 = code 01
        let c = &g.signals[2];
        assert_eq!(
            g.controls,
            vec![
                Control {
                    var: c.bits[1],
                    prefer: false
                },
                Control {
                    var: c.bits[0],
                    prefer: true
                }
            ]
        );
        assert_eq!(g.inputs.len(), 2);
        assert_eq!(g.latches.len(), 3);
        assert_eq!(g.bit_name(g.signals[0].bits[2]), "x#2");
    }
}

#[test]
fn range_obligations_appear_exactly_when_needed() {
    let range_guards = |m: &Model| -> Vec<String> {
        let g = check_game(m, VarOrder::Interleaved);
        g.safe
            .iter()
            .filter(|s| s.label.starts_with("range: "))
            .map(|s| s.label.clone())
            .collect()
    };
    let base = || {
        let mut m = Model::default();
        let x = int_var(&mut m, "x", Role::State, 0, 4);
        let b = bool_var(&mut m, "b", Role::State);
        (m, x, b)
    };
    // saturated increment: proved
    let (mut m, x, _) = base();
    let one = m.push(Expr::Int(1), Ty::Int, sp());
    let four = m.push(Expr::Int(4), Ty::Int, sp());
    let s = m.push(Expr::Add(x, one), Ty::Int, sp());
    let e = m.push(Expr::Min(s, four), Ty::Int, sp());
    m.transitions.push((VarId(0), e));
    assert!(range_guards(&m).is_empty());
    // plain increment: obligation
    let (mut m, x, _) = base();
    let one = m.push(Expr::Int(1), Ty::Int, sp());
    let s = m.push(Expr::Add(x, one), Ty::Int, sp());
    m.transitions.push((VarId(0), s));
    assert_eq!(range_guards(&m), ["range: x := (x + 1) stays in int[0..4]"]);
    // table covering the whole range: proved; values out of range: obligation
    for (values, expect) in [(vec![0, 1, 2, 3, 4], 0), (vec![0, 1, 2, 3, 5], 1)] {
        let (mut m, x, _) = base();
        m.tables.push(Table {
            name: "T".into(),
            lo: 0,
            values,
        });
        let t = m.push(Expr::Table(TableId(0), x), Ty::Int, sp());
        m.transitions.push((VarId(0), t));
        assert_eq!(range_guards(&m).len(), expect);
    }
    // table too short: may be undefined, for Int and Bool targets
    let (mut m, x, _) = base();
    m.tables.push(Table {
        name: "T".into(),
        lo: 1,
        values: vec![1, 2, 3, 4],
    });
    let t = m.push(Expr::Table(TableId(0), x), Ty::Int, sp());
    m.transitions.push((VarId(0), t));
    let z = m.push(Expr::Int(2), Ty::Int, sp());
    let c = m.push(Expr::Cmp(Cmp::Gt, t, z), Ty::Bool, sp());
    m.transitions.push((VarId(1), c));
    assert_eq!(
        range_guards(&m),
        [
            "range: x := T[x] stays in int[0..4]",
            "range: b := (T[x] > 2) is defined"
        ]
    );
    // a Bool copy and a keep: no obligations
    let (mut m, _, b) = base();
    let nb = m.push(Expr::Not(b), Ty::Bool, sp());
    m.transitions.push((VarId(1), nb));
    assert!(range_guards(&m).is_empty());
}

#[test]
fn control_validity_guard_only_for_non_power_of_two() {
    for (hi, expect) in [(2, true), (3, false), (0, false)] {
        let mut m = Model::default();
        let _ = int_var(&mut m, "c", Role::Controllable, 0, hi);
        let g = check_game(&m, VarOrder::Declaration);
        let has = g.safe.iter().any(|s| s.label.contains("valid code"));
        assert_eq!(has, expect, "domain 0..{hi}");
    }
}

#[test]
fn random_games_match_brute_force() {
    let mut rng = ChaCha8Rng::seed_from_u64(2024);
    for _ in 0..60 {
        let mut m = Model::default();
        let mut xs = Vec::new();
        let lo = rng.gen_range(-4..=2);
        xs.push(int_var(
            &mut m,
            "s",
            Role::State,
            lo,
            lo + rng.gen_range(0..=4),
        ));
        let lo = rng.gen_range(-2..=2);
        xs.push(int_var(
            &mut m,
            "u",
            Role::Input,
            lo,
            lo + rng.gen_range(0..=2),
        ));
        let lo = rng.gen_range(-2..=2);
        xs.push(int_var(
            &mut m,
            "c",
            Role::Controllable,
            lo,
            lo + rng.gen_range(0..=2),
        ));
        let t = rand_int(&mut rng, &mut m, &xs, 2);
        m.transitions.push((VarId(0), t));
        let i = rand_bool(&mut rng, &mut m, &xs[..1], 2);
        m.initial.push(clause(i, "init"));
        let a = rand_bool(&mut rng, &mut m, &xs[..2], 2);
        m.assertions.push(clause(a, "assume"));
        let s = rand_bool(&mut rng, &mut m, &xs, 2);
        m.invariants.push(clause(s, "inv"));
        let r = rand_bool(&mut rng, &mut m, &xs[..1], 1);
        m.attractive.push(clause(r, "target"));
        check_game(&m, VarOrder::Interleaved);
    }
}

#[test]
fn bad_models_are_errors_not_panics() {
    let mut m = Model::default();
    let _ = int_var(&mut m, "x", Role::State, 3, 2);
    assert!(matches!(
        encode::<Biodivine>(&m, Budget::unlimited()),
        Err(Error::Input(_))
    ));
    let mut m = Model::default();
    let _ = int_var(&mut m, "x", Role::State, i64::MIN, i64::MAX);
    assert!(matches!(
        encode::<Biodivine>(&m, Budget::unlimited()),
        Err(Error::Input(_))
    ));
    let mut m = Model::default();
    let x = int_var(&mut m, "x", Role::State, 0, 3);
    let d = m.push(Expr::Div(x, 0, Rounding::Floor), Ty::Int, sp());
    m.transitions.push((VarId(0), d));
    assert!(encode::<Biodivine>(&m, Budget::unlimited()).is_err());
    let mut m = Model::default();
    let _ = int_var(&mut m, "u", Role::Input, 0, 3);
    let k = m.push(Expr::Int(1), Ty::Int, sp());
    m.transitions.push((VarId(0), k));
    assert!(encode::<Biodivine>(&m, Budget::unlimited()).is_err());
    // dangling and cyclic expression ids
    let mut m = Model::default();
    let _ = int_var(&mut m, "x", Role::State, 0, 3);
    let bad = m.push(Expr::Not(ExprId(77)), Ty::Bool, sp());
    m.invariants.push(clause(bad, "bad"));
    assert!(encode::<Biodivine>(&m, Budget::unlimited()).is_err());
    let mut m = Model::default();
    let _ = int_var(&mut m, "x", Role::State, 0, 3);
    let cyc = m.push(Expr::Not(ExprId(1)), Ty::Bool, sp());
    m.invariants.push(clause(cyc, "cyc"));
    assert!(encode::<Biodivine>(&m, Budget::unlimited()).is_err());
    // a tiny node budget runs out cleanly
    let mut m = Model::default();
    let x = int_var(&mut m, "x", Role::State, 0, 1000);
    let y = int_var(&mut m, "y", Role::Input, 0, 1000);
    let p = m.push(Expr::Mul(x, y), Ty::Int, sp());
    let k = m.push(Expr::Int(5000), Ty::Int, sp());
    let c = m.push(Expr::Cmp(Cmp::Eq, p, k), Ty::Bool, sp());
    m.assertions.push(clause(c, "xy"));
    assert!(matches!(
        encode::<Biodivine>(&m, Budget::new(Some(50), None)),
        Err(Error::Exhausted(_))
    ));
}

// ----- order measurements (run with `cargo test -p dcs-synth --lib measure_orders -- --ignored --nocapture`)

/// A tiny builder for hand-written benchmark models.
struct Mb {
    m: Model,
}

impl Mb {
    fn new(name: &str) -> Self {
        Mb {
            m: Model {
                name: name.into(),
                ..Model::default()
            },
        }
    }
    fn int(&mut self, name: &str, role: Role, lo: i64, hi: i64) -> ExprId {
        int_var(&mut self.m, name, role, lo, hi)
    }
    fn k(&mut self, c: i64) -> ExprId {
        self.m.push(Expr::Int(c), Ty::Int, sp())
    }
    fn e(&mut self, e: Expr, ty: Ty) -> ExprId {
        self.m.push(e, ty, sp())
    }
    fn cmp(&mut self, op: Cmp, a: ExprId, b: ExprId) -> ExprId {
        self.e(Expr::Cmp(op, a, b), Ty::Bool)
    }
    fn var_id(&self, name: &str) -> VarId {
        VarId(self.m.vars.iter().position(|v| v.name == name).unwrap() as u32)
    }
}

/// `n` drones on a `size`×`size` grid, each steered by a controllable step in -1..1 per axis,
/// pushed by an uncontrollable wind; no two drones on one cell, stay away from the border.
fn drones(n: usize, size: i64) -> Model {
    let mut b = Mb::new(&format!("drones{n}x{size}"));
    let mut pos = Vec::new();
    for i in 0..n {
        let x = b.int(&format!("x[{i}]"), Role::State, 0, size - 1);
        let y = b.int(&format!("y[{i}]"), Role::State, 0, size - 1);
        pos.push((x, y));
    }
    let w = b.int("wind", Role::Input, -1, 1);
    let mut steps = Vec::new();
    for i in 0..n {
        let dx = b.int(&format!("dx[{i}]"), Role::Controllable, -1, 1);
        let dy = b.int(&format!("dy[{i}]"), Role::Controllable, -1, 1);
        steps.push((dx, dy));
    }
    for i in 0..n {
        let (x, y) = pos[i];
        let (dx, dy) = steps[i];
        let sx = b.e(Expr::Add(x, dx), Ty::Int);
        let sx = b.e(Expr::Add(sx, w), Ty::Int);
        let sy = b.e(Expr::Add(y, dy), Ty::Int);
        let xv = b.var_id(&format!("x[{i}]"));
        let yv = b.var_id(&format!("y[{i}]"));
        b.m.transitions.push((xv, sx));
        b.m.transitions.push((yv, sy));
        let z = b.k(0);
        let i0 = b.cmp(Cmp::Eq, y, z);
        b.m.initial.push(clause(i0, "y = 0"));
        let xi = b.k(2 * i as i64 % size);
        let i1 = b.cmp(Cmp::Eq, x, xi);
        b.m.initial.push(clause(i1, "x = i"));
        let top = b.k(size - 1);
        let goal = b.cmp(Cmp::Eq, y, top);
        b.m.recurrent.push(clause(goal, "y = top"));
    }
    for i in 0..n {
        for j in i + 1..n {
            let ddx = b.e(Expr::Sub(pos[i].0, pos[j].0), Ty::Int);
            let ddx = b.e(Expr::Abs(ddx), Ty::Int);
            let ddy = b.e(Expr::Sub(pos[i].1, pos[j].1), Ty::Int);
            let ddy = b.e(Expr::Abs(ddy), Ty::Int);
            let d = b.e(Expr::Add(ddx, ddy), Ty::Int);
            let one = b.k(1);
            let sep = b.cmp(Cmp::Gt, d, one);
            b.m.invariants.push(clause(sep, "separated"));
        }
    }
    b.m
}

/// A tank: level := level + inflow - outflow, with a fixed-point style rescale.
fn tank(hi: i64) -> Model {
    let mut b = Mb::new(&format!("tank{hi}"));
    let l = b.int("level", Role::State, 0, hi);
    let t = b.int("temp", Role::State, -20, 40);
    let i = b.int("inflow", Role::Input, 0, 9);
    let o = b.int("outflow", Role::Controllable, 0, 12);
    let h = b.int("heat", Role::Controllable, 0, 3);
    let s = b.e(Expr::Add(l, i), Ty::Int);
    let s = b.e(Expr::Sub(s, o), Ty::Int);
    b.m.transitions.push((VarId(0), s));
    let k3 = b.k(3);
    let h3 = b.e(Expr::Mul(h, k3), Ty::Int);
    let dt = b.e(Expr::Add(t, h3), Ty::Int);
    let cool = b.e(Expr::Div(dt, 2, Rounding::Nearest), Ty::Int);
    let nt = b.e(Expr::Max(cool, t), Ty::Int);
    let k40 = b.k(40);
    let nt = b.e(Expr::Min(nt, k40), Ty::Int);
    b.m.transitions.push((VarId(1), nt));
    let lo = b.k(hi / 10);
    let hi2 = b.k(hi - hi / 10);
    let a = b.cmp(Cmp::Ge, l, lo);
    let c = b.cmp(Cmp::Le, l, hi2);
    b.m.invariants.push(clause(a, "level >= lo"));
    b.m.invariants.push(clause(c, "level <= hi"));
    let half = b.k(hi / 2);
    let g = b.cmp(Cmp::Eq, l, half);
    b.m.initial.push(clause(g, "level = half"));
    b.m.recurrent.push(clause(g, "level = half"));
    b.m
}

/// `n` counters sharing a capacity: c_i := c_i + inc_i - dec_i, sum <= cap.
fn counters(n: usize, hi: i64) -> Model {
    let mut b = Mb::new(&format!("counters{n}x{hi}"));
    let cs: Vec<ExprId> = (0..n)
        .map(|i| b.int(&format!("c[{i}]"), Role::State, 0, hi))
        .collect();
    let inc: Vec<ExprId> = (0..n)
        .map(|i| b.int(&format!("inc[{i}]"), Role::Input, 0, 2))
        .collect();
    let dec: Vec<ExprId> = (0..n)
        .map(|i| b.int(&format!("dec[{i}]"), Role::Controllable, 0, 3))
        .collect();
    let mut sum = b.k(0);
    for i in 0..n {
        let s = b.e(Expr::Add(cs[i], inc[i]), Ty::Int);
        let s = b.e(Expr::Sub(s, dec[i]), Ty::Int);
        let z = b.k(0);
        let s = b.e(Expr::Max(s, z), Ty::Int);
        let top = b.k(hi);
        let s = b.e(Expr::Min(s, top), Ty::Int);
        b.m.transitions.push((VarId(i as u32), s));
        sum = b.e(Expr::Add(sum, cs[i]), Ty::Int);
    }
    let cap = b.k(hi * n as i64 / 2);
    let inv = b.cmp(Cmp::Le, sum, cap);
    b.m.invariants.push(clause(inv, "sum <= cap"));
    b.m
}

/// Node counts of an encoded game: shared DAG of every function, and the monolithic relation.
fn sizes(m: &Model, order: VarOrder) -> (usize, usize) {
    let g: Game<Biodivine> = encode_with(m, &EncodeOptions { order }, Budget::unlimited()).unwrap();
    let mut roots: Vec<B> = g.latches.iter().map(|l| l.func.clone()).collect();
    roots.push(g.init.clone());
    roots.push(g.assume.clone());
    roots.extend(g.safe.iter().map(|s| s.bdd.clone()));
    roots.extend(g.objectives.iter().map(|o| o.target.bdd.clone()));
    let dag = g.engine.to_dag(&roots).len();
    let safe = g.safe_all().unwrap();
    let rel = g.relation(&safe).unwrap();
    (dag, g.engine.node_count(&rel))
}

#[test]
#[ignore]
fn measure_orders() {
    let mut models = vec![
        drones(2, 8),
        drones(3, 8),
        tank(100),
        counters(3, 31),
        counters(4, 15),
    ];
    // shipped models, once the front-end exists
    if let Ok(dir) = std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../models")) {
        let mut paths: Vec<_> = dir.flatten().map(|e| e.path()).collect();
        paths.sort();
        for p in paths {
            if p.extension().is_some_and(|x| x == "ctrln") {
                let text = std::fs::read_to_string(&p).unwrap_or_default();
                let name = p
                    .file_name()
                    .unwrap_or_default()
                    .to_string_lossy()
                    .to_string();
                if let Ok(m) = crate::lang::parse_model(&name, &text) {
                    models.push(m);
                }
            }
        }
    }
    println!(
        "| model | bits | declaration (funcs / relation) | interleaved | interleaved LSB first |"
    );
    println!("|---|---|---|---|---|");
    for m in &models {
        let lay = layout(m, &EncodeOptions::default()).unwrap();
        let d = sizes(m, VarOrder::Declaration);
        let i = sizes(m, VarOrder::Interleaved);
        let l = sizes(m, VarOrder::InterleavedLsbFirst);
        println!(
            "| {} | {} | {} / {} | {} / {} | {} / {} |",
            m.name,
            lay.bits.len(),
            d.0,
            d.1,
            i.0,
            i.1,
            l.0,
            l.1
        );
    }
}
