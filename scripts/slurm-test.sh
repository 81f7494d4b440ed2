#!/usr/bin/env bash
# A real Slurm test of `dycurv batch slurm`: starts a single-node Slurm cluster on this
# machine (Debian's slurm-wlm and munge; this host as controller and compute node, on the
# loopback address, no cgroups), plans a small batch, submits it with
# `dycurv batch slurm --submit` (a job array of shards and a merge job after it), waits for
# both (bounded), and checks the merged tables against a local `dycurv batch` of the same
# cases. The daemons are stopped on exit, whatever happens (trap), by their process ids.
#
# Needs root (it installs the packages if missing, after apt-get update, and runs slurmd);
# without root it prints why it skips and exits 0. Uses the dycurv binary $DYCURV, else builds
# the test profile's (target/debug/dycurv, as `cargo test` does).
# Prints one line: "slurm test: ok ..." or "slurm test: skipped: ...".
#
# For a measurement, SLURM_TEST_VARY (extra `--vary` arguments, e.g. 100 x 100 values for
# 10 000 cases), SLURM_TEST_SHARDS (default 3) and SLURM_TEST_TIMEOUT (s, default 180, counted after the install and the build) change
# the plan; the line then gives the wall times of the local batch, the planning and the Slurm
# run (submission to the merge job's end) of the same cases.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

if [ "$(id -u)" -ne 0 ]; then
    echo "slurm test: skipped: not root (it installs slurm-wlm and munge and runs slurmd)"
    exit 0
fi
shards="${SLURM_TEST_SHARDS:-3}"

if ! command -v slurmctld >/dev/null 2>&1 || ! command -v slurmd >/dev/null 2>&1 \
    || ! command -v sbatch >/dev/null 2>&1 || ! command -v munged >/dev/null 2>&1; then
    echo "installing slurm-wlm and munge ..." >&2
    # no daemon is started by the packages' scripts here (policy-rc.d 101): this script starts
    # its own, with its own configuration, and stops them
    policy=/usr/sbin/policy-rc.d
    own_policy=0
    if [ ! -e "$policy" ]; then
        printf '#!/bin/sh\nexit 101\n' >"$policy"
        chmod +x "$policy"
        own_policy=1
    fi
    log="$(mktemp)"
    if ! { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq \
        --no-install-recommends slurmctld slurmd slurm-client munge; } >"$log" 2>&1 </dev/null; then
        cat "$log" >&2
        [ "$own_policy" = 1 ] && rm -f "$policy"
        echo "slurm test: FAILED: apt-get could not install slurm-wlm and munge" >&2
        exit 1
    fi
    rm -f "$log"
    [ "$own_policy" = 1 ] && rm -f "$policy"
fi

if [ -z "${DYCURV:-}" ]; then
    # with the examples, so that the dev-dependencies' features are those of `cargo test`
    # and its build is reused rather than redone
    cargo build --quiet --profile test --bin dycurv --examples
    DYCURV="${CARGO_TARGET_DIR:-$PWD/target}/debug/dycurv"
fi
# the time limit counts from here: the package install and the build above take what they take
deadline=$((SECONDS + ${SLURM_TEST_TIMEOUT:-180}))

T="$(mktemp -d /tmp/dycurv-slurm-test.XXXXXX)"
pids=()
stop_daemons() {
    local pid f
    for f in "$T/slurmd.pid" "$T/slurmctld.pid" "$T/munged.pid"; do
        [ -s "$f" ] && pids+=("$(cat "$f")")
    done
    for pid in "${pids[@]}"; do
        kill "$pid" 2>/dev/null || true
    done
    for pid in "${pids[@]}"; do
        for _ in $(seq 50); do
            kill -0 "$pid" 2>/dev/null || break
            sleep 0.1
        done
        kill -9 "$pid" 2>/dev/null || true
    done
    rm -rf "$T"
}
trap stop_daemons EXIT

fail() {
    echo "slurm test: FAILED: $*" >&2
    for f in "$T"/*.log "$T"/plan/slurm-logs/*; do
        [ -f "$f" ] && { echo "--- $f" >&2; tail -n 20 "$f" >&2; }
    done
    exit 1
}

# munge: its own key, socket, pid and log files under $T
mkdir -p "$T/munge" "$T/state" "$T/spool"
dd if=/dev/urandom of="$T/munge/munge.key" bs=1024 count=1 status=none
chmod 700 "$T/munge"
chmod 400 "$T/munge/munge.key"
munged --force --key-file="$T/munge/munge.key" --socket="$T/munge/munge.socket" \
    --pid-file="$T/munged.pid" --log-file="$T/munged.log" --seed-file="$T/munge/seed" \
    || fail "munged did not start"

host="$(hostname -s)"
cpus="$(nproc)"
mem="$(free -m | awk '/^Mem:/ {print int($2 * 0.9)}')"
cat >"$T/slurm.conf" <<EOF
ClusterName=dycurvtest
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=16817
SlurmdPort=16818
AuthType=auth/munge
AuthInfo=socket=$T/munge/munge.socket
CredType=cred/munge
SlurmUser=root
SlurmdUser=root
StateSaveLocation=$T/state
SlurmdSpoolDir=$T/spool
SlurmctldPidFile=$T/slurmctld.pid
SlurmdPidFile=$T/slurmd.pid
SlurmctldLogFile=$T/slurmctld.log
SlurmdLogFile=$T/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
MpiDefault=none
ReturnToService=2
MinJobAge=600
KillWait=5
SlurmctldTimeout=30
SlurmdTimeout=30
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF="$T/slurm.conf"
slurmctld -f "$SLURM_CONF" -c || fail "slurmctld did not start"
slurmd -f "$SLURM_CONF" || fail "slurmd did not start"
until sinfo -h -N -o '%T' 2>/dev/null | grep -qE '^idle'; do
    [ "$SECONDS" -lt "$deadline" ] || fail "the node did not become idle"
    sleep 0.5
done

# the plan: 2 scenarios x 5 short runs, summary only
# shellcheck disable=SC2206  # SLURM_TEST_VARY is split into words on purpose
batch_args=(models/conventional-new-aar.ron
    --scenarios models/scenarios/curve-entry-10deg.ron,models/scenarios/curve-entry-5deg.ron
    --vary scenario.duration=0.2,0.3,0.4,0.5,0.6 --vary scenario.steady_window=0.1
    ${SLURM_TEST_VARY:-} --summary-only)
now() { date +%s.%N; }
t0="$(now)"
"$DYCURV" batch "${batch_args[@]}" --out "$T/local" >/dev/null 2>"$T/local.log" \
    || fail "the local batch failed"
t1="$(now)"
"$DYCURV" batch "${batch_args[@]}" --plan-only --out "$T/plan" >/dev/null 2>"$T/plan.log" \
    || fail "planning failed"
t2="$(now)"
CI=true "$DYCURV" batch slurm "$T/plan" --shards "$shards" --cpus-per-task 1 --time 00:30:00 \
    --partition test --submit >"$T/submit.log" 2>&1 || fail "dycurv batch slurm --submit: $(cat "$T/submit.log")"
array="$(awk '/^array job/ {print $3}' "$T/submit.log")"
merge="$(awk '/^merge job/ {print $3}' "$T/submit.log")"
[ -n "$array" ] && [ -n "$merge" ] || fail "no job ids in: $(cat "$T/submit.log")"
grep -q "afterany:" <(scontrol show job "$merge") || fail "the merge job does not depend on the array"

state() { scontrol show job "$1" 2>/dev/null | grep -oE 'JobState=[A-Z_]+' | head -n 1 | cut -d= -f2; }
until [ "$(state "$merge")" = COMPLETED ]; do
    case "$(state "$merge")" in
        FAILED | CANCELLED | TIMEOUT | NODE_FAIL | OUT_OF_MEMORY) fail "the merge job ended $(state "$merge")" ;;
    esac
    [ "$SECONDS" -lt "$deadline" ] || fail "the jobs did not finish in time (merge: $(state "$merge"))"
    sleep 0.2
done
t3="$(now)"
tasks="$(scontrol show job "$array" | grep -c 'JobState=COMPLETED' || true)"
[ "$tasks" = "$shards" ] || fail "$tasks of $shards array tasks completed"

# the merged tables equal the local batch's, apart from the wall times
for f in batch.md; do
    cmp -s "$T/plan/$f" "$T/local/$f" || fail "$f differs from the local batch's"
done
diff <(grep -v '"wall_time_s"' "$T/plan/batch.json") <(grep -v '"wall_time_s"' "$T/local/batch.json") \
    >/dev/null || fail "batch.json differs from the local batch's"
[ -f "$T/plan/manifest.json" ] && [ ! -e "$T/plan/INCOMPLETE" ] || fail "the merged folder is not complete"
cases="$(grep -c '"folder"' "$T/plan/batch.json")"
times="$(awk -v a="$t0" -v b="$t1" -v c="$t2" -v d="$t3" 'BEGIN {
    printf "local batch %.2f s, plan %.2f s, Slurm array and merge %.2f s", b - a, c - b, d - c }')"
echo "slurm test: ok: $cases cases in a $shards-task array and a merge job after it (jobs $array, $merge) equal a local batch ($times), in $SECONDS s"
