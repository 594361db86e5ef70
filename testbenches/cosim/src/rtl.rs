//! Lowering a synthesized controller to the RTL and C texts the registry is keyed by. This
//! file is compiled twice: into the library (run time) and into `build.rs` (build time), so
//! both sides produce the texts with the same code.

use hdl_gen::{
    generate_opts, CLowering, Design, GenError, GenOptions, OutFile, Style, Target, VerilogLowering,
};
use sim::Synthesized;

/// Every (target, style, lowering) a controller is built for: the C is the composed form
/// (`hdlgen --c-lowering composed`: truth tables or block tables per component, what the
/// software controller evaluates), the fastest in software (README "Cosimulation"); the
/// Verilog is the mux network and the composed ROMs (`hdlgen --verilog-lowering composed`,
/// `CLowering::Composed` here).
pub const VARIANTS: [(Target, Style, CLowering); 6] = [
    (Target::Verilog, Style::Comb, CLowering::Muxes),
    (Target::Verilog, Style::Seq, CLowering::Muxes),
    (Target::C, Style::Comb, CLowering::Composed),
    (Target::C, Style::Seq, CLowering::Composed),
    (Target::Verilog, Style::Comb, CLowering::Composed),
    (Target::Verilog, Style::Seq, CLowering::Composed),
];

/// The composed Verilog alone (`hdlgen --verilog-lowering composed`), for the models whose
/// mux Verilog is in rtl/.
pub const COMPOSED_V: [(Target, Style, CLowering); 2] = [
    (Target::Verilog, Style::Comb, CLowering::Composed),
    (Target::Verilog, Style::Seq, CLowering::Composed),
];

/// The binary node-table walk (`hdlgen --c-lowering walk`): the counter's lockstep tests and,
/// with `DCS_COSIM_SWEEP=1`, the latency comparison of the scenario controllers and the sweep.
pub const WALK_C: [(Target, Style, CLowering); 2] = [
    (Target::C, Style::Comb, CLowering::Walk),
    (Target::C, Style::Seq, CLowering::Walk),
];

/// The straight-line C (`hdlgen --c-lowering muxes`, what rtl/ holds), for the latency
/// size sweep's before/after comparison.
pub const MUX_C: [(Target, Style, CLowering); 2] = [
    (Target::C, Style::Comb, CLowering::Muxes),
    (Target::C, Style::Seq, CLowering::Muxes),
];

/// One generated design: its files (sources and port map) and their fingerprint.
#[derive(Clone, Debug)]
pub struct Rtl {
    /// The target language.
    pub target: Target,
    /// Comb or seq.
    pub style: Style,
    /// How the C evaluates; for Verilog `Composed` is `--verilog-lowering composed`, else
    /// `Muxes`.
    pub lowering: CLowering,
    /// The generated files, sorted by name.
    pub files: Vec<OutFile>,
    /// [`fingerprint`] of `files`.
    pub fingerprint: u128,
}

/// FNV-1a (128 bit) over every file's name, length and text, in name order: equal
/// fingerprints mean (up to a hash collision) the same generated design.
pub fn fingerprint(files: &[OutFile]) -> u128 {
    const PRIME: u128 = 0x0000_0000_0100_0000_0000_0000_0000_013b;
    let mut h: u128 = 0x6c62_272e_07bb_0142_62b8_2175_6295_c58d;
    let mut sorted: Vec<&OutFile> = files.iter().collect();
    sorted.sort_by(|a, b| a.name.cmp(&b.name));
    for f in sorted {
        let len = (f.name.len() as u64).to_le_bytes();
        let tlen = (f.text.len() as u64).to_le_bytes();
        for b in len
            .iter()
            .chain(f.name.as_bytes())
            .chain(&tlen)
            .chain(f.text.as_bytes())
        {
            h ^= u128::from(*b);
            h = h.wrapping_mul(PRIME);
        }
    }
    h
}

/// Lower `syn` to every [`VARIANTS`] triple in memory (the default controller lowering of
/// [`hdl_gen::generate`]). The synthesized controller is handed back unchanged.
pub fn lower_all(path: &str, syn: Synthesized) -> (Synthesized, Result<Vec<Rtl>, GenError>) {
    lower_variants(path, syn, &VARIANTS)
}

/// [`lower_all`] for a chosen list of (target, style, C lowering).
pub fn lower_variants(
    path: &str,
    syn: Synthesized,
    variants: &[(Target, Style, CLowering)],
) -> (Synthesized, Result<Vec<Rtl>, GenError>) {
    let Synthesized {
        game,
        ctl,
        winning,
        permissive,
        compiled,
        winning_compiled,
    } = syn;
    let design = Design {
        game,
        controller: ctl,
        winning,
        aig: None,
        path: path.to_string(),
    };
    let out = variants
        .iter()
        .map(|&(target, style, lowering)| {
            let verilog_lowering = match (target, lowering) {
                (Target::Verilog, CLowering::Composed) => VerilogLowering::Composed,
                _ => VerilogLowering::Muxes,
            };
            let opts = GenOptions {
                c_lowering: lowering,
                verilog_lowering,
                ..GenOptions::default()
            };
            let mut files = generate_opts(&design, target, style, false, &opts)?.files;
            files.sort_by(|a, b| a.name.cmp(&b.name));
            let fingerprint = fingerprint(&files);
            Ok(Rtl {
                target,
                style,
                lowering,
                files,
                fingerprint,
            })
        })
        .collect();
    let syn = Synthesized {
        game: design.game,
        ctl: design.controller,
        winning: design.winning,
        permissive,
        compiled,
        winning_compiled,
    };
    (syn, out)
}

/// The sizes of the latency size sweep ([`sweep_model`]): 1 to 4 coupled counters (5 takes
/// 71 s and 1 GB to synthesize, for 37,728 muxes).
pub const SWEEP: [usize; 4] = [1, 2, 3, 4];

/// A parametrised family of growing controllers for the latency size sweep: `k` copies of
/// the two-mode counter of `models/counter.ctrln` (range `0..15`, bound 14) in one model,
/// coupled by a shared budget `x0 + … + x(k-1) <= 8k`. Every controller bit has to watch the
/// sum of all counters, so the preferred-value controller grows by an order of magnitude per
/// counter (hdlgen: 8, 206, 2,621 and 12,670 comb muxes for k = 1..4; through
/// `sim::Synthesized`, which switches to the care-set-minimized controller above
/// `synth::MINIMIZE_ABOVE` nodes, as `hdlgen --extraction auto` does, k = 4 has 2,884).
/// Built in only when `DCS_COSIM_SWEEP` is set at build time (`make bench-cosim`).
pub fn sweep_model(k: usize) -> String {
    use std::fmt::Write as _;
    let mut s = String::from("!typedef\n  Mode = {up, down};\n!state\n");
    let each = |s: &mut String, f: &dyn Fn(usize) -> String| {
        for i in 0..k {
            s.push_str(&f(i));
        }
    };
    each(&mut s, &|i| {
        format!("  x{i} : int[0..15];\n  m{i} : Mode;\n")
    });
    s.push_str("!input\n");
    each(&mut s, &|i| format!("  t{i} : bool;\n  d{i} : bool;\n"));
    s.push_str("!controllable\n");
    each(&mut s, &|i| format!("  f{i} : bool = false;\n"));
    s.push_str("!transition\n");
    each(&mut s, &|i| {
        format!(
            "  m{i} := if f{i} then (if m{i} = up then down else up) else m{i};\n  x{i} := if not t{i} then x{i} else if m{i} = up then min(x{i} + (if d{i} then 2 else 1), 15) else max(x{i} - 1, 0);\n"
        )
    });
    s.push_str("!initial\n");
    each(&mut s, &|i| format!("  x{i} = 0;\n  m{i} = up;\n"));
    s.push_str("!assertion\n");
    each(&mut s, &|i| format!("  d{i} -> x{i} < 10;\n"));
    s.push_str("!invariant\n");
    each(&mut s, &|i| format!("  x{i} <= 14;\n"));
    let sum: Vec<String> = (0..k).map(|i| format!("x{i}")).collect();
    let _ = writeln!(s, "  {} <= {};", sum.join(" + "), 8 * k);
    s
}

#[cfg(test)]
mod tests {
    use super::sweep_model;

    /// The sweep family is realizable, its controllers pass `verify`, and they grow by
    /// at least 5× per counter (k = 1..3; k = 4 takes seconds, the bench builds it).
    #[test]
    fn sweep_models_are_realizable_and_grow() {
        let mut last = 0usize;
        for k in 1..=3 {
            let syn = sim::Synthesized::build(&format!("sweep{k}"), &sweep_model(k))
                .unwrap_or_else(|e| panic!("sweep{k}: {e:?}"));
            let report = synth::verify(&syn.game, &syn.ctl).expect("verifies");
            assert!(report.ok(), "sweep{k}: {report:?}");
            let nodes = syn.ctl.node_count(&syn.game.engine);
            assert!(nodes >= 5 * last, "sweep{k}: {nodes} nodes after {last}");
            last = nodes;
        }
    }
}
