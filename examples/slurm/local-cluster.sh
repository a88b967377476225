#!/usr/bin/env bash
# A one-node Slurm cluster on this machine, for trying (and testing) the
# job-array example without a real cluster: Debian's `slurm-wlm` and `munge`
# (apt-get install slurm-wlm munge), configured for localhost in a private
# directory, started and stopped by this script. Nothing in /etc is changed
# and no system service is used; run it as root (Slurm's daemons then run
# as root, as SlurmUser and SlurmdUser).
#
#   examples/slurm/local-cluster.sh start    # write the configuration, start munged, slurmctld, slurmd; wait until the node is idle
#   eval "$(examples/slurm/local-cluster.sh env)"   # SLURM_CONF for sbatch, squeue, scontrol
#   examples/slurm/local-cluster.sh status
#   examples/slurm/local-cluster.sh stop     # stop the daemons (the directory is kept, with the logs)
#
# Environment: FORMCTL_SLURM_DIR, the directory (default
# ${TMPDIR:-/tmp}/formctl-slurm); FORMCTL_SLURM_PORT, slurmctld's port
# (default 16817; slurmd uses the next one), away from a real Slurm's.
#
# On failure the script prints the daemons' own last log lines and exits 1.
set -euo pipefail
dir=${FORMCTL_SLURM_DIR:-${TMPDIR:-/tmp}/formctl-slurm}
port=${FORMCTL_SLURM_PORT:-16817}
conf=$dir/slurm.conf
node=localhost

die() {
    echo "local-cluster: $*" >&2
    for log in "$dir/munged.log" "$dir/slurmctld.log" "$dir/slurmd.log"; do
        if [ -s "$log" ]; then
            echo "--- last lines of $log" >&2
            tail -n 15 "$log" >&2
        fi
    done
    exit 1
}

pid_alive() { [ -s "$1" ] && kill -0 "$(cat "$1")" 2>/dev/null; }

write_config() {
    mkdir -p "$dir/state" "$dir/spool" "$dir/munge"
    chmod 700 "$dir/munge"
    if [ ! -s "$dir/munge/munge.key" ]; then
        # A key of this cluster alone (munge wants 1024 bytes of randomness).
        dd if=/dev/urandom of="$dir/munge/munge.key" bs=1024 count=1 status=none
        chmod 400 "$dir/munge/munge.key"
    fi
    local cpus mem
    cpus=$(nproc)
    mem=$(awk '/MemTotal/ { printf "%d", $2 / 1024 * 0.9 }' /proc/meminfo)
    cat > "$conf" <<CONF
# Written by examples/slurm/local-cluster.sh: one node, localhost, root.
ClusterName=formctl-local
SlurmctldHost=$(hostname -s)(127.0.0.1)
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$dir/munge/munge.socket
CredType=cred/munge
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool/slurmd-%n
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/slurmctld.log
SlurmdLogFile=$dir/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SwitchType=switch/none
MpiDefault=none
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
# A job whose dependency can no longer be met (the merge after a failed
# shard) is cancelled rather than left pending.
DependencyParameters=kill_invalid_depend
SlurmdTimeout=60
InactiveLimit=0
KillWait=5
NodeName=$node NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=local Nodes=$node Default=YES MaxTime=INFINITE State=UP
CONF
}

start() {
    for tool in munged slurmctld slurmd sinfo; do
        command -v "$tool" >/dev/null || die "$tool not found: apt-get install slurm-wlm munge"
    done
    [ "$(id -u)" -eq 0 ] || die "run as root (the daemons run as SlurmUser = SlurmdUser = root)"
    write_config
    export SLURM_CONF=$conf
    if ! pid_alive "$dir/munged.pid"; then
        munged --force --socket="$dir/munge/munge.socket" --key-file="$dir/munge/munge.key" \
            --pid-file="$dir/munged.pid" --log-file="$dir/munged.log" \
            --seed-file="$dir/munge/munged.seed" || die "munged did not start"
    fi
    if ! pid_alive "$dir/slurmctld.pid"; then
        slurmctld -f "$conf" -i || die "slurmctld did not start"
    fi
    if ! pid_alive "$dir/slurmd.pid"; then
        slurmd -f "$conf" -N "$node" || die "slurmd did not start"
    fi
    # Wait until the node accepts jobs.
    local state=""
    for _ in $(seq 1 60); do
        state=$(sinfo -h -n "$node" -o %t 2>/dev/null || true)
        case "$state" in
            idle* | mix* | alloc*) echo "local-cluster: up (node $node $state; SLURM_CONF=$conf)"; return 0 ;;
        esac
        pid_alive "$dir/slurmctld.pid" || die "slurmctld exited"
        pid_alive "$dir/slurmd.pid" || die "slurmd exited"
        sleep 0.5
    done
    die "the node did not become idle within 30 s (state: '${state:-unknown}')"
}

stop_one() {
    local pidfile=$1 name=$2
    if pid_alive "$pidfile"; then
        local pid
        pid=$(cat "$pidfile")
        kill "$pid" 2>/dev/null || true
        for _ in $(seq 1 50); do
            kill -0 "$pid" 2>/dev/null || break
            sleep 0.1
        done
        if kill -0 "$pid" 2>/dev/null; then
            kill -9 "$pid" 2>/dev/null || true
        fi
        echo "local-cluster: stopped $name ($pid)"
    fi
    rm -f "$pidfile"
}

stop() {
    stop_one "$dir/slurmd.pid" slurmd
    stop_one "$dir/slurmctld.pid" slurmctld
    stop_one "$dir/munged.pid" munged
}

case "${1:-}" in
    start) start ;;
    stop) stop ;;
    env) echo "export SLURM_CONF=$conf" ;;
    status)
        for d in munged slurmctld slurmd; do
            if pid_alive "$dir/$d.pid"; then echo "$d: running ($(cat "$dir/$d.pid"))"; else echo "$d: stopped"; fi
        done
        if pid_alive "$dir/slurmctld.pid"; then SLURM_CONF=$conf sinfo; fi
        ;;
    *)
        sed -n '2,17p' "$0" | sed 's/^# \{0,1\}//'
        exit 2
        ;;
esac
