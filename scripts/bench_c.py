#!/usr/bin/env python3
"""Per-tick latency of the generated C (README "Cosimulation", `make bench-c`).

For every model with an rtl/ design (or the models given), lower the comb controller with
`hdlgen --target c --c-lowering {composed,table,walk,muxes}` into out/bench-c/, compile it with
`gcc -O3` beside a driver (separate translation units: the step function is called, not
inlined, as through the cosimulation's FFI), and time the step function over 1,024 seeded
random input structs (each port's code masked to its width; the same vectors for every
lowering). Prints one markdown row per model: ns per tick = the minimum over rounds of
(round time / calls), so interference from other processes only ever adds time; and, for
`composed`, the form of each component (truth table or block table).

`--extraction auto` lowers the controllers `dcs sim` and the cosimulation harness use (care-set
minimized above 50,000 BDD nodes: collab3's mission manager), as `make bench-cosim` does.

Usage: scripts/bench_c.py [--hdlgen target/release/hdlgen] [--lowerings composed,table,walk,muxes]
                          [--max-mux-bytes 200000] [--extraction preferred|minimal|auto]
                          [--json out/bench-c.json] [MODEL.ctrln ...]
"""
import argparse
import json
import os
import pathlib
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent

DRIVER = r"""
#include <stdint.h>
#include <stdio.h>
#include <time.h>
#include "@HEADER@"

#define VECTORS 1024
static @NAME@_in vin[VECTORS];

static uint64_t rng = 0x9e3779b97f4a7c15ull;
static uint64_t next(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 7;
    rng ^= rng << 17;
    return rng;
}

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec * 1e9 + (double)t.tv_nsec;
}

int main(void)
{
    for (int i = 0; i < VECTORS; i++) {
@FILL@
    }
    @NAME@_out out;
    uint64_t sink = 0;
    /* Calibrate to about 2 ms per round. */
    long reps = 1;
    for (;;) {
        double t0 = now();
        for (long r = 0; r < reps; r++)
            for (int i = 0; i < VECTORS; i++) {
                @NAME@_step(&vin[i], &out);
                sink += @SINK@;
            }
        if (now() - t0 > 2e6 || reps > (1L << 20))
            break;
        reps *= 2;
    }
    double best = 1e300;
    for (int round = 0; round < 40; round++) {
        double t0 = now();
        for (long r = 0; r < reps; r++)
            for (int i = 0; i < VECTORS; i++) {
                @NAME@_step(&vin[i], &out);
                sink += @SINK@;
            }
        double ns = (now() - t0) / ((double)reps * VECTORS);
        if (ns < best)
            best = ns;
    }
    printf("%.2f %llu\n", best, (unsigned long long)sink);
    return 0;
}
"""


def run(cmd, **kw):
    return subprocess.run(cmd, check=True, capture_output=True, text=True, **kw)


def measure(hdlgen, model, lowering, out, max_bytes, extraction):
    d = out / f"{model.stem}-{lowering}"
    d.mkdir(parents=True, exist_ok=True)
    run([hdlgen, "--target", "c", "--style", "comb", "--c-lowering", lowering]
        + (["--extraction", extraction] if extraction else []) + [str(model), "-o", str(d)])
    pm = next(d.glob("*.portmap.json"))
    ports = json.loads(pm.read_text())
    name = ports["design"]
    src = d / f"{name}.c"
    if src.stat().st_size > max_bytes:
        return None, None
    muxes = None
    for line in (d / f"{name}.h").read_text().splitlines():
        if "One 2:1 mux per BDD node (" in line:
            muxes = int(line.split("(")[1].split()[0].replace(",", ""))
    fill = []
    sink = []
    for p in ports["ports"]:
        mask = (1 << p["width"]) - 1
        if p["direction"] == "in":
            fill.append(f"        vin[i].{p['port']} = next() & 0x{mask:x}ull;")
        else:
            sink.append(f"(uint64_t)out.{p['port']}")
    drv = (DRIVER.replace("@HEADER@", f"{name}.h").replace("@NAME@", name)
           .replace("@FILL@", "\n".join(fill)).replace("@SINK@", " + ".join(sink) or "0"))
    (d / "driver.c").write_text(drv)
    exe = d / "bench"
    run(["gcc", "-O3", "-std=c99", "-D_POSIX_C_SOURCE=199309L", "-I", str(d),
         str(d / "driver.c"), str(src), "-o", str(exe)])
    ns = float(run([str(exe)]).stdout.split()[0])
    if lowering == "composed":
        FORMS.setdefault(model.stem, form(src.read_text()))
    return ns, muxes


# The form of each model's composed C (from the comment of its `.c`), for the table.
FORMS = {}


def form(text):
    """`3 outputs over 22 tested bits, 8-bit block table, 598016 links; ...` per component,
    equal components counted once with a multiplier."""
    comps = []
    for line in text.splitlines():
        line = line.strip()
        if line.startswith("* component "):
            body = line.split(": ", 1)[1]
            comps.append(body.rsplit(" (", 1)[0].replace("block table", "table"))
    out = []
    for c in dict.fromkeys(comps):
        n = comps.count(c)
        out.append(f"{n} × {c}" if n > 1 else c)
    return "; ".join(out) or "constant"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--hdlgen", default=str(ROOT / "target/release/hdlgen"))
    ap.add_argument("--lowerings", default="composed,table,walk,muxes")
    ap.add_argument("--max-mux-bytes", type=int, default=200_000,
                    help="skip straight-line C larger than this (gcc -O3 takes minutes)")
    ap.add_argument("--out", default=str(ROOT / "out/bench-c"))
    ap.add_argument("--extraction", choices=["preferred", "minimal", "auto"],
                    help="hdlgen --extraction (default: hdlgen's)")
    ap.add_argument("--json", help="also write the figures as JSON (scripts/cosim_table.py --c)")
    ap.add_argument("models", nargs="*")
    a = ap.parse_args()
    models = [pathlib.Path(m) for m in a.models] or sorted(
        ROOT / "models" / f"{d.name}.ctrln" for d in (ROOT / "rtl").iterdir() if d.is_dir())
    lowerings = a.lowerings.split(",")
    out = pathlib.Path(a.out)
    load = os.getloadavg()[0]
    print(f"C per-tick latency (gcc -O3, 1,024 seeded input structs, min over rounds), "
          f"load {load:.1f}")
    composed = "composed" in lowerings
    print("| design | comb muxes | " + " | ".join(f"c {l} (ns)" for l in lowerings) + " |"
          + (" composed form |" if composed else ""))
    print("|---|---|" + "---|" * len(lowerings) + ("---|" if composed else ""))
    results = {}
    for m in models:
        cells = []
        muxes = None
        res = results.setdefault(m.stem, {})
        for l in lowerings:
            try:
                ns, mx = measure(a.hdlgen, m, l, out,
                                 a.max_mux_bytes if l == "muxes" else 1 << 62, a.extraction)
            except subprocess.CalledProcessError as e:
                print(f"{m}: {l}: {e.stderr}", file=sys.stderr)
                sys.exit(1)
            muxes = muxes or mx
            res[l] = ns
            cells.append("-" if ns is None else f"{ns:.1f}")
        res["comb_muxes"] = muxes
        if composed:
            res["form"] = FORMS.get(m.stem, "-")
        print(f"| {m.stem} | {muxes if muxes is not None else '-'} | " + " | ".join(cells) + " |"
              + (f" {FORMS.get(m.stem, '-')} |" if composed else ""))
        sys.stdout.flush()
    if a.json:
        pathlib.Path(a.json).parent.mkdir(parents=True, exist_ok=True)
        pathlib.Path(a.json).write_text(json.dumps(
            {"load": round(load, 1), "lowerings": lowerings, "models": results}, indent=1))


if __name__ == "__main__":
    main()
