# Run at build time (cmake -P) so that every bench_cycle binary, and the JSON it
# writes, names the source it was built from: `git describe --always --dirty`
# ("-dirty" = built with uncommitted changes to tracked files). OUT is rewritten
# only when the revision changes, so an unchanged tree recompiles nothing.
#   -DGIT=<git executable or empty> -DSRC=<source dir> -DOUT=<header>
set(rev "")
if(GIT)
  execute_process(COMMAND "${GIT}" -C "${SRC}" describe --always --dirty --abbrev=12
                  OUTPUT_VARIABLE rev OUTPUT_STRIP_TRAILING_WHITESPACE
                  RESULT_VARIABLE rc ERROR_QUIET)
  if(NOT rc EQUAL 0)
    set(rev "")
  endif()
endif()
if(rev STREQUAL "")
  set(rev "unknown (no git, or not a git checkout)")
endif()
set(content "// Generated at build time by targets/bench_cycle/source_revision.cmake.\n#pragma once\n#define BENCH_SOURCE_REVISION \"${rev}\"\n")
set(old "")
if(EXISTS "${OUT}")
  file(READ "${OUT}" old)
endif()
if(NOT old STREQUAL content)
  file(WRITE "${OUT}" "${content}")
endif()
