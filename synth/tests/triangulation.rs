//! Triangulation and verification against the explicit-state oracle on at least 300 random
//! realizable models:
//!
//! * the deterministic controller only makes choices the oracle's permissive relation allows,
//!   follows the preferred-value rule of `docs/semantics.md` bit by bit, and is total
//!   (preferred values outside the winning region and for inadmissible inputs);
//! * the oracle's explicit closed-loop check accepts it, and so does `verify`;
//! * mutants (one controller function negated) that the oracle rejects are rejected by
//!   `verify` too, and vice versa.
//!
//! Every check runs once per BDD engine.

mod gen;
mod oracle;

use oracle::{Layout, Oracle, OracleSolution};
use synth::{
    confine_to_reachable, encode, synthesize, triangulate, triangulate_with, verify, Biodivine,
    BitRole, Budget, Controller, Engine, Extraction, Game, Model, Oxidd, Role, Sifting, Solution,
    SynthOptions, Var,
};

/// Static facts about the control bits: triangulation order and preferred values.
fn check_control_order<E: Engine>(m: &Model, game: &Game<E>, lay: &Layout) -> Result<(), String> {
    let mut expected: Vec<(Var, Option<bool>)> = vec![];
    for (i, v) in m.vars.iter().enumerate() {
        if v.role != Role::Controllable {
            continue;
        }
        let sig = &game.signals[lay.sig[i]];
        if sig.role != BitRole::Control {
            return Err(format!("signal {} is not a control", sig.name));
        }
        let code = v.preferred.map(|p| p - sig.offset);
        for (k, b) in sig.bits.iter().enumerate().rev() {
            expected.push((*b, code.map(|c| (c >> k) & 1 == 1)));
        }
    }
    let got: Vec<Var> = game.controls.iter().map(|c| c.var).collect();
    let want: Vec<Var> = expected.iter().map(|e| e.0).collect();
    if got != want {
        return Err(format!(
            "control bits are {got:?}, expected declaration order, MSB first: {want:?}"
        ));
    }
    for (c, (v, p)) in game.controls.iter().zip(&expected) {
        if let Some(p) = p {
            if c.prefer != *p {
                return Err(format!(
                    "control bit {} prefers {}, the model's preferred value needs {p}",
                    game.bit_name(*v),
                    c.prefer
                ));
            }
        }
    }
    Ok(())
}

#[derive(Default)]
struct Tally {
    models: usize,
    mutants: usize,
    oracle_rejects: usize,
    verify_rejects: usize,
}

fn check_model<E: Engine>(
    m: &Model,
    want: &OracleSolution,
    o: &Oracle,
    t: &mut Tally,
) -> Result<(), String> {
    let game: Game<E> =
        encode::<E>(m, Budget::unlimited()).map_err(|e| format!("encode failed: {e}"))?;
    // The monolithic rule (preferred values outside the whole game's winning region); a
    // decomposed controller follows it per component (tests/decompose.rs).
    let opts = SynthOptions {
        decompose: false,
        ..SynthOptions::default()
    };
    let sol = synthesize(&game, &opts).map_err(|e| format!("synthesize failed: {e}"))?;
    if !sol.realizable {
        return Err("synthesis says unrealizable, the oracle says realizable".into());
    }
    let lay = Layout::new(m, &game)?;
    check_control_order(m, &game, &lay)?;
    let ctl = triangulate(&game, &sol).map_err(|e| format!("triangulate failed: {e}"))?;
    let order: Vec<Var> = game.controls.iter().map(|c| c.var).collect();
    let fvars: Vec<Var> = ctl.funcs.iter().map(|f| f.0).collect();
    if fvars != order {
        return Err(format!(
            "controller functions are for {fvars:?}, not the control bits {order:?}"
        ));
    }
    let prefer: Vec<bool> = game.controls.iter().map(|c| c.prefer).collect();
    let bits_of: Vec<Vec<bool>> = (0..o.nc())
        .map(|c| oracle::control_bits(&game, &lay, o, c))
        .collect();

    let ch = oracle::choices(&game, &lay, o, &ctl);
    for s in 0..o.ns() {
        for u in 0..o.nu() {
            let (c, bits) = &ch[s * o.nu() + u];
            let at = || format!("{} / {}", o.show_state(s), o.show_input(u));
            if want.region[s] && o.assume[s * o.nu() + u] {
                let Some(c) = c else {
                    return Err(format!("controller picks an invalid control in {}", at()));
                };
                if !want.k[o.idx(s, u, *c)] {
                    return Err(format!(
                        "controller picks {} in {}, which K forbids",
                        o.show_control(*c),
                        at()
                    ));
                }
                let allowed: Vec<Vec<bool>> = (0..o.nc())
                    .filter(|c| want.k[o.idx(s, u, *c)])
                    .map(|c| bits_of[c].clone())
                    .collect();
                let g = oracle::greedy(&allowed, &prefer);
                if *bits != g {
                    return Err(format!(
                        "controller bits {bits:?} in {} differ from the preferred-value rule {g:?}",
                        at()
                    ));
                }
            } else if *bits != prefer {
                return Err(format!(
                    "outside the region or for an inadmissible input ({}), bits are {bits:?}, \
                     not the preferred {prefer:?}",
                    at()
                ));
            }
        }
    }

    let f = o.closed_loop(&|s, u| ch[s * o.nu() + u].0);
    if !f.is_empty() {
        return Err(format!("oracle rejects the closed loop: {f:?}"));
    }
    let rep = verify(&game, &ctl).map_err(|e| format!("verify failed: {e}"))?;
    if !rep.ok() {
        return Err(format!(
            "verify rejects a correct controller: {:?}",
            rep.checks
        ));
    }

    // Mutants: negate one function at a time.
    for i in 0..ctl.funcs.len() {
        // (`Controller` is not `Clone` for engines that are not, so rebuild it.)
        let mu = Controller::<E> {
            funcs: ctl
                .funcs
                .iter()
                .enumerate()
                .map(|(j, (v, f))| {
                    (
                        *v,
                        if j == i {
                            game.engine.not(f)
                        } else {
                            f.clone()
                        },
                    )
                })
                .collect(),
        };
        let ch = oracle::choices(&game, &lay, o, &mu);
        let oracle_ok = o.closed_loop(&|s, u| ch[s * o.nu() + u].0).is_empty();
        let rep = verify(&game, &mu).map_err(|e| format!("verify failed: {e}"))?;
        t.mutants += 1;
        t.oracle_rejects += usize::from(!oracle_ok);
        t.verify_rejects += usize::from(!rep.ok());
        if !oracle_ok && rep.ok() {
            return Err(format!(
                "mutant {i} (function of {} negated) is wrong, but verify accepts it",
                game.bit_name(mu.funcs[i].0)
            ));
        }
        if oracle_ok && !rep.ok() {
            return Err(format!(
                "mutant {i} (function of {} negated) is correct, but verify rejects it: {:?}",
                game.bit_name(mu.funcs[i].0),
                rep.checks
            ));
        }
    }
    t.models += 1;
    Ok(())
}

#[test]
fn triangulated_controllers_follow_the_oracle_on_300_realizable_models_biodivine() {
    run::<Biodivine>();
}

#[test]
fn triangulated_controllers_follow_the_oracle_on_300_realizable_models_oxidd() {
    run::<Oxidd>();
}

/// Under constant reordering (a sift as soon as the store holds 16 nodes).
#[test]
fn triangulated_controllers_follow_the_oracle_on_300_realizable_models_sifting() {
    run::<Sifting<16>>();
}

fn run<E: Engine>() {
    let mut t = Tally::default();
    let mut failures: Vec<(u64, String)> = vec![];
    let mut seed = 0u64;
    while t.models + failures.len() < 300 && seed < 5000 {
        let m = gen::model(seed);
        let o = Oracle::new(&m);
        let want = o.solve();
        if want.realizable {
            if let Err(e) = check_model::<E>(&m, &want, &o, &mut t) {
                failures.push((seed, e));
            }
        }
        seed += 1;
    }
    println!(
        "triangulation: {} realizable models checked (seeds 0..{seed}), {} failures; \
         {} mutants, {} rejected by the oracle, {} rejected by verify",
        t.models,
        failures.len(),
        t.mutants,
        t.oracle_rejects,
        t.verify_rejects
    );
    for (seed, e) in failures.iter().take(3) {
        eprintln!(
            "---- seed {seed} ----\n{e}\n{}",
            gen::dump(&gen::model(*seed))
        );
    }
    assert!(
        failures.is_empty(),
        "{} models fail; seeds: {:?}",
        failures.len(),
        failures.iter().map(|f| f.0).collect::<Vec<_>>()
    );
    assert!(t.models >= 300, "only {} realizable models", t.models);
    assert!(
        t.oracle_rejects >= 50,
        "too few failing mutants ({}) to exercise verify",
        t.oracle_rejects
    );
}

/// Run `f(seed, oracle, its solution, game, synthesized solution, layout)` on the first `n`
/// realizable random models (seeds from 0, at most 5,000 tried), synthesized on engine `E`
/// with the default options; returns how many models ran.
fn each_realizable<E: Engine>(
    n: usize,
    f: impl FnMut(u64, &Oracle, &OracleSolution, &Game<E>, &Solution<E>, &Layout),
) -> usize {
    each_realizable_of(gen::model, &SynthOptions::default(), n, f)
}

/// [`each_realizable`] over the models `model` generates.
fn each_realizable_of<E: Engine>(
    model: fn(u64) -> synth::Model,
    opts: &SynthOptions,
    n: usize,
    mut f: impl FnMut(u64, &Oracle, &OracleSolution, &Game<E>, &Solution<E>, &Layout),
) -> usize {
    let (mut models, mut seed) = (0usize, 0u64);
    while models < n && seed < 5000 {
        let m = model(seed);
        let o = Oracle::new(&m);
        let want = o.solve();
        if want.realizable {
            let game: Game<E> = encode::<E>(&m, Budget::unlimited()).unwrap();
            let sol = synthesize(&game, opts).unwrap();
            let lay = Layout::new(&m, &game).unwrap();
            f(seed, &o, &want, &game, &sol, &lay);
            models += 1;
        }
        seed += 1;
    }
    models
}

/// Inside the oracle's winning region and for admissible inputs, the choices `ch` of model
/// `seed` are moves the oracle's `K` allows.
fn assert_inside_k(
    o: &Oracle,
    want: &OracleSolution,
    ch: &[(Option<usize>, Vec<bool>)],
    seed: u64,
) {
    for s in 0..o.ns() {
        for u in 0..o.nu() {
            if want.region[s] && o.assume[s * o.nu() + u] {
                let c = ch[s * o.nu() + u].0;
                assert!(
                    c.is_some_and(|c| want.k[o.idx(s, u, c)]),
                    "seed {}: minimal controller leaves K in {} / {}",
                    seed,
                    o.show_state(s),
                    o.show_input(u)
                );
            }
        }
    }
}

/// The oracle's explicit closed-loop check (on the choices `ch`) and `verify` (on `ctl`)
/// both accept the controller of model `seed`.
fn assert_accepted<E: Engine>(
    o: &Oracle,
    game: &Game<E>,
    ch: &[(Option<usize>, Vec<bool>)],
    ctl: &Controller<E>,
    seed: u64,
) {
    let f = o.closed_loop(&|s, u| ch[s * o.nu() + u].0);
    assert!(f.is_empty(), "seed {seed}: oracle rejects: {f:?}");
    assert!(
        verify(game, ctl).unwrap().ok(),
        "seed {seed}: verify rejects"
    );
}

/// Care-set minimized controllers ([`Extraction::Minimal`]) on the same models: inside the
/// winning region and for admissible inputs they only pick controls that the oracle's `K`
/// allows, the oracle's closed-loop check and `verify` accept them, and over all models they
/// are smaller than the preferred-value controllers.
#[test]
fn minimal_controllers_stay_inside_k_on_300_realizable_models() {
    let (mut preferred_nodes, mut minimal_nodes) = (0usize, 0usize);
    let models = each_realizable::<Biodivine>(300, |seed, o, want, game, sol, lay| {
        let ctl = triangulate_with(game, sol, Extraction::Minimal).unwrap();
        let exact = triangulate(game, sol).unwrap();
        preferred_nodes += exact.node_count(&game.engine);
        minimal_nodes += ctl.node_count(&game.engine);
        let ch = oracle::choices(game, lay, o, &ctl);
        assert_inside_k(o, want, &ch, seed);
        assert_accepted(o, game, &ch, &ctl, seed);
    });
    println!(
        "minimal extraction: {models} models, {minimal_nodes} controller nodes \
         (preferred-value rule: {preferred_nodes})"
    );
    assert!(models >= 300);
    assert!(minimal_nodes < preferred_nodes);
}

/// Minimal extraction on games with a winning sink ([`gen::model_with_sink`]): where the
/// permissive controller came in pieces, the controller is triangulated from the narrow
/// relation (docs/engines.md, "Winning sinks"; `SinkUse::Always`, so that tiny games use it
/// too), and must still pick only what the oracle's `K` allows and pass both closed-loop
/// checks.
#[test]
fn minimal_controllers_from_narrow_relations_stay_inside_k() {
    let mut narrow = 0;
    let always = SynthOptions {
        sinks: synth::SinkUse::Always,
        ..SynthOptions::default()
    };
    let models = each_realizable_of::<Sifting<16>>(
        gen::model_with_sink,
        &always,
        1000,
        |seed, o, want, game, sol, lay| {
            let in_pieces = sol.permissive_in_pieces();
            let ctl = triangulate_with(game, sol, Extraction::Minimal).unwrap();
            // Still in pieces: the controller came from the narrow relation.
            narrow += usize::from(in_pieces && sol.permissive_in_pieces());
            let ch = oracle::choices(game, lay, o, &ctl);
            assert_inside_k(o, want, &ch, seed);
            assert_accepted(o, game, &ch, &ctl, seed);
        },
    );
    println!("minimal extraction with winning sinks: {models} models, {narrow} from pieces");
    assert!(models >= 1000);
    // Rare on `.ctrln` models: it needs every control code to be allowed where a sink is
    // set, and most random controls have invalid codes.
    assert!(narrow >= 25, "only {narrow} controllers came from pieces");
}

/// The states the explicit closed loop of `ch` reaches from the initial winning states
/// (admissible inputs only).
fn closed_loop_reach(
    o: &Oracle,
    want: &OracleSolution,
    ch: &[(Option<usize>, Vec<bool>)],
) -> Vec<bool> {
    let mut seen: Vec<bool> = (0..o.ns()).map(|s| o.init[s] && want.region[s]).collect();
    let mut stack: Vec<usize> = (0..o.ns()).filter(|&s| seen[s]).collect();
    while let Some(s) = stack.pop() {
        for u in 0..o.nu() {
            if !o.assume[s * o.nu() + u] {
                continue;
            }
            let next = ch[s * o.nu() + u].0.and_then(|c| o.next[o.idx(s, u, c)]);
            if let Some(n) = next.filter(|&n| !seen[n]) {
                seen[n] = true;
                stack.push(n);
            }
        }
    }
    seen
}

/// The first reachable tick `(s, u)` on which `a` and `b` choose different control bits.
fn first_difference(
    o: &Oracle,
    reach: &[bool],
    a: &[(Option<usize>, Vec<bool>)],
    b: &[(Option<usize>, Vec<bool>)],
) -> Option<(usize, usize)> {
    (0..o.ns())
        .filter(|&s| reach[s])
        .flat_map(|s| (0..o.nu()).map(move |u| (s, u)))
        .find(|&(s, u)| o.assume[s * o.nu() + u] && a[s * o.nu() + u].1 != b[s * o.nu() + u].1)
}

/// Controllers confined to their reachable states (`confine_to_reachable`,
/// `--controller-care reachable`) against the explicit oracle on 300 realizable models:
/// on every tick of the explicit closed loop (reachable state, admissible input) they choose
/// exactly the bits of the total controller, so the oracle's closed-loop check and `verify`
/// accept them; they are never larger, and smaller over all models. The comparison is
/// mutation-tested: one function flipped on a single reachable tick (a cube) must be
/// caught, and flipped on a single unreachable state must not be.
fn confined_controllers<E: Engine>() {
    let (mut total_nodes, mut confined_nodes) = (0usize, 0usize);
    let (mut tried, mut caught, mut spared) = (0usize, 0usize, 0usize);
    let models = each_realizable::<E>(300, |seed, o, want, game, sol, lay| {
        let total = triangulate(game, sol).unwrap();
        let (small, how) = confine_to_reachable(game, &total, &sol.winning).unwrap();
        let e = &game.engine;
        assert_eq!(how.nodes_before, total.node_count(e));
        assert_eq!(how.nodes_after, small.node_count(e));
        assert!(
            how.nodes_after <= how.nodes_before,
            "seed {}: confinement grew the controller",
            seed
        );
        total_nodes += how.nodes_before;
        confined_nodes += how.nodes_after;
        let ch = oracle::choices(game, lay, o, &total);
        let reach = closed_loop_reach(o, want, &ch);
        let n_reach = reach.iter().filter(|&&r| r).count();
        assert_eq!(
            how.reachable_states, n_reach as f64,
            "seed {}: reachable states",
            seed
        );
        let cs = oracle::choices(game, lay, o, &small);
        if let Some((s, u)) = first_difference(o, &reach, &ch, &cs) {
            panic!(
                "seed {}: the confined controller differs in {} / {}",
                seed,
                o.show_state(s),
                o.show_input(u)
            );
        }
        assert_accepted(o, game, &cs, &small, seed);
        // Mutants of the first function: flipped on one tick (state and input cube).
        let flip_on = |s: usize, u: Option<usize>| {
            let a = lay.assignment(game, o, s, u, None);
            let mut vars = game.state_vars();
            if u.is_some() {
                vars.extend(game.inputs.iter().copied());
            }
            let lits: Vec<(Var, bool)> = vars.iter().map(|v| (*v, a[v.index()])).collect();
            let cube = e.cube(&lits).unwrap();
            let mut mutant = small.clone();
            mutant.funcs[0].1 = e.xor(&mutant.funcs[0].1, &cube).unwrap();
            oracle::choices(game, lay, o, &mutant)
        };
        let tick = (0..o.ns())
            .filter(|&s| reach[s])
            .flat_map(|s| (0..o.nu()).map(move |u| (s, u)))
            .find(|&(s, u)| o.assume[s * o.nu() + u]);
        if let Some((s, u)) = tick {
            tried += 1;
            if first_difference(o, &reach, &ch, &flip_on(s, Some(u))).is_some() {
                caught += 1;
            }
        }
        // Flipped on a state no run reaches: invisible, and the closed loop stays correct.
        if let Some(s) = (0..o.ns()).find(|&s| !reach[s]) {
            let mutant = flip_on(s, None);
            if first_difference(o, &reach, &ch, &mutant).is_none()
                && o.closed_loop(&|s, u| mutant[s * o.nu() + u].0).is_empty()
            {
                spared += 1;
            }
        }
    });
    println!(
        "confined controllers ({}): {models} models, {confined_nodes} controller nodes \
         (total: {total_nodes}); reachable-tick mutants caught {caught} of {tried}, \
         unreachable-state mutants spared {spared}",
        E::NAME
    );
    assert!(models >= 300);
    assert!(confined_nodes < total_nodes);
    assert!(tried >= 250, "only {tried} reachable-tick mutants");
    assert_eq!(caught, tried, "a flip on a reachable tick went unnoticed");
    assert!(spared >= 50, "too few unreachable-state mutants ({spared})");
}

#[test]
fn confined_controllers_agree_on_the_reachable_ticks_of_300_models_biodivine() {
    confined_controllers::<Biodivine>();
}

#[test]
fn confined_controllers_agree_on_the_reachable_ticks_of_300_models_sifting() {
    confined_controllers::<Sifting<16>>();
}
