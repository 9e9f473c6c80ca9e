#!/usr/bin/env bash
# The README's Slurm recipe (section "Large studies") run for real on a single-node Slurm started
# here: munged, slurmctld and slurmd on localhost with a throw-away configuration, the job array
# submitted with sbatch as written in the README (scaled: 4 tasks of a 12-sample study, one core
# each), then the dependent merge; the merged files must equal one run's, byte for byte.
#   scripts/slurm-local.sh [PATH/TO/hyservo]     (default build/release/hyservo)
#   scripts/slurm-local.sh --test PATH/TO/hyservo (ctest slurm_recipe: exit 77 to skip when not
#                                                  root or Slurm is not installed)
# Installs slurm-wlm and munge (Debian) if missing; needs root (the daemons run as root here).
# Exit 0: the recipe ran and matched; 1: it ran and did not match, or a daemon failed (the logs
# are printed; with --test a daemon that cannot start is exit 77, a skip).
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/common.sh
src=$(pwd)
testing=0
if [ "${1:-}" = "--test" ]; then
  testing=1
  shift
fi
bin=$(realpath "${1:-build/release/hyservo}")
if [ "$testing" -eq 1 ]; then
  if [ "$(id -u)" -ne 0 ] || ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
    echo "SKIP: needs root and Debian's slurm-wlm and munge"
    exit 77
  fi
else
  ensure_packages slurm-wlm munge
fi

work=$(mktemp -d /tmp/hyservo-slurm.XXXXXX)
chmod 755 "$work"
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  sleep 1
  rm -rf "$work"
}
trap cleanup EXIT
up=0  # the daemons are running: from then on a failure is the recipe's, not the sandbox's
fail() {
  echo "FAIL: $*"
  for log in "$work"/*.log; do
    [ -f "$log" ] && { echo "--- $log"; tail -n 20 "$log"; }
  done
  # Under ctest, Slurm that cannot start here (a sandbox without the privileges or the network
  # the daemons need) is a skip, with the logs above saying what failed.
  if [ "$testing" -eq 1 ] && [ "$up" -eq 0 ]; then exit 77; fi
  exit 1
}

host=$(hostname -s)
cpus=$(nproc)
mem=$(($(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 / 2))
mkdir -p "$work/state" "$work/spool" "$work/munge" "$work/job"

# munge: a key of our own and a socket in the work folder (the system's munged is not touched).
dd if=/dev/urandom bs=1 count=1024 of="$work/munge/munge.key" 2>/dev/null
chmod 400 "$work/munge/munge.key"
munged --force --key-file="$work/munge/munge.key" --socket="$work/munge/munge.sock" \
  --pid-file="$work/munge/munged.pid" --log-file="$work/munge.log" \
  --seed-file="$work/munge/seed" || fail "munged did not start"
sleep 1
pids+=("$(cat "$work/munge/munged.pid")")

cat >"$work/slurm.conf" <<EOF
ClusterName=hyservo-local
SlurmctldHost=$host
SlurmUser=root
SlurmctldPort=16817
SlurmdPort=16818
AuthType=auth/munge
AuthInfo=socket=$work/munge/munge.sock
CredType=cred/munge
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
JobAcctGatherType=jobacct_gather/none
MpiDefault=none
ReturnToService=2
SchedulerType=sched/backfill
NodeName=$host CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=local Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF="$work/slurm.conf"
slurmctld -f "$SLURM_CONF" || fail "slurmctld did not start"
sleep 2
[ -f "$work/slurmctld.pid" ] && pids+=("$(cat "$work/slurmctld.pid")")
slurmd -f "$SLURM_CONF" || fail "slurmd did not start"
sleep 2
[ -f "$work/slurmd.pid" ] && pids+=("$(cat "$work/slurmd.pid")")
for _ in $(seq 30); do
  sinfo -h -o %T 2>/dev/null | grep -qE "^idle" && break
  sleep 1
done
sinfo -h -o %T | grep -qE "^idle" || fail "the node never became idle ($(sinfo -h -o %T 2>&1))"
echo "== single-node Slurm up: $(sinfo -h -o '%P %D %T %c')"
up=1

# The README's job array, as written there, scaled down.
cd "$work/job"
mkdir bin
ln -s "$bin" bin/hyservo
ln -s "$src/scenarios" scenarios
sed -n '/^A Slurm job array/,/^Both recipes/p' "$src/README.md" | sed -n 's/^    //p' |
  sed -e "s|/path/to/study|$work/job|g" -e 's/--samples 100000/--samples 12/' -e 's/1-50/1-4/' \
    -e 's|/50 |/4 |' -e 's/-of-50/-of-4/' -e 's/--cpus-per-task=2/--cpus-per-task=1/' >readme.txt
# The job script up to the submission's first line, then the submission.
sed -n '/^study=.*mkdir/q;p' readme.txt >mc-array.sh
sed -n '/^study=.*mkdir/,$p' readme.txt >submit.sh
grep -q "^#SBATCH --array" mc-array.sh || fail "no Slurm job array found in README.md"
grep -q "^array=\$(sbatch --parsable mc-array.sh)" submit.sh || fail "no submission in README.md"
grep -q "hyservo merge" submit.sh || fail "no dependent merge found in README.md"
echo "== the README's job array and its submission, scaled:"
cat mc-array.sh submit.sh
export PATH="$work/job/bin:$PATH"
bash -e submit.sh || fail "the submission failed"
for _ in $(seq 300); do
  [ -z "$(squeue -h 2>/dev/null)" ] && break
  sleep 1
done
[ -z "$(squeue -h 2>/dev/null)" ] || fail "jobs still queued after 300 s"
cat logs/* >/dev/null 2>&1 || fail "the jobs wrote no logs"
test "$(ls mc/partial-*-of-4.json 2>/dev/null | wc -l)" -eq 4 || fail "not 4 partials"
test -s mc-merged/montecarlo.json || fail "the dependent merge wrote nothing"

hyservo montecarlo "$work/job/scenarios/robust-case1.toml" --samples 12 --seed 1 --threads 2 \
  --out one --quiet
for f in montecarlo.json samples.csv; do
  cmp "mc-merged/$f" "one/$f" || fail "merged $f differs from one run's"
done
echo "Slurm recipe: array of 4 tasks + dependent merge = one run, byte for byte"
