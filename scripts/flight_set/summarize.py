#!/usr/bin/env python3
"""Summarize flight-set directories (scripts/flight_set/run.sh) side by side: per group
success / collisions / mean flight time, then the time breakdown (sim/metrics.h) over the
flights that every directory completed."""
import json
import os
import sys

PARTS = ("take_off", "cruise", "below_80pct", "narrow_pass", "turning_in_place", "at_rest",
         "goal_approach")


def load(d):
    out = {}
    for n in sorted(os.listdir(d)):
        p = os.path.join(d, n, "result.json")
        if os.path.exists(p):
            with open(p) as f:
                out[n] = json.load(f)
    return out


def group(name):
    return name.rsplit("_p", 1)[0] if name.startswith("f_") else "disaster"


def main(dirs):
    if not dirs:
        print("usage: summarize.py DIR [DIR ...]", file=sys.stderr)
        return 2
    data = [load(d) for d in dirs]
    names = sorted(set().union(*data))
    print("| group | " + " | ".join(dirs) + " |")
    print("| --- " * (len(dirs) + 1) + "|")
    for g in sorted({group(n) for n in names}):
        row = [g]
        for d in data:
            rs = [d[n] for n in names if group(n) == g and n in d]
            ok = [r for r in rs if r["outcome"] == "success"]
            coll = sum(r["outcome"] == "collision" for r in rs)
            t = sum(r["flight_time_s"] for r in ok) / max(len(ok), 1)
            row.append("%d/%d, %d coll, %.1f s" % (len(ok), len(rs), coll, t))
        print("| " + " | ".join(row) + " |")
    for kind, label in (("f_", "forest"), ("d_", "disaster")):
        common = [n for n in names if n.startswith(kind) and
                  all(n in d and d[n]["outcome"] == "success" for d in data)]
        if not common:
            continue
        print("\n%s: %d flights all completed" % (label, len(common)))
        print("| dir | flight time | " + " | ".join(PARTS) + " | effort |")
        print("| --- " * (len(PARTS) + 3) + "|")
        for dname, d in zip(dirs, data):
            mean = lambda k: sum(d[n].get(k, float("nan")) for n in common) / len(common)
            print("| %s | %.1f | " % (dname, mean("flight_time_s")) +
                  " | ".join("%.1f" % mean("time_%s_s" % p) for p in PARTS) +
                  " | %.0f |" % mean("control_effort"))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
