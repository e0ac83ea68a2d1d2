#!/usr/bin/env bash
# HIL check: a scenario of the firmware (the paper's 3-DOF OSFTDE scenario by
# default; --robot panda: the figure eight on seven drives) over vcan against
# the drive emulator (lock-step), compared number for number with the same
# case run in-process through the same joint map (firmware --compare-inprocess
# exits non-zero on any difference beyond --tolerance). The traffic is kept as
# a candump -L capture next to the results: written to /dev/shm while the run
# lasts, with an 8 MiB receive buffer and drop monitoring (-d: a DROPCOUNT
# line in the log if candump lost frames; writing over 9p in the guest lost
# about a fifth of them).
#   scenario_over_can.sh DRIVE_EMULATOR FIRMWARE [firmware options...]
# Interfaces from OSFTDE_VCAN ("vcan0,vcan1": two buses, the joints split as
# both programs split them by default, or by --split; with --bus FILE the
# file's buses, renamed to these). The emulator gets the firmware's --robot,
# --bus, --split and --period, and --drive-delay as --rpdo-delay.
set -uo pipefail
emulator=$1 firmware=$2
shift 2
ifaces=${OSFTDE_VCAN:-vcan0}
name=${OSFTDE_HIL_NAME:-paper_over_can}
out=$PWD/results/$name
rm -rf "$out" && mkdir -p "$out"

pids=() dumps=()
cap=$(mktemp -d /dev/shm/osftde-hil-XXXXXX 2>/dev/null) || cap=$out
cleanup() {
  for p in "${pids[@]}" "${dumps[@]}"; do kill "$p" 2>/dev/null; done
  wait 2>/dev/null
  [ "$cap" = "$out" ] || rm -rf "$cap"
}
trap cleanup EXIT

if command -v candump >/dev/null; then
  for i in ${ifaces//,/ }; do
    candump -L -d -r 8388608 "$i" > "$cap/candump-$i.log" &
    dumps+=($!)
  done
fi
emu_args=(--iface "$ifaces" --quiet)
robot=paper_3dof
args=("$@")
for ((k = 0; k + 1 < ${#args[@]}; k++)); do
  case ${args[k]} in
    --robot) robot=${args[k + 1]} ;;
    --bus | --split | --period) emu_args+=("${args[k]}" "${args[k + 1]}") ;;
    --drive-delay) emu_args+=(--rpdo-delay "${args[k + 1]}") ;;
  esac
done
emu_args+=(--robot "$robot")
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
for p in "${dumps[@]}"; do kill -INT "$p" 2>/dev/null; wait "$p" 2>/dev/null; done
dumps=()
[ "$cap" = "$out" ] || mv "$cap"/candump-*.log "$out"/ 2>/dev/null
for f in "$out"/candump-*.log; do
  [ -f "$f" ] && echo "capture: $f ($(grep -c '#' "$f") frames$(grep -q DROPCOUNT "$f" && echo ", candump lost some: $(grep DROPCOUNT "$f" | tail -n 1)"))"
done
exit $rc
