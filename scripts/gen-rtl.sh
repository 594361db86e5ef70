#!/usr/bin/env bash
# Regenerates the checked-in RTL and testbenches of every model in models/:
#   RTL_DIR/<model>/{verilog,vhdl,c}/dcs_<model>_{comb,seq}.*   (design + port map)
#   TB_DIR/<model>/{verilog,vhdl,c}/dcs_<model>_{comb,seq}_tb.* (testbench + vectors)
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
echo "generated $rtl and $tb"
