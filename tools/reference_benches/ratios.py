#!/usr/bin/env python3
"""Prints ours / anchor time ratios from one run_all.sh log folder.

Reads $LOGDIR/ours_cputime.txt (ours, timed like the anchors) and
$LOGDIR/pinocchio.txt, $LOGDIR/mujoco.txt (the anchors, same run, same
machine) and, for every id of ours that an anchor also measured (an anchor
row whose name starts with the id: Pinocchio's variants such as
"crba/puma560 (upper tri, LOCAL)"), prints both thread-CPU minima,
ours / anchor time (< 1: ours is faster) and its inverse, our rate / the
anchor's (the form of issue 19's tick target, e.g. step_ct ≥ 0.5); then,
for each of our step_ct/X with a step_engine/X, our own part of the tick,
(step_ct − step_engine) / step_engine (issue 19: ≤ 10 % of the engine step).
Standard library only.

    python3 tools/reference_benches/ratios.py LOGDIR
"""
import re
import sys
from pathlib import Path

ROW = re.compile(r"^(?P<name>\S+(?: \([^)]*\)| \+\S+)?)\s+wall median\s+[\d.]+\s+(?P<unit>ns|us)(?:/step)?.*?cpu median\s+[\d.]+(?: ns)?\s+\[min\s+(?P<min>[\d.]+)\]")
SCALE = {"ns": 1e-9, "us": 1e-6}


def rows(path):
    """(name, CPU-time minimum [s]) of every timed row of a log."""
    out = []
    if not path.exists():
        return out
    for line in path.read_text().splitlines():
        m = ROW.match(line.strip())
        if m:
            out.append((m["name"], float(m["min"]) * SCALE[m["unit"]]))
    return out


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    log = Path(sys.argv[1])
    ours = rows(log / "ours_cputime.txt")
    if not ours:
        sys.exit(f"{log}/ours_cputime.txt: no timed rows (run tools/reference_benches/run_all.sh first)")
    anchors = [(a, rows(log / f"{a.lower()}.txt")) for a in ("Pinocchio", "MuJoCo")]
    print(f"{'id':28} {'ours':>10} {'anchor':>10}  ours/anchor  rate ratio  anchor row")
    for name, t in ours:
        for anchor, table in anchors:
            for other, u in table:
                if other == name or other.startswith(name + " "):
                    print(f"{name:28} {t * 1e6:9.3f}µs {u * 1e6:9.3f}µs  {t / u:10.2f}  {u / t:10.2f}  {anchor} {other}")
    ours_by_name = dict(ours)
    for name, t in ours:
        engine = ours_by_name.get(name.replace("step_ct/", "step_engine/", 1))
        if name.startswith("step_ct/") and engine:
            print(f"our part of {name}: {(t - engine) * 1e6:.3f} µs = {(t - engine) / engine * 100:.0f} % of step_engine ({engine * 1e6:.3f} µs)")


if __name__ == "__main__":
    main()
