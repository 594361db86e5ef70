use super::rat::Rat;
use super::{parse_model, parse_model_bytes};
use crate::model::{Domain, Expr, Model, Role, Value, VarId, View};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const MODELS: &[(&str, &str)] = &[
    (
        "counter.ctrln",
        include_str!("../../../models/counter.ctrln"),
    ),
    (
        // The paper's hand-written altitude model (Eq. 7-11, fixed-point `real` variables),
        // which `models/uav_altitude.ctrln` held before it became the generated one.
        "paper_uav_altitude.ctrln",
        include_str!("testdata/paper_uav_altitude.ctrln"),
    ),
    (
        "uav_attitude.ctrln",
        include_str!("../../../models/uav_attitude.ctrln"),
    ),
    (
        "uav_mutex.ctrln",
        include_str!("../../../models/uav_mutex.ctrln"),
    ),
    (
        "uav_altitude.ctrln",
        include_str!("../../../models/uav_altitude.ctrln"),
    ),
];

fn parse(src: &str) -> Model {
    match parse_model("test.ctrln", src) {
        Ok(m) => m,
        Err(e) => panic!("{e}\n{src}"),
    }
}

fn var(m: &Model, name: &str) -> VarId {
    match m.vars.iter().position(|v| v.name == name) {
        Some(i) => VarId(i as u32),
        None => panic!("no variable {name}"),
    }
}

/// Evaluate a clause with named raw values.
fn eval_with(m: &Model, e: crate::model::ExprId, vals: &[(&str, i64)]) -> Value {
    let env: Vec<i64> = m
        .vars
        .iter()
        .map(|v| {
            vals.iter()
                .find(|(n, _)| *n == v.name)
                .map(|(_, x)| *x)
                .unwrap_or(0)
        })
        .collect();
    match m.eval(e, &|v: VarId| env[v.0 as usize]) {
        Ok(v) => v,
        Err(u) => panic!("undefined at {:?}", m.node(u.at)),
    }
}

fn bits(d: Domain) -> u32 {
    match d {
        Domain::Bool => 1,
        Domain::Int { lo, hi } => 64 - ((hi - lo) as u64).leading_zeros(),
    }
}

#[test]
fn shipped_models_parse_and_are_small() {
    for (name, text) in MODELS {
        let m = match parse_model(name, text) {
            Ok(m) => m,
            Err(e) => panic!("{name}: {e}"),
        };
        assert!(!m.invariants.is_empty(), "{name}");
        for v in &m.vars {
            assert!(bits(v.domain) <= 8, "{name}: {} too wide", v.name);
        }
        // Every state variable has a transition.
        for v in m.vars_with(Role::State) {
            assert!(m.transition(v).is_some(), "{name}: {}", m.var(v).name);
        }
    }
}

#[test]
fn family_expansion_names() {
    let m = parse(MODELS[3].1);
    let names: Vec<&str> = m.vars.iter().map(|v| v.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "pos[0]", "pos[1]", "pos[2]", "moves[0]", "moves[1]", "moves[2]", "c[0]", "c[1]",
            "c[2]"
        ]
    );
    let defs: Vec<&str> = m.definitions.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(
        defs,
        ["busy[0]", "busy[1]", "busy[2]", "busy[3]", "busy[4]"]
    );
    assert_eq!(m.initial.len(), 3);
    assert_eq!(m.initial[1].label, "pos[i] = i [i=1]");
    assert_eq!(m.transitions.len(), 3);
    // Mutual exclusion invariant: exhaustive over positions.
    let inv = m.invariants[0].expr;
    for a in 0..5 {
        for b in 0..5 {
            for c in 0..5 {
                let ok = a != b && b != c && a != c;
                let v = eval_with(&m, inv, &[("pos[0]", a), ("pos[1]", b), ("pos[2]", c)]);
                assert_eq!(v, Value::Bool(ok));
            }
        }
    }
    // The cost looks up dist[c[i]][goal[i]].
    let cost = m.minimize.as_ref().map(|c| c.expr);
    let cost = cost.unwrap_or_else(|| panic!("no cost"));
    let v = eval_with(&m, cost, &[("c[0]", 1), ("c[1]", 2), ("c[2]", 2)]);
    // dist[1][4] + dist[2][0] + dist[2][2] = 5 + 4 + 0
    assert_eq!(v, Value::Int(9));
}

#[test]
fn multi_names_and_loops() {
    let m = parse(
        "!constant N = 2;\n!state a, b : bool; g[i][j] : int[0..i + j] for i in 0..N, j in 0..N;\n\
         !input u : int[0..3];\n\
         !transition for i in 0..N { for j in 0..N { g[i][j] := 0; } } a := b;\n\
         !invariant g[1][1] <= 2;",
    );
    let names: Vec<&str> = m.vars.iter().map(|v| v.name.as_str()).collect();
    assert_eq!(
        names,
        ["a", "b", "g[0][0]", "g[0][1]", "g[1][0]", "g[1][1]", "u"]
    );
    assert_eq!(m.vars[5].domain, Domain::Int { lo: 0, hi: 2 });
    assert_eq!(m.transitions.len(), 5);
}

#[test]
fn fixed_point_scaling() {
    let m = parse(
        "!state x : real[0.0..2.0] step 0.25; y : real[-1.0..1.0] step 0.5; n : int[0..10];\n\
         !transition\n\
           x := x + y;          // scales 1/4 and 1/2: exact, no rounding\n\
           y := x * 0.5;        // 1/8 to 1/2: rounded to nearest (ties up)\n\
           n := (x + y) / 0.25; // exact value (x + y) * 4, stored as an integer\n\
         !invariant x * 3 >= y / 3; x = 0.75;",
    );
    let x = var(&m, "x");
    assert_eq!(m.vars[0].domain, Domain::Int { lo: 0, hi: 8 });
    assert_eq!(m.vars[0].view, View::Fixed { num: 1, den: 4 });
    assert_eq!(m.vars[1].domain, Domain::Int { lo: -2, hi: 2 });
    let tx = m.transition(x).unwrap_or_else(|| panic!("x"));
    let ty = m.transition(var(&m, "y")).unwrap_or_else(|| panic!("y"));
    let tn = m.transition(var(&m, "n")).unwrap_or_else(|| panic!("n"));
    for xr in 0..=8 {
        for yr in -2..=2 {
            let vals = [("x", xr), ("y", yr)];
            // x' raw (1/4) = x + 2y
            assert_eq!(eval_with(&m, tx, &vals), Value::Int(xr + 2 * yr));
            // y' = x/2 in units of 1/2 = x_raw/4 rounded to nearest, ties up
            let exact = Rat::new(xr, 4).unwrap_or(Rat::ZERO);
            assert_eq!(
                eval_with(&m, ty, &vals),
                Value::Int(exact.round_nearest().unwrap_or(0))
            );
            // n = (x + y) * 4 = x_raw + 2 y_raw
            assert_eq!(eval_with(&m, tn, &vals), Value::Int(xr + 2 * yr));
            // 3x >= y/3 exactly
            let lhs = Rat::new(3 * xr, 4).unwrap_or(Rat::ZERO);
            let rhs = Rat::new(yr, 6).unwrap_or(Rat::ZERO);
            let expect = lhs.cmp_rat(rhs) != std::cmp::Ordering::Less;
            assert_eq!(
                eval_with(&m, m.invariants[0].expr, &vals),
                Value::Bool(expect)
            );
            assert_eq!(
                eval_with(&m, m.invariants[1].expr, &vals),
                Value::Bool(xr == 3)
            );
        }
    }
    // Specific rounding: x = 0.75 (raw 3) -> y' = 0.375 -> nearest 0.5 (raw 1).
    assert_eq!(eval_with(&m, ty, &[("x", 3)]), Value::Int(1));
    // x = 0.25 -> 0.125 -> rounds to 0.0.
    assert_eq!(eval_with(&m, ty, &[("x", 1)]), Value::Int(0));
}

#[test]
fn altitude_dynamics_are_exact() {
    let m = parse(MODELS[1].1);
    let vz = var(&m, "Vz");
    let pz = var(&m, "Pz");
    let tvz = m.transition(vz).unwrap_or_else(|| panic!("Vz"));
    let tpz = m.transition(pz).unwrap_or_else(|| panic!("Pz"));
    for u1 in 16..=24 {
        for w in -1..=1 {
            for v in -8..=8 {
                let vals = [("U1", u1), ("w", w), ("Vz", v), ("Pz", 10)];
                // Vz' = Vz + ((U1 - 20)/2 + w) * 0.5, in units of 0.25
                let vnext = v + (u1 - 20) + 2 * w;
                assert_eq!(eval_with(&m, tvz, &vals), Value::Int(vnext));
                // Pz' = Pz + (Vz + Vz') * 0.25 in units of 0.5, rounded to nearest
                let p = Rat::int(5)
                    .add(Rat::new(v + vnext, 16).unwrap_or(Rat::ZERO))
                    .and_then(|r| r.div(Rat::new(1, 2).unwrap_or(Rat::ONE)))
                    .and_then(|r| r.round_nearest());
                assert_eq!(eval_with(&m, tpz, &vals), Value::Int(p.unwrap_or(0)));
            }
        }
    }
    assert_eq!(m.vars[var(&m, "U1").0 as usize].preferred, Some(20));
}

#[test]
fn precedence() {
    let m = parse(
        "!state a, b, c : bool; x : int[0..3];\n\
         !invariant\n\
           a or b and c;\n\
           not a and b;\n\
           a -> b -> c;\n\
           a <-> b -> c;\n\
           a xor b or c;\n\
           x + 1 * 2 = 3 and -x < 1;",
    );
    let f = |i: usize, a: bool, b: bool, c: bool, x: i64| {
        eval_with(
            &m,
            m.invariants[i].expr,
            &[("a", a as i64), ("b", b as i64), ("c", c as i64), ("x", x)],
        )
    };
    for bits in 0..64 {
        let (a, b, c) = (bits & 1 != 0, bits & 2 != 0, bits & 4 != 0);
        let x = (bits >> 3) & 3;
        assert_eq!(f(0, a, b, c, x), Value::Bool(a || (b && c)));
        assert_eq!(f(1, a, b, c, x), Value::Bool(!a && b));
        assert_eq!(f(2, a, b, c, x), Value::Bool(!a || (!b || c)));
        assert_eq!(f(3, a, b, c, x), Value::Bool(a == (!b || c)));
        assert_eq!(f(4, a, b, c, x), Value::Bool((a ^ b) || c));
        assert_eq!(f(5, a, b, c, x), Value::Bool(x + 2 == 3 && -x < 1));
    }
    assert_eq!(m.invariants[5].label, "x + 1 * 2 = 3 and -x < 1");
}

#[test]
fn if_else_extends_right_and_must_typecheck() {
    let r = parse_model(
        "t.ctrln",
        "!state a : bool; x : int[0..3];\n!invariant if a then x else 2 = 2;",
    );
    let msg = match r {
        Err(e) => e.to_string(),
        Ok(_) => panic!("accepted"),
    };
    assert!(msg.starts_with("t.ctrln:2:"), "{msg}");
    assert!(msg.contains("type mismatch"), "{msg}");
}

#[test]
fn tables_and_guards() {
    let m = parse(
        "!constant t : int[2][3] = [[1, 2, 3], [4, 5, 6]]; s = [0.5, 1.25];\n\
         !state i : int[0..3]; j : int[-1..3];\n\
         !invariant t[i][j] > 0; s[i] = 1.25; t[1][2] + s[0] = 6.5;",
    );
    assert_eq!(m.tables[0].values, [1, 2, 3, 4, 5, 6]);
    assert_eq!(m.tables[1].values, [2, 5]);
    for i in 0..=3 {
        for j in -1..=3 {
            let env = |v: VarId| if v.0 == 0 { i } else { j };
            let r = m.eval(m.invariants[0].expr, &env);
            if (0..2).contains(&i) && (0..3).contains(&j) {
                assert_eq!(r, Ok(Value::Bool(true)));
            } else {
                assert!(r.is_err(), "t[{i}][{j}] must be undefined");
            }
            let r = m.eval(m.invariants[1].expr, &env);
            if (0..2).contains(&i) {
                assert_eq!(r, Ok(Value::Bool(i == 1)));
            } else {
                assert!(r.is_err());
            }
        }
    }
    assert!(matches!(
        m.node(m.invariants[2].expr).expr,
        Expr::Bool(true)
    ));
}

#[test]
fn enums_and_sets() {
    let m = parse(
        "!typedef M = {idle, climb, hold};\n!state m : M; x : int[0..9];\n\
         !transition m := if m = idle then climb else m; x := x;\n\
         !invariant m in {idle, hold}; x in {1, 3, 5..7}; m != climb;",
    );
    assert!(matches!(m.vars[0].view, View::Enum { .. }));
    for mv in 0..3 {
        for x in 0..10 {
            let vals = [("m", mv), ("x", x)];
            assert_eq!(
                eval_with(&m, m.invariants[0].expr, &vals),
                Value::Bool(mv != 1)
            );
            assert_eq!(
                eval_with(&m, m.invariants[1].expr, &vals),
                Value::Bool([1, 3, 5, 6, 7].contains(&x))
            );
            assert_eq!(
                eval_with(&m, m.invariants[2].expr, &vals),
                Value::Bool(mv != 1)
            );
        }
    }
}

#[test]
fn bytes_are_checked() {
    let e = parse_model_bytes("b.ctrln", b"!state x : bool;\n  \xff\n");
    let msg = e.err().map(|e| e.to_string()).unwrap_or_default();
    assert!(msg.starts_with("b.ctrln:2:3: invalid UTF-8"), "{msg}");
    let e = parse_model_bytes("b.ctrln", b"!state x :\0 bool;\n");
    let msg = e.err().map(|e| e.to_string()).unwrap_or_default();
    assert!(
        msg.starts_with("b.ctrln:1:11: control character U+0000"),
        "{msg}"
    );
    assert!(parse_model_bytes("b.ctrln", b"!state x : bool;\r\n\t").is_ok());
}

#[test]
fn deep_nesting_is_an_error_not_a_crash() {
    for n in [300usize, 100_000] {
        let src = format!(
            "!state x : bool;\n!invariant {}x{};",
            "(".repeat(n),
            ")".repeat(n)
        );
        let msg = parse_model("d.ctrln", &src)
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(msg.contains("nested too deeply"), "{msg}");
        let src = format!("!state x : bool;\n!invariant {}x;", "not ".repeat(n));
        assert!(parse_model("d.ctrln", &src).is_err());
        let src = format!(
            "!state x : int[0..1];\n!invariant x{} = 0;",
            " + x".repeat(n)
        );
        assert!(parse_model("d.ctrln", &src).is_err());
    }
    // 200 levels are fine.
    let src = format!(
        "!state x : bool;\n!invariant {}x{};",
        "(".repeat(200),
        ")".repeat(200)
    );
    assert!(parse_model("d.ctrln", &src).is_ok());
    // A long chain of definitions, each using the next one.
    let chain = |n: usize| {
        let mut src = String::from("!state x : int[0..1];\n!definition\n");
        for i in 0..n {
            src.push_str(&format!("d{i} = d{} + 0;\n", i + 1));
        }
        src.push_str(&format!("d{n} = x;\n!invariant d0 = 0;"));
        src
    };
    assert!(parse_model("d.ctrln", &chain(300)).is_ok());
    let mut src = String::from("!state x : int[0..1];\n!definition\n");
    for i in 0..2000 {
        src.push_str(&format!("d{i} = d{} + 0;\n", i + 1));
    }
    src.push_str("d2000 = x;\n!invariant d0 = 0;");
    let msg = parse_model("d.ctrln", &src)
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
    assert!(msg.contains("nested too deeply"), "{msg}");
}

// ----- seeded random round-trip ------------------------------------------------------------

/// A generated expression (ints over `a, b, c : int[-3..3]`, bools over `p, q`).
#[derive(Clone, Debug)]
enum G {
    Int(i64),
    Dec(i64, i64),
    IVar(usize),
    BVar(usize),
    B(bool),
    Neg(Box<G>),
    Not(Box<G>),
    Bin(&'static str, Box<G>, Box<G>),
    DivK(Box<G>, i64),
    Call(&'static str, Vec<G>),
    Ite(Box<G>, Box<G>, Box<G>),
    In(Box<G>, Vec<(i64, i64)>),
}

const IVARS: [&str; 3] = ["a", "b", "c"];
const BVARS: [&str; 2] = ["p", "q"];

fn gen_int(r: &mut ChaCha8Rng, d: u32) -> G {
    let k = if d == 0 {
        r.gen_range(0..3)
    } else {
        r.gen_range(0..10)
    };
    match k {
        0 => G::Int(r.gen_range(-4..5)),
        1 => G::IVar(r.gen_range(0..3)),
        2 => G::Dec(r.gen_range(-8..9), [2, 4, 10][r.gen_range(0..3)]),
        3 => G::Neg(Box::new(gen_int(r, d - 1))),
        4 | 5 => {
            let op = ["+", "-", "*"][r.gen_range(0..3)];
            // Keep products small: one side a literal.
            let rhs = if op == "*" {
                G::Int(r.gen_range(-3..4))
            } else {
                gen_int(r, d - 1)
            };
            G::Bin(op, Box::new(gen_int(r, d - 1)), Box::new(rhs))
        }
        6 => G::DivK(Box::new(gen_int(r, d - 1)), [2, 3, -4][r.gen_range(0..3)]),
        7 => {
            let f = ["min", "max", "abs"][r.gen_range(0..3)];
            let n = if f == "abs" { 1 } else { 2 };
            G::Call(f, (0..n).map(|_| gen_int(r, d - 1)).collect())
        }
        8 => G::Ite(
            Box::new(gen_bool(r, d - 1)),
            Box::new(gen_int(r, d - 1)),
            Box::new(gen_int(r, d - 1)),
        ),
        _ => G::Bin(
            "*",
            Box::new(gen_int(r, d - 1)),
            Box::new(G::IVar(r.gen_range(0..3))),
        ),
    }
}

fn gen_bool(r: &mut ChaCha8Rng, d: u32) -> G {
    let k = if d == 0 {
        r.gen_range(0..2)
    } else {
        r.gen_range(0..8)
    };
    match k {
        0 => G::BVar(r.gen_range(0..2)),
        1 => G::B(r.gen_bool(0.5)),
        2 => G::Not(Box::new(gen_bool(r, d - 1))),
        3 | 4 => {
            let op = ["and", "or", "xor", "->", "<->", "&&", "||", "=", "!="][r.gen_range(0..9)];
            G::Bin(
                op,
                Box::new(gen_bool(r, d - 1)),
                Box::new(gen_bool(r, d - 1)),
            )
        }
        5 | 6 => {
            let op = ["=", "!=", "<", "<=", ">", ">="][r.gen_range(0..6)];
            G::Bin(op, Box::new(gen_int(r, d - 1)), Box::new(gen_int(r, d - 1)))
        }
        _ => {
            let n = r.gen_range(1..4);
            let items = (0..n)
                .map(|_| {
                    let lo = r.gen_range(-5..5);
                    (
                        lo,
                        if r.gen_bool(0.5) {
                            lo
                        } else {
                            lo + r.gen_range(0..4)
                        },
                    )
                })
                .collect();
            G::In(Box::new(gen_int(r, d - 1)), items)
        }
    }
}

/// Binding strength of an operator (higher binds tighter), as in docs/language.md.
fn prec(g: &G) -> u32 {
    match g {
        G::Ite(..) => 0,
        G::Bin(op, ..) => match *op {
            "<->" => 1,
            "->" => 2,
            "or" | "||" => 3,
            "xor" => 4,
            "and" | "&&" => 5,
            "=" | "!=" | "<" | "<=" | ">" | ">=" => 7,
            "+" | "-" => 8,
            _ => 9,
        },
        G::In(..) => 7,
        G::Not(_) => 6,
        G::DivK(..) => 9,
        G::Neg(_) => 10,
        _ => 11,
    }
}

fn show(g: &G, r: &mut ChaCha8Rng) -> String {
    // Print `x` as an operand needing at least `need`; parenthesize when weaker (or randomly).
    fn sub(g: &G, need: u32, r: &mut ChaCha8Rng) -> String {
        let s = show(g, r);
        if prec(g) < need || r.gen_bool(0.1) {
            format!("({s})")
        } else {
            s
        }
    }
    match g {
        G::Int(i) => {
            if *i < 0 {
                format!("({i})")
            } else {
                i.to_string()
            }
        }
        G::Dec(n, d) => {
            let r = Rat::new(*n, *d).unwrap_or(Rat::ZERO);
            let digits = match d {
                2 => 1,
                4 => 2,
                _ => 1,
            };
            let scaled = (*n as f64) / (*d as f64);
            let s = format!("{:.*}", digits, scaled.abs());
            let _ = r;
            if *n < 0 {
                format!("(-{s})")
            } else {
                s
            }
        }
        G::IVar(i) => IVARS[*i].to_string(),
        G::BVar(i) => BVARS[*i].to_string(),
        G::B(b) => b.to_string(),
        G::Neg(a) => format!("-{}", sub(a, 10, r)),
        G::Not(a) => {
            if r.gen_bool(0.5) {
                format!("not {}", sub(a, 6, r))
            } else {
                format!("!{}", sub(a, 6, r))
            }
        }
        G::Bin(op, a, b) => {
            let p = prec(g);
            let (la, lb) = match p {
                2 => (p + 1, p),     // right assoc
                7 => (p + 1, p + 1), // non-assoc
                _ => (p, p + 1),     // left assoc
            };
            format!("{} {op} {}", sub(a, la, r), sub(b, lb, r))
        }
        G::DivK(a, k) => {
            let ks = if *k < 0 {
                format!("({k})")
            } else {
                k.to_string()
            };
            format!("{} / {ks}", sub(a, 9, r))
        }
        G::Call(f, args) => {
            let xs: Vec<String> = args.iter().map(|a| show(a, r)).collect();
            format!("{f}({})", xs.join(", "))
        }
        G::Ite(c, a, b) => format!("if {} then {} else {}", show(c, r), show(a, r), show(b, r)),
        G::In(a, items) => {
            let xs: Vec<String> = items
                .iter()
                .map(|(l, h)| {
                    if l == h {
                        l.to_string()
                    } else {
                        format!("{l}..{h}")
                    }
                })
                .collect();
            format!("{} in {{{}}}", sub(a, 8, r), xs.join(", "))
        }
    }
}

#[derive(Debug, PartialEq)]
enum V {
    N(Rat),
    B(bool),
}

fn ev(g: &G, iv: &[i64; 3], bv: &[bool; 2]) -> Option<V> {
    let n = |g: &G| match ev(g, iv, bv) {
        Some(V::N(r)) => Some(r),
        _ => None,
    };
    let b = |g: &G| match ev(g, iv, bv) {
        Some(V::B(x)) => Some(x),
        _ => None,
    };
    Some(match g {
        G::Int(i) => V::N(Rat::int(*i)),
        G::Dec(p, q) => V::N(Rat::new(*p, *q)?),
        G::IVar(i) => V::N(Rat::int(iv[*i])),
        G::BVar(i) => V::B(bv[*i]),
        G::B(x) => V::B(*x),
        G::Neg(a) => V::N(n(a)?.neg()?),
        G::Not(a) => V::B(!b(a)?),
        G::DivK(a, k) => V::N(n(a)?.div(Rat::int(*k))?),
        G::Bin(op, x, y) => match *op {
            "+" => V::N(n(x)?.add(n(y)?)?),
            "-" => V::N(n(x)?.sub(n(y)?)?),
            "*" => V::N(n(x)?.mul(n(y)?)?),
            "and" | "&&" => V::B(b(x)? & b(y)?),
            "or" | "||" => V::B(b(x)? | b(y)?),
            "xor" => V::B(b(x)? ^ b(y)?),
            "->" => V::B(!b(x)? | b(y)?),
            "<->" => V::B(b(x)? == b(y)?),
            "=" | "!=" => {
                let eq = match (ev(x, iv, bv)?, ev(y, iv, bv)?) {
                    (V::N(p), V::N(q)) => p == q,
                    (V::B(p), V::B(q)) => p == q,
                    _ => return None,
                };
                V::B(eq == (*op == "="))
            }
            _ => {
                let o = n(x)?.cmp_rat(n(y)?);
                use std::cmp::Ordering::*;
                V::B(match *op {
                    "<" => o == Less,
                    "<=" => o != Greater,
                    ">" => o == Greater,
                    _ => o != Less,
                })
            }
        },
        G::Call(f, args) => {
            let a = n(&args[0])?;
            match *f {
                "abs" => V::N(a.abs()?),
                _ => {
                    let c = n(&args[1])?;
                    let less = a.cmp_rat(c) == std::cmp::Ordering::Less;
                    V::N(if less == (*f == "min") { a } else { c })
                }
            }
        }
        G::Ite(c, x, y) => {
            if b(c)? {
                ev(x, iv, bv)?
            } else {
                ev(y, iv, bv)?
            }
        }
        G::In(a, items) => {
            let v = n(a)?;
            V::B(items.iter().any(|(l, h)| {
                Rat::int(*l).cmp_rat(v) != std::cmp::Ordering::Greater
                    && v.cmp_rat(Rat::int(*h)) != std::cmp::Ordering::Greater
            }))
        }
    })
}

#[test]
fn random_round_trip() {
    let mut r = ChaCha8Rng::seed_from_u64(0x5eed_c7e1);
    let mut checked = 0;
    for _ in 0..400 {
        let g = gen_bool(&mut r, 4);
        let text = show(&g, &mut r);
        let src = format!("!input a, b, c : int[-3..3]; p, q : bool;\n!invariant ({text});\n");
        let m = match parse_model("rt.ctrln", &src) {
            Ok(m) => m,
            Err(e) => panic!("{e}\n{text}\n{g:?}"),
        };
        let e = m.invariants[0].expr;
        for _ in 0..20 {
            let iv = [r.gen_range(-3..4), r.gen_range(-3..4), r.gen_range(-3..4)];
            let bv = [r.gen_bool(0.5), r.gen_bool(0.5)];
            let env = |v: VarId| match v.0 {
                i @ 0..=2 => iv[i as usize],
                i => bv[(i - 3) as usize] as i64,
            };
            let want = ev(&g, &iv, &bv);
            let got = m.eval(e, &env);
            match want {
                Some(V::B(w)) => {
                    assert_eq!(got, Ok(Value::Bool(w)), "{text} at {iv:?} {bv:?}");
                    checked += 1;
                }
                _ => panic!("generator produced a non-Boolean: {g:?}"),
            }
        }
    }
    assert!(checked >= 8000);
}

#[test]
fn wide_and_extreme_sets() {
    let m = parse(
        "!state x : int[-1000..1000];\n!invariant x in {-900..900, 1000}; x in {-4611686018427387904..4611686018427387904};",
    );
    for x in [-1000, -901, -900, 0, 900, 901, 999, 1000] {
        let v = eval_with(&m, m.invariants[0].expr, &[("x", x)]);
        assert_eq!(
            v,
            Value::Bool((-900..=900).contains(&x) || x == 1000),
            "{x}"
        );
        let v = eval_with(&m, m.invariants[1].expr, &[("x", x)]);
        assert_eq!(v, Value::Bool(true));
    }
}

#[test]
fn lib_doc_example_parses() {
    let m = parse(
        "!state x : int[0..3];\n!controllable up : bool;\n\
         !transition x := if up then min(x + 1, 3) else max(x - 1, 0);\n\
         !initial x = 0;\n!invariant x <= 2;\n",
    );
    assert_eq!(m.vars.len(), 2);
    assert_eq!(m.invariants[0].label, "x <= 2");
}
