#!/usr/bin/env python3
"""Print the README latency table from criterion's results of `make bench-cosim`
(target/criterion/tick/<design>_<N>mux_<S>steps/<implementation>/new/estimates.json, median
ns; N = muxes of the comb design, S = walk steps of one tick = sum of the controllable bits'
BDD depths). c-* is the block-table C (--c-lowering table), c-walk-* the node-table C
(--c-lowering walk), c-muxes-* the straight-line C, verilator-composed-* the composed-ROM Verilog
(--verilog-lowering composed)."""
import json
import pathlib
import re
import sys

root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "target/criterion")
impls = [
    "bdd", "c-comb", "c-walk-comb", "c-muxes-comb", "c-seq", "c-walk-seq", "c-muxes-seq",
    "verilator-comb", "verilator-seq", "verilator-composed-comb", "verilator-composed-seq",
]
rows = []
for d in sorted((root / "tick").glob("*_*mux_*steps")):
    m = re.match(r"(.+)_(\d+)mux_(\d+)steps$", d.name)
    if not m:
        continue
    cells = {}
    for i in impls:
        f = d / i / "new" / "estimates.json"
        if f.exists():
            cells[i] = json.loads(f.read_text())["median"]["point_estimate"]
    rows.append((int(m.group(2)), m.group(1), int(m.group(3)), cells))
rows.sort()
print("| design | comb muxes | walk steps | " + " | ".join(f"{i} (ns)" for i in impls) + " |")
print("|---|---|---|" + "---|" * len(impls))
for n, name, steps, cells in rows:
    print(f"| {name} | {n} | {steps} | " + " | ".join(f"{cells[i]:.1f}" if i in cells else "-" for i in impls) + " |")
loop = root / "closed_loop"
if loop.exists():
    print()
    print("| closed loop (whole tick with the plant) | ns per tick |")
    print("|---|---|")
    for d in sorted(loop.glob("*/*")):
        f = d / "new" / "estimates.json"
        b = d / "new" / "benchmark.json"
        if f.exists() and b.exists():
            est = json.loads(f.read_text())["median"]["point_estimate"]
            thr = json.loads(b.read_text()).get("throughput") or {}
            n = thr.get("Elements", 1)
            print(f"| {d.parent.name} {d.name} | {est / n:.0f} |")
