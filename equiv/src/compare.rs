//! The comparison: the read-back circuit as BDDs over the controller game's variables, against
//! the controller's (and, for `seq`, the game's) BDDs.

use crate::readback::{Hdl, ReadBack};
use crate::EquivError;
use hdl_gen::{flatten, generate, pick_reset, Design, GenError, Style};
use serde::{Deserialize, Serialize};
use std::collections::{HashMap, HashSet};
use synth::{aig_bdds, Biodivine, BitRole, Engine, Signal, Var};

type Bdd = <Biodivine as Engine>::Bdd;

/// The value of one port in a distinguishing input.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct PortValue {
    /// The port (as the RTL names it).
    pub port: String,
    /// The model variable it carries (none for the clocking inputs `dcs_rst`, `dcs_tick`).
    pub variable: Option<String>,
    /// Its bits, most significant first.
    pub bits: String,
    /// The value as the model shows it (`offset + code`, an enum name, `true`).
    pub value: String,
}

/// Which function a differing bit belongs to.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum DiffKind {
    /// A controller output.
    Control,
    /// A state output (it must show the register).
    State,
    /// A register's value after a clock edge with `dcs_tick` high.
    Next,
    /// A register's value after a clock edge with `dcs_tick` low (it must hold).
    Hold,
    /// A register's value after a clock edge with `dcs_rst` high.
    Reset,
}

impl DiffKind {
    fn describe(self) -> &'static str {
        match self {
            DiffKind::Control => "controller output",
            DiffKind::State => "state output",
            DiffKind::Next => "after a ticked clock edge",
            DiffKind::Hold => "after a clock edge without tick",
            DiffKind::Reset => "after a reset edge",
        }
    }
}

/// One output bit on which the RTL and the controller disagree.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct BitDiff {
    /// Which function.
    pub kind: DiffKind,
    /// The port.
    pub port: String,
    /// The bit (0 = least significant).
    pub bit: usize,
    /// The software controller's (or model's) value.
    pub expected: bool,
    /// The RTL's value.
    pub actual: bool,
}

impl std::fmt::Display for BitDiff {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{}[{}] ({}): controller {}, RTL {}",
            self.port,
            self.bit,
            self.kind.describe(),
            u8::from(self.expected),
            u8::from(self.actual)
        )
    }
}

/// Why a design is not equivalent.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct Mismatch {
    /// One line: the first difference found.
    pub reason: String,
    /// A distinguishing input (empty when the interface itself differs).
    pub input: Vec<PortValue>,
    /// Every output bit that differs on that input.
    pub diffs: Vec<BitDiff>,
}

/// The outcome of one check.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    /// The model file.
    pub model: String,
    /// The RTL file.
    pub rtl: String,
    /// Its language.
    pub hdl: Hdl,
    /// Comb or seq (seq when the RTL has registers or the seq clock port).
    pub style: Style,
    /// The design name hdlgen gives it.
    pub design: String,
    /// Registers (AIGER latches) in the read-back circuit.
    pub registers: usize,
    /// AND gates in the read-back circuit.
    pub and_gates: usize,
    /// Functions compared (per clocking case for `seq`).
    pub compared: usize,
    /// `None` when equivalent.
    pub mismatch: Option<Mismatch>,
    /// A table design (`hdlgen --verilog-lowering table`): what the sequential check
    /// explored (then `compared` is 0).
    pub explored: Option<crate::sequential::Explored>,
}

impl Report {
    /// Did every compared function agree?
    pub fn equivalent(&self) -> bool {
        self.mismatch.is_none()
    }
}

#[derive(Deserialize)]
struct MapFile {
    design: String,
    clock: Option<MapClock>,
    ports: Vec<MapPort>,
}

#[derive(Deserialize)]
struct MapClock {
    clock: String,
    reset: String,
    tick: String,
}

#[derive(Deserialize)]
struct MapPort {
    variable: String,
    port: String,
    direction: String,
    role: String,
    width: usize,
}

/// A port as hdlgen would name it for this model, with the game variables of its bits.
struct ExpPort {
    name: String,
    input: bool,
    role: BitRole,
    signal: usize,
    vars: Vec<Var>,
}

struct Expect {
    design: String,
    clock: Option<MapClock>,
    ports: Vec<ExpPort>,
}

/// The interface hdlgen gives this model: the port map of a freshly generated design.
fn expected(design: &Design, hdl: Hdl, style: Style) -> Result<Expect, EquivError> {
    let out = generate(design, hdl.target(), style, false)?;
    let text = out
        .files
        .iter()
        .find(|f| f.name.ends_with(".portmap.json"))
        .map(|f| f.text.as_str())
        .ok_or_else(|| GenError::Layout("hdlgen wrote no port map".into()))?;
    let map: MapFile = serde_json::from_str(text)?;
    let game = &design.game;
    let mut ports = Vec::new();
    for p in map.ports {
        let role = match p.role.as_str() {
            "state" => BitRole::State,
            "input" => BitRole::Input,
            _ => BitRole::Control,
        };
        let (signal, s) = game
            .signals
            .iter()
            .enumerate()
            .find(|(_, s)| s.name == p.variable && s.role == role)
            .ok_or_else(|| {
                GenError::Layout(format!(
                    "port map names an unknown variable `{}`",
                    p.variable
                ))
            })?;
        if s.bits.len() != p.width {
            return Err(GenError::Layout(format!("width of `{}` differs", p.variable)).into());
        }
        ports.push(ExpPort {
            name: p.port,
            input: p.direction == "in",
            role,
            signal,
            vars: s.bits.clone(),
        });
    }
    Ok(Expect {
        design: map.design,
        clock: map.clock,
        ports,
    })
}

/// What an AIGER input stands for.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub(crate) enum Leaf {
    Var(Var),
    Clock,
    Reset,
    Tick,
}

/// Port names with their bit sets, in order of first appearance.
fn groups(bits: &[crate::PortBit], key: &dyn Fn(&str) -> String) -> Vec<(String, Vec<usize>)> {
    let mut out: Vec<(String, Vec<usize>)> = Vec::new();
    for pb in bits {
        let k = key(&pb.port);
        match out.iter_mut().find(|(n, _)| *n == k) {
            Some((_, v)) => v.push(pb.bit),
            None => out.push((k, vec![pb.bit])),
        }
    }
    out
}

/// Compare the ports of the RTL with the expected interface (names and widths; not the
/// order, which yosys' AIGER output does not keep); a reason when they differ.
fn interface(
    expected: &[(String, usize)],
    actual: &[(String, Vec<usize>)],
    dir: &str,
) -> Option<String> {
    for (n, w) in expected {
        let Some((_, bits)) = actual.iter().find(|(a, _)| a == n) else {
            return Some(format!("the RTL has no {dir} port `{n}`"));
        };
        let mut b = bits.clone();
        b.sort_unstable();
        if b != (0..*w).collect::<Vec<_>>() {
            return Some(format!(
                "{dir} port `{n}` has {} bits, hdlgen gives it {w}",
                bits.len()
            ));
        }
    }
    if let Some((a, _)) = actual
        .iter()
        .find(|(a, _)| !expected.iter().any(|(n, _)| n == a))
    {
        return Some(format!("the RTL has an unexpected {dir} port `{a}`"));
    }
    None
}

fn port_value(port: &str, s: Option<&Signal>, vars: &[Var], a: &[bool]) -> PortValue {
    let bit = |v: &Var| a.get(v.index()).copied().unwrap_or(false);
    let bits: String = vars
        .iter()
        .rev()
        .map(|v| if bit(v) { '1' } else { '0' })
        .collect();
    let value = match s {
        Some(s) if vars.len() <= 62 => {
            let code: i64 = vars
                .iter()
                .enumerate()
                .filter(|(_, v)| bit(v))
                .map(|(i, _)| 1i64 << i)
                .sum();
            s.show(s.offset + code)
        }
        _ => bits.clone(),
    };
    PortValue {
        port: port.to_string(),
        variable: s.map(|s| s.name.clone()),
        bits,
        value,
    }
}

/// One function to compare.
struct Cmp {
    kind: DiffKind,
    port: String,
    bit: usize,
    expected: Bdd,
    actual: Bdd,
}

/// Prove or refute that the read-back circuit computes the design's controller (see the
/// crate documentation for what is compared).
pub fn check(design: &Design, rb: &ReadBack) -> Result<Report, EquivError> {
    let game = &design.game;
    let e = &game.engine;
    let aig = &rb.aig;
    let vhdl = rb.hdl == Hdl::Vhdl;
    let key = move |s: &str| {
        if vhdl {
            s.to_ascii_lowercase()
        } else {
            s.to_string()
        }
    };
    let clk = key(&format!("{}clk", hdl_gen::PREFIX));
    let seq = !aig.latches().is_empty() || rb.inputs.iter().any(|p| key(&p.port) == clk);
    let style = if seq { Style::Seq } else { Style::Comb };
    let mut exp = expected(design, rb.hdl, style)?;
    // A table design: sequential, and no controllable outputs at all (the latches carry
    // them); its registers are not the model's state, so it is checked by exploration.
    let table = {
        let got_out = groups(&rb.outputs, &key);
        let mut controls = exp.ports.iter().filter(|p| p.role == BitRole::Control);
        seq && controls.clone().next().is_some()
            && !controls.any(|p| got_out.iter().any(|(n, _)| *n == key(&p.name)))
    };
    if table {
        exp.ports.retain(|p| p.role != BitRole::Control);
    }
    let mut report = Report {
        model: design.path.clone(),
        rtl: rb.file.clone(),
        hdl: rb.hdl,
        style,
        design: exp.design.clone(),
        registers: aig.latches().len(),
        and_gates: aig.ands().len(),
        compared: 0,
        mismatch: None,
        explored: None,
    };
    let structural = |reason: String| Mismatch {
        reason,
        input: Vec::new(),
        diffs: Vec::new(),
    };

    // The interface: names, widths and directions of the ports.
    let mut want_in: Vec<(String, usize)> = Vec::new();
    if let (Style::Seq, Some(c)) = (style, &exp.clock) {
        for n in [&c.clock, &c.reset, &c.tick] {
            want_in.push((key(n), 1));
        }
    }
    let mut want_out: Vec<(String, usize)> = Vec::new();
    for p in &exp.ports {
        let slot = if p.input { &mut want_in } else { &mut want_out };
        slot.push((key(&p.name), p.vars.len()));
    }
    let got_in = groups(&rb.inputs, &key);
    let got_out = groups(&rb.outputs, &key);
    if let Some(r) =
        interface(&want_in, &got_in, "input").or_else(|| interface(&want_out, &got_out, "output"))
    {
        report.mismatch = Some(structural(r));
        return Ok(report);
    }

    // What every AIGER input stands for.
    let mut by_name: HashMap<(String, usize), Leaf> = HashMap::new();
    if let Some(c) = &exp.clock {
        by_name.insert((key(&c.clock), 0), Leaf::Clock);
        by_name.insert((key(&c.reset), 0), Leaf::Reset);
        by_name.insert((key(&c.tick), 0), Leaf::Tick);
    }
    let mut port_of: HashMap<String, &ExpPort> = HashMap::new();
    for p in &exp.ports {
        port_of.insert(key(&p.name), p);
        if p.input {
            for (b, v) in p.vars.iter().enumerate() {
                by_name.insert((key(&p.name), b), Leaf::Var(*v));
            }
        }
    }
    let mut leaves = Vec::with_capacity(rb.inputs.len());
    for pb in &rb.inputs {
        let l = by_name
            .get(&(key(&pb.port), pb.bit))
            .copied()
            .ok_or_else(|| GenError::Layout(format!("input {}[{}] unmapped", pb.port, pb.bit)))?;
        leaves.push(l);
    }

    if table {
        let outs: Vec<Option<Var>> = rb
            .outputs
            .iter()
            .map(|pb| {
                port_of
                    .get(&key(&pb.port))
                    .filter(|p| p.role == BitRole::State)
                    .and_then(|p| p.vars.get(pb.bit).copied())
            })
            .collect();
        match crate::sequential::explore(design, aig, &leaves, &outs)? {
            Ok(x) => report.explored = Some(x),
            Err(reason) => report.mismatch = Some(structural(reason)),
        }
        return Ok(report);
    }
    // Registers: each state output must show one register (possibly inverted).
    let mut latch_of: Vec<Option<(Var, bool)>> = vec![None; aig.latches().len()];
    if seq {
        for (o, pb) in rb.outputs.iter().enumerate() {
            let Some(p) = port_of.get(&key(&pb.port)) else {
                continue;
            };
            if p.role != BitRole::State {
                continue;
            }
            let Some(v) = p.vars.get(pb.bit).copied() else {
                continue;
            };
            let lit = aig.outputs().get(o).map_or(0, |s| s.lit);
            let Some(j) = aig.latches().iter().position(|l| l.lit == lit & !1) else {
                report.mismatch = Some(structural(format!(
                    "state output `{}[{}]` is not driven by a register",
                    pb.port, pb.bit
                )));
                return Ok(report);
            };
            if latch_of[j].is_some() {
                report.mismatch = Some(structural(format!(
                    "state output `{}[{}]` shows a register that another state bit shows too",
                    pb.port, pb.bit
                )));
                return Ok(report);
            }
            latch_of[j] = Some((v, lit & 1 == 1));
        }
        if latch_of.iter().any(Option::is_none) {
            report.mismatch = Some(structural(format!(
                "the RTL has {} registers, but its state outputs show only {}",
                latch_of.len(),
                latch_of.iter().filter(|l| l.is_some()).count()
            )));
            return Ok(report);
        }
    }
    // One engine with two more variables, below all of the game's, for the reset and tick
    // inputs: the circuit is built once, and each clocking case is a cofactor.
    let nv = game.bits.len() as u32;
    let big = Biodivine::new(nv + 2, *e.budget());
    let (rst_v, tick_v) = (Var(nv), Var(nv + 1));
    let latch_bdds: Vec<Bdd> = latch_of
        .iter()
        .map(|l| l.map_or_else(|| big.ff(), |(v, neg)| big.literal(v, !neg)))
        .collect();

    // Every output and next-state literal; no cone may read the clock as data.
    let mut roots: Vec<u32> = aig.outputs().iter().map(|s| s.lit).collect();
    roots.extend(aig.latches().iter().map(|l| l.next));
    let clock_vars: HashSet<u32> = aig
        .inputs()
        .iter()
        .zip(&leaves)
        .filter(|(_, l)| **l == Leaf::Clock)
        .map(|(i, _)| i.lit / 2)
        .collect();
    if !clock_vars.is_empty() && reads_any(aig, &roots, &clock_vars) {
        report.mismatch = Some(structural(
            "the design reads its clock input as data".to_string(),
        ));
        return Ok(report);
    }

    // The reference: the flattened controller, the next-state functions with the controller
    // substituted, and the reset state.
    let import = |f: &Bdd| -> Result<Bdd, EquivError> {
        let dag = e.to_dag(std::slice::from_ref(f));
        let root = *dag.roots.first().ok_or(GenError::Dag)?;
        Ok(big.import_dag(&dag, root)?)
    };
    let flat = flatten(game, &design.controller)?;
    let mut ctl: HashMap<Var, Bdd> = HashMap::new();
    for (v, f) in &flat.funcs {
        ctl.insert(*v, import(f)?);
    }
    let mut next: HashMap<Var, Bdd> = HashMap::new();
    let mut reset: HashMap<Var, bool> = HashMap::new();
    if seq {
        for l in &game.latches {
            next.insert(l.cur, import(&e.compose(&l.func, &flat.funcs)?)?);
        }
        let r = pick_reset(game, Some(&design.winning))
            .ok_or_else(|| GenError::NoInitialState(design.path.clone()))?;
        reset.extend(r);
    }

    let cases: &[(bool, bool)] = if seq {
        &[(false, true), (false, false), (true, false), (true, true)]
    } else {
        &[(false, false)]
    };
    let inputs: Vec<Bdd> = leaves
        .iter()
        .map(|l| match *l {
            Leaf::Var(v) => big.var(v),
            Leaf::Clock => big.ff(),
            Leaf::Reset => big.var(rst_v),
            Leaf::Tick => big.var(tick_v),
        })
        .collect();
    let all = aig_bdds(aig, &big, &inputs, &latch_bdds, &roots)?;
    for &(rst, tick) in cases {
        let fix = [(rst_v, rst), (tick_v, tick)];
        let vals: Vec<Bdd> = all.iter().map(|f| big.restrict(f, &fix)).collect();
        let mut cmps: Vec<Cmp> = Vec::new();
        for (o, pb) in rb.outputs.iter().enumerate() {
            let Some(p) = port_of.get(&key(&pb.port)) else {
                continue;
            };
            let Some(v) = p.vars.get(pb.bit).copied() else {
                continue;
            };
            let (kind, expected) = match p.role {
                BitRole::Control => (
                    DiffKind::Control,
                    ctl.get(&v)
                        .cloned()
                        .ok_or_else(|| GenError::Layout(format!("no function for {v}")))?,
                ),
                _ => (DiffKind::State, big.var(v)),
            };
            cmps.push(Cmp {
                kind,
                port: pb.port.clone(),
                bit: pb.bit,
                expected,
                actual: vals.get(o).cloned().unwrap_or_else(|| big.ff()),
            });
        }
        if seq {
            let n_out = rb.outputs.len();
            // Registers in the order of the state ports' bits, for readable reports.
            let mut regs: Vec<(usize, Var, bool)> = latch_of
                .iter()
                .enumerate()
                .filter_map(|(j, l)| l.map(|(v, n)| (j, v, n)))
                .collect();
            regs.sort_by_key(|(_, v, _)| *v);
            for (j, v, neg) in regs {
                let raw = vals.get(n_out + j).cloned().unwrap_or_else(|| big.ff());
                let actual = if neg { big.not(&raw) } else { raw };
                let (kind, expected) = if rst {
                    (
                        DiffKind::Reset,
                        big.constant(reset.get(&v).copied().unwrap_or(false)),
                    )
                } else if tick {
                    (
                        DiffKind::Next,
                        next.get(&v).cloned().ok_or_else(|| {
                            GenError::Layout(format!("no next-state function for {v}"))
                        })?,
                    )
                } else {
                    (DiffKind::Hold, big.var(v))
                };
                let (port, bit) = state_bit(&exp, v);
                cmps.push(Cmp {
                    kind,
                    port,
                    bit,
                    expected,
                    actual,
                });
            }
        }
        report.compared += cmps.len();
        // Equal functions give the constant-false xor. (Not `==`: a cofactor from `restrict`
        // may lay out the same function's nodes in another order.)
        let mut first = None;
        for (k, c) in cmps.iter().enumerate() {
            let d = big.xor(&c.expected, &c.actual)?;
            if !big.is_const(&d, false) {
                first = Some((k, d));
                break;
            }
        }
        if let Some((k, d)) = first {
            let bad = &cmps[k];
            let mut a = vec![false; nv as usize + 2];
            a[rst_v.index()] = rst;
            a[tick_v.index()] = tick;
            for (v, b) in big.pick_cube(&d).unwrap_or_default() {
                if let Some(slot) = a.get_mut(v.index()) {
                    *slot = b;
                }
            }
            let mut input = Vec::new();
            if let (true, Some(c)) = (seq, &exp.clock) {
                for (n, b) in [(&c.reset, rst), (&c.tick, tick)] {
                    let bit = if b { "1" } else { "0" };
                    input.push(PortValue {
                        port: n.clone(),
                        variable: None,
                        bits: bit.into(),
                        value: bit.into(),
                    });
                }
            }
            for p in exp.ports.iter().filter(|p| p.role != BitRole::Control) {
                input.push(port_value(&p.name, game.signals.get(p.signal), &p.vars, &a));
            }
            let diffs: Vec<BitDiff> = cmps
                .iter()
                .filter_map(|c| {
                    let (x, y) = (big.eval(&c.expected, &a), big.eval(&c.actual, &a));
                    (x != y).then(|| BitDiff {
                        kind: c.kind,
                        port: c.port.clone(),
                        bit: c.bit,
                        expected: x,
                        actual: y,
                    })
                })
                .collect();
            let clocking = match (seq, &exp.clock) {
                (true, Some(c)) => format!(
                    " ({}={}, {}={})",
                    c.reset,
                    u8::from(rst),
                    c.tick,
                    u8::from(tick)
                ),
                _ => String::new(),
            };
            report.mismatch = Some(Mismatch {
                reason: format!(
                    "`{}[{}]` {} differs{clocking}",
                    bad.port,
                    bad.bit,
                    bad.kind.describe()
                ),
                input,
                diffs,
            });
            return Ok(report);
        }
    }
    Ok(report)
}

/// The state port and bit of a state variable.
fn state_bit(exp: &Expect, v: Var) -> (String, usize) {
    for p in exp.ports.iter().filter(|p| p.role == BitRole::State) {
        if let Some(b) = p.vars.iter().position(|x| *x == v) {
            return (p.name.clone(), b);
        }
    }
    (v.to_string(), 0)
}

/// Does the cone of any root reach one of `vars` (AIGER variable indices)?
fn reads_any(aig: &synth::Aig, roots: &[u32], vars: &HashSet<u32>) -> bool {
    let gate: HashMap<u32, (u32, u32)> = aig
        .ands()
        .iter()
        .map(|g| (g.lhs / 2, (g.rhs0, g.rhs1)))
        .collect();
    let mut seen: HashSet<u32> = HashSet::new();
    let mut stack: Vec<u32> = roots.iter().map(|l| l / 2).collect();
    while let Some(v) = stack.pop() {
        if !seen.insert(v) {
            continue;
        }
        if vars.contains(&v) {
            return true;
        }
        if let Some((a, b)) = gate.get(&v) {
            stack.push(a / 2);
            stack.push(b / 2);
        }
    }
    false
}
