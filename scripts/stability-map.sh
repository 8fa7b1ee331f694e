#!/usr/bin/env bash
# The stability map of issue 15: where each knob of the engine breaks, how it
# fails, and what the energy ledger says on the way.
#
#   scripts/stability-map.sh [--quick] > map.md
#
# Every entry is one `sweep simulate` job (release build): by default N = 300,
# seed 1, the study's laws, 0.2 ns of pre-relaxation, compression 0.5 -> 0.95
# at v1 (2e-5 per step at dt = 0.04 T, i.e. the same physical rate at every dt),
# 1 ns of post-relaxation. Each knob is moved alone; the last table moves the
# shear viscosity against the time step. The tables are Markdown,
# printed as they are measured (measured here: under 4 minutes after the
# build, beside another single-threaded job; --quick: fewer points). The largest stable time step is found by bisection in
# log(dt) to 2 %.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
exec python3 - "$@" <<'PY'
import math, os, re, subprocess, sys, tempfile, csv

QUICK = "--quick" in sys.argv
SWEEP = os.path.abspath("target/release/sweep")
BASE_N = 300
V1 = 1e-5          # strain per step of v1 at dt = 0.04 T
DT0 = 0.04

def run(extra, n=BASE_N, eps=None, dt=DT0, pre=0.2, post=1.0):
    """One job; returns a dict with ok, reason, rel (relative imbalance), p (MPa at the end
    of compression), overlap (largest h/d), ns (per particle-step), rss (max RSS, kB)."""
    eps = V1 * dt / DT0 if eps is None else eps
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "t.csv")
        rss_file = os.path.join(tmp, "rss")
        cmd = ["/usr/bin/time", "-f", "%M", "-o", rss_file, SWEEP, "simulate", "--particles", str(n), "--strain-per-step", repr(eps),
               "--dt-factor", repr(dt), "--pre-relax-ns", repr(pre), "--post-relax-ns", repr(post),
               "--out", out] + extra
        r = subprocess.run(cmd, capture_output=True, text=True)
        try:
            rss = float(open(rss_file).read().split()[-1])  # kB, GNU time's %M
        except (OSError, ValueError, IndexError):
            rss = None
        res = {"ok": r.returncode == 0, "rss": rss, "err": r.stderr}
        if r.returncode != 0:
            lines = [l for l in r.stderr.strip().splitlines()
                     if l.strip() and not l.startswith("Command exited")]
            msg = lines[-1] if lines else "exit %d" % r.returncode
            msg = re.sub(r"^(error|Caused by):\s*", "", msg).strip()
            res["reason"] = msg
        m = re.search(r"\(([-+0-9.e]+) relative\)", r.stdout)
        res["rel"] = float(m.group(1)) if m else None
        m = re.search(r"pressure at the end of compression: ([-0-9.]+) MPa", r.stdout)
        res["p"] = float(m.group(1)) if m else None
        m = re.search(r"pressure at the end of relaxation: ([-0-9.]+) MPa", r.stdout)
        res["p_end"] = float(m.group(1)) if m else None
        m = re.search(r"\(([0-9.]+) ns per particle-step\)", r.stdout)
        res["ns"] = float(m.group(1)) if m else None
        m = re.search(r"neighbour list: (\d+) rebuilds", r.stdout)
        res["rebuilds"] = int(m.group(1)) if m else None
        m = re.search(r"steps: (\d+)", r.stdout)
        res["steps"] = int(m.group(1)) if m else None
        overlap, finite = 0.0, True
        if os.path.exists(out):
            with open(out) as f:
                for row in csv.DictReader(f):
                    v = float(row["max_overlap"])
                    finite &= math.isfinite(float(row["pressure_mpa"]))
                    overlap = max(overlap, v)
        res["overlap"] = overlap
        res["finite"] = finite
        return res

def cell(r):
    if not r["ok"]:
        return "fails: " + r["reason"].replace("|", "/")
    rel = "%.2f %%" % (100 * r["rel"]) if r["rel"] is not None else "n/a"
    p = "%.0f MPa" % r["p"] if r["p"] is not None else "n/a"
    return "runs; p_c %s, ledger %s, max h/d %.4f" % (p, rel, r["overlap"])

def table(title, header, rows):
    print("\n### %s\n" % title)
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    for row in rows:
        print("| " + " | ".join(str(c) for c in row) + " |")
    sys.stdout.flush()

# 1. The largest stable dt per law set, by bisection, and the accuracy limit.
LAW_SETS = [
    ("all laws (the study)", []),
    ("no bonds", ["--no-bonds"]),
    ("no friction", ["--no-friction"]),
    ("no viscous", ["--no-viscous"]),
    ("elastic + viscous", ["--no-friction", "--no-hamaker", "--no-bonds"]),
    ("plain Hertz + Mindlin", ["--no-viscous", "--no-hamaker", "--no-bonds", "--c-h", "0"]),
]
if QUICK:
    LAW_SETS = LAW_SETS[:2]
rows = []
for name, extra in LAW_SETS:
    ref = run(extra)
    lo, hi = DT0, None
    probe = 2 * DT0
    seen = {DT0: ref}
    while hi is None and probe <= 16:
        r = run(extra, dt=probe)
        seen[probe] = r
        if r["ok"]:
            lo = probe
            probe *= 2
        else:
            hi = probe
    fail = seen[hi]["reason"] if hi else ""
    while hi is not None and hi / lo > 1.02:
        mid = math.sqrt(lo * hi)
        r = run(extra, dt=mid)
        seen[mid] = r
        if r["ok"]:
            lo = mid
        else:
            hi, fail = mid, r["reason"]
    # Accuracy: the largest stable dt seen whose imbalance is within 1 % of W
    # of the default's (the dt-dependent part of the ledger).
    acc = max([d for d, r in seen.items()
               if r["ok"] and r["rel"] is not None and ref["rel"] is not None
               and abs(r["rel"] - ref["rel"]) <= 0.01] or [DT0])
    p_lo = seen[lo]["p"]
    rows.append([name, "%.3f" % lo, "%.3f" % hi if hi else "> 16", "%.0f×" % (lo / DT0),
                 "%.2f %%" % (100 * ref["rel"]) if ref["rel"] is not None else "n/a",
                 "%.3f" % acc,
                 "%.0f / %.0f MPa" % (ref["p"], p_lo) if ref["p"] and p_lo else "n/a",
                 fail.replace("|", "/")[:160]])
table("Largest stable time step (dt in T; default 0.04 T)",
      ["law set", "largest stable dt", "first unstable dt", "margin", "ledger at 0.04",
       "largest dt with ledger within 1 % of W of 0.04's", "p_c at 0.04 / at the largest",
       "how it fails"], rows)

# 2. Strain per step, at dt = 0.04 T: below 1e-6 the compression is cut to 2e5 steps.
rows = []
strains = [1e-10, 1e-8, 1e-6, 1e-5, 1e-4, 1e-3, 1e-2] if not QUICK else [1e-8, 1e-5, 1e-3]
for eps in strains:
    extra = []
    if eps < 1e-6:
        target = 0.5 * math.exp(2 * eps * 2e5)
        extra = ["--target-density", repr(target)]
        what = "to %.7f (2e5 steps)" % target
    else:
        what = "to 0.95"
    r = run(extra, eps=eps)
    rows.append(["%.0e" % eps, what, cell(r), "yes" if r["finite"] else "NO"])
table("Strain per step (dt = 0.04 T)", ["ε per step", "compression", "outcome", "stored values finite"], rows)

# 3. Densities.
rows = []
for target in ([0.95, 0.97, 0.98, 0.99] if not QUICK else [0.99]):
    rows.append(["target %.2f" % target, cell(run(["--target-density", repr(target)]))])
for initial in ([0.2, 0.35, 0.5, 0.7, 0.8] if not QUICK else [0.2, 0.8]):
    rows.append(["initial %.2f" % initial,
                 cell(run(["--set", "protocol.initial_density=%r" % initial]))])
table("Densities (v1)", ["density", "outcome"], rows)

# 4. System size: tiny cells, and the cost per particle-step up to N = 100,000
# (a compression 0.5 -> 0.52, no relaxation: every step in the dense phase of the list).
rows = []
for n in [2, 3, 10, 100]:
    rows.append(["N = %d" % n, cell(run([], n=n))])
table("Tiny systems (the study's protocol)", ["N", "outcome"], rows)
rows = []
for n in ([1000, 10000, 100000] if not QUICK else [1000, 10000]):
    r = run(["--target-density", "0.52"], n=n, pre=0.0, post=0.0)
    rss = "%.2f kB" % (r["rss"] / n) if r["rss"] else "n/a"
    per_build = "%.0f" % (r["steps"] / r["rebuilds"]) if r["rebuilds"] else "n/a"
    rows.append([n, "%.1f" % r["ns"] if r["ns"] else "n/a", rss, per_build, "runs" if r["ok"] else r["reason"]])
table("Cost against N (0.5 -> 0.52 at v1)", ["N", "ns per particle-step", "max RSS per particle",
      "steps per list rebuild", "outcome"], rows)

# 5. Materials far from alumina (E = 382 GPa, nu = 0.25, mu = 0.5, A_H = 1.52e-19 J).
MATERIALS = [
    ("E = 1 GPa", ["--set", "model.material.young_modulus_gpa=1"]),
    ("E = 10 GPa", ["--set", "model.material.young_modulus_gpa=10"]),
    ("E = 1 TPa", ["--set", "model.material.young_modulus_gpa=1000"]),
    ("μ = 0", ["--set", "model.material.friction_coefficient=0"]),
    ("μ = 2", ["--set", "model.material.friction_coefficient=2"]),
    ("A_H = 0", ["--set", "model.laws.hamaker.constant_j=0"]),
    ("A_H = 1e-19 J", ["--set", "model.laws.hamaker.constant_j=1e-19"]),
    ("A_H = 1e-18 J", ["--set", "model.laws.hamaker.constant_j=1e-18"]),
    ("ν = -0.5", ["--set", "model.material.poisson_ratio=-0.5"]),
    ("ν = 0.1", ["--set", "model.material.poisson_ratio=0.1"]),
    ("ν = 0.45", ["--set", "model.material.poisson_ratio=0.45"]),
    ("ν = 0.49", ["--set", "model.material.poisson_ratio=0.49"]),
]
if QUICK:
    MATERIALS = MATERIALS[::3]
rows = [[name, cell(run(extra))] for name, extra in MATERIALS]
table("Materials (v1, the study's laws)", ["material", "outcome"], rows)

# 6. The shear viscosity: its dashpots against the step (issue 32). At the
# default dt each viscosity is refused (γ dt > 1 for the stiffest dashpot at
# the overlap limit), warned (γ dt > 0.85) or run as it is; a refused or warned
# one is run again at the step where γ dt = 0.85, which validation proposes.
def drop(r):
    m_c = r.get("p")
    return None if not m_c or r.get("p_end") is None else 100 * (m_c - r["p_end"]) / m_c

def run_eta(eta, dt):
    res = run(["--set", "model.material.shear_viscosity_pa_s=%r" % eta], dt=dt)
    m = re.search(r"γ dt = ([0-9.]+) at dt", res["err"])
    res["number"] = float(m.group(1)) if m else None
    res["refused"] = "must be a viscosity the time step resolves" in res["err"]
    res["warned"] = "warning: the " in res["err"] and "dashpot" in res["err"]
    return res

def eta_cell(r):
    if r["refused"]:
        return "refused (γ dt = %.3g)" % r["number"]
    if not r["ok"]:
        return "fails: " + r["reason"].replace("|", "/")[:160]
    d = drop(r)
    return "%sdrop %.2f %%, ledger %.2f %%" % ("warned, " if r["warned"] else "",
                                           d if d is not None else float("nan"), 100 * r["rel"])

rows = []
for eta in ([0.001, 0.01, 0.1, 0.3, 1.0, 3.0, 10.0] if not QUICK else [0.001, 1.0]):
    r = run_eta(eta, DT0)
    fine = ""
    if r["number"] is not None:
        dt_ok = DT0 * 0.85 / r["number"]
        fine = "dt = %.2e T: %s" % (dt_ok, eta_cell(run_eta(eta, dt_ok * 0.999)))
    rows.append(["%g" % eta, eta_cell(r), fine or "(no warning)"])
table("Shear viscosity against the step (v1, N = 300; γ dt of the stiffest dashpot at h = 0.25 d)",
      ["η (Pa s)", "at dt = 0.04 T", "at the step validation proposes (γ dt = 0.85)"], rows)
PY
