# Runs COMMAND (its words separated by '|') and checks that it exits with RC
# and that its output (stdout and stderr together) matches every regular
# expression in EXPECT (separated by '|', so none may contain one).
#   cmake -DCOMMAND=prog|arg|... -DRC=2 -DEXPECT=re1|re2 -P expect_exit.cmake
string(REPLACE "|" ";" command "${COMMAND}")
string(REPLACE "|" ";" expect "${EXPECT}")
execute_process(COMMAND ${command} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
set(failed "")
if(NOT rc STREQUAL "${RC}")
  string(APPEND failed "exit ${rc}, expected ${RC}\n")
endif()
foreach(re IN LISTS expect)
  if(NOT out MATCHES "${re}")
    string(APPEND failed "no match for: ${re}\n")
  endif()
endforeach()
if(failed)
  message(FATAL_ERROR "${command}\n${failed}--- output ---\n${out}")
endif()
message(STATUS "exit ${rc} as expected; output:\n${out}")
