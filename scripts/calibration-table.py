#!/usr/bin/env python3
"""The study's features per variant of a campaign, as a Markdown table (issue 13).

    scripts/calibration-table.py DB [FAST SLOW]

FAST and SLOW are rate names (default v1 and v2). Per variant, from the
finished jobs of the campaign's latest revision (mean ± standard error over
seeds; n seeds):

- p_c: the pressure at the end of compression (the one-step block at the
  target density, MODEL_VERSION >= 4), at FAST and SLOW;
- rate effect: p_c(FAST) - p_c(SLOW), paired over common seeds (the same
  initial structure), with its standard error; the study has it positive;
- drop: 100 (p_c - p_end)/p_c over the relaxation, p_end its last sample;
- tau1, tau2 at FAST: the relaxation law as stored by `sweep analyze`
  (two exponentials, or one: tau2 "-"), ± fit error; an exponential whose
  amplitude is below 0.5 % of p0 is not a stage and not shown ("flat" when
  neither is);
- yield drop at FAST and at SLOW: the largest fall of the ensemble-mean
  p(rho) after an early local maximum (rho < 0.65), MPa, and where the
  maximum is.

A second table shows what the relaxation at FAST is made of
(docs/MODEL.md, "Why the packing relaxes"): KE_c, sliding, the bonds and the
coordination at the end of compression and what the relaxation adds to
them, and t_half, the time to half the drop (median over seeds).

Reads the database only (Python's sqlite3). Run `sweep analyze --db DB`
first for the tau columns.
"""

import math
import sqlite3
import statistics
import sys


def mean_se(xs):
    xs = [x for x in xs if x is not None and math.isfinite(x)]
    if not xs:
        return (math.nan, math.nan, 0)
    m = statistics.fmean(xs)
    se = statistics.stdev(xs) / math.sqrt(len(xs)) if len(xs) > 1 else math.nan
    return (m, se, len(xs))


def fmt(ms, digits=0, unit=""):
    m, se, n = ms
    if n == 0 or not math.isfinite(m):
        return "-"
    if not math.isfinite(se):
        return f"{m:.{digits}f}{unit}"
    return f"{m:.{digits}f} ± {se:.{digits}f}{unit}"


def main():
    if len(sys.argv) not in (2, 4):
        sys.exit(__doc__)
    db = sys.argv[1]
    fast, slow = (sys.argv[2], sys.argv[3]) if len(sys.argv) == 4 else ("v1", "v2")
    con = sqlite3.connect(f"file:{db}?mode=ro", uri=True)
    (cid,) = con.execute(
        "SELECT id FROM campaigns ORDER BY registered_seq DESC, id DESC LIMIT 1"
    ).fetchone()
    jobs = con.execute(
        """SELECT cj.variant, cj.rate, j.seed, j.id FROM campaign_jobs cj
           JOIN jobs j ON j.id = cj.job_id
           WHERE cj.campaign_id = ? AND j.status = 'done'""",
        (cid,),
    ).fetchall()
    per = {}
    for variant, rate, seed, job in jobs:
        comp = con.execute(
            """SELECT density, pressure_mpa, block_steps, kinetic_energy_zj, sliding, coordination,
                      bonds
               FROM samples WHERE job_id = ? AND phase = 'compression' ORDER BY step""",
            (job,),
        ).fetchall()
        relax = con.execute(
            """SELECT pressure_mpa, phase_time_ns, coordination, bonds
               FROM samples WHERE job_id = ? AND phase = 'post_relax' ORDER BY step""",
            (job,),
        ).fetchall()
        if not comp or not relax:
            continue
        end = comp[-1]
        if end[2] != 1:
            sys.exit(f"{db}: job {job} has no one-step block at the end of compression "
                     "(stored before MODEL_VERSION 4)")
        p_c = end[1]
        contacts = end[5] * 1.0  # k_av = 2 N_c / N
        rec = per.setdefault(variant, {}).setdefault(rate, {})
        rec[seed] = {
            "p_c": p_c,
            "drop": 100.0 * (p_c - relax[-1][0]) / p_c,
            "ke": end[3],
            "sliding": end[4],
            "k": contacts,
            "dk": relax[-1][2] - end[5],
            "bonds": end[6],
            "dbonds": relax[-1][3] - end[6],
            "half": half_time(p_c, relax),
            "curve": [(r[0], r[1]) for r in comp],
        }
    particles = dict(con.execute(
        """SELECT cj.variant, MAX(j.particles) FROM campaign_jobs cj JOIN jobs j ON j.id = cj.job_id
           WHERE cj.campaign_id = ? GROUP BY cj.variant""",
        (cid,),
    ).fetchall())
    taus = {}
    if has_table(con, "relaxation_fits"):
        for variant, rate, model, t1, e1, t2, e2, p0, p1, p2 in con.execute(
            "SELECT variant, rate, model, tau1_ns, tau1_err, tau2_ns, tau2_err, "
            "p0_mpa, p1_mpa, p2_mpa FROM relaxation_fits WHERE campaign_id = ?",
            (cid,),
        ):
            # An exponential worth less than 0.5 % of p0 is not a stage.
            small = lambda a: a is None or p0 is None or abs(a) < 0.005 * abs(p0)  # noqa: E731
            taus[(variant, rate)] = (
                model,
                None if small(p1) else t1, e1,
                None if small(p2) else t2, e2,
            )

    print(f"| variant | p_c {fast} (MPa) | p_c {slow} (MPa) | rate effect (MPa) | drop {fast} (%) | "
          f"drop {slow} (%) | τ₁ {fast} (ns) | τ₂ {fast} (ns) | yield drop {fast} (MPa at ρ) | "
          f"yield drop {slow} | seeds |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    order = sorted(per, key=lambda v: (v != "base", v))
    for variant in order:
        f = per[variant].get(fast, {})
        s = per[variant].get(slow, {})
        common = sorted(set(f) & set(s))
        effect = mean_se([f[k]["p_c"] - s[k]["p_c"] for k in common])
        tau = taus.get((variant, fast))
        if tau is None:
            t1 = t2 = "-"
        else:
            model, a, ae, b, be = tau
            t1 = "-" if a is None else f"{a:.3g} ± {ae:.2g}" if ae is not None else f"{a:.3g}"
            t2 = "-" if b is None else f"{b:.3g} ± {be:.2g}" if be is not None else f"{b:.3g}"
            if model == "constant" or (a is None and b is None):
                t1 = t2 = "flat"
        print(
            f"| `{variant}` | {fmt(mean_se([r['p_c'] for r in f.values()]))} | "
            f"{fmt(mean_se([r['p_c'] for r in s.values()]))} | {fmt(effect)} | "
            f"{fmt(mean_se([r['drop'] for r in f.values()]), 1)} | "
            f"{fmt(mean_se([r['drop'] for r in s.values()]), 1)} | {t1} | {t2} | "
            f"{yield_drop(list(f.values()))} | {yield_drop(list(s.values()))} | "
            f"{len(f)}, {len(s)} |"
        )


    print()
    print(f"What the relaxation at {fast} is made of (mean ± SE over seeds; t½: median over "
          "seeds of the time to half the drop, where the drop exceeds 1 %)")
    print()
    print(f"| variant | KE_c (zJ/particle) | sliding at p_c (% of contacts) | bonds at p_c | "
          f"bonds gained | k_av at p_c | k_av gained | t½ (ns) |")
    print("|---|---|---|---|---|---|---|---|")
    for variant in order:
        f = per[variant].get(fast, {})
        n_part = particles.get(variant)
        ke = mean_se([r["ke"] / n_part if n_part else r["ke"] for r in f.values()])
        slide = mean_se([
            100.0 * r["sliding"] / (0.5 * r["k"] * n_part)
            if (n_part and r["sliding"] is not None and r["k"] > 0) else None
            for r in f.values()
        ])
        halves = [r["half"] for r in f.values() if r["half"] is not None]
        half = f"{statistics.median(halves):.3g}" if halves else "-"
        print(
            f"| `{variant}` | {fmt(ke, 0 if ke[0] > 100 else 1)} | {fmt(slide, 1)} | "
            f"{fmt(mean_se([r['bonds'] for r in f.values()]))} | "
            f"{fmt(mean_se([r['dbonds'] for r in f.values()]))} | "
            f"{fmt(mean_se([r['k'] for r in f.values()]), 2)} | "
            f"{fmt(mean_se([r['dk'] for r in f.values()]), 2)} | {half} ({len(halves)}) |"
        )


def half_time(p_c, relax):
    """Time at which p - p_end first falls to half of p_c - p_end (None: drop < 1 %)."""
    p_end = relax[-1][0]
    if p_c <= 0 or (p_c - p_end) < 0.01 * p_c:
        return None
    for p, t, _, _ in relax:
        if p - p_end <= 0.5 * (p_c - p_end):
            return t
    return None


def yield_drop(records):
    """Largest fall of the ensemble-mean p(rho) below rho = 0.65 after a local maximum."""
    if not records:
        return "-"
    grid = [r[0] for r in records[0]["curve"] if r[0] < 0.65]
    mean = []
    for k, rho in enumerate(grid):
        vals = [r["curve"][k][1] for r in records if len(r["curve"]) > k]
        mean.append((rho, statistics.fmean(vals)))
    best, at, peak, peak_rho = 0.0, None, -math.inf, None
    for rho, p in mean:
        if p > peak:
            peak, peak_rho = p, rho
        elif peak - p > best:
            best, at = peak - p, peak_rho
    return "none" if at is None or best < 0.5 else f"{best:.1f} at {at:.3f}"


def has_table(con, name):
    return con.execute(
        "SELECT 1 FROM sqlite_master WHERE name = ?", (name,)
    ).fetchone() is not None


if __name__ == "__main__":
    main()
