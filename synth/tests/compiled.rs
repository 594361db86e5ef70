//! The compiled software evaluator ([`CompiledController`], [`CompiledBdd`]) against the
//! reference [`Controller::apply`] and [`Engine::eval`]:
//!
//! * exhaustively over every assignment of the random models of `gen` (small games);
//! * on seeded random assignments for the shipped models;
//! * a mutant (one output function negated) is caught, so the comparison can fail.

mod gen;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use synth::{
    encode, parse_model, synthesize, triangulate, Biodivine, Budget, CompiledBdd,
    CompiledController, Controller, Engine, Game, Packed, SynthOptions, Var,
};

type Bdd = <Biodivine as Engine>::Bdd;

/// First assignment (as bools) where the compiled controller or winning region disagrees
/// with the reference, over `assignments`.
fn mismatch(
    game: &Game<Biodivine>,
    ctl: &Controller<Biodivine>,
    compiled: &CompiledController,
    winning: &Bdd,
    assignments: impl Iterator<Item = Vec<bool>>,
) -> Option<Vec<bool>> {
    let cw = CompiledBdd::new(&game.engine, winning);
    let mut packed = Packed::default();
    for a in assignments {
        let mut want = a.clone();
        ctl.apply(&game.engine, &mut want);
        packed.clone_from(&Packed::from_bools(&a));
        compiled.apply(&mut packed);
        let mut got = vec![false; a.len()];
        packed.write_bools(&mut got);
        let mut via_bools = a.clone();
        compiled.apply_bools(&mut via_bools);
        let w = game.engine.eval(winning, &a);
        if got != want || via_bools != want || cw.eval(&Packed::from_bools(&a)) != w {
            return Some(a);
        }
    }
    None
}

fn exhaustive(n: usize) -> impl Iterator<Item = Vec<bool>> {
    (0u64..1 << n).map(move |row| (0..n).map(|i| (row >> i) & 1 == 1).collect())
}

fn random(n: usize, count: usize, seed: u64) -> impl Iterator<Item = Vec<bool>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..count).map(move |_| (0..n).map(|_| rng.gen_bool(0.5)).collect())
}

fn solved(game: &Game<Biodivine>) -> Option<(Controller<Biodivine>, Bdd)> {
    let sol = synthesize(game, &SynthOptions::default()).ok()?;
    let ctl = triangulate(game, &sol).ok()?;
    Some((ctl, sol.winning))
}

#[test]
fn compiled_matches_apply_exhaustively_on_random_models() {
    let mut checked = 0;
    let mut total_rows = 0u64;
    for seed in 0..300u64 {
        let m = gen::model(seed);
        let game = encode::<Biodivine>(&m, Budget::unlimited()).expect("encode");
        let Some((ctl, winning)) = solved(&game) else {
            continue;
        };
        let n = game.engine.num_vars() as usize;
        let compiled = CompiledController::new(&ctl, &game.engine);
        let bad = if n <= 16 {
            total_rows += 1 << n;
            mismatch(&game, &ctl, &compiled, &winning, exhaustive(n))
        } else {
            total_rows += 20_000;
            mismatch(&game, &ctl, &compiled, &winning, random(n, 20_000, seed))
        };
        assert!(
            bad.is_none(),
            "seed {seed}: compiled controller differs at {bad:?}\n{}",
            gen::dump(&m)
        );
        checked += 1;
    }
    println!("compiled evaluator: {checked} models, {total_rows} assignments");
    assert!(checked >= 250, "only {checked} models checked");
}

#[test]
fn compiled_matches_apply_on_the_shipped_models() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../models");
    let mut names: Vec<_> = std::fs::read_dir(dir)
        .expect("models/")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "ctrln"))
        .collect();
    names.sort();
    assert!(names.len() >= 3);
    for (k, path) in names.iter().enumerate() {
        let text = std::fs::read_to_string(path).expect("read");
        let m = parse_model(&path.display().to_string(), &text).expect("parse");
        let game = encode::<Biodivine>(&m, Budget::unlimited()).expect("encode");
        let (ctl, winning) = solved(&game).expect("shipped models are realizable");
        let compiled = CompiledController::new(&ctl, &game.engine);
        let n = game.engine.num_vars() as usize;
        let bad = mismatch(
            &game,
            &ctl,
            &compiled,
            &winning,
            random(n, 20_000, k as u64),
        );
        assert!(bad.is_none(), "{}: differs at {bad:?}", path.display());
        assert_eq!(compiled.outputs().count(), ctl.funcs.len());
        assert!(compiled.node_count() <= ctl.node_count(&game.engine));
    }
}

#[test]
fn a_negated_output_is_caught() {
    let mut caught = 0;
    for seed in 0..100u64 {
        let m = gen::model(seed);
        let game = encode::<Biodivine>(&m, Budget::unlimited()).expect("encode");
        let Some((ctl, winning)) = solved(&game) else {
            continue;
        };
        let mut mutant = ctl.clone();
        let Some(first) = mutant.funcs.first_mut() else {
            continue;
        };
        first.1 = game.engine.not(&first.1);
        let compiled = CompiledController::new(&mutant, &game.engine);
        let n = game.engine.num_vars() as usize;
        let found = if n <= 16 {
            mismatch(&game, &ctl, &compiled, &winning, exhaustive(n))
        } else {
            mismatch(&game, &ctl, &compiled, &winning, random(n, 20_000, seed))
        };
        assert!(found.is_some(), "seed {seed}: the mutant went unnoticed");
        caught += 1;
    }
    assert!(caught >= 50);
}

#[test]
fn packed_round_trips_and_ignores_out_of_range() {
    let bits: Vec<bool> = (0..130).map(|i| i % 3 == 0).collect();
    let p = Packed::from_bools(&bits);
    let mut back = vec![false; 130];
    p.write_bools(&mut back);
    assert_eq!(back, bits);
    let mut q = p.clone();
    q.set(Var(1000), true);
    assert_eq!(q, p);
    assert!(!q.get(Var(1000)));
    // A constant controller needs no nodes.
    let e = Biodivine::new(2, Budget::unlimited());
    let ctl = Controller::<Biodivine> {
        funcs: vec![(Var(1), e.tt())],
    };
    let c = CompiledController::new(&ctl, &e);
    let mut a = Packed::new(2);
    c.apply(&mut a);
    assert!(a.get(Var(1)) && !a.get(Var(0)));
    assert_eq!(c.node_count(), 0);
}
