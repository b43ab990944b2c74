#!/bin/bash
# SLURM: the catalog as a 4-task job array; each task runs its shard
# (mechlab reads SLURM_ARRAY_TASK_ID/_MIN/_MAX/_COUNT), then a dependent
# job merges the shards:
#
#   jid=$(sbatch --parsable examples/ci/slurm-array.sbatch)
#   sbatch --dependency=afterany:$jid --wrap \
#     "mechlab merge out/shard-* --out out/merged --junit out/merged/junit.xml"
#
# MECHLAB may point at the binary (default: mechlab on PATH); the output
# root must be on a filesystem every node sees.
#SBATCH --job-name=mechlab
#SBATCH --array=1-4
#SBATCH --cpus-per-task=2
#SBATCH --output=mechlab-%A_%a.log
set -u
MECHLAB=${MECHLAB:-mechlab}
# --jobs: the CPUs Slurm gave this task. Exit 1/2 are recorded in the
# shard's results.json; the merge job reports them.
"$MECHLAB" run --no-frames --jobs "${SLURM_CPUS_PER_TASK:-1}" --out "out/shard-${SLURM_ARRAY_TASK_ID}"
