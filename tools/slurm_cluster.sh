#!/usr/bin/env bash
# A throwaway single-node SLURM cluster on this machine, for the farm-bake test
# (tests/conformance/test_slurm_farm.py) and for trying examples/farm/bake.sbatch by hand.
#
#   tools/slurm_cluster.sh start     # prints the SLURM_CONF line to export for sbatch & co.
#   tools/slurm_cluster.sh stop      # stops what start started and removes its directory
#
# Needs Debian's slurm-wlm and munge (tests/run_all.sh installs them) and root: slurmd runs jobs
# as their submitter and slurmctld, slurmd and munged run as root here. Everything lives in one
# directory, $CURVENET_SLURM_DIR (default /tmp/curvenet-slurm): a munge key of its own, munged's
# socket, slurm.conf naming this host (`hostname`), state, spool and logs. Nothing system-wide is
# touched (no /etc/slurm, /etc/munge or /run/munge), so it runs beside a real installation; the
# commands find this cluster through SLURM_CONF. The ports are $CURVENET_SLURM_PORT and the next
# one (default 6917, 6918: not SLURM's own 6817, 6818).
set -euo pipefail

dir="${CURVENET_SLURM_DIR:-/tmp/curvenet-slurm}"
port="${CURVENET_SLURM_PORT:-6917}"
conf="$dir/slurm.conf"
daemons=(slurmd slurmctld munged) # stopped in this order: the reverse of starting

die() {
    echo "tools/slurm_cluster.sh: $*" >&2
    exit 1
}

# A daemon's pid, from the pid file it wrote, if that process still runs.
running_pid() {
    local file="$dir/$1.pid" pid
    [[ -s $file ]] || return 1
    pid="$(<"$file")"
    kill -0 "$pid" 2>/dev/null && echo "$pid"
}

stop() {
    local name pid
    for name in "${daemons[@]}"; do
        pid="$(running_pid "$name")" || continue
        kill "$pid"
        # Daemons exit within a second or two; wait so that nothing outlives `stop`.
        for _ in $(seq 100); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
        if kill -0 "$pid" 2>/dev/null; then
            kill -9 "$pid"
        fi
    done
    rm -rf "$dir"
}

write_conf() {
    local host cpus
    host="$(hostname)"
    cpus="$(nproc)"
    # proctrack/linuxproc and task/none: no cgroups, which containers and CI runners rarely
    # delegate. No accounting database: scontrol shows finished jobs for MinJobAge seconds.
    cat >"$conf" <<EOF
ClusterName=curvenet
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
SlurmctldPort=$port
SlurmdPort=$((port + 1))
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$dir/munge.socket
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/slurmctld.log
SlurmdLogFile=$dir/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
ReturnToService=2
MinJobAge=600
NodeName=$host CPUs=$cpus State=UNKNOWN
PartitionName=farm Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
}

start() {
    [[ $(id -u) -eq 0 ]] || die "must run as root (slurmd starts jobs as their submitters)"
    local cmd
    for cmd in munged slurmctld slurmd sinfo; do
        command -v "$cmd" >/dev/null || die "$cmd not found: install Debian's slurm-wlm and munge"
    done
    running_pid slurmctld >/dev/null && die "a cluster already runs from $dir; stop it first"
    stop # whatever a crashed run left
    mkdir -p "$dir/state" "$dir/spool"
    chmod 700 "$dir"
    dd if=/dev/urandom of="$dir/munge.key" bs=1024 count=1 status=none
    chmod 400 "$dir/munge.key"
    # --force: munged refuses a socket in a directory others cannot enter (this one is 0700).
    munged --force --key-file="$dir/munge.key" --socket="$dir/munge.socket" \
        --pid-file="$dir/munged.pid" --log-file="$dir/munged.log" --seed-file="$dir/munged.seed"
    write_conf
    SLURM_CONF="$conf" slurmctld -f "$conf"
    SLURM_CONF="$conf" slurmd -f "$conf"
    # Ready when the node takes jobs.
    for _ in $(seq 300); do
        if SLURM_CONF="$conf" sinfo -h -o %t 2>/dev/null | grep -qx idle; then
            echo "export SLURM_CONF=$conf"
            return 0
        fi
        sleep 0.1
    done
    echo "tools/slurm_cluster.sh: the node did not come up; the logs say:" >&2
    tail -n 20 "$dir"/*.log >&2 || true
    stop
    exit 1
}

case "${1:-}" in
start) start ;;
stop) stop ;;
*) die "usage: tools/slurm_cluster.sh start|stop" ;;
esac
