"""Shared helpers of the Python HIL checks (Debian's /usr/bin/python3, standard
library only): run the drive emulator and the firmware, keep a candump -L
capture, read the capture back as a CANopen timeline, assert and print what
was measured.

The capture goes to /dev/shm while the run lasts (tmpfs in the guest: writing
each frame over 9p slows the bus exchange and candump then loses frames) with
a large receive buffer and drop monitoring (candump -d), and is moved to the
check's results folder at the end (results/<check>/candump-<iface>.log).

Frame numbering: "SYNC k" is the k-th SYNC frame of the capture (1-based);
every other frame belongs to the SYNC before it. The emulator's fault
schedule counts completed SYNC cycles, so a fault "@N" acts first in the
cycle of SYNC N+1.
"""
import json
import os
import re
import shutil
import signal
import socket
import struct
import subprocess
import sys
import tempfile
import time

# ---- CiA 301 / 402 -----------------------------------------------------------

SYNC, EMCY_BASE, TPDO1, TPDO2, RPDO1, SDO_TX, SDO_RX, HEARTBEAT = 0x080, 0x080, 0x180, 0x280, 0x200, 0x580, 0x600, 0x700
MASTER_NODE = 0x7F
SDO_ABORT_TEXT = {0x06020000: "object does not exist", 0x06090011: "sub-index does not exist",
                  0x06010002: "attempt to write a read only object", 0x06090030: "value range exceeded",
                  0x05040001: "command specifier not valid"}


# (mask, value, name), first match wins: CiA 402-2 table 30 (statusword) and table 7 (controlword),
# named as the firmware and the emulator name them.
STATUSWORD_STATES = [(0x4F, 0x00, "not_ready_to_switch_on"), (0x4F, 0x40, "switch_on_disabled"),
                     (0x6F, 0x21, "ready_to_switch_on"), (0x6F, 0x23, "switched_on"),
                     (0x6F, 0x27, "operation_enabled"), (0x6F, 0x07, "quick_stop_active"),
                     (0x4F, 0x0F, "fault_reaction_active"), (0x4F, 0x08, "fault")]
CONTROLWORD_COMMANDS = [(0x80, 0x80, "fault_reset"), (0x02, 0x00, "disable_voltage"), (0x06, 0x02, "quick_stop"),
                        (0x0F, 0x06, "shutdown"), (0x0F, 0x07, "switch_on"), (0x0F, 0x0F, "enable_operation")]


def cia402_state(sw):
    """The state a statusword reports."""
    return next((name for mask, value, name in STATUSWORD_STATES if sw & mask == value), "unknown")


def controlword_name(cw):
    return next((name for mask, value, name in CONTROLWORD_COMMANDS if cw & mask == value), "0x%04X" % cw)


NMT_COMMANDS = {0x01: "start", 0x02: "stop", 0x80: "enter_pre_operational", 0x81: "reset_node", 0x82: "reset_communication"}
NMT_STATES = {0x00: "boot_up", 0x04: "stopped", 0x05: "operational", 0x7F: "pre_operational"}


# ---- Checks --------------------------------------------------------------------

class Check:
    """Collects assertions; each prints one line with what was measured."""

    def __init__(self, name):
        self.name = name
        self.failed = 0
        self.passed = 0

    def expect(self, ok, what, measured=""):
        tag = "ok  " if ok else "FAIL"
        print("%s: %s %s%s" % (self.name, tag, what, (": " + str(measured)) if measured != "" else ""), flush=True)
        if ok:
            self.passed += 1
        else:
            self.failed += 1
        return ok

    def equal(self, what, measured, expected):
        return self.expect(measured == expected, what, "%r (expected %r)" % (measured, expected))

    def within(self, what, measured, low, high, unit=""):
        ok = measured is not None and low <= measured <= high
        shown = "none" if measured is None else (("%d" if isinstance(measured, int) else "%.1f") % measured) + unit
        return self.expect(ok, what, "%s (expected %g..%g%s)" % (shown, low, high, unit))

    def note(self, text):
        print("%s: %s" % (self.name, text), flush=True)

    def finish(self):
        print("%s: %d assertions passed, %d failed" % (self.name, self.passed, self.failed), flush=True)
        return 0 if self.failed == 0 and self.passed > 0 else 1


def results_dir(name):
    """results/<name> under the check's working directory (build/<preset>/tests/hil), emptied."""
    out = os.path.join(os.getcwd(), "results", name)
    shutil.rmtree(out, ignore_errors=True)
    os.makedirs(out)
    return out


def first_iface():
    return os.environ.get("OSFTDE_VCAN", "vcan0").split(",")[0]


def require(tool):
    if shutil.which(tool) is None:
        print("hil: %s not found (apt-get install can-utils)" % tool, file=sys.stderr)
        sys.exit(125)


# ---- Raw CAN socket (the checks' own frames: markers, SDO requests, SYNC) ----

_FRAME = struct.Struct("=IB3x8s")


class RawCan:
    def __init__(self, iface, filters=None):
        """`filters`: [(can_id, mask), ...] passed to the kernel (CAN_RAW_FILTER); None: every frame."""
        self.sock = socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW)
        if filters is not None:
            self.sock.setsockopt(socket.SOL_CAN_RAW, socket.CAN_RAW_FILTER,
                                 b"".join(struct.pack("=II", i, m) for i, m in filters))
        self.sock.bind((iface,))

    def send(self, can_id, data=b""):
        self.sock.send(_FRAME.pack(can_id, len(data), bytes(data).ljust(8, b"\0")))

    def recv(self, timeout):
        self.sock.settimeout(max(timeout, 1e-4))
        try:
            raw = self.sock.recv(16)
        except socket.timeout:
            return None
        can_id, dlc, data = _FRAME.unpack(raw)
        return can_id & 0x1FFFFFFF, data[:dlc]

    def wait_frames(self, pred, n, timeout):
        """Receives until `n` frames satisfied pred(can_id, data); False on timeout."""
        end, got = time.time() + timeout, 0
        while got < n:
            f = self.recv(end - time.time())
            if f is None:
                return False
            got += 1 if pred(*f) else 0
        return True

    def sdo_upload(self, node, index, sub, timeout=0.5):
        """Expedited upload: (value, None) or (None, abort code) or (None, None) on timeout."""
        self.send(SDO_RX + node, bytes([0x40, index & 0xFF, index >> 8, sub, 0, 0, 0, 0]))
        end = time.time() + timeout
        while time.time() < end:
            f = self.recv(end - time.time())
            if f is None:
                break
            can_id, d = f
            if can_id != SDO_TX + node or len(d) != 8 or d[1] | d[2] << 8 != index or d[3] != sub:
                continue
            if d[0] == 0x80:
                return None, struct.unpack_from("<I", d, 4)[0]
            if d[0] & 0xE0 == 0x40:
                n = 4 - ((d[0] >> 2) & 3) if d[0] & 0x01 else 4
                return int.from_bytes(d[4:4 + n], "little"), None
        return None, None

    def sdo_download(self, node, index, sub, value, size, timeout=0.5):
        """Expedited download: 0 when confirmed, the abort code, or None on timeout."""
        data = bytes([0x23 | (4 - size) << 2, index & 0xFF, index >> 8, sub]) + value.to_bytes(size, "little")
        self.send(SDO_RX + node, data.ljust(8, b"\0"))
        end = time.time() + timeout
        while time.time() < end:
            f = self.recv(end - time.time())
            if f is None:
                break
            can_id, d = f
            if can_id == SDO_TX + node and len(d) == 8 and d[1] | d[2] << 8 == index and d[3] == sub:
                return struct.unpack_from("<I", d, 4)[0] if d[0] == 0x80 else 0
        return None

    def close(self):
        self.sock.close()


def warm_emulator(iface, nodes=(1, 2, 3), enabled=5, syncs=20):
    """Runs the drive emulator through `syncs` SYNC cycles by itself before the firmware comes: every
    drive enabled by SDO (NMT start, 0x6060 = 10, controlword 6, 7, 15), `enabled` cycles with zero
    torque, quick stop, the rest to standstill, controlword 0, NMT pre-operational. In the guest the
    emulator's first cycles with live drives take 50-80 ms (first use of its plant's code paths); after
    this the firmware's first cycles do not. Returns the drives' states at the end (by SDO)."""
    raw = RawCan(iface)
    try:
        raw.send(0x000, bytes([0x01, 0]))
        for n in nodes:
            raw.sdo_download(n, 0x6060, 0, 10, 1)
            for cw in (0x06, 0x07, 0x0F):
                raw.sdo_download(n, 0x6040, 0, cw, 2)
        for i in range(syncs):
            if i == enabled:
                for n in nodes:
                    raw.sdo_download(n, 0x6040, 0, 0x02, 2)
            raw.send(SYNC)
            want = {TPDO1 + n for n in nodes}
            end = time.time() + 2
            while want and time.time() < end:
                f = raw.recv(end - time.time())
                if f is not None:
                    want.discard(f[0])
        states = {}
        for n in nodes:
            raw.sdo_download(n, 0x6040, 0, 0, 2)
            v, _ = raw.sdo_upload(n, 0x6041, 0)
            states[n] = cia402_state(v) if v is not None else None
        raw.send(0x000, bytes([0x80, 0]))
        return states
    finally:
        raw.close()


# ---- candump capture --------------------------------------------------------------

class Capture:
    """candump -L of one interface, kept in /dev/shm while running, then moved to `out`."""

    def __init__(self, iface, out):
        require("candump")
        self.iface, self.out = iface, out
        base = "/dev/shm" if os.access("/dev/shm", os.W_OK) else out
        self.tmp = tempfile.mkdtemp(prefix="osftde-hil-", dir=base)
        self.path = os.path.join(self.tmp, "candump-%s.log" % iface)
        self.final = os.path.join(out, "candump-%s.log" % iface)
        self.proc = None

    def start(self):
        # Block-buffered output (cheap); ready once the kernel lists candump's receiver on the interface.
        before = self._receivers()
        self.file = open(self.path, "w")
        self.proc = subprocess.Popen(["candump", "-L", "-d", "-r", str(8 << 20), self.iface],
                                     stdout=self.file, stderr=subprocess.STDOUT)
        end = time.time() + 10
        while time.time() < end:
            now = self._receivers()
            if now is None:
                time.sleep(0.5)  # no /proc/net/can: give it time
                return self
            if now > before:
                return self
            if self.proc.poll() is not None:
                break
            time.sleep(0.02)
        raise RuntimeError("candump did not start on %s" % self.iface)

    def _receivers(self):
        """Receivers of every frame (filter 0:0, as candump's) on the interface, from /proc/net/can/rcvlist_all."""
        try:
            with open("/proc/net/can/rcvlist_all") as f:
                return sum(1 for line in f if re.match(r"\s*%s\s+000\s+00000000\s" % re.escape(self.iface), line))
        except OSError:
            return None

    def stop(self):
        if self.proc is not None:
            time.sleep(0.1)  # the last frames in flight
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(5)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
            self.file.close()
            self.proc = None
        shutil.move(self.path, self.final)
        shutil.rmtree(self.tmp, ignore_errors=True)
        return Timeline(self.final)


class Timeline:
    """The capture as CANopen events, each with its time and SYNC index."""

    LINE = re.compile(r"^\((\d+\.\d+)\) (\S+) ([0-9A-Fa-f]{3,8})#(R?)([0-9A-Fa-f]*)")

    def __init__(self, path):
        self.path = path
        self.frames = []  # (t, sync index, id, bytes)
        self.drop_lines = []
        self.sync_times = []
        k = 0
        with open(path) as f:
            for line in f:
                m = self.LINE.match(line)
                if not m:
                    if "DROP" in line.upper():
                        self.drop_lines.append(line.strip())
                    continue
                t, can_id = float(m.group(1)), int(m.group(3), 16)
                data = bytes.fromhex(m.group(5)) if m.group(4) == "" else b""
                if can_id == SYNC:
                    k += 1
                    self.sync_times.append(t)
                self.frames.append((t, k, can_id, data))
        self.syncs = k

    def count(self, can_id, pred=None):
        return sum(1 for f in self.frames if f[2] == can_id and (pred is None or pred(f[3])))

    def of(self, can_id):
        return [f for f in self.frames if f[2] == can_id]

    def last(self, can_id, before=None):
        r = None
        for f in self.frames:
            if f[2] == can_id and (before is None or f[0] < before):
                r = f
        return r

    def _words(self, can_id):
        """(t, sync, first 16-bit word) of every frame on `can_id` that carries one: the statusword of a
        TPDO1, the controlword of an RPDO1."""
        return [(t, k, d[0] | d[1] << 8) for t, k, i, d in self.frames if i == can_id and len(d) >= 2]

    @staticmethod
    def _changes(words):
        out, prev = [], None
        for t, k, w in words:
            if w != prev:
                out.append((t, k, w))
            prev = w
        return out

    def statuswords(self, node):
        """(t, sync, statusword) of every TPDO1 of `node` whose statusword differs from the one before."""
        return self._changes(self._words(TPDO1 + node))

    def controlwords(self, node):
        return self._changes(self._words(RPDO1 + node))

    def first_controlword(self, node, name, after_sync=0):
        return next(((t, k) for t, k, cw in self._words(RPDO1 + node) if k >= after_sync and controlword_name(cw) == name),
                    None)

    def first_state(self, node, state, after_t=0.0):
        """First TPDO1 of `node` after `after_t` whose statusword reports `state`."""
        return next(((t, k) for t, k, sw in self._words(TPDO1 + node) if t > after_t and cia402_state(sw) == state), None)

    def emcy(self, node=None):
        """(t, sync, node, error code, error register) of every EMCY frame."""
        out = []
        for t, k, can_id, d in self.frames:
            if EMCY_BASE < can_id <= EMCY_BASE + 0x7F and (node is None or can_id == EMCY_BASE + node) and len(d) == 8:
                out.append((t, k, can_id - EMCY_BASE, d[0] | d[1] << 8, d[2]))
        return out

    def nmt(self):
        return [(t, k, NMT_COMMANDS.get(d[0], hex(d[0])), d[1]) for t, k, can_id, d in self.frames
                if can_id == 0 and len(d) == 2]

    def sdo_statuswords(self, node):
        """(t, statusword) of every SDO upload response of 0x6041 from `node` (the checks' own polls)."""
        out = []
        for t, k, can_id, d in self.frames:
            if can_id == SDO_TX + node and len(d) == 8 and d[0] & 0xE0 == 0x40 and d[1] == 0x41 and d[2] == 0x60:
                out.append((t, d[4] | d[5] << 8))
        return out

    def tpdo1(self, node):
        """Every TPDO1 of `node` in order: (t, sync, data). The drives send one per SYNC cycle from the
        first SYNC on (NMT start comes before it), so the n-th (1-based) answers the n-th SYNC cycle, also
        when it arrives late, after the next SYNC."""
        return [(t, k, d) for t, k, can_id, d in self.frames if can_id == TPDO1 + node]

    # How long before the master's deadline a TPDO's capture stamp must be for the master surely to
    # have read it in time: vcan stamps a frame when its sender queues it, and the frame reaches the
    # master's socket when the guest's receive softirq runs, which in the loaded TCG guest can be a
    # millisecond or more later (seen: a collect whose last TPDO was stamped 14.4 ms after its SYNC,
    # counted complete by a 15 ms reconstruction, timed out in the firmware).
    DEADLINE_MARGIN = 0.005

    def collects(self, nodes, collect_timeout=None, tpdo1_len=6, tpdo2_len=4, first_sync=1):
        """The master's view of each SYNC cycle k, reconstructed: it collected the TPDOs of the right
        length that arrived after SYNC k and before its first RPDO after it (it writes right after the
        collect returns) -- and, when the collect timed out, before its deadline, which is
        `collect_timeout` [s] after it began, a little after the SYNC went out. What arrived between that
        RPDO and SYNC k+1 it drained and discarded (still updating its view of the drives' states) --
        unless it arrived after that drain and before the SYNC went out (the two are not one step): then
        collect k+1 takes it, a late TPDO of cycle k completing cycle k+1 (a stale sample). So per
        cycle: "missing" = the (node, "TPDO1"|"TPDO2") not in between the previous cycle's RPDO and
        this one's (surely missed),
        "missing_by_deadline" = those not in by SYNC + collect_timeout - DEADLINE_MARGIN (maybe missed:
        the deadline is a little later than that, a frame reaches the master a little after its stamp),
        "extra" = surplus TPDOs (late ones of earlier cycles) in the window. SYNCs
        before `first_sync` are not the firmware's, nor those before its first RPDO (bring-up's: the
        drives' first cycle in operational, before 0x6061 is read back; the tick that ends bring-up
        writes the first RPDO without a SYNC of its own, and its collect waits for nothing). A SYNC
        after which the master writes no RPDO before the next SYNC (or the end) is not a collect of
        its loop either: the last one of its shutdown."""
        want = [(n, p) for n in nodes for p in ("TPDO1", "TPDO2")]
        out, k, seen, by_deadline, extra, collecting, t_sync = {}, 0, set(), set(), 0, False, 0.0
        before_sync, window = set(), set()  # TPDOs after the last cycle's RPDO, before this SYNC; after it
        written = False  # an RPDO went out: the loop runs

        def close():  # at the cycle's first RPDO
            if k >= first_sync:
                out[k] = {"missing": [w for w in want if w not in seen],
                          "missing_by_deadline": [w for w in want if w not in by_deadline], "extra": extra}

        for t, kk, can_id, d in self.frames:
            if can_id == SYNC and not written:
                k = kk
            elif can_id == SYNC:
                k, seen, window, by_deadline, extra, collecting, t_sync = kk, before_sync, set(), set(), 0, True, t
                before_sync = set()
            elif RPDO1 < can_id <= RPDO1 + 0x7F:
                written = True
                if collecting:
                    close()
                collecting = False
            elif TPDO1 < can_id <= TPDO1 + 0x7F or TPDO2 < can_id <= TPDO2 + 0x7F:
                n = can_id & 0x7F
                pdo = "TPDO1" if can_id < TPDO2 else "TPDO2"
                if not (n in nodes and len(d) == (tpdo1_len if pdo == "TPDO1" else tpdo2_len)):
                    continue
                if not collecting:
                    if written:
                        before_sync.add((n, pdo))
                    continue
                if (n, pdo) in window:
                    extra += 1
                window.add((n, pdo))
                seen.add((n, pdo))
                if collect_timeout is None or t <= t_sync + collect_timeout - self.DEADLINE_MARGIN:
                    by_deadline.add((n, pdo))
        return out

    def sync_of_rpdo_after(self, t):
        """The SYNC cycle whose RPDOs are the first sent after time t (the cycle in which the master acts on
        a frame that arrived at t: collected then, or drained before that cycle's SYNC)."""
        for ft, k, can_id, d in self.frames:
            if ft > t and RPDO1 < can_id <= RPDO1 + 0x7F:
                return k
        return None

    def describe(self, t0=None, nodes=(), max_lines=60, from_sync=0, to_sync=None):
        """Prints the state-changing events: NMT commands, EMCY, controlword and statusword changes."""
        events = [(t, k, "NMT %s node %d" % (c, n)) for t, k, c, n in self.nmt()]
        for t, k, n, code, reg in self.emcy():
            events.append((t, k, "EMCY node %d 0x%04X (register 0x%02X)" % (n, code, reg)))
        for n in nodes:
            for t, k, cw in self.controlwords(n):
                events.append((t, k, "RPDO node %d controlword 0x%04X %s" % (n, cw, controlword_name(cw))))
            for t, k, sw in self.statuswords(n):
                events.append((t, k, "TPDO node %d statusword 0x%04X %s" % (n, sw, cia402_state(sw))))
        events.sort()
        events = [e for e in events if e[1] >= from_sync and (to_sync is None or e[1] <= to_sync)]
        t0 = events[0][0] if t0 is None and events else t0
        lines = ["  SYNC %5d  %+9.1f ms  %s" % (k, (t - t0) * 1e3, what) for t, k, what in events]
        if len(lines) > max_lines:
            lines = lines[:max_lines // 2] + ["  ... %d more ..." % (len(lines) - max_lines)] + lines[-max_lines // 2:]
        print("\n".join(lines), flush=True)


# ---- The drive emulator and the firmware ----------------------------------------

class Emulator:
    """drive_emulator on the interface; stop() ends it with SIGINT and parses its summary."""

    def __init__(self, exe, iface, out, faults=(), extra=()):
        self.log = os.path.join(out, "emulator.log")
        args = [exe, "--iface", iface, "--robot", "paper_3dof", "--quiet"]
        for f in faults:
            args += ["--fault", f]
        self.args = args + list(extra)
        self.proc = None

    def start(self, iface=None, drives=3):
        """Starts it; with `iface`, returns once every drive's boot-up message was on the bus."""
        listen = RawCan(iface, [(HEARTBEAT, 0x780)]) if iface else None
        self.file = open(self.log, "w")
        self.proc = subprocess.Popen(self.args, stdout=self.file, stderr=subprocess.STDOUT)
        if listen is not None:
            if not listen.wait_frames(lambda i, d: d == b"\0", drives, 10):
                print("drive emulator: not every drive sent its boot-up message within 10 s", flush=True)
            listen.close()
        return self

    def stop(self):
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
        try:
            self.rc = self.proc.wait(10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.rc = self.proc.wait()
        self.file.close()
        with open(self.log) as f:
            self.text = f.read()
        self.joints, self.counters = {}, {}
        for m in re.finditer(r"joint (\d+): bus (\d+) node (\d+) nmt (\S+) state (\S+)", self.text):
            self.joints[int(m.group(1))] = {"node": int(m.group(3)), "nmt": m.group(4), "state": m.group(5)}
        for line in self.text.splitlines():
            line = line.strip()
            prefix = ""
            if line.startswith(("rx:", "tx:")):
                prefix, line = line[:2] + " ", line[3:]
            for part in re.split(r"[,;]", line):
                m = re.match(r"\s*([a-z][a-z ()-]*?) (\d+)\s*$", part)
                if m:
                    self.counters[prefix + m.group(1).strip()] = int(m.group(2))
        return self

    def state(self, joint):
        return self.joints.get(joint, {}).get("state")

    def nmt(self, joint):
        return self.joints.get(joint, {}).get("nmt")


class Firmware:
    def __init__(self, exe, iface, out, args=()):
        self.out = out
        self.args = [exe, "--iface", iface, "--out", out] + list(args)
        self.log = os.path.join(out, "firmware.log")

    def start(self):
        self.file = open(self.log, "w")
        self.t_start = time.time()
        self.proc = subprocess.Popen(self.args, stdout=self.file, stderr=subprocess.STDOUT)
        return self

    def wait(self, timeout):
        try:
            self.rc = self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.rc = self.proc.wait()
            print("firmware: killed after %g s" % timeout)
        self.t_end = time.time()
        self.file.close()
        with open(self.log) as f:
            self.text = f.read()
        self.summary = {}
        path = os.path.join(self.out, "hil_summary.json")
        if os.path.exists(path):
            with open(path) as f:
                self.summary = json.load(f)
        return self

    def run(self, timeout):
        return self.start().wait(timeout)

    def master(self, key):
        return self.summary.get("master", {}).get(key)

    def iface_line(self, iface):
        m = re.search(r"^%s: state (\S+), .*error frames (\d+), bus-off (\d+)" % re.escape(iface), self.text, re.M)
        return (m.group(1), int(m.group(2)), int(m.group(3))) if m else (None, None, None)


def warm(*paths):
    """Reads the binaries once: in the guest the first run of a code path otherwise pages it in over 9p
    (up to ~0.4 s per lock-step cycle in the first cycles), which a short collect timeout takes for a
    missing sample."""
    for p in paths:
        with open(p, "rb") as f:
            while f.read(1 << 20):
                pass


def start_paper_run(name, emulator, firmware, fw_args, at_sync):
    """The firmware checks' start: capture, emulator (3 drives), firmware with `fw_args`, then waits
    for `at_sync` SYNCs (running from SYNC 4: enabling takes 3). Returns (iface, out dir, capture,
    emulator, firmware, whether the SYNCs came)."""
    iface = first_iface()
    out = results_dir(name)
    warm(emulator, firmware)
    cap = Capture(iface, out).start()
    emu = Emulator(emulator, iface, out).start(iface)
    sync = RawCan(iface, [(SYNC, 0x7FF)])
    fw = Firmware(firmware, iface, out, fw_args).start()
    ok = sync.wait_frames(lambda i, d: True, at_sync, 120)
    sync.close()
    return iface, out, cap, emu, fw, ok


def show(title, text):
    print("--- %s ---" % title)
    print(text.rstrip(), flush=True)


def xorshift32_drops(seed, fraction, frames):
    """Indices of the frames the emulator's drop fault drops (EmulatedDrive::set_tpdo_drop /
    next_random: xorshift32, u = (r >> 8) / 2^24, dropped if u < fraction)."""
    r = seed if seed != 0 else 0x9E3779B9
    out = []
    for j in range(frames):
        r ^= (r << 13) & 0xFFFFFFFF
        r ^= r >> 17
        r ^= (r << 5) & 0xFFFFFFFF
        if (r >> 8) * (1.0 / 16777216.0) < fraction:
            out.append(j)
    return out
