#!/usr/bin/env bash
# Cross-engine check (issue 17 item 5): LAMMPS and sweep compress the same
# initial states with the same laws; the seed ensembles of pressure and
# coordination at densities 0.80, 0.85, 0.90, 0.95 are compared within their
# scatter.
#
# usage: scripts/cross-check-lammps.sh                (SEEDS=8 N=1000)
#        SEEDS=16 N=1000 OUT=results/xcheck SWEEP=/path/to/sweep scripts/cross-check-lammps.sh
#   SEEDS  seeds 1..SEEDS                              (8)
#   N      particles                                   (1000)
#   LAWS   law sets, any of "elastic vdw"              (both)
#   OUT    directory for the runs' files and the table (a temporary one, removed)
#   SWEEP  sweep binary (target/release/sweep, built with cargo build --release if missing)
#   LMP    LAMMPS binary (lmp; Debian's lammps package is installed if missing)
#
# Law sets (both engines; how the laws are matched, and checked force by force,
# is the header of scripts/bench-vs-lammps.sh, whose decks this reuses):
#   elastic  plain Hertz + Mindlin friction, mu = 0.5, Coulomb limit
#            sweep simulate --c-h 0 --no-viscous --no-bonds --no-hamaker
#            LAMMPS scripts/lammps/pair-elastic-friction.lmp
#            initial state: sweep structure --no-hamaker (neighbours touching)
#   vdw      the same + the shifted, capped Hamaker attraction
#            sweep simulate --c-h 0 --no-viscous --no-bonds
#            LAMMPS scripts/lammps/pair-vdw.lmp (table of hamaker_table.py, 2000 points)
#            initial state: sweep structure --c-h 0 (plain-Hertz equilibrium overlap)
# (sweep's default c_H = 1.5, modified Hertz, has no LAMMPS counterpart.)
#
# Protocol, identical in both: sweep structure writes the seed's tree at density
# 0.5 as a LAMMPS data file, which both engines read (LAMMPS read_data, sweep
# simulate --init: the positions sweep grows for the seed, bit for bit), so
# both start from the same positions, at rest. No relaxation (sweep --pre-relax-ns 0 --post-relax-ns 0).
# Compression: the side shrinks by eps = 1e-5 per step, L_n = L0 (1-eps)^n, all
# positions rescaled affinely (sweep: src/engine/schedule.rs, MODEL.md §3; v =
# 2 eps/dt = 6.76e8 1/s), from 0.5 to 0.95: 32,093 steps (sweep shortens the last
# one to land on 0.95; LAMMPS's fix deform trate ln(1-eps)/dt lands 9e-6
# above). dt = 0.04 T = 29.58 fs in both. sweep rescales and then computes the
# forces within step n; LAMMPS integrates step n in the box of n-1 shrinks and
# remaps at its end, so LAMMPS's record n+1 is the state sweep has after step n
# (same box, same density to 1e-10; LAMMPS runs 32,094 steps). The first sample
# block (steps 1..100) agrees between the engines to ~1e-6 relative (elastic)
# and ~1e-4 (vdw, the table's interpolation), checked and printed every run;
# after that the trajectories are chaotic and decorrelate, so only the seed
# ensembles are comparable.
#
# Definitions (the same in both):
#   pressure  p = (P_xx + P_yy)/2, P_ab = (1/(d L^2)) sum_pairs F_a r_b, the
#             contact (virial) part only, Hamaker forces included, no kinetic
#             part (sweep: src/engine/observe.rs, MODEL.md §4; LAMMPS: compute
#             pressure NULL virial, 2D, N/m over the cell area, / d -> Pa)
#   coordination  k = 2 N_c / N, N_c the pairs with overlap h > 0 (sweep counts
#             touching or bonded pairs, and runs without bonds here; LAMMPS
#             compute contact/atom, r <= r_i + r_j, summed / N). Rattlers are
#             included in N in both.
#   at density rho: the mean over sweep's own sample block ending at the first
#             step whose density is >= rho (steps with density in (rho - 0.001,
#             rho], 50-60 steps; at 0.95 its last two rows together); LAMMPS
#             averaged over the same steps (scripts/lammps/cross_check_table.py).
#   SE = sample standard deviation / sqrt(seeds); diff = LAMMPS - sweep;
#   diff/combined SE = diff / sqrt(SE_L^2 + SE_s^2); diff/paired SE uses the SE
#   of the per-seed differences.
# A LAMMPS trap found on the way: compute contact/atom evaluated after fix
# deform's remap (thermo, or an output fix defined after fix deform) sees the
# owned atoms remapped but their ghost images not (off by ~eps L = 4e-3 nm), so
# it misjudges contacts across the periodic boundary whose overlap is smaller:
# k = 1.950 instead of 1.998 after the first step (24 of the tree's 999
# contacts, 28 of them across the boundary), +-0.002 at 0.7-0.9 (seed 1).
# in.cross-check records before the remap (scripts/lammps/compress-deform.lmp).
#
# Run time (2 cores shared with other work, one run at a time, N = 1000): per
# seed LAMMPS 6-7 s elastic, 10-19 s vdw; sweep 1.4 s and 2-3 s. SEEDS=8 both
# law sets: 2 min 48 s; SEEDS=32: about 12 min (docs/cross-check-lammps.md).
#
# Needs: python3, lmp (apt-get install lammps), sweep (or cargo to build it).
set -euo pipefail
export LC_ALL=C OMP_NUM_THREADS=1

HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
ROOT=$(cd "$HERE/.." && pwd)
DECKS="$HERE/lammps"

SEEDS=${SEEDS:-8}
N=${N:-1000}
LAWS=${LAWS:-elastic vdw}
LMP=${LMP:-lmp}
SWEEP=${SWEEP:-target/release/sweep}
EPS=1e-5
RHO0=0.5
RHO1=0.95
DT_FACTOR=0.04
NTABLE=2000

say() { printf '%s\n' "$*"; }
die() { printf 'cross-check-lammps: %s\n' "$*" >&2; exit 1; }

[[ "$SEEDS" =~ ^[1-9][0-9]*$ ]] && [ "$SEEDS" -ge 2 ] || die "SEEDS must be an integer >= 2, got '$SEEDS'"
[[ "$N" =~ ^[1-9][0-9]*$ ]] || die "N must be a positive integer, got '$N'"
for law in $LAWS; do
    case $law in elastic|vdw) ;; *) die "unknown law set '$law' (elastic, vdw)" ;; esac
done
command -v python3 >/dev/null || die "python3 is needed"

# shellcheck source=lammps/lib.sh
. "$DECKS/lib.sh"
ensure_lammps "$LMP" || die "no LAMMPS"

cd "$ROOT"
if [ ! -x "$SWEEP" ]; then
    [ "$SWEEP" = target/release/sweep ] || die "SWEEP=$SWEEP is not an executable"
    say "== building sweep (cargo build --release)"
    cargo build --release --quiet || die "cargo build --release failed"
fi
SWEEP=$(cd "$(dirname "$SWEEP")" && pwd)/$(basename "$SWEEP")

if [ -n "${OUT:-}" ]; then
    mkdir -p "$OUT"
    WORK=$(cd "$OUT" && pwd)
else
    WORK=$(mktemp -d "${TMPDIR:-/tmp}/cross-check-lammps.XXXXXX")
    trap 'rm -rf "$WORK"' EXIT
fi

python3 "$DECKS/params.py" --eps "$EPS" --from "$RHO0" --to "$RHO1" --dt-factor "$DT_FACTOR" > "$WORK/params.sh"
# shellcheck disable=SC1091
. "$WORK/params.sh"
python3 "$DECKS/hamaker_table.py" "$WORK/hamaker.table" "$NTABLE" "$A_H" "$D" "$DELTA0" "$S_C" 0.8 HAMAKER >/dev/null

LVARS=(-var decks "$DECKS" -var dt "$DT" -var m "$MASS" -var d "$D" -var E "$E" -var nu "$NU"
       -var kt "$KT" -var mu "$MU" -var skin "$SKIN" -var trate "$TRATE" -var steps $((STEPS + 1))
       -var ntable "$NTABLE" -var table "$WORK/hamaker.table")

say "== cross-check: N = $N, seeds 1..$SEEDS, laws: $LAWS"
printf '   eps = %s per step from %s to %s: %s steps of dt = %.6g s (%s T); v = 2 eps/dt = %.4g 1/s\n' \
    "$EPS" "$RHO0" "$RHO1" "$STEPS" "$DT" "$DT_FACTOR" "$RATE"
say "   LAMMPS: $(command -v "$LMP") ($(lammps_version "$LMP")); sweep: $SWEEP ($("$SWEEP" --version 2>/dev/null || echo '?'))"
say "   files in $WORK"
[ -r /proc/loadavg ] && say "   load average before: $(cut -d' ' -f1-3 /proc/loadavg) on $(getconf _NPROCESSORS_ONLN) cores"

now() { date +%s.%N; }
TIMES="$WORK/times.txt"
: > "$TIMES"
t_start=$(now)
for law in $LAWS; do
    case $law in
        elastic) sflags=(--no-hamaker); pair="$DECKS/pair-elastic-friction.lmp"; structure=(--no-hamaker) ;;
        vdw)     sflags=();             pair="$DECKS/pair-vdw.lmp";              structure=(--c-h 0) ;;
    esac
    for seed in $(seq 1 "$SEEDS"); do
        data="$WORK/$law-s$seed.data"
        "$SWEEP" structure --seed "$seed" --particles "$N" --density "$RHO0" "${structure[@]}" --out "$data" >/dev/null
        t0=$(now)
        "$LMP" -nocite -screen none -log "$WORK/lammps-$law-s$seed.log" -in "$DECKS/in.cross-check" \
            "${LVARS[@]}" -var data "$data" -var pair "$pair" -var out "$WORK/lammps-$law-s$seed.out" \
            || die "LAMMPS failed: $WORK/lammps-$law-s$seed.log (OUT=dir keeps it)"
        t1=$(now)
        "$SWEEP" simulate --init "$data" --strain-per-step "$EPS" --particles "$N" --seed "$seed" \
            --pre-relax-ns 0 --post-relax-ns 0 --target-density "$RHO1" --dt-factor "$DT_FACTOR" \
            --c-h 0 --no-viscous --no-bonds "${sflags[@]}" --out "$WORK/sweep-$law-s$seed.csv" \
            > "$WORK/sweep-$law-s$seed.txt" 2>&1 || die "sweep failed: $(tail -3 "$WORK/sweep-$law-s$seed.txt")"
        t2=$(now)
        loop=$(awk '/^Loop time of/ {print $4}' "$WORK/lammps-$law-s$seed.log" | tail -1)
        wall=$(sed -n 's/^wall time: \([0-9.eE+-]*\) s.*/\1/p' "$WORK/sweep-$law-s$seed.txt")
        echo "$law $seed $(python3 -c "print(f'{$t1 - $t0:.2f} $loop {$t2 - $t1:.2f} $wall')")" >> "$TIMES"
        awk '{printf "   %-7s seed %2d: LAMMPS %6.2f s (loop %6.2f s), sweep %5.2f s (stepping %5.2f s)\n", $1, $2, $3, $4, $5, $6}' <(tail -1 "$TIMES")
    done
done
t_end=$(now)
[ -r /proc/loadavg ] && say "   load average after: $(cut -d' ' -f1-3 /proc/loadavg)"

say ""
say "## Run times"
say ""
python3 - "$TIMES" "$t_start" "$t_end" <<'EOF'
import statistics as st, sys
rows = [l.split() for l in open(sys.argv[1]) if l.strip()]
for law in dict.fromkeys(r[0] for r in rows):
    r = [list(map(float, x[2:])) for x in rows if x[0] == law]
    print(f"- {law}: {len(r)} seeds; LAMMPS {st.mean(x[0] for x in r):.2f} s per run (process; loop "
          f"{st.mean(x[1] for x in r):.2f} s), sweep {st.mean(x[2] for x in r):.2f} s per run (process; "
          f"stepping {st.mean(x[3] for x in r):.2f} s)")
print(f"- total wall time of the runs: {float(sys.argv[3]) - float(sys.argv[2]):.0f} s")
EOF
say ""
say "## Ensembles"
say ""
# shellcheck disable=SC2086
python3 "$DECKS/cross_check_table.py" "$WORK" "$SEEDS" "$EPS" "$RHO0" "$RHO1" $LAWS | tee "$WORK/table.md"
