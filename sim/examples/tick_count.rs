//! The software controller's tick without criterion, for instruction counts that machine
//! noise does not move: `valgrind --tool=callgrind --toggle-collect='*tick_loop*'
//! target/release/examples/tick_count MODEL.ctrln [TICKS]` synthesizes MODEL (as `dcs sim`
//! does, [`sim::Synthesized::build`]), then applies the compiled controller TICKS times
//! (default 100,000) to [`VECTORS`] seeded random assignments, and prints the ticks and the wall
//! ns per tick. Divide callgrind's instruction count by TICKS for instructions per tick.

use sim::Synthesized;
use std::time::Instant;
use synth::Packed;

/// Seeded assignments (xorshift64), one `Packed` per vector.
fn vectors(bits: usize, n: usize) -> Vec<Packed> {
    let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
    (0..n)
        .map(|_| {
            let v: Vec<bool> = (0..bits)
                .map(|_| {
                    x ^= x << 13;
                    x ^= x >> 7;
                    x ^= x << 17;
                    x & 1 == 1
                })
                .collect();
            Packed::from_bools(&v)
        })
        .collect()
}

#[inline(never)]
fn tick_loop(syn: &Synthesized, vs: &[Packed], ticks: usize) -> u64 {
    let mut a = vs[0].clone();
    let mut sink = 0u64;
    let first = synth::Var(0);
    for k in 0..ticks {
        a.clone_from(&vs[k & (VECTORS - 1)]);
        syn.compiled.apply(&mut a);
        sink = sink.wrapping_add(u64::from(a.get(first)));
    }
    sink
}

/// Seeded assignments cycled through (a power of two).
const VECTORS: usize = 1024;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let path = args.get(1).ok_or("usage: tick_count MODEL.ctrln [TICKS]")?;
    let ticks: usize = args.get(2).and_then(|t| t.parse().ok()).unwrap_or(100_000);
    let text = std::fs::read_to_string(path)?;
    let syn = Synthesized::build("model", &text).map_err(|e| format!("{e:?}"))?;
    let vs = vectors(syn.game.bits.len(), VECTORS);
    let t = Instant::now();
    let sink = tick_loop(&syn, &vs, ticks);
    let ns = t.elapsed().as_nanos() as f64 / ticks as f64;
    println!("{path}: {ticks} ticks, {ns:.1} ns per tick (wall), sink {sink}");
    Ok(())
}
