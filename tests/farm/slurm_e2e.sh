#!/usr/bin/env bash
# End-to-end test of limner on a real batch scheduler: installs Slurm and MUNGE from
# Debian's packages, starts a one-node cluster here (munged, slurmctld, slurmd; no
# cgroups), and runs deploy/slurm/render.sbatch as array jobs:
#
#   1. a 4-task array renders a 48-frame animation; every task must be COMPLETED,
#      `limner assemble --check` must say OK, and the 48 frames must be byte-identical to
#      the same range rendered in one process;
#   2. a second 4-task array at 1280x960 (slower frames), one task cancelled mid-run (Slurm sends it
#      SIGTERM, like a preemption): assemble reports its frames missing; re-submitting
#      that one shard must render only the missing frames, leave the others untouched,
#      and assemble --check must then say OK.
#
# Usage: tests/farm/slurm_e2e.sh [LIMNER_BINARY]   (run as root; .ci/run calls it)
# Default binary: $CARGO_TARGET_DIR/debug/limner, else target/debug/limner (the one
# `cargo test --workspace` built). Skips (exit 0) only when apt cannot provide slurm-wlm.
# Daemons are stopped by their pids and the temporary directory removed on exit.
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
log() { printf '[slurm-e2e] %s\n' "$*"; }
fail() { printf '[slurm-e2e] FAIL: %s\n' "$*" >&2; exit 1; }
trap 'printf "[slurm-e2e] FAIL: line %s: %s\n" "$LINENO" "$BASH_COMMAND" >&2' ERR

LIMNER="${1:-}"
if [[ -z "$LIMNER" ]]; then
    for candidate in "${CARGO_TARGET_DIR:-$ROOT/target}/debug/limner" "$ROOT/target/debug/limner" \
        "${CARGO_TARGET_DIR:-$ROOT/target}/release/limner"; do
        if [[ -x "$candidate" ]]; then LIMNER="$candidate"; break; fi
    done
fi
[[ -n "$LIMNER" && -x "$LIMNER" ]] || fail "no limner binary (build it: cargo build), or pass its path"
LIMNER="$(cd "$(dirname "$LIMNER")" && pwd)/$(basename "$LIMNER")"

# --- Slurm and MUNGE from Debian's packages ---------------------------------------------
if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null || ! command -v munged >/dev/null; then
    [[ "$(id -u)" == 0 ]] || fail "slurm-wlm and munge are not installed, and installing them needs root"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    if ! apt-cache show slurm-wlm >/dev/null 2>&1; then
        log "SKIP: apt cannot provide slurm-wlm here"
        exit 0
    fi
    apt-get install -y -qq slurm-wlm munge >/dev/null
fi
[[ "$(id -u)" == 0 ]] || fail "the cluster runs its daemons as root (SlurmUser=root): run as root"
log "slurm $(slurmctld -V | awk '{print $2}'), munge $(munged -V 2>&1 | awk '{print $1}' | head -1)"

# --- A one-node cluster in a temporary directory ----------------------------------------
T="$(mktemp -d /tmp/limner-slurm.XXXXXX)"
chmod 755 "$T"
PIDS=()
JOBS=()
cleanup() {
    local rc=$?
    set +e
    for job in "${JOBS[@]}"; do scancel "$job" 2>/dev/null; done
    # Give cancelled steps a moment, then stop the daemons, newest first, by pid.
    for _ in $(seq 50); do
        [[ -z "$(squeue -h 2>/dev/null)" ]] && break
        sleep 0.1
    done
    for ((i = ${#PIDS[@]} - 1; i >= 0; i--)); do
        kill "${PIDS[i]}" 2>/dev/null
    done
    for pid in "${PIDS[@]}"; do
        for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
        kill -9 "$pid" 2>/dev/null
    done
    if [[ $rc != 0 ]]; then
        for f in "$T"/log/*.log "$T"/munge/munged.log; do
            [[ -f "$f" ]] && { echo "--- $f (last lines)"; tail -n 25 "$f"; }
        done
    fi
    rm -rf "$T"
    exit $rc
}
trap cleanup EXIT

mkdir -p "$T"/munge "$T"/state "$T"/spool "$T"/log "$T"/jobs
# A fresh MUNGE key, owned by root like the daemon.
dd if=/dev/urandom of="$T/munge/munge.key" bs=1024 count=1 status=none
chmod 700 "$T/munge"
chmod 400 "$T/munge/munge.key"
MUNGE_SOCKET="$T/munge/munge.socket.2"
munged --foreground --force --key-file="$T/munge/munge.key" --socket="$MUNGE_SOCKET" \
    --pid-file="$T/munge/munged.pid" --log-file="$T/munge/munged.log" \
    --seed-file="$T/munge/munged.seed" >"$T/munge/munged.out" 2>&1 &
PIDS+=($!)
for _ in $(seq 100); do [[ -S "$MUNGE_SOCKET" ]] && break; sleep 0.1; done
[[ -S "$MUNGE_SOCKET" ]] || fail "munged did not create its socket"
munge --socket="$MUNGE_SOCKET" -n | unmunge --socket="$MUNGE_SOCKET" >/dev/null || fail "munge round trip"

# Two free TCP ports for slurmctld and slurmd.
port_free() { ! (exec 3<>"/dev/tcp/127.0.0.1/$1") 2>/dev/null; }
CTLD_PORT=""; SLURMD_PORT=""
for p in $(seq 26817 2 26999); do
    if port_free "$p" && port_free $((p + 1)); then CTLD_PORT=$p; SLURMD_PORT=$((p + 1)); break; fi
done
[[ -n "$CTLD_PORT" ]] || fail "no free ports"

NODE="$(hostname -s)"
CPUS="$(nproc)"
export SLURM_CONF="$T/slurm.conf"
cat >"$SLURM_CONF" <<CONF
ClusterName=limner-e2e
SlurmctldHost=$NODE(127.0.0.1)
SlurmctldPort=$CTLD_PORT
SlurmdPort=$SLURMD_PORT
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$MUNGE_SOCKET
StateSaveLocation=$T/state
SlurmdSpoolDir=$T/spool
SlurmctldPidFile=$T/slurmctld.pid
SlurmdPidFile=$T/slurmd.pid
SlurmctldLogFile=$T/log/slurmctld.log
SlurmdLogFile=$T/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
MpiDefault=none
ReturnToService=2
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/filetxt
JobCompLoc=$T/log/jobcomp.txt
MinJobAge=600
KillWait=5
SlurmctldTimeout=30
SlurmdTimeout=30
InactiveLimit=0
NodeName=$NODE NodeAddr=127.0.0.1 CPUs=$CPUS State=UNKNOWN
PartitionName=e2e Nodes=$NODE Default=YES MaxTime=INFINITE State=UP
CONF

slurmctld -D -i -f "$SLURM_CONF" >"$T/log/slurmctld.out" 2>&1 &
PIDS+=($!)
slurmd -D -f "$SLURM_CONF" -N "$NODE" >"$T/log/slurmd.out" 2>&1 &
PIDS+=($!)
for _ in $(seq 300); do
    state="$(sinfo -h -n "$NODE" -o '%t' 2>/dev/null || true)"
    [[ "$state" == idle* ]] && break
    sleep 0.2
done
[[ "${state:-}" == idle* ]] || fail "the node did not become idle (state: ${state:-none})"
log "cluster up: node $NODE ($CPUS CPUs), slurmctld pid ${PIDS[1]}, slurmd pid ${PIDS[2]}, munged pid ${PIDS[0]}"

# --- Helpers ----------------------------------------------------------------------------
# submit OUTDIR SBATCH-OPTIONS... -- RENDER-ARGS...: prints the job id.
submit() {
    local out="$1"; shift
    local opts=()
    while [[ "$1" != "--" ]]; do opts+=("$1"); shift; done
    shift
    LIMNER="$LIMNER" sbatch --parsable --chdir="$T/jobs" --output="$T/jobs/%A_%a.out" \
        "${opts[@]}" "$ROOT/deploy/slurm/render.sbatch" "$@" -o "$out/" | cut -d';' -f1
}
# wait_job JOB [SECONDS]: until no task of the job is pending or running.
wait_job() {
    local job="$1" limit="${2:-300}" start=$SECONDS
    while [[ -n "$(squeue -h -j "$job" 2>/dev/null)" ]]; do
        (( SECONDS - start < limit )) || fail "job $job still running after ${limit}s"
        sleep 0.5
    done
}
# states JOB: "task=STATE" for every array task, in task order.
states() {
    scontrol -o show job "$1" |
        sed -n 's/.* ArrayTaskId=\([0-9]*\) .* JobState=\([A-Z_]*\) .*/\1=\2/p' | sort -n | tr '\n' ' '
}
frame_count() { find "$1" -maxdepth 1 -name 'frame_*.png' | wc -l; }

SCENE=(--scene spinning_cube --frames 0..48 --fps 24)

# --- 1. A 4-task array renders 48 frames ---------------------------------------------------
OUT1="$T/out1"
JOB1="$(submit "$OUT1" --array=0-3 -- "${SCENE[@]}" --size 160x120)"
JOBS+=("$JOB1")
log "submitted job $JOB1: sbatch --array=0-3 deploy/slurm/render.sbatch ${SCENE[*]} --size 160x120 -o out1/"
wait_job "$JOB1"
STATES1="$(states "$JOB1")"
log "job $JOB1 tasks: $STATES1"
[[ "$STATES1" == "0=COMPLETED 1=COMPLETED 2=COMPLETED 3=COMPLETED " ]] || {
    cat "$T"/jobs/"${JOB1}"_*.out >&2; fail "not every task completed"; }
for i in 0 1 2 3; do log "  task $i: $(grep '^shard' "$T/jobs/${JOB1}_$i.out")"; done
N1="$(frame_count "$OUT1")"
log "frames in out1: $N1"
[[ "$N1" == 48 ]] || fail "expected 48 frames, found $N1"
VERDICT1="$("$LIMNER" assemble "$OUT1" --check --sample 6 -o "$T/anim.gif")" || {
    echo "$VERDICT1" >&2; fail "assemble --check failed"; }
echo "$VERDICT1" | sed 's/^/[slurm-e2e]   /'
grep -q '^verdict: OK (48 of 48 frames present' <<<"$VERDICT1" || fail "no OK verdict"
"$LIMNER" render "${SCENE[@]}" --size 160x120 -o "$T/single/" >/dev/null
for f in "$T"/single/frame_*.png; do
    cmp -s "$f" "$OUT1/$(basename "$f")" || fail "$(basename "$f") differs from the one-process render"
done
log "all $(frame_count "$T/single") farm frames are byte-identical to a one-process render"

# --- 2. A task cancelled mid-run, then only its shard re-submitted with --resume ----------
OUT2="$T/out2"
BIG=(--size 1280x960)
JOB2="$(submit "$OUT2" --array=0-3 -- "${SCENE[@]}" "${BIG[@]}")"
JOBS+=("$JOB2")
log "submitted job $JOB2: the same 48 frames at 1280x960"
# Shard 1 renders frames 12..23: cancel its task once two of them are written.
for _ in $(seq 1200); do
    [[ -f "$OUT2/frame_000013.png" ]] && break
    [[ -z "$(squeue -h -j "${JOB2}_1" 2>/dev/null)" ]] && break
    sleep 0.1
done
[[ -n "$(squeue -h -t RUNNING -j "${JOB2}_1" 2>/dev/null)" ]] ||
    fail "task ${JOB2}_1 was not running when it was to be cancelled"
scancel "${JOB2}_1"
log "cancelled task ${JOB2}_1 mid-run (SIGTERM, as a preemption would)"
wait_job "$JOB2"
log "  task 1 log: $(grep -h 'CANCELLED' "$T/jobs/${JOB2}_1.out" | head -1)"
STATES2="$(states "$JOB2")"
log "job $JOB2 tasks: $STATES2"
[[ "$STATES2" == "0=COMPLETED 1=CANCELLED 2=COMPLETED 3=COMPLETED " ]] || fail "unexpected task states"
HAVE="$(find "$OUT2" -maxdepth 1 -name 'frame_0000[12][0-9].png' |
    awk -F'frame_' '{n = substr($2, 1, 6) + 0; if (n >= 12 && n < 24) print}' | sort)"
KEPT="$(wc -l <<<"$HAVE" | tr -d ' ')"
[[ -z "$HAVE" ]] && KEPT=0
MISSING=$((12 - KEPT))
N2="$(frame_count "$OUT2")"
log "frames in out2 after the cancel: $N2 (shard 1 has $KEPT of its 12)"
(( MISSING > 0 )) || fail "the cancelled task had finished its shard"
if "$LIMNER" assemble "$OUT2" >"$T/assemble2.txt" 2>&1; then
    fail "assemble accepted an incomplete directory"
fi
log "limner assemble out2 (expected to fail):"
grep -E '^(missing frames|verdict)' "$T/assemble2.txt" | sed 's/^/[slurm-e2e]   /'
# Partial files are never frames: every frame_*.png decodes (assemble checked them).
grep -q '^mismatched' "$T/assemble2.txt" && fail "a frame file is incomplete or corrupt"
# Inodes and modification times of shard 1's frames that survived.
BEFORE="$(for f in $HAVE; do stat -c '%n %i %Y' "$f"; done)"

JOB3="$(LIMNER_SHARDS=4 submit "$OUT2" --array=1 -- "${SCENE[@]}" "${BIG[@]}")"
JOBS+=("$JOB3")
log "re-submitted shard 1 only: job $JOB3 (LIMNER_SHARDS=4 sbatch --array=1 ...)"
wait_job "$JOB3"
STATES3="$(states "$JOB3")"
log "job $JOB3 tasks: $STATES3"
[[ "$STATES3" == "1=COMPLETED " ]] || { cat "$T/jobs/${JOB3}_1.out" >&2; fail "the re-submitted task did not complete"; }
LINE="$(grep '^shard' "$T/jobs/${JOB3}_1.out")"
log "  task 1: $LINE"
[[ "$LINE" == *"frames 12..24 of 0..48: $MISSING rendered, $KEPT reused"* ]] ||
    fail "expected $MISSING rendered and $KEPT reused"
AFTER="$(for f in $HAVE; do stat -c '%n %i %Y' "$f"; done)"
[[ "$BEFORE" == "$AFTER" ]] || fail "frames kept by --resume were rewritten"
log "--resume rendered only the $MISSING missing frames; the $KEPT kept files are untouched (same inodes)"
N3="$(frame_count "$OUT2")"
log "frames in out2: $N3"
VERDICT2="$("$LIMNER" assemble "$OUT2" --check --sample 4)" || { echo "$VERDICT2" >&2; fail "assemble --check failed"; }
echo "$VERDICT2" | sed 's/^/[slurm-e2e]   /'
grep -q '^verdict: OK (48 of 48 frames present' <<<"$VERDICT2" || fail "no OK verdict"
log "jobcomp records: $(wc -l <"$T/log/jobcomp.txt") task completions"
log "PASS"
