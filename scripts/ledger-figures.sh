#!/usr/bin/env bash
# The energy ledger's figures of issue 15 (docs/stability.md):
#   1. how the imbalance scales with dt over a whole compression (N = 300,
#      v1's physical rate at every dt, 0.5 -> 0.95, 0.2 ns before, 1 ns after),
#      with the study's laws and without friction (no stiffening term);
#   2. a whole v1 job of the study (N = 1000, 10 ns before, 30 ns after);
#   3. a long relaxation: 1000 ns (3.4e7 steps) after a v1 compression, N = 100.
#
#   scripts/ledger-figures.sh > ledger.md
# (measured here: about 11 minutes after the build, 6 of them the long relaxation)
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
exec python3 - "$@" <<'PY'
import csv, os, re, subprocess, sys, tempfile

SWEEP = os.path.abspath("target/release/sweep")

def simulate(args):
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "t.csv")
        r = subprocess.run([SWEEP, "simulate", "--out", out] + args, capture_output=True, text=True)
        if r.returncode != 0:
            return None, r.stderr.strip().splitlines()[-1]
        with open(out) as f:
            rows = list(csv.DictReader(f))
        return rows, r.stdout

def ledger(row):
    keys = ["work_zj", "viscous_zj", "slip_zj", "breakage_zj", "held_kinetic_zj", "held_normal_zj",
            "held_tangential_zj", "held_bond_zj", "held_hamaker_zj", "imbalance_zj"]
    return {k: float(row[k]) for k in keys}

def relative(l):
    held = sum(l[k] for k in l if k.startswith("held_"))
    d = l["viscous_zj"] + l["slip_zj"] + l["breakage_zj"]
    return l["imbalance_zj"] / max(abs(l["work_zj"]), d, abs(held))

print("### Imbalance against dt (N = 300, seed 1, v1's physical rate)\n")
print("| dt (T) | study's laws: W (zJ) | imbalance / W | no friction: W (zJ) | imbalance / W |")
print("|---|---|---|---|---|")
for dt in [0.01, 0.02, 0.04, 0.08, 0.16, 0.32]:
    cells = [f"{dt:g}"]
    for extra in [[], ["--no-friction"]]:
        rows, info = simulate(["--particles", "300", "--strain-per-step", repr(1e-5 * dt / 0.04),
                               "--dt-factor", repr(dt), "--pre-relax-ns", "0.2",
                               "--post-relax-ns", "1"] + extra)
        if rows is None:
            cells += ["fails", info]
            continue
        l = ledger(rows[-1])
        cells += [f"{l['work_zj']:.4e}", f"{100 * l['imbalance_zj'] / l['work_zj']:+.3f} %"]
    print("| " + " | ".join(cells) + " |")
    sys.stdout.flush()

print("\n### A whole v1 job of the study (N = 1000, seed 1, 10 ns + compression + 30 ns)\n")
rows, info = simulate(["--rate", "v1", "--particles", "1000", "--seed", "1"])
comp = [r for r in rows if r["phase"] == "compression"][-1]
last = rows[-1]
print("| at | W (zJ) | viscous | slip | breakage | held | imbalance | / W |")
print("|---|---|---|---|---|---|---|---|")
for name, row in [("end of compression", comp), ("end of relaxation", last)]:
    l = ledger(row)
    held = sum(l[k] for k in l if k.startswith("held_"))
    print(f"| {name} | {l['work_zj']:.4e} | {l['viscous_zj']:.4e} | {l['slip_zj']:.4e} | "
          f"{l['breakage_zj']:.4e} | {held:.4e} | {l['imbalance_zj']:.4e} | "
          f"{100 * l['imbalance_zj'] / l['work_zj']:+.3f} % |")
print("\n" + "\n".join(l for l in info.splitlines() if l.startswith(("wall", "energy"))))
sys.stdout.flush()

print("\n### A long relaxation (N = 100, seed 1, v1 compression, 1000 ns = 3.4e7 steps after)\n")
rows, info = simulate(["--rate", "v1", "--particles", "100", "--seed", "1", "--pre-relax-ns", "1",
                       "--post-relax-ns", "1000"])
comp = ledger([r for r in rows if r["phase"] == "compression"][-1])
print("| t after compression (ns) | dissipated since (zJ) | imbalance change since (zJ) | / W of the compression |")
print("|---|---|---|---|")
post = [r for r in rows if r["phase"] == "post_relax"]
for target in [1, 10, 100, 1000]:
    row = min(post, key=lambda r: abs(float(r["phase_time_ns"]) - target))
    l = ledger(row)
    d = (l["viscous_zj"] + l["slip_zj"] + l["breakage_zj"]) - (comp["viscous_zj"] + comp["slip_zj"] + comp["breakage_zj"])
    di = l["imbalance_zj"] - comp["imbalance_zj"]
    print(f"| {float(row['phase_time_ns']):.1f} | {d:.4e} | {di:+.4e} | {100 * di / comp['work_zj']:+.4f} % |")
print("\n" + "\n".join(l for l in info.splitlines() if l.startswith(("wall", "steps", "energy"))))
PY
