#!/usr/bin/env bash
# A `twin tune` sweep in SHARDS shards run by GNU parallel, then merged:
#   cluster/tune-parallel.sh SHARDS OUT [twin tune options...]
# Shard i writes OUT/shard<i>; the merge writes OUT, exactly what the unsharded
# sweep writes. Runs on this machine by default; GNU parallel's own options come
# from PARALLEL_OPTIONS, e.g. "--sshlogin 4/node1,4/node2 --workdir ." to spread the
# shards over machines that share this folder (parallel's --sshlogin and --workdir).
# TWIN: the program (default: build/apps/twin/twin beside this folder).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
source "$here/common.sh"
shift 2
# Each shard runs its runs one at a time when parallel runs several shards at once.
# shellcheck disable=SC2086
seq 0 $((shards - 1)) | parallel --halt now,fail=1 ${PARALLEL_OPTIONS:-} \
  "$twin" tune "$@" --shard "{}/$shards" --out "$out/shard{}"
shard_dirs=()
for ((i = 0; i < shards; i++)); do shard_dirs+=("$out/shard$i"); done
"$twin" tune --merge "${shard_dirs[@]}" --out "$out" "$@"
