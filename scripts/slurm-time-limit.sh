#!/usr/bin/env bash
# A Slurm task that reaches its time limit (issue 16): one job of about two
# minutes (N = 1000, ε = 2e-7 per step) submitted with --time 1 (one minute).
# Slurm signals the task 15 s before the limit (--signal=B:TERM@15); the task
# checkpoints, exits with 130 and requeues itself; the requeued task resumes
# from its checkpoint (this script lets it start at once instead of after
# Slurm's begin-time delay) and its samples are those of `sweep run`, bit for
# bit. As root (the cluster's daemons); about four minutes.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/slurm/session.sh limit
cat >"$work/limit.json" <<'EOF'
{
  "name": "limit",
  "particles": 1000,
  "protocol": {"pre_relax_ns": 0.05, "post_relax_ns": 0.1},
  "rates": [{"name": "slowish", "strain_per_step": 2e-7, "seeds": 1}],
  "analysis": {"reference_rate": "slowish"}
}
EOF
id=$("$S" submit "$work/limit.json" --slurm --tasks 1 --time 1 --checkpoint-every 10 --db "$work/limit.sqlite" |
  sed -n 's/^submitted Slurm array job \([0-9]*\).*/\1/p')
log=$work/limit.slurm/001/task-0.out
echo "array job $id submitted with --time 1; sweep run of the same spec meanwhile"
"$S" run "$work/limit.json" --db "$work/run.sqlite" --jobs 1 2>/dev/null
# Each run of the task is cut 15 s before its minute: the job takes two or
# three runs. A requeued task waits for Slurm's begin time (about 2 min): let
# it start at once.
while [ -n "$(squeue -h -j "$id")" ]; do
  if squeue -h -j "$id" -o %r | grep -q BeginTime; then
    scontrol update JobId="${id}_0" StartTime=now 2>/dev/null || true
  fi
  sleep 1
done
grep -E "^sweep task|signal|requeueing|resume" "$log"
requeues=$(grep -c "requeueing task 0" "$log" || true)
[ "$requeues" -ge 1 ] || { echo "the task never requeued itself:"; cat "$log"; exit 1; }
"$S" merge --db "$work/limit.sqlite" | tail -1
echo "requeued $requeues time(s) at its time limit"
echo "samples hash: sweep run $(samples_hash "$work/run.sqlite"), requeued at its time limit $(samples_hash "$work/limit.sqlite")"
