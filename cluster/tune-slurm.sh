#!/usr/bin/env bash
# A `twin tune` sweep as a Slurm job array of SHARDS tasks, and a merge job that
# runs when all of them succeeded:
#   cluster/tune-slurm.sh SHARDS OUT [twin tune options...]
# SBATCH_OPTIONS: more sbatch options for both jobs (partition, account, --wait).
# Prints the merge job's id.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
source "$here/common.sh"
shift 2
out="$(cd "$out" && pwd)"
merge=("$twin" tune --merge)
for ((i = 0; i < shards; i++)); do merge+=("$out/shard$i"); done
merge+=(--out "$out" "$@")
# shellcheck disable=SC2086
array=$(TWIN="$twin" sbatch --parsable --export=ALL ${SBATCH_OPTIONS:-} --array="0-$((shards - 1))" \
  "$here/tune.sbatch" "$out" "$@")
# shellcheck disable=SC2086
sbatch --parsable ${SBATCH_OPTIONS:-} --job-name=twin-tune-merge --dependency="afterok:${array%%;*}" \
  --output="$out/merge-%j.out" --wrap "$(printf '%q ' "${merge[@]}")"
