# Sourced by tune-parallel.sh and tune-slurm.sh (with `here` set to this folder):
# the program (TWIN), and SHARDS and OUT from their first two arguments.
twin="${TWIN:-$here/../build/apps/twin/twin}"
if [ $# -lt 2 ] || ! [[ "$1" =~ ^[1-9][0-9]*$ ]]; then
  echo "usage: $(basename "$0") SHARDS OUT [twin tune options...]" >&2
  exit 2
fi
shards="$1" out="$2"
mkdir -p "$out"
