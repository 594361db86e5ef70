//! The compiled software evaluator ([`CompiledController`], [`CompiledBdd`]) against the
//! reference [`Controller::apply`] and [`Engine::eval`]:
//!
//! * exhaustively over every assignment of the random models of `gen` (small games);
//! * on seeded random assignments for the shipped models;
//! * a mutant (one output function negated) is caught, so the comparison can fail;
//! * the block table ([`BlockTable`], k variables per step) for every k against the binary
//!   walk, and the vector form (one product-table walk per independent part), a corrupted
//!   table entry is caught, and a controller over more than 64 tested
//!   variables (the multi-word form) is checked on random assignments.

mod gen;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use synth::{
    encode, parse_model, synthesize, triangulate, Biodivine, Budget, CompiledBdd,
    CompiledController, Controller, Engine, Game, Packed, SynthOptions, Var, BLOCK_VARS,
    MAX_BLOCK_VARS,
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
    let mut composed = 0;
    let mut total_rows = 0u64;
    for seed in 0..300u64 {
        let m = gen::model(seed);
        let game = encode::<Biodivine>(&m, Budget::unlimited()).expect("encode");
        let Some((ctl, winning)) = solved(&game) else {
            continue;
        };
        let n = game.engine.num_vars() as usize;
        // The default block size, the binary walk and every other block size.
        let ks: Vec<u32> = if seed % 10 == 0 {
            (1..=MAX_BLOCK_VARS).collect()
        } else {
            vec![BLOCK_VARS, 1 + (seed as u32 % MAX_BLOCK_VARS)]
        };
        // Each k composed and as triangulated (walks reading earlier outputs), and the
        // block size chosen by `new` (composed, truth table for few levels).
        let forms = ks
            .iter()
            .flat_map(|k| [(Some(*k), true), (Some(*k), false)])
            .chain([(None, true), (None, false)]);
        for (k, compose) in forms {
            let compiled = CompiledController::with_form(&ctl, &game.engine, k, compose);
            let k = k.unwrap_or(BLOCK_VARS);
            assert_eq!(compiled.uses_table(), k > 1);
            if !compose {
                assert!(!compiled.is_composed());
            }
            let bad = if n <= 16 {
                total_rows += 1 << n;
                mismatch(&game, &ctl, &compiled, &winning, exhaustive(n))
            } else {
                total_rows += 20_000;
                mismatch(&game, &ctl, &compiled, &winning, random(n, 20_000, seed))
            };
            assert!(
                bad.is_none(),
                "seed {seed}, k = {k}, composed {}: compiled controller differs at {bad:?}\n{}",
                compiled.is_composed(),
                gen::dump(&m)
            );
            if !compiled.is_composed() {
                assert!(compiled.table_steps() <= compiled.walk_steps());
            }
            composed += usize::from(compiled.is_composed());
        }
        checked += 1;
    }
    println!(
        "compiled evaluator: {checked} models, {total_rows} assignments, {composed} composed tables"
    );
    assert!(checked >= 250, "only {checked} models checked");
    assert!(composed >= 250, "only {composed} composed tables");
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
        assert!(compiled.uses_table(), "{}", path.display());
        assert!(compiled.is_composed(), "{}", path.display());
        let n = game.engine.num_vars() as usize;
        let plain = CompiledController::with_form(&ctl, &game.engine, None, false);
        let vector = CompiledController::with_vector(&ctl, &game.engine, None);
        assert!(vector.uses_vector(), "{}", path.display());
        for c in [&compiled, &plain, &vector] {
            let bad = mismatch(&game, &ctl, c, &winning, random(n, 20_000, k as u64));
            assert!(bad.is_none(), "{}: differs at {bad:?}", path.display());
        }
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

/// The vector form (one walk of a product table per independent part of the composed
/// controller yields all of its outputs) at the chosen and at every other block size,
/// exhaustively on the random models; a negated output compiled in that form is caught.
#[test]
fn vector_form_matches_apply_exhaustively_on_random_models() {
    let (mut vector, mut caught) = (0, 0);
    for seed in 0..300u64 {
        let m = gen::model(seed);
        let game = encode::<Biodivine>(&m, Budget::unlimited()).expect("encode");
        let Some((ctl, winning)) = solved(&game) else {
            continue;
        };
        let n = game.engine.num_vars() as usize;
        let rows = || -> Box<dyn Iterator<Item = Vec<bool>>> {
            if n <= 16 {
                Box::new(exhaustive(n))
            } else {
                Box::new(random(n, 20_000, seed))
            }
        };
        for k in [None, Some(1 + (seed as u32 % MAX_BLOCK_VARS))] {
            let c = CompiledController::with_vector(&ctl, &game.engine, k);
            if !c.uses_vector() {
                continue;
            }
            vector += 1;
            let bad = mismatch(&game, &ctl, &c, &winning, rows());
            assert!(
                bad.is_none(),
                "seed {seed}, k = {k:?}: vector form differs at {bad:?}\n{}",
                gen::dump(&m)
            );
            assert!(c.table_steps() <= c.walk_steps().max(1));
        }
        let mut mutant = ctl.clone();
        let Some(first) = mutant.funcs.first_mut() else {
            continue;
        };
        first.1 = game.engine.not(&first.1);
        let c = CompiledController::with_vector(&mutant, &game.engine, None);
        if c.uses_vector() {
            let found = mismatch(&game, &ctl, &c, &winning, rows());
            assert!(found.is_some(), "seed {seed}: the mutant went unnoticed");
            caught += 1;
        }
    }
    println!("vector form: {vector} controllers, {caught} mutants caught");
    assert!(vector >= 500, "only {vector} vector forms");
    assert!(caught >= 250, "only {caught} mutants");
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

/// Swap two different children of the root entry of an output whose walk never tests an
/// output computed before it: every bit it reads is a free bit of the assignment, the
/// children are different functions, so the exhaustive comparison must see the mutant.
#[test]
fn a_corrupted_table_entry_is_caught() {
    let mut caught = 0;
    for seed in 0..300u64 {
        let m = gen::model(seed);
        let game = encode::<Biodivine>(&m, Budget::unlimited()).expect("encode");
        let Some((ctl, winning)) = solved(&game) else {
            continue;
        };
        // Composed (the truth-table form for few levels) and as triangulated.
        let good = if seed % 2 == 0 {
            CompiledController::new(&ctl, &game.engine)
        } else {
            CompiledController::with_form(&ctl, &game.engine, None, false)
        };
        let mut table = good.table().clone();
        let outs: Vec<Var> = good.outputs().collect();
        // Does the walk from entry r read any of `earlier`?
        let free = |r: u32, earlier: &[Var]| {
            let mut seen = vec![false; table.entries.len()];
            let mut stack = vec![r];
            while let Some(x) = stack.pop() {
                if x < 2 || std::mem::replace(&mut seen[x as usize], true) {
                    continue;
                }
                let e = &table.entries[x as usize];
                let s = e.start as usize;
                let end = (s + table.k as usize).min(table.levels.len());
                if table.levels[s..end].iter().any(|v| earlier.contains(v)) {
                    return false;
                }
                stack.extend(&e.children);
            }
            true
        };
        let Some(root) = (0..table.roots.len())
            .find(|i| table.roots[*i] >= 2 && free(table.roots[*i], &outs[..*i]))
            .map(|i| table.roots[i])
        else {
            continue;
        };
        let Some(entry) = table.entries.get_mut(root as usize) else {
            continue;
        };
        let Some(j) = entry.children.iter().position(|c| *c != entry.children[0]) else {
            continue;
        };
        entry.children.swap(0, j);
        let mutant = good.clone().with_table(table);
        assert!(mutant.uses_table());
        // Exhaustive only: a sample may miss the few assignments where the children differ.
        let n = game.engine.num_vars() as usize;
        if n > 16 {
            continue;
        }
        let found = mismatch(&game, &ctl, &mutant, &winning, exhaustive(n));
        assert!(
            found.is_some(),
            "seed {seed}: the corrupted entry went unnoticed (root {root}, swapped 0 and {j}, outputs {outs:?}, levels {:?}, entry {:?})\n{}",
            good.table().levels,
            good.table().entries.get(root as usize),
            gen::dump(&m)
        );
        caught += 1;
    }
    println!("{caught} corrupted tables caught");
    assert!(caught >= 30, "only {caught} mutants");
}

/// A controller that tests 100 variables (three compact words of the table form), made of
/// random functions: the table against the binary walk and the BDD on random assignments,
/// for every block size.
#[test]
fn wide_controllers_use_the_multi_word_table() {
    let n = 110u32;
    let e = Biodivine::new(n, Budget::unlimited());
    // Outputs reading earlier outputs (too big composed: the walks read them) and
    // outputs reading only inputs (composed).
    for dependent in [true, false] {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut funcs = Vec::new();
        // Outputs 100..110; output i reads inputs 0..100 (and the earlier outputs).
        for out in 100..n {
            let mut f = e.ff();
            for _ in 0..12 {
                let mut cube = e.tt();
                for _ in 0..6 {
                    let v = if dependent && rng.gen_bool(0.1) && out > 100 {
                        rng.gen_range(100..out)
                    } else {
                        rng.gen_range(0..100)
                    };
                    let lit = e.var(Var(v));
                    let lit = if rng.gen_bool(0.5) { lit } else { e.not(&lit) };
                    cube = e.and(&cube, &lit).expect("and");
                }
                f = e.xor(&f, &cube).expect("xor");
            }
            funcs.push((Var(out), f));
        }
        let ctl = Controller::<Biodivine> { funcs };
        let binary = CompiledController::with_block_vars(&ctl, &e, 1);
        // (The dependent composition is tried, and given up, once: it is slow.)
        let forms = (2..=MAX_BLOCK_VARS)
            .flat_map(|k| [(k, true), (k, false)])
            .filter(|(k, c)| !(dependent && *c && *k > 2));
        for (k, compose) in forms {
            let c = CompiledController::with_form(&ctl, &e, Some(k), compose);
            assert!(c.uses_table());
            assert_eq!(c.is_composed(), compose && !dependent, "k = {k}");
            assert!(
                c.table().levels.len() > 64,
                "{} levels",
                c.table().levels.len()
            );
            for a in random(n as usize, 2_000, u64::from(k)) {
                let mut want = a.clone();
                ctl.apply(&e, &mut want);
                let mut got = a.clone();
                c.apply_bools(&mut got);
                let mut bin = a.clone();
                binary.apply_bools(&mut bin);
                assert_eq!(got, want, "k = {k}, composed {compose}");
                assert_eq!(bin, want);
            }
        }
    }
}

/// A block table follows the DAG's own variable order: x7 ∧ x6 ∧ … ∧ x0 tested from x7 down
/// (the order `Dag::sifted` may leave) takes one entry per window of k levels, as in the
/// index order, and computes the same function on every assignment; read with index
/// levels, every node would start an entry of its own.
#[test]
fn block_tables_follow_the_dags_variable_order() {
    use synth::{BlockTable, Dag, DagNode, NodeRef};
    let mut nodes = Vec::new();
    let mut below = NodeRef::True;
    for v in 0..8u32 {
        nodes.push(DagNode {
            var: Var(v),
            lo: NodeRef::False,
            hi: below,
        });
        below = NodeRef::Node(v);
    }
    let dag = Dag {
        nodes,
        roots: vec![below],
    };
    let t = BlockTable::new(&dag, 4);
    let levels: Vec<u32> = t.levels.iter().map(|v| v.0).collect();
    assert_eq!(levels, (0..8).rev().collect::<Vec<u32>>());
    // false, true and one entry per window of four levels.
    assert_eq!(t.entries.len(), 4);
    for bits in exhaustive(8) {
        let c: u64 = levels
            .iter()
            .enumerate()
            .map(|(q, v)| u64::from(bits[*v as usize]) << q)
            .sum();
        assert_eq!(
            t.eval_word(t.roots[0], c),
            bits.iter().all(|b| *b),
            "{bits:?}"
        );
        assert_eq!(dag.eval(dag.roots[0], &bits), bits.iter().all(|b| *b));
    }
}
