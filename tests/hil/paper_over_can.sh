#!/usr/bin/env bash
# HIL check: the paper's 3-DOF OSFTDE scenario, the firmware over vcan against
# the drive emulator (lock-step), compared number for number with the same
# case run in-process through the same joint map (firmware --compare-inprocess
# exits non-zero on any difference beyond --tolerance). The traffic is kept as
# a candump -l capture next to the results.
#   paper_over_can.sh DRIVE_EMULATOR FIRMWARE [firmware options...]
# Interfaces from OSFTDE_VCAN (first one used; "vcan0,vcan1" with --split).
set -uo pipefail
emulator=$1 firmware=$2
shift 2
ifaces=${OSFTDE_VCAN:-vcan0}
name=${OSFTDE_HIL_NAME:-paper_over_can}
out=$PWD/results/$name
rm -rf "$out" && mkdir -p "$out"

pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done; wait 2>/dev/null; }
trap cleanup EXIT

if command -v candump >/dev/null; then
  for i in ${ifaces//,/ }; do
    (cd "$out" && exec candump -L "$i" > "candump-$i.log") &
    pids+=($!)
  done
fi
emu_args=(--iface "$ifaces" --robot paper_3dof --quiet)
[[ " $* " == *" --split "* ]] && emu_args+=(--split "$(sed -E 's/.*--split ([0-9]+).*/\1/' <<<"$*")")
"$emulator" "${emu_args[@]}" >"$out/emulator.log" 2>&1 &
emu=$!
pids+=("$emu")
sleep 0.2
"$firmware" --iface "$ifaces" --out "$out" --compare-inprocess "$@"
rc=$?
kill -INT "$emu" 2>/dev/null
wait "$emu" 2>/dev/null
echo "--- drive emulator ---"
cat "$out/emulator.log"
for f in "$out"/candump-*.log; do
  [ -f "$f" ] && echo "capture: $f ($(wc -l <"$f") frames)"
done
exit $rc
