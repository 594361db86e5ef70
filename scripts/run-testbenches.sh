#!/usr/bin/env bash
# Runs every generated testbench: testbenches/<model>/<target>/<design>_tb.* against
# rtl/<model>/<target>/<design>.*. Verilog under iverilog -g2012 and verilator --binary, VHDL
# under GHDL (--std=08, --assert-level=error), C under gcc -std=c99 -Wall -Wextra -Werror -pedantic,
# Rust (when a rust/ folder exists; rtl/ has none) under rustc -D warnings (SIMS += rustc).
# verilog-table/ holds the block-RAM table designs (hdlgen --verilog-lowering table): Verilog too.
# Usage: [TB_MAX_BYTES=N] scripts/run-testbenches.sh [RTL_DIR [TB_DIR]]. Exits non-zero on the
# first failure.
set -euo pipefail
RTL=$(realpath "${1:-rtl}")
TB=$(realpath "${2:-testbenches}")
SIMS=${SIMS:-"iverilog verilator ghdl gcc rustc"}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
has() { [[ " $SIMS " == *" $1 "* ]]; }
need() { command -v "$1" >/dev/null || { echo "missing tool: $1 (run scripts/install-deps.sh)" >&2; exit 1; }; }
MAX=${TB_MAX_BYTES:-}
count=0
skipped=0
run_verilog() {  # TB_FOLDER RTL_FOLDER
  for tb in "$1"/*_tb.v; do
    [ -e "$tb" ] || continue
    name=$(basename "$tb" _tb.v)
    design="$2/$name.v"
    tag="$(basename "$2")_$name"
    if has iverilog; then
      need iverilog
      iverilog -g2012 -o "$work/$tag.vvp" "$tb" "$design"
      (cd "$(dirname "$tb")" && vvp -n "$work/$tag.vvp" | tail -n 12) | tee "$work/out"
      grep -q "^PASS" "$work/out" || { echo "FAIL (iverilog): $name" >&2; exit 1; }
    fi
    if has verilator; then
      need verilator
      verilator --binary -Wno-fatal -Wno-lint -Wno-style --top-module "${name}_tb" -Mdir "$work/obj_$tag" \
        -CFLAGS -O0 -o sim "$tb" "$design" >"$work/vl.log" 2>&1 || { cat "$work/vl.log" >&2; exit 1; }
      (cd "$(dirname "$tb")" && "$work/obj_$tag/sim" | tail -n 12) | tee "$work/out"
      grep -q "^PASS" "$work/out" || { echo "FAIL (verilator): $name" >&2; exit 1; }
    fi
    count=$((count + 1))
  done
}
for dir in "$TB"/*/; do
  model=$(basename "$dir")
  [ -d "$RTL/$model" ] || continue   # testbenches/cosim is the harness crate, not a model
  # TB_MAX_BYTES: skip a model whose largest Verilog design is bigger (`make test` sets 1 MB).
  # The table designs (verilog-table/, a few hundred kB at most) always run.
  run_verilog "${dir}verilog-table" "$RTL/$model/verilog-table"
  if [ -n "$MAX" ]; then
    big=$(find "$RTL/$model/verilog" "$RTL/$model/vhdl" "$RTL/$model/c" -name '*.v' -size +"${MAX}"c 2>/dev/null | head -n 1)
    if [ -n "$big" ]; then
      echo "skipped $model: $(basename "$big") is larger than TB_MAX_BYTES=$MAX (run: make testbenches)"
      skipped=$((skipped + 1))
      continue
    fi
  fi
  run_verilog "${dir}verilog" "$RTL/$model/verilog"
  for tb in "$dir"vhdl/*_tb.vhd; do
    [ -e "$tb" ] || continue
    has ghdl || continue
    need ghdl
    name=$(basename "$tb" _tb.vhd)
    design="$RTL/$model/vhdl/$name.vhd"
    mkdir -p "$work/ghdl_$name"
    ghdl -a --std=08 --workdir="$work/ghdl_$name" "$design" "$tb"
    ghdl -e --std=08 --workdir="$work/ghdl_$name" "${name}_tb"
    (cd "$(dirname "$tb")" && ghdl -r --std=08 --workdir="$work/ghdl_$name" "${name}_tb" --assert-level=error 2>&1 | tail -n 12) | tee "$work/out"
    grep -q "PASS" "$work/out" || { echo "FAIL (ghdl): $name" >&2; exit 1; }
    count=$((count + 1))
  done
  for tb in "$dir"c/*_tb.c; do
    [ -e "$tb" ] || continue
    has gcc || continue
    need gcc
    name=$(basename "$tb" _tb.c)
    gcc -std=c99 -Wall -Wextra -Werror -pedantic -O1 -I "$RTL/$model/c" -o "$work/$name.c.bin" "$tb" "$RTL/$model/c/$name.c"
    (cd "$(dirname "$tb")" && "$work/$name.c.bin" | tail -n 12) | tee "$work/out"
    grep -q "^PASS" "$work/out" || { echo "FAIL (c): $name" >&2; exit 1; }
    count=$((count + 1))
  done
  for tb in "$dir"rust/*_tb.rs; do
    [ -e "$tb" ] || continue
    has rustc || continue
    need rustc
    name=$(basename "$tb" _tb.rs)
    rustc --edition 2021 -O -D warnings --crate-type rlib --crate-name "$name" -o "$work/lib$name.rlib" "$RTL/$model/rust/$name.rs"
    rustc --edition 2021 -O -D warnings --extern "$name=$work/lib$name.rlib" -o "$work/$name.rs.bin" "$tb"
    (cd "$(dirname "$tb")" && "$work/$name.rs.bin" | tail -n 12) | tee "$work/out"
    grep -q "^PASS" "$work/out" || { echo "FAIL (rust): $name" >&2; exit 1; }
    count=$((count + 1))
  done
done
echo "all $count testbenches passed ($skipped models skipped by TB_MAX_BYTES)"
