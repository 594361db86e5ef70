//! The flattened lowering (`hdlgen --flatten`): no mux selects on a controller bit, and an
//! interpreter of the netlist reproduces every reference vector of the software controller
//! (exhaustive for `comb` designs of at most 16 stimulus bits, else corners plus 11,000 closed-loop
//! and random vectors; 10,000 cycles with resets and
//! disabled ticks for `seq`). The chained lowering is run through the same interpreter, so a
//! wrong interpreter cannot make both pass by accident.

use hdl_gen::{
    compose_next, flatten, load, lower, lower_with, pick_reset, testbench, Design, Limits,
    Lowering, MuxOrder, Net, Netlist, PortRole, Style, Vectors,
};
use std::path::Path;
use synth::Engine;

fn model(rel: &str) -> Design {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join(rel);
    load(&p, &Limits::default()).expect("loads")
}

fn netlist(d: &Design, style: Style, lowering: Lowering) -> Netlist {
    netlist_in(d, style, lowering, MuxOrder::Model)
}

fn netlist_in(d: &Design, style: Style, lowering: Lowering, order: MuxOrder) -> Netlist {
    let reset = match style {
        Style::Comb => Vec::new(),
        Style::Seq => pick_reset(&d.game, Some(&d.winning)).expect("an initial state"),
    };
    if lowering == Lowering::Chained {
        if order == MuxOrder::Model {
            return lower(&d.game, &d.controller, style, &reset, &[]).expect("lowers");
        }
        return lower_with(&d.game, &d.controller, style, &reset, &[], None, order)
            .expect("lowers");
    }
    let ctl = flatten(&d.game, &d.controller).expect("flattens");
    let next = (lowering == Lowering::Direct && style == Style::Seq)
        .then(|| compose_next(&d.game, &ctl).expect("composes"));
    lower_with(&d.game, &ctl, style, &reset, &[], next.as_deref(), order).expect("lowers")
}

/// Port values, one bool per bit, indexed like `nl.ports`.
type Bits = Vec<Vec<bool>>;

fn value(net: Net, bits: &Bits, mux: &[bool]) -> bool {
    match net {
        Net::Const(b) => b,
        Net::Bit(r) => bits[r.port][r.bit],
        Net::Mux(i) => mux[i],
    }
}

/// Evaluate the controller outputs and the next-state values (seq) of `nl` in place: muxes in
/// order, each controller bit as soon as its `after` prefix is computed. Returns the
/// next-state bits, per state port.
fn eval(nl: &Netlist, bits: &mut Bits) -> Bits {
    let mut mux = vec![false; nl.muxes.len()];
    let mut k = 0;
    for i in 0..=nl.muxes.len() {
        while let Some(a) = nl.controls.get(k).filter(|a| a.after <= i) {
            bits[a.bit.port][a.bit.bit] = value(a.net, bits, &mux);
            k += 1;
        }
        if let Some(m) = nl.muxes.get(i) {
            let s = bits[m.sel.port][m.sel.bit];
            mux[i] = value(if s { m.hi } else { m.lo }, bits, &mux);
        }
    }
    let mut next: Bits = nl.ports.iter().map(|p| vec![false; p.width]).collect();
    for a in &nl.next {
        next[a.bit.port][a.bit.bit] = value(a.net, bits, &mux);
    }
    next
}

/// Replay the reference vectors on the netlist; returns the number of rows checked.
fn replay(nl: &Netlist, v: &Vectors) -> usize {
    let mut bits: Bits = nl.ports.iter().map(|p| vec![false; p.width]).collect();
    let state: Vec<usize> = nl.ports_of(PortRole::State).map(|(i, _)| i).collect();
    let reset_state = |bits: &mut Bits| {
        for (i, r) in state.iter().zip(&nl.reset) {
            bits[*i].clone_from(r);
        }
    };
    if nl.style == Style::Seq {
        reset_state(&mut bits);
    }
    for (row_no, row) in v.rows.iter().enumerate() {
        let mut expected: Vec<(usize, usize, bool)> = Vec::new();
        let (mut rst, mut tick) = (false, false);
        let mut head = 0;
        for f in &v.fields {
            let slice = &row[f.lsb..f.lsb + f.width];
            match f.port {
                None => {
                    if head == 0 {
                        rst = slice[0];
                    } else {
                        tick = slice[0];
                    }
                    head += 1;
                }
                Some(p) if f.expected => {
                    expected.extend(slice.iter().enumerate().map(|(b, x)| (p, b, *x)));
                }
                Some(p) => bits[p].copy_from_slice(slice),
            }
        }
        let next = eval(nl, &mut bits);
        for (p, b, x) in expected {
            assert_eq!(
                bits[p][b], x,
                "vector {row_no}: bit {b} of `{}` is {} in the netlist, {x} in software",
                nl.ports[p].name, bits[p][b]
            );
        }
        if nl.style == Style::Seq {
            if rst {
                reset_state(&mut bits);
            } else if tick {
                for &i in &state {
                    bits[i].clone_from(&next[i]);
                }
            }
        }
    }
    v.rows.len()
}

fn check(rel: &str, style: Style) {
    let d = model(rel);
    let v = testbench(&d, &netlist(&d, style, Lowering::Chained)).expect("vectors");
    // Comb designs of at most 16 stimulus bits get every input combination; larger ones
    // (uav_altitude: 22 bits) the corner cases, 1,000 closed-loop and 10,000 random vectors.
    let stimulus = d.game.latches.len() + d.game.inputs.len();
    assert!(
        style == Style::Seq || v.exhaustive || (stimulus > 16 && v.rows.len() >= 10_000),
        "{rel}: {} vectors for {stimulus} stimulus bits, exhaustive {}",
        v.rows.len(),
        v.exhaustive
    );
    for (lowering, order) in [Lowering::Chained, Lowering::Flat, Lowering::Direct]
        .into_iter()
        .flat_map(|l| [(l, MuxOrder::Model), (l, MuxOrder::Sifted)])
    {
        let nl = netlist_in(&d, style, lowering, order);
        if order == MuxOrder::Sifted {
            // The sifted order never lowers to more muxes than the synthesis order.
            let model = netlist_in(&d, style, lowering, MuxOrder::Model);
            assert!(
                nl.muxes.len() <= model.muxes.len(),
                "{rel}: sifted {} muxes, model order {}",
                nl.muxes.len(),
                model.muxes.len()
            );
        }
        if lowering == Lowering::Direct {
            // Nothing reads a controller bit: the next-state logic is a function of the
            // state and inputs alone.
            for (i, m) in nl.muxes.iter().enumerate() {
                assert_ne!(
                    nl.ports[m.sel.port].role,
                    PortRole::Control,
                    "{rel}: mux {i} of the direct netlist selects on a controller bit"
                );
            }
            for a in &nl.next {
                assert!(
                    !matches!(a.net, Net::Bit(b) if nl.ports[b.port].role == PortRole::Control),
                    "{rel}: a next-state bit is a controller bit"
                );
            }
        }
        if lowering == Lowering::Flat {
            // The controller cones come first; the next-state logic (seq) still reads the
            // controller outputs, once.
            let cone = nl.controls.last().map_or(0, |a| a.after);
            for (i, m) in nl.muxes.iter().enumerate().take(cone) {
                assert_ne!(
                    nl.ports[m.sel.port].role,
                    PortRole::Control,
                    "{rel}: mux {i} of the flattened netlist selects on a controller bit"
                );
            }
        }
        let n = replay(&nl, &v);
        assert!(n >= 64, "{rel}: only {n} vectors");
    }
}

#[test]
fn flattened_comb_matches_software_on_every_input() {
    check("tests/models/reserved.ctrln", Style::Comb);
    check("../models/uav_altitude.ctrln", Style::Comb);
    check("../models/uav_mutex.ctrln", Style::Comb);
}

#[test]
fn flattened_seq_matches_software_cycle_by_cycle() {
    check("tests/models/reserved.ctrln", Style::Seq);
    check("../models/uav_altitude.ctrln", Style::Seq);
}

#[test]
fn flattened_functions_read_no_controller_bit() {
    let d = model("../models/uav_mutex.ctrln");
    let e = &d.game.engine;
    let ctl: Vec<_> = d.controller.funcs.iter().map(|(v, _)| *v).collect();
    let chained_reads = d
        .controller
        .funcs
        .iter()
        .any(|(_, f)| e.support(f).iter().any(|v| ctl.contains(v)));
    assert!(chained_reads, "uav_mutex should have a chain to remove");
    let flat = flatten(&d.game, &d.controller).expect("flattens");
    for (v, g) in &flat.funcs {
        let s = e.support(g);
        assert!(
            s.iter().all(|x| !ctl.contains(x)),
            "flattened function of {v:?} reads a controller bit"
        );
    }
}

#[test]
fn replay_catches_a_swapped_mux() {
    let d = model("../models/uav_altitude.ctrln");
    let v = testbench(&d, &netlist(&d, Style::Comb, Lowering::Chained)).expect("vectors");
    let nl = netlist_in(&d, Style::Comb, Lowering::Flat, MuxOrder::Sifted);
    for i in [0, nl.muxes.len() - 1] {
        let mut bad = nl.clone();
        let m = &mut bad.muxes[i];
        std::mem::swap(&mut m.lo, &mut m.hi);
        let caught = std::panic::catch_unwind(|| replay(&bad, &v));
        assert!(caught.is_err(), "swapping mux {i} went unnoticed");
    }
}
