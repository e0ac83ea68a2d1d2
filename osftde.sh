#!/usr/bin/env bash
# The two README commands.
#   ./osftde.sh main   install what is missing, build host-release, run both papers' scenarios, plot
#   ./osftde.sh test   install what is missing, build host-debug (clang, ASan/UBSan, Eigen malloc guard), run all tests
set -euo pipefail
cd "$(dirname "$0")"

# Debian 12 packages each command needs.
PKGS_BUILD=(cmake ninja-build g++ pkg-config libeigen3-dev libcpputest-dev liburdfdom-dev)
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
    ;;
  test)
    ensure_packages "${PKGS_BUILD[@]}" "${PKGS_HIL[@]}" "${PKGS_CLANG[@]}" "${PKGS_TARGET[@]}"
    cmake --preset host-debug >/dev/null
    cmake --build --preset host-debug -j "$jobs"
    ctest --preset host-debug -j "$jobs"
    ;;
  *)
    echo "usage: $0 main|test" >&2
    exit 2
    ;;
esac
