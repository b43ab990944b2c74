#!/usr/bin/env bash
# Builds mj_bench.c against the mujoco wheel's libmujoco and C headers
# (-O3 -march=native -DNDEBUG), regenerates the MJCF/URDF models, checks the
# MJCF against `mechlab eval`, runs the planar_rr energy test, then times.
#   run.sh                 everything (15 samples of 20000 steps)
#   run.sh bench [N] [S]   build + bench only
#   run.sh check           models + equivalence + energy only
set -euo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
. "$HERE/../env.sh"
BUILD=${BUILD:-${TMPDIR:-/tmp}/mechlab-refbench-build}
mkdir -p "$BUILD"
LIB=$(ls "$MUJOCO_DIR"/libmujoco.so* | head -1)
BIN="$BUILD/mj_bench"
if [ ! -x "$BIN" ] || [ "$HERE/mj_bench.c" -nt "$BIN" ]; then
  gcc -O3 -march=native -DNDEBUG -std=gnu11 -I"$MUJOCO_DIR/include" "$HERE/mj_bench.c" "$LIB" \
    -Wl,-rpath,"$MUJOCO_DIR" -lm -o "$BIN"
fi
mode=${1:-all}
if [ "$mode" = all ] || [ "$mode" = check ]; then
  "$VENV/bin/python" "$HERE/gen_models.py"
  "$VENV/bin/python" "$HERE/check_equivalence.py"
  "$VENV/bin/python" "$HERE/energy_rr.py"
fi
if [ "$mode" = all ] || [ "$mode" = bench ]; then
  echo "# $(date -u +%FT%TZ)  $(nproc) cores  $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2)  load:$(uptime | sed 's/.*load average://')"
  "$BIN" "$HERE" "${2:-15}" "${3:-20000}"
  echo "# load after:$(uptime | sed 's/.*load average://')"
fi
