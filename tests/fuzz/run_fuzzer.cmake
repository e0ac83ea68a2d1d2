# One ctest entry of a fuzz target (cmake -P): the committed seeds, then a
# bounded run. New inputs go to a build-tree folder emptied first, so every
# run starts from the seeds alone and takes the same time (a corpus kept
# across runs would be replayed in full before the time limit applies, and
# grows with every run).
#   -DFUZZER=<binary> -DSEEDS=<dir> -DOUT=<dir> -DARTIFACTS=<dir> -DSECONDS=<n> -DMAX_LEN=<bytes>
foreach(v FUZZER SEEDS OUT ARTIFACTS SECONDS MAX_LEN)
  if(NOT DEFINED ${v})
    message(FATAL_ERROR "run_fuzzer.cmake: -D${v}= missing")
  endif()
endforeach()
if(NOT EXISTS ${FUZZER})
  message(FATAL_ERROR "${FUZZER} is not built (cmake --build --preset host-debug --target fuzzers)")
endif()
file(REMOVE_RECURSE ${OUT})
file(MAKE_DIRECTORY ${OUT} ${ARTIFACTS})
# -timeout: one input taking longer is reported as a hang. 10 s, not
# libFuzzer's usual 2: a slow input of 0.6 s took more than 2 s here once
# when the 2-core machine ran four other builds (load 11).
execute_process(
  COMMAND ${FUZZER} -max_total_time=${SECONDS} -rss_limit_mb=1024 -malloc_limit_mb=512 -timeout=10
          -max_len=${MAX_LEN} -print_final_stats=1 -artifact_prefix=${ARTIFACTS}/ ${OUT} ${SEEDS}
  RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${FUZZER} failed (exit ${rc}); the input is in ${ARTIFACTS}/ (crash-*, timeout-*, oom-*, "
                      "leak-*). Replay: ${FUZZER} <file>  (FUZZ_TRACE=1 traces the stateful targets)")
endif()
