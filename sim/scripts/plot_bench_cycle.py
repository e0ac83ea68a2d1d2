#!/usr/bin/python3
"""Cost of one control step versus DOF, k = 2 tasks (cf. the OSFTDE paper's Fig. 4).

Reads RESULTS_DIR/bench_cycle.json (written by targets/bench_cycle) and writes
RESULTS_DIR/bench_cycle_fig4.png:
  left:  measured time per step (median, bar from median to p99) for OSF and OSFTDE
  right: FLOPs per step counted on the counting scalar, beside the paper's Table II
         (evaluated with m = mean task dimension, 1.5 for k = 2)
The curves are the planar chains; the 7-DOF Panda rows of the same k (and, for
k = 2, the target configuration with the null-space posture behaviour) are
separate markers at n = 7; so is the OSF law on DART (osf_dart) and on Orocos
KDL (osf_kdl), time only (their FLOPs are not counted), when the report has
those rows (bench_cycle built with the library), drawn at the top edge with
its value when it is off the scale of the others. The Gauss-principle rows are
not plotted.

Run with Debian's interpreter (/usr/bin/python3), which sees python3-matplotlib.
usage: plot_bench_cycle.py [RESULTS_DIR] [K]
"""
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

COLORS = {"osf": "tab:blue", "osftde": "tab:red", "pseudo_inverse": "tab:gray", "osf_dart": "tab:green",
          "osf_kdl": "tab:purple"}
LABELS = {"osf": "OSF", "osftde": "OSFTDE", "pseudo_inverse": "pseudo-inverse", "osf_dart": "OSF on DART",
          "osf_kdl": "OSF on KDL"}
PEERS = ("osf_dart", "osf_kdl")  # the OSF law on a general-purpose dynamics library


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else "results"
    k = int(sys.argv[2]) if len(sys.argv) > 2 else 2
    with open(os.path.join(out, "bench_cycle.json")) as f:
        report = json.load(f)
    all_k = [r for r in report["rows"] if r["k"] == k]
    # Rows of older reports have no robot/posture fields: planar, tasks only.
    rows = [r for r in all_k if r.get("robot", "planar") == "planar"
            and r.get("posture", "none") != "null_space_behaviour"]
    panda = [r for r in all_k if r.get("robot") == "panda"]
    if not rows:
        sys.exit(f"plot_bench_cycle: no k={k} rows in {out}/bench_cycle.json")

    # The peers (only in reports of a bench_cycle built with DART / KDL).
    peers = [r for r in panda if r["controller"] in PEERS]
    fig, (ax_t, ax_f) = plt.subplots(1, 2, figsize=(12, 6.0 if peers else 4.8))
    for c in ("osf", "osftde"):
        rs = sorted((r for r in rows if r["controller"] == c), key=lambda r: r["n"])
        if not rs:
            continue
        n = [r["n"] for r in rs]
        med = [r["median_ns"] / 1e3 for r in rs]
        p99 = [r["p99_ns"] / 1e3 for r in rs]
        ax_t.plot(n, med, "o-", color=COLORS[c], label=f"{LABELS[c]} median")
        ax_t.vlines(n, med, p99, color=COLORS[c], lw=1, alpha=0.6)
        ax_t.plot(n, p99, "_", color=COLORS[c], ms=10, alpha=0.6,
                  label=f"{LABELS[c]} p99")
        ax_f.plot(n, [r["flops"] for r in rs], "o-", color=COLORS[c], label=f"{LABELS[c]} counted")
        if rs[0]["flops_table2"] is not None:
            ax_f.plot(n, [r["flops_table2"] for r in rs], "s--", color=COLORS[c], mfc="none",
                      label=f"{LABELS[c]} Table II (m = {rs[0]['m_table2']:g})")

    for c in ("osf", "osftde"):
        for r in panda:
            if r["controller"] != c:
                continue
            behaviour = r.get("posture") == "null_space_behaviour"
            marker = "D" if behaviour else "*"
            what = "Panda, + null-space posture" if behaviour else "Panda"
            ax_t.plot([r["n"]], [r["median_ns"] / 1e3], marker, color=COLORS[c], ms=9, mfc="none" if behaviour else None,
                      label=f"{LABELS[c]} {what} (m = {r['task_dims']})")
            ax_f.plot([r["n"]], [r["flops"]], marker, color=COLORS[c], ms=9, mfc="none" if behaviour else None,
                      label=f"{LABELS[c]} {what} counted")

    if peers:
        ax_t.set_ylim(bottom=0)
        top = ax_t.get_ylim()[1]
        for r in peers:
            c = r["controller"]
            behaviour = r.get("posture") == "null_space_behaviour"
            what = "Panda, + null-space posture" if behaviour else "Panda"
            t = r["median_ns"] / 1e3
            label = f"{LABELS[c]} {what}: {t:.1f} us"
            dx = 0.3 * PEERS.index(c)  # the peers side by side
            if t <= top:
                ax_t.plot([r["n"] + dx], [t], "D" if behaviour else "*", color=COLORS[c], ms=9,
                          mfc="none" if behaviour else None, label=label)
            else:  # off the scale of the fixed-size kernels: an arrow at the top edge
                y = top * (0.93 if behaviour else 0.97)
                ax_t.plot([r["n"] + dx + (0.15 if behaviour else 0)], [y], "^", color=COLORS[c], ms=8,
                          mfc="none" if behaviour else None, label=label + " (off scale)")
        ax_t.set_ylim(0, top)

    dims = rows[0]["task_dims"]
    ax_t.set_title(f"measured time of one step(), k = {k} (tasks m = {dims})", fontsize=10)
    ax_t.set_xlabel("DOF n")
    ax_t.set_ylabel("time per step [us]")
    ax_t.set_ylim(bottom=0)
    ax_t.grid(True, lw=0.3)
    if peers:  # below the panel, clear of the off-scale markers at the top edge
        ax_t.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2)
    else:
        ax_t.legend(fontsize=8)
    ax_f.set_title(f"FLOPs (+ - * /) of one step(), k = {k}", fontsize=10)
    ax_f.set_xlabel("DOF n")
    ax_f.set_ylabel("FLOPs per step")
    ax_f.set_ylim(bottom=0)
    ax_f.grid(True, lw=0.3)
    ax_f.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2)  # below: the Panda points sit top centre
    for ax in (ax_t, ax_f):
        ax.set_xticks(sorted({r["n"] for r in rows}))
    fig.suptitle(f"Cost of the control torque vs DOF (cf. paper Fig. 4); {report['cpu']}, "
                 f"{report['compiler']} {report['flags'].split(' -W')[0]}", fontsize=9)
    fig.tight_layout()
    path = os.path.join(out, "bench_cycle_fig4.png" if k == 2 else f"bench_cycle_fig4_k{k}.png")
    fig.savefig(path, dpi=130)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
