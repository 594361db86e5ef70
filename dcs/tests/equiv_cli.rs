//! `dcs equiv` on the command line: the checked-in designs of the counter model are
//! equivalent (Verilog and VHDL, comb and seq), and every corrupted copy is caught with exit 1
//! and a distinguishing input: a flipped mux, swapped ports (with the port map swapped to
//! match), renamed ports, an inverted output, a wrong reset value. Missing tools
//! and unreadable RTL give exit 2. A missing tool fails the test when `DCS_REQUIRE_TOOLS=1`
//! (set by `make test`), and skips it otherwise.

use std::path::{Path, PathBuf};

mod common;
use common::{have, root};

fn tmp(name: &str) -> PathBuf {
    common::fresh_dir("equiv-cli", name)
}

/// Run `dcs equiv` and return (exit status, stdout).
fn equiv(model: &Path, rtl: &Path, extra: &[&str], path_env: Option<&str>) -> (i32, String) {
    let mut c = common::dcs();
    c.arg("equiv").arg(model).arg(rtl).args(extra);
    if let Some(p) = path_env {
        c.env("PATH", p);
    }
    let o = c.output().expect("dcs runs");
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    (o.status.code().unwrap_or(-1), format!("{out}{err}"))
}

fn counter() -> PathBuf {
    root().join("models/counter.ctrln")
}

fn rtl(lang: &str, style: &str) -> PathBuf {
    let ext = if lang == "vhdl" { "vhd" } else { "v" };
    root().join(format!("rtl/counter/{lang}/dcs_counter_{style}.{ext}"))
}

fn tools() -> bool {
    have("yosys") && have("ghdl")
}

/// Swap two identifiers everywhere in a text (whole words only).
fn swap_idents(text: &str, a: &str, b: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut word = String::new();
    let flush = |word: &mut String, out: &mut String| {
        if word == a {
            out.push_str(b);
        } else if word == b {
            out.push_str(a);
        } else {
            out.push_str(word);
        }
        word.clear();
    };
    for ch in text.chars() {
        if ch.is_ascii_alphanumeric() || ch == '_' {
            word.push(ch);
        } else {
            flush(&mut word, &mut out);
            out.push(ch);
        }
    }
    flush(&mut word, &mut out);
    out
}

/// Swap two identifiers in the assignments only (the ports keep their declarations): the
/// design reads each input where the other one belongs.
fn swap_in_body(text: &str, a: &str, b: &str, vhdl: bool) -> String {
    text.lines()
        .map(|l| {
            let body = if vhdl {
                l.contains("<=")
            } else {
                l.trim_start().starts_with("assign ")
            };
            if body {
                swap_idents(l, a, b)
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
        + "\n"
}

/// Replace the first line containing `pat` by `f(line)`.
fn edit_line(text: &str, pat: &str, f: impl Fn(&str) -> String) -> String {
    let mut done = false;
    let mut out: Vec<String> = Vec::new();
    for l in text.lines() {
        if !done && l.contains(pat) {
            out.push(f(l));
            done = true;
        } else {
            out.push(l.to_string());
        }
    }
    assert!(done, "no line contains `{pat}`");
    out.join("\n") + "\n"
}

/// Swap the operands of the first mux whose two operands differ.
fn flip_mux(text: &str, vhdl: bool) -> String {
    let mut done = false;
    let mut out: Vec<String> = Vec::new();
    for l in text.lines() {
        let mut line = l.to_string();
        if !done
            && l.trim_start()
                .starts_with(if vhdl { "dcs_n" } else { "assign dcs_n" })
        {
            if vhdl {
                // `n <= A when s = '1' else B;`
                if let (Some(arrow), Some(w), Some(el)) =
                    (l.find("<= "), l.find(" when "), l.find(" else "))
                {
                    let a = &l[arrow + 3..w];
                    let cond = &l[w..el];
                    let b = l[el + 6..].trim_end_matches(';');
                    if a != b {
                        line = format!("{}<= {b}{cond} else {a};", &l[..arrow]);
                        done = true;
                    }
                }
            } else if let (Some(q), Some(c)) = (l.find(" ? "), l.rfind(" : ")) {
                let a = &l[q + 3..c];
                let b = l[c + 3..].trim_end_matches(';');
                if a != b {
                    line = format!("{} ? {b} : {a};", &l[..q]);
                    done = true;
                }
            }
        }
        out.push(line);
    }
    assert!(done, "no mux to flip");
    out.join("\n") + "\n"
}

fn mutants(lang: &str, style: &str, text: &str) -> Vec<(&'static str, String)> {
    let vhdl = lang == "vhdl";
    let dbl = if vhdl { "double" } else { "double_v" };
    let mut m = vec![
        ("flipped mux", flip_mux(text, vhdl)),
        ("swapped ports", swap_in_body(text, "tick", dbl, vhdl)),
        ("renamed ports", swap_idents(text, "tick", dbl)),
    ];
    if vhdl {
        m.push((
            "inverted output",
            edit_line(text, "flip(0) <= ", |l| l.replace("<= ", "<= not ")),
        ));
    } else {
        m.push((
            "inverted output",
            edit_line(text, "assign flip[0] = ", |l| l.replace("= ", "= ~")),
        ));
    }
    if style == "seq" {
        if vhdl {
            m.push((
                "wrong reset value",
                edit_line(text, "dcs_s0 <= \"000\"", |l| {
                    l.replace("\"000\"", "\"010\"")
                }),
            ));
            m.push((
                "inverted state output",
                edit_line(text, "x <= dcs_s0;", |l| l.replace("<= ", "<= not ")),
            ));
        } else {
            m.push((
                "wrong reset value",
                edit_line(text, "dcs_s0 <= 3'b000", |l| l.replace("3'b000", "3'b010")),
            ));
            m.push((
                "inverted state output",
                edit_line(text, "assign x = dcs_s0;", |l| l.replace("= ", "= ~")),
            ));
        }
    }
    m
}

#[test]
fn checked_in_counter_designs_are_equivalent() {
    if !tools() {
        return;
    }
    for lang in ["verilog", "vhdl"] {
        for style in ["comb", "seq"] {
            let (code, out) = equiv(&counter(), &rtl(lang, style), &[], None);
            assert_eq!(code, 0, "{lang} {style}: {out}");
            assert_eq!(out.lines().next(), Some("EQUIVALENT"), "{out}");
        }
    }
}

#[test]
fn every_mutant_is_caught_with_a_distinguishing_input() {
    if !tools() {
        return;
    }
    let dir = tmp("mutants");
    let mut caught = 0;
    for lang in ["verilog", "vhdl"] {
        for style in ["comb", "seq"] {
            let src = rtl(lang, style);
            let text = std::fs::read_to_string(&src).expect("rtl");
            let map_name = format!("dcs_counter_{style}.portmap.json");
            let map = std::fs::read_to_string(src.with_file_name(&map_name)).expect("map");
            for (k, (what, mutant)) in mutants(lang, style, &text).into_iter().enumerate() {
                assert_ne!(mutant, text, "{what} changed nothing");
                let sub = dir.join(format!("{lang}-{style}-{k}"));
                std::fs::create_dir_all(&sub).expect("dir");
                let file = sub.join(src.file_name().expect("name"));
                std::fs::write(&file, &mutant).expect("write");
                // The port map beside the mutant is edited to match: it must not matter.
                let dbl = if lang == "vhdl" { "double" } else { "double_v" };
                let map = if what.ends_with("ports") {
                    swap_idents(&map, "tick", dbl)
                } else {
                    map.clone()
                };
                std::fs::write(sub.join(&map_name), map).expect("write map");
                let (code, out) = equiv(&counter(), &file, &["--json"], None);
                assert_eq!(code, 1, "{lang} {style} {what}: {out}");
                assert_eq!(out.lines().next(), Some("NOT EQUIVALENT"), "{out}");
                assert!(out.contains("differs: "), "{out}");
                let json = out.lines().find(|l| l.starts_with('{')).expect("json line");
                let v: serde_json::Value = serde_json::from_str(json).expect("json");
                assert_eq!(v["verdict"], "not_equivalent");
                let structural = what.contains("state output") || what.contains("renamed");
                if !structural {
                    assert!(
                        out.contains("distinguishing input: "),
                        "{lang} {style} {what}: {out}"
                    );
                    let diffs = v["report"]["mismatch"]["diffs"].as_array().expect("diffs");
                    assert!(!diffs.is_empty(), "{out}");
                }
                caught += 1;
            }
        }
    }
    assert_eq!(caught, 20, "{caught} mutants");
}

#[test]
fn json_report_and_tool_errors() {
    if !tools() {
        return;
    }
    let (code, out) = equiv(&counter(), &rtl("verilog", "seq"), &["--json"], None);
    assert_eq!(code, 0, "{out}");
    let json = out.lines().find(|l| l.starts_with('{')).expect("json");
    let v: serde_json::Value = serde_json::from_str(json).expect("json");
    assert_eq!(v["verdict"], "equivalent");
    assert_eq!(v["report"]["style"], "seq");
    assert_eq!(v["report"]["registers"], 4);

    // No tools on the PATH: exit 2, naming the tool.
    let empty = tmp("nopath");
    let p = empty.display().to_string();
    let (code, out) = equiv(&counter(), &rtl("verilog", "comb"), &[], Some(&p));
    assert_eq!(code, 2, "{out}");
    assert!(out.contains("yosys not found"), "{out}");
    let (code, out) = equiv(&counter(), &rtl("vhdl", "comb"), &[], Some(&p));
    assert_eq!(code, 2, "{out}");
    assert!(out.contains("ghdl not found"), "{out}");

    // Unreadable RTL: a syntax error, a missing file, an unknown extension.
    let dir = tmp("bad");
    let bad = dir.join("bad.v");
    std::fs::write(&bad, "module broken(input a; endmodule\n").expect("write");
    let (code, out) = equiv(&counter(), &bad, &[], None);
    assert_eq!(code, 2, "{out}");
    assert!(out.contains("yosys failed"), "{out}");
    let (code, out) = equiv(&counter(), &dir.join("missing.v"), &[], None);
    assert_eq!(code, 2, "{out}");
    let txt = dir.join("x.txt");
    std::fs::write(&txt, "x").expect("write");
    let (code, out) = equiv(&counter(), &txt, &[], None);
    assert_eq!(code, 2, "{out}");

    // A design of another model is not equivalent.
    let (code, out) = equiv(
        &root().join("models/uav_mutex.ctrln"),
        &rtl("verilog", "comb"),
        &[],
        None,
    );
    assert_eq!(code, 1, "{out}");
}

/// `hdlgen --verilog-lowering composed` (ROMs instead of muxes, same ports and port map) of
/// the counter and `uav_mutex`, comb and seq, and of the `vector` test model's comb design
/// (a vector table walk) is proved equivalent (the seq designs read gather ROMs at the
/// state registers: `dcs equiv` must not merge those registers into the ROMs); the
/// counter's comb design with bit 0 of truth-table entry 0 flipped or with a gather-ROM
/// entry flipped, and `vector`'s with its terminals' rows zeroed, are not.
#[test]
fn composed_verilog_is_equivalent_and_a_flipped_rom_entry_is_caught() {
    if !have("yosys") {
        return;
    }
    let opts = hdl_gen::GenOptions {
        verilog_lowering: hdl_gen::VerilogLowering::Composed,
        ..hdl_gen::GenOptions::default()
    };
    for m in ["counter", "uav_mutex", "vector"] {
        let model = match m {
            "vector" => root().join("hdl-gen/tests/models/vector.ctrln"),
            _ => root().join(format!("models/{m}.ctrln")),
        };
        let d = hdl_gen::load(&model, &hdl_gen::Limits::default()).expect("loads");
        // `vector`'s seq design walks a block table of 9,472 links three times per output:
        // too big for yosys' ROM mapping, so only its comb design (a vector table).
        let styles: &[hdl_gen::Style] = match m {
            "vector" => &[hdl_gen::Style::Comb],
            _ => &[hdl_gen::Style::Comb, hdl_gen::Style::Seq],
        };
        for &style in styles {
            let dir = tmp(&format!("composed-{m}-{}", style.as_str()));
            let out = hdl_gen::generate_opts(&d, hdl_gen::Target::Verilog, style, false, &opts)
                .expect("generates");
            for f in &out.files {
                std::fs::write(dir.join(&f.name), &f.text).expect("write");
            }
            let name = format!("dcs_{m}_{}.v", style.as_str());
            let file = dir.join(&name);
            let text = std::fs::read_to_string(&file).expect("read");
            assert!(
                text.contains("hdlgen --verilog-lowering composed"),
                "{name}"
            );
            let (code, out) = equiv(&model, &file, &[], None);
            assert_eq!(code, 0, "{name}: {out}");
            assert_eq!(out.lines().next(), Some("EQUIVALENT"), "{out}");
            if m == "counter" && style == hdl_gen::Style::Comb {
                let bad = edit_line(&text, "dcs_tt0[0] = ", |l| {
                    if l.contains("1'h0;") {
                        l.replace("1'h0;", "1'h1;")
                    } else {
                        l.replace("1'h1;", "1'h0;")
                    }
                });
                assert_ne!(bad, text, "flipped nothing");
                std::fs::write(&file, bad).expect("write");
                let (code, out) = equiv(&model, &file, &[], None);
                assert_eq!(code, 1, "{name} flipped: {out}");
                assert!(out.contains("distinguishing input: "), "{out}");
                // The gather ROM of `x` (its bits go to scattered levels): entry 4 (the one `x`
                // where `flip` can be 1) with its lowest compact bit flipped reads another `x`.
                let bad = edit_line(&text, "dcs_g0[4] = ", |l| {
                    let (head, hex) = l.split_once("'h").expect("hex");
                    let v = u64::from_str_radix(hex.trim_end_matches(';'), 16).expect("hex");
                    let digits = hex.trim_end_matches(';').len();
                    format!("{head}'h{:0digits$x};", v ^ 1)
                });
                assert_ne!(bad, text, "flipped no gather entry");
                std::fs::write(&file, bad).expect("write");
                let (code, out) = equiv(&model, &file, &[], None);
                assert_eq!(code, 1, "{name} gather flipped: {out}");
                assert!(out.contains("distinguishing input: "), "{out}");
            }
            if m == "vector" {
                assert!(text.contains("vector table"), "{name}");
                // The terminals' rows are the low words of ROM row 0: zero them.
                let bad = edit_line(&text, "dcs_tab0_rows[0] = ", |l| {
                    let (head, hex) = l.split_once("'h").expect("hex");
                    let digits = hex.trim_end_matches(';').len();
                    let keep = digits.saturating_sub(8 * 8);
                    format!("{head}'h{}{};", &hex[..keep], "0".repeat(digits - keep))
                });
                assert_ne!(bad, text, "zeroed nothing");
                std::fs::write(&file, bad).expect("write");
                let (code, out) = equiv(&model, &file, &[], None);
                assert_eq!(code, 1, "{name} zeroed rows: {out}");
                assert!(out.contains("distinguishing input: "), "{out}");
            }
        }
    }
}

/// `--controller-care reachable` designs: equivalent to the controller the same option
/// gives `dcs equiv`, not to the default one; `dcs synth -o` writes the same functions.
#[test]
fn reachable_care_designs_are_equivalent_under_the_same_option_only() {
    let limits = hdl_gen::Limits {
        care: synth::ControllerCare::Reachable,
        ..hdl_gen::Limits::default()
    };
    designs_are_equivalent_under_the_same_option_only(
        "care",
        &limits,
        &["--controller-care", "reachable"],
    );
}

/// `--extraction minimal` designs (care-set minimized controllers of a model, whose default
/// is the preferred values): the same, through the other option.
#[test]
fn minimal_extraction_designs_are_equivalent_under_the_same_option_only() {
    let limits = hdl_gen::Limits {
        extraction: Some(synth::Extraction::Minimal),
        ..hdl_gen::Limits::default()
    };
    designs_are_equivalent_under_the_same_option_only(
        "minimal",
        &limits,
        &["--extraction", "minimal"],
    );
}

/// `uav_mutex` lowered under `limits` (which must give a smaller controller than the
/// default) is equivalent by `dcs equiv` with `args` and not without; the controller file
/// of `dcs synth -o` with `args` holds the same functions, and `dcs verify` accepts it.
fn designs_are_equivalent_under_the_same_option_only(
    tag: &str,
    limits: &hdl_gen::Limits,
    args: &[&str],
) {
    if !tools() {
        return;
    }
    let model = root().join("models/uav_mutex.ctrln");
    let total = hdl_gen::load(&model, &hdl_gen::Limits::default()).expect("loads");
    let small = hdl_gen::load(&model, limits).expect("loads");
    let nodes = |d: &hdl_gen::Design| d.controller.node_count(&d.game.engine);
    assert!(nodes(&small) < nodes(&total), "not smaller");
    for (target, style, ext) in [
        (hdl_gen::Target::Verilog, hdl_gen::Style::Comb, "v"),
        (hdl_gen::Target::Vhdl, hdl_gen::Style::Seq, "vhd"),
    ] {
        let dir = tmp(&format!("{tag}-{}-{}", ext, style.as_str()));
        let out = hdl_gen::generate_opts(
            &small,
            target,
            style,
            false,
            &hdl_gen::GenOptions::default(),
        )
        .expect("generates");
        for f in &out.files {
            std::fs::write(dir.join(&f.name), &f.text).expect("write");
        }
        let file = dir.join(format!("dcs_uav_mutex_{}.{ext}", style.as_str()));
        let (code, out) = equiv(&model, &file, args, None);
        assert_eq!(code, 0, "{}: {out}", file.display());
        assert_eq!(out.lines().next(), Some("EQUIVALENT"), "{out}");
        let (code, out) = equiv(&model, &file, &[], None);
        assert_eq!(
            code,
            1,
            "{} against the default controller: {out}",
            file.display()
        );
        assert!(out.contains("distinguishing input: "), "{out}");
    }
    let dir = tmp(&format!("{tag}-json"));
    let json = dir.join("mutex.json");
    let mut synth_args = vec!["synth", model.to_str().unwrap()];
    synth_args.extend(args);
    synth_args.extend(["-o", json.to_str().unwrap()]);
    let o = common::run(&synth_args);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let from_file = hdl_gen::load(&json, &hdl_gen::Limits::default()).expect("loads");
    assert_eq!(nodes(&from_file), nodes(&small));
    let o = common::run(&[
        "verify",
        model.to_str().unwrap(),
        "--controller",
        json.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", common::stdout(&o));
}
