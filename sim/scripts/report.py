#!/usr/bin/env python3
"""The measured tables of the docs and of results/report.md, from the results files.

    report.py stamp FILE... --command CMD   record where FILE (in results/) came from:
                                            date, commit, machine, command (results/provenance.json)
    report.py write [RESULTS]               write RESULTS/report.md (default: results/, or
                                            $OSFTDE_RESULTS)
    report.py docs                          fill every generated block of README.md and docs/*.md
    report.py check                         exit 1 if a generated block, results/report.md or a
                                            compiled example quoted in a Markdown file differs
                                            from what the files behind it give

A generated block in a Markdown file is

    <!-- generated: NAME -->
    ...   (written by `report.py docs`; never edited by hand)
    <!-- end generated -->

where NAME is one of TABLES below. Every table ends with its provenance line (date, commit,
machine, command) taken from results/provenance.json. A quoted example is

    <!-- example: PATH -->
    ```cpp
    ... the file PATH (from the repository root), verbatim ...
    ```

Standard library only: runs with any python3 (the test command's and Debian's).
"""
import datetime
import json
import os
import platform
import re
import subprocess
import sys

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
# OSFTDE_RESULTS: another results directory (for trying the script on a run elsewhere).
RESULTS = os.environ.get("OSFTDE_RESULTS", os.path.join(ROOT, "results"))
PROVENANCE = "provenance.json"

# The papers' own figures (typed from the papers, cited): the OSFTDE paper's Table I
# (seeds/000, Table I: inertia error of 5 %) and the Gauss-principle paper's Table I
# (seeds/003, Table I: RMS tracking error of the real Sarcos arm, slow and fast eights).
PAPER_TABLE1 = {("osf", "inertia_5pct"): (0.0110, 0.0067), ("osftde", "inertia_5pct"): (0.0019, 0.0010)}


class Missing(Exception):
    pass


def load(results, name):
    path = os.path.join(results, name)
    if not os.path.exists(path):
        raise Missing("%s: not found (run the command that writes it: see results/provenance.json or docs/)" % path)
    with open(path) as f:
        return json.load(f)


def e3(v):
    return "%.3e" % v


def g4(v):
    return "%.4g" % v


def f(v, digits):
    return "%.*f" % (digits, v)


def table(header, rows):
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return out


def provenance_line(results, files):
    try:
        prov = load(results, PROVENANCE)
    except Missing:
        prov = {}
    seen = []
    for name in files:
        p = prov.get(name)
        if p is None:
            raise Missing("%s has no entry in %s/%s (report.py stamp)" % (name, results, PROVENANCE))
        key = (p["date"], p["commit"], p["machine"], p["command"])
        if key not in seen:
            seen.append(key)
    parts = []
    for date, commit, machine, command in seen:
        parts.append("%s, commit %s, %s: `%s`" % (date, commit, machine, command))
    return "Measured " + "; ".join(parts) + " (%s)." % ", ".join("`results/%s`" % n for n in files)


# ---- the tables -------------------------------------------------------------------------------

def t_paper_table1(results):
    d = load(results, "paper_table1.json")
    rows = []
    for r in d["rows"]:
        paper = PAPER_TABLE1.get((r["controller"], r["model_error"]), ("", ""))
        dev = e3(r["max_ee_deviation_m"]) + (" (fault)" if r.get("faulted") else "")
        rows.append([r["controller"], r["model_error"], dev, g4(r["max_orientation_error_deg"]),
                     "%.4f" % paper[0] if paper[0] != "" else "", "%.4f" % paper[1] if paper[1] != "" else ""])
    return table(["controller", "model error", "max EE deviation [m]", "max orientation error [deg]",
                  "paper [m]", "paper [deg]"], rows), ["paper_table1.json"]


def _sweep_cell(dev, faulted=False):
    if dev is None or dev != dev or dev > 1e3:
        return "diverged"
    return ("%.1e" % dev) + (" (fault)" if faulted else "")


def t_paper_sweep(results):
    d = load(results, "paper_amplitude_sweep.json")
    pts = d["points"]
    header = ["swing [deg]"] + ["%+g" % p["swing_amplitude_deg"] for p in pts]
    rows = [["OSFTDE, constant A_bar: max EE deviation [m]"] + [_sweep_cell(p["osftde_max_ee_deviation_m"]) for p in pts]]
    if all("osftde_scheduled_max_ee_deviation_m" in p for p in pts):
        rows.append(["OSFTDE, scheduled A_bar: max EE deviation [m]"] +
                    [_sweep_cell(p["osftde_scheduled_max_ee_deviation_m"], p.get("osftde_scheduled_faulted"))
                     for p in pts])
    rows.append(["OSF: max EE deviation [m]"] + [_sweep_cell(p["osf_max_ee_deviation_m"]) for p in pts])
    rows.append(["constant A_bar: max energy norm of I - A^-1 A_bar"] + ["%.2f" % p["max_tde_energy_norm"] for p in pts])
    if all("osftde_scheduled_max_tde_energy_norm" in p for p in pts):
        rows.append(["scheduled A_bar: max energy norm"] +
                    ["%.2f" % p["osftde_scheduled_max_tde_energy_norm"] for p in pts])
    out = table(header, rows)
    out.append("")
    out.append("Model error `%s`; negative swings fold the arm, positive ones stretch it." % d["model_error"])
    return out, ["paper_amplitude_sweep.json"]


GAUSS_NAMES = {"gauss_m2": "N = M^-2, eq. (31)", "gauss_m1": "N = M^-1, eq. (32)", "gauss_identity": "N = I, eq. (33)",
               "osftde": "OSFTDE"}


def t_gauss_table1(results):
    d = load(results, "gauss_table1.json")
    paper = {p["controller"]: p for p in d.get("paper_table1", [])}
    rows = []
    for r in d["rows"]:
        p = paper.get(r["controller"]) if r["model_error"] == "none" else None
        ref = "%.4f / %.4f" % (p["rms_error_slow_m"], p["rms_error_fast_m"]) if p else ""
        flag = " (fault)" if r.get("faulted") else ""
        rows.append([GAUSS_NAMES.get(r["controller"], r["controller"]), r["model_error"],
                     e3(r["rms_error_slow_m"]) + flag, e3(r["rms_error_fast_m"]), r["saturated_steps"], ref])
    return table(["controller", "model error", "slow RMS [m]", "fast RMS [m]", "saturated steps",
                  "paper slow / fast [m] (Sarcos, real)"], rows), ["gauss_table1.json"]


def t_gauss_larger_eights(results):
    d = load(results, "gauss_larger_eights.json")

    def cell(c):
        if c.get("safe_stop") or c.get("faulted"):
            return "stopped"
        return "%s / %s" % (e3(c["rms_error_m"]), e3(c["max_error_m"]))

    rows = [["%g x" % r["scale"], "%.2f x %.2f" % (r["height_m"], r["width_m"]), cell(r["constant"]),
             "%.2f" % r["constant"]["max_tde_energy_norm"], cell(r["scheduled"]),
             "%.2f" % r["scheduled"]["max_tde_energy_norm"]] for r in d["rows"]]
    return table(["size", "height x width [m]", "constant A_bar: RMS / max error [m]", "energy norm",
                  "scheduled A_bar: RMS / max error [m]", "energy norm"], rows), ["gauss_larger_eights.json"]


CONTACT_NAMES = {"gauss_impedance": "Gauss impedance (M^-1)", "gauss_hybrid": "Gauss hybrid (M^-1)",
                 "osftde_impedance": "OSFTDE impedance", "osftde_impedance_unsensed": "OSFTDE impedance, no sensor",
                 "osftde_implicit_force": "OSFTDE implicit force",
                 "osftde_implicit_force_unsensed": "OSFTDE implicit force, no sensor"}


def t_contact_press_slide(results):
    d = load(results, "contact_table.json")["press_and_slide"]
    rows = []
    for r in d["rows"]:
        flags = [k for k in ("faulted", "safe_stop") if r.get(k)]
        rows.append([CONTACT_NAMES.get(r["controller"], r["controller"]), r["model_error"],
                     f(r["first_contact_s"], 3), f(r["impact_peak_n"], 2), f(r["settle_force_error_n"], 3),
                     f(r["rms_force_error_n"], 3), f(r["max_force_error_n"], 3),
                     f(r["rms_plane_error_m"] * 1e3, 2), f(r["max_plane_error_m"] * 1e3, 2),
                     str(r["saturated_steps"]) + ("".join(" (%s)" % x for x in flags))])
    return table(["controller", "model error", "touch [s]", "impact peak [N]", "settle [N]", "RMS F err [N]",
                  "max F err [N]", "RMS xy [mm]", "max xy [mm]", "saturated steps"], rows), ["contact_table.json"]


def t_contact_fidelity(results):
    d = load(results, "contact_table.json")["impedance_fidelity"]
    t = d["target"]
    rows = [["target", "", f(t["inertia"], 3), f(t["damping"], 2), f(t["stiffness"], 1), "", "", ""]]
    for r in d["rows"]:
        rows.append([CONTACT_NAMES.get(r["controller"], r["controller"]), r["model_error"], f(r["inertia"], 3),
                     f(r["damping"], 2), f(r["stiffness"], 1), f(r["fit_rms_n"], 3), f(r["mean_force_n"], 2),
                     f(r["rms_position_error_m"] * 1e3, 3)])
    return table(["controller", "model error", "Lambda [kg]", "B [N s/m]", "K [N/m]", "fit residual [N]",
                  "mean force [N]", "RMS z_d - z [mm]"], rows), ["contact_table.json"]


def t_contact_overactuated(results):
    d = load(results, "contact_table.json")["overactuated"]
    rows = []
    for c in d["cases"]:
        share = ""
        if c.get("biarticular_effort_share") not in (None, 0) or c.get("actuators", 0) > 4:
            share = "%.3f / %.3f" % (c.get("biarticular_effort_share", 0.0), c.get("biarticular_torque_share", 0.0))
        rows.append([c["case"], c["actuators"], e3(c["rms_error_rad"]), "%.3e" % c["effort_n2s"],
                     "%.2f" % c["max_u_n"], "%.2f" % c["min_u_n"], "%d of %d" % (c["negative_steps"], c["steps"]),
                     c["mismatch_steps"], share])
    return table(["case", "actuators", "RMS error [rad]", "effort sum u^2 dt [N^2 s]", "max u [N]", "min u [N]",
                  "steps with u < 0", "steps with D u != inverse dynamics", "biarticular share of u^2 / of abs(tau)"],
                 rows), ["contact_table.json"]


def _sensing_cells(r, events):
    if r.get("faulted"):
        return ["lost: safe stop"] + [""] * (5 if events else 4)
    cells = [e3(r["max_ee_deviation_m"]), e3(r["rms_ee_deviation_m"])]
    if events:
        cells.append(e3(r["event_ee_deviation_m"]))
    cells += [g4(r["max_orientation_error_deg"]), g4(r["torque_noise_rms_nm"])]
    if events:
        cells.append(r["events"])
    return cells


def t_sensing_grid(results):
    d = load(results, "sensing_study.json")
    rows = []
    for r in d["sensing_filter"]:
        q = "off" if r["filter_cutoff_hz"] <= 0 else "%g Hz" % r["filter_cutoff_hz"]
        rows.append([r["sensing"], "%g" % r["a_bar_scale"], q] + _sensing_cells(r, False))
    return table(["sensing", "A_bar scale", "Q cutoff", "max EE deviation [m]", "RMS EE deviation [m]",
                  "max orientation error [deg]", "torque noise [N m]"], rows), ["sensing_study.json"]


def t_sensing_friction(results):
    d = load(results, "sensing_study.json")
    rows = [[r["sensing"], r["friction"], r["correction"]] + _sensing_cells(r, True) for r in d["friction"]]
    return table(["sensing", "friction", "correction", "max EE deviation [m]", "RMS EE deviation [m]",
                  "at events [m]", "max orientation error [deg]", "torque noise [N m]", "events"],
                 rows), ["sensing_study.json"]


def t_hil_timing(results):
    d = load(results, "hil_timing.json")
    rows = []
    for r in d:
        ms = lambda k, s: "%.2f" % (r[k][s] / 1e3)
        rows.append([r["drives"], r["buses"], "%.0f Hz" % r["bus_load_ceiling_hz"],
                     "%s / %s" % (ms("tpdos_in_us", "median"), ms("tpdos_in_us", "p99")),
                     "%s / %s / %s" % (ms("cycle_us", "median"), ms("cycle_us", "p99"), ms("cycle_us", "max")),
                     "%s / %s" % (ms("driver_cpu_us", "median"), ms("driver_cpu_us", "p99")),
                     "%d of %d" % (r["overruns"], r["cycles"]), r.get("environment", "")])
    return table(["drives", "buses", "bus-load ceiling", "SYNC to all TPDOs, median / p99 [ms]",
                  "whole cycle, median / p99 / max [ms]", "driver CPU, median / p99 [ms]", "overruns",
                  "environment"], rows), ["hil_timing.json"]


def t_headline(results):
    p = {(r["controller"], r["model_error"]): r for r in load(results, "paper_table1.json")["rows"]}
    g = {(r["controller"], r["model_error"]): r for r in load(results, "gauss_table1.json")["rows"]}
    rows = []
    for err, what in (("inertia_5pct", "A_hat(q) 5 % off (the paper's case)"), ("params_5pct", "masses and inertias 5 % off"),
                      ("payload_5pct", "5 % unmodelled payload")):
        osf, tde = p[("osf", err)], p[("osftde", err)]
        paper = PAPER_TABLE1.get(("osf", err)), PAPER_TABLE1.get(("osftde", err))
        rows.append(["3-DOF arm, max end-effector deviation [m]", what, e3(osf["max_ee_deviation_m"]),
                     e3(tde["max_ee_deviation_m"]), "%.1fx" % (osf["max_ee_deviation_m"] / tde["max_ee_deviation_m"]),
                     "%.4f / %.4f" % (paper[0][0], paper[1][0]) if paper[0] else ""])
    for err, what in (("none", "exact model"), ("alternating_10pct", "masses and inertias 10 % off")):
        osf, tde = g[("gauss_m1", err)], g[("osftde", err)]
        rows.append(["Panda figure eight (4 s per cycle), RMS tool error [m]; model-based: Gauss N = M^-1", what, e3(osf["rms_error_fast_m"]),
                     e3(tde["rms_error_fast_m"]), "%.2gx" % (osf["rms_error_fast_m"] / tde["rms_error_fast_m"]), ""])
    return table(["experiment", "model error", "model-based (OSF)", "OSFTDE",
                  "model-based / OSFTDE", "paper: OSF / OSFTDE"], rows), ["paper_table1.json", "gauss_table1.json"]


TABLES = {
    "headline": t_headline,
    "paper_table1": t_paper_table1,
    "paper_sweep": t_paper_sweep,
    "gauss_table1": t_gauss_table1,
    "gauss_larger_eights": t_gauss_larger_eights,
    "contact_press_slide": t_contact_press_slide,
    "contact_fidelity": t_contact_fidelity,
    "contact_overactuated": t_contact_overactuated,
    "sensing_grid": t_sensing_grid,
    "sensing_friction": t_sensing_friction,
    "hil_timing": t_hil_timing,
}


def render(name, results=RESULTS):
    lines, files = TABLES[name](results)
    return lines + ["", provenance_line(results, files)]


# ---- results/report.md ------------------------------------------------------------------------

REPORT = [
    ("OSFTDE paper, Table I (3-DOF planar arm, 5 s scenario)", "paper_table1",
     ["fig2_ee_deviation.png", "fig3_orientation_error.png"]),
    ("Where a constant A_bar stops working: the swing amplitude sweep", "paper_sweep", ["amplitude_sweep.png"]),
    ("Gauss-principle paper, Table I (Franka Panda, figure eights)", "gauss_table1",
     ["gauss_fig2_slow_paths.png", "gauss_fig3_fast_paths.png", "gauss_fig4_fast_joints.png"]),
    ("OSFTDE on larger figure eights: constant and scheduled A_bar", "gauss_larger_eights", []),
    ("Contact: press and slide", "contact_press_slide", ["contact_force.png", "contact_paths.png"]),
    ("Contact: impedance fidelity", "contact_fidelity", []),
    ("The overactuated arm", "contact_overactuated", []),
    ("OSFTDE under real sensing: encoder, A_bar and the estimate's filter", "sensing_grid", []),
    ("OSFTDE under real sensing: friction and the correcting element", "sensing_friction", []),
]


def report_text(results):
    out = ["# Results of the main job", "",
           "Written by `sim/scripts/report.py write` at the end of `./osftde.sh main`; every table is rendered",
           "from the JSON file beside this one that its provenance line names. What each table means, and",
           "the setups: [docs/experiments.md](../docs/experiments.md).", ""]
    for title, name, plots in REPORT:
        out += ["## " + title, ""]
        try:
            out += render(name, results)
        except Missing as e:
            out += ["(not available: %s)" % e]
        for p in plots:
            if os.path.exists(os.path.join(results, p)):
                out += ["", "![%s](%s)" % (p, p)]
        out.append("")
    return "\n".join(out)


# ---- generated blocks and quoted examples in Markdown ------------------------------------------

BLOCK = re.compile(r"(<!-- generated: ([a-z0-9_]+) -->\n)(.*?)(<!-- end generated -->)", re.S)
EXAMPLE = re.compile(r"(<!-- example: ([^ ]+) -->\n```[a-z+]*\n)(.*?)(```)", re.S)


def markdown_files():
    files = [os.path.join(ROOT, "README.md"), os.path.join(ROOT, "core", "README.md")]
    docs = os.path.join(ROOT, "docs")
    if os.path.isdir(docs):
        files += sorted(os.path.join(docs, n) for n in os.listdir(docs) if n.endswith(".md"))
    return [p for p in files if os.path.exists(p)]


def filled(text, path, problems):
    def block(m):
        name = m.group(2)
        if name not in TABLES:
            problems.append("%s: unknown generated table '%s' (known: %s)" % (path, name, ", ".join(TABLES)))
            return m.group(0)
        try:
            body = "\n".join(render(name)) + "\n"
        except Missing as e:
            problems.append("%s: table '%s': %s" % (path, name, e))
            return m.group(0)
        return m.group(1) + body + m.group(4)

    def example(m):
        src = os.path.join(ROOT, m.group(2))
        if not os.path.exists(src):
            problems.append("%s: quoted example %s does not exist" % (path, m.group(2)))
            return m.group(0)
        with open(src) as fh:
            body = fh.read()
        return m.group(1) + body + ("" if body.endswith("\n") else "\n") + m.group(4)

    return EXAMPLE.sub(example, BLOCK.sub(block, text))


def docs(check):
    problems, stale = [], []
    for path in markdown_files():
        with open(path) as fh:
            text = fh.read()
        new = filled(text, path, problems)
        if new != text:
            stale.append(os.path.relpath(path, ROOT))
            if not check:
                with open(path, "w") as fh:
                    fh.write(new)
    report = os.path.join(RESULTS, "report.md")
    want = report_text(RESULTS) + "\n"
    have = open(report).read() if os.path.exists(report) else None
    if have != want:
        stale.append("results/report.md")
        if not check:
            with open(report, "w") as fh:
                fh.write(want)
    for p in problems:
        print("report.py: " + p, file=sys.stderr)
    if check:
        for s in stale:
            print("report.py: %s differs from the results files and examples behind it "
                  "(run: python3 sim/scripts/report.py docs, and commit)" % s, file=sys.stderr)
        if not problems and not stale:
            print("report.py: every generated table, results/report.md and every quoted example match")
        return 1 if (problems or stale) else 0
    for s in stale:
        print("report.py: wrote " + s)
    return 1 if problems else 0


# ---- provenance -------------------------------------------------------------------------------

def git(*args):
    try:
        return subprocess.run(["git", "-C", ROOT] + list(args), check=True, capture_output=True,
                              text=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return ""


def machine():
    cpu = ""
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    cpu = re.sub(r"\s+\d+-Core Processor$", "", cpu) or platform.processor() or platform.machine()
    system = platform.system()
    try:
        with open("/etc/debian_version") as fh:
            system = "Debian " + fh.read().strip()
    except OSError:
        pass
    return "%s, %d vCPU, %s" % (cpu, os.cpu_count() or 0, system)


def stamp(files, command, results=RESULTS):
    path = os.path.join(results, PROVENANCE)
    prov = {}
    if os.path.exists(path):
        with open(path) as fh:
            prov = json.load(fh)
    commit = git("rev-parse", "--short=12", "HEAD") or "unknown"
    # Changes to the code behind the results (anything but the results, the docs and Markdown)
    # make the stamp say so: a table is then not reproducible from its commit alone.
    dirty = git("status", "--porcelain", "--", ".", ":!results", ":!docs", ":!*.md")
    if dirty:
        commit += " + uncommitted changes"
    record = {"date": datetime.date.today().isoformat(), "commit": commit, "machine": machine(),
              "command": command}
    for name in files:
        prov[os.path.basename(name)] = record
    with open(path, "w") as fh:
        json.dump(prov, fh, indent=1, sort_keys=True)
        fh.write("\n")


def main(argv):
    if len(argv) >= 2 and argv[1] == "stamp":
        if "--command" not in argv:
            print("usage: report.py stamp FILE... --command CMD", file=sys.stderr)
            return 2
        i = argv.index("--command")
        stamp(argv[2:i], " ".join(argv[i + 1:]))
        return 0
    if len(argv) >= 2 and argv[1] == "write":
        results = argv[2] if len(argv) > 2 else RESULTS
        with open(os.path.join(results, "report.md"), "w") as fh:
            fh.write(report_text(results) + "\n")
        print("report.py: wrote %s" % os.path.join(results, "report.md"))
        return 0
    if len(argv) == 2 and argv[1] in ("docs", "check"):
        return docs(argv[1] == "check")
    print(__doc__, file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv))
