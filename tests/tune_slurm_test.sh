#!/usr/bin/env bash
# The Slurm path of twin tune: a single-node Slurm (slurm-wlm and munge from
# Debian) started inside the test on loopback, with its own key, socket, ports
# and spool; the shipped job-array script runs a sweep in two shards and its merge
# job puts them together, which must be exactly the unsharded sweep. Skipped (77)
# where Slurm's daemons cannot be started (not root, or not installed).
set -u
twin="$1"
cluster="$2"
skip() { echo "tune_slurm_test: skipped: $*"; exit 77; }
[ "$(id -u)" -eq 0 ] || skip "slurmctld, slurmd and munged need root here"
for p in slurmctld slurmd munged sbatch sinfo; do command -v "$p" > /dev/null || skip "$p is not installed (slurm-wlm)"; done
dir="$(mktemp -d)"
chmod 755 "$dir"
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2> /dev/null; done
  wait 2> /dev/null
  rm -rf "$dir"
}
trap cleanup EXIT
source "$(dirname "$0")/support/check.sh"

mkdir -p "$dir/munge" "$dir/state" "$dir/spool"
head -c 1024 /dev/urandom > "$dir/munge/key"
chmod 700 "$dir/munge"
chmod 400 "$dir/munge/key"
munged -F --force --key-file="$dir/munge/key" --socket="$dir/munge/socket" --pid-file="$dir/munge/pid" \
  --log-file="$dir/munge/log" --seed-file="$dir/munge/seed" > "$dir/munge/out" 2>&1 &
pids+=($!)
port=$((20000 + RANDOM % 20000))
node="$(hostname)"
cat > "$dir/slurm.conf" <<CONF
ClusterName=twintest
SlurmctldHost=$node
SlurmUser=root
SlurmdUser=root
SlurmctldPort=$port
SlurmdPort=$((port + 1))
AuthType=auth/munge
AuthInfo=socket=$dir/munge/socket
CredType=cred/munge
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/slurmctld.log
SlurmdLogFile=$dir/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
MpiDefault=none
ReturnToService=2
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
NodeName=$node NodeAddr=127.0.0.1 CPUs=$(nproc) State=UNKNOWN
PartitionName=twin Nodes=ALL Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$dir/slurm.conf"
for _ in $(seq 50); do [ -S "$dir/munge/socket" ] && break; sleep 0.1; done
slurmctld -D -i -f "$SLURM_CONF" > "$dir/slurmctld.out" 2>&1 &
pids+=($!)
slurmd -D -f "$SLURM_CONF" > "$dir/slurmd.out" 2>&1 &
pids+=($!)
for _ in $(seq 100); do sinfo -h -o %T 2> /dev/null | grep -q idle && break; sleep 0.3; done
if ! sinfo -h -o %T 2> /dev/null | grep -q idle; then
  tail -n 5 "$dir/slurmctld.log" "$dir/slurmd.log" "$dir/munge/log" 2> /dev/null
  skip "the single-node Slurm did not come up"
fi

sweep=(--alpha 0,0.02 --gamma 1.5 --joint A1 --pose transp --payload 6,76 --seeds 1 --no-plot --jobs 1 --models "$dir/models")
"$twin" tune "${sweep[@]}" --out "$dir/full" > /dev/null 2>&1
cd "$dir"
TWIN="$twin" SBATCH_OPTIONS="--wait" bash "$cluster/tune-slurm.sh" 2 "$dir/slurm" "${sweep[@]}" > "$dir/submit.out" 2>&1
check "slurm: both array tasks ran" test -s "$dir/slurm/shard1/runs.csv"
for f in runs.csv pairs.csv summary.json tune.json; do
  check "slurm: merged $f is the unsharded one" cmp -s "$dir/full/$f" "$dir/slurm/$f"
done
[ "$failures" -eq 0 ] || { cat "$dir/submit.out"; tail -n 20 "$dir"/twin-tune-*.out "$dir/slurm"/merge-*.out 2> /dev/null; }
echo "tune_slurm_test: $passes passed, $failures failed"
[ "$failures" -eq 0 ]
