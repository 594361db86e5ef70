//! Smoke tests on hand-built games (the differential tests against the explicit oracle live
//! in `synth/tests/differential.rs`).

use super::*;
use crate::bdd::{Biodivine, Budget};
use crate::game::{Bit, BitRole, Control, Guard, Latch, Objective, Signal};
use crate::model::View;

/// One latch `x` (vars 0/1), input `u` (2), control `c` (3); `x' = step(x, u, c)`.
fn game(
    step: impl Fn(&Biodivine) -> <Biodivine as Engine>::Bdd,
    goal: Option<Goal>,
) -> Game<Biodivine> {
    let e = Biodivine::new(4, Budget::unlimited());
    let bit = |name: &str, role| Bit {
        name: name.into(),
        role,
    };
    let sig = |name: &str, role, v| Signal {
        name: name.into(),
        role,
        bits: vec![Var(v)],
        offset: 0,
        max: 1,
        view: View::Bool,
    };
    let func = step(&e);
    let x = e.var(Var(0));
    let objectives = goal
        .map(|goal| {
            vec![Objective {
                goal,
                target: Guard {
                    label: "x".into(),
                    span: None,
                    bdd: x.clone(),
                },
            }]
        })
        .unwrap_or_default();
    let safe = if goal.is_some() { e.tt() } else { e.not(&x) };
    Game {
        name: "t".into(),
        bits: vec![
            bit("x", BitRole::State),
            bit("x'", BitRole::Next),
            bit("u", BitRole::Input),
            bit("c", BitRole::Control),
        ],
        latches: vec![Latch {
            cur: Var(0),
            next: Var(1),
            func,
        }],
        inputs: vec![Var(2)],
        controls: vec![Control {
            var: Var(3),
            prefer: true,
        }],
        signals: vec![
            sig("x", BitRole::State, 0),
            sig("u", BitRole::Input, 2),
            sig("c", BitRole::Control, 3),
        ],
        init: e.not(&x),
        assume: e.tt(),
        safe: vec![Guard {
            label: "not x".into(),
            span: None,
            bdd: safe,
        }],
        objectives,
        engine: e,
    }
}

#[test]
fn controller_keeps_x_low() {
    // x' = c and u: the controller plays c = 0 (against its preference).
    let g = game(|e| e.and(&e.var(Var(3)), &e.var(Var(2))).unwrap(), None);
    let sol = synthesize(&g, &SynthOptions::default()).unwrap();
    assert!(sol.realizable);
    let ctl = triangulate(&g, &sol).unwrap();
    let mut a = vec![false, false, true, false];
    ctl.apply(&g.engine, &mut a);
    assert!(!a[3], "c must be 0 when u = 1");
    a[2] = false;
    ctl.apply(&g.engine, &mut a);
    assert!(a[3], "preferred value when both are allowed");
    assert!(verify(&g, &ctl).unwrap().ok());
    // A mutated controller (always its preference) breaks the invariant.
    let bad = Controller {
        funcs: vec![(Var(3), g.engine.tt())],
    };
    let rep = verify(&g, &bad).unwrap();
    assert!(!rep.ok());
}

/// `Extraction::Auto` keeps the preferred-value controller up to its threshold and takes
/// the care-set minimized one above it (here the two differ: the preferred value reads `u`).
#[test]
fn auto_extraction_switches_at_its_threshold() {
    let g = game(|e| e.and(&e.var(Var(3)), &e.var(Var(2))).unwrap(), None);
    let sol = synthesize(&g, &SynthOptions::default()).unwrap();
    let preferred = triangulate_with(&g, &sol, Extraction::Preferred).unwrap();
    let minimal = triangulate_with(&g, &sol, Extraction::Minimal).unwrap();
    assert_ne!(preferred.funcs, minimal.funcs);
    let n = preferred.shared_node_count(&g.engine);
    assert!(n > 0);
    use super::triangulate::triangulate_auto;
    assert_eq!(
        triangulate_auto(&g, &sol, n).unwrap().funcs,
        preferred.funcs
    );
    assert_eq!(
        triangulate_auto(&g, &sol, n - 1).unwrap().funcs,
        minimal.funcs
    );
    assert_eq!(
        triangulate_with(&g, &sol, Extraction::Auto).unwrap().funcs,
        preferred.funcs
    );
}

#[test]
fn environment_wins_with_trace() {
    // x' = u: the environment raises x.
    let g = game(|e| e.var(Var(2)), None);
    let sol = synthesize(&g, &SynthOptions::default()).unwrap();
    assert!(!sol.realizable);
    let t = sol.counter.unwrap();
    assert_eq!(t.steps.len(), 2);
    assert_eq!(
        t.steps[0].inputs,
        vec![("u".to_string(), "true".to_string())]
    );
    assert_eq!(t.violated, "not x");
}

#[test]
fn liveness_objectives() {
    // x' = c: the controller can reach x, visit it forever, and keep it reachable.
    for goal in [Goal::Attractive, Goal::Recurrent, Goal::Reachable] {
        let g = game(|e| e.var(Var(3)), Some(goal));
        let sol = synthesize(&g, &SynthOptions::default()).unwrap();
        assert!(sol.realizable, "{goal:?}");
        let ctl = triangulate(&g, &sol).unwrap();
        assert!(verify(&g, &ctl).unwrap().ok(), "{goal:?}");
        // x' = u and c: the environment can keep x low forever.
        let g = game(
            |e| e.and(&e.var(Var(3)), &e.var(Var(2))).unwrap(),
            Some(goal),
        );
        let sol = synthesize(&g, &SynthOptions::default()).unwrap();
        // Reachable is cooperative: the environment *may* help, so it holds.
        assert_eq!(sol.realizable, goal == Goal::Reachable, "{goal:?}");
        let never = Controller {
            funcs: vec![(Var(3), g.engine.ff())],
        };
        assert!(
            !verify(&g, &never).unwrap().ok(),
            "{goal:?}: mutant must fail"
        );
    }
}

/// Two latches reset to 0: `l0' = l0` (so `l0 = 1` is never reached) and `l1' = next`;
/// the error is `err`. AIGER variables: 1 = u, 2 = controllable_c, 3 = l0, 4 = l1,
/// 5 = l1 ∧ u.
fn two_latches<E: Engine>(next: u32, err: u32) -> Game<E> {
    let src =
        format!("aag 5 2 2 1 1\n2\n4\n6 6\n8 {next}\n{err}\n10 8 2\ni0 u\ni1 controllable_c\n");
    let aig = crate::aiger::parse_aiger("two.aag", src.as_bytes()).unwrap();
    crate::aiger::aiger_game_with(&aig, crate::aiger::AigOrder::File, Budget::unlimited()).unwrap()
}

/// Inside the reachable states the verdict is the same and the region is the reachable
/// part of the winning region, whether the care set is computed first or inside the
/// fixpoint loop (`After(0)`); a counter-trace still comes. Mutant: a care set that kept
/// the unreachable states fails the region counts.
#[test]
fn reachable_care_keeps_verdicts_and_restricts_regions() {
    fn on<E: Engine>() {
        let cares = [ReachCare::On, ReachCare::After(std::time::Duration::ZERO)];
        // l1' = c, error = l1 ∧ u: the controller keeps l1 low. Winning: l1 = 0 (two
        // states, one of them with the unreachable l0 = 1).
        let g = two_latches::<E>(4, 10);
        for pre in [Preimage::Substituted, Preimage::Partitioned] {
            let plain = SynthOptions {
                preimage: pre,
                ..SynthOptions::default()
            };
            let sol = synthesize(&g, &plain).unwrap();
            assert!(sol.realizable);
            assert_eq!(sol.stats.winning_states, 2.0);
            for care in cares {
                let opts = SynthOptions {
                    reach_care: care,
                    ..plain.clone()
                };
                let sol = synthesize(&g, &opts).unwrap();
                assert!(sol.realizable, "{care:?}");
                assert_eq!(sol.stats.winning_states, 1.0, "{care:?}");
                let ctl = triangulate(&g, &sol).unwrap();
                assert!(verify(&g, &ctl).unwrap().ok(), "{care:?}");
                let phases = &sol.stats.iterations;
                assert!(
                    phases.iter().any(|p| p.0.ends_with("reachable")),
                    "{phases:?}"
                );
            }
        }
        // l1' = u, error = l1: the environment raises l1.
        let g = two_latches::<E>(2, 8);
        for care in cares {
            for early_stop in [false, true] {
                let opts = SynthOptions {
                    reach_care: care,
                    early_stop,
                    ..SynthOptions::default()
                };
                let sol = synthesize(&g, &opts).unwrap();
                assert!(!sol.realizable, "{care:?}");
                let t = sol.counter.expect("a counter-trace");
                assert!(t.steps.len() >= 2, "{t:?}");
            }
        }
    }
    on::<Biodivine>();
    on::<crate::bdd::Sifting>();
    on::<crate::bdd::Sifting<8>>();
}
