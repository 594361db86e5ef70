//! Reference vectors for self-checking testbenches, computed by the software controller
//! (`Controller::apply`) and the software step function (`Game::step_bits`).
//!
//! A vector is one line of hex (most significant digit first) of a bit string whose fields are
//! laid out from bit 0 up, in [`Vectors::fields`] order:
//!
//! * `comb`: the state ports, the input ports (stimulus), then the control ports (expected);
//! * `seq`: `dcs_rst`, `dcs_tick`, the input ports (stimulus), then the control ports and the
//!   state ports (expected, in the cycle before the clock edge). The testbench resets the
//!   design once before the first vector.
//!
//! Every input combination is listed when the stimulus of a `comb` design has at most 16
//! bits; otherwise (and always for `seq`) 10,000 seeded random vectors follow the corner cases.

use crate::load::Design;
use crate::netlist::{pick_reset, Netlist, PortRole, Style};
use crate::GenError;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use synth::{Engine, Var};

/// The seed of every random vector stream.
pub const SEED: u64 = 0x00dc_5f10;
/// Random vectors after the corner cases.
pub const RANDOM_VECTORS: usize = 10_000;
/// Largest exhaustive stimulus.
pub const EXHAUSTIVE_BITS: usize = 16;

/// One field of a vector.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Field {
    /// The port it drives or checks (`None` for `dcs_rst` and `dcs_tick`).
    pub port: Option<usize>,
    /// First bit in the vector.
    pub lsb: usize,
    /// Width.
    pub width: usize,
    /// An expected value (checked) rather than a stimulus.
    pub expected: bool,
}

/// Reference vectors.
#[derive(Clone, Debug)]
pub struct Vectors {
    /// Field layout, from bit 0 up.
    pub fields: Vec<Field>,
    /// Bits per vector, padded to a multiple of 4.
    pub width: usize,
    /// The vectors, each `width` bits.
    pub rows: Vec<Vec<bool>>,
    /// Every stimulus combination is present.
    pub exhaustive: bool,
}

impl Vectors {
    /// One hex line per vector.
    pub fn hex(&self) -> String {
        let mut s = String::with_capacity(self.rows.len() * (self.width / 4 + 1));
        for r in &self.rows {
            for d in (0..self.width / 4).rev() {
                let mut v = 0u8;
                for k in 0..4 {
                    if r.get(d * 4 + k).copied().unwrap_or(false) {
                        v |= 1 << k;
                    }
                }
                s.push(char::from_digit(u32::from(v), 16).unwrap_or('0'));
            }
            s.push('\n');
        }
        s
    }
}

/// Testbench vectors for a lowered design (the public name of `compute`).
pub fn testbench(design: &Design, nl: &Netlist) -> Result<Vectors, GenError> {
    compute(design, nl)
}

/// A random valid code of a port (1 in 8: any bit pattern, to exercise invalid codes too).
fn random_code(rng: &mut ChaCha8Rng, width: usize, span: i64) -> u64 {
    random_code_in(rng, width, span, false)
}

/// [`random_code`], or always a valid code when `valid`.
fn random_code_in(rng: &mut ChaCha8Rng, width: usize, span: i64, valid: bool) -> u64 {
    let all = if width >= 64 {
        u64::MAX
    } else {
        (1u64 << width) - 1
    };
    if span < 0 || (!valid && rng.gen_range(0..8) == 0) {
        return rng.gen::<u64>() & all;
    }
    let top = (span as u64).min(all);
    rng.gen_range(0..=top)
}

/// Write `code` into the bits of `vars` (LSB first; bits beyond the assignment or above bit
/// 63 are left alone or cleared).
pub(crate) fn set_code(a: &mut [bool], vars: &[Var], code: u64) {
    for (i, v) in vars.iter().enumerate() {
        if let Some(slot) = a.get_mut(v.index()) {
            *slot = i < 64 && (code >> i) & 1 == 1;
        }
    }
}

/// Compute the vectors (see the module documentation for the layout).
pub fn compute(design: &Design, nl: &Netlist) -> Result<Vectors, GenError> {
    compute_with(design, nl, false)
}

/// [`compute`]; with `admissible`, every input of a `seq` design has a valid code and
/// satisfies the model's assumption (the contract of `--verilog-lowering table`, whose
/// table is filled only where runs from reset under admissible inputs go).
pub(crate) fn compute_with(
    design: &Design,
    nl: &Netlist,
    admissible: bool,
) -> Result<Vectors, GenError> {
    let game = &design.game;
    let e = &game.engine;
    let nvars = game.bits.len();
    let mut fields = Vec::new();
    let mut lsb = 0;
    let mut push = |port: Option<usize>, width: usize, expected: bool, fields: &mut Vec<Field>| {
        fields.push(Field {
            port,
            lsb,
            width,
            expected,
        });
        lsb += width;
    };
    let mut rng = ChaCha8Rng::seed_from_u64(SEED);
    let stim_ports: Vec<usize> = match nl.style {
        Style::Comb => nl
            .ports
            .iter()
            .enumerate()
            .filter(|(_, p)| p.role != PortRole::Control)
            .map(|(i, _)| i)
            .collect(),
        Style::Seq => nl.ports_of(PortRole::Input).map(|(i, _)| i).collect(),
    };
    let ctl_ports: Vec<usize> = nl.ports_of(PortRole::Control).map(|(i, _)| i).collect();
    let state_ports: Vec<usize> = nl.ports_of(PortRole::State).map(|(i, _)| i).collect();
    if nl.style == Style::Seq {
        push(None, 1, false, &mut fields);
        push(None, 1, false, &mut fields);
    }
    for &p in &stim_ports {
        push(Some(p), nl.ports[p].width, false, &mut fields);
    }
    for &p in &ctl_ports {
        push(Some(p), nl.ports[p].width, true, &mut fields);
    }
    if nl.style == Style::Seq {
        for &p in &state_ports {
            push(Some(p), nl.ports[p].width, true, &mut fields);
        }
    }
    let width = lsb.div_ceil(4).max(1) * 4;
    let stim_vars: Vec<Var> = stim_ports
        .iter()
        .flat_map(|&p| nl.ports[p].vars.iter().copied())
        .collect();
    let row_of = |a: &[bool], head: &[bool]| -> Vec<bool> {
        let mut r: Vec<bool> = head.to_vec();
        for f in &fields {
            if let Some(p) = f.port {
                for v in &nl.ports[p].vars {
                    r.push(a.get(v.index()).copied().unwrap_or(false));
                }
            }
        }
        r.resize(width, false);
        r
    };
    let mut rows = Vec::new();
    let mut exhaustive = false;
    match nl.style {
        Style::Comb => {
            let n = stim_vars.len();
            let eval = |a: &mut Vec<bool>| -> Vec<bool> {
                design.controller.apply(e, a);
                row_of(a, &[])
            };
            if n <= EXHAUSTIVE_BITS {
                exhaustive = true;
                for k in 0u64..(1u64 << n) {
                    let mut a = vec![false; nvars];
                    set_code(&mut a, &stim_vars, k);
                    rows.push(eval(&mut a));
                }
            } else {
                // Corner cases: all zeros, all ones, walking one, walking zero.
                let mut a = vec![false; nvars];
                rows.push(eval(&mut a));
                let mut a = vec![false; nvars];
                stim_vars.iter().for_each(|v| a[v.index()] = true);
                rows.push(eval(&mut a));
                for (i, v) in stim_vars.iter().enumerate() {
                    let mut a = vec![false; nvars];
                    a[v.index()] = true;
                    rows.push(eval(&mut a));
                    let mut a = vec![false; nvars];
                    stim_vars.iter().for_each(|v| a[v.index()] = true);
                    a[stim_vars[i].index()] = false;
                    rows.push(eval(&mut a));
                }
                // States the closed loop reaches from the reset state.
                if let Some(reset) = pick_reset(game, Some(&design.winning)) {
                    let mut a = vec![false; nvars];
                    for (v, b) in &reset {
                        a[v.index()] = *b;
                    }
                    for _ in 0..1000 {
                        random_inputs(design, nl, &mut rng, &mut a);
                        let mut b = a.clone();
                        rows.push(eval(&mut b));
                        let next = game.step_bits(&b);
                        for (l, x) in game.latches.iter().zip(next) {
                            a[l.cur.index()] = x;
                        }
                    }
                }
                for _ in 0..RANDOM_VECTORS {
                    let mut a = vec![false; nvars];
                    for &p in &stim_ports {
                        let port = &nl.ports[p];
                        let code = random_code(&mut rng, port.width, port.max - port.offset);
                        set_code(&mut a, &port.vars, code);
                    }
                    rows.push(eval(&mut a));
                }
            }
        }
        Style::Seq => {
            let reset = pick_reset(game, Some(&design.winning))
                .ok_or_else(|| GenError::NoInitialState(design.path.clone()))?;
            let mut s = vec![false; nvars];
            for (v, b) in &reset {
                s[v.index()] = *b;
            }
            let reset_state = s.clone();
            for k in 0..RANDOM_VECTORS {
                let rst = k % 1000 == 999 || k == 5;
                let tick = k < 3 || rng.gen_range(0..8) != 0;
                if admissible {
                    admissible_inputs(design, nl, &mut rng, &mut s)?;
                } else {
                    random_inputs(design, nl, &mut rng, &mut s);
                }
                let mut a = s.clone();
                design.controller.apply(e, &mut a);
                rows.push(row_of(&a, &[rst, tick]));
                if rst {
                    s = reset_state.clone();
                } else if tick {
                    let next = game.step_bits(&a);
                    for (l, x) in game.latches.iter().zip(next) {
                        s[l.cur.index()] = x;
                    }
                }
            }
        }
    }
    Ok(Vectors {
        fields,
        width,
        rows,
        exhaustive,
    })
}

/// Random input codes, admissible under the model's assumption when a few tries find some.
fn random_inputs(design: &Design, nl: &Netlist, rng: &mut ChaCha8Rng, a: &mut [bool]) {
    // Eight tries, and invalid codes allowed: this never fails.
    let _ = try_inputs(design, nl, rng, a, false);
}

/// Random valid input codes that satisfy the model's assumption (an error when 10,000 tries
/// find none).
fn admissible_inputs(
    design: &Design,
    nl: &Netlist,
    rng: &mut ChaCha8Rng,
    a: &mut [bool],
) -> Result<(), GenError> {
    try_inputs(design, nl, rng, a, true)
        .then_some(())
        .ok_or_else(|| GenError::Layout("no admissible input found for a testbench vector".into()))
}

/// Draw input codes (only valid ones when `valid`) until they satisfy the model's
/// assumption: 8 tries, or 10,000 when `valid`. Whether some draw did; the last draw stays.
fn try_inputs(
    design: &Design,
    nl: &Netlist,
    rng: &mut ChaCha8Rng,
    a: &mut [bool],
    valid: bool,
) -> bool {
    let e = &design.game.engine;
    for _ in 0..if valid { 10_000 } else { 8 } {
        for (_, port) in nl.ports_of(PortRole::Input) {
            let code = random_code_in(rng, port.width, port.max - port.offset, valid);
            set_code(a, &port.vars, code);
        }
        if e.eval(&design.game.assume, a) {
            return true;
        }
    }
    false
}

/// A vector-file field as a testbench sees it: the port it drives or checks and its bit
/// range in the vector word.
#[derive(Clone, Debug)]
pub(crate) struct Slice {
    /// Port name.
    pub(crate) name: String,
    /// Most significant bit of the port.
    pub(crate) msb: usize,
    /// Highest bit in the vector word.
    pub(crate) hi: usize,
    /// Lowest bit in the vector word.
    pub(crate) lo: usize,
}

/// What every HDL testbench needs from the vectors: the driven fields, the checked fields,
/// and the instance connections (clock, reset and tick first for seq designs).
pub(crate) struct TbFields {
    /// Fields driven into the design.
    pub(crate) stim: Vec<Slice>,
    /// Fields compared with the design's outputs.
    pub(crate) checks: Vec<Slice>,
    /// Port connections in order.
    pub(crate) conns: Vec<String>,
    /// Ports of zero-width variables (`int[0..0]`): one padding bit each, neither driven nor
    /// compared, but connected (VHDL needs a declared signal for them).
    pub(crate) pads: Vec<String>,
}

impl TbFields {
    /// Split the vector fields of a design with the given port names.
    pub(crate) fn new(nl: &Netlist, ports: &[String], v: &Vectors) -> Self {
        let slice = |f: &Field| -> Option<Slice> {
            let p = f.port?;
            Some(Slice {
                name: ports[p].clone(),
                msb: f.width.saturating_sub(1),
                hi: f.lsb + f.width - 1,
                lo: f.lsb,
            })
        };
        let pick = |expected: bool| -> Vec<Slice> {
            v.fields
                .iter()
                .filter(|f| f.expected == expected)
                // A zero-width variable carries no information (its port is one padding bit
                // the design never reads): nothing to drive or compare.
                .filter(|f| f.width > 0)
                .filter_map(slice)
                .collect()
        };
        let mut conns = Vec::new();
        if nl.style == Style::Seq {
            conns.extend(["dcs_clk", "dcs_rst", "dcs_tick"].map(String::from));
        } else if nl.registered {
            conns.push("dcs_clk".into());
        }
        conns.extend(ports.iter().cloned());
        let pads = v
            .fields
            .iter()
            .filter(|f| f.width == 0)
            .filter_map(|f| f.port)
            .filter_map(|p| ports.get(p).cloned())
            .collect();
        TbFields {
            stim: pick(false),
            checks: pick(true),
            conns,
            pads,
        }
    }
}
