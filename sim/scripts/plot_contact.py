#!/usr/bin/python3
"""Plots of the contact scenarios (press and slide on the Panda), from the CSVs
host_sim writes under RESULTS_DIR/contact/:

contact_force.png   true normal force over time, one column per model error: the laws with the
                    sensor or the hybrid (top, around F_d) and the two OSFTDE laws without it (bottom)
contact_paths.png   the tool's path on the table (x-y) against the circle, exact model

Run with Debian's interpreter (/usr/bin/python3).
usage: plot_contact.py RESULTS_DIR
"""
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from results_csv import load  # noqa: E402

SENSED = ["gauss_impedance", "gauss_hybrid", "osftde_impedance", "osftde_implicit_force"]
UNSENSED = ["osftde_impedance_unsensed", "osftde_implicit_force_unsensed"]
COLORS = {"gauss_impedance": "tab:blue", "gauss_hybrid": "tab:green", "osftde_impedance": "tab:orange",
          "osftde_implicit_force": "tab:red", "osftde_impedance_unsensed": "tab:purple",
          "osftde_implicit_force_unsensed": "tab:brown"}
ERRORS = ["none", "alternating_10pct"]


def main():
    results = sys.argv[1] if len(sys.argv) > 1 else "results"
    with open(os.path.join(results, "contact_table.json")) as f:
        scenario = json.load(f)["press_and_slide"]["scenario"]
    f_d = scenario["desired_force_n"]
    data = {(c, e): load(os.path.join(results, "contact", f"{c}_{e}.csv")) for c in SENSED + UNSENSED for e in ERRORS}

    fig, axes = plt.subplots(2, 2, figsize=(12, 7), sharex=True)
    for col, e in enumerate(ERRORS):
        for row, group in enumerate([SENSED, UNSENSED]):
            ax = axes[row][col]
            for c in group:
                d = data[(c, e)]
                ax.plot(d["t"], d["force_n"], color=COLORS[c], lw=0.9, label=c)
            ax.axhline(f_d, color="k", lw=0.6, ls="--")
            ax.axvline(scenario["slide_start_s"], color="grey", lw=0.6, ls=":")
            ax.set_ylabel("normal force [N]")
            ax.set_title(f"model error: {e}" + (" (with sensor / hybrid)" if row == 0 else " (no sensor)"))
            if row == 0:
                ax.set_ylim(0, 2.5 * f_d)
            ax.legend(fontsize=7, loc="upper right")
        axes[1][col].set_xlabel("t [s]")
    fig.suptitle(f"Press and slide: true contact force (F_d = {f_d:g} N dashed, slide starts at the dotted line)")
    fig.tight_layout()
    fig.savefig(os.path.join(results, "contact_force.png"), dpi=110)

    fig, ax = plt.subplots(figsize=(6.5, 6))
    t0 = scenario["slide_start_s"]
    ref = data[(SENSED[0], "none")]
    keep = [i for i, t in enumerate(ref["t"]) if t >= t0]
    ax.plot([ref["x_d"][i] for i in keep], [ref["y_d"][i] for i in keep], "k--", lw=0.8, label="reference")
    for c in SENSED + UNSENSED:
        d = data[(c, "none")]
        keep = [i for i, t in enumerate(d["t"]) if t >= t0]
        ax.plot([d["x"][i] for i in keep], [d["y"][i] for i in keep], color=COLORS[c], lw=0.8, label=c)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("Tool path on the table, exact model")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(results, "contact_paths.png"), dpi=110)
    print(f"wrote {results}/contact_force.png, {results}/contact_paths.png")


if __name__ == "__main__":
    main()
