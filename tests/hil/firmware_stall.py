#!/usr/bin/python3
"""HIL check: the firmware's control thread stalls (is not killed) mid-run.

    firmware_stall.py DRIVE_EMULATOR FIRMWARE

The firmware runs with --watchdog-ms 300 --stall-on-sigusr2 3000: after 300
running cycles the check sends SIGUSR2 and the control thread sleeps 3 s after
its current cycle. The firmware's monitor thread (hal/linux/monitor_thread.hpp)
sees no kick for 300 ms, latches the stop and sends NMT enter pre-operational
(node 0) through its own socket: each drive leaves operational and reacts as to
a lost connection (0x6007, as the firmware configures it: quick stop), long before its own RPDO deadline
(0x1400:5 = 1000 ms in lock-step), which therefore never fires (no EMCY 0x8250:
it is armed in operational only). The check reads each drive's statusword by
SDO every ~20 ms meanwhile. When the control thread wakes it obeys the latch:
stop reason watchdog, final mode fault, zero torque in every RPDO it still
writes (the drives, pre-operational, act on none), exit 3.
Results in results/firmware_stall/.
"""
import signal
import sys
import time

sys.dont_write_bytecode = True  # nothing written next to the sources
import hil_can as h  # noqa: E402

NODES = (1, 2, 3)
WATCHDOG_MS, STALL_MS, RPDO_DEADLINE_MS = 300, 3000, 1000
FW_ARGS = ["--duration", "20", "--settle", "0.2", "--watchdog-ms", str(WATCHDOG_MS), "--stall-on-sigusr2", str(STALL_MS)]
SIGNAL_AT_SYNC = 300


def main():
    if len(sys.argv) != 3:
        print("usage: firmware_stall.py DRIVE_EMULATOR FIRMWARE", file=sys.stderr)
        return 2
    emulator, firmware = sys.argv[1], sys.argv[2]
    c = h.Check("firmware_stall")
    t0 = time.time()
    iface, out, cap, emu, fw, ok = h.start_paper_run("firmware_stall", emulator, firmware, FW_ARGS, SIGNAL_AT_SYNC)
    c.expect(ok and fw.proc.poll() is None, "firmware running when signalled")
    raw = h.RawCan(iface)
    t_sig = time.time()
    fw.proc.send_signal(signal.SIGUSR2)
    # The statuswords by SDO while the control thread sleeps (SDO is served in pre-operational too).
    polls = 0
    while time.time() < t_sig + (RPDO_DEADLINE_MS + 500) / 1e3:
        for n in NODES:
            raw.sdo_upload(n, 0x6041, 0, timeout=0.1)
            polls += 1
        time.sleep(0.02)
    raw.close()
    fw.wait(60)
    emu.stop()
    tl = cap.stop()
    h.show("firmware (exit %d, %.2f s after SIGUSR2)" % (fw.rc, fw.t_end - t_sig), fw.text)
    h.show("drive emulator", emu.text)
    print("capture: %s (%d frames, %d SYNC; %d statusword polls)" % (tl.path, len(tl.frames), tl.syncs, polls))
    c.equal("firmware exit code (3: safe stop)", fw.rc, 3)
    c.equal("firmware stop_reason (hil_summary.json)", fw.summary.get("stop_reason"), "watchdog")
    c.equal("firmware final_mode (hil_summary.json)", fw.summary.get("final_mode"), "fault")
    c.equal("the monitor fired and sent its NMT on the bus (hil_summary.json)",
            (fw.summary.get("watchdog_fired"), fw.summary.get("watchdog_nmt_buses")), (True, 1))
    c.expect(not tl.drop_lines, "candump lost no frames", "; ".join(tl.drop_lines) or "no DROPCOUNT line")
    nmt = [e for e in tl.nmt() if e[0] > t_sig]
    c.expect(len(nmt) >= 1 and nmt[0][2] == "enter_pre_operational" and nmt[0][3] == 0,
             "the first NMT command after the signal: enter pre-operational, all nodes (the monitor's)",
             ", ".join("%s node %d at +%.1f ms" % (e[2], e[3], (e[0] - t_sig) * 1e3) for e in nmt) or "none")
    if not nmt:
        return c.finish()
    t_nmt = nmt[0][0]
    last_sync = tl.last(h.SYNC, before=t_nmt)
    c.note("last SYNC before the NMT: SYNC %d at %+.1f ms from the signal" % (last_sync[1], (last_sync[0] - t_sig) * 1e3))
    # The control task kicks at the start of a cycle and sends the SYNC right after: the monitor's
    # timeout runs from about there (its RPDOs follow once the samples are in, tens of ms later in a TCG guest).
    c.within("the monitor's NMT after the firmware's last SYNC (timeout %d ms, poll 15 ms)" % WATCHDOG_MS,
             (t_nmt - last_sync[0]) * 1e3, WATCHDOG_MS - 10, WATCHDOG_MS + 200, " ms")
    print("times in ms from each drive's last RPDO before the monitor's NMT (where its RPDO deadline starts):")
    for n in NODES:
        last_rpdo = tl.last(h.RPDO1 + n, before=t_nmt)
        dt_nmt = (t_nmt - last_rpdo[0]) * 1e3
        c.within("node %d: the monitor's NMT after its last RPDO, well inside its %d ms RPDO deadline"
                 % (n, RPDO_DEADLINE_MS), dt_nmt, 0, RPDO_DEADLINE_MS - 100, " ms")
        sws = [(t, sw) for t, sw in tl.sdo_statuswords(n) if t > t_sig]
        before = [sw for t, sw in sws if t < t_nmt]
        qs = [t for t, sw in sws if t > t_nmt and h.cia402_state(sw) in ("quick_stop_active", "switch_on_disabled")]
        c.expect(before and all(h.cia402_state(sw) == "operation_enabled" for sw in before),
                 "node %d: operation_enabled until the NMT" % n, "%d polls" % len(before))
        c.expect(all(h.cia402_state(sw) != "operation_enabled" for t, sw in sws if t > t_nmt + 0.1),
                 "node %d: never operation_enabled from 100 ms after the NMT on" % n)
        if qs:
            c.within("node %d: first quick_stop_active poll after the NMT" % n, (qs[0] - t_nmt) * 1e3, 0, 300, " ms")
            c.expect(qs[0] < last_rpdo[0] + RPDO_DEADLINE_MS / 1e3,
                     "node %d: quick stop active before its RPDO deadline would have fired" % n,
                     "%+.1f ms from its last RPDO" % ((qs[0] - last_rpdo[0]) * 1e3))
        else:
            c.expect(False, "node %d: quick_stop_active by SDO after the NMT" % n)
        em = tl.emcy(n)
        c.equal("node %d: EMCY 0x8250 (its own RPDO deadline)" % n, len([e for e in em if e[3] == 0x8250]), 0)
        late = [r for r in tl.of(h.RPDO1 + n) if r[0] > t_nmt]
        nonzero = [r for r in late if len(r[3]) >= 4 and (r[3][2] | r[3][3] << 8) != 0]
        c.equal("node %d: RPDOs after the NMT carrying a torque (the woken control thread's)" % n, len(nonzero), 0)
        c.note("node %d: %d RPDOs after the NMT (pre-operational: none acted on); EMCY %s" % (
            n, len(late), " ".join("0x%04X at %+.1f ms" % (e[3], (e[0] - t_nmt) * 1e3) for e in em) or "none"))
    for j in NODES:
        c.expect(emu.nmt(j) == "pre_operational" and emu.state(j) in ("quick_stop_active", "switch_on_disabled"),
                 "drive %d (emulator) pre-operational, quick-stopped at the end" % j, (emu.nmt(j), emu.state(j)))
    c.equal("emulator: RPDO timeouts", emu.counters.get("rpdo timeouts"), 0)
    print("timeline (ms from the signal):")
    tl.describe(t0=t_sig, nodes=NODES, from_sync=last_sync[1] - 1)
    c.note("check took %.1f s" % (time.time() - t0))
    return c.finish()


if __name__ == "__main__":
    sys.exit(main())
