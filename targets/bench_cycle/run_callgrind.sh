#!/bin/sh
# Instructions per control step() from a real callgrind run.
#
#   targets/bench_cycle/run_callgrind.sh BENCH_BINARY [--steps S] [--only controller:n:k ...]
#   e.g. targets/bench_cycle/run_callgrind.sh build/host-release/targets/bench_cycle/bench_cycle --only osftde:7:3
#        targets/bench_cycle/run_callgrind.sh BENCH_BINARY --only osftde:panda:2b,osf:panda:2b   (Panda target)
#
# bench_cycle --callgrind runs each selected configuration 100 steps
# uninstrumented, then S (default 1000) steps between
# CALLGRIND_START_INSTRUMENTATION / CALLGRIND_ZERO_STATS and
# CALLGRIND_DUMP_STATS_AT("<label> steps=S"), so each configuration gets its
# own dump (OUT.1, OUT.2, ...). This prints Ir of each dump divided by S (the
# loop around step() adds about 20 instructions per step: table index, torque
# sum) and leaves the dumps for callgrind_annotate, e.g.
#   callgrind_annotate --inclusive=yes OUTDIR/cg.out.1 | head -40
#   callgrind_annotate --auto=yes OUTDIR/cg.out.1        (per source line; the binary has -g)
set -eu
if [ $# -lt 1 ]; then
  sed -n '2,17p' "$0"
  exit 1
fi
bin=$1
shift
out=${CALLGRIND_OUT_DIR:-$(mktemp -d /tmp/bench_cycle_callgrind.XXXXXX)}
mkdir -p "$out"
valgrind --tool=callgrind --instr-atstart=no --callgrind-out-file="$out/cg.out" \
  "$bin" --callgrind "$@" >"$out/stdout.txt" 2>"$out/valgrind.txt" || {
  cat "$out/stdout.txt" "$out/valgrind.txt"
  exit 1
}
printf '%-24s %8s %14s %12s  %s\n' configuration steps Ir Ir/step dump
for f in $(ls "$out"/cg.out.* 2>/dev/null | sort -t. -k3 -n); do
  desc=$(sed -n 's/^desc: Trigger: Client Request: //p' "$f")
  case $desc in *steps=*) ;; *) continue ;; esac
  label=${desc% steps=*}
  steps=${desc##*steps=}
  ir=$(sed -n 's/^summary: *//p; s/^totals: *//p' "$f" | head -1 | awk '{print $1}')
  awk -v l="$label" -v s="$steps" -v ir="$ir" -v f="$f" \
    'BEGIN { printf "%-24s %8d %14d %12.1f  %s\n", l, s, ir, ir / s, f }'
done
