#!/usr/bin/env python3
"""Writes index.md and claims.json of a scripts/reproduce-paper run from the runs' own
summary.json / report.json files: every figure and claim of the paper with its command, the
measured numbers and whether they are as expected.

Usage: scripts/paper_index.py STAGE_DIR MODE TOTAL_SECONDS VERSION
  STAGE_DIR  the run's directory (reproduce-paper's staging directory)
  MODE       quick | full
Exit code: 0 every claim as expected, 1 some claim not, 2 bad usage; anything else a failure.
Runnable alone on a finished out/paper directory, e.g. `scripts/paper_index.py out/paper full 0 ""`.
"""
import csv, datetime, json, math, os, sys, traceback


def _crash(kind, value, tb):
    """A crash is not a verdict: exit 3, so that reproduce-paper never publishes after one."""
    traceback.print_exception(kind, value, tb)
    sys.stderr.flush()
    os._exit(3)


sys.excepthook = _crash

if len(sys.argv) != 5:
    print(__doc__.split("\n\n")[1], file=sys.stderr)
    sys.exit(2)
out, mode, total, version = sys.argv[1], sys.argv[2], float(sys.argv[3]), sys.argv[4]

def path(*p):
    return os.path.join(out, *p)

def load(p):
    with open(path(p)) as f:
        return json.load(f)

steps = {}
with open(path("logs", "steps.tsv")) as f:
    for line in f:
        name, rc, secs, cmd = line.rstrip("\n").split("\t", 3)
        steps[name] = {"rc": int(rc), "seconds": float(secs), "command": cmd}

claims = []

def claim(cid, step, text, expected, measured, ok):
    """ok: True/False against the expectation, None for a figure that is only reported."""
    status = "reported" if ok is None else ("as expected" if ok else "NOT as expected")
    claims.append({"id": cid, "step": step, "claim": text, "expected": expected,
                   "measured": measured, "status": status, "command": steps[step]["command"]})

def g(x, digits=4):
    if x is None:
        return "none"
    if isinstance(x, float):
        return f"{x:.{digits}g}"
    return str(x)

def read_trajectory(p):
    with open(path(p)) as f:
        return list(csv.DictReader(f))

def impact_jumps(rows, cols):
    """Pairs of (pre, post) rows of trajectory.csv: the values of cols just before and after."""
    jumps = []
    for a, b in zip(rows, rows[1:]):
        if a["kind"] == "pre" and b["kind"] == "post":
            jumps.append(({c: float(a[c]) for c in cols}, {c: float(b[c]) for c in cols}))
    return jumps

INCREASE_TOL = 1e-6  # relative to V0: the `check` suite's tolerance for "V non-increasing"

# ---- Figure 3: the double-mass observer --------------------------------------------------------
s = load("fig3-double-mass/summary.json")
claim("fig3.V_nonincreasing", "fig3-double-mass", "V(t) (eq. 47) never increases",
      f"largest increase <= {INCREASE_TOL:g} V0", g(s["max_V_increase_relative"]),
      s["max_V_increase_relative"] <= INCREASE_TOL)
r = s["V_end"] / s["V0"]
claim("fig3.V_to_zero", "fig3-double-mass", "V -> 0: the slave finds the master's state (Theorem 1)",
      "V(200 s) / V0 <= 1e-6", f"V0 = {g(s['V0'])} J, V(200 s) = {g(s['V_end'])} J, ratio {g(r)}, "
      f"V <= 1e-6 V0 from t = {g(s['sync_time'])} s", r <= 1e-6)
acc = s["accumulations"]
claim("fig3.accumulations", "fig3-double-mass", "synchronisation also through accumulation points",
      ">= 1 accumulation passed", f"{len(acc)} at t = " + ", ".join(f"{a['t']:.1f} s" for a in acc),
      len(acc) >= 1)
claim("fig3.poisson_admissible", "fig3-double-mass",
      "Poisson's law is compatible with switched kinematic constraints (no inadmissible slave impact)",
      "0 inadmissible impacts", f"{s['slave']['inadmissible_impacts']} of {s['slave']['impacts']}",
      s["slave"]["inadmissible_impacts"] == 0)

# ---- Figure 5: the beam observer, and the other node of mode 3 ---------------------------------
def beam_claims(prefix, step, label):
    s = load(f"{step}/summary.json")
    rows = read_trajectory(f"{step}/trajectory.csv")
    jumps = impact_jumps(rows, ["V", "V_1", "V_2", "V_3"])
    v0 = s["V0"]
    dV3 = max((abs(b["V_3"] - a["V_3"]) for a, b in jumps), default=0.0) / v0
    d12 = max((b["V_1"] + b["V_2"] - a["V_1"] - a["V_2"] for a, b in jumps), default=0.0) / v0
    up1 = sum(1 for a, b in jumps if b["V_1"] > a["V_1"])
    up2 = sum(1 for a, b in jumps if b["V_2"] > a["V_2"])
    gm = min(float(x["g_m1"]) for x in rows)
    gs = min(float(x["g_s1"]) for x in rows)
    claim(f"{prefix}.V_nonincreasing", step, f"{label}: V(t) never increases",
          f"largest increase <= {INCREASE_TOL:g} V0", g(s["max_V_increase_relative"]),
          s["max_V_increase_relative"] <= INCREASE_TOL)
    ratio = s["V_end"] / v0
    claim(f"{prefix}.V_to_zero", step, f"{label}: V -> 0", "V(100 s) / V0 <= 1e-3",
          f"V0 = {g(v0)} J, V(100 s) = {g(s['V_end'])} J, ratio {g(ratio)}", ratio <= 1e-3)
    claim(f"{prefix}.V3_decoupled", step,
          f"{label}: mode 3 is not influenced by the impacts (the support is at its node)",
          "max |V_3+ - V_3-| <= 1e-9 V0 over all impacts", f"{g(dV3)} V0 over {len(jumps)} impacts",
          dV3 <= 1e-9)
    claim(f"{prefix}.V12_sum", step,
          f"{label}: V_1 and V_2 may increase at impacts, their sum does not",
          "max (V_1 + V_2)+ - (V_1 + V_2)- <= 1e-9 V0",
          f"{g(d12)} V0; V_1 rose at {up1}, V_2 at {up2} of {len(jumps)} impacts", d12 <= 1e-9)
    claim(f"{prefix}.gaps", step,
          f"{label}: the master's displacement at x_c stays >= 0, the slave's does not",
          "min g_m >= -1e-8 m and min g_s < 0", f"min g_m = {g(gm)} m, min g_s = {g(gs)} m",
          gm >= -1e-8 and gs < 0)
    return s

s5 = beam_claims("fig5", "fig5-beam", "beam (node 2)")
s1 = beam_claims("node1", "beam-node1", "beam (node 1)")
claim("node1.chatter", "beam-node1", "node 1 vs node 2: master impacts and accumulations in 100 s",
      "reported", f"node 1: {sum(s1['impacts_per_contact'])} impacts, {len(s1['accumulations'])} "
      f"accumulations; node 2: {sum(s5['impacts_per_contact'])} impacts, "
      f"{len(s5['accumulations'])} accumulations", None)

# ---- Certification -----------------------------------------------------------------------------
def cert_claim(cid, step, text, verdict):
    c = load(f"{step}/report.json")
    measured = (f"verdict {c['verdict']}, L_S = {c['L_S']:.9g}, L_Z = {c['L_Z']:.9g}, "
                f"methods agree: {'yes' if c['agree'] else 'no'}")
    if c.get("margin") and c["margin"].get("found"):
        m = c["margin"]
        measured += (f"; nearest monotone restitution ({m['restitution'][0]:.3f}, "
                     f"{m['restitution'][1]:.3f}) at distance {m['distance']:.3f}")
    claim(cid, step, text, f"{verdict}, methods agree", measured,
          c["verdict"] == verdict and c["agree"])
    return c

cert_claim("certify.double-mass", "certify-double-mass",
           "Example 1's law (Poisson, eps = 0.8 on both contacts) is maximal monotone", "monotone")
cert_claim("certify.beam", "certify-beam", "Example 2's law (Poisson, eps = 0.7) is maximal monotone",
           "monotone")
cc = cert_claim("certify.counter-case", "certify-counter-case",
                "coupled contacts (normalised coupling 0.8) with eps = (0.9, 0.1): NOT maximal monotone",
                "not_monotone")
cert_claim("certify.counter-equal", "certify-counter-equal",
           "the same coupled contacts with one global eps = 0.5: maximal monotone", "monotone")

# ---- The (eps1, eps2) map ----------------------------------------------------------------------
with open(path("monotonicity-map", "sweep.csv")) as f:
    grid = [{k: float(v) for k, v in row.items()} for row in csv.DictReader(f)]
bad = [p for p in grid if p["monotone"] < 0.5]
diag_bad = [p for p in grid if abs(p["eps1"] - p["eps2"]) < 1e-12 and p["monotone"] < 0.5]
square = min((max(p["eps1"], p["eps2"]) for p in bad), default=1.0)
n = int(round(math.sqrt(len(grid))))
claim("map.diagonal", "monotonicity-map", "equal coefficients (eps1 = eps2) are monotone",
      "every diagonal grid point monotone",
      f"{n} x {n} grid, {len(grid) - len(bad)} of {len(grid)} points monotone; "
      f"{len(diag_bad)} non-monotone on the diagonal", len(diag_bad) == 0 and len(grid) == n * n)
step = 1.0 / (n - 1)

def band(total):
    """Half-width of the monotone run around the diagonal on the anti-diagonal eps1 + eps2 = total."""
    line = sorted((abs(p["eps1"] - p["eps2"]) / 2, p["monotone"]) for p in grid
                  if abs(p["eps1"] + p["eps2"] - total) < step / 2)
    width = 0.0
    for d, mono in line:
        if mono < 0.5:
            break
        width = d
    return width

b1, b16 = band(1.0), band(1.6)
claim("map.close", "monotonicity-map", "different but close coefficients stay monotone",
      f"a monotone band around the diagonal wider than the grid ({step:.3g}) at eps1 + eps2 = 1",
      f"monotone for |eps1 - eps2| / 2 <= {b1:.3g} on eps1 + eps2 = 1, <= {b16:.3g} on "
      f"eps1 + eps2 = 1.6 (the band narrows towards (1, 1))", b1 > 2 * step)
claim("map.small", "monotonicity-map", "different but small coefficients stay monotone",
      f"a monotone square max(eps1, eps2) < s wider than the grid ({step:.3g})",
      f"every grid point with max(eps1, eps2) < {square:.3g} is monotone", square > 2 * step)
e = cc["restitution"]
near = min(grid, key=lambda p: (p["eps1"] - e[0]) ** 2 + (p["eps2"] - e[1]) ** 2)
claim("map.counter-point", "monotonicity-map",
      "the map at the counter-case's (0.9, 0.1) agrees with its certificate",
      f"not monotone, L_S = {cc['L_S']:.6g}",
      f"grid point ({near['eps1']:g}, {near['eps2']:g}): L_S = {near['L_S']:.6g}, "
      f"monotone = {int(near['monotone'])}",
      near["monotone"] < 0.5 and abs(near["L_S"] - cc["L_S"]) <= 1e-6 * cc["L_S"]
      and abs(near["eps1"] - e[0]) < 1e-9 and abs(near["eps2"] - e[1]) < 1e-9)

# ---- Monte-Carlo -------------------------------------------------------------------------------
def mc_claims(prefix, step, label):
    m = load(f"{step}/summary.json")["results"]
    lo, hi = m["fraction_synchronized_ci"]
    q = m["sync_time_quantiles"] or {}
    claim(f"{prefix}.synchronised", step,
          f"{label}: every slave initial condition synchronises (V <= {m['sync_tolerance']:g} V0)",
          "all trials synchronised",
          f"{round(m['fraction_synchronized'] * m['trials'])} of {m['trials']} over {g(m['t_end'])} s "
          f"(95 % Wilson interval [{lo:.4f}, {hi:.4f}]); sync time 5/50/95 %: "
          f"{g(q.get('0.05'))} / {g(q.get('0.5'))} / {g(q.get('0.95'))} s",
          m["trials_ok"] == m["trials"] and m["fraction_synchronized"] == 1.0)
    claim(f"{prefix}.V_nonincreasing", step, f"{label}: V never increases in any trial",
          f"worst increase <= {INCREASE_TOL:g} V0", g(m["worst_max_V_increase"]),
          m["worst_max_V_increase"] <= INCREASE_TOL)
    return m

mc_claims("mc.double-mass", "montecarlo-double-mass", "double mass")
p = load("montecarlo-double-mass/summary.json")["results"]["pairs"]
claim("mc.double-mass.pairs", "montecarlo-double-mass",
      "any two slaves under the same chi converge to each other (Definition 1)",
      "every pair synchronised", f"{p['synchronized']} of {p['count']} pairs; largest V_end / V0 "
      f"{g(p['max_V_end_over_V0'])}", p["count"] > 0 and p["synchronized"] == p["count"])
mb = mc_claims("mc.beam", "montecarlo-beam", "beam")
# Mode 3 is decoupled from the support, so late in every trial V ~ V_3, a damped oscillator whose
# energy decays on average at the rate d / (rho A) (closed form; C = d l I, M = rho A l I).
beam = load("fig5-beam/summary.json")
rate = mb["rate_quantiles"]["0.5"]
claim("mc.beam.rate", "montecarlo-beam",
      "late decay of V is mode 3's damping alone: rate d / (rho A) = 0.085 1/s (closed form)",
      "median fitted rate within 2 % of 0.085 1/s",
      f"median {rate:.5g} 1/s (5 %: {mb['rate_quantiles']['0.05']:.5g}, 95 %: "
      f"{mb['rate_quantiles']['0.95']:.5g})", abs(rate / 0.085 - 1) <= 0.02)

# ---- check reports -----------------------------------------------------------------------------
def check_claims(prefix, step, label, expected):
    rep = load(f"{step}/report.json")
    status = {c["name"]: c["status"] for c in rep["checks"]}
    for c in rep["checks"]:
        want = expected.get(c["name"], expected.get("*"))
        claim(f"{prefix}.{c['name']}", step, f"{label}: {c['claim']}",
              want if want else "reported", f"{c['status']}: {c['message']}",
              None if want is None else c["status"] == want)
    missing = [k for k in expected if k != "*" and k not in status]
    if missing:
        claim(f"{prefix}.missing", step, f"{label}: every expected check ran", "none missing",
              ", ".join(missing), False)

check_claims("check.double-mass", "check-double-mass", "double mass", {"*": "pass"})
check_claims("check.beam", "check-beam", "beam", {"*": "pass"})
check_claims("check.counter-case", "check-counter-case", "counter-case",
             {"energy_identity": "pass", "dissipativity": "pass", "maximal_monotonicity": "fail",
              "assumptions": "fail", "theorem1_ais": "not_applicable"})

# ---- index.md ----------------------------------------------------------------------------------
gap0_node2 = float(read_trajectory("fig5-beam/trajectory.csv")[0]["g_m1"])
gap0_node1 = float(read_trajectory("beam-node1/trajectory.csv")[0]["g_m1"])
beam_W = "see systems/beam.yaml"
with open(path("systems", "beam.yaml")) as f:
    for line in f:
        if line.startswith("W:"):  # `impactkit example` writes W as one JSON-compatible flow list
            beam_W = "(" + ", ".join(f"{row[0]:.4g}" for row in json.loads(line[2:])) + ")"
# Beyond the paper: imperfect collision measurements (docs/robustness.md). V (eq. 47) from the
# master's and the slave's grid rows of trajectory.csv, M and K from systems/double-mass.yaml.
def flow_matrix_of(system_file, key):
    with open(path(system_file)) as f:
        for line in f:
            if line.startswith(key + ":"):
                return json.loads(line[len(key) + 1:])
    raise KeyError(key)

def grid_rows(step):
    return {float(r["t"]): r for r in read_trajectory(os.path.join(step, "trajectory.csv"))
            if r["kind"] == "grid"}

def energy_at_end(master_step, slave_step):
    Mm, Km = flow_matrix_of("systems/double-mass.yaml", "M"), flow_matrix_of("systems/double-mass.yaml", "K")
    m, s = grid_rows(master_step), grid_rows(slave_step)
    t = max(set(m) & set(s))
    f = len(Mm)
    e = [float(m[t][f"q_m{i + 1}"]) - float(s[t][f"q_s{i + 1}"]) for i in range(f)]
    v = [float(m[t][f"u_m{i + 1}"]) - float(s[t][f"u_s{i + 1}"]) for i in range(f)]
    quad = lambda A, x: sum(x[i] * A[i][j] * x[j] for i in range(f) for j in range(f))
    return t, 0.5 * quad(Mm, v) + 0.5 * quad(Km, e)

t_r, V_clean = energy_at_end("robustness-master", "robustness-clean")
_, V_late = energy_at_end("robustness-master", "robustness-late")
_, V_comp = energy_at_end("robustness-master", "robustness-compensated")
claim("robustness.latency_compensated", "robustness-compensated",
      "a constant latency leaves a V floor that --latency-compensation removes",
      "V(end) compensated = noiseless to 1e-12 relative; latency V(end) > 100 x noiseless",
      f"V({g(t_r)}): noiseless {g(V_clean)}, latency 1e-4 {g(V_late)}, compensated {g(V_comp)}",
      abs(V_comp - V_clean) <= 1e-12 * (V_clean + 1e-12) and V_late > 100 * V_clean)
_, V_plain = energy_at_end("robustness-master", "robustness-plain")
_, V_gated = energy_at_end("robustness-master", "robustness-gated")
gate = load("robustness-gated/summary.json")["slave"]["gating"]
claim("robustness.gate_spurious", "robustness-gated",
      "the window gate against spurious impacts (false rate 0.05/s, seed 1)",
      "reported (docs/robustness.md: the gate rejects spurious impacts far from the slave's contact)",
      f"V({g(t_r)}): plain {g(V_plain)}, gated {g(V_gated)}, noiseless {g(V_clean)}; "
      f"{gate['rejected']} rejected, {gate['accepted']} accepted", None)

rb = load("robustness-study/summary.json")["results"]
def rb_fit(kind, gating):
    for f in rb["fits"]:
        if f["kind"] == kind and f["gating"] == gating:
            return f["median_floor_fit"]
    return None
def rb_level(kind, level, gating):
    for L in rb["levels"]:
        if L["kind"] == kind and L["gating"] == gating and abs(L["level"] - level) <= 1e-12 * level:
            return L
    return None
fit = rb_fit("jitter", "none")
slope_ok = None
slope_text = "no fit"
if fit and fit.get("slope") is not None:
    hw = fit.get("ci95_half_width")
    slope_text = f"slope {g(fit['slope'])} +- {g(hw) if hw is not None else '-'} (95 %)"
    slope_ok = hw is not None and abs(fit["slope"] - 2.0) <= hw
claim("robustness.jitter_slope", "robustness-study",
      "the V floor grows as sigma^2 under timing jitter (double mass, 300 s, plain observer)",
      "slope of log V_floor on log sigma (median floors) = 2 within its 95 % CI",
      slope_text, slope_ok)
parts = []
for kind, level in [("jitter", 1e-4), ("miss", 0.01), ("false-rate", 0.05)]:
    for gating in ["none", "window"]:
        L = rb_level(kind, level, gating)
        if L:
            parts.append(f"{kind} {g(level)} {gating}: median floor {g(L['V_floor']['q50'])}, "
                         f"reached {g(L['fraction_reached'])}")
claim("robustness.study_gate", "robustness-study",
      "plain observer against the window gate with filled-in misses (median V floor over the last third)",
      "reported (docs/robustness.md, \"A worked study\")", "; ".join(parts), None)

ok = sum(1 for c in claims if c["status"] == "as expected")
notok = [c for c in claims if c["status"] == "NOT as expected"]
reported = sum(1 for c in claims if c["status"] == "reported")

def table(ids_prefix):
    rows = ["| claim | expected | measured | status |", "|---|---|---|---|"]
    for c in claims:
        if c["id"].startswith(ids_prefix):
            cell = lambda x: str(x).replace("|", "\\|").replace("\n", " ")
            st = c["status"] if c["status"] != "NOT as expected" else "**NOT as expected**"
            rows.append(f"| {cell(c['claim'])} | {cell(c['expected'])} | {cell(c['measured'])} | {st} |")
    return "\n".join(rows)

def cmd(step):
    return f"```sh\n{steps[step]['command']}\n```"

def files(step, names):
    return "Files: " + ", ".join(f"[{n}]({step}/{n})" for n in names) + f", [log](logs/{step}.log)."

md = []
A = md.append
A("# The paper, reproduced")
A("")
A(f"Written by `scripts/reproduce-paper{' --quick' if mode == 'quick' else ''}` on "
  f"{datetime.datetime.now(datetime.timezone.utc).strftime('%Y-%m-%d %H:%M UTC')} with "
  f"impactkit {version}, in {total:.1f} s ({mode} run). Every command below was run in this "
  "directory, with `impactkit` the built CLI (`build/cli/impactkit`); copy one to re-run it. The "
  "system files are in [systems/](systems/) (the built-in examples as `impactkit example NAME` "
  "prints them, and the counter-case from `docs/examples/`). Every number is read from the run's "
  "`summary.json` or `report.json`; the same claims are in [claims.json](claims.json).")
A("")
A(f"**{ok} claims as expected, {len(notok)} not as expected, {reported} figures reported only.**")
if notok:
    A("")
    A("Not as expected: " + "; ".join(f"`{c['id']}`" for c in notok) + ".")
A("")
A("## Where the paper is ambiguous: what the toolkit chose")
A("")
A("- **The beam's sign of W.** Eq. 49 as printed gives v_1(x_c) < 0, and the paper's master state "
  "q_m0 = (0.05, 0, 0) is admissible only for g = -(v(x_c)^T q + e(t)). So W = -v(x_c) "
  f"(W = {beam_W} here); Figure 5's displacement at the support is this g.")
A("- **Frame motion in the gap.** The paper measures w from the excited frame and closes the contact "
  "at w(t, x_c) = 0: the stop is fixed in space while the frame moves, a rheonomic gap offset "
  "r(t) = -e0 cos(omega t) (`--beam-stop fixed`, the default; `--beam-stop moving` puts the stop on "
  "the frame, r = 0).")
A("- **Which node of mode 3.** Mode 3 has two interior nodes, x_c / l = 0.50358 and 0.86770; the "
  "paper says only \"a node of the third eigenmode\". The toolkit's default, used for Figure 5, is "
  "node 2 (0.868, nearer the free end, `--node 2`), where the paper's master state starts "
  f"{1000 * gap0_node2:.1f} mm from the stop. Node 1 (`--node 1`) is run too, below: there the master "
  f"starts {1000 * gap0_node1:.1f} mm from the stop and impacts {sum(s1['impacts_per_contact'])} times "
  f"in 100 s instead of {sum(s5['impacts_per_contact'])}, while V_3 is again untouched by the impacts "
  "and V -> 0 alike. Either node keeps mode 3 out of the impacts, which is all the example needs.")
A("- **Impact law.** Both examples use the generalized Poisson law (eqs. 13-14), as the paper does.")
A("- **Monte-Carlo draws.** Slave initial states are the example's slave state plus independent "
  "uniform offsets in [-1, 1] on every q and u (the `montecarlo` default); \"synchronised\" means "
  "V <= 1e-6 V0 from some time to the end.")
A("- **The counter-case.** The paper cites, but does not show, coupled contacts with different "
  "coefficients that are not monotone; [docs/examples/coupled-nonmonotone.yaml](systems/"
  "coupled-nonmonotone.yaml) is one (a point mass in a wedge, coupling 0.8, eps = (0.9, 0.1)). "
  "Its `check` runs every claim except `proposition2_bounds`, which does not concern the law.")
A("")
A("## Figure 3: the double-mass observer (Example 1)")
A("")
A("![Figure 3: V on a log axis (top), q_m1 and q_s1 (bottom)](fig3-double-mass/figure.png)")
A("")
A(cmd("fig3-double-mass"))
A("")
A(files("fig3-double-mass", ["figure.png", "figure.svg", "summary.json", "trajectory.csv", "events.csv"]))
A("")
A(table("fig3."))
A("")
A("## Figure 5: the beam observer (Example 2)")
A("")
A("![Figure 5: V and V_1..V_3 on a log axis (top), the displacement at x_c of master and slave "
  "(bottom)](fig5-beam/figure.png)")
A("")
A(cmd("fig5-beam"))
A("")
A(files("fig5-beam", ["figure.png", "figure.svg", "summary.json", "trajectory.csv", "events.csv"]))
A("")
A(table("fig5."))
A("")
A("### The other node of mode 3")
A("")
A("![The beam with the support at node 1 of mode 3](beam-node1/figure.png)")
A("")
A(cmd("beam-node1"))
A("")
A(files("beam-node1", ["figure.png", "summary.json", "trajectory.csv"]))
A("")
A(table("node1."))
A("")
A("## Certification of the impact laws (Definition 3, Proposition 1)")
A("")
for step, title in [("certify-double-mass", "Example 1"), ("certify-beam", "Example 2"),
                    ("certify-counter-case", "the counter-case"),
                    ("certify-counter-equal", "the counter-case's contacts with equal coefficients")]:
    A(f"{title}: [report.md]({step}/report.md), [report.json]({step}/report.json), "
      f"[log](logs/{step}.log).")
    A("")
    A(cmd(step))
    A("")
A(table("certify."))
A("")
A("## The (eps1, eps2) monotonicity map of two coupled contacts")
A("")
A("![L_S over the (eps1, eps2) square; white: monotone](monotonicity-map/sweep.png)")
A("")
A(cmd("monotonicity-map"))
A("")
A(files("monotonicity-map", ["sweep.png", "sweep.svg", "sweep.csv", "report.md", "report.json"]))
A("")
A(table("map."))
A("")
A("## Monte-Carlo studies of Theorem 1")
A("")
for step in ["montecarlo-double-mass", "montecarlo-beam"]:
    A(f"![V envelope, {step}]({step}/envelope.png)")
    A("")
    A(cmd(step))
    A("")
    A(files(step, ["report.md", "summary.json", "trials.jsonl", "envelope.png", "sync_times.png"]))
    A("")
A(table("mc."))
A("")
A("## `impactkit check`: every claim of the paper on each system")
A("")
for step in ["check-double-mass", "check-beam", "check-counter-case"]:
    A(cmd(step))
    A("")
    A(f"Files: [report.md]({step}/report.md), [report.json]({step}/report.json), "
      f"[log](logs/{step}.log).")
    A("")
A(table("check."))
A("")
A("## Beyond the paper: imperfect collision measurements")
A("")
A("The master's log corrupted by `impactkit measure`, the slave replayed from it by `observe --events` "
  "(docs/robustness.md): the paper's observer against the window gate, a latency against its "
  "compensation. V from the two trajectory.csv files.")
A("")
for step in ["robustness-master", "robustness-measure-false", "robustness-measure-latency",
             "robustness-clean", "robustness-plain", "robustness-gated", "robustness-late",
             "robustness-compensated"]:
    A(cmd(step))
    A("")
A(files("robustness-gated", ["summary.json", "trajectory.csv", "gate.csv"]))
A("")
A(cmd("robustness-study"))
A("")
A(files("robustness-study", ["summary.json", "report.md", "floor.png", "vt.png"]))
A("")
A(table("robustness."))
A("")
A("## Commands, exit codes and times")
A("")
A("| step | command | exit | wall [s] |")
A("|---|---|---|---|")
for name, st in steps.items():
    A(f"| {name} | `{st['command']}` | {st['rc']} | {st['seconds']:.2f} |")
A(f"| total | | | {total:.1f} |")
A("")

with open(path("index.md"), "w") as f:
    f.write("\n".join(md))
with open(path("claims.json"), "w") as f:
    json.dump({"mode": mode, "total_seconds": total, "version": version, "claims": claims,
               "steps": steps}, f, indent=1)
    f.write("\n")
print(f"reproduce-paper: {ok} claims as expected, {len(notok)} not, {reported} reported", file=sys.stderr)
for c in notok:
    print(f"reproduce-paper: NOT as expected: {c['id']}: {c['measured']}", file=sys.stderr)
sys.exit(1 if notok else 0)
