//! Criterion benchmarks: synthesis and triangulation of the shipped models, and the software
//! controller's step function; synthesis once per BDD engine.

use criterion::{criterion_group, criterion_main, Criterion};
use std::path::Path;
use synth::{
    encode, parse_model, synthesize, triangulate, Biodivine, Budget, Engine, Model, Oxidd,
    SynthOptions,
};

fn models() -> Vec<(String, String)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../models");
    let mut out = Vec::new();
    if let Ok(entries) = std::fs::read_dir(&dir) {
        for e in entries.flatten() {
            let p = e.path();
            if p.extension().and_then(|x| x.to_str()) == Some("ctrln") {
                if let Ok(text) = std::fs::read_to_string(&p) {
                    let name = p
                        .file_stem()
                        .unwrap_or_default()
                        .to_string_lossy()
                        .into_owned();
                    out.push((name, text));
                }
            }
        }
    }
    out.sort();
    out
}

/// Encode, synthesize and triangulate `model` with engine `E`.
fn synthesize_with<E: Engine>(model: &Model) {
    let game = encode::<E>(model, Budget::unlimited()).expect("encode");
    let sol = synthesize(&game, &SynthOptions::default()).expect("synthesize");
    if sol.realizable {
        triangulate(&game, &sol).expect("triangulate");
    }
}

fn bench(c: &mut Criterion) {
    for (name, text) in models() {
        let Ok(model) = parse_model(&name, &text) else {
            continue;
        };
        c.bench_function(&format!("synthesize/{name}"), |b| {
            b.iter(|| synthesize_with::<Biodivine>(&model))
        });
        c.bench_function(&format!("synthesize-oxidd/{name}"), |b| {
            b.iter(|| synthesize_with::<Oxidd>(&model))
        });
        let game = encode::<Biodivine>(&model, Budget::unlimited()).expect("encode");
        let sol = synthesize(&game, &SynthOptions::default()).expect("synthesize");
        if !sol.realizable {
            continue;
        }
        let ctl = triangulate(&game, &sol).expect("triangulate");
        let mut a = vec![false; game.bits.len()];
        c.bench_function(&format!("step/{name}"), |b| {
            b.iter(|| {
                ctl.apply(&game.engine, &mut a);
                let next = game.step_bits(&a);
                for (l, v) in game.latches.iter().zip(next) {
                    a[l.cur.index()] = v;
                }
            })
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
