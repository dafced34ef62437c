#!/usr/bin/python3
"""The campaign report: figures (PNG + SVG), index.html, summary.md and summary.json from the
trials.jsonl lines of one or more campaign directories (docs/report.md).

  report.py DIR [DIR ...] --out RDIR [--arcnav BIN] [--no-obstacles]
            [--cell-density R] [--cell-speed V]
  report.py --check RDIR      # every figure is a valid PNG/SVG and index.html shows it

Exit status: 0 done, 2 bad input (the message names the file and line), 1 anything else.
"""
import argparse
import collections
import html
import json
import math
import os
import struct
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET

OUTCOMES = ("success", "collision", "timeout")
KNOWN_OUTCOMES = OUTCOMES + ("error",)  # "error": the trial function threw (campaign.h)
OUTCOME_COLOURS = {"success": "#2a9d55", "collision": "#d1362f", "timeout": "#f0a202",
                   "error": "#7f7f7f"}
PLANNER_LABELS = {"forward_arc": "Forward-Arc", "rappids": "RAPPIDS", "florence": "Florence"}
PLANNER_COLOURS = {"forward_arc": "#0072B2", "rappids": "#D55E00", "florence": "#009E73"}
EXTRA_COLOURS = ["#CC79A7", "#56B4E9", "#E69F00", "#000000", "#999999"]
PLANNER_ORDER = ["forward_arc", "rappids", "florence"]
REQUIRED = ("trial_id", "planner", "scene", "outcome")
METRICS = (("flight_time_s", "flight time [s]", False),
           ("path_length_m", "path length [m]", False),
           ("control_effort", "control effort $\\int\\|j\\|^2 dt$ [m$^2$/s$^5$]", True))


class InputProblem(Exception):
    """Malformed input: reported as `report: error: ...`, exit status 2."""


def warn(msg):
    print("report: warning: " + msg, file=sys.stderr)


# ---------------------------------------------------------------------------- reading


def read_trials(directory):
    """The records of DIR/trials.jsonl and notes on what was tolerated."""
    path = os.path.join(directory, "trials.jsonl")
    if not os.path.isdir(directory):
        raise InputProblem("%s: not a directory" % directory)
    if not os.path.isfile(path):
        raise InputProblem("%s: no trials.jsonl (is it a campaign directory?)" % directory)
    with open(path, "rb") as f:
        data = f.read()
    lines = data.split(b"\n")
    complete = data.endswith(b"\n")
    if complete:
        lines.pop()  # the empty string after the final newline
    records, torn = [], False
    for i, raw in enumerate(lines):
        lineno = i + 1
        last = i == len(lines) - 1
        if not raw.strip():
            continue
        try:
            rec = json.loads(raw.decode("utf-8"))
            if not isinstance(rec, dict):
                raise ValueError("not a JSON object")
        except (ValueError, UnicodeDecodeError) as e:
            # A campaign killed mid-write; the campaign repairs it on resume. A valid last
            # line without its newline is complete as far as we can tell: it is kept.
            if last:
                warn("%s:%d: torn last line ignored (%s)" % (path, lineno, e))
                torn = True
                continue
            raise InputProblem("%s:%d: bad JSON line: %s" % (path, lineno, e))
        if rec.get("outcome") == "error":
            fill_error_record(rec)
        for key in REQUIRED:
            if key not in rec:
                raise InputProblem("%s:%d: missing field '%s'" % (path, lineno, key))
        if rec["outcome"] not in KNOWN_OUTCOMES:
            raise InputProblem("%s:%d: unknown outcome '%s' (expected one of %s)" %
                               (path, lineno, rec["outcome"], ", ".join(KNOWN_OUTCOMES)))
        rec["_where"] = "%s:%d" % (path, lineno)
        rec["_dir"] = directory
        records.append(rec)
    if not records:
        raise InputProblem("%s: no trials (empty file)" % path)
    return records, {"dir": directory, "path": path, "lines": len(records), "torn_last_line": torn}


def fill_error_record(rec):
    """An error record of an older campaign holds only trial_id, outcome and error: its
    planner, scene and cell come from the trial id, scene[/dD]/vV/PLANNER/sS/pP/rR (the scene
    may itself contain '/', as mesh:PATH does, so it is read from the right)."""
    fields = parse_trial_id(str(rec.get("trial_id", "")))
    # An id that does not parse still counts, as an error of an unknown trial.
    for k, v in (fields or {"planner": "unknown", "scene": "unknown", "speed_mps": 0.0,
                            "density_per_m2": 0.0, "seed": 0, "pair": 0, "run": 0}).items():
        rec.setdefault(k, v)


def parse_trial_id(trial_id):
    """The fields of a campaign trial id (campaign.cc), or None."""
    parts = trial_id.split("/")
    if len(parts) < 6:
        return None
    tail = parts[-5:]
    head = parts[:-5]
    try:
        fields = {"speed_mps": float(tail[0][1:]), "planner": tail[1], "seed": int(tail[2][1:]),
                  "pair": int(tail[3][1:]), "run": int(tail[4][1:])}
        density = 0.0
        if len(head) > 1 and head[-1].startswith("d"):
            density = float(head[-1][1:])
            head = head[:-1]
    except ValueError:
        return None
    fields["scene"] = "/".join(head)
    fields["density_per_m2"] = density
    return fields


def load(directories):
    trials, sources, seen, duplicates = [], [], {}, 0
    for d in directories:
        recs, info = read_trials(d)
        spec = find_spec(d)
        if spec:
            info["spec_file"], info["spec_text"] = spec
        sources.append(info)
        for r in recs:
            tid = r["trial_id"]
            if tid in seen:
                duplicates += 1
                if strip(seen[tid]) != strip(r):
                    warn("%s: trial %s already read from %s with different results; kept the "
                         "first" % (r["_where"], tid, seen[tid]["_where"]))
                continue
            seen[tid] = r
            trials.append(r)
    return trials, sources, duplicates


def strip(r):
    return {k: v for k, v in r.items() if k not in ("_where", "_dir", "replay", "wall_time_s",
                                                    "realtime_factor", "render_ms_mean") and
            not k.startswith("planner_ms")}


def find_spec(directory):
    """A copy of the campaign spec, if one was left in the directory."""
    for name in ("spec.yaml", "campaign.yaml", "campaign_spec.yaml"):
        p = os.path.join(directory, name)
        if os.path.isfile(p):
            with open(p) as f:
                return name, f.read()
    yamls = sorted(n for n in os.listdir(directory) if n.endswith((".yaml", ".yml")))
    if len(yamls) == 1:
        with open(os.path.join(directory, yamls[0])) as f:
            return yamls[0], f.read()
    return None


# ---------------------------------------------------------------------------- statistics


def planner_order(trials):
    names = sorted({t["planner"] for t in trials})
    return [p for p in PLANNER_ORDER if p in names] + [p for p in names if p not in PLANNER_ORDER]


def planner_label(p):
    return PLANNER_LABELS.get(p, p)


def planner_colour(p, planners):
    if p in PLANNER_COLOURS:
        return PLANNER_COLOURS[p]
    extra = [q for q in planners if q not in PLANNER_COLOURS]
    return EXTRA_COLOURS[extra.index(p) % len(EXTRA_COLOURS)]


def is_forest(t):
    return t["scene"] == "forest"


def num(t, key):
    v = t.get(key)
    if isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v):
        return float(v)
    return None


def stats(group):
    c = collections.Counter(t["outcome"] for t in group)
    n = sum(c[o] for o in OUTCOMES)  # rates exclude infrastructure errors
    s = {"trials": len(group), "n": n}
    for o in KNOWN_OUTCOMES:
        s[o] = c[o]
    for o in OUTCOMES:
        s[o + "_rate"] = (c[o] / n) if n else None
    succ = [t for t in group if t["outcome"] == "success"]
    for key in [k for k, _, _ in METRICS] + [k for k, _, _ in TIME_PARTS]:
        vals = [v for v in (num(t, key) for t in succ) if v is not None]
        s["mean_" + key] = (sum(vals) / len(vals)) if vals else None
    return s


def group_by(trials, keyf):
    g = collections.OrderedDict()
    for t in sorted(trials, key=lambda t: keyf(t)):
        g.setdefault(keyf(t), []).append(t)
    return g


# ---------------------------------------------------------------------------- figures


class Figures:
    def __init__(self, out_dir):
        self.out_dir = out_dir
        self.entries = []  # (stem, caption)

    def save(self, fig, stem, caption):
        fig.savefig(os.path.join(self.out_dir, stem + ".png"), dpi=150)
        fig.savefig(os.path.join(self.out_dir, stem + ".svg"))
        self.plt.close(fig)
        self.entries.append((stem, caption))


def fmt_speed(v):
    return ("%g" % v)


def rate_matrices(figs, forest, planners):
    import numpy as np
    plt = figs.plt
    speeds = sorted({t["speed_mps"] for t in forest})
    densities = sorted({t["density_per_m2"] for t in forest})
    cmaps = {"success": "Greens", "collision": "Reds", "timeout": "Oranges"}
    for outcome in OUTCOMES:
        w = max(3.2, 0.9 * len(speeds) + 1.6)
        fig, axes = plt.subplots(1, len(planners), figsize=(w * len(planners) + 0.8,
                                                             0.8 * len(densities) + 2.0),
                                 squeeze=False, constrained_layout=True)
        im = None
        for ax, p in zip(axes[0], planners):
            m = np.full((len(densities), len(speeds)), np.nan)
            counts = np.zeros_like(m)
            for i, d in enumerate(densities):
                for j, v in enumerate(speeds):
                    g = [t for t in forest if t["planner"] == p and t["density_per_m2"] == d and
                         t["speed_mps"] == v]
                    s = stats(g)
                    counts[i, j] = s["n"]
                    if s["n"]:
                        m[i, j] = s[outcome + "_rate"]
            im = ax.imshow(m, cmap=cmaps[outcome], vmin=0.0, vmax=1.0, origin="lower",
                           aspect="auto")
            for i in range(len(densities)):
                for j in range(len(speeds)):
                    if counts[i, j] == 0:
                        ax.text(j, i, "—", ha="center", va="center", fontsize=9, color="0.5")
                        continue
                    r = m[i, j]
                    ax.text(j, i, "%.0f%%\nn=%d" % (100 * r, counts[i, j]), ha="center",
                            va="center", fontsize=9, color="white" if r > 0.6 else "black")
            ax.set_xticks(range(len(speeds)))
            ax.set_xticklabels([fmt_speed(v) for v in speeds])
            ax.set_yticks(range(len(densities)))
            ax.set_yticklabels(["%g" % d for d in densities])
            ax.set_xlabel("speed [m/s]")
            ax.set_title(planner_label(p), color=planner_colour(p, planners), fontweight="bold")
        axes[0][0].set_ylabel("density $\\rho$ [trunks/m$^2$]")
        cb = fig.colorbar(im, ax=list(axes[0]), shrink=0.9)
        cb.set_label("%s rate" % outcome)
        cb.ax.yaxis.set_major_formatter(figs.PercentFormatter(1.0))
        fig.suptitle("Forest: %s rate over speed × density" % outcome)
        figs.save(fig, "rate_%s" % outcome,
                  "%s rate per planner over speed × obstacle density (forest); each cell: rate "
                  "and number of trials n" % outcome.capitalize())


def violin_panel(ax, groups, planners, labels, log):
    """groups[(x index, planner)] = values; violins side by side per x, coloured by planner."""
    import numpy as np
    width = 0.8 / max(1, len(planners))
    for (xi, p), vals in groups.items():
        if not vals:
            continue
        k = planners.index(p)
        pos = xi - 0.4 + width * (k + 0.5)
        c = planner_colour(p, planners)
        vals = np.asarray(vals, dtype=float)
        data = np.log10(vals) if log else vals
        if len(vals) >= 2 and np.ptp(data) > 1e-9:
            parts = ax.violinplot([data], positions=[pos], widths=width * 0.9,
                                  showextrema=False)
            for b in parts["bodies"]:
                b.set_facecolor(c)
                b.set_edgecolor(c)
                b.set_alpha(0.45)
        med = np.median(data)
        q1, q3 = np.percentile(data, [25, 75])
        ax.vlines(pos, q1, q3, color=c, lw=3)
        ax.plot(pos, med, "o", color="white", mec=c, ms=4, zorder=3)
        ax.scatter(np.full(len(data), pos), data, s=3, color=c, alpha=0.5, zorder=2,
                   linewidths=0)
    ax.set_xticks(range(len(labels)))
    ax.set_xticklabels(labels)
    ax.set_xlim(-0.5, len(labels) - 0.5)
    if log:
        ax.yaxis.set_major_formatter(
            __import__("matplotlib.ticker", fromlist=["FuncFormatter"]).FuncFormatter(
                lambda y, _: "$10^{%g}$" % y if abs(y - round(y)) < 1e-9 else ""))
    ax.grid(axis="y", color="0.9", lw=0.6)
    ax.set_axisbelow(True)


def planner_legend(ax, planners):
    import matplotlib.patches as mpatches
    handles = [mpatches.Patch(color=planner_colour(p, planners), alpha=0.7,
                              label=planner_label(p)) for p in planners]
    ax.legend(handles=handles, loc="upper right", fontsize=8, framealpha=0.9)


def metric_violins_forest(figs, forest, planners):
    plt = figs.plt
    speeds = sorted({t["speed_mps"] for t in forest})
    densities = sorted({t["density_per_m2"] for t in forest})
    succ = [t for t in forest if t["outcome"] == "success"]
    fig, axes = plt.subplots(len(METRICS), len(densities),
                             figsize=(max(4.5, 0.35 * len(speeds) * len(planners) + 1.2) *
                                      len(densities), 2.6 * len(METRICS) + 0.8),
                             squeeze=False, sharey="row", constrained_layout=True)
    for r, (key, label, log) in enumerate(METRICS):
        for c, d in enumerate(densities):
            groups = {}
            for t in succ:
                v = num(t, key)
                if t["density_per_m2"] != d or v is None or (log and v <= 0):
                    continue
                groups.setdefault((speeds.index(t["speed_mps"]), t["planner"]), []).append(v)
            ax = axes[r][c]
            violin_panel(ax, groups, planners, [fmt_speed(v) for v in speeds], log)
            if not groups:
                ax.text(0.5, 0.5, "no successful trials", transform=ax.transAxes, ha="center",
                        va="center", color="0.5")
            if r == 0:
                ax.set_title("$\\rho$ = %g trunks/m$^2$" % d)
            if r == len(METRICS) - 1:
                ax.set_xlabel("speed [m/s]")
            if c == 0:
                ax.set_ylabel(label + (" (log)" if log else ""))
    planner_legend(axes[0][-1], planners)
    fig.suptitle("Forest: successful trials per speed and density")
    figs.save(fig, "metrics_forest",
              "Flight time, path length and control effort (log scale) of successful forest "
              "trials, per speed (x) and density (column), one violin per planner; bar: "
              "interquartile range, dot: median")


def metric_violins_disaster(figs, disaster, planners):
    plt = figs.plt
    scenes = scene_order(disaster)
    succ = [t for t in disaster if t["outcome"] == "success"]
    fig, axes = plt.subplots(len(METRICS), 1,
                             figsize=(max(7.0, 0.55 * len(scenes) * max(1, len(planners)) ** 0.6
                                          + 2), 2.6 * len(METRICS) + 1.0),
                             squeeze=False, sharex=True, constrained_layout=True)
    for r, (key, label, log) in enumerate(METRICS):
        groups = {}
        for t in succ:
            v = num(t, key)
            if v is None or (log and v <= 0):
                continue
            groups.setdefault((scenes.index(t["scene"]), t["planner"]), []).append(v)
        ax = axes[r][0]
        violin_panel(ax, groups, planners, scenes, log)
        ax.set_ylabel(label + (" (log)" if log else ""))
    axes[-1][0].set_xlabel("scene")
    plt.setp(axes[-1][0].get_xticklabels(), rotation=30, ha="right")
    planner_legend(axes[0][0], planners)
    fig.suptitle("Disaster suite: successful trials per scene")
    figs.save(fig, "metrics_disaster",
              "Flight time, path length and control effort (log scale) of successful trials "
              "per disaster scene, one violin per planner")


def scene_order(trials):
    def key(s):
        head = s.rstrip("0123456789")
        tail = s[len(head):]
        return (head, int(tail) if tail else -1)
    return sorted({t["scene"] for t in trials}, key=key)


def outcome_bars_disaster(figs, disaster, planners):
    plt = figs.plt
    scenes = scene_order(disaster)
    fig, axes = plt.subplots(len(planners), 1,
                             figsize=(max(7.0, 0.6 * len(scenes) + 2.5), 2.4 * len(planners) +
                                      1.2),
                             squeeze=False, sharex=True, constrained_layout=True)
    for ax, p in zip(axes[:, 0], planners):
        bottom = [0.0] * len(scenes)
        ns = []
        for s in scenes:
            ns.append(stats([t for t in disaster if t["planner"] == p and t["scene"] == s]))
        for o in OUTCOMES:
            h = [(st[o + "_rate"] or 0.0) for st in ns]
            ax.bar(range(len(scenes)), h, bottom=bottom, color=OUTCOME_COLOURS[o], width=0.75,
                   label=o, edgecolor="white", linewidth=0.5)
            bottom = [b + x for b, x in zip(bottom, h)]
        for i, st in enumerate(ns):
            ax.text(i, 1.02, "n=%d" % st["n"] if st["n"] else "—", ha="center", va="bottom",
                    fontsize=7, color="0.3")
        ax.set_ylim(0, 1.15)
        ax.set_yticks([0, 0.25, 0.5, 0.75, 1.0])
        ax.yaxis.set_major_formatter(figs.PercentFormatter(1.0))
        ax.set_ylabel("share of trials")
        ax.set_title(planner_label(p), color=planner_colour(p, planners), fontweight="bold",
                     loc="left")
    axes[-1][0].set_xticks(range(len(scenes)))
    axes[-1][0].set_xticklabels(scenes, rotation=30, ha="right")
    axes[-1][0].set_xlabel("scene")
    h, l = axes[0][0].get_legend_handles_labels()
    fig.legend(h, l, loc="upper right", ncol=3, frameon=False)
    fig.suptitle("Disaster suite: outcomes per scene", x=0.02, ha="left")
    figs.save(fig, "outcomes_disaster",
              "Share of success / collision / timeout per disaster scene and planner (n: trials)")


# The parts of TimeBreakdown (sim/metrics.h) in result.json / trials.jsonl; they sum to the
# flight time.
TIME_PARTS = (("time_take_off_s", "take-off", "#9ecae1"),
              ("time_cruise_s", "cruise", "#3182bd"),
              ("time_below_80pct_s", "below 80 % of the speed", "#fdae6b"),
              ("time_narrow_pass_s", "narrow pass", "#e6550d"),
              ("time_turning_in_place_s", "turning in place", "#756bb1"),
              ("time_at_rest_s", "at rest", "#636363"),
              ("time_goal_approach_s", "goal approach", "#31a354"))


def time_breakdown(figs, forest, disaster, planners):
    """Where the flight time goes: mean seconds per successful trial, per planner and kind."""
    plt = figs.plt
    kinds = [(label, group) for label, group in (("forest", forest), ("disaster", disaster))
             if any(all(num(t, k) is not None for k, _, _ in TIME_PARTS)
                    for t in group if t["outcome"] == "success")]
    if not kinds:
        return  # records from before the breakdown was recorded
    fig, axes = plt.subplots(len(kinds), 1, figsize=(9.0, 1.2 + 0.6 * len(planners) * len(kinds)),
                             squeeze=False, constrained_layout=True)
    for ax, (label, group) in zip(axes[:, 0], kinds):
        rows = []
        for p in planners:
            succ = [t for t in group if t["planner"] == p and t["outcome"] == "success" and
                    all(num(t, k) is not None for k, _, _ in TIME_PARTS)]
            rows.append((p, succ))
        for y, (p, succ) in enumerate(rows):
            left = 0.0
            for key, name, colour in TIME_PARTS:
                w = sum(num(t, key) for t in succ) / len(succ) if succ else 0.0
                ax.barh(y, w, left=left, color=colour, height=0.6, edgecolor="white",
                        linewidth=0.5, label=name if y == 0 else None)
                left += w
            ax.text(left + 0.2, y, ("%.1f s (n=%d)" % (left, len(succ))) if succ else "—",
                    va="center", fontsize=8, color="0.3")
        ax.set_yticks(range(len(rows)))
        ax.set_yticklabels([planner_label(p) for p, _ in rows])
        ax.invert_yaxis()
        ax.set_xlabel("mean time per successful trial [s]")
        ax.set_title("%s scenes" % label, loc="left")
    axes[0][0].legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False, fontsize=8)
    figs.save(fig, "time_breakdown",
              "Where the flight time goes: mean seconds per successful trial in the take-off "
              "(until 80 % of the commanded speed or 5 m), cruise, below 80 % of the speed, the "
              "narrow pass, turning in place, at rest and the goal approach (sim/metrics.h)")


def forest_obstacles(arcnav, density, seed, tmp):
    """Obstacles (x, y, r) of forest (density, seed) from `arcnav scene`, or None."""
    if not arcnav:
        return None
    out = os.path.join(tmp, "forest_%g_%d" % (density, seed))
    try:
        r = subprocess.run([arcnav, "scene", "forest", "--density", repr(density), "--seed",
                            str(seed), "--out", out], stdout=subprocess.PIPE,
                           stderr=subprocess.PIPE, timeout=120)
    except (OSError, subprocess.SubprocessError) as e:
        warn("obstacles skipped: cannot run %s scene (%s)" % (arcnav, e))
        return None
    path = os.path.join(out, "obstacles.csv")
    if r.returncode != 0 or not os.path.isfile(path):
        warn("obstacles skipped: `%s scene forest` failed (exit %d): %s" %
             (arcnav, r.returncode, r.stderr.decode(errors="replace").strip()[-300:]))
        return None
    obs = []
    with open(path) as f:
        next(f)
        for line in f:
            x, y, rad = (float(v) for v in line.split(","))
            obs.append((x, y, rad))
    return obs


def pick_cell(forest, density, speed):
    cells = collections.Counter((t["density_per_m2"], t["speed_mps"]) for t in forest)
    flown = collections.Counter((t["density_per_m2"], t["speed_mps"]) for t in forest
                                if t.get("path_xy"))
    if density is not None or speed is not None:
        match = [c for c in cells if (density is None or abs(c[0] - density) < 1e-9) and
                 (speed is None or abs(c[1] - speed) < 1e-9)]
        if not match:
            raise InputProblem("no forest trials in the requested cell (density %s, speed %s); "
                               "cells: %s" % (density, speed, ", ".join(
                                   "%g/m^2 %g m/s" % c for c in sorted(cells))))
        return sorted(match)[0]
    # Cells with flown paths first (a cell of error records has none to draw).
    pool = flown or cells
    if (0.075, 3.0) in pool:  # the paper's reference cell
        return (0.075, 3.0)
    return max(sorted(pool), key=lambda c: pool[c])


def trajectory_overlays(figs, forest, planners, arcnav, cell_density, cell_speed, tmp):
    plt = figs.plt
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Circle
    from matplotlib.lines import Line2D
    d, v = pick_cell(forest, cell_density, cell_speed)
    cell = [t for t in forest if t["density_per_m2"] == d and t["speed_mps"] == v and
            t.get("path_xy")]
    if not cell:
        warn("no trajectories (path_xy) in the cell %g/m^2, %g m/s: overlay skipped" % (d, v))
        return None
    seed = min(t["seed"] for t in cell)
    cell = [t for t in cell if t["seed"] == seed]
    here = [p for p in planners if any(t["planner"] == p for t in cell)]
    # The same start-goal pairs for every planner where possible.
    keys = [set((t["pair"], t["run"]) for t in cell if t["planner"] == p) for p in here]
    common = sorted(set.intersection(*keys)) if keys else []
    chosen_by = {}
    for p in here:
        mine = sorted((t for t in cell if t["planner"] == p), key=lambda t: (t["pair"], t["run"]))
        chosen = [t for t in mine if (t["pair"], t["run"]) in common][:5]
        chosen_by[p] = chosen + [t for t in mine if t not in chosen][:5 - len(chosen)]
    obstacles = forest_obstacles(arcnav, d, seed, tmp)
    # Frame the flown paths, with a margin, rather than the whole forest.
    pts = [q for ts in chosen_by.values() for t in ts for q in t["path_xy"]]
    for key in ("start", "goal"):
        pts += [t[key][:2] for ts in chosen_by.values() for t in ts
                if isinstance(t.get(key), list)]
    xlim = (min(q[0] for q in pts) - 4, max(q[0] for q in pts) + 4)
    ylim = (min(q[1] for q in pts) - 4, max(q[1] for q in pts) + 4)
    panel_w = 5.2
    panel_h = min(8.0, max(2.5, panel_w * (ylim[1] - ylim[0]) / (xlim[1] - xlim[0])))
    fig, axes = plt.subplots(1, len(here), figsize=(max(6.5, panel_w * len(here)),
                                                    panel_h + 1.6),
                             squeeze=False, sharex=True, sharey=True, constrained_layout=True)
    markers = {"success": "o", "collision": "X", "timeout": "s", "error": "x"}
    for ax, p in zip(axes[0], here):
        chosen = chosen_by[p]
        if obstacles:
            ax.add_collection(PatchCollection([Circle((x, y), r) for x, y, r in obstacles],
                                              facecolor="#6b4a2b", edgecolor="none", alpha=0.85))
        c = planner_colour(p, planners)
        for k, t in enumerate(chosen):
            xy = t["path_xy"]
            xs, ys = [q[0] for q in xy], [q[1] for q in xy]
            ax.plot(xs, ys, color=c, lw=1.3, alpha=0.9, zorder=3)
            ax.plot(xs[-1], ys[-1], markers[t["outcome"]], color=OUTCOME_COLOURS[t["outcome"]],
                    mec="black", mew=0.5, ms=6, zorder=5)
            if isinstance(t.get("start"), list):
                ax.plot(t["start"][0], t["start"][1], "^", color="white", mec="black", ms=5,
                        zorder=4)
            if isinstance(t.get("goal"), list):
                ax.plot(t["goal"][0], t["goal"][1], "*", color="gold", mec="black", mew=0.5,
                        ms=10, zorder=4)
        ax.set_title("%s (%d paths)" % (planner_label(p), len(chosen)), color=c,
                     fontweight="bold")
        ax.set_aspect("equal")
        ax.set_xlabel("x$_W$ [m]")
        ax.grid(color="0.92", lw=0.5)
        ax.set_axisbelow(True)
    axes[0][0].set_ylabel("y$_W$ [m]")
    axes[0][0].set_xlim(*xlim)
    axes[0][0].set_ylim(*ylim)
    legend = [Line2D([], [], ls="", marker="^", color="white", mec="black", label="start"),
              Line2D([], [], ls="", marker="*", color="gold", mec="black", ms=10, label="goal")]
    legend += [Line2D([], [], ls="", marker=markers[o], color=OUTCOME_COLOURS[o], mec="black",
                      label="end: " + o) for o in OUTCOMES]
    axes[0][len(here) // 2].legend(handles=legend, loc="upper center", fontsize=8,
                                   bbox_to_anchor=(0.5, -0.14), ncol=len(legend), frameon=False)
    obs_note = "%d trunks" % len(obstacles) if obstacles else "obstacles not drawn"
    fig.suptitle("Forest $\\rho$ = %g trunks/m$^2$, seed %d, %g m/s (%s)" %
                 (d, seed, v, obs_note))
    figs.save(fig, "trajectories_forest",
              "Top-down view of up to 5 flown paths per planner in one cell (density %g "
              "trunks/m², %g m/s, forest seed %d), %s; marker: where the flight ended" %
              (d, v, seed, "trunks in brown" if obstacles else "obstacles not available"))
    return {"density_per_m2": d, "speed_mps": v, "seed": seed, "obstacles": bool(obstacles)}


def trajectory_overlays_disaster(figs, disaster, planners):
    plt = figs.plt
    from matplotlib.lines import Line2D
    scenes = [s for s in scene_order(disaster) if any(t.get("path_xy") for t in disaster
                                                      if t["scene"] == s)]
    if not scenes:
        return
    ncol = min(5, len(scenes))
    nrow = (len(scenes) + ncol - 1) // ncol
    fig, axes = plt.subplots(nrow, ncol, figsize=(3.3 * ncol, 3.0 * nrow + 0.6), squeeze=False,
                             constrained_layout=True)
    for k, ax in enumerate(axes.flat):
        if k >= len(scenes):
            ax.axis("off")
            continue
        s = scenes[k]
        here = [t for t in disaster if t["scene"] == s and t.get("path_xy")]
        pair = min(t["pair"] for t in here)
        for p in planners:
            mine = sorted((t for t in here if t["planner"] == p and t["pair"] == pair),
                          key=lambda t: t["run"])[:5]
            c = planner_colour(p, planners)
            for t in mine:
                xy = t["path_xy"]
                ax.plot([q[0] for q in xy], [q[1] for q in xy], color=c, lw=1.0, alpha=0.85)
                ax.plot(xy[-1][0], xy[-1][1], "o", ms=4, color=OUTCOME_COLOURS[t["outcome"]],
                        mec="black", mew=0.4, zorder=4)
            if mine and isinstance(mine[0].get("goal"), list):
                ax.plot(mine[0]["goal"][0], mine[0]["goal"][1], "*", color="gold", mec="black",
                        mew=0.5, ms=9, zorder=5)
        ax.set_title("%s, pair %d" % (s, pair), fontsize=9)
        ax.set_aspect("equal", adjustable="datalim")
        ax.tick_params(labelsize=7)
        ax.set_xlabel("x$_W$ [m]", fontsize=8)
        ax.set_ylabel("y$_W$ [m]", fontsize=8)
    legend = [Line2D([], [], color=planner_colour(p, planners), label=planner_label(p))
              for p in planners]
    legend += [Line2D([], [], ls="", marker="o", color=OUTCOME_COLOURS[o], mec="black",
                      label="end: " + o) for o in OUTCOMES]
    fig.legend(handles=legend, loc="upper right", ncol=len(legend), frameon=False, fontsize=8)
    fig.suptitle("Disaster suite: up to 5 runs per planner of one pair per scene "
                 "(mesh obstacles not drawn)", x=0.02, ha="left", fontsize=10)
    figs.save(fig, "trajectories_disaster",
              "Top-down paths of up to 5 runs per planner of the first start–goal pair of each "
              "disaster scene (the scenes are meshes: obstacles are not drawn)")


# ---------------------------------------------------------------------------- tables


def fmt(v, digits=1):
    return "—" if v is None else ("%.*f" % (digits, v))


def pct(count, n):
    return "%d (%.0f %%)" % (count, 100.0 * count / n) if n else "%d" % count


SUMMARY_COLS = ["planner", "trials", "success", "collision", "timeout", "mean flight time [s]",
                "mean path [m]", "mean effort ∫‖j‖² dt"]


def summary_row(label, s, with_errors):
    row = [label, str(s["trials"]), pct(s["success"], s["n"]), pct(s["collision"], s["n"]),
           pct(s["timeout"], s["n"]), fmt(s["mean_flight_time_s"]),
           fmt(s["mean_path_length_m"]), fmt(s["mean_control_effort"], 0)]
    if with_errors:
        row.insert(5, str(s["error"]))
    return row


def build_tables(trials, planners):
    with_errors = any(t["outcome"] == "error" for t in trials)
    cols = list(SUMMARY_COLS)
    if with_errors:
        cols.insert(5, "errors")
    tables = []
    rows = [summary_row(planner_label(p), stats([t for t in trials if t["planner"] == p]),
                        with_errors) for p in planners]
    tables.append(("Per planner (all trials; means over successful trials)", cols, rows))
    forest = [t for t in trials if is_forest(t)]
    if forest:
        c2 = ["planner", "speed [m/s]", "density [1/m²]"] + cols[1:]
        rows = []
        for (p, v, d), g in group_by(forest, lambda t: (planners.index(t["planner"]),
                                                        t["speed_mps"],
                                                        t["density_per_m2"])).items():
            r = summary_row(planner_label(planners[p]), stats(g), with_errors)
            rows.append([r[0], fmt_speed(v), "%g" % d] + r[1:])
        tables.append(("Forest: per planner × speed × density", c2, rows))
    disaster = [t for t in trials if not is_forest(t)]
    if disaster:
        scenes = scene_order(disaster)
        c3 = ["planner", "scene", "speed [m/s]"] + cols[1:]
        rows = []
        for (p, s, v), g in group_by(disaster, lambda t: (planners.index(t["planner"]),
                                                          scenes.index(t["scene"]),
                                                          t["speed_mps"])).items():
            r = summary_row(planner_label(planners[p]), stats(g), with_errors)
            rows.append([r[0], scenes[s], fmt_speed(v)] + r[1:])
        tables.append(("Other scenes: per planner × scene × speed", c3, rows))
    return tables


def raw_stats(trials, planners):
    """The tables' numbers, unformatted: per planner, per forest cell, per other scene."""
    out = {"per_planner": {p: stats([t for t in trials if t["planner"] == p]) for p in planners},
           "forest_cells": [], "scenes": []}
    for (p, v, d), g in group_by([t for t in trials if is_forest(t)],
                                 lambda t: (t["planner"], t["speed_mps"],
                                            t["density_per_m2"])).items():
        out["forest_cells"].append(dict(planner=p, speed_mps=v, density_per_m2=d, **stats(g)))
    for (p, s), g in group_by([t for t in trials if not is_forest(t)],
                              lambda t: (t["planner"], t["scene"])).items():
        out["scenes"].append(dict(planner=p, scene=s, **stats(g)))
    return out


def markdown_table(cols, rows):
    out = ["| " + " | ".join(cols) + " |", "| " + " | ".join("---" for _ in cols) + " |"]
    out += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(out)


def html_table(cols, rows):
    h = ["<table><thead><tr>" + "".join("<th>%s</th>" % html.escape(c) for c in cols) +
         "</tr></thead><tbody>"]
    for r in rows:
        h.append("<tr>" + "".join("<td>%s</td>" % html.escape(c) for c in r) + "</tr>")
    h.append("</tbody></table>")
    return "\n".join(h)


def configuration(trials, sources, duplicates):
    def counted(key):
        return dict(sorted(collections.Counter(str(t.get(key, "?")) for t in trials).items()))

    def values(key):
        return sorted({t[key] for t in trials if key in t and t[key] is not None})
    forest = [t for t in trials if is_forest(t)]
    return {
        "sources": [{k: v for k, v in s.items() if k != "spec_text"} for s in sources],
        "trials": len(trials),
        "duplicates_dropped": duplicates,
        "config_hash": counted("config_hash"),
        "git_rev": counted("git_rev"),
        "planners": counted("planner"),
        "scenes": counted("scene"),
        "speeds_mps": values("speed_mps"),
        "densities_per_m2": sorted({t["density_per_m2"] for t in forest}),
        "seeds": values("seed"),
        "pairs": values("pair"),
        "runs": values("run"),
        "outcomes": counted("outcome"),
    }


# ---------------------------------------------------------------------------- outputs


CSS = """body{font-family:system-ui,sans-serif;margin:2em auto;max-width:1200px;color:#222}
table{border-collapse:collapse;margin:0.5em 0 1.5em;font-size:0.9em}
th,td{border:1px solid #ccc;padding:3px 8px;text-align:right}
th{background:#f2f2f2}td:first-child,th:first-child{text-align:left}
figure{margin:1.5em 0}figure img{max-width:100%;border:1px solid #eee}
figcaption{font-size:0.9em;color:#444}pre{background:#f7f7f7;padding:0.8em;overflow:auto}
code{background:#f2f2f2;padding:0 3px}"""


def replay_links(trials, out_dir):
    """The trials whose replay page (`arcnav campaign --replays`, docs/replay.md) exists:
    [{"trial_id", "outcome", "flight_time_s", "href"}], href relative to out_dir."""
    links = []
    for t in trials:
        rel = t.get("replay")
        if not isinstance(rel, str):
            continue
        path = os.path.join(t["_dir"], rel)
        if os.path.isfile(path):
            links.append({"trial_id": t["trial_id"], "outcome": t["outcome"],
                          "flight_time_s": t.get("flight_time_s"),
                          "href": os.path.relpath(path, out_dir)})
    return sorted(links, key=lambda r: r["trial_id"])


def error_groups(trials):
    """Trials that ended in error, grouped by message: [(count, first trial id, message)]."""
    groups = collections.OrderedDict()
    for t in trials:
        if t["outcome"] != "error":
            continue
        msg = str(t.get("error", "(no message)"))
        if msg not in groups:
            groups[msg] = [0, t["trial_id"]]
        groups[msg][0] += 1
    return [(n, first, msg) for msg, (n, first) in groups.items()]


ERROR_COLS = ["trials", "first trial", "error"]


def write_outputs(out_dir, figs, tables, config, sources, cell, raw_stats, replays, errors):
    md = ["# Campaign report", "",
          "%d trials from %s." % (config["trials"], ", ".join("`%s`" % s["dir"]
                                                              for s in sources)), ""]
    for title, cols, rows in tables:
        md += ["## " + title, "", markdown_table(cols, rows), ""]
    error_rows = [[str(n), first, msg] for n, first, msg in errors]
    if error_rows:
        md += ["## Trials that ended in error (not flown; counted apart from the rates)", "",
               markdown_table(ERROR_COLS, error_rows), ""]
    md += ["Rates count success, collision and timeout; means are over successful trials.", "",
           "- config_hash: " + ", ".join("`%s` (%d trials)" % kv
                                         for kv in config["config_hash"].items()),
           "- git_rev: " + ", ".join("`%s` (%d trials)" % kv
                                     for kv in config["git_rev"].items()), ""]
    with open(os.path.join(out_dir, "summary.md"), "w") as f:
        f.write("\n".join(md))

    summary = {"configuration": config, "trajectory_cell": cell, "stats": raw_stats,
               "replays": replays,
               "errors": [{"trials": n, "first_trial": first, "error": msg}
                          for n, first, msg in errors],
               "figures": [{"name": stem, "png": stem + ".png", "svg": stem + ".svg",
                            "caption": cap} for stem, cap in figs.entries],
               "tables": [{"title": t, "columns": c, "rows": r} for t, c, r in tables]}
    with open(os.path.join(out_dir, "summary.json"), "w") as f:
        json.dump(summary, f, indent=1)
        f.write("\n")

    h = ["<!DOCTYPE html>", "<html><head><meta charset='utf-8'><title>arcnav campaign report"
         "</title><style>%s</style></head><body>" % CSS, "<h1>arcnav campaign report</h1>",
         "<p>%d trials from %s. Also: <a href='summary.md'>summary.md</a>, "
         "<a href='summary.json'>summary.json</a>.</p>" % (
             config["trials"], ", ".join("<code>%s</code>" % html.escape(s["dir"])
                                         for s in sources))]
    for title, cols, rows in tables:
        h += ["<h2>%s</h2>" % html.escape(title), html_table(cols, rows)]
    if error_rows:
        h += ["<h2 id='errors'>Trials that ended in error</h2>",
              "<p>%d trials did not fly (an input error such as a start inside a wall, or a "
              "failure of the machine); they are counted apart from the rates, and `arcnav "
              "campaign` runs them again when resumed.</p>" % sum(n for n, _, _ in errors),
              html_table(ERROR_COLS, error_rows)]
    h.append("<h2>Figures</h2>")
    for stem, cap in figs.entries:
        h.append("<figure id='%s'><a href='%s.svg'><img src='%s.png' alt='%s'></a>"
                 "<figcaption>%s (<a href='%s.svg'>SVG</a>)</figcaption></figure>" %
                 (stem, stem, stem, stem, html.escape(cap), stem))
    if replays:
        h += ["<h2>Replays</h2>",
              "<p>%d trials have a 3-D replay page (open in a browser, offline).</p>" %
              len(replays), "<table><thead><tr><th>trial</th><th>outcome</th>"
              "<th>flight time (s)</th><th>replay</th></tr></thead><tbody>"]
        for r in replays:
            ft = r["flight_time_s"]
            h.append("<tr><td>%s</td><td>%s</td><td>%s</td><td><a href='%s'>replay</a></td></tr>"
                     % (html.escape(r["trial_id"]), html.escape(r["outcome"]),
                        "%.1f" % ft if isinstance(ft, (int, float)) else "",
                        html.escape(r["href"], quote=True)))
        h.append("</tbody></table>")
    h.append("<h2>Configuration</h2>")
    rows = [["trials (after dedupe)", str(config["trials"])],
            ["duplicate lines dropped", str(config["duplicates_dropped"])]]
    for key in ("config_hash", "git_rev", "planners", "scenes", "outcomes"):
        rows.append([key, ", ".join("%s (%d)" % kv for kv in config[key].items())])
    for key in ("speeds_mps", "densities_per_m2", "seeds", "pairs", "runs"):
        rows.append([key, ", ".join("%g" % v if isinstance(v, float) else str(v)
                                    for v in config[key]) or "—"])
    h.append(html_table(["", "value"], rows))
    for s in sources:
        h.append("<h3><code>%s</code></h3><p>%d trial lines%s.</p>" % (
            html.escape(s["path"]), s["lines"], ", torn last line ignored" if
            s["torn_last_line"] else ""))
        if "spec_text" in s:
            h.append("<p>Campaign spec <code>%s</code>:</p><pre>%s</pre>" % (
                html.escape(s["spec_file"]), html.escape(s["spec_text"])))
        else:
            h.append("<p>No copy of the campaign spec in this directory.</p>")
    h.append("</body></html>")
    with open(os.path.join(out_dir, "index.html"), "w") as f:
        f.write("\n".join(h) + "\n")


def report(a):
    trials, sources, duplicates = load(a.dirs)
    os.makedirs(a.out, exist_ok=True)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import PercentFormatter
    plt.rcParams.update({"font.size": 10, "axes.titlesize": 11, "axes.spines.top": False,
                         "axes.spines.right": False, "svg.fonttype": "none",
                         "svg.hashsalt": "arcnav", "figure.dpi": 100})
    figs = Figures(a.out)
    figs.plt, figs.PercentFormatter = plt, PercentFormatter
    planners = planner_order(trials)
    forest = [t for t in trials if is_forest(t)]
    disaster = [t for t in trials if not is_forest(t)]
    cell = None
    with tempfile.TemporaryDirectory(prefix="arcnav_report_") as tmp:
        if forest:
            rate_matrices(figs, forest, planners)
            metric_violins_forest(figs, forest, planners)
            cell = trajectory_overlays(figs, forest, planners,
                                       None if a.no_obstacles else a.arcnav, a.cell_density,
                                       a.cell_speed, tmp)
        if disaster:
            outcome_bars_disaster(figs, disaster, planners)
            metric_violins_disaster(figs, disaster, planners)
            trajectory_overlays_disaster(figs, disaster, planners)
        time_breakdown(figs, forest, disaster, planners)
    tables = build_tables(trials, planners)
    config = configuration(trials, sources, duplicates)
    errors = error_groups(trials)
    write_outputs(a.out, figs, tables, config, sources, cell, raw_stats(trials, planners),
                  replay_links(trials, a.out), errors)
    n_errors = sum(n for n, _, _ in errors)
    if n_errors:
        warn("%d trials ended in error (listed in index.html and summary.md; counted apart "
             "from the rates)" % n_errors)
    print("report: %d trials (%d planners, %d scenes) -> %s/index.html (%d figures)" % (
        len(trials), len(planners), len(config["scenes"]), a.out, len(figs.entries)))


# ---------------------------------------------------------------------------- --check


def check_png(path):
    with open(path, "rb") as f:
        head = f.read(24)
    if head[:8] != b"\x89PNG\r\n\x1a\n" or head[12:16] != b"IHDR":
        return "not a PNG"
    w, h = struct.unpack(">II", head[16:24])
    return None if w > 0 and h > 0 else "PNG of %dx%d" % (w, h)


def check_svg(path):
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as e:
        return "SVG does not parse: %s" % e
    return None if root.tag.rsplit("}", 1)[-1] == "svg" else "root is <%s>" % root.tag


def check(out_dir):
    try:
        with open(os.path.join(out_dir, "summary.json")) as f:
            summary = json.load(f)
        with open(os.path.join(out_dir, "index.html")) as f:
            index = f.read()
    except (OSError, ValueError) as e:
        print("report: check: %s" % e, file=sys.stderr)
        return 1
    bad = 0
    for fig in summary["figures"]:
        for key, fn in (("png", check_png), ("svg", check_svg)):
            path = os.path.join(out_dir, fig[key])
            problem = fn(path) if os.path.isfile(path) else "missing"
            if problem is None and ("'%s'" % fig[key]) not in index:
                problem = "not referenced by index.html"
            if problem:
                print("report: check: %s: %s" % (path, problem), file=sys.stderr)
                bad += 1
    for r in summary.get("replays", []):
        path = os.path.join(out_dir, r["href"])
        problem = None if os.path.isfile(path) else "missing"
        if problem is None and ("'%s'" % html.escape(r["href"], quote=True)) not in index:
            problem = "not linked from index.html"
        if problem:
            print("report: check: replay %s: %s" % (path, problem), file=sys.stderr)
            bad += 1
    print("report: check: %d figures, %d replays, %d problems" % (
        len(summary["figures"]), len(summary.get("replays", [])), bad))
    return 1 if bad else 0


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("dirs", nargs="*", metavar="DIR", help="campaign directories (trials.jsonl)")
    p.add_argument("--out", help="report directory")
    p.add_argument("--arcnav", help="arcnav binary, to rebuild forest obstacles for overlays")
    p.add_argument("--no-obstacles", action="store_true", help="do not draw forest obstacles")
    p.add_argument("--cell-density", type=float, help="overlay cell: density [1/m^2]")
    p.add_argument("--cell-speed", type=float, help="overlay cell: speed [m/s]")
    p.add_argument("--check", metavar="RDIR", help="validate a built report and exit")
    a = p.parse_args()
    if a.check:
        return check(a.check)
    if not a.dirs or not a.out:
        p.error("need DIR ... and --out RDIR (or --check RDIR)")
    try:
        report(a)
    except InputProblem as e:
        print("report: error: %s" % e, file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
