//! Builds the registry of native controllers (feature `native`): for every scenario in
//! `scenarios/*.toml`, the axis and mission controllers are synthesized and lowered in memory
//! with `hdl-gen` (the same code as at run time, `src/rtl.rs`); every `rtl/` design is taken
//! as checked in. Verilog goes through `verilator --cc`, C is compiled as is; an `extern "C"`
//! shim per design gives one uniform ABI (`new/free/reset/eval/tick` on 64-bit port codes),
//! and `registry.rs` lists every design with its fingerprint. Without the feature the
//! registry is empty and nothing is compiled.

#[cfg(feature = "native")]
#[allow(dead_code)]
#[path = "src/rtl.rs"]
mod rtl;

use std::path::PathBuf;

fn main() {
    let out = PathBuf::from(std::env::var("OUT_DIR").unwrap_or_else(|_| ".".into()));
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-changed=src/rtl.rs");
    #[cfg(feature = "native")]
    {
        if let Err(e) = native::build(&out) {
            eprintln!("dcs-cosim build: {e}");
            std::process::exit(1);
        }
    }
    #[cfg(not(feature = "native"))]
    {
        let empty = "pub(crate) static ENTRIES: &[Raw] = &[];\n";
        if let Err(e) = std::fs::write(out.join("registry.rs"), empty) {
            eprintln!("dcs-cosim build: {e}");
            std::process::exit(1);
        }
    }
}

#[cfg(feature = "native")]
mod native {
    use super::rtl::{
        fingerprint, lower_all, lower_variants, Rtl, COMPOSED_V, MUX_C, VARIANTS, WALK_C,
    };
    use hdl_gen::{CLowering, OutFile, Style, Target};
    use serde_json::Value;
    use std::collections::HashSet;
    use std::fmt::Write as _;
    use std::path::{Path, PathBuf};
    use std::process::Command;

    type Res<T> = Result<T, String>;

    /// One design to build.
    struct Item {
        origin: String,
        target: Target,
        lowering: CLowering,
        files: Vec<OutFile>,
        fingerprint: u128,
    }

    struct Port {
        variable: String,
        port: String,
        role: String,
        width: usize,
        out: bool,
    }

    fn root() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
    }

    fn sorted_dir(p: &Path) -> Vec<PathBuf> {
        let mut v: Vec<PathBuf> = std::fs::read_dir(p)
            .map(|d| d.filter_map(|e| e.ok().map(|e| e.path())).collect())
            .unwrap_or_default();
        v.sort();
        v
    }

    fn read(p: &Path) -> Res<String> {
        std::fs::read_to_string(p).map_err(|e| format!("{}: {e}", p.display()))
    }

    fn scenario_items(items: &mut Vec<Item>) -> Res<()> {
        let dir = root().join("scenarios");
        println!("cargo:rerun-if-changed={}", dir.display());
        let mut seen = HashSet::new();
        for p in sorted_dir(&dir) {
            if p.extension().and_then(|e| e.to_str()) != Some("toml") {
                continue;
            }
            println!("cargo:rerun-if-changed={}", p.display());
            let name = format!(
                "scenarios/{}",
                p.file_name().and_then(|n| n.to_str()).unwrap_or("?")
            );
            let sc = sim::parse_scenario(&name, &read(&p)?).map_err(|e| format!("{e:?}"))?;
            let models = [
                ("axis", sim::axis_spec(&sc).model_text()),
                ("mission", sim::mission_model(&sc)),
            ];
            for (which, text) in models {
                if !seen.insert(text.clone()) {
                    continue;
                }
                let syn = sim::Synthesized::build(which, &text).map_err(|e| format!("{e:?}"))?;
                // The binary walk too for the latency comparison (`make bench-cosim`).
                let (_, rtls) = if std::env::var_os("DCS_COSIM_SWEEP").is_some() {
                    let variants: Vec<_> = VARIANTS.iter().chain(&WALK_C).copied().collect();
                    lower_variants(which, syn, &variants)
                } else {
                    lower_all(which, syn)
                };
                for r in rtls.map_err(|e| format!("{name} ({which}): {e}"))? {
                    let Rtl {
                        target,
                        style,
                        lowering,
                        files,
                        fingerprint,
                    } = r;
                    items.push(Item {
                        origin: format!("{name} ({which} controller, {})", style.as_str()),
                        target,
                        lowering,
                        files,
                        fingerprint,
                    });
                }
            }
        }
        Ok(())
    }

    /// The latency size sweep ([`super::rtl::sweep_model`]), only when `DCS_COSIM_SWEEP` is
    /// set (`make bench-cosim`): the tests do not need it.
    fn sweep_items(items: &mut Vec<Item>) -> Res<()> {
        println!("cargo:rerun-if-env-changed=DCS_COSIM_SWEEP");
        println!("cargo:rerun-if-env-changed=DCS_COSIM_QUICK");
        if std::env::var_os("DCS_COSIM_SWEEP").is_none() {
            return Ok(());
        }
        for k in super::rtl::SWEEP {
            let which = format!("sweep{k}");
            let syn = sim::Synthesized::build(&which, &super::rtl::sweep_model(k))
                .map_err(|e| format!("{e:?}"))?;
            let variants: Vec<_> = VARIANTS
                .iter()
                .chain(&MUX_C)
                .chain(&WALK_C)
                .copied()
                .collect();
            let (_, rtls) = lower_variants(&which, syn, &variants);
            for r in rtls.map_err(|e| format!("{which}: {e}"))? {
                items.push(Item {
                    origin: format!(
                        "size sweep: {k} counters ({}, {})",
                        r.style.as_str(),
                        r.lowering.as_str()
                    ),
                    target: r.target,
                    lowering: r.lowering,
                    files: r.files,
                    fingerprint: r.fingerprint,
                });
            }
        }
        Ok(())
    }

    fn rtl_items(items: &mut Vec<Item>) -> Res<()> {
        let dir = root().join("rtl");
        println!("cargo:rerun-if-changed={}", dir.display());
        for m in sorted_dir(&dir) {
            for (sub, target, exts) in [
                ("verilog", Target::Verilog, &["v"][..]),
                ("c", Target::C, &["c", "h"][..]),
            ] {
                let d = m.join(sub);
                println!("cargo:rerun-if-changed={}", d.display());
                for p in sorted_dir(&d) {
                    if p.extension().and_then(|e| e.to_str()) != Some(exts[0]) {
                        continue;
                    }
                    let stem = p.file_stem().and_then(|s| s.to_str()).unwrap_or("");
                    let mut files = Vec::new();
                    for ext in exts.iter().copied().chain(["portmap.json"]) {
                        let f = d.join(format!("{stem}.{ext}"));
                        files.push(OutFile {
                            name: format!("{stem}.{ext}"),
                            text: read(&f)?,
                        });
                    }
                    files.sort_by(|a, b| a.name.cmp(&b.name));
                    let rel = p.strip_prefix(root()).unwrap_or(&p).display().to_string();
                    mutants(&rel, target, &files, items);
                    items.push(Item {
                        origin: rel,
                        target,
                        lowering: CLowering::Muxes,
                        fingerprint: fingerprint(&files),
                        files,
                    });
                }
            }
        }
        Ok(())
    }

    /// Deliberately corrupted builds of the counter designs, for the mutation tests of the
    /// lockstep checker (origin `mutant ...`; their fingerprints are those of the corrupted
    /// text, so no run ever looks them up by accident).
    fn mutants(rel: &str, target: Target, files: &[OutFile], items: &mut Vec<Item>) {
        let cases: &[(&str, &str, &str, &str)] = &[
            (
                "rtl/counter/c/dcs_counter_comb.c",
                "flipped mux",
                "? 0u : 1u",
                "? 1u : 0u",
            ),
            (
                "rtl/counter/verilog/dcs_counter_comb.v",
                "inverted output",
                "assign flip[0] = dcs_c4_0;",
                "assign flip[0] = ~dcs_c4_0;",
            ),
            (
                "rtl/counter/verilog/dcs_counter_seq.v",
                "wrong reset value",
                "dcs_s0 <= 3'b000;",
                "dcs_s0 <= 3'b001;",
            ),
            (
                "rtl/counter/c/dcs_counter_seq.c",
                "wrong reset value",
                "s->mode = (uint8_t)0x0u;",
                "s->mode = (uint8_t)0x1u;",
            ),
        ];
        for (file, what, from, to) in cases {
            if *file != rel {
                continue;
            }
            let mut changed = false;
            let files: Vec<OutFile> = files
                .iter()
                .map(|f| {
                    let mut f = f.clone();
                    if !changed && f.text.contains(from) {
                        f.text = f.text.replacen(from, to, 1);
                        changed = true;
                    }
                    f
                })
                .collect();
            if !changed {
                println!("cargo:warning=mutant `{what}` of {rel}: pattern not found, not built");
                continue;
            }
            items.push(Item {
                origin: format!("mutant ({what}) of {rel}"),
                target,
                lowering: CLowering::Muxes,
                fingerprint: fingerprint(&files),
                files,
            });
        }
    }

    /// The node-table C (`--c-lowering walk`) of `models/counter.ctrln`, comb and seq, and
    /// two corrupted builds of it for the lockstep mutation tests: the children of the first
    /// mux node swapped (comb), of the first next-state bit's root node (seq).
    fn walk_items(items: &mut Vec<Item>) -> Res<()> {
        let p = root().join("models/counter.ctrln");
        println!("cargo:rerun-if-changed={}", p.display());
        let syn = sim::Synthesized::build("counter", &read(&p)?).map_err(|e| format!("{e:?}"))?;
        let walk: Vec<_> = WALK_C.iter().chain(&VARIANTS).copied().collect();
        let (_, rtls) = lower_variants("counter", syn, &walk);
        for r in rtls.map_err(|e| format!("models/counter.ctrln: {e}"))? {
            if r.target != Target::C {
                if r.lowering == CLowering::Composed {
                    composed_v_item("models/counter.ctrln", r, items);
                }
                continue;
            }
            if r.lowering == CLowering::Composed {
                composed_items(r, items);
                continue;
            }
            let origin = format!("models/counter.ctrln ({}, walk)", r.style.as_str());
            let corrupt = |text: &str| -> Option<String> {
                match r.style {
                    Style::Comb => {
                        // `{0, 0, 0, 0}, {1, 1, 0, 0}, {lo, hi, v, 0}`: swap lo and hi of node 2.
                        // The first `{` opens the initializer.
                        let t = text.find("_nodes[")?;
                        let mut at = t;
                        for _ in 0..4 {
                            at += text[at..].find('{')? + 1;
                        }
                        let end = at + text[at..].find('}')?;
                        let f: Vec<&str> = text[at..end].split(", ").collect();
                        let [lo, hi, v, pad] = f.as_slice() else {
                            return None;
                        };
                        Some(format!(
                            "{}{hi}, {lo}, {v}, {pad}{}",
                            &text[..at],
                            &text[end..]
                        ))
                    }
                    // The root of the first next-state bit's walk (x[0]: it changes on
                    // most ticks; the controller bit's walk was missed once the sifted mux
                    // order gave it a root whose two children agree on the states reached).
                    Style::Seq => {
                        let first = text.find("dcs_t0_0 = ")?;
                        let call = first + text[first..].find("_walk(w, ")? + "_walk(w, ".len();
                        let root: usize = text[call..].split('u').next()?.parse().ok()?;
                        let t = text.find("_nodes[")?;
                        let mut at = t;
                        for _ in 0..root + 2 {
                            at += text[at..].find('{')? + 1;
                        }
                        let end = at + text[at..].find('}')?;
                        let f: Vec<&str> = text[at..end].split(", ").collect();
                        let [lo, hi, v, pad] = f.as_slice() else {
                            return None;
                        };
                        Some(format!(
                            "{}{hi}, {lo}, {v}, {pad}{}",
                            &text[..at],
                            &text[end..]
                        ))
                    }
                }
            };
            let what = match r.style {
                Style::Comb => "swapped walk node",
                Style::Seq => "swapped root node",
            };
            push_mutant(
                items,
                &r.files,
                corrupt,
                what,
                &origin,
                CLowering::Walk,
                Target::C,
            );
            items.push(Item {
                origin,
                target: Target::C,
                lowering: CLowering::Walk,
                fingerprint: r.fingerprint,
                files: r.files,
            });
        }
        Ok(())
    }

    /// A mutant of a C or Verilog design: `corrupt` applied to its `.c` or `.v` files, built
    /// as "mutant (`what`) of `origin`"; a warning when the pattern is not found.
    fn push_mutant(
        items: &mut Vec<Item>,
        files: &[OutFile],
        corrupt: impl Fn(&str) -> Option<String>,
        what: &str,
        origin: &str,
        lowering: CLowering,
        target: Target,
    ) {
        let ext = match target {
            Target::Verilog => ".v",
            _ => ".c",
        };
        let mut files = files.to_vec();
        let mut changed = false;
        for f in files.iter_mut().filter(|f| f.name.ends_with(ext)) {
            if let Some(t) = corrupt(&f.text).filter(|t| *t != f.text) {
                f.text = t;
                changed = true;
            }
        }
        if changed {
            items.push(Item {
                origin: format!("mutant ({what}) of {origin}"),
                target,
                lowering,
                fingerprint: fingerprint(&files),
                files,
            });
        } else {
            println!("cargo:warning=mutant `{what}` of {origin}: pattern not found, not built");
        }
    }

    /// The composed C of the counter (one truth table) and, for comb, a corrupted copy: bit 0
    /// of entry 0 flipped (the controller's choice at x = 0, mode up, no tick: reached from
    /// reset at once).
    fn composed_items(r: Rtl, items: &mut Vec<Item>) {
        let origin = format!("models/counter.ctrln ({}, composed)", r.style.as_str());
        let corrupt = |text: &str| -> Option<String> {
            let t = text.find("_tt0[")?;
            let open = t + text[t..].find("= {")? + 3;
            let first = open + text[open..].find(|c: char| c.is_ascii_digit())?;
            let end = first + text[first..].find('u')?;
            let v: u64 = text[first..end].parse().ok()?;
            Some(format!("{}{}{}", &text[..first], v ^ 1, &text[end..]))
        };
        if r.style == Style::Comb {
            let what = "flipped truth-table entry";
            push_mutant(
                items,
                &r.files,
                corrupt,
                what,
                &origin,
                CLowering::Composed,
                Target::C,
            );
        }
        items.push(Item {
            origin,
            target: Target::C,
            lowering: CLowering::Composed,
            fingerprint: r.fingerprint,
            files: r.files,
        });
    }

    /// The composed Verilog (`hdlgen --verilog-lowering composed`) of a model, and for the
    /// counter's comb design a corrupted copy: bit 0 of truth-table entry 0 flipped (as the
    /// composed C's mutant).
    fn composed_v_item(model: &str, r: Rtl, items: &mut Vec<Item>) {
        let origin = format!("{model} ({}, composed Verilog)", r.style.as_str());
        if model == "models/counter.ctrln" && r.style == Style::Comb {
            let corrupt = |text: &str| -> Option<String> {
                let at = text.find("dcs_tt0[0] = ")? + "dcs_tt0[0] = ".len();
                let h = at + text[at..].find('h')? + 1;
                let end = h + text[h..].find(';')?;
                let v = u64::from_str_radix(&text[h..end], 16).ok()?;
                let w = end - h;
                Some(format!("{}{:0w$x}{}", &text[..h], v ^ 1, &text[end..]))
            };
            let what = "flipped ROM entry";
            push_mutant(
                items,
                &r.files,
                corrupt,
                what,
                &origin,
                CLowering::Composed,
                Target::Verilog,
            );
        }
        items.push(Item {
            origin,
            target: Target::Verilog,
            lowering: CLowering::Composed,
            fingerprint: r.fingerprint,
            files: r.files,
        });
    }

    /// The composed Verilog of the models whose mux Verilog is in rtl/ (besides the counter,
    /// see [`walk_items`]): `uav_mutex` always, the big block tables of `uav_altitude` and
    /// `uav_attitude` (~1.2 M links) only with `DCS_COSIM_SWEEP` (`make bench-cosim`).
    fn composed_models(items: &mut Vec<Item>) -> Res<()> {
        let sweep = std::env::var_os("DCS_COSIM_SWEEP").is_some();
        for m in ["uav_mutex", "uav_altitude", "uav_attitude"] {
            if m != "uav_mutex" && !sweep {
                continue;
            }
            let rel = format!("models/{m}.ctrln");
            let p = root().join(&rel);
            println!("cargo:rerun-if-changed={}", p.display());
            let syn = sim::Synthesized::build(m, &read(&p)?).map_err(|e| format!("{e:?}"))?;
            let (_, rtls) = lower_variants(m, syn, &COMPOSED_V);
            for r in rtls.map_err(|e| format!("{rel}: {e}"))? {
                composed_v_item(&rel, r, items);
            }
        }
        Ok(())
    }

    fn ports(map: &Value) -> Res<Vec<Port>> {
        let list = map["ports"].as_array().ok_or("port map without ports")?;
        list.iter()
            .map(|p| {
                let s = |k: &str| {
                    p[k].as_str()
                        .map(String::from)
                        .ok_or(format!("port map: {k}"))
                };
                let width = p["width"].as_u64().ok_or("port map: width")? as usize;
                Ok(Port {
                    variable: s("variable")?,
                    port: s("port")?,
                    role: s("role")?,
                    width,
                    out: s("direction")? == "out",
                })
            })
            .collect()
    }

    fn jobs() -> usize {
        std::env::var("NUM_JOBS")
            .ok()
            .and_then(|j| j.parse().ok())
            .unwrap_or(2usize)
            .max(1)
    }

    /// Run `f` on every item with at most [`jobs`] threads.
    fn parallel<T: Sync, R: Send>(items: &[T], f: impl Fn(&T) -> R + Sync) -> Vec<R> {
        let next = std::sync::atomic::AtomicUsize::new(0);
        let results: std::sync::Mutex<Vec<(usize, R)>> = std::sync::Mutex::new(Vec::new());
        std::thread::scope(|s| {
            for _ in 0..jobs().min(items.len().max(1)) {
                s.spawn(|| loop {
                    let i = next.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
                    let Some(it) = items.get(i) else { break };
                    let r = f(it);
                    if let Ok(mut v) = results.lock() {
                        v.push((i, r));
                    }
                });
            }
        });
        let mut v = results.into_inner().unwrap_or_default();
        v.sort_by_key(|(i, _)| *i);
        v.into_iter().map(|(_, r)| r).collect()
    }

    struct Built {
        /// Unique symbol stem: the fingerprint in hex (equal designs share one build).
        id: String,
        item: Item,
        design: String,
        style: Style,
        ports: Vec<Port>,
        muxes: u64,
        /// The design's cache directory (sources, Verilator output, objects).
        dir: PathBuf,
        /// The objects, when the cache already holds them.
        cached: Option<Vec<PathBuf>>,
    }

    /// Designs above this many muxes are compiled at `-O1` (their Verilator initialisation
    /// files at `-O0`): `-O3` on a 10,000-mux design takes minutes and gains little.
    const BIG: u64 = 2000;

    /// With `DCS_COSIM_QUICK=1` (set by `make test`), designs above this many muxes are
    /// compiled at `-O0`: the lockstep tests need them correct, not fast, and `-O1` on a
    /// 30,000-mux design costs minutes of CI. `make bench-cosim` builds without it.
    const HUGE: u64 = 8000;

    fn quick() -> bool {
        std::env::var_os("DCS_COSIM_QUICK").is_some_and(|v| v == "1")
    }

    /// FNV-1a 64 over strings.
    fn hash64(parts: &[&str]) -> u64 {
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for p in parts {
            for b in (p.len() as u64).to_le_bytes().iter().chain(p.as_bytes()) {
                h ^= u64::from(*b);
                h = h.wrapping_mul(0x0000_0100_0000_01b3);
            }
        }
        h
    }

    /// The shared cache: `target/cosim-cache`, the same for every profile (dev, test,
    /// release, clippy), so a design is Verilated and compiled once.
    fn cache_root(out: &Path) -> PathBuf {
        match std::env::var_os("CARGO_TARGET_DIR") {
            Some(t) => PathBuf::from(t).join("cosim-cache"),
            // OUT_DIR is target/<profile>/build/<pkg>-<hash>/out.
            None => out
                .ancestors()
                .nth(4)
                .map(|t| t.join("cosim-cache"))
                .unwrap_or_else(|| out.join("cosim-cache")),
        }
    }

    fn tool_version(cmd: &str) -> String {
        Command::new(cmd)
            .arg("--version")
            .output()
            .map(|o| String::from_utf8_lossy(&o.stdout).into_owned())
            .unwrap_or_default()
    }

    /// The version of the shims and of the compile flags below: bump it whenever
    /// `vl_shim`, `c_shim`, `verilate` or the `cc::Build` settings change, so the cache
    /// does not hand out objects built the old way.
    const SHIM_VERSION: &str =
        "shim-4 unity clk0-in-eval no-timing O3/O1>2000/slow-O0/runtime-O2 c++17 c99";

    /// Everything besides the design text that changes the objects: the shim version, the
    /// tools and the compiler settings.
    fn flags_key() -> String {
        let env = |k: &str| std::env::var(k).unwrap_or_default();
        format!(
            "{:016x}",
            hash64(&[
                SHIM_VERSION,
                &tool_version("verilator"),
                &tool_version("cc"),
                &tool_version("c++"),
                &env("CC"),
                &env("CXX"),
                &env("CFLAGS"),
                &env("CXXFLAGS"),
                &env("TARGET"),
                &env("DCS_COSIM_QUICK"),
            ])
        )
    }

    /// The list of objects a finished design left in its cache directory.
    fn read_done(dir: &Path) -> Option<Vec<PathBuf>> {
        let text = std::fs::read_to_string(dir.join("objects.done")).ok()?;
        let objs: Vec<PathBuf> = text.lines().map(PathBuf::from).collect();
        objs.iter().all(|o| o.is_file()).then_some(objs)
    }

    fn write_done(dir: &Path, objs: &[PathBuf]) -> Res<()> {
        let text: String = objs.iter().map(|o| format!("{}\n", o.display())).collect();
        let tmp = dir.join("objects.tmp");
        std::fs::write(&tmp, text).map_err(|e| e.to_string())?;
        std::fs::rename(&tmp, dir.join("objects.done")).map_err(|e| e.to_string())
    }

    /// One C or C++ file to compile, with its optimisation level.
    struct Job {
        cpp: bool,
        file: PathBuf,
        opt: &'static str,
        /// Index into `built`, or `None` for the Verilator runtime.
        owner: Option<usize>,
        out_dir: PathBuf,
        /// Bytes of source it compiles (with what it includes of the design), to start
        /// the biggest jobs first.
        weight: u64,
    }

    fn file_len(p: &Path) -> u64 {
        std::fs::metadata(p).map(|m| m.len()).unwrap_or(0)
    }

    pub fn build(out: &Path) -> Res<()> {
        let mut items = Vec::new();
        scenario_items(&mut items)?;
        rtl_items(&mut items)?;
        sweep_items(&mut items)?;
        walk_items(&mut items)?;
        composed_models(&mut items)?;
        let mut seen = HashSet::new();
        items.retain(|i| seen.insert((i.fingerprint, i.target)));
        let cache = cache_root(out);
        let key = flags_key();
        let mut built = Vec::new();
        for item in items {
            let map_file = item
                .files
                .iter()
                .find(|f| f.name.ends_with(".portmap.json"))
                .ok_or(format!("{}: no port map", item.origin))?;
            let map: Value = serde_json::from_str(&map_file.text)
                .map_err(|e| format!("{}: {e}", item.origin))?;
            let design = map["design"]
                .as_str()
                .ok_or("port map: design")?
                .to_string();
            let style = match map["style"].as_str() {
                Some("seq") => Style::Seq,
                _ => Style::Comb,
            };
            let ports = ports(&map)?;
            if let Some(p) = ports.iter().find(|p| p.width > 64) {
                println!(
                    "cargo:warning={}: port {} has {} bits (> 64), not built in",
                    item.origin, p.variable, p.width
                );
                continue;
            }
            let id = format!("{:032x}", item.fingerprint);
            let dir = cache.join(format!("{id}-{key}"));
            let cached = read_done(&dir);
            if cached.is_none() {
                let _ = std::fs::remove_dir_all(&dir);
                std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
                for f in &item.files {
                    // hdl-gen writes the reset value of a zero-width state variable as `0'b`,
                    // which is not Verilog; the register is declared one bit wide, so `1'b0`
                    // is what it means. The fingerprint stays that of the generated text.
                    let text = if f.name.ends_with(".v") {
                        f.text.replace("<= 0'b;", "<= 1'b0;")
                    } else {
                        f.text.clone()
                    };
                    std::fs::write(dir.join(&f.name), text).map_err(|e| e.to_string())?;
                }
            }
            built.push(Built {
                id,
                muxes: map["muxes"].as_u64().unwrap_or(0),
                item,
                design,
                style,
                ports,
                dir,
                cached,
            });
        }
        // Verilate what is not cached (in parallel).
        let vl: Vec<&Built> = built
            .iter()
            .filter(|b| b.item.target == Target::Verilog && b.cached.is_none())
            .collect();
        let mut failed = HashSet::new();
        for (b, r) in vl.iter().zip(parallel(&vl, |b| verilate(b))) {
            if let Err(e) = r {
                // Not built in: runs that need it stop with "not built into this dcs".
                println!(
                    "cargo:warning={}",
                    e.lines().take(3).collect::<Vec<_>>().join(" | ")
                );
                failed.insert(b.id.clone());
            }
        }
        built.retain(|b| !failed.contains(&b.id));
        // Shims and the compile jobs.
        let mut jobs: Vec<Job> = Vec::new();
        for (k, b) in built.iter().enumerate() {
            if b.cached.is_some() {
                continue;
            }
            let big = b.muxes > BIG;
            // The composed Verilog is small code over ROMs, whatever the mux count.
            let composed =
                b.item.target == Target::Verilog && b.item.lowering == CLowering::Composed;
            let opt = if composed {
                "3"
            } else if quick() && b.muxes > HUGE {
                "0"
            } else if big {
                "1"
            } else {
                "3"
            };
            match b.item.target {
                Target::Verilog => {
                    // Verilator spreads big constants (the ROM rows of the composed
                    // Verilog: ~90 files for a 1.2 M-link table) over `__ConstPool_<n>.cpp`
                    // files; they are data, compiled as one unit at -O0 (one unit per file
                    // cost a second each, mostly the Verilator headers). The `__Slow` files
                    // (construction, initial settle) are compiled at -O0 one by one. Every
                    // other file (`eval_step`, the scheduling loops, the logic) is included
                    // into the shim: one translation unit, as Verilator's own `__ALL.cpp`,
                    // so gcc inlines the scheduling into the shim's `eval` (callgrind on the
                    // counter's comb eval: 117 instructions in five calls, 81 in one).
                    let mut pool = String::new();
                    let mut unity = String::new();
                    let mut unity_weight = 0;
                    let mut pool_weight = 0;
                    for p in sorted_dir(&b.dir.join("obj")) {
                        if p.extension().and_then(|e| e.to_str()) != Some("cpp") {
                            continue;
                        }
                        let file = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
                        if file.contains("__ConstPool_") {
                            let _ = writeln!(pool, "#include \"{file}\"");
                            pool_weight += file_len(&p);
                        } else if file.contains("__Slow") {
                            jobs.push(Job {
                                cpp: true,
                                weight: file_len(&p),
                                file: p,
                                opt: "0",
                                owner: Some(k),
                                out_dir: b.dir.join("o"),
                            });
                        } else {
                            let _ = writeln!(unity, "#include \"{}\"", p.display());
                            unity_weight += file_len(&p);
                        }
                    }
                    let shim = b.dir.join("shim.cpp");
                    std::fs::write(&shim, unity + &vl_shim(b)).map_err(|e| e.to_string())?;
                    jobs.push(Job {
                        cpp: true,
                        weight: file_len(&shim) + unity_weight,
                        file: shim,
                        opt,
                        owner: Some(k),
                        out_dir: b.dir.join("o"),
                    });
                    if !pool.is_empty() {
                        let all = b.dir.join("obj").join("constpool_all.cc");
                        std::fs::write(&all, pool).map_err(|e| e.to_string())?;
                        jobs.push(Job {
                            cpp: true,
                            weight: pool_weight,
                            file: all,
                            opt: "0",
                            owner: Some(k),
                            out_dir: b.dir.join("o"),
                        });
                    }
                }
                _ => {
                    let shim = b.dir.join("shim.c");
                    std::fs::write(&shim, c_shim(b)).map_err(|e| e.to_string())?;
                    jobs.push(Job {
                        cpp: false,
                        weight: b.item.files.iter().map(|f| f.text.len() as u64).sum(),
                        file: shim,
                        opt,
                        owner: Some(k),
                        out_dir: b.dir.join("o"),
                    });
                }
            }
        }
        let vroot = verilator_root()?;
        let rt_dir = cache.join(format!("verilated-runtime-{key}"));
        let runtime = read_done(&rt_dir);
        if runtime.is_none() {
            for f in ["verilated.cpp", "verilated_threads.cpp"] {
                jobs.push(Job {
                    cpp: true,
                    weight: file_len(&vroot.join("include").join(f)),
                    file: vroot.join("include").join(f),
                    opt: "2",
                    owner: None,
                    out_dir: rt_dir.clone(),
                });
            }
        }
        // Biggest files first, so the two compilers finish together.
        jobs.sort_by_key(|j| std::cmp::Reverse(j.weight));
        let mut cpp = cc::Build::new();
        cpp.cpp(true)
            .cargo_metadata(false)
            .debug(false)
            .warnings(false)
            .flag_if_supported("-std=c++17")
            .flag_if_supported("-faligned-new")
            .flag_if_supported("-fcf-protection=none")
            .define("VM_COVERAGE", "0")
            .define("VM_SC", "0")
            .define("VM_TRACE", "0")
            .define("VM_TRACE_FST", "0")
            .define("VM_TRACE_VCD", "0")
            .include(vroot.join("include"))
            .include(vroot.join("include/vltstd"));
        let mut c = cc::Build::new();
        c.cargo_metadata(false)
            .debug(false)
            .warnings(false)
            .flag_if_supported("-std=c99");
        let objs = parallel(&jobs, |j| {
            let mut b = if j.cpp { cpp.clone() } else { c.clone() };
            if let Some(dir) = j.file.parent() {
                b.include(dir);
            }
            std::fs::create_dir_all(&j.out_dir).map_err(|e| e.to_string())?;
            b.opt_level_str(j.opt)
                .out_dir(&j.out_dir)
                .file(&j.file)
                .try_compile_intermediates()
                .map_err(|e| format!("{}: {e}", j.file.display()))
        });
        let mut per: Vec<Vec<PathBuf>> = vec![Vec::new(); built.len()];
        let mut rt_objs = Vec::new();
        for (j, o) in jobs.iter().zip(objs) {
            let o = o?;
            match j.owner {
                Some(k) => per[k].extend(o),
                None => rt_objs.extend(o),
            }
        }
        let mut all = Vec::new();
        for (b, objs) in built.iter_mut().zip(per) {
            match &b.cached {
                Some(c) => all.extend(c.iter().cloned()),
                None => {
                    write_done(&b.dir, &objs)?;
                    all.extend(objs);
                }
            }
        }
        match runtime {
            Some(r) => all.extend(r),
            None => {
                write_done(&rt_dir, &rt_objs)?;
                all.extend(rt_objs);
            }
        }
        let mut lib = cc::Build::new();
        lib.cpp(true).objects(all);
        lib.try_compile("dcs_cosim_native")
            .map_err(|e| format!("archive: {e}"))?;
        println!("cargo:rustc-link-lib=atomic");
        println!("cargo:rustc-link-lib=pthread");
        std::fs::write(out.join("registry.rs"), registry(&built)).map_err(|e| e.to_string())?;
        Ok(())
    }

    fn verilator_root() -> Res<PathBuf> {
        let o = Command::new("verilator")
            .args(["--getenv", "VERILATOR_ROOT"])
            .output()
            .map_err(|e| {
                format!("verilator not found ({e}); install it (scripts/install-deps.sh)")
            })?;
        Ok(PathBuf::from(String::from_utf8_lossy(&o.stdout).trim()))
    }

    fn verilate(b: &Built) -> Res<()> {
        let src = b.dir.join(format!("{}.v", b.design));
        let st = Command::new("verilator")
            .args([
                "--cc",
                "-O3",
                "--x-assign",
                "fast",
                "--x-initial",
                "fast",
                "--no-timing",
                "-Wno-fatal",
            ])
            .args(["--prefix", &format!("Vcs{}", b.id)])
            .args(["--top-module", &b.design])
            .arg("--Mdir")
            .arg(b.dir.join("obj"))
            .arg(&src)
            .output()
            .map_err(|e| format!("verilator: {e}"))?;
        if !st.status.success() {
            return Err(format!(
                "verilator failed on {} ({}):\n{}",
                b.item.origin,
                src.display(),
                String::from_utf8_lossy(&st.stderr)
            ));
        }
        Ok(())
    }

    fn c_type(w: usize) -> &'static str {
        match w {
            0..=8 => "uint8_t",
            9..=16 => "uint16_t",
            17..=32 => "uint32_t",
            _ => "uint64_t",
        }
    }

    /// The Verilator shim: one struct holding the context and the model.
    fn vl_shim(b: &Built) -> String {
        let n = &b.id;
        let cls = format!("Vcs{n}");
        let mut s = String::new();
        let _ = writeln!(
            s,
            "// generated by dcs-cosim's build.rs for {} ({})",
            b.design, b.item.origin
        );
        let _ = writeln!(s, "#include <cstdint>\n#include \"verilated.h\"");
        let _ = writeln!(
            s,
            "#include \"{}\"",
            b.dir.join("obj").join(format!("{cls}.h")).display()
        );
        let _ = writeln!(
            s,
            "struct cosim_{n}_t {{ VerilatedContext ctx; {cls} m; cosim_{n}_t() : m(&ctx, \"top\") {{}} }};"
        );
        let seq = b.style == Style::Seq;
        let _ = writeln!(s, "extern \"C\" {{");
        let _ = writeln!(
            s,
            "void* cosim_{n}_new(void) {{ cosim_{n}_t* p = new cosim_{n}_t; {} return p; }}",
            if seq {
                "p->m.dcs_clk = 0; p->m.dcs_rst = 0; p->m.dcs_tick = 1; p->m.eval();"
            } else {
                ""
            }
        );
        let _ = writeln!(
            s,
            "void cosim_{n}_free(void* p) {{ delete static_cast<cosim_{n}_t*>(p); }}"
        );
        let _ = writeln!(s, "void cosim_{n}_reset(void* v) {{");
        let _ = writeln!(
            s,
            "  cosim_{n}_t* p = static_cast<cosim_{n}_t*>(v); (void)p;"
        );
        if seq {
            let _ = writeln!(
                s,
                "  p->m.dcs_rst = 1; p->m.dcs_clk = 0; p->m.eval(); p->m.dcs_clk = 1; p->m.eval();"
            );
            let _ = writeln!(
                s,
                "  p->m.dcs_clk = 0; p->m.dcs_rst = 0; p->m.dcs_tick = 1; p->m.eval();"
            );
        }
        let _ = writeln!(s, "}}");
        let _ = writeln!(
            s,
            "void cosim_{n}_eval(void* v, const uint64_t* in, uint64_t* out) {{"
        );
        let _ = writeln!(
            s,
            "  cosim_{n}_t* p = static_cast<cosim_{n}_t*>(v); (void)in; (void)out;"
        );
        if seq {
            // The falling edge of the previous cycle happens here, with the new inputs: one
            // `eval` per half cycle, two per cycle.
            let _ = writeln!(s, "  p->m.dcs_clk = 0;");
        }
        for (k, port) in b.ports.iter().filter(|p| !p.out).enumerate() {
            let _ = writeln!(s, "  p->m.{} = in[{k}];", port.port);
        }
        let _ = writeln!(s, "  p->m.eval();");
        for (k, port) in b.ports.iter().filter(|p| p.out).enumerate() {
            let _ = writeln!(s, "  out[{k}] = p->m.{};", port.port);
        }
        let _ = writeln!(s, "}}");
        let _ = writeln!(s, "void cosim_{n}_tick(void* v, uint64_t* out) {{");
        let _ = writeln!(
            s,
            "  cosim_{n}_t* p = static_cast<cosim_{n}_t*>(v); (void)out;"
        );
        if seq {
            let _ = writeln!(s, "  p->m.dcs_clk = 1; p->m.eval();");
            for (k, port) in b.ports.iter().filter(|p| p.out).enumerate() {
                if port.role == "state" {
                    let _ = writeln!(s, "  out[{k}] = p->m.{};", port.port);
                }
            }
        }
        let _ = writeln!(s, "}}\n}}");
        s
    }

    /// The C shim: includes the generated source with its functions renamed.
    fn c_shim(b: &Built) -> String {
        let n = &b.id;
        let d = &b.design;
        let seq = b.style == Style::Seq;
        let mut s = String::new();
        let _ = writeln!(
            s,
            "/* generated by dcs-cosim's build.rs for {d} ({}) */",
            b.item.origin
        );
        let _ = writeln!(
            s,
            "#include <stdint.h>\n#include <stdlib.h>\n#include <string.h>"
        );
        let _ = writeln!(s, "#define {d}_step cosim_{n}_step_impl");
        let _ = writeln!(s, "#define {d}_reset cosim_{n}_reset_impl");
        let _ = writeln!(s, "#include \"{}\"", b.dir.join(format!("{d}.c")).display());
        if seq {
            let _ = writeln!(
                s,
                "typedef struct {{ {d}_state s; {d}_state next; }} cosim_{n}_t;"
            );
        } else {
            let _ = writeln!(s, "typedef struct {{ int unused; }} cosim_{n}_t;");
        }
        let _ = writeln!(
            s,
            "void* cosim_{n}_new(void) {{ cosim_{n}_t* p = calloc(1, sizeof *p); {} return p; }}",
            if seq {
                "if (p) { cosim_{N}_reset_impl(&p->s); p->next = p->s; }"
            } else {
                ""
            }
            .replace("{N}", &n.to_string())
        );
        let _ = writeln!(s, "void cosim_{n}_free(void* p) {{ free(p); }}");
        let _ = writeln!(
            s,
            "void cosim_{n}_reset(void* v) {{ cosim_{n}_t* p = v; (void)p; {} }}",
            if seq {
                format!("cosim_{n}_reset_impl(&p->s); p->next = p->s;")
            } else {
                String::new()
            }
        );
        let _ = writeln!(
            s,
            "void cosim_{n}_eval(void* v, const uint64_t* in, uint64_t* out) {{"
        );
        let _ = writeln!(s, "  cosim_{n}_t* p = v; (void)p; (void)in; (void)out;");
        let _ = writeln!(
            s,
            "  {d}_in i; {d}_out o; memset(&i, 0, sizeof i); memset(&o, 0, sizeof o);"
        );
        for (k, port) in b.ports.iter().filter(|p| !p.out).enumerate() {
            let _ = writeln!(s, "  i.{} = ({})in[{k}];", port.port, c_type(port.width));
        }
        if seq {
            let _ = writeln!(
                s,
                "  p->next = p->s; cosim_{n}_step_impl(&p->next, &i, &o);"
            );
        } else {
            let _ = writeln!(s, "  cosim_{n}_step_impl(&i, &o);");
        }
        for (k, port) in b.ports.iter().filter(|p| p.out).enumerate() {
            if port.role == "state" {
                let _ = writeln!(s, "  out[{k}] = p->s.{};", port.port);
            } else {
                let _ = writeln!(s, "  out[{k}] = o.{};", port.port);
            }
        }
        let _ = writeln!(s, "}}");
        let _ = writeln!(s, "void cosim_{n}_tick(void* v, uint64_t* out) {{");
        let _ = writeln!(s, "  cosim_{n}_t* p = v; (void)p; (void)out;");
        if seq {
            let _ = writeln!(s, "  p->s = p->next;");
            for (k, port) in b.ports.iter().filter(|p| p.out).enumerate() {
                if port.role == "state" {
                    let _ = writeln!(s, "  out[{k}] = p->s.{};", port.port);
                }
            }
        }
        let _ = writeln!(s, "}}");
        s
    }

    fn registry(built: &[Built]) -> String {
        let mut s = String::from("// generated by dcs-cosim's build.rs\nextern \"C\" {\n");
        for b in built {
            let n = &b.id;
            let _ = writeln!(s, "    fn cosim_{n}_new() -> *mut c_void;");
            let _ = writeln!(s, "    fn cosim_{n}_free(p: *mut c_void);");
            let _ = writeln!(s, "    fn cosim_{n}_reset(p: *mut c_void);");
            let _ = writeln!(
                s,
                "    fn cosim_{n}_eval(p: *mut c_void, i: *const u64, o: *mut u64);"
            );
            let _ = writeln!(s, "    fn cosim_{n}_tick(p: *mut c_void, o: *mut u64);");
        }
        s.push_str("}\n\npub(crate) static ENTRIES: &[Raw] = &[\n");
        for b in built {
            let n = &b.id;
            let backend = match b.item.target {
                Target::Verilog => "Verilator",
                _ => "C",
            };
            let style = match b.style {
                Style::Seq => "Seq",
                Style::Comb => "Comb",
            };
            let _ = writeln!(s, "    Raw {{\n        info: Entry {{");
            let _ = writeln!(s, "            fingerprint: {:#034x},", b.item.fingerprint);
            let _ = writeln!(s, "            design: {:?},", b.design);
            let _ = writeln!(s, "            origin: {:?},", b.item.origin);
            let _ = writeln!(s, "            backend: Native::{backend},");
            let _ = writeln!(s, "            style: Style::{style},");
            let lowering = match b.item.lowering {
                CLowering::Walk => "Walk",
                CLowering::Table => "Table",
                CLowering::Composed => "Composed",
                CLowering::Muxes => "Muxes",
            };
            let _ = writeln!(s, "            lowering: CLowering::{lowering},");
            let _ = writeln!(s, "            muxes: {},", b.muxes);
            let _ = writeln!(s, "            ports: &[");
            for p in &b.ports {
                let role = match p.role.as_str() {
                    "state" => "State",
                    "input" => "Input",
                    _ => "Control",
                };
                let _ = writeln!(
                    s,
                    "                PortInfo {{ variable: {:?}, role: PortRole::{role}, width: {}, output: {} }},",
                    p.variable, p.width, p.out
                );
            }
            let _ = writeln!(s, "            ],\n        }},");
            let _ = writeln!(
                s,
                "        vt: VTable {{ new: cosim_{n}_new, free: cosim_{n}_free, reset: cosim_{n}_reset, eval: cosim_{n}_eval, tick: cosim_{n}_tick }},\n    }},"
            );
        }
        s.push_str("];\n");
        s
    }
}
