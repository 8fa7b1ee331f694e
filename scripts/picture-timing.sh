#!/usr/bin/env bash
# Time `sweep snapshot` drawing a job's packing (issue 17): the median wall
# time of RUNS runs of the same command writing only the contacts (restore
# and snapshot, no picture), the PNG and the SVG, interleaved so that the
# machine's load weighs on all three alike, and the sizes of the files.
# Usage: scripts/picture-timing.sh DB RATE SEED [RUNS]
set -euo pipefail
db=$1 rate=$2 seed=$3 runs=${4:-15}
sweep=${SWEEP:-target/release/sweep}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
for _ in $(seq "$runs"); do
  for kind in none png svg; do
    case $kind in
      none) extra=(--contacts /dev/null) ;;
      png) extra=(--png "$out/p.png") ;;
      svg) extra=(--svg "$out/p.svg") ;;
    esac
    start=$(date +%s%N)
    "$sweep" snapshot --db "$db" --rate "$rate" --seed "$seed" "${extra[@]}" 2>/dev/null
    echo "$kind $(( ($(date +%s%N) - start) / 1000 ))"
  done
done > "$out/times"
median() { grep "^$1 " "$out/times" | awk '{print $2}' | sort -n | awk '{v[NR]=$1} END {print v[int((NR+1)/2)]}'; }
none=$(median none) png=$(median png) svg=$(median svg)
echo "median of $runs runs: restore + snapshot $((none / 1000)) ms"
echo "png: $((png / 1000)) ms, drawing and encoding $(((png - none) / 1000)) ms, $(stat -c %s "$out/p.png") bytes"
echo "svg: $((svg / 1000)) ms, drawing and writing $(((svg - none) / 1000)) ms, $(stat -c %s "$out/p.svg") bytes"
