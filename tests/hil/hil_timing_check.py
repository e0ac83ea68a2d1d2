#!/usr/bin/python3
"""HIL check: a short timing sweep (hil_timing.sh: 1, 6 and 12 drives on one
bus, 7 and 12 on two, 100 cycles each at 250 Hz) and what its rows must satisfy
whatever the machine's speed: every run brought its drives up and measured
every cycle, the figures are ordered (median <= p99 <= max), the driver's CPU
time fits inside the cycle it was measured in, and the bus-load ceiling is
the master's worst-case bits per cycle: it falls with the drives per bus and
doubles when the same drives are split over two buses. With 7 drives the
shipped OSFTDE step (the Panda's target configuration) runs inside each cycle
and is timed there; with 1, 6 and 12 no configuration has that many joints.

    hil_timing_check.py DRIVE_EMULATOR FIRMWARE
"""
import json
import os
import subprocess
import sys

here = os.path.dirname(os.path.abspath(__file__))
emulator, firmware = sys.argv[1], sys.argv[2]
out_dir = os.path.join(os.getcwd(), "results", os.environ.get("OSFTDE_HIL_NAME", "hil_timing"))
os.makedirs(out_dir, exist_ok=True)
out = os.path.join(out_dir, "hil_timing.json")
failed = 0


def check(ok, what, value):
    global failed
    print("hil_timing: %s  %s: %s" % ("ok  " if ok else "FAIL", what, value))
    failed += 0 if ok else 1


runs = [("1 6 12", "1"), ("7 12", "2")]
rows = []
for drives, buses in runs:
    p = subprocess.run(["bash", os.path.join(here, "hil_timing.sh"), emulator, firmware, out + ".part",
                        "--drives", drives, "--buses", buses, "--period", "0.004", "--cycles", "100"],
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    print(p.stdout)
    check(p.returncode == 0, "hil_timing.sh --drives '%s' --buses %s exit" % (drives, buses), p.returncode)
    rows += json.load(open(out + ".part"))
os.remove(out + ".part")
json.dump(rows, open(out, "w"), indent=2)
check([(r["drives"], r["buses"]) for r in rows] == [(1, 1), (6, 1), (12, 1), (7, 2), (12, 2)], "rows (drives, buses)",
      [(r["drives"], r["buses"]) for r in rows])
for r in rows:
    name = "%d drives / %d bus(es)" % (r["drives"], r["buses"])
    check(r["cycles"] == 100, name + ": measured cycles", r["cycles"])
    for k in ("wake_us", "tpdos_in_us", "cycle_us", "driver_cpu_us"):
        s = r[k]
        check(0 <= s["median"] <= s["p99"] <= s["max"], name + ": %s median <= p99 <= max" % k, s)
    check(r["driver_cpu_us"]["median"] <= r["cycle_us"]["median"] + 1.0,
          name + ": driver CPU within the cycle (median)", (r["driver_cpu_us"]["median"], r["cycle_us"]["median"]))
    shipped = r["drives"] in (3, 7)
    check(("control_step" in r) == shipped, name + ": the shipped control step in the cycle iff 3 or 7 drives",
          r.get("control_step"))
    if shipped:
        s = r["control_step_us"]
        check(0 < s["median"] <= s["p99"] <= s["max"] and s["median"] <= r["cycle_us"]["median"],
              name + ": control step median <= p99 <= max, inside the cycle (median)", (s, r["cycle_us"]["median"]))
by = {(r["drives"], r["buses"]): r for r in rows}
ceil = [by[(n, 1)]["bus_load_ceiling_hz"] for n in (1, 6, 12)]
check(ceil[0] > ceil[1] > ceil[2] > 250, "bus-load ceiling on one bus falls with the drives, above 250 Hz", ceil)
# 12 drives as 6 + 6: each bus carries what 6 drives on one bus carry.
check(abs(by[(12, 2)]["bus_load_ceiling_hz"] - by[(6, 1)]["bus_load_ceiling_hz"]) < 0.5,
      "12 drives on two buses: the ceiling of 6 on one", (by[(12, 2)]["bus_load_ceiling_hz"], ceil[1]))
print("hil_timing: environment %s; rows in %s" % (rows[0]["environment"], out))
print("hil_timing: %d failed" % failed)
sys.exit(1 if failed else 0)
