#!/usr/bin/env bash
# Runs the reference benches (Pinocchio, MuJoCo) and then ours, back to back,
# so that both are measured under the same machine load. Builds everything
# first (not timed), then measures, then prints ours / anchor per id
# (ratios.py). Logs go to $LOGDIR.
#   tools/reference_benches/run_all.sh [--skip-ours]   (--skip-ours: no cargo bench)
set -euo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
REPO=$(cd "$HERE/../.." && pwd)
LOGDIR=${LOGDIR:-${TMPDIR:-/tmp}/mechlab-refbench-logs/$(date -u +%Y%m%dT%H%M%SZ)}
mkdir -p "$LOGDIR"
echo "logs in $LOGDIR"
# build (untimed)
"$HERE/pinocchio/run.sh" check 2>&1 | tee "$LOGDIR/pinocchio_check.txt"
"$HERE/mujoco/run.sh" check 2>&1 | tee "$LOGDIR/mujoco_check.txt"
(cd "$HERE/ours" && CARGO_TARGET_DIR=${OURS_TARGET_DIR:-${TMPDIR:-/tmp}/mechlab-refbench-target} cargo build --release --offline -q)
if [ "${1:-}" != --skip-ours ]; then
  (cd "$REPO" && cargo bench -p mechanics --bench dynamics --bench kinematics --no-run && cargo bench -p sim --bench step --no-run) 2>&1 | tail -3
fi
# measure. As root, the measuring processes run at nice -20 (both sides alike;
# set NICE= to disable). With sched_autogroup on, nice only ranks processes of
# the same session, so other sessions' compiles still take their share: read
# the thread-CPU-time columns, not wall clock, on a loaded machine.
NICE=${NICE-$( [ "$(id -u)" = 0 ] && echo "nice -n -20" || true )}
{ echo "# start $(date -u +%FT%TZ) load:$(uptime | sed 's/.*load average://')"; } | tee "$LOGDIR/load.txt"
$NICE "$HERE/pinocchio/run.sh" bench "${PIN_SAMPLES:-15}" 2>&1 | tee "$LOGDIR/pinocchio.txt"
$NICE "$HERE/mujoco/run.sh" bench "${MJ_SAMPLES:-15}" 2>&1 | tee "$LOGDIR/mujoco.txt"
# ours, timed like the reference benches (wall + thread CPU time)
$NICE "$HERE/ours/run.sh" "${OURS_SAMPLES:-15}" 2>&1 | tee "$LOGDIR/ours_cputime.txt"
if [ "${1:-}" != --skip-ours ]; then
  cd "$REPO"
  echo "# ours start load:$(uptime | sed 's/.*load average://')" | tee -a "$LOGDIR/load.txt"
  $NICE cargo bench -p mechanics --bench dynamics -- 'rnea|crba|aba|minv' 2>&1 | tee "$LOGDIR/ours_dynamics.txt"
  $NICE cargo bench -p mechanics --bench kinematics 2>&1 | tee "$LOGDIR/ours_kinematics.txt"
  $NICE cargo bench -p sim --bench step 2>&1 | tee "$LOGDIR/ours_step.txt"
fi
echo "# end $(date -u +%FT%TZ) load:$(uptime | sed 's/.*load average://')" | tee -a "$LOGDIR/load.txt"
# ours / anchor for every id both measured (thread-CPU minima of this run)
python3 "$HERE/ratios.py" "$LOGDIR" | tee "$LOGDIR/ratios.txt"
