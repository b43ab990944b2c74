#!/usr/bin/env bash
# The sharding proof on a real scheduler (issue 18 item 6): start a one-node
# Slurm cluster on this machine (munge, slurmctld, slurmd; config in a temp
# folder, /etc/slurm untouched), submit the catalog as a 4-task job array with
# examples/ci/slurm-array.sbatch as shipped, merge the shards with
# `mechlab merge`, run the catalog unsharded, and require the two to agree:
# the same scenes with the same verdicts and checks in results.json, the
# same JUnit cases, and byte-identical scene folders (log.csv, summary.json,
# plots). Only wall times, start times and the lock files may differ.
#
#   bash tools/slurm_proof.sh [MECHLAB_BINARY]
#
# .ci/run runs it where apt-get is available. Needs root and either Slurm installed or apt-get (it installs slurm-wlm
# and munge from Debian's packages). Exit 0: identical; 1: a difference
# (printed); 2: the cluster could not be started.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
bin=$(realpath "${1:-target/release/mechlab}")
[ -x "$bin" ] || { echo "slurm_proof: no mechlab binary at $bin (cargo build --release)" >&2; exit 2; }

if ! command -v slurmctld >/dev/null 2>&1; then
  command -v apt-get >/dev/null 2>&1 || { echo "slurm_proof: Slurm is not installed and apt-get is missing" >&2; exit 2; }
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurm-wlm munge >/dev/null
fi

work=$(mktemp -d /tmp/mechlab-slurm.XXXXXX)
node=$(hostname -s)
cpus=$(nproc)
mem=$(( $(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 - 512 ))
export SLURM_CONF=$work/slurm.conf
cat >"$SLURM_CONF" <<EOF
ClusterName=mechlab
SlurmctldHost=$node
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
MpiDefault=none
ReturnToService=2
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
NodeName=$node CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=mechlab Nodes=$node Default=YES MaxTime=INFINITE State=UP
EOF
mkdir -p "$work/state" "$work/spool"

started_munge=""
stop() {
  scontrol shutdown >/dev/null 2>&1 || true
  sleep 1
  [ -f "$work/slurmd.pid" ] && kill "$(cat "$work/slurmd.pid")" 2>/dev/null || true
  [ -f "$work/slurmctld.pid" ] && kill "$(cat "$work/slurmctld.pid")" 2>/dev/null || true
  [ -n "$started_munge" ] && pkill -u munge munged 2>/dev/null || true
}
trap stop EXIT

# munge: the key Debian's package made, or a fresh one.
if ! munge -n </dev/null >/dev/null 2>&1; then
  [ -f /etc/munge/munge.key ] || mungekey --create
  mkdir -p /run/munge && chown munge:munge /run/munge
  runuser -u munge -- /usr/sbin/munged
  started_munge=1
fi
slurmctld
slurmd -N "$node"
for _ in $(seq 60); do
  state=$(sinfo -h -n "$node" -o %t 2>/dev/null || true)
  [ "$state" = idle ] && break
  sleep 1
done
if [ "$state" != idle ]; then
  echo "slurm_proof: node $node is '${state:-down}', not idle; logs:" >&2
  tail -n 20 "$work/slurmctld.log" "$work/slurmd.log" >&2 || true
  exit 2
fi
echo "slurm_proof: one-node cluster up ($node, $cpus CPUs)"

# The catalog as a 4-task array, with the example script as shipped; the
# scene catalog comes from the binary (embedded), so the tasks need no tree.
cd "$work"
jid=$(MECHLAB=$bin sbatch --parsable --wait --export=ALL "$root/examples/ci/slurm-array.sbatch") || true
jid=${jid%%;*}
echo "slurm_proof: job array $jid finished"
sacct_state=$(squeue -h -j "$jid" 2>/dev/null | wc -l)
[ "$sacct_state" = 0 ] || { echo "slurm_proof: job $jid still queued" >&2; exit 2; }
shards=(out/shard-*)
[ "${#shards[@]}" = 4 ] || { echo "slurm_proof: expected 4 shard folders, found ${#shards[@]}: ${shards[*]}" >&2; cat mechlab-*.log >&2; exit 1; }
for f in mechlab-*.log; do echo "--- $f: $(grep -c '^\[' "$f") scenes, $(grep -c '^PASS' "$f") pass"; grep -h '^\[\|^FAIL\|^ERROR' "$f" | sed 's/ (.*//'; done

set +e
"$bin" merge out/shard-* --out out/merged --junit out/merged/junit.xml >/dev/null
merged=$?
"$bin" run --no-frames --quiet --out out/whole --junit out/whole/junit.xml >/dev/null
whole=$?
set -e
echo "slurm_proof: merge exit $merged, unsharded run exit $whole"
status=0
[ "$merged" = "$whole" ] || { echo "slurm_proof: exit statuses differ"; status=1; }

# results.json without the run's own clock, host and wall times.
norm() {
  python3 - "$1" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
for k in ("started_at", "wall_time_s", "host", "shard", "shards"):
    r.pop(k, None)
for s in r.get("scenes", []):
    s.pop("wall_time_s", None)
print(json.dumps(r, indent=1, sort_keys=True))
PY
}
if ! diff <(norm out/merged/results.json) <(norm out/whole/results.json); then
  echo "slurm_proof: results.json differ (above)"; status=1
fi
if ! diff <(sed 's/ time="[^"]*"//g; s/ timestamp="[^"]*"//g; s/ hostname="[^"]*"//g' out/merged/junit.xml) \
          <(sed 's/ time="[^"]*"//g; s/ timestamp="[^"]*"//g; s/ hostname="[^"]*"//g' out/whole/junit.xml); then
  echo "slurm_proof: JUnit files differ (above)"; status=1
fi
scenes=0
for d in out/whole/*/; do
  name=$(basename "$d")
  scenes=$((scenes + 1))
  if ! diff -r -x '*.lock' "$d" "out/merged/$name" >/dev/null; then
    echo "slurm_proof: scene folder $name differs:"; diff -rq -x '*.lock' "$d" "out/merged/$name"; status=1
  fi
done
echo "slurm_proof: $scenes scene folders compared; $(grep -c '<testcase' out/whole/junit.xml) JUnit cases"
[ "$status" = 0 ] && echo "slurm_proof: the 4 Slurm shards merged equal the unsharded run"
exit "$status"
