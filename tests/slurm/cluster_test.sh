#!/usr/bin/env bash
# End-to-end test of the Slurm scale-out on a real single-node cluster (slurmctld, slurmd and munge from
# Debian), started in a scratch folder and stopped by PID at the end:
#   1. starts munged, slurmctld and slurmd (foreground mode, in the background) on free loopback ports;
#   2. submits a small experiment with `pathlab slurm --submit` (reference array, run arrays, merge) and
#      waits for the merge job;
#   3. runs the same config locally and compares runs.csv, summary.csv and costs.csv column by column
#      (timings aside) with compare_results.py;
#   4. submits a sweep whose run tasks fail and checks that the merge job is cancelled, not left pending.
# usage: cluster_test.sh PATHLAB_BINARY      exit 0 pass, 1 fail, 77 skipped (not root: slurmd must be)
set -euo pipefail

pathlab="$(realpath "$1")"
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
source_dir="$(cd "$here/../.." && pwd)"

if [ "$(id -u)" -ne 0 ]; then
  echo "cluster_test: skipped: slurmd runs jobs as their users only when started as root" >&2
  exit 77
fi
for tool in munged mungekey munge unmunge slurmctld slurmd sbatch squeue sinfo scontrol; do
  command -v "$tool" > /dev/null || { echo "cluster_test: $tool not found (the launcher installs slurmctld slurmd slurm-client munge)" >&2; exit 1; }
done

# Unix socket paths are limited to 108 bytes, so the scratch folder is short and under /tmp.
dir="$(mktemp -d /tmp/pathlab-slurm.XXXXXX)"
chmod 755 "$dir"  # munged requires its socket's folders to be searchable by all
pids=()
stop_daemons() {
  # slurmd, slurmctld, munged: the reverse of the start order.
  local i
  for ((i = ${#pids[@]} - 1; i >= 0; i--)); do
    kill "${pids[i]}" 2> /dev/null || true
    for _ in $(seq 50); do kill -0 "${pids[i]}" 2> /dev/null || break; sleep 0.1; done
    kill -9 "${pids[i]}" 2> /dev/null || true
  done
}
on_exit() {
  local status=$?
  stop_daemons
  if [ "$status" -ne 0 ]; then
    echo "cluster_test: failed; daemon logs:" >&2
    tail -n 20 "$dir"/*.log >&2 2> /dev/null || true
    tail -n 20 "$dir"/sharded/slurm/logs/* >&2 2> /dev/null || true
  fi
  rm -rf "$dir"
  exit "$status"
}
trap on_exit EXIT
fail() { echo "cluster_test: FAIL: $*" >&2; exit 1; }

free_port() { /usr/bin/python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }

# --- munge ---------------------------------------------------------------------------------------------
mkdir -m 700 "$dir/munge-key"
mkdir -m 755 "$dir/munge"
mungekey --create --keyfile="$dir/munge-key/munge.key"
socket="$dir/munge/munge.socket.2"
munged -F --key-file="$dir/munge-key/munge.key" --socket="$socket" --pid-file="$dir/munge/munged.pid" \
  --log-file="$dir/munged.log" --seed-file="$dir/munge-key/munge.seed" > "$dir/munged.out" 2>&1 &
pids+=($!)
for _ in $(seq 100); do
  munge -n -S "$socket" 2> /dev/null | unmunge -S "$socket" > /dev/null 2>&1 && break
  sleep 0.1
done
munge -n -S "$socket" | unmunge -S "$socket" > /dev/null || fail "munged did not start"

# --- slurm ---------------------------------------------------------------------------------------------
mkdir -p "$dir/state" "$dir/spool"
export SLURM_CONF="$dir/slurm.conf"
cpus="$(nproc)"
cat > "$SLURM_CONF" << EOF
ClusterName=pathlab-test
SlurmctldHost=localhost
SlurmctldPort=$(free_port)
SlurmdPort=$(free_port)
SlurmUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$socket
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/slurmctld.log
SlurmdLogFile=$dir/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/filetxt
JobCompLoc=$dir/jobcomp.txt
MinJobAge=300
MailProg=/bin/true
ReturnToService=2
SchedulerParameters=sched_interval=1
NodeName=localhost CPUs=$cpus Sockets=1 CoresPerSocket=$cpus ThreadsPerCore=1 RealMemory=2000 State=UNKNOWN
PartitionName=debug Nodes=localhost Default=YES MaxTime=INFINITE State=UP
EOF
slurmctld -D -f "$SLURM_CONF" > "$dir/slurmctld.out" 2>&1 &
pids+=($!)
slurmd -D -N localhost -f "$SLURM_CONF" > "$dir/slurmd.out" 2>&1 &
pids+=($!)
state=""
for _ in $(seq 300); do
  state="$(sinfo -h -n localhost -o %T 2> /dev/null || true)"
  [ "$state" = "idle" ] && break
  sleep 0.1
done
[ "$state" = "idle" ] || fail "the node did not come up (state '$state')"
echo "cluster_test: single-node cluster up ($cpus CPUs) in $dir" >&2

# Waits for job $1 to end; prints its final state.
wait_for_job() {
  local id="$1" s=""
  for _ in $(seq 1200); do
    s="$(scontrol show job "$id" -o 2> /dev/null | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p' | head -n 1)"
    case "$s" in COMPLETED | FAILED | CANCELLED | TIMEOUT | NODE_FAIL | OUT_OF_MEMORY | DEADLINE) echo "$s"; return 0 ;; esac
    sleep 0.25
  done
  echo "TIMEOUT_WAITING($s)"
}

# --- a sweep through Slurm against the same sweep run locally ------------------------------------------
cat > "$dir/sweep.json" << EOF
{
  "name": "slurm-test",
  "comment": "tests/slurm/cluster_test.sh: two scenes (one with a rendered reference, one analytic), two algorithms",
  "scenes": ["$source_dir/configs/scenes/cornell-box.json", "$source_dir/configs/scenes/furnace.json"],
  "algorithms": ["v1.1", "v0.75"],
  "spp": [1, 4],
  "trials": 2,
  "resolution": 12,
  "reference": {"spp": 256},
  "pixel_filter": "point"
}
EOF
"$pathlab" experiment "$dir/sweep.json" --list-jobs > "$dir/jobs.txt"
jobs="$(grep -c -E '^[0-9]' "$dir/jobs.txt")"
[ "$jobs" -eq 17 ] || fail "expected 17 jobs (1 reference + 16 runs), --list-jobs printed $jobs"

t0=$(date +%s.%N)
"$pathlab" slurm "$dir/sweep.json" --out "$dir/sharded" --cache "$dir/cache-sharded" --time 10 --submit
echo "cluster_test: generated scripts:" >&2
head -n 20 "$dir/sharded/slurm/runs-0.sbatch" "$dir/sharded/slurm/submit.sh" >&2
merge_id="$(sed -n 's/^merge //p' "$dir/sharded/slurm/submitted.txt")"
[ -n "$merge_id" ] || fail "no merge job id in submitted.txt"
final="$(wait_for_job "$merge_id")"
t1=$(date +%s.%N)
[ "$final" = "COMPLETED" ] || fail "the merge job $merge_id ended $final"
shards="$(find "$dir/sharded/shards" -name 'job-*.json' | wc -l)"
[ "$shards" -eq 17 ] || fail "expected 17 shards, found $shards"
echo "cluster_test: sweep of 17 jobs through Slurm in $(/usr/bin/python3 -c "print(round($t1 - $t0, 1))") s" >&2

"$pathlab" experiment "$dir/sweep.json" --out "$dir/local" --cache "$dir/cache-local" 2> /dev/null
/usr/bin/python3 "$here/compare_results.py" "$dir/sharded" "$dir/local" || fail "the merged CSVs differ from the local run's"

# --- a failing run array cancels the merge instead of leaving it pending --------------------------------
# The run tasks fail: their scene file disappears after the plan was written. afterok can then never be
# satisfied, and --kill-on-invalid-dep=yes must cancel the merge.
cp "$source_dir/configs/scenes/furnace.json" "$dir/doomed-scene.json"
sed -e "s|$source_dir/configs/scenes/cornell-box.json\", \"$source_dir/configs/scenes/furnace.json|$dir/doomed-scene.json|" \
  -e 's/"slurm-test"/"slurm-doomed"/' "$dir/sweep.json" > "$dir/doomed.json"
"$pathlab" slurm "$dir/doomed.json" --out "$dir/doomed" --cache "$dir/cache-doomed" > /dev/null
rm "$dir/doomed-scene.json"
bash "$dir/doomed/slurm/submit.sh" > /dev/null
final="$(wait_for_job "$(sed -n 's/^merge //p' "$dir/doomed/slurm/submitted.txt")")"
[ "$final" = "CANCELLED" ] || fail "after failed run tasks the merge job ended $final, expected CANCELLED"
[ ! -e "$dir/doomed/runs.csv" ] || fail "a merge ran although its run tasks failed"

echo "cluster_test: PASS (sharded = local on every metric column; a failed array cancels its merge)" >&2
