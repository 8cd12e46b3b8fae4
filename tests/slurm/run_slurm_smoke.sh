#!/usr/bin/env bash
# A real one-node SLURM on localhost, and the workflow run through it with profiles/slurm.
#
# Installs Debian's slurm-wlm and munge when missing (apt, --no-install-recommends), writes a
# munge key (only if there is none) and a slurm.conf for this host in a temporary folder,
# starts munged (unless one runs already), slurmctld and slurmd, runs a tiny sweep
# (tests/slurm/slurm_config.yaml: one 1-rank scene, one 2-rank MPI scene) with
#   snakemake --profile profiles/slurm --workflow-profile none
# and checks that every job went through SLURM: the plugin's sbatch submissions, SLURM's own
# job-completion log (no slurmdbd here, so no sacct: jobcomp/filetxt records each job), srun
# in the MPI job's log. The daemons it started are stopped on exit, whatever happens.
#
# Needs root (it installs packages and starts daemons). Usage:
#   bash tests/slurm/run_slurm_smoke.sh [WORKDIR]     (default: a new temporary folder)
# Environment: GRANFLOW_SLURM_KEEP=1 keeps WORKDIR; GRANFLOW_SLURM_CONFIG=<yaml> another sweep;
# GRANFLOW_SLURM_TIMEOUT (s, default 300) bounds the snakemake run.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
start=$(date +%s)
say() { echo "slurm-smoke [$(( $(date +%s) - start )) s]: $*"; }

[ "$(id -u)" -eq 0 ] || { echo "slurm-smoke: needs root (apt-get, daemons)" >&2; exit 2; }

# --- software -------------------------------------------------------------------------
need_apt=()
for pair in slurmctld:slurm-wlm slurmd:slurm-wlm munged:munge; do
  command -v "${pair%%:*}" >/dev/null 2>&1 || need_apt+=("${pair#*:}")
done
# srun starts OpenMPI programs (LIGGGHTS) through PMIx: Debian's mpi/pmix plugin opens
# pmix2/lib/libpmix.so, which only libpmix-dev ships; without it even a 1-rank LIGGGHTS
# dies in MPI_Init inside a job step
pmix_so="/usr/lib/$(uname -m)-linux-gnu/pmix2/lib/libpmix.so"
[ -e "$pmix_so" ] || need_apt+=(libpmix-dev)
if [ ${#need_apt[@]} -gt 0 ]; then
  say "installing with apt: $(printf '%s\n' "${need_apt[@]}" | sort -u | tr '\n' ' ')"
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
    $(printf '%s\n' "${need_apt[@]}" | sort -u) >/dev/null
fi
GRANFLOW_EXTRAS=slurm bash "$root/setup.sh" | sed 's/^/  /'
snakemake="$root/.venv/bin/snakemake"

# --- work folder, cleanup --------------------------------------------------------------
work_given="${1:-}"
work="${1:-$(mktemp -d /tmp/granflow-slurm.XXXXXX)}"
mkdir -p "$work"/{etc,state,spool,log,run,wf/config}
chmod 755 "$work"
pids_to_stop=()
cleanup() {
  local rc=$?
  set +e
  if [ "${conf_written:-0}" = 1 ] && [ -n "$(squeue -h -o %i 2>/dev/null)" ]; then
    # jobs left by a failed run: cancel them, so no job step (LIGGGHTS) outlives slurmd
    scancel --full $(squeue -h -o %i) 2>/dev/null
    for _ in $(seq 100); do [ -z "$(squeue -h -t R,CG,PD -o %i 2>/dev/null)" ] && break; sleep 0.2; done
  fi
  stopped=()
  for pidfile in "${pids_to_stop[@]}"; do  # read every pid first: daemons delete the files
    pid="$(cat "$pidfile" 2>/dev/null || true)"
    [ -n "$pid" ] && stopped+=("$pid")
  done
  for pid in "${stopped[@]}"; do kill "$pid" 2>/dev/null || true; done
  for pid in "${stopped[@]}"; do  # wait for them; then insist
    for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -9 "$pid" 2>/dev/null || true
  done
  [ ${#stopped[@]} -gt 0 ] && echo "slurm-smoke: daemons stopped: pids ${stopped[*]}"
  if [ "${conf_written:-0}" = 1 ]; then
    cp "$conf" "$work/etc/slurm.conf" 2>/dev/null || true
    rm -f "$conf"
    [ "${conf_saved:-0}" = 1 ] && mv "$work/etc/slurm.conf.orig" "$conf"
  fi
  if [ "$rc" -ne 0 ]; then
    for f in "$work"/log/slurmctld.log "$work"/log/slurmd.log; do
      [ -f "$f" ] && { echo "--- tail of $f"; tail -n 25 "$f"; }
    done
  fi
  if [ "${GRANFLOW_SLURM_KEEP:-0}" != 1 ] && [ -z "$work_given" ]; then rm -rf "$work"; fi
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# --- munge -----------------------------------------------------------------------------
if ! munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
  install -d -o munge -g munge -m 700 /etc/munge /var/lib/munge
  install -d -o munge -g munge -m 755 /run/munge
  install -d -o munge -g munge -m 700 /var/log/munge
  if [ ! -s /etc/munge/munge.key ]; then
    dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 status=none
  fi
  chown munge:munge /etc/munge/munge.key && chmod 400 /etc/munge/munge.key
  runuser -u munge -- /usr/sbin/munged
  pids_to_stop+=(/run/munge/munged.pid)
  for _ in $(seq 50); do munge -n 2>/dev/null | unmunge >/dev/null 2>&1 && break; sleep 0.1; done
  say "munged started"
else
  say "munged already running: using it (and leaving it running)"
fi
munge -n | unmunge | grep -q 'STATUS: *Success' || { echo "munge does not work" >&2; exit 1; }

# --- slurm.conf ------------------------------------------------------------------------
host="$(hostname -s)"
free_port() { python3 -c 'import socket; s=socket.socket(); s.bind(("", 0)); print(s.getsockname()[1])'; }
ctld_port="$(free_port)"; slurmd_port="$(free_port)"
read -r cpus mem < <(slurmd -C | sed -n 's/.*CPUs=\([0-9]*\).*RealMemory=\([0-9]*\).*/\1 \2/p')
mem=$(( mem * 9 / 10 ))   # a little under the real memory, or slurmd drains the node
# twice the cores (SlurmdParameters=config_overrides): most jobs of the sweep (figures,
# fits) are a Python start-up each, so the test runs 4 of them at once on 2 cores
cpus=$(( cpus * 2 ))
# The plugin's job step drops SLURM_* variables (SLURM_CONF too) before its inner srun, so
# the config must be where every SLURM command looks: /etc/slurm/slurm.conf. One already
# there is set aside and put back on exit.
conf=/etc/slurm/slurm.conf
mkdir -p /etc/slurm
if [ -e "$conf" ] || [ -L "$conf" ]; then
  mv "$conf" "$work/etc/slurm.conf.orig"; conf_saved=1
fi
conf_written=1
cat > "$conf" <<EOF
ClusterName=granflow
SlurmctldHost=$host
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldLogFile=$work/log/slurmctld.log
SlurmdLogFile=$work/log/slurmd.log
SlurmctldPidFile=$work/run/slurmctld.pid
SlurmdPidFile=$work/run/slurmd.pid
ProctrackType=proctrack/pgid
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/filetxt
JobCompLoc=$work/log/jobcomp.txt
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
MpiDefault=pmix
SlurmdParameters=config_overrides
ReturnToService=2
MinJobAge=300
SchedulerType=sched/backfill
SlurmctldTimeout=30
SlurmdTimeout=30
NodeName=$host CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=main Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF

# --- daemons ---------------------------------------------------------------------------
pids_to_stop+=("$work/run/slurmd.pid" "$work/run/slurmctld.pid")
slurmctld -f "$conf"
for _ in $(seq 100); do scontrol ping 2>/dev/null | grep -q UP && break; sleep 0.2; done
slurmd -f "$conf"
for _ in $(seq 150); do
  sinfo -h -N -o '%T' 2>/dev/null | grep -qE '^idle' && break; sleep 0.2
done
sinfo -h -N -o '%N %T %c' | grep -q idle || { sinfo -N; echo "node not idle" >&2; exit 1; }
say "slurmctld and slurmd up on $host (ports $ctld_port/$slurmd_port): $(sinfo -h -N -o '%N %T, %c CPUs')"

# --- the workflow through SLURM ---------------------------------------------------------
cp "${GRANFLOW_SLURM_CONFIG:-$here/slurm_config.yaml}" "$work/wf/config/config.yaml"
say "snakemake --profile profiles/slurm --workflow-profile none"
set +e
( cd "$work/wf" && timeout -k 10 "${GRANFLOW_SLURM_TIMEOUT:-300}" "$snakemake" -s "$root/Snakefile" --profile "$root/profiles/slurm" \
    --workflow-profile none --jobs 4 --latency-wait 5 --retries 0 \
    --slurm-status-command squeue --slurm-no-account \
    --slurm-init-seconds-before-status-checks 5 \
    --default-resources slurm_partition=main runtime=10 mem_mb_per_cpu=500 \
    --set-resources simulate:runtime=10 simulate:mem_mb_per_cpu=500 \
                    reduce_profiles:runtime=10 reduce_profiles:mem_mb_per_cpu=1000 \
  ) > "$work/snakemake.log" 2>&1
smk_rc=$?
set -e
if [ $smk_rc -ne 0 ]; then
  tail -n 60 "$work/snakemake.log"
  for f in "$work"/wf/.snakemake/slurm_logs/rule_*/*/*.log; do
    [ -f "$f" ] && { echo "--- $f"; tail -n 20 "$f"; }
  done
  echo "slurm-smoke: snakemake failed ($smk_rc)" >&2; exit 1
fi
say "snakemake finished"

# --- evidence that the jobs went through SLURM -------------------------------------------
fail() { echo "slurm-smoke: FAIL: $*" >&2; exit 1; }
n_nc=$(find "$work/wf/results/scenes" -name profiles.nc | wc -l)
n_sim=$(grep -c '^rule simulate:' "$work/snakemake.log" || true)
n_red=$(grep -c '^rule reduce_profiles:' "$work/snakemake.log" || true)
n_sub=$(grep -c 'has been submitted with SLURM jobid' "$work/snakemake.log" || true)
[ "$n_nc" -ge 2 ] || fail "expected 2 profiles.nc, found $n_nc"
n_jobs=$(grep -cE '^(rule|localrule) [a-z_]+:' "$work/snakemake.log" || true)
n_local=$(grep -cE '^localrule [a-z_]+:' "$work/snakemake.log" || true)
n_all=$(grep -cE '^rule all:' "$work/snakemake.log" || true)   # no action: run in place
[ "$n_sim" -ge 2 ] && [ "$n_red" -ge 2 ] && [ "$n_sub" -eq $(( n_jobs - n_local - n_all )) ] \
  || fail "$n_sub SLURM submissions for $n_jobs jobs ($n_sim simulate, $n_red reduce_profiles)"
jobcomp="$work/log/jobcomp.txt"
[ -f "$jobcomp" ] || fail "no SLURM job-completion log"
n_done=$(grep -c 'JobState=COMPLETED' "$jobcomp" || true)
[ "$n_done" -ge "$n_sub" ] || fail "SLURM completed $n_done jobs, Snakemake submitted $n_sub"
echo "SLURM jobs (squeue, kept for MinJobAge; comment = rule and wildcards):"
squeue -h -t all -o '  job %i %T %C CPUs %k' 2>/dev/null || true
echo "SLURM job-completion log:"
sed -E 's/.*JobId=([0-9]+) .*JobState=([A-Z]+) .*StartTime=([^ ]+) EndTime=([^ ]+) NodeList=([^ ]+) .*ProcCnt=([0-9]+) .*/  job \1 \2 on \5, \6 CPUs, \3 .. \4/' "$jobcomp"
# the 2-rank scene: a 2-CPU SLURM job, srun as the launcher, LIGGGHTS on a 2 x 1 x 1 grid
grep -q 'ProcCnt=2 ' "$jobcomp" || fail "no 2-CPU (2-rank) job in SLURM's log"
n_steps=$(grep -c 'launch task StepId=' "$work/log/slurmd.log" || true)
mpi_log=$(grep -rl --include='*.log' "2 MPI rank(s) with 'srun'" "$work"/wf/logs/simulate 2>/dev/null | head -1)
[ -n "$mpi_log" ] || fail "no simulate job ran LIGGGHTS on 2 ranks with srun"
grep -rqs "2 by 1 by 1 MPI processor grid" "$work/wf/results" \
  || fail "LIGGGHTS did not report a 2 x 1 x 1 processor grid"
say "PASS: $n_sub jobs through SLURM ($n_done completed in SLURM's log, $n_steps srun steps), MPI scene on 2 ranks via srun"
