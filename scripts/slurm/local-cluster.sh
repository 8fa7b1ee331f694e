#!/usr/bin/env bash
# local-cluster.sh - throw-away single-node Slurm cluster (munged + slurmctld +
# slurmd) for CI, started from a plain shell (no systemd, no cgroups, no
# accounting database).  Tested on Debian 12 (bookworm), Slurm 22.05.8,
# MUNGE 0.5.15, run as root.  See SLURM.md next to this file.
#
# This is the project's copy of ../shared/slurm/local-cluster.sh, so that a fresh
# clone (and .ci/run) has it; tests/campaign/slurm.rs starts and stops a cluster with it.
#
# Usage (as root):
#   local-cluster.sh install   # apt-get install the Debian packages (idempotent)
#   local-cluster.sh start     # write config under $SLURM_LOCAL_DIR, start daemons
#   local-cluster.sh smoke     # sinfo, srun hostname, 4-task sbatch --array, verify
#   local-cluster.sh stop      # cancel jobs, stop daemons by their PIDs
#   local-cluster.sh status
#   local-cluster.sh all       # install + start + smoke + stop (stop also on failure)
#
# After `start`, other shells must export SLURM_CONF=$SLURM_LOCAL_DIR/etc/slurm.conf
# (printed by `start`) so that sbatch/squeue/... find this private cluster.
#
# Environment knobs (all optional):
#   SLURM_LOCAL_DIR        base dir for config/state/logs  [/tmp/slurm-local]
#   SLURM_LOCAL_CPUS       CPUs of the node                 [$(nproc)]
#   SLURM_LOCAL_CTLD_PORT  slurmctld TCP port               [6817]
#   SLURM_LOCAL_SLURMD_PORT slurmd TCP port                 [6818]
#   SLURM_LOCAL_TEST_USER  user that submits the smoke jobs [root]
#   SLURM_LOCAL_FIX_HOSTS=1  prepend "127.0.0.1 $(hostname)" to /etc/hosts when the
#                          hostname does not resolve to a loopback address
#                          (`stop` puts the original /etc/hosts back)
#   SLURM_LOCAL_TIMEOUT    seconds to wait for each readiness check [60]
set -euo pipefail

BASE=${SLURM_LOCAL_DIR:-/tmp/slurm-local}
CPUS=${SLURM_LOCAL_CPUS:-$(nproc)}
CTLD_PORT=${SLURM_LOCAL_CTLD_PORT:-6817}
SLURMD_PORT=${SLURM_LOCAL_SLURMD_PORT:-6818}
TEST_USER=${SLURM_LOCAL_TEST_USER:-root}
TIMEOUT=${SLURM_LOCAL_TIMEOUT:-60}
HOST_FULL=$(hostname)
NODE=$(hostname -s)
export SLURM_CONF="$BASE/etc/slurm.conf"
MUNGE_SOCK="$BASE/munge/munge.socket.2"
PKGS=(slurmctld slurmd slurm-client munge)

log() { printf '[local-cluster %(%T)T] %s\n' -1 "$*" >&2; }
die() { log "ERROR: $*"; exit 1; }

need_root() { [ "$(id -u)" = 0 ] || die "must run as root (slurmd has to be root to start jobs as other users)"; }

# wait_for SECONDS DESCRIPTION CMD... : retry CMD every 0.5 s
wait_for() {
  local secs=$1 what=$2; shift 2
  local end=$((SECONDS + secs))
  until "$@" >/dev/null 2>&1; do
    [ "$SECONDS" -lt "$end" ] || { log "timed out after ${secs}s waiting for: $what"; return 1; }
    sleep 0.5
  done
}

cmd_install() {
  need_root
  local missing=()
  for p in "${PKGS[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'ok installed' || missing+=("$p")
  done
  if [ "${#missing[@]}" -eq 0 ]; then
    log "packages already installed: ${PKGS[*]}"
    return 0
  fi
  log "installing: ${missing[*]}"
  # Package postinst scripts try to start the services through invoke-rc.d; in a
  # container without init they only print "could not determine current runlevel"
  # (harmless).  --no-install-recommends avoids ~30 extra plugin packages.
  DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends "${missing[@]}"
}

preflight() {
  need_root
  for b in munged munge unmunge slurmctld slurmd sbatch srun sinfo squeue scontrol scancel runuser getent; do
    command -v "$b" >/dev/null || die "$b not found (run: $0 install)"
  done
  # With CommunicationParameters=NoInAddrAny,NoCtldInAddrAny every Slurm listener
  # (slurmctld, slurmd, slurmstepd, srun) binds to the first address that
  # gethostname() resolves to.  Insist on that being loopback so nothing listens
  # on a public interface.
  local addr
  addr=$(getent ahostsv4 "$HOST_FULL" | awk 'NR==1{print $1}' || true)
  if [[ "$addr" != 127.* ]]; then
    if [ "${SLURM_LOCAL_FIX_HOSTS:-0}" = 1 ]; then
      # prepend (first match wins) and rewrite in place (/etc/hosts is often a
      # bind mount in containers, so no rename); `stop` restores the original.
      log "hostname $HOST_FULL resolves to '${addr:-nothing}'; prepending '127.0.0.1 $HOST_FULL' to /etc/hosts"
      mkdir -p "$BASE"
      [ -e "$BASE/hosts.orig" ] || cp /etc/hosts "$BASE/hosts.orig"
      { printf '127.0.0.1 %s %s # local-cluster.sh\n' "$HOST_FULL" "$NODE"; cat "$BASE/hosts.orig"; } >"$BASE/hosts.new"
      cat "$BASE/hosts.new" >/etc/hosts
      addr=$(getent ahostsv4 "$HOST_FULL" | awk 'NR==1{print $1}' || true)
    fi
    # note: getaddrinfo(AI_ADDRCONFIG), used by Slurm and getent ahostsv4, returns
    # nothing at all when the machine has no non-loopback IPv4 address.
    [[ "$addr" == 127.* ]] || die "hostname '$HOST_FULL' resolves to '${addr:-nothing}', not loopback; add '127.0.0.1 $HOST_FULL' at the top of /etc/hosts (or set SLURM_LOCAL_FIX_HOSTS=1)"
  fi
  BIND_ADDR=$addr
}

write_config() {
  mkdir -p "$BASE"/{etc,state,spool,log,run,munge,jobs}
  chmod 755 "$BASE"
  cat >"$SLURM_CONF" <<EOF
# generated by local-cluster.sh
ClusterName=localci
SlurmctldHost=${NODE}(${BIND_ADDR})
SlurmctldPort=${CTLD_PORT}
SlurmdPort=${SLURMD_PORT}
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=${MUNGE_SOCK}
# bind every daemon/client socket to the hostname's (loopback) address, not 0.0.0.0
CommunicationParameters=NoInAddrAny,NoCtldInAddrAny
StateSaveLocation=${BASE}/state
SlurmdSpoolDir=${BASE}/spool
SlurmctldPidFile=${BASE}/run/slurmctld.pid
SlurmdPidFile=${BASE}/run/slurmd.pid
SlurmctldLogFile=${BASE}/log/slurmctld.log
SlurmdLogFile=${BASE}/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
# no cgroups, no systemd, no slurmdbd
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MailProg=/bin/true
JobCompType=jobcomp/filetxt
JobCompLoc=${BASE}/log/jobcomp.txt
MpiDefault=none
SwitchType=switch/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
ReturnToService=2
SlurmctldTimeout=30
SlurmdTimeout=30
InactiveLimit=0
MinJobAge=300
KillWait=5
Waittime=0
NodeName=${NODE} NodeAddr=${BIND_ADDR} CPUs=${CPUS} State=UNKNOWN
PartitionName=debug Nodes=${NODE} Default=YES MaxTime=INFINITE State=UP
EOF
}

# pid_alive PIDFILE COMM : true if the pid in PIDFILE is alive and is COMM
pid_alive() {
  local pid
  [ -s "$1" ] || return 1
  pid=$(cat "$1")
  [ -d "/proc/$pid" ] && [ "$(cat "/proc/$pid/comm" 2>/dev/null)" = "$2" ]
}

start_munged() {
  if pid_alive "$BASE/run/munged.pid" munged; then log "munged already running"; return 0; fi
  # private key + socket; munged refuses insecure permissions, so everything is
  # owned by the Debian 'munge' user and not group/world writable.
  if [ ! -s "$BASE/munge/munge.key" ]; then
    dd if=/dev/urandom of="$BASE/munge/munge.key" bs=1024 count=1 status=none
  fi
  chown -R munge:munge "$BASE/munge"
  chmod 400 "$BASE/munge/munge.key"
  chmod 755 "$BASE/munge"   # clients (root, job users) must reach the socket
  runuser -u munge -- munged \
    --socket="$MUNGE_SOCK" --key-file="$BASE/munge/munge.key" \
    --pid-file="$BASE/munge/munged.pid" --log-file="$BASE/munge/munged.log" \
    --seed-file="$BASE/munge/munged.seed"
  wait_for 10 "munged pid file" test -s "$BASE/munge/munged.pid" || { tail -n 20 "$BASE/munge/munged.log" >&2; die "munged did not start"; }
  cp "$BASE/munge/munged.pid" "$BASE/run/munged.pid"
  munge -n -S "$MUNGE_SOCK" | unmunge -S "$MUNGE_SOCK" >/dev/null || die "munge/unmunge round trip failed"
  log "munged up (pid $(cat "$BASE/run/munged.pid"))"
}

start_slurmctld() {
  if pid_alive "$BASE/run/slurmctld.pid" slurmctld; then log "slurmctld already running"; return 0; fi
  rm -f "$BASE/run/slurmctld.pid"
  # -c: start with clean state (no jobs/nodes recovered from a previous run)
  slurmctld -c -f "$SLURM_CONF" || { tail -n 30 "$BASE/log/slurmctld.log" >&2; die "slurmctld failed to start"; }
  wait_for "$TIMEOUT" "scontrol ping" bash -c 'scontrol ping | grep -q "is UP"' \
    || { tail -n 30 "$BASE/log/slurmctld.log" >&2; die "slurmctld not responding"; }
  log "slurmctld up (pid $(cat "$BASE/run/slurmctld.pid"))"
}

start_slurmd() {
  if pid_alive "$BASE/run/slurmd.pid" slurmd; then log "slurmd already running"; return 0; fi
  rm -f "$BASE/run/slurmd.pid"
  slurmd -f "$SLURM_CONF" -N "$NODE" || { tail -n 30 "$BASE/log/slurmd.log" >&2; die "slurmd failed to start"; }
  wait_for "$TIMEOUT" "node $NODE idle" bash -c "sinfo -h -n '$NODE' -o %T | grep -qx idle" \
    || { sinfo -N -l >&2 || true; tail -n 30 "$BASE/log/slurmd.log" >&2; die "node never became idle"; }
  log "slurmd up (pid $(cat "$BASE/run/slurmd.pid")), node $NODE idle"
}

check_listeners() {
  # every TCP listener owned by our daemons must be on a loopback address
  local pids bad
  pids=$(cat "$BASE/run/slurmctld.pid" "$BASE/run/slurmd.pid" 2>/dev/null | paste -sd'|')
  [ -n "$pids" ] || return 0
  command -v ss >/dev/null || { log "ss (iproute2) not installed; skipping listener check"; return 0; }
  ss -Hltnp | grep -E "pid=($pids)," | awk '{print "  listener:", $4, $6}' >&2 || true
  bad=$(ss -Hltnp | grep -E "pid=($pids)," | awk '$4 !~ /^(127\.|\[::1\])/' || true)
  [ -z "$bad" ] || die "non-loopback listener(s): $bad"
}

cmd_start() {
  preflight
  if ! pid_alive "$BASE/run/slurmctld.pid" slurmctld; then
    # fresh cluster: no jobs, job ids, node state or job records from earlier runs
    rm -rf "$BASE/state" "$BASE/spool" "$BASE/log"
  fi
  write_config
  start_munged
  start_slurmctld
  start_slurmd
  check_listeners
  log "cluster ready; in other shells: export SLURM_CONF=$SLURM_CONF"
  echo "export SLURM_CONF=$SLURM_CONF"
}

as_user() {
  if [ "$TEST_USER" = root ]; then "$@"; else runuser -u "$TEST_USER" -- env SLURM_CONF="$SLURM_CONF" "$@"; fi
}

cmd_smoke() {
  preflight >/dev/null
  sinfo
  local h
  h=$(as_user srun -N1 -n1 hostname)
  log "srun hostname -> $h"
  [ "$h" = "$HOST_FULL" ] || [ "$h" = "$NODE" ] || die "unexpected srun output '$h'"

  local out="$BASE/jobs/array-$$"
  rm -rf "$out"; mkdir -p "$out"
  [ "$TEST_USER" = root ] || chown "$TEST_USER" "$out"
  cat >"$out/job.sh" <<'EOF'
#!/bin/bash
#SBATCH --job-name=array-smoke
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --time=00:05:00
echo "task=${SLURM_ARRAY_TASK_ID} job=${SLURM_ARRAY_JOB_ID} host=$(hostname) user=$(id -un)" > "result_${SLURM_ARRAY_TASK_ID}.txt"
sleep 2
EOF
  chmod 755 "$out/job.sh"
  local jid
  jid=$(as_user sbatch --parsable --array=0-3 --chdir="$out" --output="$out/slurm-%A_%a.out" "$out/job.sh")
  jid=${jid%%;*}
  log "submitted array job $jid"
  squeue
  # accounting is off, so no sacct: poll squeue until the array has left the queue
  wait_for 120 "array job $jid to finish" bash -c "[ -z \"\$(squeue -h -j $jid 2>/dev/null)\" ]" \
    || { squeue; die "array job did not finish"; }
  # scontrol still knows finished jobs for MinJobAge seconds
  scontrol -o show job "$jid" | grep -o 'JobId=[0-9]* ArrayJobId=[0-9]* ArrayTaskId=[0-9]*\|JobState=[A-Z]*\|ExitCode=[0-9:]*' | paste - - - >&2 || true
  local states
  states=$(scontrol -o show job "$jid" | grep -o 'JobState=[A-Z]*' | sort | uniq -c | tr -s ' ')
  log "array task states:$states"
  [ "$(scontrol -o show job "$jid" | grep -c 'JobState=COMPLETED')" = 4 ] || die "not all 4 array tasks COMPLETED"
  local i
  for i in 0 1 2 3; do
    [ -s "$out/result_$i.txt" ] || die "missing $out/result_$i.txt"
    grep -q "^task=$i job=$jid " "$out/result_$i.txt" || die "bad content in result_$i.txt"
    cat "$out/result_$i.txt"
  done
  log "smoke test passed (outputs in $out)"
}

stop_pid() { # stop_pid NAME PIDFILE
  local name=$1 pf=$2 pid
  pid_alive "$pf" "$name" || { log "$name not running"; rm -f "$pf"; return 0; }
  pid=$(cat "$pf")
  kill -TERM "$pid"
  local end=$((SECONDS + 20))
  while [ -d "/proc/$pid" ] && [ "$SECONDS" -lt "$end" ]; do sleep 0.2; done
  if [ -d "/proc/$pid" ]; then log "$name ($pid) ignored SIGTERM, sending SIGKILL"; kill -KILL "$pid" || true; fi
  rm -f "$pf"
  log "stopped $name ($pid)"
}

cmd_stop() {
  need_root
  if pid_alive "$BASE/run/slurmctld.pid" slurmctld; then
    local jobs
    jobs=$(squeue -h -o %A 2>/dev/null | paste -sd' ' || true)
    if [ -n "$jobs" ]; then
      log "cancelling jobs: $jobs"
      # shellcheck disable=SC2086
      scancel $jobs || true
      # shellcheck disable=SC2016  # expanded by the inner bash
      wait_for 30 "queue to drain" bash -c '[ -z "$(squeue -h 2>/dev/null)" ]' || true
    fi
  fi
  stop_pid slurmd "$BASE/run/slurmd.pid"
  stop_pid slurmctld "$BASE/run/slurmctld.pid"
  stop_pid munged "$BASE/run/munged.pid"
  if [ -e "$BASE/hosts.orig" ]; then
    cat "$BASE/hosts.orig" >/etc/hosts && rm -f "$BASE/hosts.orig" "$BASE/hosts.new"
    log "restored /etc/hosts"
  fi
}

cmd_status() {
  local d
  for d in munged slurmctld slurmd; do
    if pid_alive "$BASE/run/$d.pid" "$d"; then echo "$d: running (pid $(cat "$BASE/run/$d.pid"))"; else echo "$d: stopped"; fi
  done
  if pid_alive "$BASE/run/slurmctld.pid" slurmctld; then sinfo; squeue; fi
}

case "${1:-}" in
  install) cmd_install ;;
  start)
    # on failure, do not leave half a cluster behind
    # shellcheck disable=SC2154  # rc is assigned inside the trap
    trap 'rc=$?; if [ "$rc" != 0 ]; then cmd_stop || true; fi; exit $rc' EXIT
    cmd_start
    ;;
  smoke) cmd_smoke ;;
  stop) cmd_stop ;;
  status) cmd_status ;;
  all)
    cmd_install
    # shellcheck disable=SC2154  # rc is assigned inside the trap
    trap 'rc=$?; cmd_stop || true; exit $rc' EXIT
    cmd_start
    cmd_smoke
    ;;
  *) echo "usage: $0 {install|start|smoke|stop|status|all}" >&2; exit 2 ;;
esac
