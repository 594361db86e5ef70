//! Decomposition into independent sub-games (docs/semantics.md, "Decomposition"):
//!
//! * differential: on seeded disjoint unions of two small random models, the decomposed solve
//!   gives exactly the monolithic verdict and winning region, and exactly the monolithic
//!   permissive controller unless an attractive target was split (then a sub-relation); its
//!   triangulated controller passes `verify`, and every controller function reads only its
//!   own component's bits;
//! * oracle: on the small unions, the explicit-state oracle agrees with the decomposed region
//!   and accepts the decomposed controller on its explicit closed loop;
//! * mutation: a cross-component invariant, initial condition, assumption or non-trap target
//!   merges the components (not decomposed), and a split target is only kept when exact.

mod gen;
mod oracle;

use oracle::{Layout, Oracle};
use std::collections::HashMap;
use synth::{
    components, encode, parse_model, synthesize, triangulate, verify, Biodivine, Budget, Clause,
    Engine, Expr, ExprId, Game, Model, Oxidd, Role, SynthOptions, TableId, Var, VarId,
};

/// Which liveness sections of the second model the union keeps.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Live {
    /// Both models' clauses (a section present in both becomes one joint target).
    Both,
    /// Only the first model's sections where both have one (targets stay local).
    Local,
}

/// The disjoint union of `a` and `b` (b's variables and tables renamed with a `_b` suffix).
fn union(a: &Model, b: &Model, live: Live) -> Model {
    let mut m = a.clone();
    m.name = format!("{}+{}", a.name, b.name);
    let voff = m.vars.len() as u32;
    let toff = m.tables.len() as u32;
    let eoff = m.exprs.len() as u32;
    for v in &b.vars {
        let mut v = v.clone();
        v.name = format!("{}_b", v.name);
        m.vars.push(v);
    }
    for t in &b.tables {
        let mut t = t.clone();
        t.name = format!("{}_b", t.name);
        m.tables.push(t);
    }
    let e = |x: &ExprId| ExprId(x.0 + eoff);
    for n in &b.exprs {
        let expr = match &n.expr {
            Expr::Bool(x) => Expr::Bool(*x),
            Expr::Int(x) => Expr::Int(*x),
            Expr::Var(v) => Expr::Var(VarId(v.0 + voff)),
            Expr::Not(x) => Expr::Not(e(x)),
            Expr::And(xs) => Expr::And(xs.iter().map(e).collect()),
            Expr::Or(xs) => Expr::Or(xs.iter().map(e).collect()),
            Expr::Xor(x, y) => Expr::Xor(e(x), e(y)),
            Expr::Implies(x, y) => Expr::Implies(e(x), e(y)),
            Expr::Iff(x, y) => Expr::Iff(e(x), e(y)),
            Expr::Cmp(op, x, y) => Expr::Cmp(*op, e(x), e(y)),
            Expr::Add(x, y) => Expr::Add(e(x), e(y)),
            Expr::Sub(x, y) => Expr::Sub(e(x), e(y)),
            Expr::Neg(x) => Expr::Neg(e(x)),
            Expr::Mul(x, y) => Expr::Mul(e(x), e(y)),
            Expr::Div(x, d, r) => Expr::Div(e(x), *d, *r),
            Expr::Min(x, y) => Expr::Min(e(x), e(y)),
            Expr::Max(x, y) => Expr::Max(e(x), e(y)),
            Expr::Abs(x) => Expr::Abs(e(x)),
            Expr::Ite(c, x, y) => Expr::Ite(e(c), e(x), e(y)),
            Expr::In(x, set) => Expr::In(e(x), set.clone()),
            Expr::Table(t, x) => Expr::Table(TableId(t.0 + toff), e(x)),
        };
        m.exprs.push(synth::Node {
            expr,
            ty: n.ty,
            span: n.span,
        });
    }
    let cl = |c: &Clause| Clause {
        expr: e(&c.expr),
        label: format!("[b] {}", c.label),
        span: c.span,
    };
    m.transitions
        .extend(b.transitions.iter().map(|(x, t)| (VarId(x.0 + voff), e(t))));
    m.initial.extend(b.initial.iter().map(cl));
    m.assertions.extend(b.assertions.iter().map(cl));
    m.invariants.extend(b.invariants.iter().map(cl));
    for (dst, src) in [
        (&mut m.reachable, &b.reachable),
        (&mut m.attractive, &b.attractive),
        (&mut m.recurrent, &b.recurrent),
    ] {
        if live == Live::Both || dst.is_empty() {
            dst.extend(src.iter().map(cl));
        }
    }
    m
}

/// For each variable of the game, the index of the component it belongs to.
fn component_of<E: Engine>(game: &Game<E>) -> HashMap<Var, usize> {
    let comps = components(game).expect("components");
    let mut out = HashMap::new();
    for (i, c) in comps.iter().enumerate() {
        for name in &c.signals {
            for s in game.signals.iter().filter(|s| &s.name == name) {
                for b in &s.bits {
                    out.insert(*b, i);
                }
            }
        }
    }
    out
}

/// What one union model showed.
#[derive(Default, Debug)]
struct Seen {
    decomposed: bool,
    split: bool,
    realizable: bool,
}

/// Decomposed against monolithic on one model (same engine, so diagrams compare directly).
fn differential<E: Engine>(m: &Model) -> Result<Seen, String> {
    let game: Game<E> = encode::<E>(m, Budget::unlimited()).map_err(|e| e.to_string())?;
    let e = &game.engine;
    let mono_opts = SynthOptions {
        decompose: false,
        ..SynthOptions::default()
    };
    let mono = synthesize(&game, &mono_opts).map_err(|e| e.to_string())?;
    let dec = synthesize(&game, &SynthOptions::default()).map_err(|e| e.to_string())?;
    let comps = &dec.stats.components;
    let seen = Seen {
        decomposed: components(&game).map_err(|e| e.to_string())?.len() >= 2,
        split: comps.iter().any(|c| !c.split.is_empty()),
        realizable: mono.realizable,
    };
    // Realizable games are solved per component; unrealizable ones are re-solved as one.
    if comps.is_empty() == (seen.decomposed && dec.realizable) {
        return Err(format!(
            "{} components solved, components() finds {}",
            comps.len(),
            components(&game).map_err(|e| e.to_string())?.len()
        ));
    }
    if dec.realizable != mono.realizable || dec.verdict != mono.verdict {
        return Err(format!(
            "verdict: decomposed {}, monolithic {}",
            dec.realizable, mono.realizable
        ));
    }
    if dec.winning != mono.winning {
        return Err("winning regions differ".into());
    }
    let dec_k = dec.permissive(e).map_err(|x| x.to_string())?;
    let mono_k = mono.permissive(e).map_err(|x| x.to_string())?;
    if seen.split {
        if !e.implies(dec_k, mono_k).map_err(|x| x.to_string())? {
            return Err("split: decomposed K is not a sub-relation of the monolithic K".into());
        }
    } else if dec_k != mono_k {
        return Err("permissive controllers differ".into());
    }
    if !dec.realizable {
        if dec.counter.is_none() {
            return Err("unrealizable without an explanation".into());
        }
        return Ok(seen);
    }
    let ctl = triangulate(&game, &dec).map_err(|e| e.to_string())?;
    let order: Vec<Var> = game.controls.iter().map(|c| c.var).collect();
    let fvars: Vec<Var> = ctl.funcs.iter().map(|f| f.0).collect();
    if fvars != order {
        return Err(format!("functions for {fvars:?}, not {order:?}"));
    }
    if seen.decomposed {
        let comp = component_of(&game);
        for (v, f) in &ctl.funcs {
            let own = comp.get(v);
            if let Some(w) = e.support(f).into_iter().find(|w| comp.get(w) != own) {
                return Err(format!(
                    "the function of {} reads {} of another component",
                    game.bit_name(*v),
                    game.bit_name(w)
                ));
            }
        }
    }
    let rep = verify(&game, &ctl).map_err(|e| e.to_string())?;
    if !rep.ok() {
        return Err(format!(
            "verify rejects the decomposed controller: {:?}",
            rep.checks
        ));
    }
    Ok(seen)
}

fn run_differential<E: Engine>(seeds: std::ops::Range<u64>) {
    let (mut decomposed, mut split, mut real, mut n) = (0, 0, 0, 0);
    let mut failures = vec![];
    for seed in seeds {
        let live = if seed % 3 == 0 {
            Live::Both
        } else {
            Live::Local
        };
        let m = union(&gen::model(2 * seed), &gen::model(2 * seed + 1), live);
        match differential::<E>(&m) {
            Ok(s) => {
                n += 1;
                decomposed += usize::from(s.decomposed);
                split += usize::from(s.split);
                real += usize::from(s.realizable);
            }
            Err(e) => failures.push(format!("seed {seed}: {e}\n{}", gen::dump(&m))),
        }
    }
    assert!(
        failures.is_empty(),
        "{} failures, first:\n{}",
        failures.len(),
        failures[0]
    );
    // The unions really exercise the decomposed path, with both verdicts.
    assert!(decomposed * 2 >= n, "only {decomposed} of {n} decomposed");
    assert!(real >= 1 && real < n, "{real} of {n} realizable");
    eprintln!(
        "{n} unions: {decomposed} decomposed, {split} with a split target, {real} realizable"
    );
}

#[test]
fn decomposed_solve_matches_the_monolithic_one_on_random_unions_biodivine() {
    run_differential::<Biodivine>(0..300);
}

#[test]
fn decomposed_solve_matches_the_monolithic_one_on_random_unions_oxidd() {
    run_differential::<Oxidd>(0..60);
}

/// The explicit oracle on small unions: the region agrees, and the decomposed controller is
/// correct on the explicit closed loop.
#[test]
fn oracle_accepts_the_decomposed_controllers_of_small_unions() {
    let (mut checked, mut decomposed) = (0, 0);
    for seed in 0..400u64 {
        let live = if seed % 3 == 0 {
            Live::Both
        } else {
            Live::Local
        };
        let m = union(&gen::model(2 * seed), &gen::model(2 * seed + 1), live);
        let size = |r: Role| -> usize {
            m.vars
                .iter()
                .filter(|v| v.role == r)
                .map(|v| oracle::values(v.domain).len())
                .product()
        };
        let (ns, nu, nc) = (
            size(Role::State),
            size(Role::Input),
            size(Role::Controllable),
        );
        if ns > 1000
            || nu > oracle::MAX_INPUTS
            || nc > oracle::MAX_CONTROLS
            || ns * nu * nc > 40_000
        {
            continue;
        }
        let o = Oracle::new(&m);
        let want = o.solve();
        let game: Game<Biodivine> = encode(&m, Budget::unlimited()).expect("encode");
        let sol = synthesize(&game, &SynthOptions::default()).expect("synthesize");
        let lay = Layout::new(&m, &game).expect("layout");
        assert_eq!(sol.realizable, want.realizable, "seed {seed}: verdict");
        for s in 0..o.ns() {
            let a = lay.assignment(&game, &o, s, None, None);
            assert_eq!(
                game.engine.eval(&sol.winning, &a),
                want.region[s],
                "seed {seed}: region at {}\n{}",
                o.show_state(s),
                gen::dump(&m)
            );
        }
        if !sol.realizable {
            continue;
        }
        let ctl = triangulate(&game, &sol).expect("triangulate");
        let ch: Vec<Option<usize>> = (0..o.ns() * o.nu())
            .map(|i| {
                let mut a = lay.assignment(&game, &o, i / o.nu(), Some(i % o.nu()), None);
                ctl.apply(&game.engine, &mut a);
                lay.read_controls(&game, &o, &a)
            })
            .collect();
        let fails = o.closed_loop(&|s, u| ch[s * o.nu() + u]);
        assert!(
            fails.is_empty(),
            "seed {seed}: the oracle rejects the decomposed controller: {fails:?}\n{}",
            gen::dump(&m)
        );
        checked += 1;
        decomposed += usize::from(!sol.stats.components.is_empty());
    }
    assert!(checked >= 25, "only {checked} realizable small unions");
    assert!(
        decomposed * 2 >= checked,
        "only {decomposed} of {checked} decomposed"
    );
}

/// Two independent axes, each a counter `x` that a control moves, with an absorbing flag.
const TWO_AXES: &str = "
!state x : int[0..3]; y : int[0..3]; dx : bool; dy : bool;
!input w : bool; v : bool;
!controllable a : bool = false; b : bool = false;
!transition
  x := if a and not w then min(x + 1, 3) else x;
  y := if b and not v then min(y + 1, 3) else y;
  dx := dx or x = 3;
  dy := dy or y = 3;
!initial x = 0; y = 0; not dx; not dy;
!assertion not (w and v);
!invariant x <= 3;
!attractive dx; dy;
";

fn two_axes(extra: &str) -> Game<Biodivine> {
    let m = parse_model("two.ctrln", &format!("{TWO_AXES}{extra}")).expect("model");
    encode(&m, Budget::unlimited()).expect("encode")
}

fn count(game: &Game<Biodivine>) -> usize {
    components(game).expect("components").len()
}

#[test]
fn independent_axes_decompose_and_a_trap_target_is_split() {
    // The assumption `not (w and v)` couples the inputs: not decomposed.
    let g = two_axes("");
    assert_eq!(count(&g), 1);
    let src = TWO_AXES.replace("!assertion not (w and v);", "!assertion not w; not v;");
    let m = parse_model("two.ctrln", &src).expect("model");
    let g: Game<Biodivine> = encode(&m, Budget::unlimited()).expect("encode");
    let comps = components(&g).expect("components");
    assert_eq!(comps.len(), 2, "{comps:?}");
    assert_eq!(comps[0].signals, ["x", "dx", "w", "a"]);
    assert_eq!(comps[1].signals, ["y", "dy", "v", "b"]);
    assert!(comps.iter().all(|c| c.split == ["dx and dy"]));
    let sol = synthesize(&g, &SynthOptions::default()).expect("synthesize");
    assert!(sol.realizable);
    let ctl = triangulate(&g, &sol).expect("triangulate");
    assert!(verify(&g, &ctl).expect("verify").ok());
}

/// Mutations of a decomposable model: each cross-component link must merge the components.
#[test]
fn cross_component_constraints_are_not_decomposed() {
    let base = TWO_AXES.replace("!assertion not (w and v);", "!assertion not w; not v;");
    let game = |src: &str| -> Game<Biodivine> {
        let m = parse_model("mut.ctrln", src).expect("model");
        encode(&m, Budget::unlimited()).expect("encode")
    };
    assert_eq!(count(&game(&base)), 2);
    let mutants = [
        // an invariant over both axes
        base.replace("!invariant x <= 3;", "!invariant x <= 3; x + y <= 5;"),
        // a transition reading the other axis
        base.replace("dy := dy or y = 3;", "dy := dy or (y = 3 and x > 0);"),
        // an initial condition that does not factor
        base.replace("!initial x = 0; y = 0;", "!initial x = y;"),
        // a joint attractive target whose parts are not traps (`x = 1` is left when x
        // counts up): not split
        base.replace("!attractive dx; dy;", "!attractive x = 1; y = 1;"),
        // a joint target with a reachable objective present
        base.replace(
            "!attractive dx; dy;",
            "!attractive dx; dy;\n!reachable x = 3;",
        ),
        // a joint recurrent target
        base.replace("!attractive dx; dy;", "!recurrent dx; dy;"),
    ];
    for (i, src) in mutants.iter().enumerate() {
        let g = game(src);
        let n = count(&g);
        assert_eq!(n, 1, "mutant {i} decomposed into {n}:\n{src}");
        let sol = synthesize(&g, &SynthOptions::default()).expect("synthesize");
        assert!(sol.stats.components.is_empty(), "mutant {i}");
    }
    // A target that factors and is a trap on one side only is not split either.
    let half = base.replace("dy := dy or y = 3;", "dy := y = 3;");
    assert_eq!(count(&game(&half)), 1);
    // But a joint *local* target is fine: both sections on one axis.
    let local = base.replace("!attractive dx; dy;", "!attractive dx;");
    assert_eq!(count(&game(&local)), 2);
}
