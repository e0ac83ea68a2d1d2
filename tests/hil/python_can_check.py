#!/usr/bin/python3
"""HIL check: python_can_client.py (Debian's python3-can, none of this
project's code) against the drive emulator alone, no firmware on the bus.
Passes iff the client passes every step and the emulator's summary agrees:
drive 1 back in switch on disabled and pre-operational after the client's
quick stop and NMT command, drives 2 and 3 untouched, three SDO aborts.

    python_can_check.py DRIVE_EMULATOR

Results (client transcript, emulator log, capture) in results/python_can_client/.
"""
import os
import subprocess
import sys
import time

sys.dont_write_bytecode = True  # nothing written next to the sources
import hil_can as h  # noqa: E402


def main():
    if len(sys.argv) != 2:
        print("usage: python_can_check.py DRIVE_EMULATOR", file=sys.stderr)
        return 2
    c = h.Check("python_can_client")
    t0 = time.time()
    iface = h.first_iface()
    out = h.results_dir("python_can_client")
    cap = h.Capture(iface, out).start()
    emu = h.Emulator(sys.argv[1], iface, out).start(iface)
    client = os.path.join(os.path.dirname(os.path.abspath(__file__)), "python_can_client.py")
    # Debian's interpreter: it sees Debian's python3-can.
    p = subprocess.run(["/usr/bin/python3", "-B", client, "--channel", iface, "--node", "1"],
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=120)
    with open(os.path.join(out, "client.log"), "w") as f:
        f.write(p.stdout)
    emu.stop()
    tl = cap.stop()
    h.show("python-can client (exit %d)" % p.returncode, p.stdout)
    h.show("drive emulator", emu.text)
    print("capture: %s (%d frames, %d SYNC)" % (tl.path, len(tl.frames), tl.syncs))
    c.equal("client exit code", p.returncode, 0)
    c.equal("drive 1 (emulator) NMT / CiA 402 state", (emu.nmt(1), emu.state(1)), ("pre_operational", "switch_on_disabled"))
    for j in (2, 3):
        c.equal("drive %d (emulator), untouched" % j, (emu.nmt(j), emu.state(j)), ("pre_operational", "switch_on_disabled"))
    c.equal("SDO aborts (emulator)", emu.counters.get("sdo aborts"), 4)
    c.equal("quick stops (emulator)", emu.counters.get("quick stops"), 1)
    sw = [(k, h.cia402_state(s)) for t, k, s in tl.statuswords(1)]
    c.expect([s for k, s in sw] == ["operation_enabled", "quick_stop_active", "switch_on_disabled"]
             or [s for k, s in sw] == ["operation_enabled", "switch_on_disabled"],
             "drive 1's statuswords in its TPDO1 (capture)", ", ".join("SYNC %d %s" % x for x in sw))
    c.note("check took %.1f s" % (time.time() - t0))
    return c.finish()


if __name__ == "__main__":
    sys.exit(main())
