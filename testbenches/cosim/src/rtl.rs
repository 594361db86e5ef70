//! Lowering a synthesized controller to the RTL and C texts the registry is keyed by. This
//! file is compiled twice: into the library (run time) and into `build.rs` (build time), so
//! both sides produce the texts with the same code.

use hdl_gen::{generate, Design, GenError, OutFile, Style, Target};
use sim::Synthesized;

/// Every (target, style) pair a controller is built for.
pub const VARIANTS: [(Target, Style); 4] = [
    (Target::Verilog, Style::Comb),
    (Target::Verilog, Style::Seq),
    (Target::C, Style::Comb),
    (Target::C, Style::Seq),
];

/// One generated design: its files (sources and port map) and their fingerprint.
#[derive(Clone, Debug)]
pub struct Rtl {
    /// The target language.
    pub target: Target,
    /// Comb or seq.
    pub style: Style,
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

/// Lower `syn` to every [`VARIANTS`] pair in memory (the default lowering of
/// [`hdl_gen::generate`]). The synthesized controller is handed back unchanged.
pub fn lower_all(path: &str, syn: Synthesized) -> (Synthesized, Result<Vec<Rtl>, GenError>) {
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
    let out = VARIANTS
        .iter()
        .map(|&(target, style)| {
            let mut files = generate(&design, target, style, false)?.files;
            files.sort_by(|a, b| a.name.cmp(&b.name));
            let fingerprint = fingerprint(&files);
            Ok(Rtl {
                target,
                style,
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
