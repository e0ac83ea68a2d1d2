#!/usr/bin/env bash
# The README's commands.
#   ./osftde.sh main    install what is missing, build host-release, run the experiments, plot,
#                       write results/report.md (and stamp results/provenance.json)
#   ./osftde.sh test    install what is missing, build host-debug (clang, ASan/UBSan, Eigen malloc
#                       guard) with the cross builds and the HIL checks, run every test (CI: .ci/run)
#   ./osftde.sh test --host-only
#                       the same without the cross builds and the HIL checks (no cross toolchains,
#                       no QEMU needed); says what it left out
#   ./osftde.sh quick   the edit-compile-test loop: build host-quick (no sanitizers, no cross
#                       builds) and run the unit and sim tests
#   ./osftde.sh docs    re-render the docs' measured tables and results/report.md from results/
set -euo pipefail
cd "$(dirname "$0")"

# Debian 12 packages each command needs.
PKGS_BUILD=(cmake ninja-build g++ pkg-config python3 libeigen3-dev libcpputest-dev liburdfdom-dev
            libcli11-dev nlohmann-json3-dev libyaml-cpp-dev)
PKGS_PLOT=(python3-matplotlib)
# The HIL tests: vcan natively where the kernel has it, else a QEMU guest booting
# Debian's kernel (which has CAN as modules) over the host's root file system;
# can-utils for candump captures, python3-can for the independent CANopen client.
PKGS_HIL=(qemu-system-x86 linux-image-amd64 busybox-static kmod iproute2 can-utils python3-can)
# The test build's compiler (clang: its front end builds the Eigen-heavy tests
# in less than half GCC's time, see README "Tests") and the decoders'
# libFuzzer targets (the fuzzer runtime is in libclang-rt).
PKGS_CLANG=(clang libclang-rt-14-dev)
# The target tests: the Cortex-M7 image (arm-none-eabi GCC, newlib, libstdc++
# for newlib), built by the host-debug build, run on QEMU's mps2-an500; the
# core's unit tests cross-built for aarch64 Linux (Debian's cross GCC, static
# glibc), run under qemu-aarch64 (qemu-user).
PKGS_TARGET=(gcc-arm-none-eabi libnewlib-arm-none-eabi libstdc++-arm-none-eabi-newlib qemu-system-arm
             g++-aarch64-linux-gnu qemu-user)

ensure_packages() {
  local missing=()
  for p in "$@"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  if [ "$(id -u)" -ne 0 ]; then
    echo "osftde.sh: missing Debian packages: ${missing[*]}" >&2
    echo "install them as root:  apt-get update && apt-get install -y ${missing[*]}" >&2
    exit 1
  fi
  echo "osftde.sh: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
}

jobs=$(nproc 2>/dev/null || echo 2)

# The JSON summaries of the main job and where they came from (results/provenance.json).
MAIN_RESULTS=(paper_table1.json paper_amplitude_sweep.json gauss_table1.json gauss_larger_eights.json
              contact_table.json sensing_study.json)

case "${1:-}" in
  main)
    ensure_packages "${PKGS_BUILD[@]}" "${PKGS_PLOT[@]}"
    cmake --preset host-release >/dev/null
    cmake --build --preset host-release -j "$jobs" --target host_sim sensing_study
    mkdir -p results
    ./build/host-release/targets/host_sim --out results
    # OSFTDE under real sensing and friction (README): results/sensing_study.json, 2 s.
    ./build/host-release/targets/sensing_study --out results
    # Debian's interpreter: it sees python3-matplotlib (a python3 earlier on PATH may not).
    /usr/bin/python3 sim/scripts/plot_paper_table1.py results
    /usr/bin/python3 sim/scripts/plot_gauss_table1.py results
    /usr/bin/python3 sim/scripts/plot_contact.py results
    (cd results && OSFTDE_RESULTS="$PWD" /usr/bin/python3 ../sim/scripts/report.py stamp "${MAIN_RESULTS[@]}" --command ./osftde.sh main)
    /usr/bin/python3 sim/scripts/report.py write results
    echo "osftde.sh: results/report.md; ./osftde.sh docs puts these figures into docs/"
    ;;
  test)
    if [ "${2:-}" = "--host-only" ]; then
      ensure_packages "${PKGS_BUILD[@]}" "${PKGS_CLANG[@]}"
      cmake --preset host-debug -DOSFTDE_TARGET_TESTS=OFF -DOSFTDE_HIL_TESTS=OFF >/dev/null
      cmake --build --preset host-debug -j "$jobs"
      ctest --preset host-debug -j "$jobs"
      echo "osftde.sh: left out: the target tests (Cortex-M7 image, aarch64) and the HIL checks over vcan;" \
           "./osftde.sh test runs them"
    else
      ensure_packages "${PKGS_BUILD[@]}" "${PKGS_HIL[@]}" "${PKGS_CLANG[@]}" "${PKGS_TARGET[@]}"
      cmake --preset host-debug -DOSFTDE_TARGET_TESTS=ON -DOSFTDE_HIL_TESTS=ON >/dev/null
      cmake --build --preset host-debug -j "$jobs"
      ctest --preset host-debug -j "$jobs"
    fi
    ;;
  quick)
    ensure_packages "${PKGS_BUILD[@]}" "${PKGS_CLANG[@]}" ccache
    cmake --preset host-quick >/dev/null
    cmake --build --preset host-quick -j "$jobs" --target osftde_quick_tests
    ctest --preset host-quick -j "$jobs" -L "unit|sim"
    ;;
  docs)
    python3 sim/scripts/report.py docs
    ;;
  *)
    echo "usage: $0 main | test [--host-only] | quick | docs" >&2
    exit 2
    ;;
esac
