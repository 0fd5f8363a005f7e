#!/usr/bin/env bash
# slurm-local.sh — a private, single-node Slurm cluster for tests.
#
# Runs a real slurmctld + slurmd (Debian bookworm's Slurm 22.05) on this
# machine, as root, without systemd and without munge (auth/none). Every file
# it needs or makes lives under one directory DIR; /etc/slurm is never read
# for the cluster's configuration nor written.
#
#   scripts/slurm-local.sh start  [DIR]   write DIR/slurm.conf, start both
#                                         daemons, wait until the node is idle
#   scripts/slurm-local.sh stop   [DIR]   cancel leftover jobs, stop both daemons
#                                         (logs stay); safe to repeat
#   scripts/slurm-local.sh status [DIR]   print sinfo and squeue; exit 0 if up
#   scripts/slurm-local.sh env    [DIR]   print `export SLURM_CONF=DIR/slurm.conf`
#
# DIR defaults to ${CHROMASWEEP_SLURM_DIR:-/tmp/chromasweep-slurm}. It holds
# slurm.conf, state/ (StateSaveLocation), spool/ (SlurmdSpoolDir),
# slurmctld.log, slurmd.log and the two pid files.
#
# How a test uses it:
#
#   scripts/slurm-local.sh start "$DIR"; rc=$?
#   [ "$rc" = 77 ] && skip               # Slurm not installed, or not root
#   eval "$(scripts/slurm-local.sh env "$DIR")"
#   sbatch --parsable ... ; squeue ... ; scancel ...
#   scripts/slurm-local.sh stop "$DIR"
#
# `start` exits 77 when the packages are missing (`make deps-optional`
# installs them) or when not run as root; 0 once the node is idle (or when a
# healthy cluster from this DIR is already up); 1 if it does not come up.
#
# Timings chosen for tests: the main scheduler runs every 2 s and backfill
# every 1 s; finished jobs stay visible (squeue -t all, scontrol show job)
# for at least MinJobAge=30 s, in practice about a minute, as slurmctld
# purges old jobs once a minute; a cancelled or timed-out job gets SIGTERM,
# then SIGKILL KillWait=5 s later. There is no accounting (no sacct).

set -euo pipefail
export PATH="$PATH:/usr/sbin:/sbin"

usage() {
    echo "usage: $0 start|stop|status|env [DIR]" >&2
    exit 2
}

if [ $# -lt 1 ] || [ $# -gt 2 ]; then usage; fi
cmd=$1
DIR=$(realpath -m -- "${2:-${CHROMASWEEP_SLURM_DIR:-/tmp/chromasweep-slurm}}")
CONF=$DIR/slurm.conf
CTLD_PID=$DIR/slurmctld.pid
SLURMD_PID=$DIR/slurmd.pid
CTLD_LOG=$DIR/slurmctld.log
SLURMD_LOG=$DIR/slurmd.log
NODE=localhost
START_TIMEOUT=30

# The clients must talk to our cluster, never to a system-wide one.
export SLURM_CONF=$CONF

# --- helpers ---------------------------------------------------------------

# pid_of PIDFILE NAME: print the pid if that process is alive and is NAME.
pid_of() {
    local pid
    [ -r "$1" ] || return 1
    pid=$(tr -dc 0-9 <"$1")
    [ -n "$pid" ] && kill -0 "$pid" 2>/dev/null || return 1
    [ "$(cat "/proc/$pid/comm" 2>/dev/null)" = "$2" ] || return 1
    echo "$pid"
}

ctld_alive()   { pid_of "$CTLD_PID" slurmctld >/dev/null; }
slurmd_alive() { pid_of "$SLURMD_PID" slurmd >/dev/null; }

# State of our node as sinfo reports it: idle, mixed, allocated, down*, ...
node_state() {
    timeout 10 sinfo -h -N -n "$NODE" -o '%T' 2>/dev/null | head -n 1
}

# Up and usable: both daemons alive and the node responding and schedulable.
healthy() {
    ctld_alive && slurmd_alive || return 1
    case "$(node_state)" in
        idle | mixed | allocated | completing) return 0 ;;
        *) return 1 ;;
    esac
}

# TCP ports that something on this machine listens on, one per line (decimal).
listening_ports() {
    local f
    for f in /proc/net/tcp /proc/net/tcp6; do
        [ -r "$f" ] && awk 'NR > 1 && $4 == "0A" { split($2, a, ":"); print a[2] }' "$f"
    done | while read -r hex; do echo $((16#$hex)); done
}

# Pick SlurmctldPort and SlurmdPort (= SlurmctldPort + 1): start from a value
# derived from DIR, so that two clusters in different directories do not
# collide, and step on while either port is taken. Range 10000-31999 stays
# below the kernel's ephemeral ports (32768 and up).
choose_ports() {
    local hash base busy i
    hash=$(printf '%s' "$DIR" | cksum | cut -d ' ' -f 1)
    base=$((10000 + (hash % 11000) * 2))
    busy=" $(listening_ports | sort -un | tr '\n' ' ') "
    for ((i = 0; i < 200; i++)); do
        if [[ $busy != *" $base "* && $busy != *" $((base + 1)) "* ]]; then
            CTLD_PORT=$base
            SLURMD_PORT=$((base + 1))
            return 0
        fi
        base=$((base + 2))
        [ "$base" -lt 32000 ] || base=10000
    done
    echo "slurm-local: no free pair of TCP ports found" >&2
    return 1
}

# This machine's node line as slurmd -C sees it, under our node name.
# (slurmd -C prints "NodeName=... CPUs=... RealMemory=..." and "UpTime=...".)
node_line() {
    local line
    line=$(env -u SLURM_CONF slurmd -C 2>/dev/null | grep '^NodeName=' | head -n 1) || true
    if [ -z "$line" ]; then
        echo "slurm-local: 'slurmd -C' reported no node line" >&2
        return 1
    fi
    echo "$line" | sed -E "s/^NodeName=[^ ]+/NodeName=$NODE/"
}

write_conf() {
    local node
    node=$(node_line)
    choose_ports
    mkdir -p "$DIR/state" "$DIR/spool"
    # Spank plugins from /etc/slurm/plugstack.conf would otherwise be loaded.
    : >"$DIR/plugstack.conf"
    cat >"$CONF" <<EOF
# Written by scripts/slurm-local.sh start; rewritten on every start.
ClusterName=chromasweep
SlurmctldHost=localhost
SlurmctldPort=$CTLD_PORT
SlurmdPort=$SLURMD_PORT

# No munge, no cgroups, no accounting: a bare test cluster run by root.
AuthType=auth/none
CredType=cred/none
SlurmUser=root
SlurmdUser=root
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
PlugStackConfig=$DIR/plugstack.conf
MailProg=/bin/true

SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2

# Everything under $DIR.
StateSaveLocation=$DIR/state
SlurmdSpoolDir=$DIR/spool
SlurmctldPidFile=$CTLD_PID
SlurmdPidFile=$SLURMD_PID
SlurmctldLogFile=$CTLD_LOG
SlurmdLogFile=$SLURMD_LOG
SlurmctldDebug=info
SlurmdDebug=info

# Short timings for tests.
SchedulerType=sched/backfill
SchedulerParameters=sched_interval=2,bf_interval=1,batch_sched_delay=1
MinJobAge=30
KillWait=5
InactiveLimit=0
SlurmdTimeout=60
SlurmctldTimeout=60

$node State=UNKNOWN
PartitionName=debug Nodes=$NODE Default=YES MaxTime=INFINITE State=UP
EOF
}

tail_logs() {
    local f
    for f in "$CTLD_LOG" "$SLURMD_LOG"; do
        echo "--- tail of $f" >&2
        tail -n 30 "$f" >&2 2>/dev/null || echo "(no log)" >&2
    done
}

# stop_daemon PIDFILE NAME: SIGTERM, wait up to 15 s, then SIGKILL.
stop_daemon() {
    local pid i
    if pid=$(pid_of "$1" "$2"); then
        kill -TERM "$pid" 2>/dev/null || true
        for ((i = 0; i < 150; i++)); do
            kill -0 "$pid" 2>/dev/null || break
            sleep 0.1
        done
        if kill -0 "$pid" 2>/dev/null; then
            echo "slurm-local: $2 ($pid) ignored SIGTERM; killing it" >&2
            kill -KILL "$pid" 2>/dev/null || true
            while kill -0 "$pid" 2>/dev/null; do sleep 0.1; done
        fi
    fi
    rm -f "$1"
}

# slurmstepd processes (one per running job step) that the slurmd of this
# DIR started: they inherit SLURM_CONF=$CONF from it.
our_stepds() {
    local p
    for p in $(pgrep -x slurmstepd 2>/dev/null); do
        if tr '\0' '\n' <"/proc/$p/environ" 2>/dev/null | grep -qxF "SLURM_CONF=$CONF"; then
            echo "$p"
        fi
    done
}

# --- commands --------------------------------------------------------------

do_stop() {
    local i jobs was_up=no
    if ctld_alive || slurmd_alive; then
        was_up=yes
    fi
    # Cancel what is still queued or running, so that no job process outlives
    # the cluster; give running jobs KillWait plus a little to go.
    if ctld_alive; then
        jobs=$(timeout 10 squeue -h -o '%A' 2>/dev/null | tr '\n' ' ') || true
        if [ -n "${jobs// /}" ]; then
            # shellcheck disable=SC2086
            timeout 10 scancel $jobs 2>/dev/null || true
            for ((i = 0; i < 20; i++)); do
                [ -z "$(timeout 10 squeue -h -t PD,R,CG,S -o '%A' 2>/dev/null)" ] && break
                sleep 0.5
            done
        fi
    fi
    stop_daemon "$SLURMD_PID" slurmd
    stop_daemon "$CTLD_PID" slurmctld
    # Job steps left behind (slurmd was killed first, or a job resisted).
    local left
    left=$(our_stepds)
    if [ -n "$left" ]; then
        # shellcheck disable=SC2086
        kill -KILL $left 2>/dev/null || true
    fi
    if [ "$was_up" = yes ]; then
        echo "slurm-local: stopped ($DIR)"
    else
        echo "slurm-local: not running ($DIR)"
    fi
}

do_start() {
    local p missing="" i state
    for p in slurmctld slurmd sbatch sinfo squeue scontrol; do
        command -v "$p" >/dev/null 2>&1 || missing="$missing $p"
    done
    if [ -n "$missing" ]; then
        echo "slurm-local: Slurm not installed (missing:$missing); 'make deps-optional' installs it"
        exit 77
    fi
    if [ "$(id -u)" != 0 ]; then
        echo "slurm-local: the local Slurm cluster must be started as root"
        exit 77
    fi

    case "$DIR" in
        *[[:space:]]*)
            echo "slurm-local: DIR must not contain white space (slurm.conf cannot quote it): $DIR" >&2
            exit 1 ;;
    esac

    if healthy; then
        echo "slurm-local: already running ($DIR, node $(node_state))"
        return 0
    fi
    # Half up (one daemon dead, or node not responding): start afresh.
    if ctld_alive || slurmd_alive; then
        do_stop >/dev/null
    fi

    mkdir -p "$DIR"
    write_conf

    # -i: carry on even if state files from an earlier run cannot be read.
    if ! slurmctld -i -f "$CONF"; then
        echo "slurm-local: slurmctld failed to start" >&2
        tail_logs
        exit 1
    fi
    if ! slurmd -N "$NODE" -f "$CONF"; then
        echo "slurm-local: slurmd failed to start" >&2
        tail_logs
        do_stop >/dev/null
        exit 1
    fi

    for ((i = 0; i < START_TIMEOUT * 2; i++)); do
        state=$(node_state) || true
        case "$state" in
            idle) break ;;
            # A drain kept in state/ from an earlier run: this is a test
            # cluster, put the node back into service.
            *drain* | *drng*)
                timeout 10 scontrol update nodename="$NODE" state=resume 2>/dev/null || true ;;
        esac
        sleep 0.5
    done
    if [ "$state" != idle ]; then
        echo "slurm-local: node '$NODE' not idle after ${START_TIMEOUT}s (state: ${state:-unknown})" >&2
        tail_logs
        do_stop >/dev/null
        exit 1
    fi
    echo "slurm-local: up ($DIR, slurmctld port $CTLD_PORT, slurmd port $SLURMD_PORT)"
}

do_status() {
    local up=1
    if ctld_alive; then
        timeout 10 sinfo || true
        timeout 10 squeue || true
    else
        echo "slurm-local: slurmctld not running ($DIR)"
    fi
    slurmd_alive || echo "slurm-local: slurmd not running ($DIR)"
    healthy && up=0
    return "$up"
}

case "$cmd" in
    start) do_start ;;
    stop) do_stop ;;
    status) do_status ;;
    env) printf 'export SLURM_CONF=%q\n' "$CONF" ;;
    *) usage ;;
esac
