#!/usr/bin/env python3
"""The README's per-tick latency tables (README "Cosimulation", `make bench-cosim`).

Reads criterion's results of `cargo bench -p dcs-cosim --features native --bench latency`
(DIR/tick/<design>_<N>mux_<S>steps/<implementation>/new/estimates.json, median ns; N = muxes
of the comb design, S = walk steps of one tick; DIR/closed_loop/<scenario>/<impl>), the JSON
of `scripts/bench_c.py --json` (the generated C called directly, gcc -O3) and the FPGA table
already in the README (ns per tick = cycles per tick x post-route clock period, `make fpga`),
and prints markdown: a summary per design against the issue's targets, the full table of
every implementation, and the closed loop. With --readme, the block between
`<!-- cosim:latency -->` and `<!-- /cosim:latency -->` of that file is replaced instead.

Implementations (criterion names): bdd = the software controller (`CompiledController::apply`);
c-comb/c-seq = the composed C (`--c-lowering composed`), c-walk-* the node-table C, c-muxes-*
the straight-line C (what rtl/ holds), all called from Rust through the FFI shim;
verilator-* = the Verilated mux Verilog (rtl/), verilator-composed-* the composed-ROM Verilog
(`--verilog-lowering composed`); comb = one `eval`, seq = one clock cycle (two `eval`s).

Usage: scripts/cosim_table.py [--criterion target/criterion] [--c out/bench-c.json]
                              [--load out/bench-cosim.load] [--readme README.md]
"""
import argparse
import json
import pathlib
import re
import sys

IMPLS = [
    "bdd", "c-comb", "c-walk-comb", "c-muxes-comb", "c-seq", "c-walk-seq", "c-muxes-seq",
    "verilator-comb", "verilator-seq", "verilator-composed-comb", "verilator-composed-seq",
]
# The targets on this machine (ns per tick, or per cycle for Verilated RTL).
SOFTWARE_NS, C_NS, VERILATED_NS = 50.0, 10.0, 20.0
BEGIN, END = "<!-- cosim:latency -->", "<!-- /cosim:latency -->"


def median(f):
    return json.loads(f.read_text())["median"]["point_estimate"]


def criterion_rows(root):
    rows = []
    for d in sorted((root / "tick").glob("*_*mux_*steps")):
        m = re.match(r"(.+)_(\d+)mux_(\d+)steps$", d.name)
        if not m:
            continue
        cells = {i: median(d / i / "new" / "estimates.json")
                 for i in IMPLS if (d / i / "new" / "estimates.json").exists()}
        rows.append((int(m.group(2)), m.group(1), int(m.group(3)), cells))
    rows.sort()
    return rows


def closed_loop(root):
    out = []
    for d in sorted((root / "closed_loop").glob("*/*")):
        f, b = d / "new" / "estimates.json", d / "new" / "benchmark.json"
        if f.exists() and b.exists():
            thr = json.loads(b.read_text()).get("throughput") or {}
            out.append((d.parent.name, d.name, median(f) / thr.get("Elements", 1)))
    return out


def fpga_ns(readme_text):
    """`design -> ns per tick` from the README's FPGA table (column `ns per tick`)."""
    out = {}
    header = None
    for line in readme_text.splitlines():
        if not line.startswith("|"):
            header = None
            continue
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if header is None:
            header = cells
            continue
        if "ns per tick" in header and "LUTs" in header and cells and cells[0] != "---":
            v = cells[header.index("ns per tick")]
            try:
                out[cells[0]] = float(v)
            except ValueError:
                pass
    return out


def fmt(v):
    return "-" if v is None else (f"{v:.1f}" if v < 1000 else f"{v:,.0f}")


def best(cells, names):
    """(ns, name) of the fastest of `names` in `cells`, or (None, None)."""
    got = [(cells[n], n) for n in names if n in cells]
    return min(got) if got else (None, None)


def tables(rows, loop, cjson, fpga, load):
    out = []
    if load:
        out.append(f"Measured by `make bench-cosim`; machine load (`uptime`) {load}.")
        out.append("")
    cdirect = (cjson or {}).get("models", {})
    out.append("| design | comb muxes | software (ns) | C, composed, direct (ns) | C from Rust, "
               "fastest built (ns) | Verilated comb, fastest (ns) | Verilated seq cycle, "
               "fastest (ns) | FPGA, one tick per cycle (ns) |")
    out.append("|---|---|---|---|---|---|---|---|")
    verdict = {"software": [], "c": [], "vcomb": [], "vseq": []}
    for n, name, _steps, cells in rows:
        sw = cells.get("bdd")
        cd = (cdirect.get(name) or {}).get("composed")
        cr, crn = best(cells, ["c-comb", "c-walk-comb", "c-muxes-comb"])
        vc, vcn = best(cells, ["verilator-comb", "verilator-composed-comb"])
        vs, vsn = best(cells, ["verilator-seq", "verilator-composed-seq"])
        fp = fpga.get(f"{name}_seq")
        c_best = min(v for v in (cd, cr) if v is not None) if (cd or cr) else None

        def tag(v, n):
            if v is None:
                return "-"
            short = {"c-comb": "composed", "c-walk-comb": "walk", "c-muxes-comb": "muxes",
                     "verilator-comb": "muxes", "verilator-composed-comb": "composed",
                     "verilator-seq": "muxes", "verilator-composed-seq": "composed"}[n]
            return f"{fmt(v)} ({short})"

        out.append(f"| {name} | {n} | {fmt(sw)} | {fmt(cd)} | {tag(cr, crn)} | {tag(vc, vcn)} | "
                   f"{tag(vs, vsn)} | {fmt(fp)} |")
        for key, v, lim in (("software", sw, SOFTWARE_NS), ("c", c_best, C_NS),
                            ("vcomb", vc, VERILATED_NS), ("vseq", vs, VERILATED_NS)):
            if v is not None:
                verdict[key].append((name, v <= lim))
    out.append("")

    def line(label, key, lim):
        v = verdict[key]
        met = [n for n, ok in v if ok]
        missed = [n for n, ok in v if not ok]
        s = f"* {label} ≤ {lim:g} ns: met by {len(met)} of {len(v)}"
        if missed:
            s += " (missed: " + ", ".join(missed) + ")"
        return s + "."
    out.append("Against the targets (medians above; C = the faster of direct and from Rust):")
    out.append("")
    out.append(line("software", "software", SOFTWARE_NS))
    out.append(line("C", "c", C_NS))
    out.append(line("Verilated comb `eval`", "vcomb", VERILATED_NS))
    out.append(line("Verilated seq cycle", "vseq", VERILATED_NS))
    out.append("")
    out.append("Every implementation (criterion medians, ns per tick; seq = one clock cycle; "
               "`-` = not built for that design):")
    out.append("")
    out.append("| design | comb muxes | walk steps | " + " | ".join(IMPLS) + " |")
    out.append("|---|---|---|" + "---|" * len(IMPLS))
    for n, name, steps, cells in rows:
        out.append(f"| {name} | {n} | {steps} | " + " | ".join(fmt(cells.get(i)) for i in IMPLS)
                   + " |")
    if cdirect:
        lows = cjson.get("lowerings", [])
        out.append("")
        out.append("The generated C called directly (`scripts/bench_c.py`: gcc -O3, separate "
                   "translation units, 1,024 seeded input structs, minimum over rounds; "
                   f"load {cjson.get('load', '?')}):")
        out.append("")
        out.append("| design | comb muxes | " + " | ".join(f"c {l} (ns)" for l in lows)
                   + " | composed form |")
        out.append("|---|---|" + "---|" * len(lows) + "---|")
        for name, r in cdirect.items():
            out.append(f"| {name} | {r.get('comb_muxes') or '-'} | "
                       + " | ".join(fmt(r.get(l)) for l in lows) + f" | {r.get('form', '-')} |")
    if loop:
        out.append("")
        out.append("| closed loop (whole tick with the plant) | ns per tick |")
        out.append("|---|---|")
        for scen, impl, ns in loop:
            out.append(f"| {scen} {impl} | {ns:,.0f} |")
    return "\n".join(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--criterion", default="target/criterion")
    ap.add_argument("--c", help="JSON of scripts/bench_c.py --json")
    ap.add_argument("--load", help="file with the `uptime` lines of the run")
    ap.add_argument("--readme", help="replace the latency block of this file")
    a = ap.parse_args()
    root = pathlib.Path(a.criterion)
    readme = pathlib.Path(a.readme or "README.md")
    text = readme.read_text() if readme.exists() else ""
    cjson = json.loads(pathlib.Path(a.c).read_text()) if a.c and pathlib.Path(a.c).exists() else None
    load = None
    if a.load and pathlib.Path(a.load).exists():
        loads = re.findall(r"load average: ([0-9.]+)", pathlib.Path(a.load).read_text())
        load = " → ".join(loads) if loads else None
    rows = criterion_rows(root)
    if not rows:
        print(f"no criterion results under {root}/tick (run `make bench-cosim`)", file=sys.stderr)
        sys.exit(1)
    body = tables(rows, closed_loop(root), cjson, fpga_ns(text), load)
    if not a.readme:
        print(body)
        return
    if BEGIN not in text or END not in text:
        print(f"{readme}: no {BEGIN} … {END} block", file=sys.stderr)
        sys.exit(1)
    head, rest = text.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    readme.write_text(head + BEGIN + "\n" + body + "\n" + END + tail)
    print(f"{readme}: latency tables rewritten ({len(rows)} designs)")


if __name__ == "__main__":
    main()
