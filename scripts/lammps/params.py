#!/usr/bin/env python3
"""The scene's parameters in SI, as shell assignments (KEY=value), for the LAMMPS decks.

The material and laws of docs/MODEL.md §1-2 (alumina, d = 10 nm); the time step
dt = DT_FACTOR T; the compression from area fraction FROM to TO with the side
shrinking by EPS per step, given either as EPS or as the number of STEPS:

usage: params.py (--eps EPS | --steps STEPS) [--from 0.5] [--to 0.8] [--dt-factor 0.04]

Keys: D E NU MU MASS T_UNIT DT_FACTOR DT EPS TRATE KT SKIN A_H DELTA0 S_C RATE
SIDE_RATIO STEPS. TRATE = ln(1-EPS)/dt is fix deform's true strain rate (the side
is L0 (1-EPS)^n after n steps, as in sweep); STEPS is the number of steps to reach
TO (with --eps: the smallest n at or past it, as sweep's schedule, whose last step
is shortened to land on TO exactly); RATE = 2 EPS/dt is MODEL.md's v.
Used by scripts/bench-vs-lammps.sh and scripts/cross-check-lammps.sh.
"""
import argparse
import math


def main():
    ap = argparse.ArgumentParser(usage=__doc__)
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument("--eps", type=float)
    g.add_argument("--steps", type=int)
    ap.add_argument("--from", dest="rho0", type=float, default=0.5)
    ap.add_argument("--to", dest="rho1", type=float, default=0.8)
    ap.add_argument("--dt-factor", type=float, default=0.04)
    a = ap.parse_args()

    d, E, nu, rho_m, mu = 10e-9, 382e9, 0.25, 3990.0, 0.5
    m = math.pi / 6 * rho_m * d**3
    T = math.sqrt(m / (E * d))
    dt = a.dt_factor * T
    side_ratio = math.sqrt(a.rho0 / a.rho1)
    if a.steps is not None:
        steps = a.steps
        eps = -math.expm1(math.log(a.rho0 / a.rho1) / (2 * steps))  # 1 - (rho0/rho1)^(1/(2 steps))
    else:
        eps = a.eps
        steps = math.ceil(math.log(side_ratio) / math.log1p(-eps))
        while steps > 1 and (steps - 1) * math.log1p(-eps) <= math.log(side_ratio):
            steps -= 1
    trate = math.log1p(-eps) / dt                         # L = L0 exp(trate t) = L0 (1-eps)^n
    kt = 4 * E / ((2 - nu) * (1 + nu))                    # c_m E: sweep's Mindlin stiffness / a
    p = dict(D=d, E=E, NU=nu, MU=mu, MASS=m, T_UNIT=T, DT_FACTOR=a.dt_factor, DT=dt, EPS=eps,
             TRATE=trate, KT=kt, SKIN=0.2 * d, A_H=15.2e-20, DELTA0=0.4e-9, S_C=0.5,
             RATE=2 * eps / dt, SIDE_RATIO=side_ratio, STEPS=steps)
    for k, v in p.items():
        print(f"{k}={v!r}")


if __name__ == "__main__":
    main()
