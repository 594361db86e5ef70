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
