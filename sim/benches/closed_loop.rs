//! Closed-loop speed: the software axis controller alone, and whole missions (plant with
//! RK4 substeps plus every controller), reported per control tick.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use sim::{
    axis_spec, parse_scenario, simulate, AxisController, AxisMode, AxisState, Controllers,
    SimOptions,
};

fn scenario(name: &str) -> sim::Scenario {
    let path = format!("{}/../scenarios/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).expect("scenario");
    parse_scenario(&path, &text).expect("valid scenario")
}

fn bench(c: &mut Criterion) {
    let sc = scenario("delivery5");
    let mut axis = AxisController::new(axis_spec(&sc)).expect("axis controller");
    let mut a = axis.synthesized().assignment();
    let mut g = c.benchmark_group("axis_controller");
    g.throughput(Throughput::Elements(1000));
    g.bench_function("1000 ticks", |b| {
        b.iter(|| {
            let mut st = AxisState::default();
            let mut x = 3.0f64;
            let mut v = 0.0f64;
            for _ in 0..1000 {
                let r = axis.step(&mut st, x, v, AxisMode::Bdd, &mut a);
                // The double integrator the model abstracts, exactly.
                let acc = r.k as f64 * 0.5;
                x += v * 0.5 + acc * 0.125;
                v += acc * 0.5;
            }
            st
        })
    });
    g.finish();
    let mut g = c.benchmark_group("mission");
    g.sample_size(10);
    for name in ["delivery5", "collab3"] {
        let sc = scenario(name);
        let mut ctl = Controllers::new(&sc).expect("controllers");
        let ticks = simulate(&sc, &mut ctl, &SimOptions::default(), &mut |_| {}).ticks;
        g.throughput(Throughput::Elements(ticks));
        g.bench_function(name, |b| {
            b.iter(|| simulate(&sc, &mut ctl, &SimOptions::default(), &mut |_| {}).ticks)
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
