#!/bin/bash
# Runs a command with the first interface of OSFTDE_VCAN throttled by a
# token-bucket qdisc, so that its device queue fills up and sends see ENOBUFS
# (vcan itself has no queue: qdisc noqueue). The qdisc is removed afterwards.
#   throttled.sh <rate, e.g. 20kbit> -- CMD ARGS...
set -u
rate=${1:?rate}
shift
[ "${1:-}" = -- ] && shift
iface=${OSFTDE_VCAN%%,*}
[ -n "$iface" ] || { echo "throttled.sh: OSFTDE_VCAN is not set" >&2; exit 125; }
modprobe sch_tbf 2>/dev/null
# burst: 10 classic frames (16 bytes each on the skb), queue limit another 10.
if ! tc qdisc replace dev "$iface" root tbf rate "$rate" burst 160 limit 160; then
  echo "throttled.sh: cannot put a tbf qdisc on $iface (needs root, tc from iproute2, sch_tbf)" >&2
  exit 125
fi
trap 'tc qdisc del dev "$iface" root 2>/dev/null' EXIT
echo "throttled.sh: $(tc qdisc show dev "$iface")"
"$@"
