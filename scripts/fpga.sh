#!/usr/bin/env bash
# Synthesizes every Verilog design of rtl/ for an iCE40 HX8K (yosys synth_ice40, nextpnr-ice40)
# and prints LUTs, flip-flops, logic depth (LUT levels), post-route Fmax and ns per tick
# (seq designs take one tick per cycle; comb designs are timed through input/output pads).
# Usage: scripts/fpga.sh RTL_DIR OUT_DIR
set -euo pipefail
rtl=$1 out=$2
mkdir -p "$out"
printf '| design | LUTs | FFs | longest path (cells) | Fmax post-route (MHz) | ns per tick |\n|---|---|---|---|---|---|\n'
for v in "$rtl"/*/verilog/*.v; do
  name=$(basename "$v" .v)
  yosys -q -p "read_verilog $v; synth_ice40 -top $name -json $out/$name.json; tee -o $out/$name.stat stat; tee -q -o $out/$name.ltp ltp -noff" >"$out/$name.yosys.log" 2>&1
  luts=$(awk '$1 == "SB_LUT4" {n = $2} END {print n + 0}' "$out/$name.stat")
  ffs=$(awk '$1 ~ /^SB_DFF/ {s += $2} END {print s + 0}' "$out/$name.stat")
  # ltp counts cells on the path including the ports; LUT levels = length - 1.
  depth=$(awk -F'length=' '/Longest topological path/ {split($2, a, ")"); d = a[1] - 1} END {print d + 0}' "$out/$name.ltp")
  nextpnr-ice40 --hx8k --package ct256 --json "$out/$name.json" --freq 100 --timing-allow-fail \
    >"$out/$name.pnr.log" 2>&1 || true
  fmax=$(awk '/Max frequency/ {for (i = 1; i < NF; i++) if ($(i + 1) == "MHz") f = $i} END {print f}' "$out/$name.pnr.log")
  ns=$(awk -v f="${fmax:-0}" 'BEGIN { if (f > 0) printf "%.2f", 1000 / f; else print "-" }')
  printf '| %s | %s | %s | %s | %s | %s |\n' "$name" "${luts:-0}" "${ffs:-0}" "${depth:--}" "${fmax:--}" "$ns"
done
