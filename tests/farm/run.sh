#!/usr/bin/env bash
# The farm test: a real one-node Slurm cluster on this machine (munged, slurmctld, slurmd on
# localhost, two CPUs) bakes a scene of 40 maps as a job array of 4 through
# contrib/slurm/bake-scene.sbatch, and the results are checked against a single-machine batch.
# Installs slurm-wlm and munge if missing. The cluster is stopped and its state removed at the
# end, whatever happened. Where the daemons cannot start, it says so loudly: a failure under CI,
# a skip elsewhere.
set -euo pipefail
cd "$(dirname "$0")/../.."
ROOT=$PWD
say() { echo "farm: $*"; }
fail() { echo "farm: FAILED: $*" >&2; exit 1; }
skip_or_fail() {
  if [ -n "${CI:-}" ]; then fail "$*"; fi
  echo "farm: *** SKIPPED: $* (under CI this fails)"; exit 0
}

if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
  SUDO=$([ "$(id -u)" = 0 ] || echo sudo)
  say "installing slurm-wlm and munge"
  $SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends slurm-wlm munge >/dev/null \
    || skip_or_fail "cannot install slurm-wlm and munge"
fi
[ "$(id -u)" = 0 ] || skip_or_fail "the one-node cluster runs its daemons as root here"

# The test profile's binary, which `cargo test` has just built (a release build here would add
# minutes of compiling to CI for a scene of small maps).
cargo build --locked --quiet
cargo build --locked --quiet --example make_scene
BIN=$ROOT/target/debug/bumpbake
W=$(mktemp -d /tmp/bumpbake-farm.XXXXXX)
HOST=$(hostname)
PORT=$(( 20000 + RANDOM % 20000 ))
export SLURM_CONF=$W/slurm.conf
cleanup() {
  scancel --quiet --full -u root 2>/dev/null || true
  for p in slurmd slurmctld munge/munged; do
    [ -f "$W/$p.pid" ] && kill "$(cat "$W/$p.pid")" 2>/dev/null || true
  done
  sleep 1
  rm -rf "$W"
}
trap cleanup EXIT

mkdir -p "$W/state" "$W/spool" "$W/munge" "$W/logs"
dd if=/dev/urandom bs=1024 count=1 of="$W/munge/munge.key" 2>/dev/null
chmod 400 "$W/munge/munge.key"
cat > "$SLURM_CONF" <<CONF
ClusterName=bumpbake-farm-test
SlurmctldHost=$HOST
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$W/munge/munge.socket
StateSaveLocation=$W/state
SlurmdSpoolDir=$W/spool
SlurmctldPidFile=$W/slurmctld.pid
SlurmdPidFile=$W/slurmd.pid
SlurmctldPort=$PORT
SlurmdPort=$(( PORT + 1 ))
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
KillWait=5
MpiDefault=none
SlurmctldLogFile=$W/logs/slurmctld.log
SlurmdLogFile=$W/logs/slurmd.log
NodeName=$HOST CPUs=2 RealMemory=1000 State=UNKNOWN
PartitionName=farm Nodes=$HOST Default=YES MaxTime=INFINITE State=UP
CONF
munged --key-file="$W/munge/munge.key" --socket="$W/munge/munge.socket" --pid-file="$W/munge/munged.pid" \
  --log-file="$W/logs/munged.log" --seed-file="$W/munge/seed" --force || skip_or_fail "munged does not start"
slurmctld -f "$SLURM_CONF" || skip_or_fail "slurmctld does not start"
slurmd -f "$SLURM_CONF" || skip_or_fail "slurmd does not start"
for _ in $(seq 30); do sinfo -h -o %t 2>/dev/null | grep -q idle && break; sleep 1; done
sinfo -h -o %t | grep -q idle || skip_or_fail "the node did not come up: $(tail -3 "$W/logs/slurmctld.log")"
say "cluster up on $HOST:$PORT"

# A scene of 40 maps; the reference is a single-machine batch of the same scene.
"$ROOT/target/debug/examples/make_scene" "$W/scene" 40 384 >/dev/null
cp -r "$W/scene" "$W/reference"
"$BIN" batch "$W/reference/scene.toml" -q
SCENE=$W/scene/scene.toml
REPORTS=$W/scene/reports

# Waits for every job of the cluster to leave the queue, at most $1 seconds.
wait_idle() {
  for _ in $(seq "$1"); do [ -z "$(squeue -h)" ] && return 0; sleep 1; done
  fail "jobs still queued after $1 s: $(squeue)"
}
submit() { sbatch --parsable --array="$1" --chdir="$W" --output="$W/logs/task-%A_%a.log" \
  --export=ALL,SCENE="$SCENE",REPORTS="$REPORTS",BUMPBAKE="$BIN",SLURM_CONF="$SLURM_CONF" \
  "$ROOT/contrib/slurm/bake-scene.sbatch"; }
compare() {
  for f in "$W"/reference/out/*; do
    cmp -s "$f" "$W/scene/out/$(basename "$f")" || fail "$(basename "$f") differs from the single-machine bake"
  done
  [ "$(ls "$W/scene/out" | wc -l)" = "$(ls "$W/reference/out" | wc -l)" ] || fail "output counts differ"
}

# 1. The whole array: outputs byte-identical to the single-machine batch, the merged report whole.
submit 0-3 >/dev/null
wait_idle 180
compare
"$BIN" batch "$SCENE" --merge-reports "$REPORTS" --json "$W/merged1.json" -q || fail "the merged report is not whole"
[ "$(grep -c '"status": "baked"' "$W/merged1.json")" = 40 ] || fail "the merged report does not list 40 baked jobs"
say "array of 4: 40 outputs identical to the single-machine batch; merged report lists each job once"

# 2. A second submission bakes nothing.
rm -f "$REPORTS"/*.json
submit 0-3 >/dev/null
wait_idle 120
"$BIN" batch "$SCENE" --merge-reports "$REPORTS" --json "$W/merged2.json" -q || fail "second merge"
[ "$(grep -c '"status": "skipped"' "$W/merged2.json")" = 40 ] || fail "the second submission baked something"
say "re-submission: all 40 skipped"

# 3. One task cancelled mid-run leaves no partial file; re-submitting that index completes it.
rm -rf "$W/scene/out" "$REPORTS"
JOB=$(submit 0-3)
for _ in $(seq 600); do
  n=$(ls "$W/scene/out" 2>/dev/null | grep -c . || true)
  [ "$n" -ge 4 ] && break
  sleep 0.05
done
scancel "${JOB}_2"
wait_idle 120
if find "$W/scene/out" -name '*.bumpbake-tmp' | grep -q .; then fail "a cancelled task left a temporary file"; fi
for f in "$W"/scene/out/*.exr; do
  "$BIN" preview "$f" -o "$W/check.png" 2>/dev/null || fail "$(basename "$f") is damaged"
done
if "$BIN" batch "$SCENE" --merge-reports "$REPORTS" -q 2>/dev/null; then
  say "note: task 2 had finished before the cancel reached it"
fi
submit 2 >/dev/null
wait_idle 120
compare
say "cancelled task: no partial file; its re-submission completed the scene"
say "passed"
