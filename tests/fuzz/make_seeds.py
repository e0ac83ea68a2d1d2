#!/usr/bin/env python3
"""Writes the seed corpora of the CAN fuzz targets into tests/fuzz/corpus/<target>/.

Each seed is a sequence of 11-byte records (tests/fuzz/fuzz_frames.hpp):
identifier word (COB-ID bits 0-10, RTR bit 11, ctl bits 12-15) little endian,
the dlc byte, 8 data bytes. The frames are the ones the firmware and the drives
exchange (CiA 301 / CiA 402, the mappings of hal/canopen/pdo.hpp), written out
by hand here; the SDO ones follow the examples of CiA 301 7.2.4.3 (initiate
download/upload, expedited, with and without size, abort).

No dependencies: any python3 runs it. Re-run after changing a record layout
(`python3 tests/fuzz/make_seeds.py`); it rewrites the corpus folders.
"""
import os
import shutil
import struct

HERE = os.path.dirname(os.path.abspath(__file__))
CORPUS = os.path.join(HERE, "corpus")


def rec(cob, data=b"", dlc=None, rtr=False, ctl=0):
    """One record: `data` padded to 8 bytes, dlc = len(data) unless given."""
    data = bytes(data)
    assert len(data) <= 8 and 0 <= cob <= 0x7FF and 0 <= ctl <= 15
    word = cob | (0x800 if rtr else 0) | (ctl << 12)
    return struct.pack("<HB", word, len(data) if dlc is None else dlc) + data.ljust(8, b"\0")


def le(v, n):
    return int(v & ((1 << (8 * n)) - 1)).to_bytes(n, "little")


# ---- CiA 301 services ------------------------------------------------------
def nmt(cmd, node=0, **kw):
    return rec(0x000, bytes([cmd, node]), **kw)


def sync(counter=None, **kw):
    return rec(0x080, b"" if counter is None else bytes([counter]), **kw)


def heartbeat(node, state, **kw):
    return rec(0x700 + node, bytes([state]), **kw)


def emcy(node, code, register, manufacturer=b"\0" * 5, **kw):
    return rec(0x080 + node, le(code, 2) + bytes([register]) + manufacturer, **kw)


def sdo_upload_request(node, index, sub, **kw):
    return rec(0x600 + node, bytes([0x40]) + le(index, 2) + bytes([sub]) + b"\0" * 4, **kw)


def sdo_download_request(node, index, sub, value, size, **kw):
    cmd = 0x22 if size == 0 else 0x23 | ((4 - size) << 2)
    return rec(0x600 + node, bytes([cmd]) + le(index, 2) + bytes([sub]) + le(value, 4), **kw)


def sdo_upload_response(node, index, sub, value, size, **kw):
    cmd = 0x42 if size == 0 else 0x43 | ((4 - size) << 2)
    return rec(0x580 + node, bytes([cmd]) + le(index, 2) + bytes([sub]) + le(value, 4), **kw)


def sdo_download_response(node, index, sub, **kw):
    return rec(0x580 + node, bytes([0x60]) + le(index, 2) + bytes([sub]) + b"\0" * 4, **kw)


def sdo_abort(cob, index, sub, code, **kw):
    return rec(cob, bytes([0x80]) + le(index, 2) + bytes([sub]) + le(code, 4), **kw)


# Segmented transfers (CiA 301 7.2.4.3.5-.9): initiate with e = 0, s = 1 and the size; segments
# with the toggle bit t (bit 4), n = bytes without data (bits 3..1), c = last (bit 0).
def sdo_upload_initiate_segmented(node, index, sub, size, **kw):
    return rec(0x580 + node, bytes([0x41]) + le(index, 2) + bytes([sub]) + le(size, 4), **kw)


def sdo_download_initiate_segmented(node, index, sub, size, **kw):
    return rec(0x600 + node, bytes([0x21]) + le(index, 2) + bytes([sub]) + le(size, 4), **kw)


def sdo_segment(cob, toggle, chunk, last, cs=0, **kw):
    """A segment with data: cs 0 (download segment on 0x600 + node, upload segment on 0x580 + node)."""
    chunk = bytes(chunk)
    cmd = cs << 5 | (0x10 if toggle else 0) | (7 - len(chunk)) << 1 | (1 if last else 0)
    return rec(cob, bytes([cmd]) + chunk.ljust(7, b"\0"), **kw)


def sdo_upload_segment_request(node, toggle, **kw):
    return rec(0x600 + node, bytes([0x60 | (0x10 if toggle else 0)]) + b"\0" * 7, **kw)


def sdo_download_segment_response(node, toggle, **kw):
    return rec(0x580 + node, bytes([0x20 | (0x10 if toggle else 0)]) + b"\0" * 7, **kw)


def chunks(text):
    return [text[i:i + 7] for i in range(0, len(text), 7)] or [b""]


DEVICE_NAME = b"OSFTDE drive"  # the emulated drive's 0x1008 (sim/emulated_drive.hpp): 12 bytes, 2 segments


# ---- CiA 402 words and the firmware's PDOs --------------------------------
SW = {  # statuswords as the emulated drive reports them (voltage enabled, remote, ...)
    "not_ready": 0x0200, "switch_on_disabled": 0x0240, "ready": 0x0231, "switched_on": 0x0233,
    "enabled": 0x1237, "quick_stop": 0x0217, "fault_reaction": 0x021F, "fault": 0x0208,
}
CW = {"disable_voltage": 0x0000, "quick_stop": 0x0002, "shutdown": 0x0006, "switch_on": 0x0007,
      "enable_operation": 0x000F, "fault_reset": 0x0080}


def rpdo1(node, controlword, per_mille, **kw):
    return rec(0x200 + node, le(controlword, 2) + le(per_mille, 2), **kw)


def tpdo1(node, statusword, position, torque=None, **kw):
    data = le(statusword, 2) + le(position, 4) + (b"" if torque is None else le(torque, 2))
    return rec(0x180 + node, data, **kw)


def tpdo2(node, velocity, **kw):
    return rec(0x280 + node, le(velocity, 4), **kw)


def entry(index, sub, bits):
    return index << 16 | sub << 8 | bits


RPDO1 = [entry(0x6040, 0, 16), entry(0x6071, 0, 16)]
TPDO1_FULL = [entry(0x6041, 0, 16), entry(0x6064, 0, 32), entry(0x6077, 0, 16)]
TPDO1_LEAN = TPDO1_FULL[:2]
TPDO2 = [entry(0x606C, 0, 32)]


def bring_up_steps(lean, rated_mNm, node=1, counts=1 << 17, max_torque=3000, master_node=0x7F, period_ms=1):
    """The master's SDO steps (hal/src/canopen/master.cpp build_steps) for drive `node`, as
    (write, index, sub, size, value); for a read, value is what a good drive returns (bytes: a
    string, uploaded in segments)."""
    steps = [
        (False, 0x1000, 0, 4, 0x00020192), (False, 0x1008, 0, len(DEVICE_NAME), DEVICE_NAME),
        (False, 0x6502, 0, 4, 1 << 9), (False, 0x6076, 0, 4, rated_mNm),
        (False, 0x608F, 1, 4, counts), (True, 0x6072, 0, 2, max_torque), (True, 0x6060, 0, 1, 10),
        (True, 0x60C2, 1, 1, period_ms), (True, 0x60C2, 2, 1, 0xFD), (True, 0x6007, 0, 2, 3),
        (True, 0x605A, 0, 2, 2), (True, 0x1017, 0, 2, 50), (True, 0x1016, 1, 4, master_node << 16 | 250),
    ]

    def pdo(comm, mapping, base, entries, rpdo):
        out = [(True, comm, 1, 4, 0x80000000 | (base + node)), (True, comm, 2, 1, 1), (True, mapping, 0, 1, 0)]
        out += [(True, mapping, i + 1, 4, e) for i, e in enumerate(entries)]
        out += [(True, mapping, 0, 1, len(entries))]
        if rpdo:
            out += [(True, comm, 5, 2, 100)]
        out += [(True, comm, 1, 4, base + node)]
        return out

    steps += pdo(0x1400, 0x1600, 0x200, RPDO1, True)
    steps += pdo(0x1800, 0x1A00, 0x180, TPDO1_LEAN if lean else TPDO1_FULL, False)
    steps += pdo(0x1801, 0x1A01, 0x280, TPDO2, False)
    return steps


# ---- canopen_master: what the drives answer the master ---------------------
# ctl of a receive record: bits 0-1 result (0 ok, 1 timeout, 2 bus_off, 3 error),
# bits 2-3 time advanced before it (0, 100 us, 1 ms, 100 ms).
TIMEOUT = 1


def end_of_batch():
    return rec(0x000, dlc=0, ctl=TIMEOUT)


def master_config(lean=True, two_buses=False, panda=False, period_2ms=False, quick_stop_at=0, disable_after=0,
                  torque=1.5, poll=9):
    t = le(int(round(torque * 256)), 2)
    flags = (0 if lean else 1) | (2 if two_buses else 0) | (4 if panda else 0) | (8 if period_2ms else 0)
    return rec(0x000, bytes([flags, quick_stop_at, disable_after]) + t + bytes([0, poll, 0]), dlc=8)


def master_session(lean=True, two_buses=False, cycles=12, quick_stop_at=0, disable_after=0):
    rated = [100, 50, 20]  # paper arm: 0.1, 0.05, 0.02 N m
    max_torque = [3000, 2500, 2000]
    nodes = [1, 2, 3]
    buses = [[1], [2, 3]] if two_buses else [[1, 2, 3]]
    out = [master_config(lean, two_buses, quick_stop_at=quick_stop_at, disable_after=disable_after)]
    # Boot: NMT reset communication went out; every drive's boot-up heartbeat.
    for group in buses:
        out += [heartbeat(n, 0x00) for n in group] + [end_of_batch()]
    steps = [bring_up_steps(lean, rated[i], node=i + 1, max_torque=max_torque[i]) for i in range(3)]
    for k in range(len(steps[0])):
        w, index, sub, size, value = steps[0][k]
        if isinstance(value, bytes):  # a string: the segmented answer, then each segment, a batch each
            parts = chunks(value)
            batches = [[sdo_upload_initiate_segmented(n, index, sub, size) for n in range(1, 4)]]
            batches += [[sdo_segment(0x580 + n, i % 2, c, i == len(parts) - 1) for n in range(1, 4)]
                        for i, c in enumerate(parts)]
            for b in batches:
                for group in buses:
                    out += [b[n - 1] for n in group] + [end_of_batch()]
            continue
        for group in buses:
            for n in group:
                w, index, sub, size, value = steps[n - 1][k]
                out.append(sdo_download_response(n, index, sub) if w else sdo_upload_response(n, index, sub, value, size))
            out.append(end_of_batch())
    # NMT start went out; the next tick's sync() sends one SYNC (no drain) and the bring-up's drain
    # has each drive's TPDOs of it, after which the master reads 0x6061 back. The tick after: no
    # SYNC (every drive has answered), the bring-up's drain has the answers (10, cyclic synchronous
    # torque): done; that tick's collect has no SYNC to wait for.
    for group in buses:
        for n in group:
            out += [tpdo1(n, SW["switch_on_disabled"], 1000 * n, None if lean else 50, ctl=0), tpdo2(n, -300)]
        out.append(end_of_batch())
    for group in buses:
        out += [sdo_upload_response(n, 0x6061, 0, 10, 1) for n in group] + [end_of_batch()]
    # The cyclic exchange: per cycle, the SYNC drain finds nothing, then each drive's TPDOs.
    states = ["switch_on_disabled", "ready", "switched_on"] + ["enabled"] * (cycles - 3)
    if quick_stop_at:
        states = states[:quick_stop_at] + ["quick_stop"] * 3 + ["switch_on_disabled"] * cycles
        states = states[:cycles]
    for c, s in enumerate(states):
        for group in buses:
            out.append(end_of_batch())
        for group in buses:
            for n in group:
                out.append(tpdo1(n, SW[s], 1000 * n + 17 * c, None if lean else 50 - c, ctl=0))
                out.append(tpdo2(n, -300 + 25 * c))
        if c == 5:  # a heartbeat and an EMCY in between, as the drives send them
            out.insert(len(out) - 1, heartbeat(nodes[0], 0x05))
            out.insert(len(out) - 1, emcy(nodes[1], 0x8611, 0x01))
    return b"".join(out)


def master_seeds():
    return {
        "bring_up_and_enable": master_session(),
        "two_buses_full_tpdo1": master_session(lean=False, two_buses=True),
        "two_buses": master_session(two_buses=True),
        "quick_stop_then_disable": master_session(cycles=16, quick_stop_at=6, disable_after=4),
        "no_boot_up": master_config() + b"".join(rec(0, dlc=0, ctl=TIMEOUT | (3 << 2)) for _ in range(40)),
        "sdo_abort_on_device_type": master_config() + heartbeat(1, 0) + heartbeat(2, 0) + heartbeat(3, 0)
        + end_of_batch() + sdo_abort(0x581, 0x1000, 0, 0x06020000) + end_of_batch(),
        "wrong_device_type": master_config() + heartbeat(1, 0) + heartbeat(2, 0) + heartbeat(3, 0) + end_of_batch()
        + sdo_upload_response(1, 0x1000, 0, 0x00010191, 4) + end_of_batch(),
        "bus_off": master_config() + rec(0, dlc=0, ctl=2) + heartbeat(1, 0) + rec(0, dlc=0, ctl=3) + end_of_batch(),
        # 0x1008: drive 2 has none (abort 0x06020000: taken), drives 1 and 3 start the upload and fall
        # silent (the master's timeout: abort 0x05040000).
        "device_name_missing_then_stalled": master_config() + heartbeat(1, 0) + heartbeat(2, 0) + heartbeat(3, 0)
        + end_of_batch() + b"".join(sdo_upload_response(n, 0x1000, 0, 0x00020192, 4) for n in (1, 2, 3))
        + end_of_batch() + sdo_upload_initiate_segmented(1, 0x1008, 0, 12)
        + sdo_abort(0x582, 0x1008, 0, 0x06020000) + sdo_upload_initiate_segmented(3, 0x1008, 0, 12) + end_of_batch()
        + sdo_upload_response(2, 0x6502, 0, 1 << 9, 4) + end_of_batch()
        + b"".join(rec(0, dlc=0, ctl=TIMEOUT | (3 << 2)) for _ in range(5)),
        # 0x1008 of drive 1 with the toggle bit set in its first segment: aborted 0x05030000.
        "device_name_toggle_error": master_config() + heartbeat(1, 0) + heartbeat(2, 0) + heartbeat(3, 0)
        + end_of_batch() + b"".join(sdo_upload_response(n, 0x1000, 0, 0x00020192, 4) for n in (1, 2, 3))
        + end_of_batch() + b"".join(sdo_upload_initiate_segmented(n, 0x1008, 0, 12) for n in (1, 2, 3))
        + end_of_batch() + sdo_segment(0x581, 1, DEVICE_NAME[:7], False) + end_of_batch(),
    }


# ---- emulated_drive: what the master (and others) send to drive node 1 -----
# ctl bits 0-2: time advanced first (0, 10 us, 100 us, 1 ms, 10 ms, 100 ms, 1 s, 10 s); bit 3 at a SYNC: brake slipped.
MS = 3


def drive_session(lean=False, cycles=12, torque=200):
    out = [nmt(0x82, 0)]  # reset communication: boot-up
    for w, index, sub, size, value in bring_up_steps(lean, 100):
        out.append(sdo_download_request(1, index, sub, value, size) if w else sdo_upload_request(1, index, sub))
        if isinstance(value, bytes):
            out += [sdo_upload_segment_request(1, i % 2) for i in range(len(chunks(value)))]
    out.append(nmt(0x01, 1))  # start
    words = [CW["shutdown"], CW["switch_on"]] + [CW["enable_operation"]] * (cycles - 2)
    for c, cw in enumerate(words):
        out.append(rpdo1(1, cw, torque if cw == CW["enable_operation"] else 0))
        out.append(sync(ctl=MS))
        out.append(heartbeat(0x7F, 0x05))
    return b"".join(out)


def drive_seeds():
    seeds = {
        "bring_up_and_enable": drive_session(),
        "bring_up_lean_tpdo1": drive_session(lean=True),
    }
    base = drive_session(cycles=6)
    seeds["quick_stop_and_recover"] = base + b"".join(
        [rpdo1(1, CW["quick_stop"], 0), rec(0x080, bytes([0, 0, 0xE8, 0x03]), dlc=0, ctl=MS)]
        + [sync(ctl=MS) for _ in range(5)]
        + [rpdo1(1, CW["shutdown"], 0), sync(ctl=MS), rpdo1(1, CW["enable_operation"], 0), sync(ctl=MS)])
    seeds["fault_and_reset"] = base + b"".join(
        [sdo_download_request(1, 0x2000, 0, 0x2310, 2), sync(ctl=MS), rpdo1(1, CW["fault_reset"], 0), sync(ctl=MS),
         rpdo1(1, 0, 0), sync(ctl=MS), rpdo1(1, CW["fault_reset"], 0), sync(ctl=MS)])
    seeds["heartbeat_and_rpdo_timeouts"] = base + b"".join([rec(0x7FF, dlc=0, ctl=6), rec(0x7FF, dlc=0, ctl=6)])
    seeds["sdo_aborts"] = b"".join([
        sdo_download_request(1, 0x6041, 0, 0x1234, 2),   # read only
        sdo_upload_request(1, 0x2000, 0),                # write only
        sdo_upload_request(1, 0x3000, 0),                # no object
        sdo_upload_request(1, 0x1018, 7),                # no sub-index
        sdo_download_request(1, 0x6060, 0, 10, 2),       # length mismatch
        sdo_download_request(1, 0x6060, 0, 3, 1),        # value range
        sdo_download_request(1, 0x6072, 0, 40000, 2),    # above the drive's limit
        rec(0x601, bytes([0x21, 0x00, 0x10, 0x00, 8, 0, 0, 0])),  # segmented download: command invalid
        rec(0x601, bytes([0xC0, 0x00, 0x10, 0x00, 0, 0, 0, 0])),  # block upload: command invalid
        rec(0x601, bytes([0x40, 0x00, 0x10]), dlc=3),    # short: command invalid
        sdo_abort(0x601, 0x1000, 0, 0x08000000),         # the client aborts: no answer
        sdo_download_request(1, 0x1600, 1, entry(0x6040, 0, 16), 4),  # mapping while enabled: device state
    ])
    label = b"shoulder1"  # 9 bytes into 0x2001: two segments, the last with n = 5
    seeds["segmented_transfers"] = b"".join([
        sdo_upload_request(1, 0x1008, 0), sdo_upload_segment_request(1, 0), sdo_upload_segment_request(1, 1),
        sdo_upload_request(1, 0x1009, 0), sdo_upload_segment_request(1, 0), sdo_upload_segment_request(1, 0),  # toggle
        sdo_download_initiate_segmented(1, 0x2001, 0, len(label)),
        sdo_segment(0x601, 0, label[:7], False), sdo_segment(0x601, 1, label[7:], True),
        sdo_upload_request(1, 0x2001, 0), sdo_upload_segment_request(1, 0), sdo_upload_segment_request(1, 1),
        sdo_download_request(1, 0x2001, 0, 0x636261, 3), sdo_upload_request(1, 0x2001, 0),  # 3 bytes: expedited
        sdo_download_initiate_segmented(1, 0x2001, 0, 40),  # too long
        sdo_download_initiate_segmented(1, 0x6072, 0, 2), sdo_segment(0x601, 0, le(1500, 2), True),
        sdo_download_initiate_segmented(1, 0x2001, 0, 9), sdo_segment(0x601, 0, label[:7], False),
        sdo_abort(0x601, 0x2001, 0, 0x05040000), sdo_segment(0x601, 1, label[7:], True),  # after the client's abort
        sdo_upload_segment_request(1, 0),  # no transfer open
    ])
    seeds["remap_rpdo_and_tpdo"] = b"".join([
        sdo_download_request(1, 0x1400, 1, 0x80000201, 4), sdo_download_request(1, 0x1600, 0, 0, 1),
        sdo_download_request(1, 0x1600, 1, entry(0x6040, 0, 16), 4),
        sdo_download_request(1, 0x1600, 2, entry(0x6060, 0, 8), 4),
        sdo_download_request(1, 0x1600, 3, entry(0x6071, 0, 16), 4),
        sdo_download_request(1, 0x1600, 0, 3, 1), sdo_download_request(1, 0x1400, 1, 0x00000301, 4),
        sdo_download_request(1, 0x1800, 1, 0x80000181, 4), sdo_download_request(1, 0x1A00, 0, 0, 1),
        sdo_download_request(1, 0x1A00, 1, entry(0x6041, 0, 16), 4),
        sdo_download_request(1, 0x1A00, 2, entry(0x1001, 0, 8), 4),
        sdo_download_request(1, 0x1A00, 0, 2, 1), sdo_download_request(1, 0x1800, 2, 3, 1),
        sdo_download_request(1, 0x1800, 1, 0x00000181, 4), nmt(0x01, 0),
        rec(0x301, le(0x0006, 2) + bytes([10]) + le(100, 2)), sync(ctl=MS),
        rec(0x301, le(0x000F, 2) + bytes([10]) + le(100, 2)), sync(ctl=MS), sync(ctl=MS), sync(ctl=MS),
        rec(0x301, b"\x0f\x00", dlc=2), sync(ctl=MS),  # wrong length: EMCY 0x8210
    ])
    seeds["nmt_states"] = b"".join([
        nmt(0x01, 1), nmt(0x02, 1), sdo_upload_request(1, 0x1000, 0), nmt(0x80, 0), sdo_upload_request(1, 0x1000, 0),
        nmt(0x01, 0), rpdo1(1, CW["shutdown"], 0), sync(ctl=MS), nmt(0x81, 1), nmt(0x01, 2), nmt(0x82, 1),
        rec(0x000, b"\x01\x01", rtr=True), rec(0x000, b"\x05\x01"),
    ])
    return seeds


# ---- the pure decoders -----------------------------------------------------
def protocol_seeds():
    return {
        "nmt": nmt(0x01, 0) + nmt(0x02, 5) + nmt(0x80, 0) + nmt(0x81, 127) + nmt(0x82, 0),
        "sync": sync() + sync(1) + sync(240),
        "heartbeat": heartbeat(1, 0x00) + heartbeat(5, 0x05) + heartbeat(127, 0x7F) + heartbeat(2, 0x84)
        + heartbeat(3, 0x04),
        "emcy": emcy(1, 0x2310, 0x03) + emcy(2, 0x0000, 0x00) + emcy(127, 0x8130, 0x11, b"\x01\x02\x03\x04\x05"),
        # CiA 301 7.2.4.3: read 0x1000 of node 5 and its answer (device type 0x00020192).
        "sdo_upload_device_type": sdo_upload_request(5, 0x1000, 0) + sdo_upload_response(5, 0x1000, 0, 0x00020192, 4),
        "sdo_download_sizes": sdo_download_request(1, 0x6060, 0, 10, 1) + sdo_download_response(1, 0x6060, 0)
        + sdo_download_request(1, 0x1017, 0, 50, 2) + sdo_download_request(1, 0x1016, 1, 0x007F00FA, 4)
        + sdo_download_request(1, 0x1006, 0, 1000, 0) + sdo_upload_response(1, 0x6071, 0, 0xFF38, 2)
        + sdo_upload_response(1, 0x60C2, 2, 0xFD, 1) + sdo_upload_response(1, 0x1018, 1, 0x4F534654, 0),
        "sdo_abort": sdo_abort(0x581, 0x2000, 0, 0x06020000) + sdo_abort(0x601, 0x6040, 0, 0x05040000),
        "sdo_not_expedited": rec(0x601, bytes([0x21, 0x00, 0x10, 0x00, 8, 0, 0, 0]))
        + rec(0x581, bytes([0x41, 0x08, 0x10, 0x00, 20, 0, 0, 0])) + rec(0x601, bytes([0xC6, 0, 0x10, 0, 0, 0, 0, 0])),
        # CiA 301 segmented upload of 0x1008 ("OSFTDE drive") and download of 9 bytes to 0x2001 of node 5.
        "sdo_segmented": sdo_upload_request(5, 0x1008, 0) + sdo_upload_initiate_segmented(5, 0x1008, 0, 12)
        + sdo_upload_segment_request(5, 0) + sdo_segment(0x585, 0, DEVICE_NAME[:7], False)
        + sdo_upload_segment_request(5, 1) + sdo_segment(0x585, 1, DEVICE_NAME[7:], True)
        + sdo_download_initiate_segmented(5, 0x2001, 0, 9) + sdo_download_response(5, 0x2001, 0)
        + sdo_segment(0x605, 0, b"shoulde", False) + sdo_download_segment_response(5, 0)
        + sdo_segment(0x605, 1, b"r1", True) + sdo_download_segment_response(5, 1)
        + rec(0x581, bytes([0x41, 0x08, 0x10, 0x00, 0, 0, 0, 0])) + rec(0x581, bytes([0x0F]) + bytes(7))
        + rec(0x581, bytes([0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0])) + rec(0x605, bytes([0x6F]) + bytes(7)),
        "short_long_rtr": rec(0x605, bytes([0x40, 0x00, 0x10]), dlc=3) + rec(0x081, bytes(8), dlc=12)
        + rec(0x701, b"\x05", rtr=True) + rec(0x000, b"\x01\x00", dlc=255),
    }


def pdo_seeds():
    mapping3 = rec(0x041, bytes([16, 32, 8]), dlc=3, ctl=15)  # count 3: 16 + 32 + 8 bits
    return {
        "rpdo1": rpdo1(1, CW["enable_operation"], 1000) + rpdo1(2, CW["shutdown"], -250) + rpdo1(3, 0, 0),
        "tpdo1_full": tpdo1(1, SW["enabled"], 123456, 500) + tpdo1(2, SW["fault"], -2, -32768),
        "tpdo1_lean": tpdo1(1, SW["switch_on_disabled"], -123456) + tpdo1(3, SW["quick_stop"], 0x7FFFFFFF),
        "tpdo2": tpdo2(1, -40000) + tpdo2(7, 0x12345678),
        "arbitrary_mapping": mapping3 + rec(0x1A1, bytes([1, 2, 3, 4, 5, 6, 7])) + rec(0x1A1, bytes(8))
        + rec(0x000, bytes([8, 8, 8, 8, 8, 8, 8, 8]), dlc=8, ctl=15) + rec(0x1A1, bytes(range(8)))
        + rec(0x000, bytes([32, 32, 8]), dlc=9, ctl=15) + rec(0x1A1, bytes(8), dlc=9)
        + rec(0x000, bytes([24]), dlc=1, ctl=15) + rec(0x1A1, bytes(3)),
        "wrong_lengths": rec(0x181, bytes(8), dlc=7) + rec(0x201, bytes(4), dlc=5) + rec(0x281, bytes(4), rtr=True)
        + rec(0x181, bytes(8), dlc=200),
    }


def cia402_seeds():
    def words(*ws):
        return b"".join(le(w, 2) for w in ws)
    return {
        "states": b"".join(rec(0x181, words(SW[a], CW["shutdown"], SW[b], CW["switch_on"]), ctl=c)
                           for c, (a, b) in enumerate([("not_ready", "switch_on_disabled"), ("ready", "switched_on"),
                                                        ("enabled", "quick_stop"), ("fault_reaction", "fault")])),
        "enable_sequence": rec(0x201, words(SW["switch_on_disabled"], CW["shutdown"], SW["ready"], CW["switch_on"]))
        + rec(0x201, words(SW["switched_on"], CW["enable_operation"], SW["enabled"], CW["quick_stop"]))
        + rec(0x201, words(SW["quick_stop"], CW["enable_operation"], SW["enabled"], CW["disable_voltage"]))
        + rec(0x201, words(0xFFFF, 0x008F, 0x0000, CW["fault_reset"]), ctl=7),
    }


def socketcan_seeds():
    # ctl bit 3 set: a data frame (no CAN_ERR_FLAG); the identifier bits are the error classes.
    CRTL, PROT, TRX, ACK, BUSOFF, BUSERROR, RESTARTED, CNT = 0x4, 0x8, 0x10, 0x20, 0x40, 0x80, 0x100, 0x200
    def err(classes, data=b"", dlc=8, ctl=0):
        word = classes & 0xFFF
        return struct.pack("<HB", word | (ctl << 12), dlc) + bytes(data).ljust(8, b"\0")
    return {
        "state_ladder": err(CRTL | CNT, [0, 0x08, 0, 0, 0, 0, 100, 0]) + err(CRTL | CNT, [0, 0x20, 0, 0, 0, 0, 130, 5])
        + err(BUSOFF | CNT, [0, 0, 0, 0, 0, 0, 255, 0]) + err(RESTARTED) + err(CRTL, [0, 0x40]),
        "protocol_and_ack": err(PROT | BUSERROR, [0, 0, 0x04, 0x0A]) + err(ACK | BUSERROR) + err(BUSERROR)
        + err(TRX, [0, 0, 0, 0, 0x07]) + err(CRTL, [0, 0x01]) + err(CRTL, [0, 0x02]) + err(CRTL, [0, 0x00]),
        "short_and_odd": err(CRTL | PROT | CNT, [0, 0x10, 0x01], dlc=3) + err(0x3FF, bytes(range(8)), dlc=15)
        + err(0x001) + err(0x002, dlc=0, ctl=4) + err(0x123, b"\x01\x02", dlc=2, ctl=8) + err(0x040, dlc=8, ctl=3),
        "recover_by_report": err(BUSOFF) + err(CRTL, [0, 0x04]) + err(CRTL, [0, 0x40]) + err(BUSOFF | RESTARTED),
    }


TARGETS = {
    "canopen_protocol": protocol_seeds,
    "canopen_pdo": pdo_seeds,
    "cia402": cia402_seeds,
    "socketcan_error_frame": socketcan_seeds,
    "canopen_master": master_seeds,
    "emulated_drive": drive_seeds,
}


def main():
    for target, make in TARGETS.items():
        folder = os.path.join(CORPUS, target)
        # Keep reproducers (crash-*, timeout-*, ...) that were added by hand.
        keep = {f for f in os.listdir(folder) if not f.startswith("seed-")} if os.path.isdir(folder) else set()
        if os.path.isdir(folder):
            for f in os.listdir(folder):
                if f not in keep:
                    os.remove(os.path.join(folder, f))
        os.makedirs(folder, exist_ok=True)
        for name, blob in make().items():
            assert len(blob) % 11 == 0, (target, name)
            with open(os.path.join(folder, "seed-" + name), "wb") as f:
                f.write(blob)
        print("%-22s %d seeds, %s" % (target, len(os.listdir(folder)), folder))


if __name__ == "__main__":
    main()
