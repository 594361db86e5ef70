#!/usr/bin/env bash
# Installs the system tools the make targets need, when missing (Debian, as root):
# python3 and gcc for the synthesis core; verilator, ghdl, iverilog for the RTL testbenches;
# yosys, nextpnr-ice40, fpga-icestorm for `make fpga`; berkeley-abc for `make abc-check`.
set -euo pipefail
need=()
command -v python3 >/dev/null || need+=(python3)
command -v cc >/dev/null || need+=(gcc)
command -v gcc >/dev/null || need+=(gcc)
command -v verilator >/dev/null || need+=(verilator)
# g++ compiles the Verilated C++ of the cosimulation harness (testbenches/cosim).
command -v g++ >/dev/null || need+=(g++)
command -v ghdl >/dev/null || need+=(ghdl)
command -v iverilog >/dev/null || need+=(iverilog)
command -v yosys >/dev/null || need+=(yosys)
command -v nextpnr-ice40 >/dev/null || need+=(nextpnr-ice40)
command -v icepack >/dev/null || need+=(fpga-icestorm)
command -v berkeley-abc >/dev/null || need+=(berkeley-abc)
# Plots (plotters' text rendering through font-kit): fontconfig headers and one font.
command -v pkg-config >/dev/null || need+=(pkg-config)
[ -e /usr/include/fontconfig/fontconfig.h ] || need+=(libfontconfig1-dev)
{ command -v fc-list >/dev/null && [ -n "$(fc-list 2>/dev/null | head -1)" ]; } || need+=(fonts-dejavu-core)
if [ ${#need[@]} -gt 0 ]; then
  if [ "$(id -u)" != 0 ]; then
    echo "missing: ${need[*]} (run as root to install them with apt-get)" >&2
    exit 1
  fi
  apt-get update -q
  DEBIAN_FRONTEND=noninteractive apt-get install -y -q "${need[@]}"
fi
command -v cargo >/dev/null || { echo "cargo is required (rustup)" >&2; exit 1; }
