#!/usr/bin/env bash
# Builds and runs the CPU-time twin of our benches (own target dir).
#   run.sh [samples] [filter]   (filter: only the ids containing it)
set -euo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
export CARGO_TARGET_DIR=${OURS_TARGET_DIR:-${TMPDIR:-/tmp}/mechlab-refbench-target}
cp "$HERE/../../../Cargo.lock" "$HERE/Cargo.lock" 2>/dev/null || true
(cd "$HERE" && cargo build --release --offline -q)
echo "# $(date -u +%FT%TZ) load:$(uptime | sed 's/.*load average://')"
"$CARGO_TARGET_DIR/release/mechlab-ref-ours" "${1:-15}" ${2:+"$2"}
echo "# load after:$(uptime | sed 's/.*load average://')"
