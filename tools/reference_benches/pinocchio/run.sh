#!/usr/bin/env bash
# Builds pin_bench.cpp against the pin 4.1 wheel's headers (header-only,
# -O3 -march=native -DNDEBUG), checks model equivalence against
# `mechlab eval`, then times the algorithms.
#   run.sh            build + equivalence check + bench (15 samples)
#   run.sh bench [N]  build + bench only, N samples
#   run.sh check      build + equivalence check only
set -euo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
. "$HERE/../env.sh"
BUILD=${BUILD:-${TMPDIR:-/tmp}/mechlab-refbench-build}
mkdir -p "$BUILD"
# ARCH: target flags (default -march=native); another value gets its own binary,
# e.g. ARCH="-march=x86-64-v3" ./run.sh bench
ARCH=${ARCH:--march=native}
BIN="$BUILD/pin_bench$(echo "$ARCH" | tr -c 'A-Za-z0-9' '_' | sed 's/^_*march_native_*$//')"
if [ ! -x "$BIN" ] || [ "$HERE/pin_bench.cpp" -nt "$BIN" ]; then
  echo "building $BIN ($ARCH, g++ $(g++ -dumpfullversion), Eigen from $EIGEN_INC)" >&2
  g++ -std=c++17 -O3 $ARCH -DNDEBUG -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_MPL_LIMIT_LIST_SIZE=30 \
    -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 -DBOOST_FUSION_INVOKE_MAX_ARITY=12 -w \
    -isystem "$EIGEN_INC" -isystem "$CMEEL/include" \
    "$HERE/pin_bench.cpp" -o "$BIN"
fi
mode=${1:-all}
if [ "$mode" = all ] || [ "$mode" = check ]; then
  "$BIN" --dump > "$BUILD/pin_dump.json"
  "$VENV/bin/python" "$HERE/check_equivalence.py" "$BUILD/pin_dump.json"
fi
if [ "$mode" = all ] || [ "$mode" = bench ]; then
  echo "# $(date -u +%FT%TZ)  $(nproc) cores  $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2)  load:$(uptime | sed 's/.*load average://')"
  "$BIN" --reps "${2:-15}"
  echo "# load after:$(uptime | sed 's/.*load average://')"
fi
