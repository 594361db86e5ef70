//! Counter-strategy traces for unrealizable specifications.

use super::{CounterTrace, Ctx, TraceStep};
use crate::bdd::{Engine, Exhausted, Op, Var};
use crate::game::{BitRole, Game};

/// Decode the signals of one role from a full assignment.
pub(crate) fn show<E: Engine>(
    g: &Game<E>,
    assignment: &[bool],
    role: BitRole,
) -> Vec<(String, String)> {
    g.signals
        .iter()
        .filter(|s| s.role == role)
        .map(|s| (s.name.clone(), s.show(s.decode(assignment))))
        .collect()
}

/// Apply a cube to a full assignment.
fn set(assignment: &mut [bool], cube: &[(Var, bool)]) {
    for (v, b) in cube {
        assignment[v.index()] = *b;
    }
}

/// The literals of the given variables in an assignment.
fn lits(assignment: &[bool], vars: &[Var]) -> Vec<(Var, bool)> {
    vars.iter().map(|v| (*v, assignment[v.index()])).collect()
}

/// An environment strategy, played from a losing initial state against a best-effort
/// controller, until the invariant breaks or the system deadlocks. `iterates` are the safety
/// iterates `Z_0 ⊇ Z_1 ⊇ …` (states safe for at least k more ticks).
pub(crate) fn safety_trace<E: Engine>(
    cx: &Ctx<'_, E>,
    k0: &E::Bdd,
    iterates: &[E::Bdd],
) -> Result<CounterTrace, Exhausted> {
    let g = cx.g;
    let e = &g.engine;
    let w = iterates.last().expect("nonempty");
    let losing_init = e.apply(Op::AndNot, &g.init, w)?;
    let mut a = vec![false; e.num_vars() as usize];
    if let Some(c) = e.pick_cube(&losing_init) {
        set(&mut a, &c);
    }
    let states = g.state_vars();
    let mut steps = Vec::new();
    // At most one tick per iterate, plus the violating one.
    for _ in 0..=iterates.len() {
        let xs = lits(&a, &states);
        let level = iterates.iter().rposition(|z| e.eval(z, &a)).unwrap_or(0);
        let state = show(g, &a, BitRole::State);
        // No admissible input: a deadlock.
        if !e.eval(&cx.adm, &a) {
            steps.push(TraceStep {
                state,
                inputs: vec![],
                controls: vec![],
            });
            return Ok(CounterTrace {
                steps,
                violated: "deadlock: no input satisfies the assertions".into(),
            });
        }
        // The environment picks an input for which no allowed choice stays in Z_level.
        // Computed in this state only (the cofactor of the whole pre-image, much cheaper).
        let good = cx.exists_moves_at(k0, &iterates[level], &xs)?;
        let env = e.restrict(&g.assume, &xs);
        let bad_here = e.apply(Op::AndNot, &env, &good)?;
        let pick = e.pick_cube(&bad_here).or_else(|| e.pick_cube(&env));
        if let Some(c) = pick {
            set(&mut a, &c);
        }
        let inputs = show(g, &a, BitRole::Input);
        // The controller does its best: any choice that keeps the invariant this tick.
        let mut xu = xs.clone();
        xu.extend(lits(&a, &cx.inputs));
        let allowed = e.restrict(k0, &xu);
        let violated = match e.pick_cube(&allowed) {
            Some(c) => {
                set(&mut a, &c);
                None
            }
            None => {
                for c in &g.controls {
                    a[c.var.index()] = c.prefer;
                }
                g.safe
                    .iter()
                    .find(|s| !e.eval(&s.bdd, &a))
                    .map(|s| s.label.clone())
                    .or_else(|| Some("invariant".to_string()))
            }
        };
        steps.push(TraceStep {
            state,
            inputs,
            controls: show(g, &a, BitRole::Control),
        });
        if let Some(v) = violated {
            return Ok(CounterTrace { steps, violated: v });
        }
        let next = g.step_bits(&a);
        for (l, b) in g.latches.iter().zip(next) {
            a[l.cur.index()] = b;
        }
    }
    Ok(CounterTrace {
        steps,
        violated: "invariant".into(),
    })
}

/// A losing initial state for a liveness objective (safety itself is realizable).
pub(crate) fn liveness_note<E: Engine>(
    cx: &Ctx<'_, E>,
    region: &E::Bdd,
    goal: &str,
) -> Result<CounterTrace, Exhausted> {
    let g = cx.g;
    let e = &g.engine;
    let mut a = vec![false; e.num_vars() as usize];
    let outside = e.apply(Op::AndNot, &g.init, region)?;
    let pick = e.pick_cube(&outside).or_else(|| e.pick_cube(&g.init));
    if let Some(c) = pick {
        set(&mut a, &c);
    }
    Ok(CounterTrace {
        steps: vec![TraceStep {
            state: show(g, &a, BitRole::State),
            inputs: vec![],
            controls: vec![],
        }],
        violated: format!(
            "{goal}: the environment can keep the run away from the target forever from this initial state"
        ),
    })
}
