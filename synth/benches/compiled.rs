//! Software controller speed: one tick of the compiled step function
//! ([`CompiledController::apply`]) against the reference [`Controller::apply`] on the
//! shipped models, over a fixed set of seeded random assignments (ns per tick).

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use synth::{
    encode, parse_model, synthesize, triangulate, Biodivine, Budget, CompiledController, Engine,
    Packed, SynthOptions,
};

const ROWS: usize = 1024;

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("software_controller");
    g.throughput(Throughput::Elements(ROWS as u64));
    for name in ["uav_altitude", "uav_attitude", "uav_mutex", "counter"] {
        let path = format!("{}/../models/{name}.ctrln", env!("CARGO_MANIFEST_DIR"));
        let text = std::fs::read_to_string(&path).expect("model");
        let m = parse_model(&path, &text).expect("parse");
        let game = encode::<Biodivine>(&m, Budget::unlimited()).expect("encode");
        let sol = synthesize(&game, &SynthOptions::default()).expect("synthesize");
        let ctl = triangulate(&game, &sol).expect("triangulate");
        let compiled = CompiledController::new(&ctl, &game.engine);
        let n = game.engine.num_vars() as usize;
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let rows: Vec<Vec<bool>> = (0..ROWS)
            .map(|_| (0..n).map(|_| rng.gen_bool(0.5)).collect())
            .collect();
        let packed: Vec<Packed> = rows.iter().map(|r| Packed::from_bools(r)).collect();
        let mut work = Packed::new(n);
        let t = compiled.table();
        println!(
            "{name}: {} outputs, {} levels, composed {}, vector form {}, {} steps (block table: k = {}, {} entries ({} KB), {} steps; binary walk {})",
            compiled.outputs().count(),
            t.levels.len(),
            compiled.is_composed(),
            compiled.uses_vector(),
            compiled.table_steps(),
            t.k,
            t.entries.len(),
            t.links() * 4 / 1024,
            t.steps(),
            compiled.walk_steps()
        );
        g.bench_function(format!("{name}/compiled"), |b| {
            b.iter(|| {
                let mut acc = 0u32;
                for p in &packed {
                    work.clone_from(p);
                    compiled.apply(&mut work);
                    acc += u32::from(work.get(synth::Var(0)));
                }
                acc
            })
        });
        // The previous default: the triangulated controller (walks read the outputs
        // computed before them) at 4 variables per step.
        let plain = CompiledController::with_form(&ctl, &game.engine, Some(4), false);
        // The binary node walk (one variable per step), what `compiled` was before the
        // block table.
        let binary = CompiledController::with_block_vars(&ctl, &game.engine, 1);
        // The composed block table (one walk per output), what `compiled` was before the
        // vector form.
        let block = CompiledController::with_form(&ctl, &game.engine, Some(t.k), true);
        for (label, c) in [
            ("block_table", &block),
            ("uncomposed_k4", &plain),
            ("binary_walk", &binary),
        ] {
            g.bench_function(format!("{name}/{label}"), |b| {
                b.iter(|| {
                    let mut acc = 0u32;
                    for p in &packed {
                        work.clone_from(p);
                        c.apply(&mut work);
                        acc += u32::from(work.get(synth::Var(0)));
                    }
                    acc
                })
            });
        }
        let mut a = vec![false; n];
        g.bench_function(format!("{name}/bdd_apply"), |b| {
            b.iter(|| {
                let mut acc = 0u32;
                for r in &rows {
                    a.copy_from_slice(r);
                    ctl.apply(&game.engine, &mut a);
                    acc += u32::from(a[0]);
                }
                acc
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
