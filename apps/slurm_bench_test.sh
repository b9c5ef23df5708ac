#!/usr/bin/env bash
# ctest slurm.bench: `gvio bench --executor slurm` on a real one-node Slurm cluster started
# here (munged, slurmctld, slurmd on localhost with a generated slurm.conf, all in a temporary
# folder, stopped at the end). No mocked sbatch. Checks:
#   1. the suite's sequences are simulated by a Slurm job (the cache starts empty) and the
#      tables equal those of `--executor local` on the same runs (byte for byte);
#   2. a task cancelled mid-run (scancel) is a failure with its Slurm state in the tables, and
#      `--resume` resubmits only that task and completes the tables.
# Exit 77 (skipped) only where Slurm or munge is not installed or the daemons do not start.
# Usage: slurm_bench_test.sh GVIO_EXE WORK_DIR
set -uo pipefail
GVIO=$1
WORK=$2
export PATH="$PATH:/usr/sbin:/sbin"
skip() { echo "SKIP: $*"; exit 77; }
fail() { echo "FAIL: $*"; exit 1; }

for t in munged slurmctld slurmd sbatch squeue scontrol scancel sinfo; do
  command -v "$t" >/dev/null 2>&1 ||
    skip "$t is not installed (scripts/setup.sh installs slurm-wlm and munge; GVIO_WITH_SLURM=0 skips them)"
done

rm -rf "$WORK"
mkdir -p "$WORK"
WORK=$(cd "$WORK" && pwd)
D=$WORK/cluster
mkdir -p "$D/state" "$D/spool"
chmod 700 "$D"

cleanup() {
  for p in slurmd slurmctld munged; do
    [ -f "$D/$p.pid" ] && kill "$(cat "$D/$p.pid")" 2>/dev/null
  done
  sleep 1
  for p in slurmd slurmctld munged; do
    [ -f "$D/$p.pid" ] && kill -9 "$(cat "$D/$p.pid")" 2>/dev/null
  done
}
trap cleanup EXIT

showlogs() {
  for f in "$D"/*.log; do echo "--- $f"; tail -n 20 "$f"; done
}

# munge: a fresh key and a private socket (no system munged needed).
dd if=/dev/urandom of="$D/munge.key" bs=1024 count=1 2>/dev/null
chmod 600 "$D/munge.key"
munged --force --socket="$D/munge.sock" --key-file="$D/munge.key" --pid-file="$D/munged.pid" \
  --log-file="$D/munged.log" --seed-file="$D/munge.seed" ||
  { showlogs; skip "munged does not start"; }

HOST=$(hostname -s)
CPUS=$(nproc)
MEM_MB=$(awk '/MemTotal/ {print int($2 / 1024 * 0.8)}' /proc/meminfo)
PORT=$((20000 + RANDOM % 20000))
USER_NAME=$(id -un)
cat >"$D/slurm.conf" <<EOF
ClusterName=gviotest
SlurmctldHost=$HOST(127.0.0.1)
SlurmUser=$USER_NAME
AuthType=auth/munge
AuthInfo=socket=$D/munge.sock
SlurmctldPort=$PORT
SlurmdPort=$((PORT + 1))
StateSaveLocation=$D/state
SlurmdSpoolDir=$D/spool
SlurmctldPidFile=$D/slurmctld.pid
SlurmdPidFile=$D/slurmd.pid
SlurmctldLogFile=$D/slurmctld.log
SlurmdLogFile=$D/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
MpiDefault=none
ReturnToService=2
MinJobAge=3600
KillWait=5
SlurmdTimeout=60
NodeName=$HOST NodeAddr=127.0.0.1 CPUs=$CPUS RealMemory=$MEM_MB State=UNKNOWN
PartitionName=gviotest Nodes=$HOST Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF=$D/slurm.conf
slurmctld -c -f "$D/slurm.conf" || { showlogs; skip "slurmctld does not start"; }
slurmd -f "$D/slurm.conf" || { showlogs; skip "slurmd does not start"; }
ok=0
for _ in $(seq 1 60); do
  if sinfo -h -o %T 2>/dev/null | grep -qE '^(idle|mixed|allocated)'; then ok=1; break; fi
  sleep 1
done
[ $ok = 1 ] || { sinfo 2>&1; showlogs; skip "the Slurm node does not come up"; }
echo "cluster up: $HOST, $CPUS CPUs, port $PORT"

# Two short simulated sequences x two configurations.
cat >"$WORK/suite.yaml" <<'EOF'
name: slurm-test
description: two short sequences for the Slurm executor's test
configs:
  - "default"
  - "s-klt:frontend.stereo.matcher=klt"
sequences:
  - {name: room-a, half: tune, sim: "--seed 41 --duration 6"}
  - {name: street-b, half: test, sim: "--seed 42 --duration 6 --scene street"}
EOF
export GVIO_CACHE_DIR=$WORK/cache
export GVIO_SLURM_POLL_S=0.5
# The solver's wall-clock bound (backend.solver.max_time_s, a safety limit) is the one thing
# that makes a run depend on the machine's load (docs/pipeline.md, "Determinism"): under
# `ctest -j` a solve can reach it in one executor and not in the other. Like the unit tests,
# bound the solver by iterations only.
BENCH=("$GVIO" bench --suite "$WORK/suite.yaml" --set backend.solver.max_time_s=1000)
SLURM_FLAGS=(--executor slurm --cpus-per-task 1 --mem 1500 --time 20 --sbatch-arg=--comment=gvio-test)

# 1. Slurm first: the cache is empty, so a job simulates the sequences.
"${BENCH[@]}" "${SLURM_FLAGS[@]}" --out "$WORK/slurm" >"$WORK/slurm.log" 2>&1
rc=$?
cat "$WORK/slurm.log"
[ $rc = 0 ] || { showlogs; tail -n 30 "$WORK"/slurm/slurm/logs/*; fail "slurm bench exited $rc"; }
grep -q "simulates 2 suite sequences" "$WORK/slurm.log" || fail "no simulation job was submitted"
ls "$WORK"/slurm/slurm/logs/sim_0.out "$WORK"/slurm/slurm/logs/sim_1.out >/dev/null ||
  fail "the simulation job left no logs"
[ -f "$WORK/cache/suite-slurm-test/room-a/suite_args.txt" ] && [ -f "$WORK/cache/suite-slurm-test/street-b/suite_args.txt" ] ||
  fail "the simulation job did not fill the cache"
[ "$(ls "$WORK"/slurm/slurm/logs/run_*.out | wc -l)" = 4 ] || fail "expected 4 run tasks"

# 2. The same runs locally.
"${BENCH[@]}" --out "$WORK/local" >"$WORK/local.log" 2>&1 || { cat "$WORK/local.log"; fail "local bench failed"; }

same_tables() {  # DIR_A DIR_B
  for f in table.md table.csv table1.md table2.md; do
    cmp -s "$1/$f" "$2/$f" || { diff "$1/$f" "$2/$f"; return 1; }
  done
  # runs.csv: everything but the timings (fps, wall_s) equal.
  diff <(cut -d, -f1-8,11 "$1/runs.csv") <(cut -d, -f1-8,11 "$2/runs.csv") || return 1
  return 0
}
same_tables "$WORK/local" "$WORK/slurm" || fail "slurm tables differ from local ones"
grep -q "| default |" "$WORK/slurm/table.md" || fail "table.md lacks the default row"
[ "$(grep -c ',COMPLETED$' "$WORK/slurm/runs.csv")" = 4 ] || fail "runs.csv: expected 4 COMPLETED runs"
echo "tables equal: local and slurm"

# 3. A task cancelled mid-run, then --resume.
"${BENCH[@]}" "${SLURM_FLAGS[@]}" --max-parallel 1 --out "$WORK/cancel" --no-wait >"$WORK/cancel.log" 2>&1 ||
  { cat "$WORK/cancel.log"; fail "--no-wait submission failed"; }
cat "$WORK/cancel.log"
RUNJOB=$(sed -n 's/.*runs (job \([0-9]*\)).*/\1/p' "$WORK/cancel.log")
MERGEJOB=$(sed -n 's/.*merge (job \([0-9]*\)).*/\1/p' "$WORK/cancel.log")
[ -n "$RUNJOB" ] && [ -n "$MERGEJOB" ] || fail "no job ids printed"
victim=""
for _ in $(seq 1 600); do
  victim=$(squeue -h -r -j "$RUNJOB" -t RUNNING -o %K 2>/dev/null | head -n 1)
  [ -n "$victim" ] && break
  sleep 0.2
done
[ -n "$victim" ] || fail "no task of job $RUNJOB was seen running"
sleep 1
scancel "${RUNJOB}_${victim}" || fail "scancel failed"
echo "cancelled task $victim of job $RUNJOB"
for _ in $(seq 1 600); do
  [ -f "$WORK/cancel/slurm/merged.json" ] && break
  sleep 0.5
done
[ -f "$WORK/cancel/slurm/merged.json" ] || { showlogs; fail "the merge job did not finish"; }
sleep 1
echo "--- tables after scancel:"; cat "$WORK/cancel/table.md"; grep CANCELLED "$WORK/cancel/runs.csv"
grep -q ",CANCELLED$" "$WORK/cancel/runs.csv" || { cat "$WORK/cancel/runs.csv"; fail "the cancelled task is not in runs.csv as CANCELLED"; }
grep -q "No result (counted as failures):.*run 0: CANCELLED" "$WORK/cancel/table.md" ||
  { cat "$WORK/cancel/table.md"; fail "table.md does not name the cancelled run"; }
grep -q '\*\|X' <(sed -n '3,4p' "$WORK/cancel/table.md") || fail "the cancelled run is not a failure in its cell"
if same_tables "$WORK/local" "$WORK/cancel" >/dev/null; then fail "a cancelled run left the tables unchanged"; fi
"${BENCH[@]}" "${SLURM_FLAGS[@]}" --out "$WORK/cancel" --resume >"$WORK/resume.log" 2>&1
rc=$?
cat "$WORK/resume.log"
[ $rc = 0 ] || fail "--resume exited $rc"
grep -q "1 of 4 runs" "$WORK/resume.log" || fail "--resume did not resubmit exactly the cancelled task"
same_tables "$WORK/local" "$WORK/cancel" || fail "after --resume the tables differ from local ones"
echo "PASS"
