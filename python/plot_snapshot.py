#!/usr/bin/python3
"""One Forward-Arc planning round: the library over the depth image (left) and from above
(right); infeasible red, feasible blue, selected yellow, its stop cyan (the paper's colours).

  plot_snapshot.py --round DIR/round_NNNN [--obstacles obstacles.csv] --out round.png
"""
import argparse
import csv
import json

import matplotlib

matplotlib.use("Agg")
import matplotlib.image as mpimg  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

COLOURS = {"feasible": "tab:blue", "selected": "gold", "stop": "cyan", "other": "tab:red"}


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--round", required=True, help="base path of round_NNNN.{csv,json,_depth.png}")
    p.add_argument("--obstacles")
    p.add_argument("--out", required=True)
    a = p.parse_args()
    meta = json.load(open(a.round + ".json"))
    paths = {}
    with open(a.round + ".csv", newline="") as f:
        for r in csv.DictReader(f):
            key = (r["kind"], int(r["index"]))
            e = paths.setdefault(key, {"verdict": r["verdict"], "selected": r["selected"] == "1",
                                       "p": []})
            e["p"].append((float(r["x"]), float(r["y"]), float(r["z"])))

    def colour(kind, e):
        if kind == "stop":
            return COLOURS["stop"]
        if e["selected"]:
            return COLOURS["selected"]
        return COLOURS["feasible"] if e["verdict"] == "feasible" else COLOURS["other"]

    order = sorted(paths.items(), key=lambda kv: (kv[0][0] == "stop", kv[1]["selected"]))
    guidance = meta.get("guidance")
    if guidance:
        fig, (ax_d, ax_t, ax_g) = plt.subplots(1, 3, figsize=(17.5, 4.6),
                                               gridspec_kw={"width_ratios": [1.6, 1, 1]})
    else:
        fig, (ax_d, ax_t) = plt.subplots(1, 2, figsize=(13, 4.6), gridspec_kw={"width_ratios": [1.6, 1]})
    depth = mpimg.imread(a.round + "_depth.png").astype(float)
    if depth.max() <= 1.0:
        depth = depth * 65.535  # matplotlib scales 16-bit PNGs to [0, 1]
    else:
        depth = depth / 1000.0
    k = meta["intrinsics"]
    shown = np.ma.masked_where(depth <= 0, depth)
    im = ax_d.imshow(shown, cmap="viridis_r", vmin=0, vmax=k["max_range_m"])
    fig.colorbar(im, ax=ax_d, label="depth [m]", fraction=0.03)
    X_WC = np.array(meta["X_WC"])
    X_CW = np.linalg.inv(X_WC)
    for (kind, _), e in order:
        P = np.array(e["p"])
        pc = (X_CW[:3, :3] @ P.T).T + X_CW[:3, 3]
        front = pc[:, 2] > 0.2
        u = k["fx_px"] * pc[front, 0] / pc[front, 2] + k["cx_px"]
        v = k["fy_px"] * pc[front, 1] / pc[front, 2] + k["cy_px"]
        ax_d.plot(u, v, color=colour(kind, e), lw=2.2 if e["selected"] else 1.4)
    ax_d.set_xlim(0, k["width_px"])
    ax_d.set_ylim(k["height_px"], 0)
    ax_d.set_title("library over the depth image, t = %.2f s" % meta["t_k_s"])
    ax_d.axis("off")

    takeover = np.array(meta["takeover_p_W"])
    if a.obstacles:
        with open(a.obstacles, newline="") as f:
            for r in csv.DictReader(f):
                x, y, rad = float(r["x_m"]), float(r["y_m"]), float(r["radius_m"])
                if abs(x - takeover[0]) < 14 and abs(y - takeover[1]) < 14:
                    ax_t.add_patch(plt.Circle((x, y), rad, color="saddlebrown"))
    for (kind, _), e in order:
        P = np.array(e["p"])
        ax_t.plot(P[:, 0], P[:, 1], color=colour(kind, e), lw=2.2 if e["selected"] else 1.2)
    ax_t.plot(*X_WC[:2, 3], "k^", ms=7, label="camera")
    ax_t.set_aspect("equal")
    ax_t.set_xlim(takeover[0] - 4, takeover[0] + 10)
    ax_t.set_ylim(takeover[1] - 6, takeover[1] + 6)
    c = meta["counts"]
    ax_t.set_title("from above: %d collision, %d unknown, %d limits%s" %
                   (c["collision"], c["unknown"], c["limits"],
                    " (narrow pass)" if meta.get("narrow") else ""))
    ax_t.set_xlabel("x_W [m]")
    ax_t.set_ylabel("y_W [m]")
    handles = [plt.Line2D([], [], color=COLOURS[n], lw=2) for n in ("other", "feasible", "selected", "stop")]
    ax_t.legend(handles, ["infeasible", "feasible", "selected", "stop"], loc="upper left", fontsize=8)
    if guidance:
        # The guidance map (cells with a return at the flight altitude) and its path to the goal.
        c = guidance["cell_m"]
        for x, y in guidance["blocked"]:
            ax_g.add_patch(plt.Rectangle((x - c / 2, y - c / 2), c, c, color="0.35", lw=0))
        if guidance["path"]:
            P = np.array(guidance["path"])
            ax_g.plot(P[:, 0], P[:, 1], color="darkorange", lw=1.8, label="guidance path")
        for (kind, _), e in order:
            if e["selected"] and kind == "primitive":
                P = np.array(e["p"])
                ax_g.plot(P[:, 0], P[:, 1], color=COLOURS["selected"], lw=2.2)
        ax_g.plot(*takeover[:2], "k^", ms=7)
        ax_g.set_aspect("equal")
        ax_g.set_xlim(takeover[0] - 20, takeover[0] + 20)
        ax_g.set_ylim(takeover[1] - 15, takeover[1] + 15)
        ax_g.set_title("guidance map (returns at flight altitude) and path")
        ax_g.set_xlabel("x_W [m]")
        ax_g.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    fig.savefig(a.out, dpi=90)


if __name__ == "__main__":
    main()
