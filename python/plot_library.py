#!/usr/bin/python3
"""Picture of the forward-arc library and a scheduled run (the paper's Fig. 2 and Fig. 3).

usage: plot_library.py DIR OUT.png

Reads DIR/library.csv, DIR/arc_ends.csv, DIR/schedule.csv and DIR/segments.csv as written by
`arcnav primitives` and draws: the library from above (executed polynomials, the stop
branching at t_p from each, the closed-form arc ends), the scheduled path from above, and the
schedule's position, velocity, acceleration, jerk and snap against time.
"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        raise SystemExit(f"{path}: no rows")
    return rows


def column(rows, key):
    return np.array([float(r[key]) for r in rows])


def main():
    if len(sys.argv) != 3:
        raise SystemExit(__doc__)
    d, out = sys.argv[1], sys.argv[2]
    lib = read_csv(f"{d}/library.csv")
    ends = read_csv(f"{d}/arc_ends.csv")
    sched = np.genfromtxt(f"{d}/schedule.csv", delimiter=",", names=True)
    segs = read_csv(f"{d}/segments.csv")

    fig = plt.figure(figsize=(15, 10), constrained_layout=True)
    gs = fig.add_gridspec(5, 2, width_ratios=[1.0, 1.25])

    # --- Library from above.
    ax = fig.add_subplot(gs[0:3, 0])
    ids = sorted({int(r["primitive"]) for r in lib})
    for i in ids:
        for kind, style in (("arc", dict(color="tab:blue", lw=1.4)),
                            ("stop", dict(color="c", lw=1.5, ls="--", alpha=0.8, zorder=3))):
            rows = [r for r in lib if int(r["primitive"]) == i and r["kind"] == kind]
            if rows:
                ax.plot(column(rows, "px"), column(rows, "py"), **style,
                        label=None if i != ids[0] else
                        ("executed primitive (7th-order velocity)" if kind == "arc"
                         else "stop branching at t_p"))
        arc_rows = [r for r in lib if int(r["primitive"]) == i and r["kind"] == "arc"]
        ax.plot(float(arc_rows[-1]["px"]), float(arc_rows[-1]["py"]), "o", color="tab:blue", ms=3)
    ax.plot(column(ends, "px"), column(ends, "py"), "x", color="tab:red", ms=5,
            label="closed-form arc end")
    ax.plot([0], [0], "k^", ms=8, label="start (straight flight)")
    omegas = sorted({float(r["omega_radps"]) for r in lib})
    vzs = sorted({float(r["vz_mps"]) for r in lib})
    ax.set_title(f"Library from above: {len(ids)} primitives, "
                 f"ω ∈ [{omegas[0]:.2f}, {omegas[-1]:.2f}] rad/s, v_z ∈ {vzs}")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.legend(loc="lower left", fontsize=8)

    # --- Scheduled path from above.
    ax = fig.add_subplot(gs[3:5, 0])
    t = sched["t_s"]
    sc = ax.scatter(sched["px"], sched["py"], c=t, s=1, cmap="viridis")
    starts = [float(s["t_start_s"]) for s in segs if s["kind"] == "primitive"]
    idx = np.searchsorted(t, starts)
    idx = idx[idx < len(t)]
    ax.plot(sched["px"][idx], sched["py"][idx], "k.", ms=3, label="seams (commits)")
    ax.plot(sched["px"][-1], sched["py"][-1], "rs", ms=6, label="at rest")
    fig.colorbar(sc, ax=ax, label="t [s]")
    ax.set_title("Scheduled run from above")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)

    # --- Derivatives against time.
    names = [("p", "position [m]"), ("v", "velocity [m/s]"), ("a", "acceleration [m/s²]"),
             ("j", "jerk [m/s³]"), ("s", "snap [m/s⁴]")]
    stop_start = max(float(s["t_start_s"]) for s in segs if s["kind"] == "stop")
    axes = []
    for row, (key, label) in enumerate(names):
        ax = fig.add_subplot(gs[row, 1], sharex=axes[0] if axes else None)
        axes.append(ax)
        for axis, color in (("x", "tab:red"), ("y", "tab:green"), ("z", "tab:blue")):
            ax.plot(t, sched[key + axis], color=color, lw=1.0, label=axis)
        for ts in starts:
            ax.axvline(ts, color="0.85", lw=0.5, zorder=0)
        ax.axvspan(stop_start, t[-1], color="c", alpha=0.12, lw=0)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        if row == 0:
            ax.set_title(f"Schedule: {len(starts)} commits at 12 Hz (grey), "
                         "final stop shaded cyan")
            ax.legend(loc="upper left", ncol=3, fontsize=8)
        if row < len(names) - 1:
            ax.tick_params(labelbottom=False)
    axes[-1].set_xlabel("t [s]")

    fig.suptitle("Forward-arc motion primitives (Fig. 2) and their schedule (Fig. 3)")
    fig.savefig(out, dpi=110)


if __name__ == "__main__":
    main()
