#!/bin/sh
# The result of one HIL check, as the hil session left it: prints its log and
# passes iff it exited 0. Usage: hil_result.sh <results dir> <name>
results=$1 name=$2
if [ ! -f "$results/$name.rc" ]; then
  echo "hil.$name: no result in $results: hil.vcan_session did not run this check (see its output)"
  exit 1
fi
cat "$results/$name.log"
rc=$(cat "$results/$name.rc")
if [ "$rc" != 0 ]; then
  echo "hil.$name: the check exited $rc"
  exit 1
fi
