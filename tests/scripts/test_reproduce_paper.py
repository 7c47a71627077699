#!/usr/bin/env python3
"""ctest scripts.reproduce_paper: runs `scripts/reproduce-paper --quick` against this tree's built CLI
and checks its output.

Usage: test_reproduce_paper.py CLI SOURCE_DIR   (or IMPACTKIT_CLI / IMPACTKIT_SOURCE_DIR in the env)

What is compared against what:
- index.md: every file it links exists (and every linked .png is a PNG); every claim of claims.json
  is "as expected" or "reported", and appears in index.md with the command that made it.
- The claims' statuses, re-derived here from the raw report.json / summary.json / csv files (not from
  the script's own verdicts), against independent facts:
  * double mass: W = I and M diagonal give a diagonal G, so each contact follows the scalar Poisson
    law and S has slopes eps and 1 only: L_S = 1 exactly (monotone); the beam (one contact) likewise;
  * counter-case: its counterexample pair is recomputed here from the Poisson law (eqs. 13-14, a 2x2
    LCP solved by enumeration) and the identity gamma+ = gamma- + G Lambda, and its monotonicity
    product (Lambda1 - Lambda2)^T (gamma_bar1 - gamma_bar2) must be > 0 (Definition 3 violated);
  * beam: the support is at a node of mode 3 (W_3 = 0) and M, C, K are diagonal, so the mode-3 error
    e = q_m3 - q_s3 is a free damped oscillator: its closed form is compared with trajectory.csv;
  * observers: V(t_end)/V0 small, V non-increasing on the grid; check reports pass (the
    counter-case's law check fails); Monte-Carlo: every trial synchronised.
- Safety of the script: bad options exit 2; a non-empty directory it did not write is refused and
  left untouched; no temporary sibling is left behind.
"""
import csv
import json
import math
import os
import re
import subprocess
import sys
import tempfile

failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print(f"FAIL: {what}", file=sys.stderr)


def load_json(*p):
    with open(os.path.join(*p)) as f:
        return json.load(f)


def flow_matrix(system_file, key):
    """A matrix written by `impactkit example` as one JSON-compatible YAML flow line `KEY: [[...]]`."""
    with open(system_file) as f:
        for line in f:
            if line.startswith(key + ":"):
                return json.loads(line[len(key) + 1:])
    raise KeyError(f"{system_file}: no line '{key}:'")


def solve2(A, b):
    """Solves A x = b for a 1x1 or 2x2 A (Cramer's rule)."""
    if len(b) == 1:
        return [b[0] / A[0][0]]
    det = A[0][0] * A[1][1] - A[0][1] * A[1][0]
    return [(b[0] * A[1][1] - A[0][1] * b[1]) / det, (A[0][0] * b[1] - b[0] * A[1][0]) / det]


def lcp(M, q):
    """The solution of 0 <= z ⊥ M z + q >= 0 for a 2x2 SPD M, by enumerating the active sets."""
    n = len(q)
    for mask in range(1 << n):
        act = [i for i in range(n) if mask >> i & 1]
        z = [0.0] * n
        if act:
            sub = solve2([[M[i][j] for j in act] for i in act], [-q[i] for i in act])
            for k, i in enumerate(act):
                z[i] = sub[k]
        w = [sum(M[i][j] * z[j] for j in range(n)) + q[i] for i in range(n)]
        if all(x >= -1e-12 for x in z) and all(x >= -1e-12 for x in w):
            return z
    raise RuntimeError("LCP without solution")


def poisson(G, eps, gm):
    """Generalized Poisson law on all contacts closed: compression then expansion (eqs. 13-14)."""
    n = len(gm)
    lc = lcp(G, gm)
    gc = [gm[i] + sum(G[i][j] * lc[j] for j in range(n)) for i in range(n)]
    # expansion: x = Lambda^E - E Lambda^C >= 0 ⊥ gamma+ = gamma^C + G Lambda^E >= 0
    qe = [gc[i] + sum(G[i][j] * eps[j] * lc[j] for j in range(n)) for i in range(n)]
    x = lcp(G, qe)
    lam = [lc[i] + x[i] + eps[i] * lc[i] for i in range(n)]
    gp = [gm[i] + sum(G[i][j] * lam[j] for j in range(n)) for i in range(n)]
    return lam, gp


def main():
    cli = sys.argv[1] if len(sys.argv) > 1 else os.environ.get("IMPACTKIT_CLI", "")
    src = sys.argv[2] if len(sys.argv) > 2 else os.environ.get("IMPACTKIT_SOURCE_DIR", "")
    if not (cli and os.access(cli, os.X_OK) and src):
        print("usage: test_reproduce_paper.py CLI SOURCE_DIR", file=sys.stderr)
        return 2
    script = os.path.join(src, "scripts", "reproduce-paper")

    with tempfile.TemporaryDirectory(prefix="impactkit-paper-") as tmp:
        # --- usage errors and the refusal to wipe a foreign directory ---
        r = subprocess.run([script, "--bogus"], capture_output=True, text=True)
        check(r.returncode == 2 and "--bogus" in r.stderr, f"unknown option: exit {r.returncode}")
        foreign = os.path.join(tmp, "foreign")
        os.makedirs(foreign)
        with open(os.path.join(foreign, "keep.txt"), "w") as f:
            f.write("data\n")
        r = subprocess.run([script, "--quick", "--out", foreign, "--cli", cli], capture_output=True,
                           text=True)
        check(r.returncode == 2 and os.path.exists(os.path.join(foreign, "keep.txt")),
              f"foreign --out directory: exit {r.returncode}, must be 2 and leave it untouched")

        # --- the quick run ---
        out = os.path.join(tmp, "paper")
        r = subprocess.run([script, "--quick", "--out", out, "--cli", cli], capture_output=True,
                           text=True)
        sys.stderr.write(r.stderr)
        check(r.returncode == 0, f"reproduce-paper --quick exited {r.returncode}")
        if not os.path.isfile(os.path.join(out, "index.md")):
            print("FAIL: no index.md", file=sys.stderr)
            return 1
        left = [n for n in os.listdir(tmp) if n.startswith(".paper.")]
        check(not left, f"temporary siblings left behind: {left}")

        with open(os.path.join(out, "index.md")) as f:
            index = f.read()
        # Every file index.md links to exists; the figures are PNGs.
        links = re.findall(r"\]\(([^)\s]+)\)", index)
        check(len(links) >= 40, f"index.md links only {len(links)} files")
        for link in links:
            target = os.path.join(out, link)
            check(os.path.exists(target), f"index.md links a missing file: {link}")
            if link.endswith(".png") and os.path.isfile(target):
                with open(target, "rb") as f:
                    check(f.read(8) == b"\x89PNG\r\n\x1a\n", f"{link} is not a PNG")
        for fig in ["fig3-double-mass/figure.png", "fig5-beam/figure.png", "monotonicity-map/sweep.png"]:
            check(fig in links, f"index.md does not show {fig}")
        for word in ["sign of W", "Frame motion", "node of mode 3"]:
            check(word in index, f"index.md does not explain '{word}'")

        # Every claim as expected (or only reported), listed in index.md with its command.
        claims = load_json(out, "claims.json")
        check(len(claims["claims"]) >= 30, f"only {len(claims['claims'])} claims")
        for c in claims["claims"]:
            check(c["status"] in ("as expected", "reported"), f"claim {c['id']}: {c['status']}: "
                  f"{c['measured']}")
            check(c["claim"].replace("|", "\\|") in index, f"claim {c['id']} not in index.md")
            check(c["command"] in index, f"command of {c['id']} not in index.md: {c['command']}")
        for name, st in claims["steps"].items():
            m = re.search(r"--out (\S+)", st["command"])
            # A directory, or a file for `measure` (its --out is the measured log).
            check(m is not None and (os.path.isdir(os.path.join(out, m.group(1))) or
                                     (name.startswith("robustness-measure") and
                                      os.path.isfile(os.path.join(out, m.group(1))))),
                  f"step {name}: its --out directory is missing")

        # --- independent re-derivations from the raw files ---
        # Certification: diagonal G (double mass), one contact (beam): L_S = 1 exactly.
        for ex in ["double-mass", "beam"]:
            rep = load_json(out, f"certify-{ex}", "report.json")
            G = rep["G"]
            offdiag = max((abs(G[i][j]) for i in range(len(G)) for j in range(len(G)) if i != j),
                          default=0.0)
            check(offdiag == 0.0, f"{ex}: G is not diagonal")
            check(rep["verdict"] == "monotone" and abs(rep["L_S"] - 1.0) <= 1e-12,
                  f"{ex}: verdict {rep['verdict']}, L_S = {rep['L_S']} (closed form: 1)")
        rep = load_json(out, "certify-counter-equal", "report.json")
        check(rep["verdict"] == "monotone", "counter-case with equal eps: not monotone")
        # Counter-case: recompute the counterexample from the Poisson law.
        rep = load_json(out, "certify-counter-case", "report.json")
        check(rep["verdict"] == "not_monotone" and rep["L_S"] > 1.0 + 1e-6,
              f"counter-case: verdict {rep['verdict']}, L_S = {rep['L_S']}")
        G, eps, ce = rep["G"], rep["restitution"], rep["counterexample"]
        pts = []
        for k in ("1", "2"):
            gm = ce["gamma" + k + "_minus"]
            lam, gp = poisson(G, eps, gm)
            check(all(abs(a - b) <= 1e-9 for a, b in zip(lam, ce["Lambda" + k])),
                  f"counterexample Lambda{k}: report {ce['Lambda' + k]}, recomputed {lam}")
            check(all(abs(a - b) <= 1e-9 for a, b in zip(gp, ce["gamma" + k + "_plus"])),
                  f"counterexample gamma{k}+: report {ce['gamma' + k + '_plus']}, recomputed {gp}")
            pts.append((lam, [(a + b) / 2 for a, b in zip(gp, gm)]))
        product = sum((pts[0][0][i] - pts[1][0][i]) * (pts[0][1][i] - pts[1][1][i]) for i in range(2))
        check(product > 1e-9, f"counterexample: (dLambda)^T (dgamma_bar) = {product}, must be > 0")
        # The map: the diagonal is monotone, the counter-case's point is not.
        with open(os.path.join(out, "monotonicity-map", "sweep.csv")) as f:
            grid = [{k: float(v) for k, v in row.items()} for row in csv.DictReader(f)]
        check(all(p["monotone"] == 1.0 for p in grid if p["eps1"] == p["eps2"]), "map: diagonal")
        check(any(p["monotone"] == 0.0 for p in grid), "map: no non-monotone point")

        # Observers.
        s = load_json(out, "fig3-double-mass", "summary.json")
        check(s["V_end"] / s["V0"] < 1e-6, f"double mass: V_end / V0 = {s['V_end'] / s['V0']}")
        s = load_json(out, "fig5-beam", "summary.json")
        check(s["V_end"] / s["V0"] < 1e-3, f"beam: V_end / V0 = {s['V_end'] / s['V0']}")
        beam_file = os.path.join(out, "systems", "beam.yaml")
        M, C, K, W = (flow_matrix(beam_file, k) for k in ("M", "C", "K", "W"))
        check(W[2][0] == 0.0 and M[2][2] == 1.0 and M[2][0] == M[2][1] == 0.0
              and C[2][0] == C[2][1] == 0.0 and K[2][0] == K[2][1] == 0.0,
              "beam: mode 3 is not decoupled in the system file")
        c, k = C[2][2], K[2][2]
        with open(os.path.join(out, "fig5-beam", "trajectory.csv")) as f:
            rows = list(csv.DictReader(f))
        grid_rows = [r for r in rows if r["kind"] == "grid"]
        e0 = float(grid_rows[0]["q_m3"]) - float(grid_rows[0]["q_s3"])
        v0 = float(grid_rows[0]["u_m3"]) - float(grid_rows[0]["u_s3"])
        wd = math.sqrt(k - c * c / 4)
        amp = math.hypot(e0, (v0 + c * e0 / 2) / wd)
        worst = 0.0
        for r in grid_rows:
            t = float(r["t"])
            env = math.exp(-c * t / 2)
            exact = env * (e0 * math.cos(wd * t) + (v0 + c * e0 / 2) / wd * math.sin(wd * t))
            worst = max(worst, abs(float(r["q_m3"]) - float(r["q_s3"]) - exact) / (amp * env))
        # 1e-5: the phase error CVODE (rtol 1e-10) may accumulate over ~1000 periods of mode 3.
        check(worst <= 1e-5, f"beam: mode-3 error vs closed form: {worst:.3g} of its envelope")
        for name in ["fig3-double-mass", "fig5-beam"]:
            with open(os.path.join(out, name, "trajectory.csv")) as f:
                vs = [(float(r["V"])) for r in csv.DictReader(f) if r["kind"] == "grid"]
            rise = max(b - a for a, b in zip(vs, vs[1:]))
            check(rise <= 1e-6 * vs[0], f"{name}: V rises by {rise} on the grid")

        # check reports and Monte-Carlo.
        for ex in ["double-mass", "beam"]:
            rep = load_json(out, f"check-{ex}", "report.json")
            bad = [c["name"] for c in rep["checks"] if c["status"] != "pass"]
            check(len(rep["checks"]) >= 8 and not bad, f"check {ex}: not passing: {bad}")
            mc = load_json(out, f"montecarlo-{ex}", "summary.json")["results"]
            check(mc["trials"] > 0 and mc["fraction_synchronized"] == 1.0,
                  f"montecarlo {ex}: {mc['fraction_synchronized']} synchronised")
        rep = load_json(out, "check-counter-case", "report.json")
        st = {c["name"]: c["status"] for c in rep["checks"]}
        check(st.get("maximal_monotonicity") == "fail" and st.get("energy_identity") == "pass",
              f"check counter-case: {st}")

    if failures:
        print(f"{len(failures)} failure(s)", file=sys.stderr)
        return 1
    print("reproduce-paper --quick: all checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
