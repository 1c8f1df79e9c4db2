#!/usr/bin/env bash
# rolab developer entry point: installs what is missing (Debian 12 packages), configures, builds, and
# then runs the default scenario or the test suite.
#
#   bash tools/dev.sh run      # install + build + rolab run scenarios/default.yaml (its results table, then the run folder)
#   bash tools/dev.sh test     # install + build with warnings as errors + the whole test suite (ctest)
#   bash tools/dev.sh build    # install + build only
# Options (after the mode): --sanitize (ASan+UBSan build in build-asan/), --debug,
#   --mrpt (also install Debian's MRPT and require the MRPT interop: rolab-rawlog, tools/bench/vs_mrpt).
set -euo pipefail

mode=${1:-run}
shift || true
build_dir=build
build_type=Release
cmake_extra=()
with_mrpt=0
for opt in "$@"; do
  case "$opt" in
    --sanitize) build_dir=build-asan; build_type=RelWithDebInfo; cmake_extra+=(-DROLAB_SANITIZE=ON) ;;
    --debug) build_type=Debug ;;
    --mrpt) with_mrpt=1; cmake_extra+=(-DROLAB_MRPT=ON) ;;
    *) echo "dev.sh: unknown option '$opt'" >&2; exit 2 ;;
  esac
done

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"

packages=(build-essential cmake ninja-build pkg-config git
  libbox2d-dev libeigen3-dev libopencv-dev libosmesa6-dev libyaml-cpp-dev libgtest-dev libgmock-dev
  libceres-dev libbenchmark-dev libboost-dev libavcodec-dev libavformat-dev ffmpeg python3-matplotlib python3-numpy
  slurm-wlm munge  # the Slurm test starts a one-node cluster (tests/tools/test_slurm.sh)
  chromium)  # the report test opens report.html in headless Chromium (tests/tools/test_report_chromium.py)
[ "$with_mrpt" -eq 1 ] && packages+=(libmrpt-dev mrpt-apps mrpt-common)  # optional

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "dev.sh: installing missing packages: ${missing[*]}" >&2
  sudo_cmd=()
  [ "$(id -u)" -ne 0 ] && sudo_cmd=(sudo)
  "${sudo_cmd[@]}" apt-get update -qq
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >&2
fi

jobs=$(nproc 2>/dev/null || echo 2)
# The test mode is the gate CI runs: a compiler warning fails it (ROLAB_WERROR). Other modes leave the
# option as the build folder has it, so switching modes does not rebuild everything.
[ "$mode" = test ] && cmake_extra+=(-DROLAB_WERROR=ON)
cmake -S . -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE="$build_type" "${cmake_extra[@]}" >&2
cmake --build "$build_dir" -j "$jobs" >&2

case "$mode" in
  build) ;;
  run)
    "$build_dir/bin/rolab" run scenarios/default.yaml
    ;;
  test)
    # Mesa's llvmpipe keeps a few allocations for the process lifetime; they are not ours.
    export LSAN_OPTIONS="suppressions=$root/tests/lsan.supp:print_suppressions=0"
    ctest --test-dir "$build_dir" --output-on-failure -j "$jobs" --timeout 900
    ;;
  *) echo "dev.sh: unknown mode '$mode' (run, test, build)" >&2; exit 2 ;;
esac
