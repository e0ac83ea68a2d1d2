#!/usr/bin/python3
"""HIL check: the firmware ended by a signal in the middle of the run.

    firmware_signals.py kill|int|term DRIVE_EMULATOR FIRMWARE

int, term: SIGINT / SIGTERM after 300 running cycles. The firmware's handler
  sets a flag; the control task asks for a quick stop, runs until every drive
  reports switch on disabled, sends NMT enter pre-operational and exits (exit
  code 3: the scenario did not complete). Asserted from hil_summary.json
  (stop_reason requested, final_mode stopped), the emulator's summary
  (switch_on_disabled, pre_operational) and the capture (the quick-stop
  controlword, the drives' statuswords, the NMT command), with the times.

kill: SIGKILL after 300 running cycles: nothing of the firmware runs again,
  so the drives must stop on their own watchdogs, which the firmware set in
  lock-step mode (targets/firmware/main.cpp): 0x1400:5 RPDO deadline 1000 ms,
  0x1016 heartbeat consumer 1500 ms on the firmware's heartbeat (node 0x7F),
  0x6007 = 1 (abort connection: quick stop), 0x605A = 2 (ramp, then switch on
  disabled). Without SYNC there are no TPDOs, so the check reads each drive's
  statusword 0x6041 by SDO every ~20 ms (its own requests, in the capture);
  the EMCY frames 0x8250 (RPDO timeout) and 0x8130 (heartbeat) are timed
  against the last RPDO / the last firmware heartbeat in the capture. The
  emulator advances the quick-stop ramp only on SYNC (lock-step), so the
  drives stay in quick stop active until the check sends SYNCs itself; then
  they ramp to standstill and report switch on disabled.
Results in results/firmware_sig<MODE>/.
"""
import os
import signal
import sys
import time

sys.dont_write_bytecode = True  # nothing written next to the sources
import hil_can as h  # noqa: E402

NODES = (1, 2, 3)
RPDO_DEADLINE_MS, CONSUMER_MS = 1000, 1500
# The scenario would last 20 s: the signal comes long before its end.
FW_ARGS = ["--duration", "20", "--settle", "0.2"]
SIGNAL_AT_SYNC = 300


def start(name, emulator, firmware):
    return h.start_paper_run(name, emulator, firmware, FW_ARGS, SIGNAL_AT_SYNC)


def graceful(c, mode, emulator, firmware):
    sig = {"int": signal.SIGINT, "term": signal.SIGTERM}[mode]
    iface, out, cap, emu, fw, ok = start("firmware_sig" + mode, emulator, firmware)
    c.expect(ok and fw.proc.poll() is None, "firmware running when signalled")
    t_sig = time.time()
    fw.proc.send_signal(sig)
    fw.wait(120)
    emu.stop()
    tl = cap.stop()
    h.show("firmware (exit %d, %.2f s after %s)" % (fw.rc, fw.t_end - t_sig, sig.name), fw.text)
    h.show("drive emulator", emu.text)
    print("capture: %s (%d frames, %d SYNC)" % (tl.path, len(tl.frames), tl.syncs))
    c.equal("firmware exit code (3: the scenario did not complete)", fw.rc, 3)
    c.expect("stopped by signal" in fw.text, "firmware says it was stopped by the signal")
    c.equal("firmware stop_reason (hil_summary.json)", fw.summary.get("stop_reason"), "requested")
    c.equal("firmware final_mode (hil_summary.json)", fw.summary.get("final_mode"), "stopped")
    c.expect(not tl.drop_lines, "candump lost no frames", "; ".join(tl.drop_lines) or "no DROPCOUNT line")
    for j in NODES:
        c.equal("drive %d (emulator) NMT / CiA 402 state after the run" % j, (emu.nmt(j), emu.state(j)),
                ("pre_operational", "switch_on_disabled"))
    c.equal("EMCY frames on the bus", len(tl.emcy()), 0)
    qs = [tl.first_controlword(n, "quick_stop") for n in NODES]
    c.expect(None not in qs and all(q[0] > t_sig for q in qs), "quick stop (controlword 0x0002) to every drive after the signal",
             ", ".join("node %d SYNC %d +%.1f ms" % (n, q[1], (q[0] - t_sig) * 1e3) for n, q in zip(NODES, qs) if q))
    if None in qs:
        return
    k_q = min(q[1] for q in qs)
    sod = [tl.first_state(n, "switch_on_disabled", t_sig) for n in NODES]
    c.expect(None not in sod, "every drive reports switch_on_disabled after the quick stop",
             ", ".join("node %d SYNC %d (+%d cycles, +%.1f ms)" % (n, s[1], s[1] - k_q, (s[0] - t_sig) * 1e3)
                       for n, s in zip(NODES, sod) if s))
    nmt = [e for e in tl.nmt() if e[0] > t_sig]
    c.expect(len(nmt) == 1 and nmt[0][2] == "enter_pre_operational" and nmt[0][3] == 0,
             "one NMT command after the signal: enter pre-operational, all nodes",
             ", ".join("%s node %d at +%.1f ms" % (e[2], e[3], (e[0] - t_sig) * 1e3) for e in nmt) or "none")
    if None not in sod and nmt:
        c.expect(nmt[0][0] > max(s[0] for s in sod), "NMT pre-operational after the last drive reported standstill")
    c.expect(tl.syncs - k_q < 100, "SYNCs from the quick stop to the end", tl.syncs - k_q)
    print("timeline (ms from the signal):")
    tl.describe(t0=t_sig, nodes=NODES, from_sync=k_q - 1)


def kill(c, emulator, firmware):
    iface, out, cap, emu, fw, ok = start("firmware_sigkill", emulator, firmware)
    c.expect(ok and fw.proc.poll() is None, "firmware running when killed")
    raw = h.RawCan(iface)
    t_kill = time.time()
    fw.proc.kill()
    fw.wait(10)
    # Poll the statuswords until both watchdogs have fired, then some.
    polls = 0
    end = t_kill + (CONSUMER_MS + 600) / 1e3
    while time.time() < end:
        for n in NODES:
            raw.sdo_upload(n, 0x6041, 0, timeout=0.1)
            polls += 1
        time.sleep(0.02)
    t_syncs = time.time()
    # No SYNC, no lock-step cycle: the quick-stop ramp has not moved. Run the cycles ourselves.
    for _ in range(30):
        raw.send(h.SYNC)
        time.sleep(0.01)
    time.sleep(0.3)
    after = {n: raw.sdo_upload(n, 0x6041, 0)[0] for n in NODES}
    raw.close()
    emu.stop()
    tl = cap.stop()
    h.show("firmware (killed, exit %d)" % fw.rc, fw.text)
    h.show("drive emulator", emu.text)
    print("capture: %s (%d frames, %d SYNC; %d statusword polls)" % (tl.path, len(tl.frames), tl.syncs, polls))
    c.equal("firmware exit status (SIGKILL)", fw.rc, -signal.SIGKILL)
    c.expect(not tl.drop_lines, "candump lost no frames", "; ".join(tl.drop_lines) or "no DROPCOUNT line")
    last_sync = tl.last(h.SYNC, before=t_syncs)
    last_hb = tl.last(h.HEARTBEAT + h.MASTER_NODE)
    c.expect(last_sync is not None and last_sync[0] <= t_kill + 0.05, "the firmware's last SYNC before the kill",
             "SYNC %d at %+.1f ms from the kill" % (last_sync[1], (last_sync[0] - t_kill) * 1e3) if last_sync else "none")
    print("times in ms from the kill (the last RPDO / firmware heartbeat is where each drive's watchdog starts):")
    for n in NODES:
        last_rpdo = tl.last(h.RPDO1 + n)
        em = tl.emcy(n)
        e8250 = [e for e in em if e[3] == 0x8250]
        e8130 = [e for e in em if e[3] == 0x8130]
        sws = [(t, sw) for t, sw in tl.sdo_statuswords(n) if t > t_kill and t < t_syncs]
        before = [sw for t, sw in sws if e8250 and t < e8250[0][0]]
        qs = [t for t, sw in sws if h.cia402_state(sw) == "quick_stop_active"]
        c.note("node %d: last RPDO %+.1f ms (controlword 0x%04X), last firmware heartbeat %+.1f ms, EMCY 0x8250 %s, "
               "EMCY 0x8130 %s, statusword by SDO: %s" % (
                   n, (last_rpdo[0] - t_kill) * 1e3, last_rpdo[3][0] | last_rpdo[3][1] << 8,
                   (last_hb[0] - t_kill) * 1e3,
                   " ".join("%+.1f ms" % ((e[0] - t_kill) * 1e3) for e in e8250) or "none",
                   " ".join("%+.1f ms" % ((e[0] - t_kill) * 1e3) for e in e8130) or "none",
                   ", ".join("0x%04X %s from %+.1f ms" % (sw, h.cia402_state(sw), (t - t_kill) * 1e3)
                             for t, sw in dedupe(sws))))
        c.equal("node %d: one EMCY 0x8250 (RPDO timeout), one 0x8130 (heartbeat consumer)" % n,
                (len(e8250), len(e8130)), (1, 1))
        if e8250:
            c.within("node %d: EMCY 0x8250 after its last RPDO" % n, (e8250[0][0] - last_rpdo[0]) * 1e3,
                     RPDO_DEADLINE_MS, RPDO_DEADLINE_MS + 300, " ms")
        if e8130:
            c.within("node %d: EMCY 0x8130 after the firmware's last heartbeat" % n, (e8130[0][0] - last_hb[0]) * 1e3,
                     CONSUMER_MS, CONSUMER_MS + 300, " ms")
        c.expect(before and all(h.cia402_state(sw) == "operation_enabled" for sw in before),
                 "node %d: operation_enabled until the RPDO timeout" % n, "%d polls" % len(before))
        if qs and e8250:
            c.within("node %d: first quick_stop_active poll after the EMCY 0x8250" % n, (qs[0] - e8250[0][0]) * 1e3,
                     0, 300, " ms")
        else:
            c.expect(False, "node %d: quick_stop_active by SDO after the RPDO timeout" % n)
        c.equal("node %d: still quick_stop_active when the check sends SYNC" % n,
                h.cia402_state(sws[-1][1]) if sws else None, "quick_stop_active")
        st = tl.first_state(n, "switch_on_disabled", t_syncs)
        c.expect(st is not None, "node %d: switch_on_disabled in its TPDO after the check's SYNCs" % n,
                 "SYNC %d (the check's SYNC #%d, %+.1f ms from the kill)" % (st[1], st[1] - last_sync[1], (st[0] - t_kill) * 1e3) if st else "never")
        c.equal("node %d: 0x6041 at the end (SDO)" % n, h.cia402_state(after[n]) if after[n] is not None else None,
                "switch_on_disabled")
    for j in NODES:
        # Nobody sent NMT after the kill: the drives stay operational, braked.
        c.equal("drive %d (emulator) NMT / CiA 402 state at the end" % j, (emu.nmt(j), emu.state(j)),
                ("operational", "switch_on_disabled"))
    c.equal("emulator: RPDO timeouts, heartbeat timeouts, quick stops",
            (emu.counters.get("rpdo timeouts"), emu.counters.get("heartbeat timeouts"), emu.counters.get("quick stops")),
            (3, 3, 3))
    print("timeline (ms from the kill):")
    tl.describe(t0=t_kill, nodes=NODES, from_sync=last_sync[1] if last_sync else 0)


def dedupe(sws):
    out, prev = [], None
    for t, sw in sws:
        if sw != prev:
            out.append((t, sw))
        prev = sw
    return out


def main():
    modes = ("kill", "int", "term")
    if len(sys.argv) != 4 or sys.argv[1] not in modes:
        print("usage: firmware_signals.py kill|int|term DRIVE_EMULATOR FIRMWARE", file=sys.stderr)
        return 2
    c = h.Check("firmware_sig" + sys.argv[1])
    t0 = time.time()
    if sys.argv[1] == "kill":
        kill(c, sys.argv[2], sys.argv[3])
    else:
        graceful(c, sys.argv[1], sys.argv[2], sys.argv[3])
    c.note("check took %.1f s" % (time.time() - t0))
    return c.finish()


if __name__ == "__main__":
    sys.exit(main())
