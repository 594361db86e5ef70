#!/usr/bin/env python3
"""Run `dcs synth` on the SYNTCOMP safety games of INDEX.tsv and compare with the known answers.

For every game listed in INDEX.tsv (in --dir) this runs

    target/release/dcs synth GAME --json --timeout T [--engine NAME]

with a hard wall-clock kill at T + 5 s, measures the child's wall time and peak RSS, checks the
verdict against INDEX.tsv and prints a Markdown table next to AbsSynthe's times from
ABSSYNTHE_20s.tsv. Exit status: 0 when no verdict is wrong (timeouts and resource limits are not
wrong), 1 when some verdict is wrong, 2 on a setup problem (no index, no binary).

The `dcs` contract: the first stdout line is REALIZABLE or UNREALIZABLE; the exit status is 0
(realizable), 20 (unrealizable) or 3 (resource limit); with --json one JSON object follows (or is
the whole output); the last JSON object in stdout is read for `verdict`, `seconds` and
`peak_nodes`.

Python 3 standard library only.
"""

import argparse
import concurrent.futures
import csv
import json
import os
import signal
import statistics
import subprocess
import sys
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
    """Run `cmd`; return (exit status or None when killed, wall s, peak RSS MB, stdout, stderr)."""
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
    return code, wall, peak_mb, out, err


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


def main():
    root = repo_root()
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--dir", default=os.path.join(root, "..", "shared", "benchmarks", "syntcomp"),
                    help="folder with INDEX.tsv, ABSSYNTHE_20s.tsv and the games")
    ap.add_argument("--dcs", default=os.path.join(root, "target", "release", "dcs"),
                    help="the dcs binary (default: target/release/dcs)")
    ap.add_argument("--timeout", type=float, default=20.0, help="per-game timeout in seconds")
    ap.add_argument("--jobs", type=int, default=1, help="games run in parallel")
    ap.add_argument("--engine", default=None, help="passed as --engine NAME when given")
    ap.add_argument("--out", default=None, help="also write the table to this file")
    ap.add_argument("games", nargs="*", help="only games whose file name contains one of these")
    args = ap.parse_args()

    index_path = os.path.join(args.dir, "INDEX.tsv")
    if not os.path.exists(index_path):
        print("no INDEX.tsv in %s" % args.dir, file=sys.stderr)
        return 2
    if not os.access(args.dcs, os.X_OK):
        print("no executable dcs at %s (cargo build --release)" % args.dcs, file=sys.stderr)
        return 2
    index = read_tsv(index_path)
    if args.games:
        index = [r for r in index if any(g in r["file"] for g in args.games)]
    peer = {}
    peer_path = os.path.join(args.dir, "ABSSYNTHE_20s.tsv")
    if os.path.exists(peer_path):
        for r in read_tsv(peer_path):
            peer[r["file"]] = r

    timeout_arg = ("%g" % args.timeout)

    def job(row):
        game = os.path.join(args.dir, row["file"])
        cmd = [args.dcs, "synth", game, "--json", "--timeout", timeout_arg]
        if args.engine:
            cmd += ["--engine", args.engine]
        code, wall, mb, out, err = run_game(cmd, args.timeout + 5)
        verdict, obj = classify(code, out)
        res = {
            "row": row,
            "verdict": verdict,
            "wall": wall,
            "mb": mb,
            "peak_nodes": find_key(obj, "peak_nodes") if obj else None,
            "stderr": err.strip().splitlines()[-1:] if err.strip() else [],
        }
        print("%-40s %-14s %7.2fs" % (row["file"], verdict, wall), file=sys.stderr, flush=True)
        return res

    with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, args.jobs)) as ex:
        results = list(ex.map(job, index))

    header = ["game", "latches", "ands", "expected", "ours", "ok?", "our time (s)",
              "peak nodes", "peak MB", "AbsSynthe (s)"]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    solved = wrong = errors = limits = 0
    both_ours, both_peer = [], []
    faster = 0
    for r in results:
        row = r["row"]
        expected = row.get("status", "").strip().upper()
        ours = r["verdict"]
        if ours in VERDICTS:
            solved += 1
            if expected in VERDICTS and ours != expected:
                ok = "WRONG"
                wrong += 1
            elif expected in VERDICTS:
                ok = "yes"
            else:
                ok = "?"
        elif ours.startswith("ERROR"):
            ok = "error"
            errors += 1
        else:
            ok = "-"
            limits += 1
        p = peer.get(row["file"])
        peer_time = None
        peer_cell = ""
        if p is not None:
            pv = p.get("verdict", "").strip().upper()
            try:
                peer_time = float(p.get("wall_s", ""))
            except ValueError:
                peer_time = None
            if pv in VERDICTS:
                peer_cell = fmt_time(peer_time)
            else:
                peer_cell = pv.lower() or "?"
                peer_time = None
        if ok == "yes" and peer_time is not None:
            both_ours.append(r["wall"])
            both_peer.append(peer_time)
            if r["wall"] <= peer_time:
                faster += 1
        our_time = fmt_time(r["wall"])
        pn = r["peak_nodes"]
        cells = [row["file"], row.get("latches", ""), row.get("ands", ""),
                 expected.lower(), ours if ours not in VERDICTS else ours.lower(), ok,
                 our_time, "" if pn is None else str(pn), "%.1f" % r["mb"], peer_cell]
        lines.append("| " + " | ".join(cells) + " |")
    peer_solved = sum(1 for r in results
                      if peer.get(r["row"]["file"], {}).get("verdict", "").upper() in VERDICTS)
    lines.append("")
    lines.append("Solved %d of %d (AbsSynthe: %d), wrong %d, timeouts/limits %d, errors %d."
                 % (solved, len(results), peer_solved, wrong, limits, errors))
    if both_ours:
        lines.append("On the %d games both solved: median time ours %.2f s, AbsSynthe %.2f s; "
                     "ours at least as fast on %d."
                     % (len(both_ours), statistics.median(both_ours),
                        statistics.median(both_peer), faster))
    engine = args.engine or "default"
    lines.append("(timeout %s s, jobs %d, engine %s)" % (timeout_arg, args.jobs, engine))
    table = "\n".join(lines) + "\n"
    print(table, end="")
    if args.out:
        with open(args.out, "w", encoding="utf-8") as f:
            f.write(table)
    for r in results:
        if r["verdict"].startswith("ERROR") and r["stderr"]:
            print("%s: %s" % (r["row"]["file"], r["stderr"][0]), file=sys.stderr)
    return 1 if wrong else 0


if __name__ == "__main__":
    sys.exit(main())
