#!/usr/bin/env bash
# Installs the system tools the current make targets need, when missing (Debian, as root).
set -euo pipefail
need=()
command -v python3 >/dev/null || need+=(python3)
command -v cc >/dev/null || need+=(gcc)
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
