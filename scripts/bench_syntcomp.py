#!/usr/bin/env python3
"""Run `dcs synth` on the SYNTCOMP safety games of INDEX.tsv and compare with the known answers.

For every game listed in INDEX.tsv (in --dir) and every engine of --engines this runs

    target/release/dcs synth GAME --json --timeout T --engine NAME

with a hard wall-clock kill at T + 5 s, measures the child's wall time, CPU time and peak RSS
(getrusage of the child), reads its internal time (`seconds.total` of the JSON report: parse,
encode, solve and triangulate, without process start, like AbsSynthe's own timer) and checks
the verdict against INDEX.tsv. For every game some engine found realizable it then runs

    target/release/hdlgen --target aiger GAME --minimize --timeout B -o OUT.aag

once (hdlgen solves under the sifting engine and triangulates in its order, then passes the
controller alone through ABC and proves it equal with BDDs) and reports the AND gates of the
written circuit in SYNTCOMP's solution format: the specification's lines kept verbatim, each
controllable input redefined as an AND gate, the controller's gates added; this is how
SYNTCOMP and AbsSynthe count. The circuit is checked here with SYNTCOMP's syntactic rule (the
uncontrollable inputs are the inputs, every line of the specification that reads no
controllable input is in the solution); `make abc-check` model-checks the same circuits. It
prints a Markdown table next to AbsSynthe's row from ABSSYNTHE_20s.tsv, with totals. Exit status: 0
when no verdict is wrong (timeouts and resource limits are not wrong), 1 when some verdict is
wrong or a reported circuit breaks the syntactic rule, 2 on a setup problem (no index, no
binary).

The `dcs` contract: the first stdout line is REALIZABLE or UNREALIZABLE; the exit status is 0
(realizable), 20 (unrealizable) or 3 (resource limit); with --json one JSON object follows (or is
the whole output); the last JSON object in stdout is read for `verdict`, `seconds.total` and
`peak_nodes`.

Games run --jobs at a time (each game's engines one after the other).

Python 3 standard library only.
"""

import argparse
import concurrent.futures
import csv
import json
import os
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
import time

VERDICTS = ("REALIZABLE", "UNREALIZABLE")
EXIT_VERDICT = {0: "REALIZABLE", 20: "UNREALIZABLE", 3: "LIMIT"}


def repo_root():
    return os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def read_tsv(path):
    with open(path, newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f, delimiter="\t"))
    return [r for r in rows if r.get("file")]


def last_json_object(text):
    """The last top-level JSON object (a dict) in `text`, or None."""
    decoder = json.JSONDecoder()
    found = None
    i = 0
    while True:
        j = text.find("{", i)
        if j < 0:
            return found
        try:
            obj, end = decoder.raw_decode(text, j)
        except ValueError:
            i = j + 1
            continue
        if isinstance(obj, dict):
            found = obj
        i = end


def find_key(obj, key):
    """Value of `key` in a JSON object, searched depth-first through nested objects."""
    if isinstance(obj, dict):
        if key in obj:
            return obj[key]
        for v in obj.values():
            r = find_key(v, key)
            if r is not None:
                return r
    return None


def run_game(cmd, hard_limit):
    """Run `cmd`; return (exit status or None when killed, wall s, peak RSS MB, stdout, stderr,
    CPU s (user + system))."""
    start = time.monotonic()
    proc = subprocess.Popen(
        cmd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        stdin=subprocess.DEVNULL,
        start_new_session=True,
    )
    out_chunks, err_chunks = [], []

    def drain(stream, sink):
        for chunk in iter(lambda: stream.read(65536), b""):
            sink.append(chunk)
        stream.close()

    readers = [
        threading.Thread(target=drain, args=(proc.stdout, out_chunks), daemon=True),
        threading.Thread(target=drain, args=(proc.stderr, err_chunks), daemon=True),
    ]
    for t in readers:
        t.start()
    killed = False
    status = rusage = None
    while True:
        pid, status, rusage = os.wait4(proc.pid, os.WNOHANG)
        if pid == proc.pid:
            break
        if not killed and time.monotonic() - start > hard_limit:
            killed = True
            try:
                os.killpg(proc.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        time.sleep(0.02)
    wall = time.monotonic() - start
    for t in readers:
        t.join(timeout=5)
    # wait4 reaped the child: tell Popen so that it does not try again.
    proc.returncode = os.waitstatus_to_exitcode(status)
    peak_mb = rusage.ru_maxrss / 1024.0  # Linux: kilobytes
    code = None if killed else proc.returncode
    out = b"".join(out_chunks).decode("utf-8", "replace")
    err = b"".join(err_chunks).decode("utf-8", "replace")
    cpu = rusage.ru_utime + rusage.ru_stime
    return code, wall, peak_mb, out, err, cpu


def classify(code, out):
    """Our verdict: REALIZABLE, UNREALIZABLE, LIMIT, TIMEOUT or ERROR(...)."""
    if code is None:
        return "TIMEOUT", None
    obj = last_json_object(out)
    lines = out.splitlines()
    first = lines[0].strip() if lines else ""
    verdict = first if first in VERDICTS else None
    if verdict is None and obj is not None:
        v = find_key(obj, "verdict")
        if isinstance(v, str) and v.upper() in VERDICTS:
            verdict = v.upper()
    by_exit = EXIT_VERDICT.get(code)
    if verdict is None:
        if by_exit == "LIMIT":
            return "LIMIT", obj
        return "ERROR(exit %d)" % code, obj
    if by_exit != verdict:
        return "ERROR(%s but exit %d)" % (verdict, code), obj
    return verdict, obj


def fmt_time(x):
    return "" if x is None else "%.2f" % x


def aag_ands(path):
    """The A field of an AIGER header (ASCII or binary), or None."""
    try:
        with open(path, "rb") as f:
            fields = f.readline().split()
        return int(fields[5])
    except (OSError, ValueError, IndexError):
        return None


def aag_lines(path):
    """The stripped lines of an ASCII AIGER file, or None."""
    try:
        with open(path, encoding="utf-8", errors="replace") as f:
            return [l.strip() for l in f]
    except OSError:
        return None


def syntactic_check(spec_path, sol_path):
    """SYNTCOMP's syntactic rule for a solution (as its checker applies it): the solution's
    inputs are the specification's uncontrollable inputs, and every definition line of the
    specification (latch, output or AND gate line) that mentions no controllable input
    literal appears in the solution. Returns None when it holds, else the reason."""
    spec, sol = aag_lines(spec_path), aag_lines(sol_path)
    if not spec or not sol:
        return "unreadable"
    try:
        m, i, l, o, a = (int(x) for x in spec[0].split()[1:6])
        si = int(sol[0].split()[2])
    except (ValueError, IndexError):
        return "bad header"
    inputs = [int(x) for x in spec[1:1 + i]]
    control = set()
    for line in spec[1 + i + l + o + a:]:
        if line == "c":
            break
        f = line.split(None, 1)
        if len(f) == 2 and f[0].startswith("i") and f[0][1:].isdigit():
            k = int(f[0][1:])
            if f[1].startswith("controllable") and k < len(inputs):
                control.add(inputs[k])
    plain = set(inputs) - control
    if set(int(x) for x in sol[1:1 + si]) != plain:
        return "inputs differ"
    defs = set(sol[1 + si:])
    for line in spec[1 + i:1 + i + l + o + a]:
        lits = set(int(x) for x in line.split())
        if lits.isdisjoint(control) and line not in defs:
            return "specification line missing: %s" % line
    return None


def summarize(name, results, key, peer):
    """Totals for one engine (`key` into each result's `runs`)."""
    solved = wrong = errors = 0
    ours, theirs, ours_cpu, ours_int = [], [], [], []
    faster = faster_int = 0
    max_mb = 0.0
    for r in results:
        run = r["runs"][key]
        expected = r["row"].get("status", "").strip().upper()
        max_mb = max(max_mb, run["mb"])
        if run["verdict"] in VERDICTS:
            solved += 1
            if expected in VERDICTS and run["verdict"] != expected:
                wrong += 1
        elif run["verdict"].startswith("ERROR"):
            errors += 1
        p = peer.get(r["row"]["file"])
        if p is None or run["verdict"] not in VERDICTS:
            continue
        pv = p.get("verdict", "").strip().upper()
        if pv not in VERDICTS:
            continue
        try:
            pt = float(p.get("wall_s", ""))
        except ValueError:
            continue
        internal = run["internal"] if run["internal"] is not None else run["wall"]
        ours.append(run["wall"])
        ours_cpu.append(run["cpu"])
        ours_int.append(internal)
        theirs.append(pt)
        faster += int(run["wall"] <= pt)
        # AbsSynthe's times have two decimals: compare ours rounded the same way.
        faster_int += int(round(internal, 2) <= pt)
    line = ("**%s**: solved %d of %d, wrong %d, errors %d, peak memory max %.0f MB"
            % (name, solved, len(results), wrong, errors, max_mb))
    if ours:
        line += ("; on the %d games AbsSynthe also solves: median internal %.2f s (%.4f s; "
                 "%d under 0.005 s), wall %.2f s, cpu %.2f s vs AbsSynthe %.2f s (internal); "
                 "at least as fast on %d (internal) and %d (wall)"
                 % (len(ours), statistics.median(ours_int), statistics.median(ours_int),
                    sum(1 for t in ours_int if t < 0.005), statistics.median(ours),
                    statistics.median(ours_cpu), statistics.median(theirs), faster_int, faster))
    line += "."
    return line, wrong


def summarize_ands(results, peer):
    """The controller line: our SYNTCOMP-form counts against AbsSynthe's."""
    smaller = compared = 0
    bigger = []
    for r in results:
        a = r.get("ands")
        if a is None or a["ands"] is None or a["syntax"] is not None:
            continue
        try:
            pa = int(peer.get(r["row"]["file"], {}).get("out_ands", ""))
        except ValueError:
            continue
        compared += 1
        if a["ands"] <= pa:
            smaller += 1
        else:
            bigger.append(r["row"]["file"].replace(".aag", ""))
    realizable = sum(1 for r in results
                     if r["row"].get("status", "").strip().upper() == "REALIZABLE")
    with_peer = sum(1 for r in results
                    if r["row"].get("status", "").strip().upper() == "REALIZABLE"
                    and peer.get(r["row"]["file"], {}).get("out_ands", "").strip())
    return ("**controllers** (`hdlgen --target aiger --minimize`, SYNTCOMP form): AND count at "
            "most AbsSynthe's on %d of the %d realizable games with both counts (%d realizable "
            "games have an AbsSynthe count, %d are realizable)%s."
            % (smaller, compared, with_peer, realizable,
               "; above on " + ", ".join(bigger) if bigger else ""))


def main():
    root = repo_root()
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--dir", default=os.path.join(root, "..", "shared", "benchmarks", "syntcomp"),
                    help="folder with INDEX.tsv, ABSSYNTHE_20s.tsv and the games")
    ap.add_argument("--dcs", default=os.path.join(root, "target", "release", "dcs"),
                    help="the dcs binary (default: target/release/dcs)")
    ap.add_argument("--hdlgen", default=os.path.join(root, "target", "release", "hdlgen"),
                    help="the hdlgen binary, for controller AND counts (skipped when missing)")
    ap.add_argument("--timeout", type=float, default=20.0, help="per-game timeout in seconds")
    ap.add_argument("--jobs", type=int, default=1, help="games run in parallel")
    ap.add_argument("--engines", default="biodivine,oxidd,sifting",
                    help="comma-separated engines, one column group each")
    ap.add_argument("--engine", default=None, help="one engine only (same as --engines NAME)")
    ap.add_argument("--extra", default="", help="more dcs synth arguments, space-separated")
    ap.add_argument("--no-ands", action="store_true", help="skip the hdlgen AND counts")
    ap.add_argument("--ands-budget", type=float, default=None,
                    help="hdlgen's --timeout for the AND counts (default: --timeout)")
    ap.add_argument("--no-minimize", action="store_true",
                    help="count the controller without ABC (no --minimize)")
    ap.add_argument("--out", default=None, help="also write the table to this file")
    ap.add_argument("games", nargs="*", help="only games whose file name contains one of these")
    args = ap.parse_args()
    engines = [args.engine] if args.engine else [e for e in args.engines.split(",") if e]

    index_path = os.path.join(args.dir, "INDEX.tsv")
    if not os.path.exists(index_path):
        print("no INDEX.tsv in %s" % args.dir, file=sys.stderr)
        return 2
    if not os.access(args.dcs, os.X_OK):
        print("no executable dcs at %s (cargo build --release)" % args.dcs, file=sys.stderr)
        return 2
    want_ands = not args.no_ands and os.access(args.hdlgen, os.X_OK)
    index = read_tsv(index_path)
    if args.games:
        index = [r for r in index if any(g in r["file"] for g in args.games)]
    peer = {}
    peer_path = os.path.join(args.dir, "ABSSYNTHE_20s.tsv")
    if os.path.exists(peer_path):
        for r in read_tsv(peer_path):
            peer[r["file"]] = r

    timeout_arg = ("%g" % args.timeout)
    scratch = tempfile.mkdtemp(prefix="bench-syntcomp-")

    ands_budget = args.ands_budget if args.ands_budget is not None else args.timeout

    def run_one(row, engine):
        game = os.path.join(args.dir, row["file"])
        cmd = [args.dcs, "synth", game, "--json", "--timeout", timeout_arg, "--engine", engine
               ] + [a for a in args.extra.split(" ") if a]
        code, wall, mb, out, err, cpu = run_game(cmd, args.timeout + 5)
        verdict, obj = classify(code, out)
        internal = None
        secs = obj.get("seconds") if isinstance(obj, dict) else None
        if isinstance(secs, dict) and isinstance(secs.get("total"), (int, float)):
            internal = float(secs["total"])
        print("%-40s %-10s %-14s %7.2fs (cpu %6.2fs, internal %s) %7.1f MB"
              % (row["file"], engine, verdict, wall, cpu, fmt_time(internal), mb),
              file=sys.stderr, flush=True)
        return {
            "verdict": verdict, "wall": wall, "cpu": cpu, "mb": mb, "internal": internal,
            "peak_nodes": find_key(obj, "peak_nodes") if obj else None,
            "stderr": err.strip().splitlines()[-1:] if err.strip() else [],
        }

    def count_ands(row):
        """hdlgen's SYNTCOMP-form circuit of a realizable game: AND count, seconds, and the
        syntactic check (None when it holds)."""
        game = os.path.join(args.dir, row["file"])
        aag = os.path.join(scratch, row["file"] + ".solution.aag")
        cmd = [args.hdlgen, "--target", "aiger", game, "-o", aag, "--timeout",
               "%g" % ands_budget, "--max-memory", "450"]
        if not args.no_minimize:
            cmd.append("--minimize")
        code, wall, _mb, out, err, _cpu = run_game(cmd, ands_budget + 10)
        res = {"ands": None, "seconds": wall, "syntax": None, "why": None}
        if code != 0:
            last = (err.strip().splitlines() or ["killed"])[-1]
            res["why"] = "hdlgen exit %s: %s" % (code, last[:80])
            return res
        res["ands"] = aag_ands(aag)
        res["syntax"] = syntactic_check(game, aag)
        print("%-40s hdlgen     %s ANDs in %.2fs%s"
              % (row["file"], res["ands"], wall,
                 "" if res["syntax"] is None else " SYNTAX: " + res["syntax"]),
              file=sys.stderr, flush=True)
        return res

    def job(row):
        runs = {e: run_one(row, e) for e in engines}
        ands = None
        if want_ands and any(r["verdict"] == "REALIZABLE" for r in runs.values()):
            ands = count_ands(row)
        return {"row": row, "runs": runs, "ands": ands}

    with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, args.jobs)) as ex:
        results = list(ex.map(job, index))

    header = ["game", "latches", "ands", "expected"]
    for e in engines:
        header += ["%s" % e, "s", "cpu s", "int. s", "MB"]
    header += ["ctl ANDs"]
    header += ["AbsSynthe", "s", "MB", "ctl ANDs"]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for r in results:
        row = r["row"]
        expected = row.get("status", "").strip().upper()
        cells = [row["file"], row.get("latches", ""), row.get("ands", ""), expected.lower()]
        for e in engines:
            run = r["runs"][e]
            v = run["verdict"]
            if v in VERDICTS:
                mark = "WRONG " if expected in VERDICTS and v != expected else ""
                shown = mark + ("real" if v == "REALIZABLE" else "unreal")
            else:
                shown = v.lower()
            cells += [shown, fmt_time(run["wall"]), fmt_time(run["cpu"]),
                      fmt_time(run["internal"]), "%.0f" % run["mb"]]
        a = r.get("ands")
        if a is None or a["ands"] is None:
            cells += [""]
        else:
            cells += [("" if a["syntax"] is None else "SYNTAX? ") + str(a["ands"])]
        p = peer.get(row["file"])
        if p is None:
            cells += ["", "", "", ""]
        else:
            pv = p.get("verdict", "").strip().upper()
            shown = {"REALIZABLE": "real", "UNREALIZABLE": "unreal"}.get(pv, pv.lower() or "?")
            cells += [shown, p.get("wall_s", "") if pv in VERDICTS else "",
                      p.get("peak_mb", ""), p.get("out_ands", "")]
        lines.append("| " + " | ".join(cells) + " |")
    lines.append("")
    any_wrong = 0
    for e in engines:
        line, wrong = summarize(e, results, e, peer)
        any_wrong += wrong
        lines.append(line)
    if want_ands:
        lines.append(summarize_ands(results, peer))
        any_wrong += sum(1 for r in results
                         if r.get("ands") and r["ands"]["ands"] is not None
                         and r["ands"]["syntax"] is not None)
    peer_solved = sum(1 for r in results
                      if peer.get(r["row"]["file"], {}).get("verdict", "").upper() in VERDICTS)
    lines.append("**AbsSynthe**: solved %d of %d." % (peer_solved, len(results)))
    lines.append("")
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    lines.append("(timeout %s s wall, %d games in parallel, engines %s, load average %.1f at "
                 "the end on %d cores%s)"
                 % (timeout_arg, args.jobs, ", ".join(engines), load, os.cpu_count() or 0,
                    (", extra: " + args.extra) if args.extra else ""))
    if want_ands:
        lines.append("(ctl ANDs: hdlgen --target aiger%s --timeout %g, one run per realizable "
                     "game)" % ("" if args.no_minimize else " --minimize", ands_budget))
    table = "\n".join(lines) + "\n"
    print(table, end="")
    if args.out:
        os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
        with open(args.out, "w", encoding="utf-8") as f:
            f.write(table)
    shutil.rmtree(scratch, ignore_errors=True)
    for r in results:
        for e in engines:
            run = r["runs"][e]
            if run["verdict"].startswith("ERROR") and run["stderr"]:
                print("%s (%s): %s" % (r["row"]["file"], e, run["stderr"][0]), file=sys.stderr)
        a = r.get("ands")
        if a and a["why"]:
            print("%s (hdlgen): %s" % (r["row"]["file"], a["why"]), file=sys.stderr)
        if a and a["syntax"]:
            print("%s (hdlgen): not SYNTCOMP syntax: %s" % (r["row"]["file"], a["syntax"]),
                  file=sys.stderr)
    return 1 if any_wrong else 0


if __name__ == "__main__":
    sys.exit(main())
