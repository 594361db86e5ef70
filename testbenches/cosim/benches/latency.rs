//! Per-tick latency of every controller implementation (README "Cosimulation" table):
//! software BDD evaluation (`Controller::apply`), the generated C, the Verilated comb and seq
//! designs called from Rust (raw FFI calls on port codes: one `eval` per comb tick, `eval` +
//! `tick` per seq cycle), over every built-in design (a size sweep from 6 to ~15,600 BDD
//! nodes), and one whole closed-loop tick with the plant for each implementation.
//!
//! Without the `native` feature only the software rows run.

use cosim::{
    entries, impl_name, lookup, lower_variants, sweep_model, Choice, Entry, Native, Rtl, Setup,
    MUX_C, SWEEP, VARIANTS, WALK_C,
};
use criterion::{black_box, criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use hdl_gen::{Style, Target};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sim::{parse_scenario, simulate, SimOptions, Synthesized};
use std::path::PathBuf;
use std::time::Duration;
use synth::Packed;

const VECTORS: usize = 1024;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

struct Subject {
    label: String,
    syn: Synthesized,
    entries: Vec<(String, &'static Entry)>,
}

/// The built-in designs of a lowered controller, named `c-comb` (composed: truth or block tables), `c-walk-comb`
/// (node-table walk), `c-muxes-comb` (straight-line muxes), `verilator-seq`, ...
fn native_entries(rtls: Vec<Rtl>) -> Vec<(String, &'static Entry)> {
    let mut entries = Vec::new();
    for r in rtls {
        let b = if r.target == Target::C {
            Native::C
        } else {
            Native::Verilator
        };
        if let Some(e) = lookup(r.fingerprint, b) {
            entries.push((impl_name(e), e));
        }
    }
    entries
}

fn subjects() -> Vec<Subject> {
    let mut out = Vec::new();
    for m in ["counter", "uav_altitude", "uav_mutex", "uav_attitude"] {
        let text = std::fs::read_to_string(root().join(format!("models/{m}.ctrln"))).unwrap();
        let syn = Synthesized::build(m, &text).unwrap();
        // rtl/ (straight-line C) and, for the counter, its node-walk and composed C (built
        // from models/counter.ctrln, whose design is named after the model's own name, so
        // they are found by origin).
        let origin = format!("models/{m}.ctrln");
        let entries: Vec<(String, &'static Entry)> = entries()
            .filter(|e| !e.is_mutant())
            .filter(|e| {
                [format!("dcs_{m}_comb"), format!("dcs_{m}_seq")].contains(&e.design.to_string())
                    || e.origin.starts_with(&origin)
            })
            .map(|e| (impl_name(e), e))
            .collect();
        out.push(Subject {
            label: m.to_string(),
            syn,
            entries,
        });
    }
    // The parametrised size sweep (built in with DCS_COSIM_SWEEP=1, `make bench-cosim`).
    for k in SWEEP {
        let which = format!("sweep{k}");
        let syn = Synthesized::build(&which, &sweep_model(k)).unwrap();
        let variants: Vec<_> = VARIANTS
            .iter()
            .chain(&MUX_C)
            .chain(&WALK_C)
            .copied()
            .collect();
        let (syn, rtls) = lower_variants(&which, syn, &variants);
        let entries = native_entries(rtls.unwrap());
        out.push(Subject {
            label: format!("counters{k}"),
            syn,
            entries,
        });
    }
    let mut seen = std::collections::HashSet::new();
    for name in ["delivery5", "collab3", "vrp10"] {
        let p = root().join(format!("scenarios/{name}.toml"));
        let sc = parse_scenario(name, &std::fs::read_to_string(p).unwrap()).unwrap();
        for (which, text) in [
            ("axis", sim::axis_spec(&sc).model_text()),
            ("mission", sim::mission_model(&sc)),
        ] {
            if !seen.insert(text.clone()) {
                continue;
            }
            let syn = Synthesized::build(which, &text).unwrap();
            // The node walk is built in with DCS_COSIM_SWEEP=1 (else not found, skipped).
            let variants: Vec<_> = VARIANTS.iter().chain(&WALK_C).copied().collect();
            let (syn, rtls) = lower_variants(which, syn, &variants);
            let entries = native_entries(rtls.unwrap());
            let label = if which == "axis" {
                "axis".to_string()
            } else {
                format!("{name}_mission")
            };
            out.push(Subject {
                label,
                syn,
                entries,
            });
        }
    }
    out
}

fn per_tick(c: &mut Criterion) {
    let mut g = c.benchmark_group("tick");
    let ms = std::env::var("DCS_BENCH_MS")
        .ok()
        .and_then(|m| m.parse().ok())
        .unwrap_or(1000u64);
    g.sample_size(20)
        .warm_up_time(Duration::from_millis(ms.min(300)))
        .measurement_time(Duration::from_millis(ms));
    for s in subjects() {
        // Named by the comb design's mux count (= shared BDD nodes of the controller) and the
        // walk steps of a tick (sum of the controllable bits' BDD depths).
        let muxes = s
            .entries
            .iter()
            .find(|(_, e)| e.style == Style::Comb)
            .map(|(_, e)| e.muxes)
            .unwrap_or(s.syn.compiled.node_count() as u64);
        let id = format!(
            "{}_{}mux_{}steps",
            s.label,
            muxes,
            s.syn.compiled.walk_steps()
        );
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let assigns: Vec<Packed> = (0..VECTORS)
            .map(|_| {
                let bits: Vec<bool> = (0..s.syn.game.bits.len()).map(|_| rng.gen()).collect();
                Packed::from_bools(&bits)
            })
            .collect();
        let syn = &s.syn;
        g.bench_with_input(BenchmarkId::new(&id, "bdd"), &assigns, |b, v| {
            let mut k = 0;
            let mut a = v[0].clone();
            b.iter(|| {
                a.clone_from(&v[k % VECTORS]);
                syn.compiled.apply(&mut a);
                k += 1;
                black_box(&a);
            })
        });
        for (name, e) in &s.entries {
            let Some(mut inst) = e.instantiate() else {
                continue;
            };
            let ins: Vec<usize> = e
                .ports
                .iter()
                .filter(|p| !p.output)
                .map(|p| p.width)
                .collect();
            let codes: Vec<Vec<u64>> = (0..VECTORS)
                .map(|_| {
                    ins.iter()
                        .map(|w| rng.gen::<u64>() & if *w >= 64 { u64::MAX } else { (1 << w) - 1 })
                        .collect()
                })
                .collect();
            let mut out = vec![0u64; inst.outputs()];
            let seq = e.style == Style::Seq;
            g.bench_with_input(BenchmarkId::new(&id, name), &codes, |b, v| {
                let mut k = 0;
                b.iter(|| {
                    inst.eval(&v[k % VECTORS], &mut out);
                    if seq {
                        inst.tick(&mut out);
                    }
                    k += 1;
                    black_box(&out);
                })
            });
        }
    }
    g.finish();
}

fn closed_loop(c: &mut Criterion) {
    let mut g = c.benchmark_group("closed_loop");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3));
    let name = "delivery5";
    let p = root().join(format!("scenarios/{name}.toml"));
    let sc = parse_scenario(name, &std::fs::read_to_string(p).unwrap()).unwrap();
    for choice in [Choice::Bdd, Choice::C, Choice::Verilator] {
        let setup = Setup {
            controller: choice,
            lockstep: false,
            vcd: false,
        };
        let Ok((mut ctl, _)) = cosim::controllers(&sc, name, &setup) else {
            continue;
        };
        let opt = SimOptions::default();
        let ticks = simulate(&sc, &mut ctl, &opt, &mut |_| {}).ticks;
        g.throughput(Throughput::Elements(ticks));
        g.bench_function(BenchmarkId::new(name, choice.as_str()), |b| {
            b.iter(|| black_box(simulate(&sc, &mut ctl, &opt, &mut |_| {}).ticks))
        });
    }
    g.finish();
}

criterion_group!(benches, per_tick, closed_loop);
criterion_main!(benches);
