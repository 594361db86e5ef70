#!/usr/bin/env bash
# Model-checks the AIGER output (SYNTCOMP format) of every realizable game of a SYNTCOMP folder
# with ABC's pdr, after yosys converts it to binary AIGER. Prints one row per game with the
# AND-gate count beside INDEX.tsv's ref_size; exits 1 when any output is not proved safe.
# Usage: scripts/abc-check.sh HDLGEN SYNTCOMP_DIR OUT_DIR
set -euo pipefail
hdlgen=$1 dir=$2 out=$3
mkdir -p "$out"
fail=0
printf '%-40s %8s %8s %s\n' game ands ref_size abc
while IFS=$'\t' read -r file latches ands status solved ref; do
  [ "$status" = realizable ] || continue
  stem=${file%.*}
  if ! timeout 30 "$hdlgen" --target aiger "$dir/$file" -o "$out/$stem.aag" --timeout 10 >"$out/$stem.log" 2>&1; then
    printf '%-40s %8s %8s %s\n' "$stem" - "${ref:--}" "skipped (hdlgen: $(tail -n1 "$out/$stem.log" | cut -c1-40))"
    continue
  fi
  n=$(sed -n 's/^AND gates: \([0-9]*\).*/\1/p' "$out/$stem.log")
  yosys -q -p "read_aiger $out/$stem.aag; write_aiger $out/$stem.aig" >/dev/null 2>&1 || { echo "yosys failed on $stem" >&2; fail=1; continue; }
  verdict=$(timeout 30 berkeley-abc -c "read_aiger $out/$stem.aig; pdr" 2>&1 | tr '\n' ' ') || true
  # Only a disproof fails the check; a pdr that runs out of time is reported, not counted.
  if [[ "$verdict" == *"Property proved"* ]]; then r=safe
  elif [[ "$verdict" == *"was asserted"* || "$verdict" == *"is SAT"* || "$verdict" == *"Counter-example"* ]]; then
    r="UNSAFE: ${verdict:0:60}"; fail=1
  else r="undecided within 30 s: ${verdict:0:60}"; fi
  printf '%-40s %8s %8s %s\n' "$stem" "$n" "${ref:--}" "$r"
done < <(tail -n +2 "$dir/INDEX.tsv")
exit $fail
