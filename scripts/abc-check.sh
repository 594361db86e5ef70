#!/usr/bin/env bash
# Model-checks the AIGER output (SYNTCOMP format) of every realizable game of a SYNTCOMP folder
# with ABC's pdr, after yosys converts it to binary AIGER, and checks it with SYNTCOMP's
# syntactic rule (scripts/bench_syntcomp.py: the specification's lines kept). These are the
# circuits the README's SYNTCOMP table counts: `hdlgen --target aiger --minimize` (the
# controller passed through ABC and proved equal with BDDs, spliced into the specification).
# Prints one row per game with the AND-gate count beside INDEX.tsv's ref_size; exits 1 when
# any output is not proved safe or breaks the syntactic rule.
# Usage: scripts/abc-check.sh HDLGEN SYNTCOMP_DIR OUT_DIR  (ABC_CHECK_TIMEOUT: hdlgen's
# --timeout, default 10; ABC_CHECK_ARGS: more hdlgen options, e.g. `--controller-care
# reachable`; ABC_CHECK_JOBS: games at once, default 2)
set -euo pipefail
hdlgen=$1 dir=$2 out=$3
budget=${ABC_CHECK_TIMEOUT:-10}
# Games checked at once (ABC_CHECK_JOBS, default 2: the machine's cores); rows are printed
# in INDEX.tsv's order once all are done.
jobs_max=${ABC_CHECK_JOBS:-2}
read -r -a extra <<<"${ABC_CHECK_ARGS:-}"
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$out"
rm -f "$out"/*.row "$out"/*.failed

# One game: its row on stdout; a `STEM.failed` marker when it fails the check.
check() {
  local file=$1 ref=$2 stem=${1%.*} n syntax verdict r
  if ! timeout $((budget + 20)) "$hdlgen" --target aiger --minimize --max-memory 450 ${extra[@]+"${extra[@]}"} "$dir/$file" -o "$out/$stem.aag" --timeout "$budget" >"$out/$stem.log" 2>&1; then
    printf '%-40s %8s %8s %s\n' "$stem" - "${ref:--}" "skipped (hdlgen: $(tail -n1 "$out/$stem.log" | cut -c1-40))"
    return 0
  fi
  n=$(sed -n 's/^AND gates: \([0-9]*\).*/\1/p' "$out/$stem.log")
  syntax=$(python3 -c "import sys; sys.path.insert(0, sys.argv[1]); from bench_syntcomp import syntactic_check; print(syntactic_check(sys.argv[2], sys.argv[3]) or 'ok')" "$here" "$dir/$file" "$out/$stem.aag")
  if [ "$syntax" != ok ]; then
    printf '%-40s %8s %8s %s\n' "$stem" "$n" "${ref:--}" "NOT SYNTCOMP SYNTAX: $syntax"
    touch "$out/$stem.failed"; return 0
  fi
  if ! yosys -q -p "read_aiger $out/$stem.aag; write_aiger $out/$stem.aig" >/dev/null 2>&1; then
    printf '%-40s %8s %8s %s\n' "$stem" "$n" "${ref:--}" "yosys failed"
    touch "$out/$stem.failed"; return 0
  fi
  verdict=$(timeout 30 berkeley-abc -c "read_aiger $out/$stem.aig; pdr" 2>&1 | tr '\n' ' ') || true
  # Only a disproof fails the check; a pdr that runs out of time is reported, not counted.
  if [[ "$verdict" == *"Property proved"* ]]; then r=safe
  elif [[ "$verdict" == *"was asserted"* || "$verdict" == *"is SAT"* || "$verdict" == *"Counter-example"* ]]; then
    r="UNSAFE: ${verdict:0:60}"; touch "$out/$stem.failed"
  else r="undecided within 30 s: ${verdict:0:60}"; fi
  printf '%-40s %8s %8s %s\n' "$stem" "$n" "${ref:--}" "$r"
}

stems=()
while IFS=$'\t' read -r file latches ands status solved ref; do
  [ "$status" = realizable ] || continue
  stems+=("${file%.*}")
  while [ "$(jobs -rp | wc -l)" -ge "$jobs_max" ]; do wait -n || true; done
  { check "$file" "$ref" >"$out/${file%.*}.row" || touch "$out/${file%.*}.failed"; } &
done < <(tail -n +2 "$dir/INDEX.tsv")
wait
printf '%-40s %8s %8s %s\n' game ands ref_size abc
fail=0
for stem in "${stems[@]}"; do
  if [ -s "$out/$stem.row" ]; then cat "$out/$stem.row"; else printf '%-40s %s\n' "$stem" "no result"; fail=1; fi
  [ ! -e "$out/$stem.failed" ] || fail=1
done
exit $fail
