//! Lockstep: every implementation of one controller gets the same inputs every tick, and
//! their outputs must be bit-identical.
//!
//! * The *primary* implementation drives the loop. Combinational *lanes* are evaluated on a
//!   copy of the same assignment (state and inputs) and their controllable bits compared.
//!   When the primary is sequential, its register state after every tick is compared with
//!   the software step function of the state it started from.
//! * Sequential lanes run their own trajectory beside a software *shadow* (`Controller::apply`
//!   plus `Game::step_bits`, from the design's reset state): both get the loop's uncontrollable
//!   inputs every tick; controllable bits and register state must equal the shadow's.
//!
//! The first mismatch is recorded (tick, inputs, differing bits) and halts the run.

use sim::{ControllerImpl, SoftwareBdd, Synthesized};
use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};
use std::time::Instant;

/// One differing bit.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct BitDiff {
    /// Model variable.
    pub variable: String,
    /// Bit (0 = LSB).
    pub bit: usize,
    /// The reference's value.
    pub expected: bool,
    /// The implementation's value.
    pub got: bool,
}

/// The first mismatch of a run.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct Mismatch {
    /// Control tick of the closed loop.
    pub tick: u64,
    /// `axis` or `mission`.
    pub controller: String,
    /// Which evaluation within the tick (`uav 0 axis y`, or `manager`).
    pub instance: String,
    /// The implementation that differs.
    pub implementation: String,
    /// What it was compared with.
    pub reference: String,
    /// `controls` or `next state`.
    pub what: String,
    /// Every state and uncontrollable input variable with its code (as the implementations
    /// saw them).
    pub inputs: Vec<(String, i64)>,
    /// The differing bits.
    pub bits: Vec<BitDiff>,
}

impl std::fmt::Display for Mismatch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "lockstep mismatch at tick {} ({} controller, {}): {} {} differ from {}",
            self.tick,
            self.controller,
            self.instance,
            self.implementation,
            self.what,
            self.reference
        )?;
        let ins: Vec<String> = self
            .inputs
            .iter()
            .map(|(n, v)| format!("{n}={v}"))
            .collect();
        writeln!(f, "  inputs: {}", ins.join(" "))?;
        let bits: Vec<String> = self
            .bits
            .iter()
            .map(|b| {
                format!(
                    "{}[{}] expected {} got {}",
                    b.variable,
                    b.bit,
                    u8::from(b.expected),
                    u8::from(b.got)
                )
            })
            .collect();
        write!(f, "  differing bits: {}", bits.join(", "))
    }
}

/// What the lockstep runs of one `dcs sim` found, shared by the axis and mission lockstep.
#[derive(Clone, Debug, Default)]
pub struct Log {
    /// Mismatching evaluations (the run stops at the first one).
    pub mismatches: u64,
    /// The first mismatch.
    pub first: Option<Mismatch>,
    /// Nanoseconds spent in each implementation (timer overhead subtracted).
    pub ns: BTreeMap<String, f64>,
}

/// A shared handle on a [`Log`].
pub type SharedLog = Arc<Mutex<Log>>;

#[derive(Debug)]
struct Lane {
    imp: Box<dyn ControllerImpl>,
    name: String,
    ns: f64,
}

impl Lane {
    fn new(imp: Box<dyn ControllerImpl>) -> Self {
        Lane {
            name: imp.name(),
            imp,
            ns: 0.0,
        }
    }
}

/// The lockstep of one controller (see the module documentation).
#[derive(Debug)]
pub struct Lockstep {
    controller: String,
    per_tick: u64,
    primary: Lane,
    primary_seq: bool,
    comb: Vec<Lane>,
    seq: Vec<Lane>,
    shadow: Vec<bool>,
    reset_state: Vec<bool>,
    before: Vec<bool>,
    scratch: Vec<bool>,
    expect_next: Vec<bool>,
    calls: u64,
    overhead_ns: f64,
    halted: bool,
    log: SharedLog,
}

/// The cost of one `Instant` pair, to subtract from every timed call.
fn timer_overhead() -> f64 {
    let mut best = f64::MAX;
    for _ in 0..5 {
        let t = Instant::now();
        let mut acc = 0u128;
        for _ in 0..1000 {
            let s = Instant::now();
            acc += s.elapsed().as_nanos();
        }
        std::hint::black_box(acc);
        best = best.min(t.elapsed().as_nanos() as f64 / 1000.0);
    }
    best
}

impl Lockstep {
    /// A lockstep of `primary` with combinational `comb` lanes and sequential `seq` lanes.
    /// `controller` names it in reports, `per_tick` is the number of evaluations per loop
    /// tick (3 per UAV for the axis controller, 1 for the manager), `reset` the full
    /// assignment of the sequential designs' reset state. `primary_seq` says the primary
    /// keeps its own register state.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        controller: &str,
        per_tick: u64,
        primary: Box<dyn ControllerImpl>,
        primary_seq: bool,
        comb: Vec<Box<dyn ControllerImpl>>,
        seq: Vec<Box<dyn ControllerImpl>>,
        reset: Vec<bool>,
        log: SharedLog,
    ) -> Self {
        Lockstep {
            controller: controller.to_string(),
            per_tick: per_tick.max(1),
            primary: Lane::new(primary),
            primary_seq,
            comb: comb.into_iter().map(Lane::new).collect(),
            seq: seq.into_iter().map(Lane::new).collect(),
            shadow: reset.clone(),
            before: reset.clone(),
            scratch: reset.clone(),
            expect_next: reset.clone(),
            reset_state: reset,
            calls: 0,
            overhead_ns: timer_overhead(),
            halted: false,
            log,
        }
    }

    fn instance(&self) -> String {
        if self.controller == "axis" {
            let k = self.calls % self.per_tick;
            format!("uav {} axis {}", k / 3, ["x", "y", "z"][(k % 3) as usize])
        } else {
            "manager".into()
        }
    }

    fn record(
        &mut self,
        syn: &Synthesized,
        who: &str,
        reference: &str,
        what: &str,
        seen: &[bool],
        bits: Vec<BitDiff>,
    ) {
        let inputs = syn
            .game
            .signals
            .iter()
            .filter(|s| s.role != synth::BitRole::Control)
            .map(|s| (s.name.clone(), s.decode(seen)))
            .collect();
        let m = Mismatch {
            tick: self.calls / self.per_tick,
            controller: self.controller.clone(),
            instance: self.instance(),
            implementation: who.to_string(),
            reference: reference.to_string(),
            what: what.to_string(),
            inputs,
            bits,
        };
        self.halted = true;
        if let Ok(mut log) = self.log.lock() {
            log.mismatches += 1;
            if log.first.is_none() {
                log.first = Some(m);
            }
        }
    }

    fn flush_times(&mut self) {
        if let Ok(mut log) = self.log.lock() {
            for l in std::iter::once(&mut self.primary)
                .chain(self.comb.iter_mut())
                .chain(self.seq.iter_mut())
            {
                *log.ns.entry(l.name.clone()).or_default() += l.ns;
                l.ns = 0.0;
            }
        }
    }
}

/// The differing bits of `vars` between `want` and `got`.
fn diff(syn: &Synthesized, state: bool, want: &[bool], got: &[bool]) -> Vec<BitDiff> {
    let mut out = Vec::new();
    for s in &syn.game.signals {
        let is_state = s.role == synth::BitRole::State;
        let is_ctl = s.role == synth::BitRole::Control;
        if !(is_ctl || (state && is_state)) {
            continue;
        }
        for (i, v) in s.bits.iter().enumerate() {
            let (w, g) = (
                want.get(v.index()).copied().unwrap_or(false),
                got.get(v.index()).copied().unwrap_or(false),
            );
            if w != g {
                out.push(BitDiff {
                    variable: s.name.clone(),
                    bit: i,
                    expected: w,
                    got: g,
                });
            }
        }
    }
    out
}

impl ControllerImpl for Lockstep {
    fn name(&self) -> String {
        self.primary.name.clone()
    }

    fn reset(&mut self, syn: &Synthesized) {
        self.primary.imp.reset(syn);
        for l in self.comb.iter_mut().chain(self.seq.iter_mut()) {
            l.imp.reset(syn);
        }
        self.shadow.clone_from(&self.reset_state);
    }

    fn control(&mut self, syn: &Synthesized, a: &mut [bool]) {
        let oh = self.overhead_ns;
        self.before.clear();
        self.before.extend_from_slice(a);
        let t = Instant::now();
        self.primary.imp.control(syn, a);
        self.primary.ns += (t.elapsed().as_nanos() as f64 - oh).max(0.0);
        if !self.halted {
            // What the primary saw: the loop's inputs, and its own register state.
            let mut seen = std::mem::take(&mut self.before);
            if self.primary_seq {
                for l in &syn.game.latches {
                    let i = l.cur.index();
                    if let (Some(x), Some(y)) = (seen.get_mut(i), a.get(i)) {
                        *x = *y;
                    }
                }
            }
            for k in 0..self.comb.len() {
                self.scratch.clone_from(&seen);
                let t = Instant::now();
                self.comb[k].imp.control(syn, &mut self.scratch);
                self.comb[k].ns += (t.elapsed().as_nanos() as f64 - oh).max(0.0);
                let d = diff(syn, false, a, &self.scratch);
                if !d.is_empty() {
                    let (who, reference) = (self.comb[k].name.clone(), self.primary.name.clone());
                    self.record(syn, &who, &reference, "controls", &seen, d);
                    break;
                }
            }
            if !self.seq.is_empty() && !self.halted {
                // The shadow takes the loop's uncontrollable inputs.
                for v in &syn.game.inputs {
                    let i = v.index();
                    if let (Some(x), Some(y)) = (self.shadow.get_mut(i), seen.get(i)) {
                        *x = *y;
                    }
                }
                SoftwareBdd.control(syn, &mut self.shadow);
                for k in 0..self.seq.len() {
                    self.scratch.clone_from(&self.shadow);
                    let t = Instant::now();
                    self.seq[k].imp.control(syn, &mut self.scratch);
                    self.seq[k].ns += (t.elapsed().as_nanos() as f64 - oh).max(0.0);
                    let d = diff(syn, true, &self.shadow, &self.scratch);
                    if !d.is_empty() {
                        let shadow = self.shadow.clone();
                        let who = self.seq[k].name.clone();
                        self.record(
                            syn,
                            &who,
                            "bdd (software model)",
                            "controls or state",
                            &shadow,
                            d,
                        );
                        break;
                    }
                    let t = Instant::now();
                    self.seq[k].imp.advance(syn, &mut self.scratch);
                    self.seq[k].ns += (t.elapsed().as_nanos() as f64 - oh).max(0.0);
                    // Kept for the comparison after the shadow's own step.
                    if k == 0 {
                        self.expect_next.clone_from(&self.scratch);
                    } else if !self.halted {
                        let d = diff(syn, true, &self.expect_next, &self.scratch);
                        if !d.is_empty() {
                            let shadow = self.shadow.clone();
                            let who = self.seq[k].name.clone();
                            let reference = self.seq[0].name.clone();
                            self.record(syn, &who, &reference, "next state", &shadow, d);
                            break;
                        }
                    }
                }
                if !self.halted {
                    SoftwareBdd.advance(syn, &mut self.shadow);
                    let d = diff(syn, true, &self.shadow, &self.expect_next);
                    if !d.is_empty() {
                        let who = self.seq[0].name.clone();
                        let seen_shadow = self.shadow.clone();
                        self.record(
                            syn,
                            &who,
                            "bdd (software model)",
                            "next state",
                            &seen_shadow,
                            d,
                        );
                    }
                }
            }
            self.before = seen;
        }
        self.calls += 1;
        if self.calls % self.per_tick == 0 {
            self.flush_times();
        }
    }

    fn advance(&mut self, syn: &Synthesized, a: &mut [bool]) {
        if self.primary_seq && !self.halted {
            // The software step function from the state the primary started the tick in.
            self.expect_next.clear();
            self.expect_next.extend_from_slice(a);
            SoftwareBdd.advance(syn, &mut self.expect_next);
        }
        let t = Instant::now();
        self.primary.imp.advance(syn, a);
        self.primary.ns += (t.elapsed().as_nanos() as f64 - self.overhead_ns).max(0.0);
        if self.primary_seq && !self.halted {
            let d = diff(syn, true, &self.expect_next, a);
            let d: Vec<BitDiff> = d
                .into_iter()
                .filter(|b| {
                    syn.signal(&b.variable)
                        .is_some_and(|s| s.role == synth::BitRole::State)
                })
                .collect();
            if !d.is_empty() {
                self.calls = self.calls.saturating_sub(1);
                let who = self.primary.name.clone();
                let before = self.before.clone();
                self.record(
                    syn,
                    &who,
                    "bdd (software step function)",
                    "next state",
                    &before,
                    d,
                );
                self.calls += 1;
            }
        }
        self.flush_times();
    }

    fn halted(&self) -> bool {
        self.halted
    }
}
