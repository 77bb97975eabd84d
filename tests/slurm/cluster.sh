#!/bin/bash
# A one-node Slurm cluster on loopback for the tests: munged, slurmctld and slurmd started
# from a generated slurm.conf in DIR (no cgroups, no systemd), stopped by their pids.
#   cluster.sh start DIR      start it; prints nothing, fails with the daemons' logs
#   cluster.sh stop DIR       stop the daemons started into DIR
# Clients use SLURM_CONF=DIR/slurm.conf.
set -euo pipefail
cmd=$1
dir=$(realpath -m "$2")

stop() {
    for p in slurmd slurmctld munged; do
        if [ -f "$dir/$p.pid" ]; then
            kill "$(cat "$dir/$p.pid")" 2>/dev/null || true
        fi
    done
    for p in slurmd slurmctld munged; do
        if [ -f "$dir/$p.pid" ]; then
            pid=$(cat "$dir/$p.pid")
            for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
            kill -9 "$pid" 2>/dev/null || true
            rm -f "$dir/$p.pid"
        fi
    done
}

fail() {
    echo "slurm test cluster: $1" >&2
    for f in "$dir"/*.log; do [ -f "$f" ] && { echo "== $f" >&2; tail -n 20 "$f" >&2; }; done
    stop
    exit 1
}

case "$cmd" in
start)
    export PATH="$PATH:/usr/sbin"
    if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null ||
        ! command -v sbatch >/dev/null; then
        # Debian's packages (about 3.5 MB), installed once per machine when we may.
        if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
            DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends \
                slurmctld slurmd slurm-client munge >"$dir.apt.log" 2>&1 ||
                { apt-get update -q >>"$dir.apt.log" 2>&1 &&
                  DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends \
                    slurmctld slurmd slurm-client munge >>"$dir.apt.log" 2>&1; } ||
                fail "apt-get install slurmctld slurmd slurm-client munge failed (see $dir.apt.log)"
        fi
    fi
    for b in munged slurmctld slurmd sbatch squeue scontrol; do
        command -v "$b" >/dev/null || [ -x "/usr/sbin/$b" ] ||
            fail "$b not found: install Debian's slurmctld slurmd slurm-client munge"
    done
    mkdir -p "$dir/munge" "$dir/state" "$dir/spool"
    chmod 700 "$dir/munge"
    # A key of our own, so the test never depends on (or touches) the machine's munge.
    head -c 1024 /dev/urandom > "$dir/munge/munge.key"
    chmod 400 "$dir/munge/munge.key"
    user=$(id -un)
    munged --force --key-file="$dir/munge/munge.key" --socket="$dir/munge/socket" \
        --pid-file="$dir/munged.pid" --log-file="$dir/munged.log" \
        --seed-file="$dir/munge/seed" 2>>"$dir/munged.log" || fail "munged did not start"
    host=$(hostname -s)
    cpus=$(nproc)
    mem=$(awk '/MemTotal/ { print int($2 / 1024 / 2) }' /proc/meminfo)
    port=$((20000 + RANDOM % 20000))
    cat > "$dir/slurm.conf" <<CONF
ClusterName=alignlabtest
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=$user
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$dir/munge/socket
CredType=cred/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/builtin
MpiDefault=none
ReturnToService=2
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/slurmctld.log
SlurmdLogFile=$dir/slurmd.log
MaxArraySize=${ALIGNLAB_TEST_MAX_ARRAY_SIZE:-1001}
SchedulerParameters=defer_batch
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP OverSubscribe=FORCE:4
CONF
    export SLURM_CONF="$dir/slurm.conf"
    slurmctld -i -f "$dir/slurm.conf" 2>>"$dir/slurmctld.log" || fail "slurmctld did not start"
    slurmd -f "$dir/slurm.conf" 2>>"$dir/slurmd.log" || fail "slurmd did not start"
    for _ in $(seq 100); do
        if sinfo -h -o %t 2>/dev/null | grep -qE '^(idle|mix|alloc)'; then exit 0; fi
        sleep 0.2
    done
    fail "the node did not come up (sinfo: $(sinfo -h 2>&1 | head -n 1))"
    ;;
stop) stop ;;
*) echo "usage: cluster.sh start|stop DIR" >&2; exit 2 ;;
esac
