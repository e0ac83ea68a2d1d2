# Instruction set of the host (x86-64) builds: a deliberate choice, not the
# compiler's default.
#
#   OSFTDE_HOST_ISA = baseline   the compiler's default, x86-64 with SSE2: runs on
#                                every x86-64, Eigen's fixed-size kernels 2 doubles wide
#   OSFTDE_HOST_ISA = x86-64-v3  -march=x86-64-v3: AVX2 + FMA (and BMI1/2, F16C,
#                                LZCNT, MOVBE; Intel Haswell 2013, AMD Zen 2017 and
#                                later): the kernels 4 doubles wide, fused multiply-adds
#
# The host-release preset asks for x86-64-v3 (the benchmark's and the product's
# build); the test preset keeps the baseline. x86-64-v3 is used only if the
# compiler accepts it and a program built with it runs on the machine that
# configures the build (a binary that would die of SIGILL on it is never made);
# otherwise configure says why and builds the baseline. For a binary meant for
# another machine, pass -DOSFTDE_HOST_ISA=baseline (or what that machine runs).
#
# EIGEN_MAX_ALIGN_BYTES=16 goes with it: AVX would raise Eigen's alignment of
# fixed-size objects from 16 to 32 bytes, a different layout (and heap rule) of
# every Eigen type than libraries built for the baseline use (KDL, DART: the
# DART peer crashed with -march=native, shared/DESIGN.md). With 16 the layout
# is the baseline's and Eigen still uses 4-wide (unaligned) loads and stores.
#
# The flags go into CMAKE_CXX_FLAGS (this directory and below), so that every
# translation unit agrees (ODR) and the benchmark's report lists them.
set(OSFTDE_HOST_ISA "baseline" CACHE STRING
    "x86-64 instruction set of host builds: baseline (compiler default, SSE2) or x86-64-v3 (AVX2 + FMA, only if this machine runs it)")
set_property(CACHE OSFTDE_HOST_ISA PROPERTY STRINGS baseline x86-64-v3)

set(OSFTDE_HOST_ISA_FLAGS "")
if(NOT OSFTDE_HOST_ISA STREQUAL "baseline")
  if(NOT OSFTDE_HOST_ISA STREQUAL "x86-64-v3")
    message(FATAL_ERROR "OSFTDE_HOST_ISA=${OSFTDE_HOST_ISA}: expected baseline or x86-64-v3")
  endif()
  set(isa_flags -march=x86-64-v3 -DEIGEN_MAX_ALIGN_BYTES=16)
  if(CMAKE_CROSSCOMPILING OR NOT CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
    set(isa_reason "not a native x86-64 build (${CMAKE_SYSTEM_PROCESSOR}, cross-compiling: ${CMAKE_CROSSCOMPILING})")
  else()
    # Built with the flags and run here: it uses AVX2 and FMA and also asks the
    # CPU (the compiler may emit AVX anywhere, so on a CPU without it the
    # program dies of SIGILL, which try_run reports as a failed run).
    set(isa_probe ${CMAKE_BINARY_DIR}/CMakeFiles/osftde_host_isa_probe.cpp)
    file(WRITE ${isa_probe} [=[
#include <immintrin.h>
int main() {
  __builtin_cpu_init();
  if (!__builtin_cpu_supports("avx2") || !__builtin_cpu_supports("fma") || !__builtin_cpu_supports("bmi2")) return 1;
  volatile double in[4] = {1.0, 2.0, 3.0, 4.0};
  const __m256d a = _mm256_set_pd(in[0], in[1], in[2], in[3]);
  const __m256d r = _mm256_fmadd_pd(a, a, a);  // x^2 + x: 2, 6, 12, 20
  double out[4];
  _mm256_storeu_pd(out, r);
  const __m256i k = _mm256_add_epi64(_mm256_set1_epi64x(1), _mm256_set1_epi64x(2));  // AVX2
  return (out[0] + out[1] + out[2] + out[3] == 40.0 && _mm256_extract_epi64(k, 0) == 3) ? 0 : 1;
}
]=])
    try_run(isa_run_result isa_compile_result ${CMAKE_BINARY_DIR}/CMakeFiles/osftde_host_isa_probe ${isa_probe}
            COMPILE_DEFINITIONS ${isa_flags}
            COMPILE_OUTPUT_VARIABLE isa_compile_output RUN_OUTPUT_VARIABLE isa_run_output)
    if(NOT isa_compile_result)
      set(isa_reason "${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION} does not compile -march=x86-64-v3")
    elseif(NOT isa_run_result STREQUAL "0")
      set(isa_reason "this machine cannot run it (probe: ${isa_run_result}; no AVX2/FMA/BMI2 in /proc/cpuinfo?)")
    endif()
  endif()
  if(DEFINED isa_reason)
    message(WARNING "OSFTDE_HOST_ISA=x86-64-v3 requested, but ${isa_reason}: building for the baseline "
                    "(x86-64, SSE2) instead. Set -DOSFTDE_HOST_ISA=baseline to silence this.")
  else()
    set(OSFTDE_HOST_ISA_FLAGS ${isa_flags})
  endif()
endif()
if(OSFTDE_HOST_ISA_FLAGS)
  list(JOIN OSFTDE_HOST_ISA_FLAGS " " isa_string)
  string(APPEND CMAKE_CXX_FLAGS " ${isa_string}")
  message(STATUS "Host ISA: x86-64-v3 (AVX2 + FMA; checked on this machine): ${isa_string}")
else()
  message(STATUS "Host ISA: baseline (compiler default x86-64, SSE2)")
endif()
