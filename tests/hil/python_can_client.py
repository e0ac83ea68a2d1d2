#!/usr/bin/python3
"""An independent CANopen client against the drive emulator: Debian's
python3-can (4.1) and nothing of this project (no firmware code, no shared
helper), speaking CiA 301/402 from the specifications' frame layouts.

    python_can_client.py [--channel vcan0] [--node 1]

Steps (each printed; the first mismatch exits 1):
  NMT reset communication -> boot-up message 0x700+node
  SDO upload 0x1000 device type = 0x00020192 (CiA 402 servo drive)
  SDO download / upload 0x1017 producer heartbeat 100 ms; heartbeats measured
  SDO download / upload 0x6072 max torque (half its value, then restored)
  SDO aborts: upload 0x1234 (0x06020000), upload 0x1000:05 (0x06090011),
    download 0x1000 (0x06010002)
  NMT start -> heartbeat state operational (0x05)
  SDO download 0x6060 = 10 (cyclic synchronous torque)
  CiA 402 enable by SDO writes of the controlword 0x6040 (the emulator acts
    on an SDO write at once): shutdown 0x06, switch on 0x07, enable
    operation 0x0F, reading 0x6041 after each until the state is reached
  SYNC -> TPDO1 (0x180+node) carries the statusword: operation enabled
  quick stop 0x02 -> quick stop active; SYNCs until the ramp ends: switch on
    disabled (0x605A = 2)
  NMT enter pre-operational -> heartbeat state 0x7F
"""
import argparse
import struct
import sys
import time

import can

ABORTS = {0x06020000: "object does not exist in the object dictionary",
          0x06090011: "sub-index does not exist", 0x06010002: "attempt to write a read only object",
          0x06090030: "value range of parameter exceeded", 0x05040001: "client/server command specifier not valid"}


class Mismatch(Exception):
    pass


def state_name(sw):
    for mask, value, name in ((0x4F, 0x00, "not ready to switch on"), (0x4F, 0x40, "switch on disabled"),
                              (0x6F, 0x21, "ready to switch on"), (0x6F, 0x23, "switched on"),
                              (0x6F, 0x27, "operation enabled"), (0x6F, 0x07, "quick stop active"),
                              (0x4F, 0x0F, "fault reaction active"), (0x4F, 0x08, "fault")):
        if sw & mask == value:
            return name
    return "unknown"


class Client:
    def __init__(self, channel, node):
        self.bus = can.interface.Bus(channel=channel, interface="socketcan")
        self.node = node
        self.steps = 0

    def step(self, text):
        self.steps += 1
        print("step %2d: %s" % (self.steps, text), flush=True)

    def ok(self, text):
        print("         ok: %s" % text, flush=True)

    def fail(self, text):
        raise Mismatch(text)

    def send(self, can_id, data):
        self.bus.send(can.Message(arbitration_id=can_id, data=bytes(data), is_extended_id=False))

    def wait_for(self, pred, timeout):
        end = time.time() + timeout
        while True:
            left = end - time.time()
            if left <= 0:
                return None
            m = self.bus.recv(left)
            if m is not None and not m.is_extended_id and not m.is_error_frame and pred(m):
                return m

    def drain(self):
        while self.bus.recv(0) is not None:
            pass

    # -- SDO (CiA 301 7.2.4.3.3/4, expedited) --
    def _sdo(self, request, index, sub):
        self.drain()
        self.send(0x600 + self.node, request)
        m = self.wait_for(lambda m: m.arbitration_id == 0x580 + self.node and len(m.data) == 8 and
                          m.data[1] | m.data[2] << 8 == index and m.data[3] == sub, 1.0)
        if m is None:
            self.fail("no SDO answer for 0x%04X:%02X" % (index, sub))
        return bytes(m.data)

    def upload(self, index, sub=0):
        """(value, size) or raises Mismatch; ("abort", code) returned as (None, code)."""
        d = self._sdo([0x40, index & 0xFF, index >> 8, sub, 0, 0, 0, 0], index, sub)
        if d[0] == 0x80:
            return None, struct.unpack_from("<I", d, 4)[0]
        if d[0] & 0xE0 != 0x40 or not d[0] & 0x02:
            self.fail("upload 0x%04X:%02X: not an expedited upload response (0x%02X)" % (index, sub, d[0]))
        size = 4 - ((d[0] >> 2) & 3) if d[0] & 0x01 else 4
        return int.from_bytes(d[4:4 + size], "little"), size

    def download(self, index, sub, value, size):
        cmd = 0x23 | (4 - size) << 2  # expedited, size indicated
        d = self._sdo([cmd, index & 0xFF, index >> 8, sub] + list(value.to_bytes(size, "little", signed=value < 0))
                      + [0] * (4 - size), index, sub)
        if d[0] == 0x80:
            return struct.unpack_from("<I", d, 4)[0]
        if d[0] != 0x60:
            self.fail("download 0x%04X:%02X: answer 0x%02X is not a download response" % (index, sub, d[0]))
        return 0

    def expect_upload(self, index, sub, expected, what):
        v, size = self.upload(index, sub)
        if v is None:
            self.fail("%s: abort 0x%08X %s" % (what, size, ABORTS.get(size, "")))
        if expected is not None and v != expected:
            self.fail("%s: 0x%X, expected 0x%X" % (what, v, expected))
        self.ok("%s = 0x%0*X (%d bytes)" % (what, 2 * size, v, size))
        return v

    def expect_download(self, index, sub, value, size, what):
        code = self.download(index, sub, value, size)
        if code:
            self.fail("%s: abort 0x%08X %s" % (what, code, ABORTS.get(code, "")))
        self.ok("%s: written 0x%X" % (what, value & ((1 << 8 * size) - 1)))

    def expect_abort(self, code_expected, what, upload=True, index=0, sub=0, value=0, size=4):
        if upload:
            v, code = self.upload(index, sub)
            if v is not None:
                self.fail("%s: read 0x%X, expected abort 0x%08X" % (what, v, code_expected))
        else:
            code = self.download(index, sub, value, size)
        if code != code_expected:
            self.fail("%s: abort 0x%08X, expected 0x%08X" % (what, code, code_expected))
        self.ok("%s: abort 0x%08X (%s)" % (what, code, ABORTS.get(code, "?")))

    # -- NMT / heartbeat --
    def nmt(self, command, node):
        self.send(0x000, [command, node])

    def heartbeat(self, timeout):
        m = self.wait_for(lambda m: m.arbitration_id == 0x700 + self.node and len(m.data) == 1, timeout)
        return None if m is None else (m.timestamp, m.data[0])

    # -- CiA 402 --
    def statusword(self):
        v, size = self.upload(0x6041, 0)
        if v is None:
            self.fail("0x6041: abort 0x%08X" % size)
        return v

    def command(self, cw, name, want, timeout=1.0):
        self.expect_download(0x6040, 0, cw, 2, "controlword 0x6040 %s 0x%04X" % (name, cw))
        end = time.time() + timeout
        reads = 0
        while True:
            sw = self.statusword()
            reads += 1
            if state_name(sw) == want:
                self.ok("statusword 0x6041 = 0x%04X: %s (%d read%s)" % (sw, want, reads, "s" if reads > 1 else ""))
                return sw
            if time.time() > end:
                self.fail("statusword 0x%04X (%s), expected %s" % (sw, state_name(sw), want))
            time.sleep(0.01)


def run(c):
    n = c.node
    c.step("NMT reset communication node %d -> boot-up message 0x%03X" % (n, 0x700 + n))
    c.drain()
    c.nmt(0x82, n)
    hb = c.heartbeat(2.0)
    if hb is None or hb[1] != 0x00:
        c.fail("no boot-up message (got %r)" % (hb,))
    c.ok("boot-up 0x%03X#00" % (0x700 + n))

    c.step("SDO upload 0x1000:00 device type")
    c.expect_upload(0x1000, 0, 0x00020192, "device type 0x1000 (CiA 402, servo drive)")
    c.expect_upload(0x1018, 1, None, "vendor ID 0x1018:01")

    c.step("SDO download 0x1017 producer heartbeat time = 100 ms, read back, heartbeats timed")
    c.expect_upload(0x1017, 0, 0, "0x1017 after reset communication")
    c.expect_download(0x1017, 0, 100, 2, "0x1017")
    c.expect_upload(0x1017, 0, 100, "0x1017 read back")
    stamps = []
    while len(stamps) < 4:
        hb = c.heartbeat(1.0)
        if hb is None:
            c.fail("no heartbeat within 1 s after 0x1017 = 100")
        if hb[1] != 0x7F:
            c.fail("heartbeat state 0x%02X, expected 0x7F (pre-operational)" % hb[1])
        stamps.append(hb[0])
    periods = [(b - a) * 1e3 for a, b in zip(stamps, stamps[1:])]
    if not all(60 <= p <= 250 for p in periods):
        c.fail("heartbeat periods %s ms, expected about 100" % ["%.1f" % p for p in periods])
    c.ok("heartbeats pre-operational (0x7F) every %s ms" % "/".join("%.1f" % p for p in periods))

    c.step("SDO download 0x6072 max torque, read back, restore")
    orig = c.expect_upload(0x6072, 0, None, "max torque 0x6072 (per mille of rated)")
    half = orig // 2
    c.expect_download(0x6072, 0, half, 2, "0x6072")
    c.expect_upload(0x6072, 0, half, "0x6072 read back")
    c.expect_abort(0x06090030, "0x6072 above the drive's limit (%d)" % (orig + 1), upload=False, index=0x6072,
                   value=orig + 1, size=2)
    c.expect_download(0x6072, 0, orig, 2, "0x6072 restored")

    c.step("SDO aborts")
    c.expect_abort(0x06020000, "upload 0x1234:00 (no such object)", index=0x1234)
    c.expect_abort(0x06090011, "upload 0x1000:05 (no such sub-index)", index=0x1000, sub=5)
    c.expect_abort(0x06010002, "download 0x1000:00 (read only)", upload=False, index=0x1000, value=0, size=4)

    c.step("NMT start node %d -> heartbeat operational" % n)
    c.nmt(0x01, n)
    for _ in range(3):
        hb = c.heartbeat(1.0)
        if hb is not None and hb[1] == 0x05:
            break
    else:
        c.fail("no operational heartbeat (last %r)" % (hb,))
    c.ok("heartbeat 0x%03X#05 (operational)" % (0x700 + n))

    c.step("SDO download 0x6060 modes of operation = 10 (cyclic synchronous torque)")
    c.expect_download(0x6060, 0, 10, 1, "0x6060")
    c.expect_upload(0x6060, 0, 10, "0x6060 read back")

    c.step("CiA 402 enable through the controlword 0x6040 by SDO")
    sw = c.statusword()
    if state_name(sw) != "switch on disabled":
        c.fail("statusword 0x%04X (%s) before enabling, expected switch on disabled" % (sw, state_name(sw)))
    c.ok("statusword 0x%04X: switch on disabled" % sw)
    c.command(0x0006, "shutdown", "ready to switch on")
    c.command(0x0007, "switch on", "switched on")
    sw = c.command(0x000F, "enable operation", "operation enabled")
    if not sw & 0x1000:
        c.fail("statusword 0x%04X: bit 12 (drive follows the command value) not set in mode 10" % sw)

    c.step("SYNC -> TPDO1 0x%03X with the statusword" % (0x180 + n))
    c.drain()
    c.send(0x080, [])
    m = c.wait_for(lambda m: m.arbitration_id == 0x180 + n, 1.0)
    if m is None or len(m.data) < 2:
        c.fail("no TPDO1 after SYNC")
    sw = m.data[0] | m.data[1] << 8
    if state_name(sw) != "operation enabled":
        c.fail("TPDO1 statusword 0x%04X (%s)" % (sw, state_name(sw)))
    pos = struct.unpack_from("<i", bytes(m.data), 2)[0] if len(m.data) >= 6 else None
    c.ok("TPDO1 %s: statusword 0x%04X operation enabled, position %s counts" % (bytes(m.data).hex(), sw, pos))

    c.step("quick stop 0x0002 -> quick stop active; SYNCs -> switch on disabled (0x605A = %s)"
           % c.upload(0x605A, 0)[0])
    c.command(0x0002, "quick stop", "quick stop active")
    for k in range(1, 201):
        c.send(0x080, [])
        m = c.wait_for(lambda m: m.arbitration_id == 0x180 + n, 1.0)
        if m is not None and state_name(m.data[0] | m.data[1] << 8) == "switch on disabled":
            c.ok("TPDO1 statusword 0x%04X switch on disabled after %d SYNC%s" % (
                m.data[0] | m.data[1] << 8, k, "s" if k > 1 else ""))
            break
    else:
        c.fail("not switch on disabled after 200 SYNCs")
    sw = c.statusword()
    if state_name(sw) != "switch on disabled":
        c.fail("0x6041 = 0x%04X (%s)" % (sw, state_name(sw)))
    c.ok("0x6041 = 0x%04X switch on disabled" % sw)

    c.step("NMT enter pre-operational -> heartbeat 0x7F")
    c.nmt(0x80, n)
    for _ in range(3):
        hb = c.heartbeat(1.0)
        if hb is not None and hb[1] == 0x7F:
            break
    else:
        c.fail("no pre-operational heartbeat (last %r)" % (hb,))
    c.ok("heartbeat 0x%03X#7F (pre-operational)" % (0x700 + n))


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--channel", default="vcan0")
    p.add_argument("--node", type=int, default=1)
    a = p.parse_args()
    print("python-can %s, socketcan on %s, node %d" % (can.__version__, a.channel, a.node), flush=True)
    c = Client(a.channel, a.node)
    try:
        run(c)
    except Mismatch as e:
        print("MISMATCH at step %d: %s" % (c.steps, e), flush=True)
        return 1
    finally:
        c.bus.shutdown()
    print("python-can client: all %d steps passed" % c.steps, flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
