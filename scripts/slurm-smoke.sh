#!/usr/bin/env bash
# The smoke campaign (sweeps/smoke.json, 8 jobs) as a Slurm array of 4 tasks on
# a local single-node cluster, against `sweep run` on the same machine: wall
# times (submission to the last task's end, then the merge) and the samples
# hash of both (issue 16). Runs the pair REPEATS times, alternating, and
# prints the medians. As root (the cluster's daemons); about a minute.
#
#   scripts/slurm-smoke.sh [REPEATS]        # default 3
set -euo pipefail
cd "$(dirname "$0")/.."
repeats=${1:-3}
source scripts/slurm/session.sh smoke

now() { date +%s.%N; }
echo "repeat  sweep-run-s  array-s  merge-s  hash(run)         hash(array)"
for k in $(seq 1 "$repeats"); do
  t0=$(now)
  "$S" run sweeps/smoke.json --db "$work/run-$k.sqlite" 2>/dev/null
  t1=$(now)
  id=$("$S" submit sweeps/smoke.json --slurm --tasks 4 --db "$work/array-$k.sqlite" |
    sed -n 's/^submitted Slurm array job \([0-9]*\).*/\1/p')
  while [ -n "$(squeue -h -j "$id")" ]; do sleep 0.1; done
  t2=$(now)
  "$S" merge --db "$work/array-$k.sqlite" >/dev/null
  t3=$(now)
  printf '%-7s %-12.2f %-8.2f %-8.2f %s  %s\n' "$k" "$(echo "$t1 - $t0" | bc)" \
    "$(echo "$t2 - $t1" | bc)" "$(echo "$t3 - $t2" | bc)" \
    "$(samples_hash "$work/run-$k.sqlite")" "$(samples_hash "$work/array-$k.sqlite")"
done | tee "$work/table"
median() { sort -n | awk '{ v[NR] = $1 } END { print v[int((NR + 1) / 2)] }'; }
run=$(awk '{ print $2 }' "$work/table" | median)
array=$(awk '{ print $3 }' "$work/table" | median)
merge=$(awk '{ print $4 }' "$work/table" | median)
echo "median: sweep run $run s, 4-task array $array s (then merge $merge s), ratio $(echo "scale=2; $array / $run" | bc)"
