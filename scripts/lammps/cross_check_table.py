#!/usr/bin/env python3
"""Tables of scripts/cross-check-lammps.sh: LAMMPS against sweep, seed ensembles.

usage: cross_check_table.py DIR SEEDS EPS RHO0 RHO1 LAW...

DIR holds, per law set LAW and seed S, lammps-LAW-sS.out (in.cross-check's
per-step records: step, density, pressure MPa, coordination) and sweep-LAW-sS.csv
(sweep simulate --out). Record n of LAMMPS is the state after n - 1 shrinks of
the side (see in.cross-check), the state sweep reaches at its step n - 1.

The value at density rho is the mean over the steps s with n(rho - 0.001) < s <=
n(rho), n(x) the first step whose density is >= x: sweep's own sample block at
rho (its density grid of step 0.001; at the end of compression, 0.95, its last
two rows together). sweep's value is the step-weighted mean of its rows in the
window, LAMMPS's the mean of its records in the same window. Mean and standard
error SE = s/sqrt(seeds) over the seeds; diff = LAMMPS - sweep; z = diff /
sqrt(SE_L^2 + SE_s^2); z_paired = diff / SE of the per-seed differences (the
seeds start from the same state in both engines).
Also written: DIR/per-seed.csv (every seed's values).
"""
import csv
import math
import os
import statistics as st
import sys

DENSITIES = (0.80, 0.85, 0.90, 0.95)
WIDTH = 0.001


def main():
    if len(sys.argv) < 7:
        sys.exit(__doc__)
    out_dir, seeds = sys.argv[1], int(sys.argv[2])
    eps, rho0, rho1 = (float(v) for v in sys.argv[3:6])
    laws = sys.argv[6:]
    log_f = math.log1p(-eps)

    def first_step(x):  # first step with density rho0 (1-eps)^(-2 s) >= x
        s = max(0, math.ceil(0.5 * math.log(rho0 / x) / log_f) - 2)
        while rho0 * math.exp(-2 * s * log_f) < x * (1 - 1e-13):
            s += 1
        return s

    per_seed = []  # (law, seed, rho, quantity, lammps, sweep)
    first_block = {}  # law -> list of (seed, |dp|/p, |dz|)
    for law in laws:
        for seed in range(1, seeds + 1):
            rec = {}
            with open(os.path.join(out_dir, f"lammps-{law}-s{seed}.out")) as f:
                for line in f:
                    if line.startswith("#"):
                        continue
                    n, rho, p, z = line.split()
                    if int(n) >= 1:
                        rec[int(n) - 1] = (float(rho), float(p), float(z))
            with open(os.path.join(out_dir, f"sweep-{law}-s{seed}.csv")) as f:
                rows = [r for r in csv.DictReader(f) if r["phase"] == "compression"]
            ends = {int(r["step"]): r for r in rows}
            last = max(ends)

            def window(lo, hi):  # steps lo+1..hi: (sweep p, z), (lammps p, z)
                sp = sz = 0.0
                covered = 0
                for s_end, r in ends.items():
                    b = int(r["block_steps"])
                    if lo < s_end <= hi:
                        if s_end - b < lo:
                            sys.exit(f"sweep block ending at {s_end} straddles {lo} ({law}, seed {seed})")
                        sp += b * float(r["pressure_mpa"])
                        sz += b * float(r["coordination"])
                        covered += b
                if covered != hi - lo:
                    sys.exit(f"sweep blocks cover {covered} of the {hi - lo} steps {lo + 1}..{hi} ({law}, seed {seed})")
                ks = range(lo + 1, hi + 1)
                missing = [k for k in ks if k not in rec]
                if missing:
                    sys.exit(f"LAMMPS records missing for steps {missing[:3]}... ({law}, seed {seed})")
                # the same state: LAMMPS's density is sweep's at that step
                for k in (lo + 1, hi):
                    want = rho0 * math.exp(-2 * k * log_f) if k < last else rho1
                    if abs(rec[k][0] / want - 1) > 2 * eps:
                        sys.exit(f"LAMMPS density {rec[k][0]} at step {k}, sweep's {want} ({law}, seed {seed})")
                lp = sum(rec[k][1] for k in ks) / len(ks)
                lz = sum(rec[k][2] for k in ks) / len(ks)
                return (sp / covered, sz / covered), (lp, lz)

            # initial-state check: the first block, before the trajectories decorrelate
            first = min(ends)
            (sp, sz), (lp, lz) = window(0, first)
            first_block.setdefault(law, []).append((seed, abs(lp / sp - 1), abs(lz - sz)))
            for rho in DENSITIES:
                hi = min(first_step(rho), last)
                lo = first_step(rho - WIDTH)
                (sp, sz), (lp, lz) = window(lo, hi)
                per_seed.append((law, seed, rho, "p", lp, sp))
                per_seed.append((law, seed, rho, "z", lz, sz))

    with open(os.path.join(out_dir, "per-seed.csv"), "w") as f:
        f.write("law,seed,density,quantity,lammps,sweep\n")
        for r in per_seed:
            f.write(f"{r[0]},{r[1]},{r[2]:.2f},{r[3]},{r[4]!r},{r[5]!r}\n")

    print("Initial state (first sample block, steps 1..100, density 0.5 to 0.5005): the engines")
    print("start from the same state when they agree there before the trajectories decorrelate.")
    for law, v in first_block.items():
        print(f"  {law}: over {len(v)} seeds, largest |p_LAMMPS/p_sweep - 1| = {max(x[1] for x in v):.2e},"
              f" largest |z_LAMMPS - z_sweep| = {max(x[2] for x in v):.2e}")
    print()

    names = {"p": ("pressure p = (P_xx + P_yy)/2, contact/virial part only, MPa", "{:.1f}"),
             "z": ("coordination k = 2 N_c / N (pairs with overlap h > 0)", "{:.4f}")}
    for q in ("p", "z"):
        title, fmt = names[q]
        print(f"### {title}, {seeds} seeds")
        print()
        print("| rho | laws | LAMMPS mean ± SE | sweep mean ± SE | diff (L − s) | diff/combined SE | diff/paired SE |")
        print("|---|---|---|---|---|---|---|")
        for rho in DENSITIES:
            for law in laws:
                rows = [r for r in per_seed if r[0] == law and r[2] == rho and r[3] == q]
                lv = [r[4] for r in rows]
                sv = [r[5] for r in rows]
                dv = [a - b for a, b in zip(lv, sv)]
                n = len(rows)
                se = lambda v: st.stdev(v) / math.sqrt(n) if n > 1 else float("nan")
                lm, sm = st.mean(lv), st.mean(sv)
                diff = lm - sm
                comb = math.hypot(se(lv), se(sv))
                f = lambda x: fmt.format(x)
                print(f"| {rho:.2f} | {law} | {f(lm)} ± {f(se(lv))} | {f(sm)} ± {f(se(sv))} | "
                      f"{f(diff)} | {diff / comb:+.2f} | {diff / se(dv):+.2f} |")
        print()


if __name__ == "__main__":
    main()
