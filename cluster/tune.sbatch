#!/usr/bin/env bash
# One shard of a `twin tune` sweep per task of a Slurm job array. Submit with
# cluster/tune-slurm.sh (it adds the merge), or by hand:
#   sbatch --array=0-7 cluster/tune.sbatch OUT [twin tune options...]
#   twin tune --merge OUT/shard* --out OUT      (once every task is done)
# Each task writes OUT/shard<i>; OUT must be on a folder every node sees.
# TWIN: the program (default: build/apps/twin/twin under the submit folder).
#SBATCH --job-name=twin-tune
#SBATCH --cpus-per-task=2
#SBATCH --output=twin-tune-%A_%a.out
set -euo pipefail
twin="${TWIN:-$SLURM_SUBMIT_DIR/build/apps/twin/twin}"
out="$1"
shift
# The task's CPUs, unless the options say otherwise (the last --jobs counts).
"$twin" tune --jobs "${SLURM_CPUS_PER_TASK:-1}" "$@" \
  --shard "$SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT" --out "$out/shard$SLURM_ARRAY_TASK_ID"
