#!/usr/bin/env bash
# A single-node Slurm cluster on this machine, for tests/test_slurm.py (which CI runs).
#
#   .ci/slurm-cluster.sh start STATE_DIR   install slurm-wlm + munge if missing (root + apt-get),
#                                          write STATE_DIR/slurm.conf, start munged, slurmctld, slurmd
#   .ci/slurm-cluster.sh stop STATE_DIR    stop exactly the daemons `start` started
#
# Clients find the cluster through /etc/slurm/slurm.conf, a link to STATE_DIR/slurm.conf made here
# (srun inside a job reads only the default path); a config already there is left alone and
# the cluster is not started. No slurmdbd: without
# accounting, Snakemake's plugin must poll squeue (MinJobAge keeps finished jobs visible to it,
# docs/reliability.md, "Known traps"), and every finished job is written to STATE_DIR/jobcomp.log, which the test reads
# to prove that the jobs ran under Slurm. Exit 3: Slurm cannot be started here (reason on stderr).
set -euo pipefail

command=${1:?usage: slurm-cluster.sh start|stop STATE_DIR}
state=$(realpath -m "${2:?usage: slurm-cluster.sh start|stop STATE_DIR}")

cannot() { echo "slurm-cluster: $*" >&2; exit 3; }

install_slurm() {
    command -v slurmctld >/dev/null && command -v munged >/dev/null && return
    [ "$(id -u)" = 0 ] || cannot "slurm-wlm is not installed and installing it needs root"
    command -v apt-get >/dev/null || cannot "slurm-wlm is not installed and there is no apt-get"
    export DEBIAN_FRONTEND=noninteractive
    apt-get install -y -q slurm-wlm munge >"$state/apt.log" 2>&1 \
        || { apt-get update -q >>"$state/apt.log" 2>&1 && apt-get install -y -q slurm-wlm munge >>"$state/apt.log" 2>&1; } \
        || cannot "apt-get install slurm-wlm munge failed (see $state/apt.log)"
}

start() {
    mkdir -p "$state"/{ctld,spool,log,munge}
    install_slurm
    [ "$(id -u)" = 0 ] || cannot "slurmd needs root to start jobs as their user"
    local system_conf=/etc/slurm/slurm.conf
    if [ -e "$system_conf" ] && [ "$(readlink "$system_conf")" != "$state/slurm.conf" ]; then
        cannot "$system_conf exists (another Slurm's config); not replacing it"
    fi
    local node cpus memory
    node=$(hostname -s)
    cpus=$(slurmd -C | sed -n 's/.*CPUs=\([0-9]*\).*/\1/p')
    memory=$(( $(slurmd -C | sed -n 's/.*RealMemory=\([0-9]*\).*/\1/p') * 9 / 10 ))  # leave the OS some
    # munge: its own socket and key, so that a system munged (if any) is left alone
    local key="$state/munge/munge.key"
    [ -f "$key" ] || { dd if=/dev/urandom bs=1 count=1024 of="$key" status=none; }
    chown -R munge:munge "$state/munge" 2>/dev/null || true
    chmod 700 "$state/munge"; chmod 400 "$key"
    munged --force --key-file="$key" --socket="$state/munge/munge.socket" \
        --pid-file="$state/munge/munged.pid" --log-file="$state/log/munged.log" --seed-file="$state/munge/seed"
    cat >"$state/slurm.conf" <<EOF
ClusterName=hpmci
SlurmctldHost=$node
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$state/munge/munge.socket
CredType=cred/munge
StateSaveLocation=$state/ctld
SlurmdSpoolDir=$state/spool
SlurmctldPidFile=$state/slurmctld.pid
SlurmdPidFile=$state/slurmd.pid
SlurmctldLogFile=$state/log/slurmctld.log
SlurmdLogFile=$state/log/slurmd.log
SlurmctldPort=6817
SlurmdPort=6818
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
SchedulerType=sched/backfill
MpiDefault=none
ReturnToService=2
MinJobAge=300
DefMemPerCPU=1000
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/filetxt
JobCompLoc=$state/jobcomp.log
NodeName=$node CPUs=$cpus RealMemory=$memory State=UNKNOWN
PartitionName=main Nodes=ALL Default=YES MaxTime=INFINITE State=UP
EOF
    mkdir -p /etc/slurm && ln -sfn "$state/slurm.conf" "$system_conf"
    slurmctld
    slurmd
    for _ in $(seq 60); do
        if sinfo -h -o %T 2>/dev/null | grep -qx idle; then
            echo "slurm-cluster: node $node idle ($cpus CPUs, $memory MB), config $state/slurm.conf"
            return
        fi
        sleep 1
    done
    stop
    cannot "the node did not become idle in 60 s (logs in $state/log)"
}

stop() {
    local pidfile pid pidfiles=("$state/slurmd.pid" "$state/slurmctld.pid" "$state/munge/munged.pid")
    scancel --user="$(id -un)" 2>/dev/null || true   # jobs of a run that was cut short
    for pidfile in "${pidfiles[@]}"; do
        [ -f "$pidfile" ] && kill "$(cat "$pidfile")" 2>/dev/null || true
    done
    for pidfile in "${pidfiles[@]}"; do
        for _ in $(seq 20); do
            [ -f "$pidfile" ] && kill -0 "$(cat "$pidfile")" 2>/dev/null || break
            sleep 0.5
        done
        if [ -f "$pidfile" ] && pid=$(cat "$pidfile") && kill -0 "$pid" 2>/dev/null; then
            kill -9 "$pid" 2>/dev/null || true
        fi
    done
    pkill -9 -f "^slurmstepd" 2>/dev/null || true      # steps outlive a stopped slurmd
    [ "$(readlink /etc/slurm/slurm.conf)" = "$state/slurm.conf" ] && rm -f /etc/slurm/slurm.conf
    return 0
}

case $command in
    start) start ;;
    stop) stop ;;
    *) echo "usage: slurm-cluster.sh start|stop STATE_DIR" >&2; exit 2 ;;
esac
