#!/usr/bin/env bash
# The HIL timing sweep (README, "Cycle time over the bus"): for each drive
# count on one bus and on two, drive_emulator --robot rotors --drives N and
# firmware --timing, paced on the wall clock; the rows (one JSON object per
# run, timing.cpp) are collected into one JSON array.
#   hil_timing.sh DRIVE_EMULATOR FIRMWARE OUT.json [--drives "1 2 ... 12"] [--buses "1 2"]
#                 [--period 0.004] [--cycles 1000]
# Interfaces: the first of OSFTDE_VCAN, and its second for two buses
# (default vcan0,vcan1). In the QEMU guest
# of vcan_run.sh (found by its kernel command line) the rows say
# "qemu-tcg-guest": emulated figures.
set -uo pipefail
emulator=$1 firmware=$2 out=$3
shift 3
drives="1 2 3 4 5 6 7 8 9 10 11 12" buses="1 2" period=0.004 cycles=1000
while [ $# -gt 0 ]; do
  case $1 in
    --drives) drives=$2 ;;
    --buses) buses=$2 ;;
    --period) period=$2 ;;
    --cycles) cycles=$2 ;;
    *) echo "hil_timing.sh: unknown option $1" >&2; exit 2 ;;
  esac
  shift 2
done
env=native
grep -q osftde_job= /proc/cmdline 2>/dev/null && env=qemu-tcg-guest
work=$(mktemp -d) || exit 125
trap 'rm -rf "$work"' EXIT
rc=0 rows=()
IFS=, read -r bus0 bus1 _ <<<"${OSFTDE_VCAN:-vcan0,vcan1}"
for b in $buses; do
  ifaces=$bus0
  if [ "$b" = 2 ]; then
    [ -n "${bus1:-}" ] || { echo "hil_timing.sh: two buses need two interfaces in OSFTDE_VCAN (${OSFTDE_VCAN:-})" >&2; exit 2; }
    ifaces=$bus0,$bus1
  fi
  for n in $drives; do
    [ "$b" = 2 ] && [ "$n" -lt 2 ] && continue
    "$emulator" --iface "$ifaces" --robot rotors --drives "$n" --period "$period" --quiet >"$work/emu.log" 2>&1 &
    emu=$!
    sleep 0.2
    "$firmware" --timing --iface "$ifaces" --drives "$n" --period "$period" --cycles "$cycles" \
      --environment "$env" --out "$work" >"$work/fw.log" 2>&1
    r=$?
    kill -INT "$emu" 2>/dev/null
    wait "$emu" 2>/dev/null
    echo "--- $n drives, $b bus(es): firmware exit $r"
    grep -E "^(timing|cycle|tpdos_in|control_step|driver_cpu|wake)" "$work/fw.log"
    if [ $r -ne 0 ]; then
      cat "$work/fw.log" "$work/emu.log"
      rc=1
      continue
    fi
    rows+=("$work/hil_timing_${n}drives_${b}bus.json")
  done
done
{
  echo "["
  for ((i = 0; i < ${#rows[@]}; i++)); do
    sed '$ s/^  }$/  }'"$([ $i -lt $((${#rows[@]} - 1)) ] && echo ,)"'/' "${rows[i]}"
  done
  echo "]"
} >"$out"
echo "hil_timing.sh: ${#rows[@]} rows in $out ($env)"
exit $rc
