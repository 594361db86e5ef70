//! Measurements behind docs/optimal.md (not a pass/fail test; run with
//! `cargo test -p dcs-synth --release --test optimal_bench -- --ignored --nocapture`):
//! the two value-function representations on the same models and horizons.

use std::time::Instant;
use synth::{
    encode, optimize, parse_model, synthesize, Biodivine, Budget, Horizon, OptimalOptions,
    Representation, SynthOptions,
};

/// A TSP-like routing model over `n` nodes on a line (distance |i - j| * 3 + 1).
fn tour(n: usize) -> String {
    let rows: Vec<String> = (0..n)
        .map(|i| {
            let r: Vec<String> = (0..n)
                .map(|j| ((i as i64 - j as i64).abs() * 3 + i64::from(i != j)).to_string())
                .collect();
            format!("[{}]", r.join(", "))
        })
        .collect();
    format!(
        "!constant N = {n}; dist : int[{n}][{n}] = [{}];\n\
         !state pos : int[0..{}]; v[i] : bool for i in 1..N;\n\
         !controllable go : int[0..{}];\n\
         !transition pos := go; v[i] := v[i] or go = i for i in 1..N;\n\
         !initial pos = 0; not v[i] for i in 1..N;\n\
         !invariant forall i in 1..N : go = i -> not v[i];\n\
         go = 0 -> forall i in 1..N : v[i];\n\
         !minimize dist[pos][go];\n",
        rows.join(", "),
        n - 1,
        n - 1
    )
}

#[test]
#[ignore]
fn representations() {
    let mutex = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../models/uav_mutex.ctrln"
    ))
    .unwrap_or_default();
    let mut cases: Vec<(String, String, u32)> = vec![];
    for h in [1, 3, 6] {
        cases.push(("uav_mutex".into(), mutex.clone(), h));
    }
    for n in [5, 7, 9] {
        cases.push((format!("tour{n}"), tour(n), n as u32));
    }
    println!("| model | horizon | representation | value | seconds | value nodes | peak nodes | levels |");
    println!("|---|---|---|---|---|---|---|---|");
    for (name, text, h) in cases {
        let m = parse_model(&name, &text).expect("parses");
        let game = encode::<Biodivine>(&m, Budget::unlimited()).expect("encodes");
        let sol = synthesize(&game, &SynthOptions::default()).expect("synthesizes");
        for rep in [Representation::Add, Representation::Levels] {
            let t = Instant::now();
            let o = optimize(
                &m,
                &game,
                &sol,
                &OptimalOptions {
                    horizon: Horizon::Ticks(h),
                    representation: rep,
                    ..OptimalOptions::default()
                },
            )
            .expect("optimizes")
            .expect("has a cost");
            println!(
                "| {name} | {h} | {rep:?} | {} | {:.3} | {} | {} | {} |",
                o.initial_worst,
                t.elapsed().as_secs_f64(),
                o.stats.value_nodes,
                o.stats.peak_nodes,
                o.stats.levels
            );
        }
    }
}
