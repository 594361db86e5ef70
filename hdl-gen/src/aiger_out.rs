//! The AIGER target.
//!
//! * For an AIGER game: the SYNTCOMP output format — the specification circuit with every
//!   controllable input replaced by the controller's logic; the uncontrollable inputs, the
//!   latches (with their resets) and the one error output stay.
//!   Invariant constraints of the game are folded into the error output (one extra latch).
//! * For any other model: the controlled system — uncontrollable input bits as inputs, state
//!   bits as latches, and one output that is 1 exactly when an admissible input (the model's
//!   assumption holds, and has held so far) meets a state where an invariant or a range
//!   obligation is violated. With one initial state the latches start in it; with several,
//!   extra inputs pick any initial state in the first step (see `controlled_system`).
//!
//! Gates are built with structural hashing and constant folding; a BDD node becomes one mux
//! (at most three AND gates).

use crate::backend::{OutFile, Output};
use crate::load::Design;
use crate::netlist::{flatten, lower, pick_reset, BitRef, Net, Netlist, PortRole, Step, Style};
use crate::GenError;
use std::collections::HashMap;
use std::fmt::Write;
use synth::{Aig, Biodivine, Controller, Engine, LatchReset};

/// An AIG under construction: literals are `2 * var + negated`, 0/1 the constants.
struct Builder {
    next_var: u32,
    ands: Vec<(u32, u32, u32)>,
    strash: HashMap<(u32, u32), u32>,
}

impl Builder {
    fn new(first_gate_var: u32) -> Self {
        Builder {
            next_var: first_gate_var,
            ands: Vec::new(),
            strash: HashMap::new(),
        }
    }

    fn and(&mut self, a: u32, b: u32) -> u32 {
        let (a, b) = if a > b { (a, b) } else { (b, a) };
        if b == 0 || a == (b ^ 1) {
            return 0;
        }
        if b == 1 || a == b {
            return a;
        }
        if let Some(l) = self.strash.get(&(a, b)) {
            return *l;
        }
        let lit = 2 * self.next_var;
        self.next_var += 1;
        self.ands.push((lit, a, b));
        self.strash.insert((a, b), lit);
        lit
    }

    fn or(&mut self, a: u32, b: u32) -> u32 {
        self.and(a ^ 1, b ^ 1) ^ 1
    }

    fn mux(&mut self, s: u32, hi: u32, lo: u32) -> u32 {
        if hi == lo {
            return hi;
        }
        let t = self.and(s, hi);
        let e = self.and(s ^ 1, lo);
        self.or(t, e)
    }
}

/// Literals of every mux and controller bit of a netlist, given the literal of each
/// non-control port bit.
fn lower_nets(
    nl: &Netlist,
    b: &mut Builder,
    leaf: &dyn Fn(BitRef) -> Option<u32>,
) -> Result<(Vec<u32>, HashMap<BitRef, u32>), GenError> {
    let mut mux_lit: Vec<u32> = Vec::with_capacity(nl.muxes.len());
    let mut ctl: HashMap<BitRef, u32> = HashMap::new();
    let lit = |n: Net, mux_lit: &[u32], ctl: &HashMap<BitRef, u32>| -> Result<u32, GenError> {
        match n {
            Net::Const(v) => Ok(u32::from(v)),
            Net::Mux(i) => mux_lit.get(i).copied().ok_or(GenError::Dag),
            Net::Bit(r) => ctl
                .get(&r)
                .copied()
                .or_else(|| leaf(r))
                .ok_or(GenError::Dag),
        }
    };
    for step in nl.schedule() {
        match step {
            Step::Control(a) => {
                let l = lit(a.net, &mux_lit, &ctl)?;
                ctl.insert(a.bit, l);
            }
            Step::Mux(_, m) => {
                let s = lit(Net::Bit(m.sel), &mux_lit, &ctl)?;
                let hi = lit(m.hi, &mux_lit, &ctl)?;
                let lo = lit(m.lo, &mux_lit, &ctl)?;
                let l = b.mux(s, hi, lo);
                mux_lit.push(l);
            }
        }
    }
    Ok((mux_lit, ctl))
}

fn net_lit(
    n: Net,
    mux_lit: &[u32],
    ctl: &HashMap<BitRef, u32>,
    leaf: &dyn Fn(BitRef) -> Option<u32>,
) -> Result<u32, GenError> {
    match n {
        Net::Const(v) => Ok(u32::from(v)),
        Net::Mux(i) => mux_lit.get(i).copied().ok_or(GenError::Dag),
        Net::Bit(r) => ctl
            .get(&r)
            .copied()
            .or_else(|| leaf(r))
            .ok_or(GenError::Dag),
    }
}

struct Circuit {
    inputs: Vec<(u32, String)>,
    latches: Vec<(u32, u32, LatchReset, String)>,
    output: (u32, String),
    ands: Vec<(u32, u32, u32)>,
    max_var: u32,
    comment: String,
}

fn write(c: &Circuit) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "aag {} {} {} 1 {}",
        c.max_var,
        c.inputs.len(),
        c.latches.len(),
        c.ands.len()
    );
    for (l, _) in &c.inputs {
        let _ = writeln!(s, "{l}");
    }
    for (l, n, r, _) in &c.latches {
        match r {
            LatchReset::Zero => {
                let _ = writeln!(s, "{l} {n}");
            }
            LatchReset::One => {
                let _ = writeln!(s, "{l} {n} 1");
            }
            LatchReset::Uninitialized => {
                let _ = writeln!(s, "{l} {n} {l}");
            }
        }
    }
    let _ = writeln!(s, "{}", c.output.0);
    for (a, b0, b1) in &c.ands {
        let _ = writeln!(s, "{a} {b0} {b1}");
    }
    for (k, (_, n)) in c.inputs.iter().enumerate() {
        let _ = writeln!(s, "i{k} {n}");
    }
    for (k, (_, _, _, n)) in c.latches.iter().enumerate() {
        let _ = writeln!(s, "l{k} {n}");
    }
    let _ = writeln!(s, "o0 {}", c.output.1);
    s.push_str("c\n");
    s.push_str(&c.comment);
    s
}

/// Generate the AIGER output of a design.
///
/// The circuit is built twice, from the triangulated controller and from its flattened form
/// ([`flatten`]), and the one with fewer AND gates is written (both compute the same
/// controller; the report names the choice).
pub fn generate(design: &Design) -> Result<Output, GenError> {
    let flat = flatten(&design.game, &design.controller)?;
    let mut best: Option<(usize, Output)> = None;
    for (ctl, how) in [(&design.controller, "chained"), (&flat, "flattened")] {
        let (ands, mut out) = match &design.aig {
            Some(aig) => game_circuit(design, aig, ctl)?,
            None => controlled_system(design, ctl)?,
        };
        if let Some(line) = out.report.first_mut() {
            line.push_str(&format!(", {how} controller"));
        }
        if best.as_ref().is_none_or(|(n, _)| ands < *n) {
            best = Some((ands, out));
        }
    }
    best.map(|(_, o)| o).ok_or(GenError::Dag)
}

/// SYNTCOMP output format for an AIGER game.
fn game_circuit(
    design: &Design,
    aig: &Aig,
    controller: &Controller<Biodivine>,
) -> Result<(usize, Output), GenError> {
    let game = &design.game;
    let nl = lower(game, controller, Style::Comb, &[], &[])?;
    let n_in = aig.inputs().len();
    let n_latch = aig.latches().len();
    if game.signals.len() != n_in + n_latch {
        return Err(GenError::Layout(
            "AIGER game signals do not match the circuit".into(),
        ));
    }
    // New numbering: uncontrollable inputs, then latches, then gates.
    let mut var_map: HashMap<u32, u32> = HashMap::new(); // old var -> new literal
    let mut inputs = Vec::new();
    let mut next_var = 1u32;
    for (i, x) in aig.inputs().iter().enumerate() {
        if !aig.is_controllable(i) {
            var_map.insert(x.lit / 2, 2 * next_var);
            inputs.push((2 * next_var, aig.input_name(i)));
            next_var += 1;
        }
    }
    let mut latch_lits = Vec::new();
    for (l, x) in aig.latches().iter().enumerate() {
        var_map.insert(x.lit / 2, 2 * next_var);
        latch_lits.push((2 * next_var, x, aig.latch_name(l)));
        next_var += 1;
    }
    let mut b = Builder::new(next_var);
    // Leaves of the controller netlist: port -> signal -> AIG input/latch.
    let leaf = |r: BitRef| -> Option<u32> {
        let p = nl.ports.get(r.port)?;
        let old = if p.signal < n_in {
            aig.inputs().get(p.signal)?.lit
        } else {
            aig.latches().get(p.signal - n_in)?.lit
        };
        var_map.get(&(old / 2)).copied()
    };
    let (mux_lit, ctl) = lower_nets(&nl, &mut b, &leaf)?;
    let controller_gates = b.ands.len();
    for (r, l) in &ctl {
        let p = nl.ports.get(r.port).ok_or(GenError::Dag)?;
        let x = aig.inputs().get(p.signal).ok_or(GenError::Dag)?;
        var_map.insert(x.lit / 2, *l);
    }
    let _ = mux_lit;
    // The original gates, in dependency order (iteratively).
    let gate_of: HashMap<u32, (u32, u32)> = aig
        .ands()
        .iter()
        .map(|g| (g.lhs / 2, (g.rhs0, g.rhs1)))
        .collect();
    let map_lit =
        |lit: u32, b: &mut Builder, var_map: &mut HashMap<u32, u32>| -> Result<u32, GenError> {
            let mut stack = vec![lit / 2];
            while let Some(v) = stack.last().copied() {
                if v == 0 || var_map.contains_key(&v) {
                    stack.pop();
                    continue;
                }
                let (r0, r1) = *gate_of.get(&v).ok_or(GenError::Dag)?;
                let ready = |x: u32| x / 2 == 0 || var_map.contains_key(&(x / 2));
                if ready(r0) && ready(r1) {
                    let m = |x: u32| -> u32 {
                        if x / 2 == 0 {
                            x
                        } else {
                            var_map.get(&(x / 2)).copied().unwrap_or(0) ^ (x & 1)
                        }
                    };
                    let l = b.and(m(r0), m(r1));
                    var_map.insert(v, l);
                    stack.pop();
                } else {
                    if !ready(r0) {
                        stack.push(r0 / 2);
                    }
                    if !ready(r1) {
                        stack.push(r1 / 2);
                    }
                }
            }
            Ok(if lit / 2 == 0 {
                lit
            } else {
                var_map.get(&(lit / 2)).copied().unwrap_or(0) ^ (lit & 1)
            })
        };
    let (error, error_name) = aig.error_literal()?;
    let mut out_lit = map_lit(error, &mut b, &mut var_map)?;
    let mut latches = Vec::new();
    for (lit, x, name) in &latch_lits {
        let n = map_lit(x.next, &mut b, &mut var_map)?;
        latches.push((*lit, n, x.reset, name.clone()));
    }
    // Invariant constraints (AIGER 1.9 `C`) are folded into the error output, as the
    // SYNTCOMP tools do (yosys' AIGER reader and ABC's `pdr` do not keep a `C` section): the
    // error counts only while every constraint has held so far, tracked by one extra latch.
    if !aig.constraints().is_empty() {
        let mut held = 1u32;
        for c in aig.constraints() {
            let l = map_lit(c.lit, &mut b, &mut var_map)?;
            held = b.and(held, l);
        }
        let failed = 2 * b.next_var;
        b.next_var += 1;
        let now = b.and(out_lit, held);
        out_lit = b.and(now, failed ^ 1);
        let next = b.or(failed, held ^ 1);
        latches.push((
            failed,
            next,
            LatchReset::Zero,
            "dcs_constraint_failed".into(),
        ));
    }
    let total = b.ands.len();
    let c = Circuit {
        max_var: b.next_var - 1,
        inputs,
        latches,
        output: (out_lit, error_name),
        ands: b.ands,
        comment: format!(
            "synthesized by dcsflow hdlgen from {}: {} AND gates ({} in the controller)\n",
            design.path, total, controller_gates
        ),
    };
    let text = write(&c);
    let name = format!("{}.aag", crate::design_name(&game.name, Style::Comb));
    Ok((
        total,
        Output {
            files: vec![OutFile { name, text }],
            testbench: Vec::new(),
            report: vec![format!(
                "AND gates: {total} (controller {controller_gates}, {} muxes)",
                nl.muxes.len()
            )],
        },
    ))
}

/// The controlled system of a model, with "invariant violated" as the output.
fn controlled_system(
    design: &Design,
    controller: &Controller<Biodivine>,
) -> Result<(usize, Output), GenError> {
    let game = &design.game;
    let e = &game.engine;
    let reset = pick_reset(game, Some(&design.winning))
        .ok_or_else(|| GenError::NoInitialState(design.path.clone()))?;
    let safe = game.safe_all()?;
    // One initial state: the latches start in it. Several: see `pick` below.
    let single = e.implies(&game.init, &e.cube(&reset)?)?;
    let mut extra = vec![
        ("assume".to_string(), game.assume.clone()),
        ("safe".to_string(), safe),
    ];
    if !single {
        extra.push(("init".to_string(), game.init.clone()));
    }
    let nl = lower(game, controller, Style::Seq, &reset, &extra)?;
    let mut inputs = Vec::new();
    let mut bit_lit: HashMap<BitRef, u32> = HashMap::new();
    let mut next_var = 1u32;
    for (i, p) in nl.ports_of(PortRole::Input) {
        for bit in 0..p.width {
            bit_lit.insert(BitRef { port: i, bit }, 2 * next_var);
            inputs.push((2 * next_var, format!("{}[{bit}]", p.name)));
            next_var += 1;
        }
    }
    // Several initial states: one extra input per state bit picks the initial state in the
    // first step (`dcs_running` = 0), when the state bits read these inputs instead of the
    // latches; the output then only counts on runs whose picked state satisfies `!initial`
    // (`dcs_init_ok`). So every initial state is checked, without AIGER 1.9 uninitialized
    // latches or constraints (which yosys' reader and ABC's `pdr` do not keep).
    let mut pick: Vec<(BitRef, u32)> = Vec::new();
    if !single {
        for (i, p) in nl.ports_of(PortRole::State) {
            for bit in 0..p.width {
                pick.push((BitRef { port: i, bit }, 2 * next_var));
                inputs.push((2 * next_var, format!("dcs_initial_{}[{bit}]", p.name)));
                next_var += 1;
            }
        }
    }
    let mut latch_of = Vec::new();
    for (k, (i, p)) in nl.ports_of(PortRole::State).enumerate() {
        for bit in 0..p.width {
            bit_lit.insert(BitRef { port: i, bit }, 2 * next_var);
            let r = nl
                .reset
                .get(k)
                .and_then(|v| v.get(bit))
                .copied()
                .unwrap_or(false);
            latch_of.push((
                BitRef { port: i, bit },
                2 * next_var,
                r,
                format!("{}[{bit}]", p.name),
            ));
            next_var += 1;
        }
    }
    let constant_assume = e.is_const(&game.assume, true);
    let env_bad = if constant_assume {
        None
    } else {
        let l = 2 * next_var;
        next_var += 1;
        Some(l)
    };
    let (running, init_ok) = if single {
        (None, None)
    } else {
        next_var += 2;
        (Some(2 * (next_var - 2)), Some(2 * (next_var - 1)))
    };
    let mut b = Builder::new(next_var);
    if let Some(run) = running {
        // The state the logic reads: the latch once running, the picked state before.
        for (r, l) in &pick {
            if let Some(q) = bit_lit.get_mut(r) {
                *q = b.mux(run, *q, *l);
            }
        }
    }
    let pick_gates = b.ands.len();
    let leaf = |r: BitRef| bit_lit.get(&r).copied();
    let (mux_lit, ctl) = lower_nets(&nl, &mut b, &leaf)?;
    let controller_gates = b.ands.len() - pick_gates;
    let get = |name: &str| nl.extra.iter().find(|(n, _)| n == name).map(|(_, n)| *n);
    let assume = net_lit(get("assume").ok_or(GenError::Dag)?, &mux_lit, &ctl, &leaf)?;
    let safe = net_lit(get("safe").ok_or(GenError::Dag)?, &mux_lit, &ctl, &leaf)?;
    let mut latches = Vec::new();
    let mut valid = 1u32;
    if let (Some(run), Some(ok)) = (running, init_ok) {
        let init = net_lit(get("init").ok_or(GenError::Dag)?, &mux_lit, &ctl, &leaf)?;
        valid = b.mux(run, ok, init);
        latches.push((run, 1, LatchReset::Zero, "dcs_running".into()));
        latches.push((ok, valid, LatchReset::Zero, "dcs_init_ok".into()));
    }
    for (r, lit, init, name) in &latch_of {
        let a = nl.next.iter().find(|a| a.bit == *r).ok_or(GenError::Dag)?;
        let n = net_lit(a.net, &mux_lit, &ctl, &leaf)?;
        let reset = if *init {
            LatchReset::One
        } else {
            LatchReset::Zero
        };
        latches.push((*lit, n, reset, name.clone()));
    }
    let bad = b.and(assume, safe ^ 1);
    let violated = b.and(bad, valid);
    let out = match env_bad {
        Some(l) => {
            let o = b.and(violated, l ^ 1);
            // The assumption failed once: the environment left its contract, stop reporting.
            let n = b.or(l, assume ^ 1);
            latches.push((l, n, LatchReset::Zero, "dcs_assumption_failed".into()));
            o
        }
        None => violated,
    };
    let total = b.ands.len();
    let c = Circuit {
        max_var: b.next_var - 1,
        inputs,
        latches,
        output: (out, "invariant_violated".into()),
        ands: b.ands,
        comment: format!(
            "controlled system generated by dcsflow hdlgen from {}: {} AND gates ({} in the controller)\n",
            design.path, total, controller_gates
        ),
    };
    let name = format!("{}.aag", crate::design_name(&game.name, Style::Seq));
    Ok((
        total,
        Output {
            files: vec![OutFile {
                name,
                text: write(&c),
            }],
            testbench: Vec::new(),
            report: vec![format!(
                "AND gates: {total} (controller {controller_gates}, {} muxes)",
                nl.muxes.len()
            )],
        },
    ))
}
