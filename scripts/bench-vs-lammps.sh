#!/usr/bin/env bash
# Benchmark: sweep's DEM engine against LAMMPS on the same 2D granular scene.
#
# usage: scripts/bench-vs-lammps.sh            (REPS=3 SEED=1 CORE=0 by default)
#        REPS=5 SEED=2 CORE=1 KEEP=1 scripts/bench-vs-lammps.sh
#        BACKENDS="portable avx2 avx512" scripts/bench-vs-lammps.sh
#
# BACKENDS (default: every one `sweep --version` says this CPU runs) are the
# lanes sweep's kernel runs on (`sweep --backend`); each repetition runs every
# one of them beside LAMMPS, so the ratios of a backend are measured side by side.
#
# The scene (docs/MODEL.md §1-2): N = 1000 alumina spheres, d = 10 nm, E = 382 GPa,
# nu = 0.25, rho_m = 3990 kg/m^3 (m = pi/6 rho_m d^3 = 2.0892e-21 kg, J = 0.1 m d^2),
# mu = 0.5, periodic square cell, centres in a plane; compressed at constant
# strain rate from area fraction 0.5 to 0.8 in 50,000 steps of dt = 0.04 T =
# 29.581 fs (T = (m/(E d))^1/2 = 0.73953 ps): the side shrinks by
# eps = 1 - (0.5/0.8)^(1/100000) = 4.700e-6 per step (v = 2 eps/dt = 3.18e8 1/s).
# Both engines start from the same positions: `sweep structure` writes the tree
# sweep grows for the seed as a LAMMPS data file.
#
#   deck 1 "elastic+friction": plain Hertz + Mindlin friction with Coulomb limit.
#     sweep simulate ... --c-h 0 --no-viscous --no-hamaker --no-bonds
#     LAMMPS pair granular: hertz/material E 0 nu  tangential mindlin k_t 0 mu
#   deck 2 "+ van der Waals": deck 1 + the shifted, capped Hamaker attraction.
#     sweep simulate ... --c-h 0 --no-viscous --no-bonds
#     LAMMPS pair hybrid/overlay granular table (linear, 2000 points in r^2)
#
# Each repetition runs LAMMPS deck 1, sweep deck 1, LAMMPS deck 2, sweep deck 2,
# one after the other, each on one core (taskset -c $CORE, OMP_NUM_THREADS=1,
# LAMMPS serial without -sf/accelerator suffix). The machine may be shared:
# look at the spread of the repetitions, not only the medians.
#
# How faithful the comparison is (checked by the two-particle test this script
# runs first, which compares LAMMPS's forces with the closed forms):
#   - Normal force: identical law. LAMMPS hertz/material: F = (4/3) E_eff a delta
#     with E_eff = 1/((1-nu^2)/E + (1-nu^2)/E) = E/(2(1-nu^2)), a = (R_eff delta)^1/2,
#     R_eff = d/4, so F = E/(3(1-nu^2)) d^1/2 h^3/2 = K_H d^1/2 h^3/2, K_H the
#     MODEL.md constant (ratio 1 to machine precision in the check). sweep's
#     default c_H = 1.5 ("modified" Hertz) has no LAMMPS equivalent, so sweep
#     runs with --c-h 0 (plain Hertz); the cost of the law is the same either way.
#     Normal damping: hertz/material's damping coefficient is 0 (viscoelastic
#     model, eta_n = 0 a m_eff = 0); sweep runs --no-viscous.
#   - Tangential force: identical law. LAMMPS mindlin: F_t = -k_t a xi, xi the
#     accumulated tangential displacement (relative velocity at the contact with
#     radius x omega, the same as sweep's (omega_i + omega_j) d/2), slip at
#     mu |F_n,elastic|, xi cut back to the limit; sweep the same with stiffness
#     c_m a E, c_m = 4/((2-nu)(1+nu)). LAMMPS's default (NULL) k_t = 8 G_eff =
#     2E/((2-nu)(1+nu)) is HALF of sweep's (classic Mindlin 8 G* a), so the decks
#     give k_t = c_m E = 6.985e11 Pa explicitly. No tangential damping (x_gamma_t
#     = 0), no rolling or twisting resistance. Differences that remain: LAMMPS
#     applies the tangential torque at the contact point, arm R - delta/2 (checked:
#     0.99 R at h = 0.01 d), sweep at d/2; LAMMPS keeps xi as a 3D vector
#     projected back into the tangent plane each step, sweep as a scalar along t
#     (the same thing in 2D).
#   - Hamaker attraction (deck 2): LAMMPS uses a table of the exact law written by
#     scripts/lammps/hamaker_table.py, 2000 points uniform in r^2 from 0.8 d to the
#     cutoff 1.5 d, used as written (no spline) with linear interpolation: relative
#     error < 1e-4 except in the one interval around the kink at d + delta_0
#     (< 0.5 %). sweep evaluates the closed form. LAMMPS warns that ~170 force
#     values are "inconsistent with -dE/dr": these are the points of the
#     constant-force region below d + delta_0, where its finite-difference test
#     sees only rounding; the energy column is the exact integral of the force.
#   - Mass and inertia: LAMMPS 29Sep2021 (Debian's 20220106 package) turns the
#     data file's density column (3990 kg/m^3) into 4/3 pi r^3 rho = m even in 2D;
#     newer LAMMPS versions read it as an areal density in 2D. The deck sets
#     `set type 1 mass m` explicitly, so the mass is m in any version. fix
#     nve/sphere uses the solid-sphere inertia 0.4 m r^2 = 0.1 m d^2 = MODEL.md's J.
#   - 2D: LAMMPS `dimension 2` + fix enforce2d (zeroes f_z, v_z and the in-plane
#     torques each step); sweep is 2D by construction.
#   - Integration: both velocity Verlet with forces from the half-step velocities.
#   - Compression: fix deform `x/y trate ln(1-eps)/dt remap x`: L = L0 (1-eps)^n
#     with positions rescaled affinely every step, as sweep; after 50,000 steps
#     L = L0 sqrt(0.5/0.8) (density 0.8 exactly; sweep stops exactly there too).
#     Velocities are peculiar (not remapped) in both.
#   - Neighbour lists: each engine at its own skin, the one it is run with: LAMMPS
#     0.2 d (2e-9 m), sweep its default 0.05 d (SWEEP_SKIN_D; a free speed knob
#     that changes results only in the last bits, docs/trade.md). Until 2026-12
#     this comment said both ran at 0.2 d, but sweep always ran at its default.
#     LAMMPS: binned Verlet list, `neigh_modify delay 0 every 1 check yes` (rebuild when an atom
#     has moved skin/2 since the last build; the affine remap counts as motion,
#     so the compression itself triggers rebuilds), deck 2 builds a second list
#     for the table (cutoff 1.5 d + skin), default atom sorting. sweep: cell
#     lists -> Verlet pair list, rebuilt when the shrunken list range minus twice
#     the largest displacement from the affinely scaled build positions falls
#     below the cutoff; contact history travels with the pairs.
#   - Output: LAMMPS evaluates thermo (virial pressure) only at steps 0 and
#     50,000; sweep computes its observables (stress tensor, kinetic sums,
#     coordination, stability checks) every step and samples block means.
#   - Timing: LAMMPS "Loop time" (the run only: no start-up, read_data or setup);
#     sweep's "wall time" (the stepping only: it starts after Simulation::new,
#     i.e. after the growth of the tree and the first neighbour list). Both are
#     divided by 50,000 x 1000 particle-steps. The per-run lines also give the
#     whole process's wall time (start-up, input, tree growth included).
#   - Pressures: LAMMPS `compute pressure NULL virial` (no kinetic part), in 2D
#     (W_xx + W_yy)/(2 L^2) in N/m, divided by d to give sweep's
#     p = (P_xx + P_yy)/2 of a cell of thickness d; instantaneous at the last step.
#     sweep's "pressure at the end of compression" is the block mean over its last
#     density interval (0.799-0.800, ~130 steps). The trajectories are chaotic
#     and decorrelate, so only the order of magnitude of one run's pressure is
#     comparable (deck 1 ~20 MPa, deck 2 ~80-150 MPa; over 17 seeds deck 2 gave
#     LAMMPS 115 +- 17 MPa, sweep 108 +- 20 MPa).
#   - Both decks start from the identical tree in both engines: `sweep
#     structure --c-h 0` grows it with the plain-Hertz equilibrium overlap
#     (8.520e-4 d) that sweep's own `--c-h 0` run uses, deck 1 with neighbours
#     exactly touching (no attraction); the same grow_tree call.
#   - Builds: Debian's LAMMPS (29Sep2021 stable, update 2, package 20220106) is
#     an MPI build (run here as one rank, no mpirun) in a shared library with
#     Debian's generic x86-64 flags; sweep is `cargo build --release` (opt-level 3,
#     thin LTO, generic x86-64). A LAMMPS compiled from source with -O3
#     -march=native may be somewhat faster. The only accelerator package in
#     Debian's build is OPT, which has no granular or table style, so the decks
#     use the plain styles (no -sf suffix).
#
# Needs: cargo, python3, lmp (installed with apt-get if missing), taskset (optional).
set -euo pipefail
export LC_ALL=C

HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
ROOT=$(cd "$HERE/.." && pwd)
DECKS="$HERE/lammps"

REPS=${REPS:-3}
SWEEP_SKIN_D=${SWEEP_SKIN_D:-0.05}
SEED=${SEED:-1}
CORE=${CORE:-0}
LMP=${LMP:-lmp}
KEEP=${KEEP:-0}
BUILD_TRIES=${BUILD_TRIES:-5}
N=1000
STEPS=50000
NTABLE=2000

say() { printf '%s\n' "$*"; }
die() { printf 'bench-vs-lammps: %s\n' "$*" >&2; exit 1; }

[[ "$REPS" =~ ^[1-9][0-9]*$ ]] || die "REPS must be a positive integer, got '$REPS'"
command -v python3 >/dev/null || die "python3 is needed (parameters, table, summary)"
command -v cargo >/dev/null || die "cargo is needed to build sweep"

# --- LAMMPS ---------------------------------------------------------------
# shellcheck source=lammps/lib.sh
. "$DECKS/lib.sh"
ensure_lammps "$LMP"

PIN=()
if command -v taskset >/dev/null && taskset -c "$CORE" true 2>/dev/null; then
    PIN=(taskset -c "$CORE")
else
    say "note: taskset unavailable or core $CORE not allowed: runs are not pinned"
fi
export OMP_NUM_THREADS=1

# --- sweep ----------------------------------------------------------------
# Others may be editing the code: retry a failing build a few times.
say "== building sweep (cargo build --release)"
built=0
for attempt in $(seq 1 "$BUILD_TRIES"); do
    if (cd "$ROOT" && cargo build --release --quiet); then built=1; break; fi
    [ "$attempt" -lt "$BUILD_TRIES" ] && { say "build failed (attempt $attempt), retrying in 60 s"; sleep 60; }
done
[ "$built" -eq 1 ] || die "cargo build --release failed $BUILD_TRIES times"
TARGET_DIR=$(cd "$ROOT" && cargo metadata --format-version 1 --no-deps \
    | python3 -c 'import json,sys; print(json.load(sys.stdin)["target_directory"])')

WORK=$(mktemp -d "${TMPDIR:-/tmp}/bench-vs-lammps.XXXXXX")
if [ "$KEEP" = 1 ]; then say "work directory kept: $WORK"; else trap 'rm -rf "$WORK"' EXIT; fi
# A private copy: a concurrent rebuild must not change the binary mid-benchmark.
cp "$TARGET_DIR/release/sweep" "$WORK/sweep"
SWEEP="$WORK/sweep"
if [ -z "${BACKENDS:-}" ]; then
    BACKENDS=$("$SWEEP" --version | sed -n 's/.*this CPU runs \(.*\))$/\1/p' | tr -d ',')
fi
for b in $BACKENDS; do "$SWEEP" --backend "$b" --version >/dev/null || die "backend $b: not on this CPU"; done

# --- parameters (SI) --------------------------------------------------------
python3 "$DECKS/params.py" --steps "$STEPS" --from 0.5 --to 0.8 > "$WORK/params.sh"
# shellcheck disable=SC1091
. "$WORK/params.sh"

printf '== scene: N = %s, seed %s, %s steps of dt = %.6g s (%s T, T = %.6g s), eps = %.10g per step\n' "$N" "$SEED" "$STEPS" "$DT" "$DT_FACTOR" "$T_UNIT" "$EPS"
printf '   strain rate 2 eps/dt = %.6g 1/s; fix deform trate = ln(1-eps)/dt = %.10g 1/s; final side = %.10g x initial\n' "$RATE" "$TRATE" "$SIDE_RATIO"
LMP_VERSION=$(lammps_version "$LMP")
printf '   m = %.8g kg, Mindlin k_t = c_m E = %.8g Pa, skin = %.3g m, Hamaker table %s points\n' "$MASS" "$KT" "$SKIN" "$NTABLE"
say "   LAMMPS: $(command -v "$LMP") ($LMP_VERSION), sweep: $(cd "$ROOT" && git rev-parse --short HEAD 2>/dev/null || echo '?') + working tree"
say "   sweep backends: $BACKENDS (this CPU: $("$SWEEP" --version)), sweep skin $SWEEP_SKIN_D d"

# --- inputs -----------------------------------------------------------------
"$SWEEP" structure --seed "$SEED" --particles "$N" --density 0.5 --no-hamaker --out "$WORK/deck1.data" >/dev/null
"$SWEEP" structure --seed "$SEED" --particles "$N" --density 0.5 --c-h 0 --out "$WORK/deck2.data" >/dev/null
python3 "$DECKS/hamaker_table.py" "$WORK/hamaker.table" "$NTABLE" "$A_H" "$D" "$DELTA0" "$S_C" 0.8 HAMAKER >/dev/null

LVARS=(-var decks "$DECKS" -var dt "$DT" -var m "$MASS" -var d "$D" -var E "$E" -var nu "$NU" -var kt "$KT"
       -var mu "$MU" -var ntable "$NTABLE" -var table "$WORK/hamaker.table")

# --- two-particle check of the LAMMPS pair styles against the closed forms -----
say "== two-particle check (LAMMPS force / closed form of MODEL.md)"
two() { # pairfile gap vt nsteps -> "fx fy tz" of particle 1
    "$LMP" -nocite -log none -in "$DECKS/in.two-particle" "${LVARS[@]}" \
        -var pair "$1" -var gap "$2" -var vt "$3" -var nsteps "$4" -screen "$WORK/two.out" >/dev/null 2>&1 \
        || die "two-particle LAMMPS run failed, see $WORK/two.out (KEEP=1 keeps it)"
    awk '/^TWO/ {print $3, $5, $7}' "$WORK/two.out"
}
H=$(python3 -c "print(0.01*$D)")
cat > "$WORK/pair-null.lmp" <<'EOF'
pair_style      granular
pair_coeff      1 1 hertz/material ${E} 0.0 ${nu} damping viscoelastic tangential mindlin NULL 0.0 ${mu}
EOF
R1=$(two "$DECKS/pair-elastic-friction.lmp" "-$H" 1 10)     # stick: xi = 10 vt dt
R2=$(two "$DECKS/pair-elastic-friction.lmp" "-$H" 1000 10)  # slip: Coulomb limit
R3=$(two "$WORK/pair-null.lmp" "-$H" 1 10)                  # LAMMPS's default k_t
R4=$(two "$DECKS/pair-vdw.lmp" "-$H" 0 0)                   # contact + attraction
R5=$(two "$DECKS/pair-vdw.lmp" "$(python3 -c "print(0.1*$D)")" 0 0)  # gap 0.1 d: attraction only
python3 - "$R1" "$R2" "$R3" "$R4" "$R5" <<EOF
import math, sys
d, E, nu, mu, dt, A, dl, sc = $D, $E, $NU, $MU, $DT, $A_H, $DELTA0, $S_C
r = [list(map(float, a.split())) for a in sys.argv[1:]]
h = 0.01 * d
KH = E / (3 * (1 - nu * nu))
fn = KH * math.sqrt(d) * h**1.5                     # MODEL.md 2.1 with c_H = 0
a = math.sqrt(h * d) / 2
cm = 4 / ((2 - nu) * (1 + nu))
ft = cm * a * E * (10 * 1.0 * dt)                   # MODEL.md 2.3, xi = 10 vt dt
fraw = lambda x: A * d**6 / (6 * x**3 * (x * x - d * d) ** 2)
fa = lambda x: fraw(max(x, d + dl)) - fraw(d * (1 + sc))   # MODEL.md 2.4, shifted
rows = [
    ("normal force, h = 0.01 d (K_H d^1/2 h^3/2)", -r[0][0], fn, 1e-9),
    ("Mindlin force, stick (c_m a E xi)", r[0][1], ft, 1e-9),
    ("Coulomb limit, slip (mu f_e)", r[1][1], mu * fn, 1e-9),
    ("torque arm / (d/2) (LAMMPS: R - h/2)", r[0][2] / r[0][1] / (d / 2), 1 - h / d, 1e-9),
    ("normal force + attraction at contact", -r[3][0], fn - fa(d - h), 1e-6),
    ("attraction at gap 0.1 d (table)", r[4][0], fa(1.1 * d), 1e-4),
]
bad = 0
for name, got, want, tol in rows:
    ok = abs(got / want - 1) <= tol
    bad += not ok
    print(f"   {name:45s} LAMMPS {got:.6e}  expected {want:.6e}  ratio {got / want:.8f} {'ok' if ok else 'MISMATCH'}")
print(f"   (LAMMPS's default 'mindlin NULL' stiffness would give ratio {r[2][1] / ft:.6f} to sweep's c_m a E)")
sys.exit(1 if bad else 0)
EOF

# --- runs -------------------------------------------------------------------
RESULTS="$WORK/results.txt"
: > "$RESULTS"
now() { date +%s.%N; }

run_lammps() { # deck rep
    local deck=$1 rep=$2 pair data log t0 t1
    if [ "$deck" = 1 ]; then pair="$DECKS/pair-elastic-friction.lmp"; else pair="$DECKS/pair-vdw.lmp"; fi
    data="$WORK/deck$deck.data"
    log="$WORK/lammps-deck$deck-rep$rep.log"
    t0=$(now)
    "${PIN[@]}" "$LMP" -nocite -screen none -log "$log" -in "$DECKS/in.compress" "${LVARS[@]}" \
        -var data "$data" -var pair "$pair" -var skin "$SKIN" -var trate "$TRATE" -var steps "$STEPS" \
        || die "LAMMPS deck $deck failed, see $log (KEEP=1 keeps it)"
    t1=$(now)
    local loop builds p rho
    loop=$(awk '/^Loop time of/ {print $4}' "$log" | tail -1)
    builds=$(awk '/^Neighbor list builds/ {print $5}' "$log" | tail -1)
    p=$(awk '/^FINAL density/ {print $5}' "$log" | tail -1)
    rho=$(awk '/^FINAL density/ {print $3}' "$log" | tail -1)
    [ -n "$loop" ] && [ -n "$p" ] || die "could not parse $log"
    python3 - "$deck" "$rep" "$loop" "$p" "$rho" "$builds" "$t0" "$t1" >> "$RESULTS" <<EOF
import sys
deck, rep, loop, p, rho, builds, t0, t1 = sys.argv[1:]
ns = float(loop) * 1e9 / ($STEPS * $N)
print(f"lammps {deck} {rep} {ns:.4f} {float(loop):.4f} {float(t1) - float(t0):.3f} {float(p):.4f} {float(rho):.6f} builds={builds}")
EOF
    show
}

run_sweep() { # deck rep backend
    local deck=$1 rep=$2 backend=$3 out t0 t1
    local args=(--backend "$backend" simulate --strain-per-step "$EPS" --particles "$N" --seed "$SEED"
                --pre-relax-ns 0 --post-relax-ns 0 --target-density 0.8
                --dt-factor "$DT_FACTOR" --skin-d "$SWEEP_SKIN_D" --c-h 0 --no-viscous --no-bonds)
    [ "$deck" = 1 ] && args+=(--no-hamaker)
    out="$WORK/sweep-$backend-deck$deck-rep$rep.out"
    t0=$(now)
    "${PIN[@]}" "$SWEEP" "${args[@]}" > "$out" 2>&1 || die "sweep deck $deck failed: $(tail -3 "$out")"
    t1=$(now)
    python3 - "$out" "$deck" "$rep" "$t0" "$t1" "$backend" >> "$RESULTS" <<'EOF'
import re, sys
path, deck, rep, t0, t1, backend = sys.argv[1:]
text = open(path).read()
wall = re.search(r"^wall time: ([0-9.eE+-]+) s \(([0-9.eE+-]+) ns per particle-step\)", text, re.M)
steps = re.search(r"^steps: (\d+)", text, re.M)
p = re.search(r"^pressure at the end of compression: ([0-9.eE+-]+) MPa", text, re.M)
rho = re.search(r"^final density: ([0-9.eE+-]+)", text, re.M)
if not (wall and steps and p and rho):
    sys.exit(f"could not parse {path}")
print(f"sweep-{backend} {deck} {rep} {float(wall.group(2)):.4f} {float(wall.group(1)):.4f} "
      f"{float(t1) - float(t0):.3f} {float(p.group(1)):.4f} {float(rho.group(1)):.6f} steps={steps.group(1)}")
EOF
    show
}

show() { # the last result, readable
    tail -1 "$RESULTS" | awk '{
        eng = ($1 == "lammps") ? "LAMMPS         " : sprintf("%-15s", $1);
        extra = $9; sub("builds=", "neighbour-list builds ", extra); sub("steps=", "steps ", extra);
        printf "   rep %s  %s deck %s  %7.2f ns/particle-step  (run %6.3f s, process %6.3f s)  p_end %8.2f MPa  density %s  %s\n",
               $3, eng, $2, $4, $5, $6, $7, $8, extra }'
}

say "== runs (run = LAMMPS Loop time / sweep wall time; process = whole command)"
if [ -r /proc/loadavg ]; then
    say "   load average before the runs: $(cut -d' ' -f1-3 /proc/loadavg) on $(getconf _NPROCESSORS_ONLN 2>/dev/null || echo '?') cores"
fi
for rep in $(seq 1 "$REPS"); do
    run_lammps 1 "$rep"
    for b in $BACKENDS; do run_sweep 1 "$rep" "$b"; done
    run_lammps 2 "$rep"
    for b in $BACKENDS; do run_sweep 2 "$rep" "$b"; done
done

# --- summary ----------------------------------------------------------------
say "== summary (median over $REPS repetitions; ns per particle-step of the run part)"
python3 - "$RESULTS" <<'EOF'
import statistics as st, sys
rows = [l.split() for l in open(sys.argv[1]) if l.strip()]
names = {"1": "deck 1 elastic+friction", "2": "deck 2 +van der Waals"}
engines = list(dict.fromkeys(r[0] for r in rows))
for deck in ("1", "2"):
    med = {}
    for eng in engines:
        ns = [float(r[3]) for r in rows if r[0] == eng and r[1] == deck]
        p = [float(r[6]) for r in rows if r[0] == eng and r[1] == deck]
        med[eng] = st.median(ns)
        print(f"   {names[deck]:24s} {eng:15s} median {med[eng]:8.2f} ns/particle-step "
              f"(min {min(ns):.2f}, max {max(ns):.2f})   p_end median {st.median(p):8.2f} MPa")
    for eng in engines:
        if eng != "lammps":
            # Each repetition's ratio (LAMMPS and sweep ran one after the other).
            per = [float(l[3]) / float(s[3]) for l in rows if l[0] == "lammps" and l[1] == deck
                   for s in rows if s[0] == eng and s[1] == deck and s[2] == l[2]]
            print(f"   {names[deck]:24s} LAMMPS/{eng} = {med['lammps'] / med[eng]:.2f} "
                  f"(per repetition {min(per):.2f}-{max(per):.2f})")
EOF
for deck in 1 2; do
    awk -v deck="$deck" '$2 == "|" && $1 ~ /^(Pair|Neigh|Comm|Output|Modify|Other)$/ {
            line = line sprintf(" %s %.1f%%", $1, $NF) }
        END { printf "   LAMMPS deck %s time breakdown (last rep):%s\n", deck, line }' \
        "$WORK/lammps-deck$deck-rep$REPS.log"
done
if [ -r /proc/loadavg ]; then say "   load average after the runs: $(cut -d' ' -f1-3 /proc/loadavg)"; fi
