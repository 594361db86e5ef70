//! Shared by the hdl-gen AIGER tests: a deliberately plain AIGER simulator (gates evaluated
//! on demand in any order, latches from their reset values, uninitialized: 0) and the
//! berkeley-abc probe.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::HashMap;
use std::process::Command;
use synth::{Aig, LatchReset};

/// Per step of `inputs`: the output values, followed by the latches' next values when
/// `with_latches`.
pub fn run(aig: &Aig, inputs: &[Vec<bool>], with_latches: bool) -> Vec<Vec<bool>> {
    let gate: HashMap<u32, (u32, u32)> = aig
        .ands()
        .iter()
        .map(|g| (g.lhs / 2, (g.rhs0, g.rhs1)))
        .collect();
    let mut latch: Vec<bool> = aig
        .latches()
        .iter()
        .map(|l| l.reset == LatchReset::One)
        .collect();
    let mut trace = vec![];
    for ins in inputs {
        let mut val: HashMap<u32, bool> = HashMap::from([(0, false)]);
        for (x, v) in aig.inputs().iter().zip(ins) {
            val.insert(x.lit / 2, *v);
        }
        for (x, v) in aig.latches().iter().zip(&latch) {
            val.insert(x.lit / 2, *v);
        }
        fn eval(l: u32, val: &mut HashMap<u32, bool>, gate: &HashMap<u32, (u32, u32)>) -> bool {
            if let Some(v) = val.get(&(l / 2)) {
                return v ^ (l & 1 == 1);
            }
            let (a, b) = gate[&(l / 2)];
            let v = eval(a, val, gate) && eval(b, val, gate);
            val.insert(l / 2, v);
            v ^ (l & 1 == 1)
        }
        let mut row: Vec<bool> = aig
            .outputs()
            .iter()
            .map(|o| eval(o.lit, &mut val, &gate))
            .collect();
        latch = aig
            .latches()
            .iter()
            .map(|l| eval(l.next, &mut val, &gate))
            .collect();
        if with_latches {
            row.extend(&latch);
        }
        trace.push(row);
    }
    trace
}

/// Whether `a` and `b` give the same runs on 20 seeded random input sequences of `steps`
/// steps (outputs, and latches when `with_latches`).
pub fn same_runs(a: &Aig, b: &Aig, seed: u64, steps: usize, with_latches: bool) -> bool {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..20).all(|_| {
        let ins: Vec<Vec<bool>> = (0..steps)
            .map(|_| (0..a.inputs().len()).map(|_| rng.gen_bool(0.5)).collect())
            .collect();
        run(a, &ins, with_latches) == run(b, &ins, with_latches)
    })
}

/// Whether berkeley-abc is on the PATH; a missing ABC fails under `DCS_REQUIRE_TOOLS`.
pub fn have_abc() -> bool {
    have("berkeley-abc")
}

/// Whether `tool` is on the PATH; with `DCS_REQUIRE_TOOLS` set (as `make test` does) a
/// missing tool fails the test instead of skipping it.
pub fn have(tool: &str) -> bool {
    let ok = Command::new("sh")
        .arg("-c")
        .arg(format!("command -v {tool}"))
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok {
        assert!(
            std::env::var_os("DCS_REQUIRE_TOOLS").is_none(),
            "{tool} is required (DCS_REQUIRE_TOOLS is set)"
        );
        eprintln!("note: {tool} not found, skipping what needs it");
    }
    ok
}
