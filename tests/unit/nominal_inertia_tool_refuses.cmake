# nominal_inertia_tool with a schedule whose one cell spans the whole table
# (q2 0..105 deg, q3 -90..90 deg): its best scale leaves an energy norm of
# about 0.93, above the bound 0.5; the tool must exit 1, say why, and write
# no header. Then the same cell with the bound at 1 (the condition itself) is
# written, so the refusal is the bound's doing.
file(REMOVE ${OUT})
set(args --model paper_arm_alternating_5pct --center 30,60,30 --half-width 0 --points 7 --norm energy
    --schedule-joints 2,3 --schedule-lower-deg 0,-90 --schedule-width-deg 105,180 --schedule-cells 1,1
    --hysteresis-deg 1 --name refused --out ${OUT})
execute_process(COMMAND ${TOOL} ${args} --schedule-max-norm 0.5 RESULT_VARIABLE rc ERROR_VARIABLE err OUTPUT_QUIET)
if(NOT rc EQUAL 1 OR NOT err MATCHES "refusing to emit" OR EXISTS ${OUT})
  message(FATAL_ERROR "expected a refusal (exit 1, no header), got exit ${rc}: ${err}")
endif()
execute_process(COMMAND ${TOOL} ${args} --schedule-max-norm 1 RESULT_VARIABLE rc ERROR_VARIABLE err OUTPUT_QUIET)
if(NOT rc EQUAL 0 OR NOT EXISTS ${OUT})
  message(FATAL_ERROR "expected the table with the bound at 1, got exit ${rc}: ${err}")
endif()
