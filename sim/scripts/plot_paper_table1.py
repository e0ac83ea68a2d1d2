#!/usr/bin/python3
"""Plots of the OSFTDE paper scenario, from the CSVs host_sim writes.

fig2_ee_deviation.png   ~ the paper's Fig. 2: end-effector (x, y) deviation of each case
fig3_orientation_error.png ~ the paper's Fig. 3: orientation tracking error
amplitude_sweep.png     where a constant A_bar stops working

Run with Debian's interpreter (/usr/bin/python3), which sees python3-matplotlib.
usage: plot_paper_table1.py RESULTS_DIR
"""
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from results_csv import load  # noqa: E402


COLORS = {"pseudo_inverse": "tab:gray", "osf": "tab:blue", "osftde": "tab:red"}


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else "results"
    d = os.path.join(out, "paper_table1")
    table = json.load(open(os.path.join(out, "paper_table1.json")))["rows"]
    runs = [(r["controller"], r["model_error"]) for r in table]
    data = {run: load(os.path.join(d, f"{run[0]}_{run[1]}.csv")) for run in runs}

    # Fig. 2: one panel per case, deviation in mm, log scale shared.
    fig, axes = plt.subplots(3, 3, figsize=(13, 9), sharex=True)
    for ax, run in zip(axes.flat, runs):
        c = data[run]
        ax.semilogy(c["t"], [max(v, 1e-9) * 1e3 for v in c["ee_dev"]], lw=1, color=COLORS[run[0]])
        ax.set_title(f"{run[0]}, {run[1]}", fontsize=9)
        ax.set_ylim(1e-4, 1e2)
        ax.grid(True, which="both", lw=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    for ax in axes[:, 0]:
        ax.set_ylabel("|x_ee - x_ee(0)| [mm]")
    fig.suptitle("End-effector position deviation while the orientation moves in its null space (cf. paper Fig. 2)")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "fig2_ee_deviation.png"), dpi=110)

    # Fig. 3: orientation error, OSF and OSFTDE per model error.
    fig, axes = plt.subplots(1, 4, figsize=(15, 3.8), sharey=True)
    for ax, err in zip(axes, ["none", "inertia_5pct", "params_5pct", "payload_5pct"]):
        for ctrl in ["pseudo_inverse", "osf", "osftde"]:
            if (ctrl, err) in data:
                c = data[(ctrl, err)]
                ax.plot(c["t"], c["phi_err_deg"], lw=1, label=ctrl, color=COLORS[ctrl])
        ax.set_title(err)
        ax.set_xlabel("t [s]")
        ax.set_ylim(-1.0, 1.0)
        ax.grid(True, lw=0.3)
        ax.legend(fontsize=8)
    axes[0].set_ylabel("phi_d - phi [deg]")
    fig.suptitle("Orientation tracking error (cf. paper Fig. 3)")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "fig3_orientation_error.png"), dpi=110)

    sweep_path = os.path.join(out, "paper_amplitude_sweep.json")
    if os.path.exists(sweep_path):
        pts = json.load(open(sweep_path))["points"]
        a = [p["swing_amplitude_deg"] for p in pts]
        fig, ax = plt.subplots(1, 2, figsize=(12, 4))
        big = 10.0
        def val(p, k):
            return p[k] if p[k] is not None else big
        ax[0].semilogy(a, [val(p, "osf_max_ee_deviation_m") for p in pts], "o-", label="OSF")
        ax[0].semilogy(a, [val(p, "osftde_max_ee_deviation_m") for p in pts], "s-", label="OSFTDE")
        ax[0].set_xlabel("orientation swing amplitude [deg]")
        ax[0].set_ylabel("max end-effector deviation [m]")
        ax[0].legend()
        ax[0].grid(True, which="both", lw=0.3)
        ax[1].plot(a, [p["max_tde_energy_norm"] for p in pts], "o-", label="energy norm")
        ax[1].plot(a, [p["max_tde_norm2"] for p in pts], "s-", label="2-norm")
        ax[1].axhline(1.0, color="k", lw=0.8)
        ax[1].set_yscale("log")
        ax[1].set_xlabel("orientation swing amplitude [deg]")
        ax[1].set_ylabel("max ||I - A(q)^-1 A_bar|| along the path")
        ax[1].legend()
        ax[1].grid(True, which="both", lw=0.3)
        fig.suptitle("Where a constant A_bar stops working (params_5pct)")
        fig.tight_layout()
        fig.savefig(os.path.join(out, "amplitude_sweep.png"), dpi=110)
    print(f"wrote {out}/fig2_ee_deviation.png, {out}/fig3_orientation_error.png, {out}/amplitude_sweep.png")


if __name__ == "__main__":
    main()
