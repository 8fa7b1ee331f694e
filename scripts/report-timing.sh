#!/usr/bin/env bash
# Time `sweep report` (issue 19): the median wall time of RUNS runs on a copy
# of DB in two states, interleaved so the machine's load weighs on both:
#   computed  the analysis is not stored (or not current): the report runs
#             it for the page (default options, 200 bootstrap resamples);
#   stored    after `sweep analyze` on the copy: the report reads it back.
# The page says which it did; its size is printed too.
# Usage: scripts/report-timing.sh DB [RUNS] [CAMPAIGN]
set -euo pipefail
db=$1 runs=${2:-5} campaign=${3:-}
sweep=${SWEEP:-target/release/sweep}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
args=()
[ -n "$campaign" ] && args=(--campaign "$campaign")
# Copies, so that the database given is only read (its WAL too, if any).
for state in computed stored; do
  cp "$db" "$tmp/$state.sqlite"
  [ -f "$db-wal" ] && cp "$db-wal" "$tmp/$state.sqlite-wal"
done
"$sweep" analyze --db "$tmp/stored.sqlite" "${args[@]}" >/dev/null 2>&1
for _ in $(seq "$runs"); do
  for state in computed stored; do
    start=$(date +%s%N)
    "$sweep" report --db "$tmp/$state.sqlite" "${args[@]}" --out "$tmp/$state.html" >/dev/null
    echo "$state $(( ($(date +%s%N) - start) / 1000000 ))"
  done
done > "$tmp/times"
median() { grep "^$1 " "$tmp/times" | awk '{print $2}' | sort -n | awk '{v[NR]=$1} END {print v[int((NR+1)/2)]}'; }
samples=$("$sweep" query --db "$db" --format csv "SELECT COUNT(*) FROM samples" | tail -1)
jobs=$("$sweep" query --db "$db" --format csv "SELECT COUNT(*) FROM jobs" | tail -1)
echo "$db: $jobs jobs, $samples samples; median of $runs runs of sweep report"
for state in computed stored; do
  said=$(grep -o 'Analysis: [a-z ]*' "$tmp/$state.html" | head -1)
  all=$(grep "^$state " "$tmp/times" | awk '{printf "%s%.2f", (NR>1?" ":""), $2/1000}')
  printf '%-9s %6.2f s  (runs: %s s; page %s bytes; the page says "%s")\n' \
    "$state" "$(echo "$(median "$state")" | awk '{print $1/1000}')" "$all" "$(stat -c %s "$tmp/$state.html")" "$said"
done
