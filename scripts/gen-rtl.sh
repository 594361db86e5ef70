#!/usr/bin/env bash
# Regenerates the checked-in RTL and testbenches of every model in models/:
#   RTL_DIR/<model>/{verilog,vhdl,c}/dcs_<model>_{comb,seq}.*   (design + port map)
#   TB_DIR/<model>/{verilog,vhdl,c}/dcs_<model>_{comb,seq}_tb.* (testbench + vectors)
# and, for the models whose controls act through latches (TABLE_MODELS), the block-RAM table
# design of the lookahead controller (hdlgen --verilog-lowering table, docs/hdlgen.md):
#   RTL_DIR/<model>/verilog-table/dcs_<model>_seq.v, TB_DIR/<model>/verilog-table/...
# Usage: scripts/gen-rtl.sh HDLGEN RTL_DIR TB_DIR
set -euo pipefail
hdlgen=$1 rtl=$2 tb=$3
# testbenches/cosim is the hand-written cosimulation crate, not generated: keep it.
rm -rf "$rtl"
mkdir -p "$tb"
find "$tb" -mindepth 1 -maxdepth 1 ! -name cosim -exec rm -rf {} +
for m in models/*.ctrln; do
  name=$(basename "$m" .ctrln)
  for t in verilog vhdl c; do
    for s in comb seq; do
      "$hdlgen" --target "$t" --style "$s" "$m" -o "$rtl/$name/$t" \
        --testbench --testbench-dir "$tb/$name/$t" >/dev/null
    done
  done
done
TABLE_MODELS="uav_altitude uav_attitude"
for name in $TABLE_MODELS; do
  "$hdlgen" --target verilog --style seq --extraction lookahead --verilog-lowering table \
    "models/$name.ctrln" -o "$rtl/$name/verilog-table" \
    --testbench --testbench-dir "$tb/$name/verilog-table" >/dev/null
done
echo "generated $rtl and $tb"
