#!/bin/bash
# The README's SLURM recipe ("Ensembles and clusters"), run for real on a one-node cluster
# on this machine (Debian's slurm-wlm and munge; slurmctld and slurmd on localhost):
#   1. an array of 4 seeds of scenes/small.ron through runs.sbatch, then one `figures` job
#      after it (afterok), and checks that the runs and the figures are complete;
#   2. --resume: a task of small-long.ron (a 20 s run) stopped after a checkpoint of its
#      withdrawal, once by scancel and then scontrol requeue, once by scontrol requeue while
#      it runs, must resume from that checkpoint and end byte-identical to an uninterrupted
#      run of the same seed; the figures job after each must run.
# Then it stops what it started. Run as root from anywhere: bash benchmarks/slurm/run.sh
# Its output goes to output/slurm/<UTC time>/ (git-ignored), the record to record.txt there.
set -euo pipefail

repo=$(cd "$(dirname "$0")/../.." && pwd)
work=$repo/output/slurm/$(date -u +%Y%m%dT%H%M%SZ)
state=$work/state # slurm's state, spool, logs and pid files: nothing of it goes to /etc
mkdir -p "$state"
record=$work/record.txt
t0=$(date +%s.%N)

say() { echo "[$(date -u +%T)] $*" | tee -a "$work/log.txt" >&2; }
die() {
    say "FAIL: $*"
    exit 1
}
phase_start=$t0
phase() { # closes the phase begun before: its name and its wall time go into the record
    local now
    now=$(date +%s.%N)
    awk -v a="$phase_start" -v b="$now" -v n="$1" 'BEGIN { printf "%-52s %7.1f s\n", n, b - a }' |
        tee -a "$record" >&2
    phase_start=$now
}
# until CMD succeeds, at most $1 s (every wait is bounded: a stuck job fails the script)
wait_for() {
    local limit=$1 what=$2
    shift 2
    local end=$(($(date +%s) + limit))
    until "$@"; do
        (($(date +%s) < end)) || die "timed out after ${limit} s waiting for $what"
        sleep 0.5
    done
}

[[ $(id -u) == 0 ]] || die "run as root: it installs packages and starts munged and slurmd"

# --- install ---------------------------------------------------------------------------
if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null ||
    ! command -v munged >/dev/null || ! command -v sbatch >/dev/null; then
    say "installing slurm-wlm and munge"
    apt-get update -qq
    # policy-rc.d (if any) or the missing systemd keeps the packages from starting daemons
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurm-wlm munge >"$work/apt.log"
fi
say "slurm-wlm $(dpkg-query -W -f '${Version}' slurm-wlm), munge $(dpkg-query -W -f '${Version}' munge)"
phase "install (apt-get, if absent)"

# intruder must be on the jobs' PATH: sbatch hands the submitter's environment to the job
if [[ ! -x $repo/target/release/intruder ]]; then
    (cd "$repo" && cargo build --release)
fi
phase "build (cargo build --release, if no binary)"
export PATH=$repo/target/release:$PATH

# --- start the one-node cluster ----------------------------------------------------------
pgrep -x slurmctld >/dev/null && die "a slurmctld runs already: not this script's cluster"
pgrep -x slurmd >/dev/null && die "a slurmd runs already: not this script's cluster"

started=() # what this script started, stopped in reverse order on any exit
jobs_submitted=()
stop_all() {
    local rc=$?
    set +e
    if ((${#jobs_submitted[@]})); then scancel "${jobs_submitted[@]}" 2>/dev/null; fi
    sleep 1
    for ((i = ${#started[@]} - 1; i >= 0; i--)); do
        local name=${started[i]%%:*} pid=${started[i]#*:}
        kill "$pid" 2>/dev/null && say "stopped $name (pid $pid)"
        for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.2; done
        kill -0 "$pid" 2>/dev/null && kill -9 "$pid"
    done
    say "exit $rc; output in $work"
    exit $rc
}
trap stop_all EXIT
trap 'exit 130' INT TERM

# munge: the key Debian's package made, else a new one; munged only if none answers
if [[ ! -s /etc/munge/munge.key ]]; then
    mungekey --create --keyfile=/etc/munge/munge.key
    chown munge:munge /etc/munge/munge.key
    chmod 0400 /etc/munge/munge.key
fi
if munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
    say "munged runs already: using it, leaving it running"
else
    install -d -o munge -g munge -m 0755 /run/munge
    install -d -o munge -g munge -m 0700 /var/log/munge /var/lib/munge
    runuser -u munge -- /usr/sbin/munged # forks; its pid goes to /run/munge/munged.pid
    wait_for 10 munged test -s /run/munge/munged.pid
    started+=("munged:$(cat /run/munge/munged.pid)")
    wait_for 10 "munge to answer" sh -c 'munge -n | unmunge >/dev/null'
fi

host=$(hostname -s)
# RealMemory below what is free, or slurmd finds less than promised and drains the node
mem=$(awk '/MemAvailable/ { print int($2 / 1024 * 0.9) }' /proc/meminfo)
export SLURM_CONF=$state/slurm.conf # the clients, the daemons and the jobs read this one
cat >"$SLURM_CONF" <<EOF
ClusterName=intruder
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
AuthType=auth/munge
StateSaveLocation=$state/ctld
SlurmdSpoolDir=$state/d
SlurmctldPidFile=$state/slurmctld.pid
SlurmdPidFile=$state/slurmd.pid
SlurmctldLogFile=$state/slurmctld.log
SlurmdLogFile=$state/slurmd.log
# no systemd and no cgroup hierarchy to own here: track processes by /proc, bind nothing
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
SchedulerType=sched/backfill
# requeueable batch jobs (Slurm's default, written out: the resume check relies on it)
JobRequeue=1
# keep finished jobs' records long enough to requeue one and to read every job's state
MinJobAge=3600
KillWait=10
ReturnToService=2
MpiDefault=none
NodeName=$host NodeAddr=127.0.0.1 CPUs=$(nproc) RealMemory=$mem State=UNKNOWN
PartitionName=main Nodes=ALL Default=YES MaxTime=INFINITE State=UP
EOF
mkdir -p "$state/ctld" "$state/d"
slurmctld -D -i -f "$SLURM_CONF" >"$state/slurmctld.out" 2>&1 &
started+=("slurmctld:$!")
slurmd -D -f "$SLURM_CONF" >"$state/slurmd.out" 2>&1 &
started+=("slurmd:$!")
node_idle() { [[ $(sinfo -h -n "$host" -o %t 2>/dev/null) == idle ]]; }
wait_for 60 "node $host to be idle (sinfo)" node_idle
say "cluster up: $(sinfo -h -o '%P %D %t %c CPUs %m MB')"
phase "start munged, slurmctld, slurmd (node idle)"

# --- helpers on jobs ----------------------------------------------------------------------
# JobState of every task of job $1 (an array job id gives all its tasks), one per line
# (held in a variable, not piped into grep -q: with pipefail, grep's early exit would turn
# scontrol's SIGPIPE into a false answer)
states() { scontrol -o show job "$1" | grep -o 'JobState=[A-Z_]*' | cut -d= -f2; }
ended() {
    local s
    s=$(states "$1") || return 1
    ! grep -qvE '^(COMPLETED|FAILED|CANCELLED|TIMEOUT|OUT_OF_MEMORY|NODE_FAIL|PREEMPTED|BOOT_FAIL|DEADLINE)$' <<<"$s"
}
all_completed() {
    local s
    s=$(states "$1") || return 1
    [[ -n $s ]] && ! grep -qv '^COMPLETED$' <<<"$s"
}
run_complete() { # a finished run folder: every file, no checkpoint left
    local d=$1 f
    for f in positions.npy radii.npy lids.npy steps.csv run.ron; do
        [[ -s $d/$f ]] || { say "$d: no $f"; return 1; }
    done
    [[ ! -e $d/checkpoint.bin ]] || { say "$d: checkpoint.bin left"; return 1; }
}

# The submit folder: the README's commands run in it as in the repository's root
cd "$work"
ln -s "$repo/scenes" scenes
ln -s "$repo/benchmarks" benchmarks

# --- 1. the recipe: an array of 4 seeds, then figures after it -----------------------------
# The README's loop, with one scene and the array 1-4 instead of four scenes and 1-40.
ids=
for w in small; do ids+=$(sbatch --parsable --array=1-4 benchmarks/slurm/runs.sbatch scenes/$w.ron):; done
jobs_submitted+=("${ids%:}")
fig=$(sbatch --dependency=afterok:${ids%:} \
    --wrap "intruder figures output/small --out output/figures")
say "$fig (after array ${ids%:})"
fig=${fig##* }
jobs_submitted+=("$fig")
wait_for 600 "the array ${ids%:}" ended "${ids%:}"
all_completed "${ids%:}" || die "array tasks: $(states "${ids%:}" | sort | uniq -c | xargs)"
phase "array of 4 runs of small.ron (2 CPUs)"
wait_for 600 "the figures job $fig" ended "$fig"
all_completed "$fig" || die "figures job: $(states "$fig"), see $work/slurm-$fig.out"
phase "figures job after the array"

for seed in 1 2 3 4; do
    run_complete "output/small/seed-$seed" || die "run of seed $seed incomplete"
    grep -q "^step 48/48" "slurm-${ids%:}_$seed.out" || die "seed $seed: no last step in its log"
done
[[ -s output/figures/results.ron ]] || die "figures: no results.ron"
figs=$(find output/figures -name '*.png' | wc -l)
((figs > 0)) || die "figures: no PNG"
say "runs complete (4 of 4); figures: results.ron and $figs PNGs in output/figures"
echo "recipe: 4 of 4 runs complete, figures job COMPLETED ($figs PNGs, results.ron)" >>"$record"

# --- 2. --resume: interrupt a task after a checkpoint, requeue it -------------------------
# Two ways a task stops: `cancel` is cancelled (scancel, state CANCELLED) and then requeued
# (scontrol requeue), `requeue` is requeued while it runs (scontrol requeue: Slurm's own path
# for node failures and preemption). Each, with a figures job after it as in the recipe,
# goes in its own submit folder with seed 1 of small-long.ron, as does `reference`, the
# same run uninterrupted, that both must equal byte for byte.
scene=benchmarks/slurm/small-long.ron
run=output/small-long/seed-1
for d in cancel requeue reference; do
    mkdir "$d"
    ln -s ../benchmarks "$d/benchmarks"
done
declare -A task fig first_stamp last_step
for d in cancel requeue; do
    id=$(cd "$d" && sbatch --parsable --array=1 benchmarks/slurm/runs.sbatch $scene)
    task[$d]=${id}_1
    fig[$d]=$(cd "$d" && sbatch --parsable --dependency=afterok:$id \
        --wrap "intruder figures output/small-long --out output/figures")
    jobs_submitted+=("$id" "${fig[$d]}")
done
# The first checkpoint holds state 0 (written as the packing ends); the interruption must
# come after one of the withdrawal, the next (--checkpoint-interval, 10 s, later): a new file.
stamp() { stat -c '%i %.9Y' "$1/$run/checkpoint.bin" 2>/dev/null; }
has_checkpoint() { [[ -n $(stamp "$1") ]] || ended "${task[$1]}"; }
newer_checkpoint() { [[ -n $(stamp "$1") && $(stamp "$1") != "${first_stamp[$1]}" ]] || ended "${task[$1]}"; }
for d in cancel requeue; do
    wait_for 300 "a checkpoint of ${task[$d]}" has_checkpoint "$d"
    first_stamp[$d]=$(stamp "$d")
    [[ -n ${first_stamp[$d]} ]] || die "${task[$d]} ended before its first checkpoint"
done
for d in cancel requeue; do
    wait_for 300 "a second checkpoint of ${task[$d]}" newer_checkpoint "$d"
    [[ -n $(stamp "$d") && ! -e $d/$run/run.ron ]] || die "${task[$d]} ended before its second checkpoint"
    if [[ $d == cancel ]]; then
        scancel "${task[$d]}"
        wait_for 60 "${task[$d]} to end after scancel" ended "${task[$d]}"
        [[ $(states "${task[$d]}") == CANCELLED ]] || die "${task[$d]}: $(states "${task[$d]}") after scancel"
        scontrol requeue "${task[$d]}"
    else
        scontrol requeue "${task[$d]}"
    fi
    # the log of the stopped task: a requeued task's log starts again from empty
    cp "$d/slurm-${task[$d]}.out" "$d/stopped.out"
    last_step[$d]=$(grep -o '^step [0-9]*' "$d/stopped.out" | tail -1 | cut -d' ' -f2)
    [[ -e $d/$run/checkpoint.bin && ! -e $d/$run/run.ron ]] || die "${task[$d]}: no checkpoint, or finished"
    say "${task[$d]} ($d) stopped after step ${last_step[$d]}, requeued: $(states "${task[$d]}")"
done
phase "both tasks until their second checkpoint, stopped"
ref=$(cd reference && sbatch --parsable --array=1 benchmarks/slurm/runs.sbatch $scene)
jobs_submitted+=("$ref")
# A requeued job waits AuthInfo's cred_expire (120 s by default) before it starts again
running() { [[ $(states "$1") == RUNNING ]] || ended "$1"; }
wait_for 300 "${task[cancel]} to start again" running "${task[cancel]}"
phase "requeued tasks pending until they start again"
for d in cancel requeue; do
    wait_for 300 "${task[$d]} requeued to end" ended "${task[$d]}"
    all_completed "${task[$d]}" || die "requeued ${task[$d]}: $(states "${task[$d]}")"
done
wait_for 300 "the reference run $ref" ended "$ref"
all_completed "$ref" || die "reference $ref: $(states "$ref")"
phase "requeued tasks (and the reference) to their end"

# The figures after each: afterok on a task that was CANCELLED has failed for good, even
# once the requeued task completes (Reason=DependencyNeverSatisfied), and setting it again
# on the whole array (afterok:ID, i.e. ID_*) stays unmet: only afterok:ID_TASK is met.
# Afterok on a task requeued while it ran is simply met.
wait_for 300 "the figures ${fig[requeue]} after ${task[requeue]}" ended "${fig[requeue]}"
all_completed "${fig[requeue]}" || die "figures after ${task[requeue]}: $(states "${fig[requeue]}")"
sleep 2 # a scheduler pass, so the verdict on the other dependency is in
reason=$(scontrol -o show job "${fig[cancel]}" | grep -o 'JobState=[A-Z_]* Reason=[A-Za-z_]*')
say "figures ${fig[cancel]} after the cancelled and requeued ${task[cancel]}: $reason"
if [[ $reason == *Reason=DependencyNeverSatisfied* ]]; then
    scontrol update JobId="${fig[cancel]}" Dependency=afterok:${task[cancel]}
    say "scontrol update JobId=${fig[cancel]} Dependency=afterok:${task[cancel]}"
    reason+=", met after scontrol update Dependency=afterok:${task[cancel]}"
fi
wait_for 120 "the figures ${fig[cancel]} after ${task[cancel]}" ended "${fig[cancel]}"
all_completed "${fig[cancel]}" || die "figures after ${task[cancel]}: $(states "${fig[cancel]}")"
for d in cancel requeue; do
    [[ -s $d/output/figures/results.ron ]] || die "figures after ${task[$d]}: no results.ron"
done
phase "figures jobs after the requeued tasks"
echo "figures after the cancelled+requeued task: $reason" >>"$record"

run_complete "reference/$run" || die "reference run incomplete"
# What the project's resume test compares (positions.npy), and the other arrays, and
# steps.csv without its wall_time column; run.ron holds wall times and is not compared.
no_wall() { awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "wall_time") w = i }
    { $w = ""; print }' OFS=, "$1"; }
for d in cancel requeue; do
    log=$d/slurm-${task[$d]}.out
    resumed=$(grep -o '^resumed: *from state [0-9]*' "$log" | grep -o '[0-9]*$' || true)
    first=$(grep -o '^step [0-9]*' "$log" | head -1 | cut -d' ' -f2)
    [[ -n $resumed ]] || die "${task[$d]} did not resume (no 'resumed:' line)"
    ((resumed > 0 && first == resumed + 1)) ||
        die "${task[$d]} resumed from state $resumed but its first step is $first"
    run_complete "$d/$run" || die "$d: resumed run incomplete"
    for f in positions.npy radii.npy lids.npy; do
        cmp "$d/$run/$f" "reference/$run/$f" || die "$d: $f differs from the uninterrupted run"
    done
    cmp <(no_wall "$d/$run/steps.csv") <(no_wall "reference/$run/steps.csv") ||
        die "$d: steps.csv (but wall_time) differs from the uninterrupted run"
    cmp -s "$d/$run/steps.csv" "reference/$run/steps.csv" && same_csv="even wall_time" ||
        same_csv="all but wall_time"
    how=$([[ $d == cancel ]] && echo "scancel, then scontrol requeue" || echo "scontrol requeue while running")
    msg="resume ($how): ${task[$d]} stopped after step ${last_step[$d]} with a checkpoint,"
    msg+=" resumed from state $resumed (its log's first step $first); positions.npy, radii.npy,"
    msg+=" lids.npy byte-identical to the uninterrupted run, steps.csv $same_csv"
    say "$msg"
    echo "$msg" >>"$record"
done

jobs_submitted=()
now=$(date +%s.%N)
awk -v a="$t0" -v b="$now" 'BEGIN { printf "%-52s %7.1f s\n", "total", b - a }' |
    tee -a "$record" >&2
echo "PASS" | tee -a "$record"
echo "record: $record" >&2
