//! Differential test: the BDD synthesis against the explicit-state oracle on 1000 seeded random
//! models. Verdict, winning region (state by state) and the permissive controller (move by
//! move) must agree exactly with `docs/semantics.md` as the oracle implements it. The test runs
//! once per BDD engine (`compare` and `run` are generic over [`Engine`]).

mod gen;
mod oracle;

use oracle::{Layout, Oracle};
use std::time::Duration;
use synth::{
    encode, synthesize, Biodivine, Budget, Engine, Game, Model, Oxidd, Preimage, ReachCare,
    Sifting, SinkUse, SynthOptions, Verdict,
};

/// The states reachable from the initial ones by moves of `K₀` (all states when there is
/// no initial state: synthesis then keeps the exact region).
fn reachable(o: &Oracle) -> Vec<bool> {
    let k0 = o.k0();
    let mut seen = o.init.clone();
    if !seen.iter().any(|&b| b) {
        return vec![true; o.ns()];
    }
    let mut stack: Vec<usize> = (0..o.ns()).filter(|&s| seen[s]).collect();
    while let Some(s) = stack.pop() {
        for u in 0..o.nu() {
            for c in 0..o.nc() {
                let i = o.idx(s, u, c);
                if let (true, Some(n)) = (k0[i], o.next[i]) {
                    if !seen[n] {
                        seen[n] = true;
                        stack.push(n);
                    }
                }
            }
        }
    }
    seen
}

/// Compare one model; `Ok((realizable, counter-trace checked, stopped early, sinks))`, where
/// `sinks` is 1 when the game has winning sinks and 2 when its permissive controller also
/// came in pieces (docs/engines.md, "Winning sinks"), or `Err` with the first
/// disagreements. With `early` (`SynthOptions::early_stop`) an unrealizable verdict may come
/// from a partial safety fixpoint: its region must then contain the oracle's (it is a safety
/// iterate), its `stopped_early` flag must be honest, and K is not compared. With a
/// reachable care set (`care` not `Off`), the region must lie within the oracle's and hold
/// every reachable winning state (a decomposed game works inside the product of its
/// components' reachable states, a superset), and K must be the oracle's inside the region
/// and empty outside.
fn compare<E: Engine>(
    m: &Model,
    preimage: Preimage,
    early: bool,
    care: ReachCare,
) -> Result<(bool, bool, bool, u8), String> {
    compare_with::<E>(m, preimage, early, care, SinkUse::Auto)
}

/// [`compare`] with winning sinks used as `sinks` says.
fn compare_with<E: Engine>(
    m: &Model,
    preimage: Preimage,
    early: bool,
    care: ReachCare,
    sinks: SinkUse,
) -> Result<(bool, bool, bool, u8), String> {
    let o = Oracle::new(m);
    let want = o.solve();
    let reach = (care != ReachCare::Off).then(|| reachable(&o));
    let game: Game<E> =
        encode::<E>(m, Budget::unlimited()).map_err(|e| format!("encode failed: {e}"))?;
    let opts = SynthOptions {
        preimage,
        early_stop: early,
        reach_care: care,
        sinks,
        ..SynthOptions::default()
    };
    let sol = synthesize(&game, &opts).map_err(|e| format!("synthesize failed: {e}"))?;
    let lay = Layout::new(m, &game)?;
    let eng = &game.engine;
    let mut errs: Vec<String> = vec![];
    let mut note = |e: String| {
        if errs.len() < 8 {
            errs.push(e);
        }
    };

    if sol.realizable != want.realizable {
        note(format!(
            "verdict: synthesis says realizable={}, oracle says {}",
            sol.realizable, want.realizable
        ));
    }
    let verdict = if sol.realizable {
        Verdict::Realizable
    } else {
        Verdict::Unrealizable
    };
    if sol.verdict != verdict {
        note(format!(
            "verdict field {:?} disagrees with realizable={}",
            sol.verdict, sol.realizable
        ));
    }

    if sol.stats.stopped_early && (!early || sol.realizable) {
        note("stopped early without early_stop, or with a realizable verdict".into());
    }
    // A partial fixpoint: its region is a superset of the winning region, K is not confined.
    let partial = sol.stats.stopped_early;
    let mut region = vec![false; o.ns()];
    for s in 0..o.ns() {
        let a = lay.assignment(&game, &o, s, None, None);
        let got = eng.eval(&sol.winning, &a);
        region[s] = got;
        let in_reach = reach.as_ref().is_none_or(|r| r[s]);
        if partial {
            if want.region[s] && in_reach && !got {
                note(format!(
                    "region (stopped early): winning state {} is outside the iterate",
                    o.show_state(s)
                ));
            }
            continue;
        }
        if reach.is_some() {
            if got && !want.region[s] {
                note(format!(
                    "region (reachable care): state {} is winning by synthesis only",
                    o.show_state(s)
                ));
            }
            if !got && want.region[s] && in_reach {
                note(format!(
                    "region (reachable care): reachable winning state {} is missing",
                    o.show_state(s)
                ));
            }
            continue;
        }
        if got != want.region[s] {
            note(format!(
                "region: state {} is {} by synthesis, {} by the oracle",
                o.show_state(s),
                got,
                want.region[s]
            ));
        }
    }

    let sinks = match (sol.stats.sinks.is_empty(), sol.permissive_in_pieces()) {
        (true, _) => 0,
        (false, false) => 1,
        (false, true) => 2,
    };
    // The permissive controller on every valid (s, u, c).
    let permissive = sol.permissive(eng).map_err(|x| x.to_string())?.clone();
    for s in (0..o.ns()).filter(|_| !partial) {
        for u in 0..o.nu() {
            for c in 0..o.nc() {
                let a = lay.assignment(&game, &o, s, Some(u), Some(c));
                let got = eng.eval(&permissive, &a);
                let exp = want.k[o.idx(s, u, c)] && (reach.is_none() || region[s]);
                if got != exp {
                    let adm = o.assume[s * o.nu() + u];
                    note(format!(
                        "K({} / {} / {}) is {} by synthesis, {} by the oracle \
                         (state in region: {}, input admissible: {adm})",
                        o.show_state(s),
                        o.show_input(u),
                        o.show_control(c),
                        got,
                        exp,
                        want.region[s]
                    ));
                }
            }
        }
    }

    // Invalid control codes must never be allowed.
    let cbits: Vec<synth::Var> = game.controls.iter().map(|c| c.var).collect();
    if cbits.len() <= 12 && !partial {
        for s in (0..o.ns()).filter(|s| want.region[*s]) {
            for u in (0..o.nu()).filter(|u| o.assume[s * o.nu() + *u]) {
                let mut a = lay.assignment(&game, &o, s, Some(u), None);
                for code in 0u32..(1 << cbits.len()) {
                    for (i, v) in cbits.iter().enumerate() {
                        a[v.index()] = (code >> i) & 1 == 1;
                    }
                    if lay.read_controls(&game, &o, &a).is_none() && eng.eval(&permissive, &a) {
                        note(format!(
                            "K allows an invalid control code {code:#b} in {} / {}",
                            o.show_state(s),
                            o.show_input(u)
                        ));
                    }
                }
            }
        }
    }

    // A safety counter-trace must be a real play that ends in a forced violation.
    let traced = (0..o.ns()).any(|s| o.init[s] && !want.safety[s]);
    if traced {
        match &sol.counter {
            None => note("unrealizable for safety, but no counter-trace".into()),
            Some(t) => {
                if let Err(e) = check_safety_trace(m, &o, &want, t) {
                    note(format!("bad counter-trace ({e}): {t:?}"));
                }
            }
        }
    } else if !sol.realizable && sol.counter.is_none() {
        note("unrealizable, but no explanation".into());
    }

    if errs.is_empty() {
        Ok((want.realizable, traced, partial, sinks))
    } else {
        Err(errs.join("\n"))
    }
}

/// Parse a value as the model writes it (`true`/`false` or an integer).
fn parse_value(text: &str) -> Option<i64> {
    match text {
        "true" => Some(1),
        "false" => Some(0),
        t => t.parse().ok(),
    }
}

/// The valuation of `vars` named in `named` (every variable must be there).
fn valuation(m: &Model, vars: &[synth::VarId], named: &[(String, String)]) -> Option<Vec<i64>> {
    vars.iter()
        .map(|v| {
            let name = &m.var(*v).name;
            named
                .iter()
                .find(|(n, _)| n == name)
                .and_then(|(_, x)| parse_value(x))
        })
        .collect()
}

/// A safety counter-trace: starts in a losing initial state, every tick but the last is a
/// safe move with an admissible input into the next listed state, and the last tick is a
/// deadlock or an admissible input for which no control is safe.
fn check_safety_trace(
    m: &Model,
    o: &Oracle,
    want: &oracle::OracleSolution,
    t: &synth::CounterTrace,
) -> Result<(), String> {
    let n = t.steps.len();
    if n == 0 {
        return Err("no steps".into());
    }
    let mut prev: Option<usize> = None;
    for (i, step) in t.steps.iter().enumerate() {
        let s = valuation(m, &o.svars, &step.state)
            .and_then(|v| o.state_index(&v))
            .ok_or_else(|| format!("step {i}: unreadable state"))?;
        if i == 0 && (!o.init[s] || want.safety[s]) {
            return Err("does not start in a losing initial state".into());
        }
        if let Some(p) = prev {
            if p != s {
                return Err(format!(
                    "step {i}: state does not follow from step {}",
                    i - 1
                ));
            }
        }
        if i + 1 == n && !o.has_admissible(s) {
            return Ok(()); // deadlock
        }
        let u = valuation(m, &o.ivars, &step.inputs)
            .and_then(|v| o.inputs.iter().position(|x| *x == v))
            .ok_or_else(|| format!("step {i}: unreadable inputs"))?;
        if !o.assume[s * o.nu() + u] {
            return Err(format!("step {i}: inadmissible input"));
        }
        if i + 1 == n {
            return if (0..o.nc()).any(|c| o.safe[o.idx(s, u, c)]) {
                Err("the last tick has a safe choice".into())
            } else {
                Ok(())
            };
        }
        let c = valuation(m, &o.cvars, &step.controls)
            .and_then(|v| o.control_index(&v))
            .ok_or_else(|| format!("step {i}: unreadable controls"))?;
        let i2 = o.idx(s, u, c);
        if !o.safe[i2] {
            return Err(format!("step {i}: an unsafe move before the end"));
        }
        prev = o.next[i2];
    }
    Ok(())
}

#[test]
fn synthesis_agrees_with_the_oracle_on_1000_random_models_biodivine() {
    run::<Biodivine>();
}

#[test]
fn synthesis_agrees_with_the_oracle_on_1000_random_models_oxidd() {
    run::<Oxidd>();
}

/// The sifting engine with a reordering as soon as its store holds 16 nodes, so that the
/// variables move while every fixpoint runs.
#[test]
fn synthesis_agrees_with_the_oracle_on_1000_random_models_sifting() {
    run::<Sifting<16>>();
}

/// Games with a winning sink ([`gen::model_with_sink`]): the safety fixpoint's sink
/// formula and the permissive controller in pieces, against the oracle, on every engine and
/// both pre-images.
#[test]
fn synthesis_agrees_with_the_oracle_on_1000_games_with_winning_sinks() {
    fn on<E: Engine>() {
        let mut sinks = [0usize; 3];
        let mut failures: Vec<(u64, String)> = vec![];
        for seed in 0..1000u64 {
            let m = gen::model_with_sink(seed);
            for (pre, use_) in [
                (Preimage::Partitioned, SinkUse::Auto),
                (Preimage::Substituted, SinkUse::Always),
            ] {
                match compare_with::<E>(&m, pre, false, ReachCare::Off, use_) {
                    Ok((_, _, _, k)) => sinks[usize::from(k)] += 1,
                    Err(e) => failures.push((seed, format!("({pre:?}) {e}"))),
                }
            }
            if let Err(e) = compare_with::<E>(
                &m,
                Preimage::Partitioned,
                true,
                ReachCare::Off,
                SinkUse::Always,
            ) {
                failures.push((seed, format!("(early stop) {e}")));
            }
        }
        println!(
            "winning sinks ({}): {} mismatches; sinks found in {} of {} runs, permissive \
             controller in pieces in {}",
            E::NAME,
            failures.len(),
            sinks[1] + sinks[2],
            sinks.iter().sum::<usize>(),
            sinks[2]
        );
        for (seed, e) in failures.iter().take(3) {
            eprintln!(
                "---- seed {seed} ----\n{e}\n{}",
                gen::dump(&gen::model_with_sink(*seed))
            );
        }
        assert!(
            failures.is_empty(),
            "{}: {} failures",
            E::NAME,
            failures.len()
        );
        assert!(
            sinks[1] + sinks[2] >= 180 && sinks[2] >= 25,
            "winning sinks exercised too rarely: {sinks:?}"
        );
    }
    on::<Biodivine>();
    on::<Oxidd>();
    on::<Sifting<16>>();
}

fn run<E: Engine>() {
    let (mut real, mut unreal, mut traces, mut early) = (0, 0, 0, 0);
    let mut sinks = [0usize; 3]; // none, found, permissive in pieces
    let mut reach_checked = 0;
    let mut kinds = [0usize; 4]; // safety only, one liveness section, two, three
    let mut failures: Vec<(u64, String)> = vec![];
    for seed in 0..1000u64 {
        let m = gen::model(seed);
        let sections = [&m.reachable, &m.attractive, &m.recurrent]
            .iter()
            .filter(|s| !s.is_empty())
            .count();
        kinds[sections] += 1;
        // Both pre-image computations must agree with the oracle.
        match compare::<E>(&m, Preimage::Partitioned, false, ReachCare::Off) {
            Ok((r, t, _, k)) => {
                sinks[usize::from(k)] += 1;
                real += usize::from(r);
                unreal += usize::from(!r);
                traces += usize::from(t);
            }
            Err(e) => failures.push((seed, e)),
        }
        if let Err(e) = compare::<E>(&m, Preimage::Substituted, false, ReachCare::Off) {
            failures.push((seed, format!("(substituted pre-image) {e}")));
        }
        match compare::<E>(&m, Preimage::Partitioned, true, ReachCare::Off) {
            Ok((_, _, stopped, _)) => early += usize::from(stopped),
            Err(e) => failures.push((seed, format!("(early stop) {e}"))),
        }
        // Inside the reachable states, computed first or inside the fixpoint loop
        // (`After(0)`), alternating pre-images and early stop by seed.
        let (pre, early_stop, care) = if seed % 2 == 0 {
            (Preimage::Substituted, false, ReachCare::On)
        } else {
            (
                Preimage::Partitioned,
                true,
                ReachCare::After(Duration::ZERO),
            )
        };
        match compare::<E>(&m, pre, early_stop, care) {
            Ok(_) => reach_checked += 1,
            Err(e) => failures.push((seed, format!("(reachable care, {care:?}, {pre:?}) {e}"))),
        }
    }
    println!(
        "differential ({}): {real} realizable, {unreal} unrealizable, {} mismatches; \
         {traces} safety counter-traces checked, {early} early stops, \
         {reach_checked} within the reachable states; \
         sections: {} safety only, {} one liveness, {} two; \
         winning sinks in {} (permissive controller in pieces: {})",
        E::NAME,
        failures.len(),
        kinds[0],
        kinds[1],
        kinds[2] + kinds[3],
        sinks[1] + sinks[2],
        sinks[2]
    );
    for (seed, e) in failures.iter().take(3) {
        eprintln!(
            "---- seed {seed} ----\n{e}\n{}",
            gen::dump(&gen::model(*seed))
        );
    }
    assert!(
        failures.is_empty(),
        "{}: {} of 1000 models disagree with the oracle; seeds: {:?}",
        E::NAME,
        failures.len(),
        failures.iter().map(|f| f.0).collect::<Vec<_>>()
    );
    assert!(real >= 200 && unreal >= 200, "verdict split too lopsided");
    assert!(early >= 50, "early stop exercised on only {early} models");
}
