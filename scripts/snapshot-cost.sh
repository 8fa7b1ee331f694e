#!/usr/bin/env bash
# What snapshots cost: one job of the study's model (N = 1000, v1, seed 1,
# 1 ns + compression + 3 ns) run by `sweep run` without and with a spec's
# `snapshots` (every phase end, seven densities, two points per decade of
# the relaxation), alternating, REPS times each, on fresh databases.
#
# usage: scripts/snapshot-cost.sh            (REPS=3 by default)
#        REPS=5 SWEEP=path/to/sweep scripts/snapshot-cost.sh
#
# Prints per run the wall time of `sweep run`, the database size and the
# snapshots' count and bytes, then the medians and the ratio of the wall
# times (with / without). The machine may be shared: read the spread too.
set -euo pipefail
cd "$(dirname "$0")/.."
REPS=${REPS:-3}
SWEEP=${SWEEP:-target/release/sweep}
[[ -x "$SWEEP" ]] || cargo build --release
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

spec() { # name, snapshots JSON (or empty)
  local extra=""
  [[ -n "$2" ]] && extra=", \"snapshots\": $2"
  cat >"$work/$1.json" <<EOF
{
  "name": "snapshot-cost-$1",
  "particles": 1000,
  "protocol": { "pre_relax_ns": 1.0, "post_relax_ns": 3.0 },
  "rates": [{ "name": "v1", "strain_per_step": 1e-5, "seeds": [1] }]$extra
}
EOF
}
spec off ""
spec on '{ "phase_ends": true, "densities": [0.6, 0.65, 0.7, 0.75, 0.8, 0.85, 0.9],
           "relaxation": { "first_ns": 0.01, "per_decade": 2 } }'

printf '%-4s %4s %10s %10s %10s %12s\n' case rep wall_s db_KiB snapshots snapshot_KiB
declare -A walls
for rep in $(seq 1 "$REPS"); do
  for case in off on; do
    db="$work/$case-$rep.sqlite"
    start=$(date +%s.%N)
    "$SWEEP" run "$work/$case.json" --db "$db" --jobs 1 >/dev/null 2>&1
    end=$(date +%s.%N)
    wall=$(echo "$end - $start" | bc -l)
    walls[$case]+="$wall "
    read -r n bytes < <("$SWEEP" query --db "$db" --format csv \
      "SELECT COUNT(*), COALESCE(SUM(length(state)), 0) FROM snapshots" | tail -n +2 | tr ',' ' ')
    size=$(( $(stat -c %s "$db") / 1024 ))
    printf '%-4s %4d %10.2f %10d %10d %12.1f\n' "$case" "$rep" "$wall" "$size" "$n" "$(echo "$bytes / 1024" | bc -l)"
  done
done
median() { tr ' ' '\n' | grep -v '^$' | sort -g | awk '{a[NR]=$1} END {print (NR%2 ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2)}'; }
off=$(echo "${walls[off]}" | median)
on=$(echo "${walls[on]}" | median)
printf 'median wall: without %.2f s, with %.2f s, ratio %.3f\n' "$off" "$on" "$(echo "$on / $off" | bc -l)"
