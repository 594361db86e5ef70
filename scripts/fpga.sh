#!/usr/bin/env bash
# Synthesizes every Verilog design of rtl/ for an iCE40 HX8K (yosys synth_ice40, nextpnr-ice40)
# and prints LUTs, flip-flops, block RAMs, logic depth (LUT levels), post-route Fmax and ns per tick
# (seq designs take one tick per cycle: 1000 / Fmax; comb designs have no clock: the last
# input-pad-to-output-pad delay that nextpnr reports).
# FPGA_ONLY='name1 name2' limits the run to those designs (basenames without .v).
# Usage: scripts/fpga.sh RTL_DIR OUT_DIR
set -euo pipefail
rtl=$1 out=$2
mkdir -p "$out"
printf '| design | LUTs | FFs | block RAMs | logic depth (LUT levels) | Fmax post-route (MHz) | ns per tick |\n|---|---|---|---|---|---|---|\n'
for v in "$rtl"/*/verilog/*.v "$rtl"/*/verilog-table/*.v; do
  [ -e "$v" ] || continue
  top=$(basename "$v" .v)
  # A table design (verilog-table/, hdlgen --verilog-lowering table) has the module name of
  # the mux design: its files and its row are named <design>_table.
  case "$v" in */verilog-table/*) name=${top}_table ;; *) name=$top ;; esac
  if [ -n "${FPGA_ONLY:-}" ] && [[ " $FPGA_ONLY " != *" $name "* ]]; then continue; fi
  yosys -q -p "read_verilog $v; synth_ice40 -top $top -json $out/$name.json; tee -o $out/$name.stat stat; tee -q -o $out/$name.ltp ltp -noff t:SB_DFF* %n" >"$out/$name.yosys.log" 2>&1
  luts=$(awk '$1 == "SB_LUT4" {n = $2} END {print n + 0}' "$out/$name.stat")
  ffs=$(awk '$1 ~ /^SB_DFF/ {s += $2} END {print s + 0}' "$out/$name.stat")
  brams=$(awk '$1 == "SB_RAM40_4K" {n = $2} END {print n + 0}' "$out/$name.stat")
  # ltp's length is the number of cells on the longest path. `-noff` only knows yosys' own
  # flip-flop types, so the SB_DFF* cells are deselected: paths start and end at ports and
  # registers, and the length is the number of LUT levels.
  depth=$(awk -F'length=' '/Longest topological path/ {split($2, a, ")"); d = a[1]} END {print d + 0}' "$out/$name.ltp")
  nextpnr-ice40 --hx8k --package ct256 --json "$out/$name.json" --freq 100 --timing-allow-fail \
    >"$out/$name.pnr.log" 2>&1 || true
  fmax=$(awk '/Max frequency/ {for (i = 1; i < NF; i++) if ($(i + 1) == "MHz") f = $i} END {print f}' "$out/$name.pnr.log")
  # A design larger than the part: nextpnr stops at placement; report the utilisation.
  lcs=$(awk '$2 == "ICESTORM_LC:" && $3 ~ /\/$/ {sub("/", "", $3); u = $3 " of " $4 " LCs, " $5} END {print u}' "$out/$name.pnr.log")
  if grep -q "no BELs remaining" "$out/$name.pnr.log"; then
    fmax="does not fit (${lcs})"
    ns=-
  elif [ -n "$fmax" ]; then
    ns=$(awk -v f="$fmax" 'BEGIN { printf "%.2f", 1000 / f }')
  else
    # No clock (comb): the last pad-to-pad delay nextpnr reports, inputs to outputs.
    ns=$(awk '/Max delay <async> -> <async>/ {for (i = 1; i < NF; i++) if ($(i + 1) == "ns") d = $i} END {print d}' "$out/$name.pnr.log")
  fi
  printf '| %s | %s | %s | %s | %s | %s | %s |\n' "$name" "${luts:-0}" "${ffs:-0}" "${brams:-0}" "${depth:--}" "${fmax:--}" "${ns:--}"
done
