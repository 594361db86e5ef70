#!/bin/bash
# Regenerates, simulates (RTL and post-synthesis netlist, iverilog) and places every variant
# of gen.py into OUT (default /tmp/altitude-bram); one summary line per variant.
set -u
here="$(cd "$(dirname "$0")" && pwd)"
out="${1:-/tmp/altitude-bram}"
mkdir -p "$out"
for V in V0 V1 V1b V1c V2a V2 V2b V2c V3 V3b V3c; do
  d="$out/$V"; mkdir -p "$d"
  python3 "$here/gen.py" $V "$d" > "$d/gen.log"
  (cd "$d" && iverilog -g2012 -o sim tb.v top.v 2>/dev/null && vvp -n sim | tail -1 > rtlsim.txt)
  "$here/flow.sh" "$d" > /dev/null 2>&1
  (cd "$d" && yosys -q -p "read_json top.json; write_verilog -noattr syn.v" && iverilog -g2012 -DNO_ICE40_DEFAULT_ASSIGNMENTS -o simsyn tb.v syn.v /usr/share/yosys/ice40/cells_sim.v 2>/dev/null && vvp -n simsyn | tail -1 > synsim.txt)
  lut=$(awk '/SB_LUT4/{print $2}' "$d/top.stat"); car=$(awk '/SB_CARRY/{print $2}' "$d/top.stat")
  dff=$(awk '/SB_DFF/{s+=$2} END{print s}' "$d/top.stat"); ram=$(awk '/SB_RAM40_4K/{print $2}' "$d/top.stat")
  f2=$(grep "Max frequency" "$d/pnr.log" | tail -1 | sed 's/.*: \([0-9.]*\) MHz.*/\1/')
  echo "$V LUT=$lut CARRY=$car DFF=$dff BRAM=$ram post-route=$f2 MHz rtl:[$(cat "$d/rtlsim.txt")] netlist:[$(cat "$d/synsim.txt")]"
done
