#!/usr/bin/env bash
# Campaign throughput on 1 worker against 2 workers, side by side.
#
# A campaign of J equal jobs (same rate, different seeds; N and protocol below)
# runs with --jobs 1 and with --jobs 2 into fresh databases, alternately, REPS
# times. Prints each run's wall time, the median jobs per minute of each pool
# size, and the ratio (2 workers / 1 worker; ideal 2.0). Each run also prints
# the orchestration overhead line of `sweep run` (checkpoints, events, SQLite).
#
# Usage: scripts/bench-workers.sh        (REPS=3 JOBS=8 PARTICLES=300 by default)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
REPS="${REPS:-3}"
JOBS="${JOBS:-8}"
PARTICLES="${PARTICLES:-300}"
cargo build --release --quiet
bin="$root/target/release/sweep"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
cat > "$tmp/equal.json" <<JSON
{
  "name": "equal-jobs",
  "description": "$JOBS equal jobs for the worker-scaling benchmark",
  "particles": $PARTICLES,
  "protocol": { "pre_relax_ns": 1.0, "post_relax_ns": 2.0 },
  "rates": [ { "name": "v1", "strain_per_step": 1e-5, "seeds": $JOBS } ]
}
JSON
declare -a one two
for rep in $(seq 1 "$REPS"); do
  for workers in 1 2; do
    db="$tmp/run-$rep-$workers.sqlite"
    start=$(date +%s.%N)
    "$bin" run "$tmp/equal.json" --db "$db" --jobs "$workers" 2> "$tmp/log"
    end=$(date +%s.%N)
    wall=$(awk -v a="$start" -v b="$end" 'BEGIN {print b - a}')
    overhead=$(grep '^time:' "$tmp/log" || true)
    printf 'rep %d, %d worker(s): %.2f s  (%s)\n' "$rep" "$workers" "$wall" "$overhead"
    if [ "$workers" = 1 ]; then one+=("$wall"); else two+=("$wall"); fi
  done
done
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END {print (NR%2 ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2)}'; }
m1=$(median "${one[@]}")
m2=$(median "${two[@]}")
printf 'median wall: 1 worker %.2f s, 2 workers %.2f s\n' "$m1" "$m2"
awk -v j="$JOBS" -v a="$m1" -v b="$m2" \
  'BEGIN {printf "throughput: 1 worker %.2f jobs/min, 2 workers %.2f jobs/min, ratio %.3f\n", j*60/a, j*60/b, a/b}'
