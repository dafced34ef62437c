#!/usr/bin/python3
"""Top-down figure of a scene: obstacles (x_m,y_m,radius_m), start-goal pairs, and
optionally flown paths (CSV with columns px,py) drawn over it.

  plot_scene.py --pairs pairs.csv [--obstacles obstacles.csv] [--slice slice.csv]
                [--region XMIN XMAX YMIN YMAX] [--trajectory traj.csv ...] [--title TEXT]
                --out topdown.png

slice.csv (mesh scenes): a first line "# x0_m,y0_m,cell_m,z_m,radius_m: X0,Y0,CELL,Z,R" and
one row of 0/1 per cell row (1: within R of a surface at altitude Z).
"""
import argparse
import csv

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.collections import PatchCollection  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--pairs", help="pairs.csv (pair,start_x,start_y,start_z,goal_x,goal_y,goal_z)")
    p.add_argument("--obstacles", help="obstacles.csv (x_m,y_m,radius_m)")
    p.add_argument("--slice", help="slice.csv: blocked cells at the flight altitude (mesh scenes)")
    p.add_argument("--region", nargs=4, type=float, metavar=("XMIN", "XMAX", "YMIN", "YMAX"))
    p.add_argument("--trajectory", action="append", default=[],
                   help="flown path CSV with columns px,py (repeatable)")
    p.add_argument("--title", default="")
    p.add_argument("--out", required=True)
    a = p.parse_args()

    fig, ax = plt.subplots(figsize=(10, 7))
    if a.region:
        x0, x1, y0, y1 = a.region
        ax.add_patch(plt.Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, ls="--",
                                   ec="0.6", lw=0.8))
    if a.slice:
        with open(a.slice) as f:
            x0, y0, cell, z, r = (float(v) for v in f.readline().split(":")[1].split(","))
            grid = [[int(v) for v in line.split(",")] for line in f if line.strip()]
        ny, nx = len(grid), len(grid[0])
        ax.imshow(grid, origin="lower", cmap="Greys", vmin=0, vmax=1.6, interpolation="nearest",
                  extent=(x0, x0 + nx * cell, y0, y0 + ny * cell), zorder=0)
        ax.plot([], [], "s", color="0.45", label=f"within {r:g} m of a surface at z = {z:g} m")
    if a.obstacles:
        obs = read_csv(a.obstacles)
        ax.add_collection(PatchCollection(
            [Circle((float(o["x_m"]), float(o["y_m"])), float(o["radius_m"])) for o in obs],
            facecolor="#5b3a1a", edgecolor="none"))
    if a.pairs:
        for row in read_csv(a.pairs):
            sx, sy = float(row["start_x"]), float(row["start_y"])
            gx, gy = float(row["goal_x"]), float(row["goal_y"])
            ax.plot([sx, gx], [sy, gy], color="0.75", lw=0.6, ls=":", zorder=1)
            ax.plot(sx, sy, "o", color="tab:green", ms=5, zorder=3)
            ax.plot(gx, gy, "*", color="tab:red", ms=8, zorder=3)
            ax.annotate(row["pair"], (sx, sy), textcoords="offset points", xytext=(-12, -3),
                        fontsize=7)
    for i, path in enumerate(a.trajectory):
        rows = read_csv(path)
        ax.plot([float(r["px"]) for r in rows], [float(r["py"]) for r in rows], lw=1.2,
                zorder=4, label=path if len(a.trajectory) > 1 else None)
    ax.set_aspect("equal")
    ax.autoscale_view()
    if a.region:
        ax.set_xlim(a.region[0] - 2, a.region[1] + 2)
        ax.set_ylim(a.region[2] - 2, a.region[3] + 2)
    ax.set_xlabel("x_W [m]")
    ax.set_ylabel("y_W [m]")
    ax.set_title(a.title)
    ax.plot([], [], "o", color="tab:green", label="start")
    ax.plot([], [], "*", color="tab:red", label="goal")
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    fig.savefig(a.out, dpi=120)


if __name__ == "__main__":
    main()
