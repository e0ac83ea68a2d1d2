#!/usr/bin/python3
"""Plots of the Gauss-principle paper scenario (figure eight on the 7-DOF arm),
from the CSVs host_sim writes under RESULTS_DIR/gauss_table1/.

gauss_fig2_slow_paths.png   ~ the paper's Fig. 2: tool paths at 8 s per cycle, x-z and y-z planes
gauss_fig3_fast_paths.png   ~ the paper's Fig. 3: the same at 4 s per cycle
gauss_fig4_fast_joints.png  ~ the paper's Fig. 4: joints 1-4 over the fast cycles

One row of panels per model error. Run with Debian's interpreter (/usr/bin/python3).
usage: plot_gauss_table1.py RESULTS_DIR
"""
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from results_csv import load  # noqa: E402

CONTROLLERS = ["gauss_m2", "gauss_m1", "gauss_identity", "osftde"]
LABELS = {"gauss_m2": "N = M^-2 (31)", "gauss_m1": "N = M^-1 (32)", "gauss_identity": "N = I (33)",
          "osftde": "OSFTDE"}
COLORS = {"gauss_m2": "tab:blue", "gauss_m1": "tab:green", "gauss_identity": "tab:orange", "osftde": "tab:red"}
ERRORS = ["none", "alternating_10pct"]


def scored(d, t0):
    keep = [i for i, t in enumerate(d["t"]) if t >= t0]
    return {k: [v[i] for i in keep] for k, v in d.items()}


def paths(results, speed, t0, out):
    fig, axes = plt.subplots(len(ERRORS), 2, figsize=(10, 4.6 * len(ERRORS)), squeeze=False)
    for row, err in enumerate(ERRORS):
        for col, (h, v) in enumerate([("x", "z"), ("y", "z")]):
            ax = axes[row][col]
            desired = None
            for c in CONTROLLERS:
                path = os.path.join(results, "gauss_table1", f"{c}_{err}_{speed}.csv")
                if not os.path.exists(path):
                    continue
                d = scored(load(path), t0)
                desired = d
                ax.plot(d[h], d[v], color=COLORS[c], lw=1.0, label=LABELS[c])
            if desired:
                ax.plot(desired[h + "_d"], desired[v + "_d"], color="black", lw=0.6, label="desired")
            ax.set_xlabel(f"{h} [m]")
            ax.set_ylabel(f"{v} [m]")
            ax.set_title(f"{h}-{v} plane, model error: {err}")
            ax.set_aspect("equal", adjustable="datalim")
            ax.grid(True, lw=0.3)
    axes[0][1].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)


def joints(results, t0, out):
    fig, axes = plt.subplots(len(ERRORS), 4, figsize=(14, 3.6 * len(ERRORS)), squeeze=False)
    for row, err in enumerate(ERRORS):
        for j in range(4):
            ax = axes[row][j]
            for c in CONTROLLERS:
                path = os.path.join(results, "gauss_table1", f"{c}_{err}_fast.csv")
                if not os.path.exists(path):
                    continue
                d = scored(load(path), t0)
                ax.plot(d["t"], d[f"q{j}"], color=COLORS[c], lw=1.0, label=LABELS[c])
            ax.set_title(f"joint {j + 1}, model error: {err}", fontsize=9)
            ax.set_xlabel("t [s]")
            ax.set_ylabel("q [rad]")
            ax.grid(True, lw=0.3)
    axes[0][0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)


def main():
    if len(sys.argv) != 2:
        print(__doc__)
        return 2
    results = sys.argv[1]
    with open(os.path.join(results, "gauss_table1.json")) as f:
        table = json.load(f)
    sc = table["scenario"]
    t0 = 0.0
    if "score_from_s" in sc:
        t0 = sc["score_from_s"]
    paths(results, "slow", t0, os.path.join(results, "gauss_fig2_slow_paths.png"))
    paths(results, "fast", t0, os.path.join(results, "gauss_fig3_fast_paths.png"))
    joints(results, t0, os.path.join(results, "gauss_fig4_fast_joints.png"))
    print(f"wrote {results}/gauss_fig2_slow_paths.png, gauss_fig3_fast_paths.png, gauss_fig4_fast_joints.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
