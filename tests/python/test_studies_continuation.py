"""continuation (continue_) and measure from Python (docs/python.md) against the CLI on the same
input: summary.json field by field, branches.csv and the measured logs byte for byte and as
arrays equal to the CLI's files; the period doublings' multipliers at -1; the perfect sensor as
the identity on simulate()'s log; measure -> observe as the CLI's measure -> observe --events;
bad input raising InputError naming the keyword; Ctrl-C during a continuation."""

import re
import threading

import numpy as np
import pytest

import impactkit

from study_compare import assert_same_summary, csv_table, read_json, run_cli, sigint_once


def oscillator():
    return impactkit.System.example("impact-oscillator")


def assert_same_table(actual, expected):
    assert actual.dtype.names == expected.dtype.names
    for name in expected.dtype.names:
        np.testing.assert_array_equal(actual[name], expected[name], name)


# ---- continuation -----------------------------------------------------------------------------

# The README's cascade: the period-1 orbit in omega, each period doubling's branch followed.
CASCADE = dict(parameter="omega", from_=2.5, to=2.62, switch_branches=True)
CASCADE_ARGS = ["--parameter", "omega", "--from", "2.5", "--to", "2.62", "--switch-branches"]
# A located period doubling has a real multiplier at -1 up to the location (|ds| <= 1e-10 in
# arclength, location_tol's default) times the multiplier's rate along the branch, which is
# O(1) here (the observed distances are <= 3e-10).
PD_MULTIPLIER_TOL = 1e-8


def continuation_vs_cli(cli, tmp_path, example, kwargs, args):
    run_cli(cli, "continue", "--example", example, *args, "--no-figure", "--quiet", "--out",
            str(tmp_path / "cli"))
    r = impactkit.continuation(impactkit.System.example(example), **kwargs, no_figure=True,
                               out=str(tmp_path / "py"))
    assert r.out == str(tmp_path / "py")
    expected = read_json(tmp_path / "cli" / "summary.json")
    assert_same_summary(expected, r.summary)
    assert_same_summary(expected, read_json(tmp_path / "py" / "summary.json"))
    assert (tmp_path / "cli" / "branches.csv").read_bytes() == (
        tmp_path / "py" / "branches.csv").read_bytes()
    assert_same_table(r.branches, csv_table(tmp_path / "cli" / "branches.csv"))
    assert r.points == len(r.branches) == sum(b["points"] for b in expected["branches"])
    # The special points' columns are summary.json's special_points, key by key.
    special = expected["special_points"]
    assert set(r.special_points) == set(special[0]) if special else r.special_points == {}
    for key in r.special_points:
        if key != "multipliers":
            assert r.special_points[key].tolist() == [p[key] for p in special], key
    assert r.complete and not r.summary["interrupted"]
    return r, expected


def test_continuation_same_numbers_as_the_cli(cli, tmp_path):
    r, expected = continuation_vs_cli(cli, tmp_path, "impact-oscillator", CASCADE, CASCADE_ARGS)
    # The cascade of the README: five period doublings, each the start of a branch of twice
    # the period.
    pd = r.special_points["type"] == "PD"
    assert pd.sum() == 5
    np.testing.assert_allclose(r.special_points["parameter"][:3], [2.5558, 2.6047, 2.6152],
                               atol=1e-4)
    assert [b["period_multiple"] for b in expected["branches"]] == [1, 2, 4, 8, 16]
    # At a period doubling a real multiplier is -1 (the test function prod(mu_i + 1) vanishes).
    for mus in r.special_points["multipliers"][pd]:
        assert min(abs(complex(m["re"], m["im"]) + 1) for m in mus) <= PD_MULTIPLIER_TOL
    # The rows of branches.csv marked PD are the special points.
    np.testing.assert_array_equal(r.branches["parameter"][r.branches["event"] == "PD"],
                                  r.special_points["parameter"][pd])
    # Without out: the same numbers, no files; progress in points against max_points x
    # max_branches (defaults 200 and 8), its last call the final count.
    calls = []
    m = impactkit.continue_(oscillator(), **CASCADE, progress=lambda *a: calls.append(a))
    assert m.out is None
    assert calls[-1] == (m.points, 200 * 8)
    assert [c[0] for c in calls] == sorted(c[0] for c in calls)
    assert_same_table(m.branches, r.branches)
    assert_same_summary(r.summary, m.summary)


def test_continuation_of_the_double_mass_oscillator(cli, tmp_path):
    # Example 1 (the paper's double-mass oscillator): an impacting period-1 orbit in omega.
    r, _ = continuation_vs_cli(cli, tmp_path, "double-mass",
                               dict(parameter="omega", from_=1.0, to=1.1),
                               ["--parameter", "omega", "--from", "1.0", "--to", "1.1"])
    branch = r.summary["branches"][0]
    assert branch["stop_reason"].startswith("reached the bound")
    assert branch["last"]["parameter"] == 1.1 and branch["last"]["impacts"] > 0


def test_continue_is_continuation():
    assert impactkit.continue_ is impactkit.continuation
    assert "continue_ is the same" in impactkit.continuation.__doc__


@pytest.mark.parametrize("keyword,value,field", [
    ("parameter", "frequency", "parameter"), ("parameter", "gap[2]", "parameter"),
    ("to", 2.5, "to"), ("from_", -1.0, "from_"), ("from_", "a", "from_"),
    ("step", 1.0, "min_step, step, max_step"), ("max_points", 1, "max_points"),
    ("max_points", 2.5, "max_points"), ("x0", [1.0, 2.0, 3.0], "x0"), ("x0", "1,2", "x0"),
    ("switch_eps", 0.0, "switch_eps"), ("corrector_tol", 0.0, "corrector_tol"),
    ("period_multiple", 0, "period_multiple"), ("samples", 2, "samples"),
    ("grazing_stop", 0.0, "grazing_stop"), ("out", "", "out"), ("progress", 3, "progress"),
    ("colour", 1, "colour")])
def test_continuation_bad_input_names_the_keyword(keyword, value, field):
    kwargs = {**dict(parameter="omega", from_=2.5, to=2.6), keyword: value}
    with pytest.raises(impactkit.InputError) as e:
        impactkit.continuation(oscillator(), **kwargs)
    assert e.value.field == field and str(e.value).startswith(field + ":")


@pytest.mark.parametrize("missing", ["parameter", "from_", "to"])
def test_continuation_needs_its_parameter_and_range(missing):
    kwargs = dict(parameter="omega", from_=2.5, to=2.6)
    del kwargs[missing]
    with pytest.raises(impactkit.InputError) as e:
        impactkit.continuation(oscillator(), **kwargs)
    assert e.value.field == missing


def test_continuation_first_orbit_not_found_is_a_numerical_error():
    with pytest.raises(impactkit.NumericalError, match="line search"):
        impactkit.continuation(oscillator(), parameter="omega", from_=2.5, to=2.6, x0=[1e6, 0])


def test_sigint_during_continuation_keeps_the_points_so_far(cli, tmp_path):
    # Small steps: about 280 points over about 1.5 s, so that the SIGINT sent at the first
    # progress call (after 50 ms) arrives mid-run.
    slow = dict(CASCADE, step=2e-3, max_step=2e-3, max_points=1000)
    started = threading.Event()
    with sigint_once(started), pytest.raises(KeyboardInterrupt):
        impactkit.continuation(oscillator(), **slow, out=str(tmp_path / "py"),
                               progress=lambda done, total: started.set())
    summary = read_json(tmp_path / "py" / "summary.json")
    assert summary["interrupted"] is True
    rows = (tmp_path / "py" / "branches.csv").read_text().splitlines()
    assert len(rows) - 1 == sum(b["points"] for b in summary["branches"]) > 0
    assert not (tmp_path / "py" / "branches.png").exists()
    # The points kept are the uninterrupted continuation's first ones (the CLI's, whole lines).
    run_cli(cli, "continue", "--example", "impact-oscillator", *CASCADE_ARGS, "--step", "2e-3",
            "--max-step", "2e-3", "--max-points", "1000", "--no-figure", "--quiet", "--out",
            str(tmp_path / "cli"))
    full = (tmp_path / "cli" / "branches.csv").read_text().splitlines()
    assert len(rows) < len(full) and full[:len(rows)] == rows


# ---- measure ----------------------------------------------------------------------------------

MEASURE = {
    "double-mass": (dict(t_end=50.0, jitter=1e-4, miss=0.1, false_rate=0.05, swap=0.1, seed=3),
                    ["--t-end", "50", "--jitter", "1e-4", "--miss", "0.1", "--false-rate",
                     "0.05", "--swap", "0.1", "--seed", "3"]),
    "beam": (dict(t_end=20.0, jitter=1e-4, jitter_kind="uniform", latency=1e-3, clock=1e-4,
                  dead_time=1e-3, miss=0.05, false_rate=0.1),
             ["--t-end", "20", "--jitter", "1e-4", "--jitter-kind", "uniform", "--latency",
              "1e-3", "--clock", "1e-4", "--dead-time", "1e-3", "--miss", "0.05",
              "--false-rate", "0.1"]),
}
MEASURE_FILES = ["m.csv", "m.truth.csv", "m.record.csv"]
COUNTS = ["kept", "moved", "swapped", "missed", "dead_time", "beyond_horizon", "spurious"]


def cli_counts(stderr):
    """The CLI's summary line: 'N true entries: a kept, b moved, ...; s spurious; M entries'."""
    numbers = [int(x) for x in re.findall(r"(\d+) (?:true|kept|moved|swapped|missed|in dead|"
                                          r"beyond|spurious|entries written)", stderr)]
    return dict(zip(["true_entries", *COUNTS, "measured_entries"], numbers))


@pytest.mark.parametrize("example", ["double-mass", "beam"])
def test_measure_same_log_as_the_cli(cli, tmp_path, example):
    kwargs, args = MEASURE[example]
    (tmp_path / "cli").mkdir()
    (tmp_path / "py").mkdir()
    p = run_cli(cli, "measure", "--example", example, *args, "--out", str(tmp_path / "cli" / "m.csv"))
    r = impactkit.measure(impactkit.System.example(example), **kwargs,
                          out=str(tmp_path / "py" / "m.csv"))
    assert r.out == str(tmp_path / "py" / "m.csv")
    for name in MEASURE_FILES:
        assert (tmp_path / "cli" / name).read_bytes() == (tmp_path / "py" / name).read_bytes(), name
    assert_same_table(r.events, csv_table(tmp_path / "cli" / "m.csv"))
    assert_same_table(r.truth, csv_table(tmp_path / "cli" / "m.truth.csv"))
    assert_same_table(r.record, csv_table(tmp_path / "cli" / "m.record.csv"))
    counts = cli_counts(p.stderr)
    assert {k: r.summary[k] for k in counts} == counts
    s = r.summary
    # Every true entry has one fate; the measured log is the reported ones and the spurious.
    assert sum(s[k] for k in COUNTS if k != "spurious") == s["true_entries"] == len(r.truth)
    assert s["kept"] + s["moved"] + s["swapped"] + s["spurious"] == s["measured_entries"]
    assert s["measured_entries"] == len(r.events) and s["t_end"] == kwargs["t_end"]
    # Without out: the same log, no files.
    m = impactkit.measure(impactkit.System.example(example), **kwargs)
    assert m.out is None
    assert_same_table(m.events, r.events)


def test_measure_from_a_given_true_log(cli, tmp_path):
    # The CLI's --events FILE; from Python a path, the structured array or a result holding it.
    dm = impactkit.System.example("double-mass")
    truth = impactkit.simulate(dm, t_end=30, integrator="exact", out=str(tmp_path / "sim"))
    log = str(tmp_path / "sim" / "events.csv")
    run_cli(cli, "measure", "--example", "double-mass", "--events", log, "--jitter", "1e-3",
            "--quiet", "--out", str(tmp_path / "m.csv"))
    expected = csv_table(tmp_path / "m.csv")
    for events in (log, truth.events, truth):
        r = impactkit.measure(dm, events=events, jitter=1e-3)
        assert_same_table(r.events, expected)
        # The horizon defaults to the log's last event.
        assert r.summary["t_end"] == truth.events["t"][-1]


@pytest.mark.parametrize("example,t_end", [("double-mass", 50.0), ("beam", 10.0)])
def test_the_perfect_sensor_reports_the_masters_log(example, t_end):
    # The default model is the identity, and its true log is simulate()'s: the same exact flow
    # (event instants independent of the output grid up to the root finder's round-off).
    s = impactkit.System.example(example)
    m = impactkit.measure(s, t_end=t_end, integrator="exact")
    master = impactkit.simulate(s, t_end=t_end, integrator="exact").events
    assert_same_table(m.events, m.truth)
    assert len(m.truth) == len(master) > 0
    np.testing.assert_array_equal(m.truth["kind"], master["kind"])
    np.testing.assert_array_equal(m.truth["contact"], master["contact"])
    np.testing.assert_allclose(m.truth["t"], master["t"], rtol=0, atol=1e-12)
    assert m.summary["kept"] == len(m.truth)


@pytest.mark.parametrize("example", ["double-mass", "beam"])
def test_measure_then_observe_is_the_clis(cli, tmp_path, example):
    kwargs, args = MEASURE[example]
    t_end = str(kwargs["t_end"])
    run_cli(cli, "measure", "--example", example, *args, "--quiet", "--out",
            str(tmp_path / "m.csv"))
    run_cli(cli, "observe", "--example", example, "--events", str(tmp_path / "m.csv"),
            "--t-end", t_end, "--no-figure", "--quiet", "--out", str(tmp_path / "cli"))
    s = impactkit.System.example(example)
    r = impactkit.observe(s, t_end=kwargs["t_end"], events=impactkit.measure(s, **kwargs))
    assert_same_summary(read_json(tmp_path / "cli" / "summary.json"), r.summary)
    assert_same_table(r.events, csv_table(tmp_path / "cli" / "events.csv"))


@pytest.mark.parametrize("keyword,value,field", [
    ("jitter", -1e-4, "jitter"), ("jitter_kind", "cauchy", "jitter_kind"),
    ("latency", -1.0, "latency"), ("clock", float("nan"), "clock"), ("miss", 1.5, "miss"),
    ("dead_time", -1.0, "dead_time"), ("false_rate", -2.0, "false_rate"),
    ("false_contact", 2, "false_contact"), ("false_contact", 0.5, "false_contact"),
    ("swap", -0.1, "swap"), ("t_end", -1.0, "t_end"), ("t_end", "x", "t_end"),
    ("integrator", "timestep", "integrator"), ("integrator", "rk4", "integrator"),
    ("seed", -1, "seed"), ("seed", 1.5, "seed"), ("events", [1, 2], "events"),
    ("events", "/nonexistent/impactkit_events.csv", "events"), ("out", "", "out"),
    ("colour", 1, "colour")])
def test_measure_bad_input_names_the_keyword(keyword, value, field):
    kwargs = {"t_end": 1.0, keyword: value}
    with pytest.raises(impactkit.InputError) as e:
        impactkit.measure(impactkit.System.example("double-mass"), **kwargs)
    assert e.value.field == field and str(e.value).startswith(field + ":")


def test_measure_needs_a_horizon_or_a_log(source_dir):
    with pytest.raises(impactkit.InputError) as e:
        impactkit.measure(impactkit.System.example("double-mass"))
    assert e.value.field == "t_end"
    # No master state to simulate: the true log (events) is what is missing.
    bare = impactkit.System.from_file(source_dir / "tests" / "data" / "no_master.yaml")
    with pytest.raises(impactkit.InputError, match="no master initial state") as e:
        impactkit.measure(bare, t_end=1.0)
    assert e.value.field == "events"
    # Swaps need two contacts (the beam has one).
    with pytest.raises(impactkit.InputError, match="at least 2 contacts") as e:
        impactkit.measure(impactkit.System.example("beam"), t_end=1.0, swap=0.1)
    assert e.value.field == "swap"


def test_sigint_during_measure_writes_nothing(tmp_path):
    # A master run far longer than the test (about 1.8 million impacts): SIGINT after 0.2 s,
    # as Ctrl-C would, stops it at its next event; no file is written.
    started = threading.Event()
    timer = threading.Timer(0.2, started.set)
    timer.start()
    with sigint_once(started), pytest.raises(KeyboardInterrupt):
        impactkit.measure(impactkit.System.example("double-mass"), t_end=1e6, integrator="exact",
                          out=str(tmp_path / "m.csv"))
    timer.cancel()
    assert list(tmp_path.iterdir()) == []
