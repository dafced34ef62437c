#!/usr/bin/python3
"""Outcomes and failure modes per scene of a campaign's trials.jsonl (docs/results.md).

  failure_modes.py RESULTS/trials.jsonl [--planner forward_arc] [--list] [--by-pair]

Uses each trial's `failure_mode` (sim/failure_mode.h: collision_while_committed,
collision_at_rest, collision_tracking, collision_odometry_drift, stuck_no_feasible, no_progress,
too_slow); trials recorded before that field existed are shown as "?". --list prints every
failed trial; --by-pair one Markdown row per start-goal pair with a failed run (its runs and
their modes).
"""
import argparse
import collections
import json


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("trials")
    p.add_argument("--planner")
    p.add_argument("--list", action="store_true")
    p.add_argument("--by-pair", action="store_true")
    a = p.parse_args()
    rows = [json.loads(line) for line in open(a.trials) if line.strip()]
    if a.planner:
        rows = [r for r in rows if r["planner"] == a.planner]
    scenes = collections.OrderedDict()
    modes = set()
    for r in rows:
        s = scenes.setdefault(r["scene"], collections.Counter())
        s["trials"] += 1
        s[r["outcome"]] += 1
        if r["outcome"] != "success":
            m = r.get("failure_mode") or "?"
            s["mode:" + m] += 1
            modes.add(m)
    modes = sorted(modes)
    head = ["scene", "trials", "success", "collision", "timeout"] + modes
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    total = collections.Counter()
    for name, s in scenes.items():
        total.update(s)
        cells = [name, s["trials"], "%d (%.0f %%)" % (s["success"], 100.0 * s["success"] / s["trials"]),
                 s["collision"], s["timeout"]] + [s["mode:" + m] for m in modes]
        print("| " + " | ".join(str(c) for c in cells) + " |")
    if total["trials"]:
        cells = ["**all**", total["trials"],
                 "%d (%.1f %%)" % (total["success"], 100.0 * total["success"] / total["trials"]),
                 total["collision"], total["timeout"]] + [total["mode:" + m] for m in modes]
        print("| " + " | ".join(str(c) for c in cells) + " |")
    if a.list:
        print()
        for r in rows:
            if r["outcome"] != "success":
                print("%s pair %d run %d: %s %s (goal %.1f m away, %.0f s, %d/%d rounds without a "
                      "feasible plan)" % (r["scene"], r["pair"], r["run"], r["outcome"],
                                          r.get("failure_mode", "?"), r["final_goal_distance_m"],
                                          r["flight_time_s"], r["rounds_no_feasible"], r["rounds"]))
    if a.by_pair:
        pairs = collections.OrderedDict()
        for r in sorted(rows, key=lambda r: (list(scenes).index(r["scene"]), r["pair"], r["run"])):
            if r["outcome"] != "success":
                pairs.setdefault((r["scene"], r["pair"]), []).append(
                    "r%d %s" % (r["run"], r.get("failure_mode") or "?"))
        print()
        print("| scene | pair | failed runs |")
        print("|---|---|---|")
        for (scene, pair), runs in pairs.items():
            print("| %s | %d | %s |" % (scene, pair, ", ".join(runs)))


if __name__ == "__main__":
    main()
