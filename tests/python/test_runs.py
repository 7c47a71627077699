"""impactkit.impact, simulate and observe from Python against the CLI (summary.json field by
field, trajectory.csv), against closed forms (a single-contact impact, the energy identity
eq. 15, V non-increasing: Theorem 1), on bad input, and under Ctrl-C."""

import csv
import json
import os
import signal
import threading
import time

import numpy as np
import pytest

import impactkit

from study_compare import run_cli

# Keys of summary.json that measure the machine, not the run.
WALL_CLOCK_KEYS = {"wall_time_s", "simulated_seconds_per_wall_second"}


def read_trajectory(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    kinds = {"grid": 0.0, "pre": 1.0, "post": 2.0}
    table = np.array([[kinds[x] if j == 1 else float(x) for j, x in enumerate(r)] for r in body])
    return header, table


def assert_same_summary(cli_summary, py_summary):
    assert set(cli_summary) == set(py_summary)
    for key in cli_summary:
        if key in WALL_CLOCK_KEYS:
            continue
        # The same run: the same doubles (both written by the same code from the same numbers).
        assert py_summary[key] == cli_summary[key], key


CASES = [
    ("simulate", "double-mass", 20.0),
    ("observe", "double-mass", 20.0),
    ("simulate", "beam", 5.0),
    ("observe", "beam", 5.0),
]


@pytest.mark.parametrize("command,example,t_end", CASES)
def test_same_numbers_as_the_cli(cli, tmp_path, command, example, t_end):
    out = tmp_path / "cli"
    run_cli(cli, command, "--example", example, "--t-end", str(t_end), "--no-figure", "--quiet",
            "--out", str(out))
    with open(out / "summary.json") as f:
        cli_summary = json.load(f)
    system = impactkit.System.example(example)
    r = getattr(impactkit, command)(system, t_end=t_end)
    assert r.out is None
    assert_same_summary(cli_summary, r.summary)
    header, table = read_trajectory(out / "trajectory.csv")
    assert r.columns == header
    # trajectory.csv holds each double's shortest round-trip text: exactly the same numbers.
    np.testing.assert_array_equal(r.table, table)
    with open(out / "events.csv") as f:
        events = list(csv.DictReader(f))
    assert len(events) == len(r.events)
    assert [e["kind"] for e in events] == list(r.events["kind"])
    np.testing.assert_array_equal([float(e["t"]) for e in events], r.events["t"])
    np.testing.assert_array_equal([int(e["contact"]) for e in events], r.events["contact"])


def test_out_writes_the_cli_directory(cli, tmp_path):
    system = impactkit.System.example("double-mass")
    r = impactkit.observe(system, t_end=5.0, out=tmp_path / "py", no_figure=True)
    assert r.out == str(tmp_path / "py")
    run_cli(cli, "observe", "--example", "double-mass", "--t-end", "5", "--no-figure", "--quiet",
            "--out", str(tmp_path / "cli"))
    for name in ("trajectory.csv", "events.csv"):
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes()
    with open(tmp_path / "py" / "summary.json") as f:
        written = json.load(f)
    assert written == r.summary
    with open(tmp_path / "cli" / "summary.json") as f:
        assert_same_summary(json.load(f), written)


def test_named_arrays_are_the_trajectory_columns():
    system = impactkit.System.example("double-mass")
    r = impactkit.observe(system, t_end=3.0)
    n = len(r.t)
    assert r.q_m.shape == (n, 2) and r.q_s.shape == (n, 2) and r.g_m.shape == (n, 2)
    assert r.V.shape == (n,) and r.V_i.shape == (n, 2)
    # The gaps g = W^T q + g_r (no rheonomic offset in Example 1) and V = sum V_i (eq. 53).
    np.testing.assert_allclose(r.g_m, r.q_m @ system.W + system.g_r, rtol=0, atol=1e-12)
    np.testing.assert_allclose(r.V_i.sum(axis=1), r.V, rtol=1e-9, atol=1e-15)
    e, v = r.q_m - r.q_s, r.u_m - r.u_s
    V = 0.5 * np.einsum("ni,ij,nj->n", v, system.M, v) + 0.5 * np.einsum("ni,ij,nj->n", e, system.K, e)
    np.testing.assert_allclose(r.V, V, rtol=1e-9, atol=1e-14)
    s = impactkit.simulate(system, t_end=3.0)
    assert s.q.shape[1] == 2 and s.u.shape[1] == 2 and s.g.shape[1] == 2
    assert not hasattr(s, "V")


def test_v_never_increases_in_observe():
    # Theorem 1: V (eq. 47) is non-increasing along the observer, up to integration error
    # (rtol 1e-10 on states of order 1: increases of at most ~1e-9 V0 between samples).
    system = impactkit.System.example("double-mass")
    r = impactkit.observe(system, t_end=40.0)
    dV = np.diff(r.V)
    tolerance = 1e-9 * r.V[0]
    assert dV.max() <= tolerance, dV.max()
    assert r.V[-1] < 0.5 * r.V[0]  # and it does decrease: the impacts drop it
    assert r.summary["max_V_increase"] <= tolerance


def single_contact_system(e):
    # One mass on a spring, one stop: m = 1, W = [[1]], G = 1/m.
    return impactkit.System(M=[[2.0]], C=[[0.1]], K=[[1.0]], W=[[1.0]], g_r=[0.5],
                            restitution=[e], law="newton", master={"q0": [0.0], "u0": [-1.0]})


@pytest.mark.parametrize("law", ["newton", "poisson"])
def test_single_contact_impact_closed_form(law):
    e = 0.7
    system = single_contact_system(e)
    r = impactkit.impact(system, [-1.5], law=law)
    # One contact: Newton and Poisson coincide, gamma+ = -e gamma-, Lambda = G^-1 (gamma+ - gamma-).
    np.testing.assert_allclose(r.gamma_plus, [1.5 * e], rtol=1e-14)
    np.testing.assert_allclose(r.Lambda, [2.0 * (1.5 * e + 1.5)], rtol=1e-14)
    assert r.kinematically_consistent
    assert r.law == law
    # T+ = e^2 T- (the energy of the constraint motion, 1/2 gamma^2 / G).
    np.testing.assert_allclose(r.T_minus, 0.5 * 1.5**2 * 2.0, rtol=1e-14)
    np.testing.assert_allclose(r.T_plus, e**2 * r.T_minus, rtol=1e-13)


def test_energy_identity_eq15_from_impact_arrays():
    # Eq. 15: the kinetic energy change of an impact is
    #   T+ - T- = 1/2 Lambda^T (gamma+ + gamma-),  with T = 1/2 gamma^T G^-1 gamma
    # on the constraint velocities, evaluated here from the returned arrays.
    system = impactkit.System.example("double-mass")
    G = system.G
    rng = np.random.default_rng(15)
    for law in ("newton", "poisson"):
        for _ in range(20):
            gm = rng.uniform(-2.0, 0.0, size=2)
            r = impactkit.impact(system, gm, law=law)
            lhs = r.T_plus - r.T_minus
            rhs = 0.5 * r.Lambda @ (r.gamma_plus + r.gamma_minus)
            np.testing.assert_allclose(lhs, rhs, rtol=1e-10, atol=1e-13)
            T = lambda g: 0.5 * g @ np.linalg.solve(G, g)  # noqa: E731
            np.testing.assert_allclose(r.T_minus, T(gm), rtol=1e-12)
            # Momentum balance in constraint space: gamma+ - gamma- = G Lambda.
            np.testing.assert_allclose(r.gamma_plus - r.gamma_minus, G @ r.Lambda, rtol=1e-10,
                                       atol=1e-13)
            assert r.T_plus <= r.T_minus + 1e-13  # dissipative (e <= 1)


def test_impact_matches_the_cli(cli):
    out = run_cli(cli, "impact", "--example", "double-mass", "--gamma-minus=-1,-0.5").stdout
    expected = json.loads(out)
    r = impactkit.impact(impactkit.System.example("double-mass"), [-1.0, -0.5])
    for key, value in expected.items():
        got = getattr(r, key)
        if isinstance(value, list):
            np.testing.assert_array_equal(np.asarray(got), value, err_msg=key)
        else:
            assert got == value, key


def test_events_replay_from_array_and_path(tmp_path):
    system = impactkit.System.example("double-mass")
    master = impactkit.simulate(system, t_end=10.0, out=tmp_path / "m", no_figure=True)
    from_array = impactkit.observe(system, t_end=10.0, events=master.events)
    from_path = impactkit.observe(system, t_end=10.0, events=tmp_path / "m" / "events.csv")
    assert from_array.q_m is None and from_array.V is None
    np.testing.assert_array_equal(from_array.table, from_path.table)
    assert from_array.summary["slave"]["events_from_file"] is True


# ---- bad input: the exception type and the keyword in the message ----

BAD_SYSTEMS = [
    (dict(M=[[1.0, 0.0]], C=[[0.1]], K=[[1.0]], W=[[1.0]], restitution=[0.5]), "M"),
    (dict(M=[[-1.0]], C=[[0.1]], K=[[1.0]], W=[[1.0]], restitution=[0.5]), "M"),  # not SPD
    (dict(M=[[1.0]], C=[[0.1]], K=[[np.nan]], W=[[1.0]], restitution=[0.5]), "K"),
    (dict(M=[[1.0]], C=[[0.1]], K=[[1.0]], W=[[1.0]], restitution=[0.5, 0.5]), "restitution"),
    (dict(M=np.array([[1.0 + 1j]]), C=[[0.1]], K=[[1.0]], W=[[1.0]], restitution=[0.5]), "M"),
    (dict(M=np.array([[object()]]), C=[[0.1]], K=[[1.0]], W=[[1.0]], restitution=[0.5]), "M"),
    (dict(M=[["a"]], C=[[0.1]], K=[[1.0]], W=[[1.0]], restitution=[0.5]), "M"),
    (dict(M=[[1.0]], C=[[0.1]], K=[[1.0]], W=[1.0], restitution=[0.5]), "W"),
    (dict(M=[[1.0]], C=[[0.1]], K=[[1.0]], W=[[1.0]], restitution=[1.5]), "impact_law"),
    (dict(M=[[1.0]], C=[[0.1]], K=[[1.0]], W=[[1.0]], restitution=[0.5], frobnicate=1),
     "frobnicate"),
    (dict(M=[[1.0]], C=[[0.1]], K=[[1.0]], W=[[1.0]], restitution=[0.5],
          master={"q0": [-1.0], "u0": [0.0]}), "master.q0"),  # g(q0) = -1 < 0
]


@pytest.mark.parametrize("kwargs,field", BAD_SYSTEMS)
def test_bad_systems(kwargs, field):
    with pytest.raises(impactkit.InputError) as info:
        impactkit.System(**kwargs)
    assert isinstance(info.value, ValueError)
    assert info.value.field.startswith(field), (info.value.field, str(info.value))
    assert str(info.value).startswith(info.value.field + ":")


def test_safe_dtypes_convert():
    s = impactkit.System(M=np.array([[2]], dtype=np.int32), C=np.array([[0.1]], dtype=np.float32),
                         K=[[1]], W=[[1]], restitution=[0.5])
    assert s.M.dtype == np.float64 and s.M[0, 0] == 2.0


BAD_RUNS = [
    (impactkit.observe, dict(t_end=0.0), "t_end"),
    (impactkit.observe, dict(t_end=float("nan")), "t_end"),
    (impactkit.observe, dict(t_end=1.0, rtol=1.0), "rtol"),
    (impactkit.observe, dict(t_end=1.0, integrator="rk4"), "integrator"),
    (impactkit.observe, dict(t_end=1.0, slave_q0=[1.0]), "slave_q0"),
    (impactkit.observe, dict(t_end=1.0, slave_q0=[1.0, np.inf]), "slave_q0"),
    (impactkit.observe, dict(t_end=1.0, slave_u0=np.array([1 + 1j, 0])), "slave_u0"),
    (impactkit.observe, dict(t_end=1.0, slave_law="elastic"), "slave_law"),
    (impactkit.observe, dict(t_end=1.0, gating="maybe"), "gating"),
    (impactkit.observe, dict(t_end=1.0, gating="window", gating_move="on"), "gating_move"),
    (impactkit.observe, dict(t_end=1.0, latency_compensation=1e-4), "latency_compensation"),
    (impactkit.observe, dict(t_end=1.0, events="/nonexistent/events.csv"), "events"),
    (impactkit.observe, dict(t_end=1.0, rtoll=1e-8), "rtoll"),
    (impactkit.observe, dict(t_end="long"), "t_end"),
    (impactkit.simulate, dict(t_end=1.0, dt_output=-1.0), "dt_output"),
    (impactkit.simulate, dict(t_end=1e9), "t_end"),  # the run limits
    (impactkit.simulate, dict(t_end=1.0, progress=3), "progress"),
    (impactkit.simulate, dict(), "t_end"),
]


@pytest.mark.parametrize("function,kwargs,field", BAD_RUNS)
def test_bad_run_options(function, kwargs, field):
    system = impactkit.System.example("double-mass")
    with pytest.raises(impactkit.InputError) as info:
        function(system, **kwargs)
    assert field in info.value.field.split(", "), (info.value.field, str(info.value))


def test_bad_impact_input():
    system = impactkit.System.example("double-mass")
    for kwargs, field in [
        (dict(gamma_minus=[-1.0]), "gamma_minus"),
        (dict(gamma_minus=[-1.0, "x"]), "gamma_minus"),
        (dict(gamma_minus=[-1.0, -1.0], closed=[0, 2]), "closed"),
        (dict(gamma_minus=[-1.0, -1.0], restitution=[2.0, 0.5]), "restitution"),
        (dict(gamma_minus=[-1.0, -1.0], law="plastic"), "law"),
    ]:
        with pytest.raises(impactkit.InputError) as info:
            impactkit.impact(system, **kwargs)
        assert info.value.field == field, (field, str(info.value))
    with pytest.raises(impactkit.InputError) as info:
        impactkit.impact("double-mass", [-1.0, -1.0])
    assert info.value.field == "system"


def test_numerical_failure_is_a_numerical_error():
    # Every event cap of one per simulated second is exceeded by the double mass's impacts.
    system = impactkit.System.example("double-mass")
    with pytest.raises(impactkit.NumericalError) as info:
        impactkit.simulate(system, t_end=50.0, max_events_per_second=1)
    assert isinstance(info.value, RuntimeError)


def test_unwritable_out_is_an_io_error(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    with pytest.raises(impactkit.IoError) as info:
        impactkit.simulate(impactkit.System.example("double-mass"), t_end=1.0, out=blocker / "x")
    assert isinstance(info.value, OSError)


# ---- progress and Ctrl-C ----

def test_progress_is_called_with_time_and_horizon():
    calls = []
    impactkit.observe(impactkit.System.example("beam"), t_end=20.0,
                      progress=lambda done, total: calls.append((done, total)))
    assert calls, "progress was never called"
    assert all(total == 20.0 for _, total in calls)
    times = [done for done, _ in calls]
    assert times == sorted(times) and times[-1] == pytest.approx(20.0)


def test_exception_from_progress_stops_the_run():
    def progress(done, total):
        raise ZeroDivisionError("from the callback")

    with pytest.raises(ZeroDivisionError):
        impactkit.observe(impactkit.System.example("beam"), t_end=1e4, dt_output=1.0,
                          progress=progress)


def test_sigint_during_observe_leaves_a_valid_partial_directory(tmp_path):
    system = impactkit.System.example("beam")
    out = tmp_path / "run"
    started = threading.Event()

    def progress(done, total):
        started.set()

    def interrupt():
        started.wait(60)  # a safety timeout, not a measurement
        time.sleep(0.2)
        os.kill(os.getpid(), signal.SIGINT)

    killer = threading.Thread(target=interrupt)
    killer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            # Far longer than the test lasts (about 1e4 s of beam take minutes).
            impactkit.observe(system, t_end=1e4, out=out, no_figure=True, progress=progress)
    finally:
        killer.join()
    with open(out / "summary.json") as f:
        summary = json.load(f)
    assert summary["status"] == "interrupted"
    assert 0 < summary["t_reached"] < 1e4
    lines = (out / "trajectory.csv").read_text().splitlines()
    assert len(lines) > 1
    width = len(lines[0].split(","))
    assert all(len(line.split(",")) == width for line in lines)  # whole lines only
    assert float(lines[-1].split(",")[0]) == summary["t_reached"]


def test_the_gil_is_released_during_a_run(tmp_path):
    # observe runs in a worker thread while this thread polls its run directory: it sees
    # trajectory.csv (opened when the run starts) without summary.json (written when it ends),
    # so it ran Python code while the run was going on. Held through the call, the GIL would
    # let this thread run only before the call (no trajectory.csv yet) or after it (summary.json
    # written), whatever the machine's speed: no clock is read.
    system = impactkit.System.example("beam")
    out = tmp_path / "run"
    returned = threading.Event()

    def run():
        try:
            impactkit.observe(system, t_end=200.0, out=out, no_figure=True)
        finally:
            returned.set()

    worker = threading.Thread(target=run)
    worker.start()
    seen_during = False
    try:
        while not seen_during and not returned.is_set():
            seen_during = ((out / "trajectory.csv").exists()
                           and not (out / "summary.json").exists())
            time.sleep(0.001)
    finally:
        worker.join()
    assert seen_during, "this thread did not run while observe was running"
    with open(out / "summary.json") as f:
        assert json.load(f)["status"] == "complete"
