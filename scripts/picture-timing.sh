#!/usr/bin/env bash
# Time `sweep snapshot` drawing a job's packing (issue 17): the median wall
# time of RUNS runs of the PNG, of the SVG, and of the same command writing
# only the contacts (restore and snapshot, without a picture), and the sizes
# of the files. Usage: scripts/picture-timing.sh DB RATE SEED [RUNS]
set -euo pipefail
db=$1 rate=$2 seed=$3 runs=${4:-7}
sweep=${SWEEP:-target/release/sweep}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
median() { sort -g | awk '{v[NR]=$1} END {print v[int((NR+1)/2)]}'; }
time_of() {
  for _ in $(seq "$runs"); do
    start=$(date +%s.%N)
    "$sweep" snapshot --db "$db" --rate "$rate" --seed "$seed" "$@" 2>/dev/null
    python3 -c "import sys; print(f\"{float(sys.argv[1]) - float(sys.argv[2]):.3f}\")" "$(date +%s.%N)" "$start"
  done | median
}
echo "restore + snapshot only: $(time_of --contacts "$out/c.csv") s (median of $runs)"
echo "png: $(time_of --png "$out/p.png") s, $(stat -c %s "$out/p.png") bytes"
echo "svg: $(time_of --svg "$out/p.svg") s, $(stat -c %s "$out/p.svg") bytes"
