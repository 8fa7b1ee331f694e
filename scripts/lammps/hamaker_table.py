#!/usr/bin/env python3
"""Write the Hamaker attraction of MODEL.md §2.4 as a LAMMPS `pair_style table` file.

f_a(r) = A_H d^6 / (6 r^3 (r^2 - d^2)^2), evaluated at max(r, d + delta0), shifted
by f_a(d + s_c) so that it vanishes at the cutoff r_c = d + s_c (the same law as
sweep's src/engine/contact/hamaker.rs). Columns: index, r, energy, force, with
force = -dE/dr (negative: attractive) and E(r) = -int_r^{r_c} f, i.e. the closed
form of Hamaker's sphere-sphere energy minus its value at r_c plus the shift
term, continued linearly (constant force) below d + delta0.

The points are spaced uniformly in r^2 ("RSQ") from r_lo to r_c, so that with
`pair_style table linear N` and the same N LAMMPS uses the values as written
(tb->match: no spline of the file, only its own linear interpolation in r^2).

usage: hamaker_table.py OUT N A_H_J D_M DELTA0_M SC_D RLO_D [KEYWORD]
"""
import math
import sys


def main():
    if len(sys.argv) not in (8, 9):
        sys.exit(__doc__)
    out, n = sys.argv[1], int(sys.argv[2])
    a_h, d, delta0, s_c, rlo_d = (float(v) for v in sys.argv[3:8])
    keyword = sys.argv[8] if len(sys.argv) == 9 else "HAMAKER"
    d2 = d * d

    def f_raw(r):
        return a_h * d2 * d2 * d2 / (6.0 * r ** 3 * (r * r - d2) ** 2)

    def u_raw(r):  # Hamaker sphere-sphere energy (negative), d U/dr = f_raw
        return -a_h / 6.0 * (0.5 * d2 / (r * r - d2) + 0.5 * d2 / (r * r) + math.log1p(-d2 / (r * r)))

    r_c = d * (1.0 + s_c)
    r_m = d + delta0
    shift = f_raw(r_c)
    f_contact = f_raw(r_m) - shift

    def force(r):  # attraction magnitude, shifted and capped
        return f_raw(max(r, r_m)) - shift if r < r_c else 0.0

    def energy(r):
        if r >= r_c:
            return 0.0
        outer = lambda x: u_raw(x) - u_raw(r_c) + shift * (r_c - x)
        return outer(r) if r >= r_m else outer(r_m) - f_contact * (r_m - r)

    # self-check: the energy is the integral of the force (central differences)
    for r in (1.02 * d, 1.1 * d, 1.3 * d, 0.95 * d):
        h = 1e-6 * d
        de = (energy(r + h) - energy(r - h)) / (2 * h)
        assert abs(de - force(r)) <= 1e-5 * force(r), (r, de, force(r))

    r_lo = rlo_d * d
    with open(out, "w") as fh:
        fh.write("# Hamaker attraction (MODEL.md 2.4), SI units: r in m, E in J, F in N\n")
        fh.write(f"# A_H = {a_h!r} J, d = {d!r} m, delta0 = {delta0!r} m, s_c = {s_c!r} d\n\n")
        fh.write(f"{keyword}\nN {n} RSQ {r_lo!r} {r_c!r}\n\n")
        for i in range(n):
            rsq = r_lo * r_lo + (r_c * r_c - r_lo * r_lo) * i / (n - 1)
            r = r_c if i == n - 1 else math.sqrt(rsq)
            fh.write(f"{i + 1} {r!r} {energy(r)!r} {-force(r)!r}\n")
    print(f"f_a(d + delta0) - shift = {f_contact:.6e} N, shift = {shift:.6e} N, table {n} points")


if __name__ == "__main__":
    main()
