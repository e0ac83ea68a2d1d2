#!/usr/bin/python3
"""HIL check: one fault injected by the drive emulator (--fault), the firmware's
reaction (hil_summary.json: stop_reason, final_mode, the master's counters) and
the drives' (the emulator's exit summary: NMT and CiA 402 state per joint),
with the fault's timeline read from the candump capture.

    drive_faults.py CASE DRIVE_EMULATOR FIRMWARE

CASE (one check each, registered in CMakeLists.txt):
  drive_fault  2:fault=0x2310@300      stop drive_fault, stopped; drive 2 fault, the others braked
  silence      3:silence@40            stop missed_samples, fault (the silent drive never reports standstill)
  drop         1:drop=0.002,4242@100-600  run completes; every cycle with a dropped TPDO is one master timeout
  bad_dlc      1:bad-dlc@300-306       malformed frames counted; 4 invalid samples in a row: missed_samples
  unknown_cob  2:unknown-cob@300       never reaches the master (its CAN filters); SDO answers it did not ask for do
  bus_off      3:bus-off@40            as silence, and the drive hears nothing: its own RPDO deadline stops it

The firmware runs the paper scenario for 0.5 s after 0.2 s settling (701
running cycles, lock-step). Results in results/fault_<CASE>/. silence and
bus_off warm the emulator up with 20 cycles of their own, then fail the drive
20 cycles into the firmware's run, with a 15 ms collect timeout: see
dead_drive().

Which cycle a frame belongs to: a drive sends one TPDO1 per SYNC from the
first SYNC on, so its n-th TPDO1 answers SYNC n even when it arrives after a
later SYNC (a slow guest; the master takes such a late frame for the current
cycle's). The master's view of each cycle (what it collected before it wrote
its RPDOs) is reconstructed from the capture (hil_can.Timeline.collects) and
compared with its timeout counter.
"""
import re
import sys
import time

sys.dont_write_bytecode = True  # nothing written next to the sources
import hil_can as h  # noqa: E402

MAX_MISSED = 3  # ControlTask::Config::max_missed_samples: the stop comes with the 4th invalid sample in a row
SCENARIO = ["--duration", "0.5", "--settle", "0.2"]
RUNNING_CYCLES = 701
WARMUP_SYNCS = 20
DEAD_AT, DEAD_COLLECT_MS, DEAD_STOP_MS = WARMUP_SYNCS + 20, 15, 400  # see dead_drive()
NODES = (1, 2, 3)


def run(case, emulator, firmware, faults, fw_args, timeout=240, during=None, warmup=False):
    iface = h.first_iface()
    out = h.results_dir("fault_" + case)
    h.warm(emulator, firmware)
    cap = h.Capture(iface, out).start()
    emu = h.Emulator(emulator, iface, out, faults).start(iface)
    warmed = h.warm_emulator(iface, syncs=WARMUP_SYNCS) if warmup else None
    fw = h.Firmware(firmware, iface, out, SCENARIO + fw_args).start()
    fw.warmed = warmed
    if during is not None:
        during(cap)
    fw.wait(timeout)
    emu.stop()
    tl = cap.stop()
    h.show("firmware (exit %d, %.1f s)" % (fw.rc, fw.t_end - fw.t_start), fw.text)
    h.show("drive emulator", emu.text)
    print("capture: %s (%d frames, %d SYNC%s)" % (tl.path, len(tl.frames), tl.syncs,
                                                 ", candump: " + "; ".join(tl.drop_lines) if tl.drop_lines else ""))
    return fw, emu, tl


def common(c, fw, emu, tl, stop_reason, final_mode, rc, collect_ms=1000, first_sync=1):
    c.equal("firmware stop_reason (hil_summary.json)", fw.summary.get("stop_reason"), stop_reason)
    c.equal("firmware final_mode (hil_summary.json)", fw.summary.get("final_mode"), final_mode)
    c.equal("firmware exit code", fw.rc, rc)
    c.expect(not tl.drop_lines, "candump lost no frames", "; ".join(tl.drop_lines) or "no DROPCOUNT line")
    view = tl.collects(NODES, collect_ms / 1e3, first_sync=first_sync)
    sure = sum(1 for v in view.values() if v["missing"])
    likely = sum(1 for v in view.values() if v["missing_by_deadline"])
    late = sorted(k for k, v in view.items() if v["extra"])
    c.within("master timeouts (hil_summary.json) vs the incomplete collects reconstructed from the capture "
             "(%d surely, %d by the deadline)" % (sure, likely), fw.master("timeouts"), sure, likely)
    if late:
        c.note("cycles whose collect window also held late TPDOs of earlier cycles (the master takes the first "
               "complete set, i.e. a stale sample): SYNC %s" % short_list(late))
    return view


def short_list(ks, n=12):
    return ", ".join(map(str, ks[:n])) + (" ... (%d)" % len(ks) if len(ks) > n else "")


def states(c, emu, expected):
    for j, (nmt, state) in expected.items():
        c.equal("drive %d (emulator) NMT / CiA 402 state after the run" % j, (emu.nmt(j), emu.state(j)), (nmt, state))


def first_quick_stop(tl, nodes, after_sync=0):
    got = [tl.first_controlword(n, "quick_stop", after_sync) for n in nodes]
    return None if None in got else min(got)


def stop_after_missed(c, fw, view, k_q, node, what):
    """The quick stop came with the 4th incomplete collect in a row of the running phase (the firmware
    counts missed samples only while running: from SYNC k_q - running_cycles + 1 on): the 4 collects
    missed something by their deadline, the one before was complete before its RPDO. Returns the SYNCs
    of those 4 and whether `node` was missing in each."""
    k_run0 = k_q - fw.summary.get("running_cycles", 0) + 1
    ks = list(range(k_q - MAX_MISSED, k_q + 1))
    before = k_q - MAX_MISSED - 1
    ok = (ks[0] >= k_run0 and all(view.get(k, {}).get("missing_by_deadline") for k in ks)
          and (before < k_run0 or not view.get(before, {}).get("missing")))
    c.expect(ok, "quick stop (SYNC %d) with the 4th incomplete collect in a row since running began (SYNC %d)"
             % (k_q, k_run0), "%s; %s" % (what, "; ".join(
                 "SYNC %d missing %s" % (k, ",".join("%d:%s" % m for m in view.get(k, {}).get("missing_by_deadline", []))
                                         or "-")
                 for k in range(max(before, 1), k_q + 1))))
    return ks, all(any(n == node for n, p in view.get(k, {}).get("missing_by_deadline", [])) for k in ks)


def case_drive_fault(c, emulator, firmware):
    fw, emu, tl = run("drive_fault", emulator, firmware, ["2:fault=0x2310@300"], [])
    em = tl.emcy(2)
    c.expect(len(em) == 1 and em[0][3] == 0x2310, "one EMCY 0x2310 from node 2 on the bus",
             ", ".join("at SYNC %d, code 0x%04X" % (k, code) for t, k, n, code, r in em) or "none")
    common(c, fw, emu, tl, "drive_fault", "stopped", 3)
    c.equal("master EMCY count", fw.master("emcy"), 1)
    states(c, emu, {1: ("pre_operational", "switch_on_disabled"), 2: ("pre_operational", "fault"),
                    3: ("pre_operational", "switch_on_disabled")})
    tp = tl.tpdo1(2)
    faulted = [i + 1 for i, (t, k, d) in enumerate(tp) if h.cia402_state(d[0] | d[1] << 8) == "fault"]
    c.equal("first TPDO1 of drive 2 reporting fault (fault@300 acts in cycle 301)", faulted[0] if faulted else None, 301)
    if not em or not faulted:
        return
    t_f = em[0][0]
    c.equal("TPDO1 of drive 2 before its EMCY", sum(1 for t, k, d in tp if t < t_f), 300)
    t_seen = tp[faulted[0] - 1][0]
    k_seen = tl.sync_of_rpdo_after(t_seen)
    qs = first_quick_stop(tl, (1, 3))
    c.expect(qs is not None and qs[1] == k_seen, "quick stop (controlword 0x0002) to drives 1 and 3 in the cycle the "
             "master received drive 2's fault statusword",
             "SYNC %d (fault received in SYNC %s's cycle), %.1f ms after the EMCY" % (qs[1], k_seen, (qs[0] - t_f) * 1e3)
             if qs else "never")
    c.equal("controlword to drive 2 (in fault) from then on", [h.controlword_name(cw) for t, k, cw in
                                                              tl.controlwords(2) if t > t_seen], ["disable_voltage"])
    for n in (1, 3):
        s = tl.first_state(n, "switch_on_disabled", t_f)
        c.expect(s is not None, "drive %d reports switch_on_disabled (quick stop option 2: ramp, then brake)" % n,
                 "SYNC %d, %d cycles after the quick stop" % (s[1], s[1] - qs[1]) if s and qs else "never")
    print("timeline:")
    tl.describe(t0=t_f, nodes=(1, 2, 3), from_sync=k_seen - 1)


def dead_drive(c, case, kind, emulator, firmware):
    """A drive that stops answering for good, from cycle DEAD_AT + 1 on.

    The stop can then only end by the stop timeout (on the loop's clock: one lock-step cycle per ms),
    and until the master's consumer time for the dead drive's heartbeat (1.5 s of wall time in
    lock-step) runs out, every one of those cycles waits the whole collect timeout for it; after that
    the master no longer waits for it. These runs use --collect-timeout-ms DEAD_COLLECT_MS (15 ms)
    and --stop-timeout-ms DEAD_STOP_MS (400 ms: 400 cycles, a few seconds here; the live drives'
    quick-stop ramps take 10-20 cycles, and the drives' own RPDO (1 s) and heartbeat (1.5 s)
    deadlines, on the guest's wall clock, still pass within it). A slow guest then misses samples of
    live drives now and then, and a late TPDO leaves the master's view of a drive a cycle behind, which stretches the enable sequence
    (one controlword step per cycle in which the view is current). The emulator's first cycles with
    live drives are the slowest (50-80 ms): the check runs them itself first (hil_can.warm_emulator,
    WARMUP_SYNCS cycles). The drive dies 20 cycles into the firmware's run: after it has reported
    operation enabled (the firmware's cycle 4 when every collect is in time) with room for a slow
    enable sequence, and early enough that four slow cycles in a row of the live drives alone are
    unlikely before it. Four missed samples in a row stop the run; the dead drive never reports
    standstill, so the stop ends by its timeout."""
    fw, emu, tl = run(case, emulator, firmware, ["3:%s@%d" % (kind, DEAD_AT)],
                      ["--collect-timeout-ms", str(DEAD_COLLECT_MS), "--stop-timeout-ms", str(DEAD_STOP_MS)],
                      timeout=100, warmup=True)
    c.equal("drives after the check's %d warm-up cycles (by SDO)" % WARMUP_SYNCS, fw.warmed,
            {n: "switch_on_disabled" for n in NODES})
    view = common(c, fw, emu, tl, "missed_samples", "fault", 3, DEAD_COLLECT_MS, first_sync=WARMUP_SYNCS + 1)
    tp = tl.tpdo1(3)
    c.equal("TPDO1, TPDO2 sent by drive 3 (one per cycle, none from cycle %d on)" % (DEAD_AT + 1),
            (len(tp), tl.count(h.TPDO2 + 3)), (DEAD_AT, DEAD_AT))
    c.equal("drive 3's state in its last TPDO", h.cia402_state(tp[-1][2][0] | tp[-1][2][1] << 8) if tp else None,
            "operation_enabled")
    node3 = {h.EMCY_BASE + 3, h.TPDO1 + 3, h.TPDO2 + 3, h.SDO_TX + 3, h.HEARTBEAT + 3}
    t_last = max(t for t, k, i, d in tl.frames if i in (h.TPDO1 + 3, h.TPDO2 + 3)) if tp else 0
    # Its heartbeat runs on a timer: one may still go out before the emulator's next cycle applies the fault.
    after = [(t - t_last, i) for t, k, i, d in tl.frames if t > t_last and i in node3]
    c.equal("frames from node 3 later than 100 ms after its last TPDO", sum(1 for dt, i in after if dt > 0.1), 0)
    if after:
        c.note("node 3 after its last TPDO: %s" % ", ".join("0x%03X at +%.1f ms" % (i, dt * 1e3) for dt, i in after[:5]))
    qs = first_quick_stop(tl, (1, 2))
    if qs is None:
        c.expect(False, "quick stop to drives 1 and 2 after the fault", "never")
        return fw, emu, tl, None
    ks, by_fault = stop_after_missed(c, fw, view, qs[1], 3, "drive 3's last TPDO1 came in SYNC %d's window" %
                                     tp[-1][1] if tp else "")
    own = [k for k in ks if all(n == 3 for n, p in view.get(k, {}).get("missing_by_deadline", []))]
    c.expect(qs[1] > DEAD_AT and any(n == 3 for n, p in view[qs[1]]["missing_by_deadline"]),
             "the stop came after the fault, drive 3 missing in the collect that stopped the run",
             "SYNC %d; of the 4 missed samples %d lacked only drive 3%s" % (
                 qs[1], len(own), "" if len(own) == len(ks) else " (the others: a slow guest, live drives late)"))
    for n in (1, 2):
        s = tl.first_state(n, "switch_on_disabled", qs[0])
        c.expect(s is not None, "drive %d reports switch_on_disabled" % n,
                 "SYNC %d, %d cycles after the quick stop" % (s[1], s[1] - qs[1]) if s else "never")
    m = re.search(r"after (\d+) running cycles, (\d+) ticks", fw.text)
    c.note("the firmware sent %d SYNCs after the quick stop, each cycle waiting up to %d ms for drive 3 until its "
           "heartbeat was lost; run %.1f s; "
           "loop ticks %s" % (tl.syncs - qs[1], DEAD_COLLECT_MS, fw.t_end - fw.t_start, m.group(2) if m else "?"))
    c.within("SYNCs from the quick stop to the end (stop timeout: %d cycles)" % DEAD_STOP_MS, tl.syncs - qs[1],
             DEAD_STOP_MS, DEAD_STOP_MS + 10)
    c.equal("master heartbeat timeouts (drive 3's heartbeat lost)", fw.master("heartbeat_timeouts"), 1)
    return fw, emu, tl, qs


def case_silence(c, emulator, firmware):
    fw, emu, tl, qs = dead_drive(c, "silence", "silence", emulator, firmware)
    # A silent transmitter still receives: drive 3 got the quick stop and the NMT command.
    states(c, emu, {1: ("pre_operational", "switch_on_disabled"), 2: ("pre_operational", "switch_on_disabled"),
                    3: ("pre_operational", "switch_on_disabled")})
    c.expect(emu.counters.get("tx suppressed", 0) > 0, "emulator suppressed drive 3's frames",
             emu.counters.get("tx suppressed"))
    c.equal("drive RPDO / heartbeat-consumer timeouts (emulator)",
            (emu.counters.get("rpdo timeouts"), emu.counters.get("heartbeat timeouts")), (0, 0))
    print("timeline:")
    tl.describe(nodes=(1, 2, 3), from_sync=DEAD_AT - 1, to_sync=(qs[1] + 30) if qs else 40)


def case_bus_off(c, emulator, firmware):
    fw, emu, tl, qs = dead_drive(c, "bus_off", "bus-off", emulator, firmware)
    # Off the bus the drive hears nothing: no quick stop, no NMT from the firmware. Its RPDO deadline
    # (0x1400:5, 1000 ms) fires and 0x6007 = quick stop acts; its EMCY 0x8250 is not sent (bus-off),
    # nor is its heartbeat-consumer EMCY; the SYNC cycles go on, so its ramp ends in switch on disabled.
    states(c, emu, {1: ("pre_operational", "switch_on_disabled"), 2: ("pre_operational", "switch_on_disabled"),
                    3: ("operational", "switch_on_disabled")})
    c.equal("drive RPDO timeouts (emulator: drive 3's own deadline)", emu.counters.get("rpdo timeouts"), 1)
    c.equal("drive heartbeat-consumer timeouts (emulator: drive 3)", emu.counters.get("heartbeat timeouts"), 1)
    c.equal("quick stops (emulator: 3 in the warm-up; then drives 1, 2 commanded, drive 3 on its own)",
            emu.counters.get("quick stops"), 3 + 3)
    c.equal("EMCY frames on the bus (drive 3's are suppressed)", len(tl.emcy()), 0)
    st, frames, busoff = fw.iface_line(h.first_iface())
    c.equal("firmware's interface: state, error frames, bus-off entries (vcan signals nothing)", (st, frames, busoff),
            ("error_active", 0, 0))
    print("timeline:")
    tl.describe(nodes=(1, 2, 3), from_sync=DEAD_AT - 1, to_sync=(qs[1] + 30) if qs else 40)


def case_drop(c, emulator, firmware):
    fraction, seed, start, end = 0.002, 4242, 100, 600
    predicted = h.xorshift32_drops(seed, fraction, 2 * (end - start))  # TPDO1, TPDO2 of drive 1 each cycle
    frames = [(start + 1 + j // 2, "TPDO%d" % (j % 2 + 1)) for j in predicted]
    cycles = sorted({k for k, _ in frames})
    c.note("predicted from the seed: %d frames dropped, %s" % (len(frames), ", ".join("cycle %d %s" % f for f in frames)))
    fw, emu, tl = run("drop", emulator, firmware, ["1:drop=%g,%d@%d-%d" % (fraction, seed, start, end)],
                      ["--collect-timeout-ms", "600"])
    view = common(c, fw, emu, tl, "requested", "stopped", 0, 600)
    c.equal("running cycles", fw.summary.get("running_cycles"), RUNNING_CYCLES)
    c.equal("frames dropped (emulator)", emu.counters.get("tx dropped"), len(frames))
    c.equal("TPDO1 / TPDO2 frames of drive 1 in the capture", (len(tl.tpdo1(1)), tl.count(h.TPDO2 + 1)),
            (tl.syncs - sum(1 for f in frames if f[1] == "TPDO1"), tl.syncs - sum(1 for f in frames if f[1] == "TPDO2")))
    missing = [(k, p) for k in sorted(view) for n, p in view[k]["missing"]]
    c.equal("TPDOs missing in the master's collects (reconstructed)", missing, frames)
    c.equal("master timeouts (one per cycle with a dropped TPDO)", fw.master("timeouts"), len(cycles))
    c.equal("drive RPDO timeouts (emulator): the 600 ms waits stay under the 1000 ms deadline",
            emu.counters.get("rpdo timeouts"), 0)
    c.equal("master EMCY count", fw.master("emcy"), 0)
    states(c, emu, {j: ("pre_operational", "switch_on_disabled") for j in (1, 2, 3)})


def case_bad_dlc(c, emulator, firmware):
    start, end = 300, 306
    n = end - start
    fw, emu, tl = run("bad_dlc", emulator, firmware, ["1:bad-dlc@%d-%d" % (start, end)], ["--collect-timeout-ms", "150"])
    view = common(c, fw, emu, tl, "missed_samples", "stopped", 3, 150)
    tp = tl.tpdo1(1)
    tp2 = [d for t, k, i, d in tl.frames if i == h.TPDO2 + 1]
    c.equal("TPDO1 of drive 1 one byte short (5 of 6), cycles", [i + 1 for i, f in enumerate(tp) if len(f[2]) != 6],
            list(range(start + 1, end + 1)))
    c.equal("TPDO2 of drive 1 one byte short (3 of 4), cycles", [i + 1 for i, d in enumerate(tp2) if len(d) != 4],
            list(range(start + 1, end + 1)))
    c.equal("malformed frames sent (emulator)", emu.counters.get("tx malformed"), 2 * n)
    c.equal("master malformed frames (hil_summary.json)", fw.master("malformed"), 2 * n)
    c.equal("master timeouts (the cycles without a valid sample of drive 1)", fw.master("timeouts"), n)
    qs = first_quick_stop(tl, (1, 2, 3))
    if qs:
        ks, by_fault = stop_after_missed(c, fw, view, qs[1], 1, "cycles %d-%d malformed" % (start + 1, end))
        c.expect(by_fault, "drive 1 (malformed) missing in each of the 4 collects")
        c.note("quick stop in SYNC %d's cycle, the 4th after the first malformed TPDO1 (cycle %d)" % (qs[1], start + 1))
    else:
        c.expect(False, "quick stop after the malformed frames", "never")
    c.equal("drive RPDO / heartbeat timeouts (emulator)",
            (emu.counters.get("rpdo timeouts"), emu.counters.get("heartbeat timeouts")), (0, 0))
    states(c, emu, {j: ("pre_operational", "switch_on_disabled") for j in (1, 2, 3)})
    print("timeline:")
    tl.describe(nodes=(1, 2, 3), from_sync=start, to_sync=end + 20)


def case_unknown_cob(c, emulator, firmware):
    asked = 2

    sync = h.RawCan(h.first_iface(), [(h.SYNC, 0x7FF)])

    def ask(cap):
        # Answers the master did not ask for, on a COB-ID it receives (0x581): "unexpected".
        ok = sync.wait_frames(lambda i, d: True, 100, 60)
        sync.close()
        if not ok:
            return
        raw = h.RawCan(h.first_iface())
        for _ in range(asked):
            v, abort = raw.sdo_upload(1, 0x6041, 0)
            c.note("SDO upload 0x6041 from drive 1 during the run: %s" %
                   ("0x%04X %s" % (v, h.cia402_state(v)) if v is not None else "no answer (abort %s)" % abort))
        raw.close()

    fw, emu, tl = run("unknown_cob", emulator, firmware, ["2:unknown-cob@300"], [], during=ask)
    common(c, fw, emu, tl, "requested", "stopped", 0)
    n382 = tl.count(0x382)
    c.expect(n382 > 0 and n382 == emu.counters.get("tx malformed"), "frames on 0x382 (TPDO3 of node 2, not configured)",
             "%d in the capture, %s sent (emulator)" % (n382, emu.counters.get("tx malformed")))
    first = tl.of(0x382)[0][0] if n382 else None
    c.equal("TPDO1 of drive 2 up to its first 0x382 frame (unknown-cob@300: sent after the TPDOs from cycle 301)",
            sum(1 for t, k, d in tl.tpdo1(2) if first is not None and t < first), 301)
    # The master's receive filters pass only TPDO1/2, heartbeat, EMCY and SDO answers of its drives.
    c.equal("master unexpected frames = the SDO answers it did not ask for (0x382 is filtered)",
            fw.master("unexpected"), asked)
    c.equal("master malformed frames", fw.master("malformed"), 0)
    c.equal("running cycles", fw.summary.get("running_cycles"), RUNNING_CYCLES)
    states(c, emu, {j: ("pre_operational", "switch_on_disabled") for j in (1, 2, 3)})


CASES = {"drive_fault": case_drive_fault, "silence": case_silence, "drop": case_drop, "bad_dlc": case_bad_dlc,
         "unknown_cob": case_unknown_cob, "bus_off": case_bus_off}


def main():
    if len(sys.argv) != 4 or sys.argv[1] not in CASES:
        print("usage: drive_faults.py %s DRIVE_EMULATOR FIRMWARE" % "|".join(CASES), file=sys.stderr)
        return 2
    c = h.Check("fault_" + sys.argv[1])
    t0 = time.time()
    CASES[sys.argv[1]](c, sys.argv[2], sys.argv[3])
    c.note("check took %.1f s" % (time.time() - t0))
    return c.finish()


if __name__ == "__main__":
    sys.exit(main())
