#!/bin/bash
# usage: flow.sh DIR   (runs the project flow in DIR)
cd "$1" || exit 1
/usr/bin/time -f "yosys %es" yosys -q -p "read_verilog top.v; synth_ice40 -top top -json top.json; tee -o top.stat stat" > yosys.log 2>&1
/usr/bin/time -f "nextpnr %es" nextpnr-ice40 --hx8k --package ct256 --json top.json --freq 100 --timing-allow-fail > pnr.log 2>&1
grep -E "SB_LUT4|SB_CARRY|SB_DFF|SB_RAM|cells" top.stat
grep "Max frequency" pnr.log
tail -1 yosys.log; tail -1 pnr.log
