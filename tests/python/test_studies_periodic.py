"""The sweeping studies from Python (docs/python.md): bifurcation, basins and robustness against
the CLI on the same input (summary.json field by field, the tables byte for byte against the
CLI's files and as arrays equal to them), and on bad input (InputError naming the keyword)."""

import json

import numpy as np
import pytest

import impactkit

from study_compare import assert_same_summary, csv_table, interrupt_after, read_json, run_cli


def assert_same_files(cli_dir, py_dir, names):
    for name in names:
        assert (cli_dir / name).read_bytes() == (py_dir / name).read_bytes(), name


def oscillator():
    return impactkit.System.example("impact-oscillator")


# ---- bifurcation ------------------------------------------------------------------------------

BIFURCATION = dict(parameter="omega", from_=0.8, to=1.2, values=5, transient_periods=20,
                   sample_periods=10, direction="both", threads=2)
BIFURCATION_ARGS = ["--parameter", "omega", "--from", "0.8", "--to", "1.2", "--values", "5",
                    "--transient-periods", "20", "--sample-periods", "10", "--direction", "both",
                    "--threads", "2"]


def test_bifurcation_same_numbers_as_the_cli(cli, tmp_path):
    run_cli(cli, "bifurcation", "--example", "impact-oscillator", *BIFURCATION_ARGS,
            "--no-figure", "--quiet", "--out", str(tmp_path / "cli"))
    r = impactkit.bifurcation(oscillator(), **BIFURCATION, no_figure=True,
                              out=str(tmp_path / "py"))
    assert r.out == str(tmp_path / "py")
    assert_same_summary(read_json(tmp_path / "cli" / "summary.json"), r.summary)
    assert_same_files(tmp_path / "cli", tmp_path / "py", ["samples.csv", "values.jsonl"])
    expected = csv_table(tmp_path / "cli" / "samples.csv")
    assert r.samples.dtype.names == expected.dtype.names
    for name in expected.dtype.names:
        np.testing.assert_array_equal(r.samples[name], expected[name], name)
    # Both directions, 5 values each, 10 strobe samples per value.
    assert r.complete and r.values_done == r.values_total == 10 and r.values_failed == 0
    assert len(r.samples) == 10 * 10
    # Without out: the same numbers from a temporary directory, removed.
    t = impactkit.bifurcation(oscillator(), **BIFURCATION)
    assert t.out is None
    np.testing.assert_array_equal(t.samples, r.samples)


@pytest.mark.parametrize("keyword,value", [
    ("values", 0), ("direction", "sideways"), ("section", "wall"), ("parameter", "mass"),
    ("integrator", "timestep"), ("blocks", 9), ("distinct_tol", "x"), ("from_", float("inf")),
    ("to", float("nan")), ("sample_periods", 0), ("colour", 1)])
def test_bifurcation_bad_input_names_the_keyword(keyword, value):
    kwargs = dict(BIFURCATION, **{keyword: value})
    with pytest.raises(impactkit.InputError) as e:
        impactkit.bifurcation(oscillator(), **kwargs)
    assert e.value.field == keyword and str(e.value).startswith(keyword + ":")


def test_bifurcation_needs_its_range():
    with pytest.raises(impactkit.InputError, match="from_"):
        impactkit.bifurcation(oscillator(), parameter="omega", to=1.0, values=3)


# ---- basins -----------------------------------------------------------------------------------

def test_basins_same_numbers_as_the_cli(cli, tmp_path):
    run_cli(cli, "basins", "--example", "impact-oscillator", "--resolution", "4,4",
            "--x-range", "-1,1.5", "--threads", "2", "--no-figure", "--quiet", "--out",
            str(tmp_path / "cli"))
    r = impactkit.basins(oscillator(), resolution=(4, 4), x_range=(-1, 1.5), threads=2,
                         no_figure=True, out=str(tmp_path / "py"))
    assert_same_summary(read_json(tmp_path / "cli" / "summary.json"), r.summary)
    assert_same_files(tmp_path / "cli", tmp_path / "py", ["cells.csv"])
    expected = csv_table(tmp_path / "cli" / "cells.csv")
    assert r.cells.dtype.names == expected.dtype.names
    for name in expected.dtype.names:
        np.testing.assert_array_equal(r.cells[name], expected[name], name)
    # The outcome is the table's: every cell once, row-major; the counts per attractor (then
    # "other") are the table's counts of each id.
    assert r.complete and r.cells_done == r.cells_total == 16 == len(r.cells)
    np.testing.assert_array_equal(r.cells["ix"], np.tile(np.arange(4), 4))
    np.testing.assert_array_equal(r.cells["iy"], np.repeat(np.arange(4), 4))
    ids = [str(a) for a in range(r.attractors)] + ["other"]
    assert r.cells_per_attractor == [int(np.sum(r.cells["attractor"].astype(str) == i))
                                     for i in ids]
    # This grid reaches two attractors (a period-1 and a period-3 orbit) besides the
    # infeasible cells.
    assert r.attractors == 2


def test_basins_classify_by_a_periodic_orbit_as_the_cli(cli, tmp_path):
    orbit = impactkit.periodic(oscillator(), out=str(tmp_path / "orbit"), no_figure=True)
    assert orbit.stable
    summary = str(tmp_path / "orbit" / "summary.json")
    run_cli(cli, "basins", "--example", "impact-oscillator", "--resolution", "3,3",
            "--orbits", summary, "--threads", "2", "--no-figure", "--quiet", "--out",
            str(tmp_path / "cli"))
    r = impactkit.basins(oscillator(), resolution=(3, 3), orbits=summary, threads=2,
                         no_figure=True, out=str(tmp_path / "py"))
    assert_same_summary(read_json(tmp_path / "cli" / "summary.json"), r.summary)
    assert_same_files(tmp_path / "cli", tmp_path / "py", ["cells.csv"])
    assert r.attractors == 1


def test_basins_at_a_parameter_value_as_the_cli(cli, tmp_path):
    run_cli(cli, "basins", "--example", "impact-oscillator", "--resolution", "3,2",
            "--parameter", "omega", "--value", "1.1", "--threads", "2", "--no-figure",
            "--quiet", "--out", str(tmp_path / "cli"))
    r = impactkit.basins(oscillator(), resolution=(3, 2), parameter="omega", value=1.1,
                         threads=2, no_figure=True, out=str(tmp_path / "py"))
    assert_same_summary(read_json(tmp_path / "cli" / "summary.json"), r.summary)
    assert_same_files(tmp_path / "cli", tmp_path / "py", ["cells.csv"])
    # The value changed the study: not the grid of the system's own omega.
    own = impactkit.basins(oscillator(), resolution=(3, 2), threads=2)
    assert own.summary["study"] != r.summary["study"]


@pytest.mark.parametrize("kwargs,keyword", [
    (dict(resolution=(4, 4.5)), "resolution"), (dict(resolution=(0, 4)), "resolution"),
    (dict(x_range=(1, -1)), "x_range"), (dict(y_range=(0, 1, 2)), "y_range"),
    (dict(x_coordinate="q7"), "x_coordinate"), (dict(y_coordinate="q0"), "y_coordinate"),
    (dict(max_period=0), "max_period"), (dict(tolerance=2.0), "tolerance"),
    (dict(parameter="omega"), "parameter, value"), (dict(orbits="/nonexistent.json"), "orbits"),
    (dict(resume=True), "resume"), (dict(grid=3), "grid")])
def test_basins_bad_input_names_the_keyword(kwargs, keyword):
    with pytest.raises(impactkit.InputError) as e:
        impactkit.basins(oscillator(), **dict(dict(resolution=(2, 2)), **kwargs))
    assert e.value.field == keyword and str(e.value).startswith(keyword + ":")


# ---- robustness -------------------------------------------------------------------------------

def sorted_lines(path):
    with open(path) as f:
        return sorted(line for line in f if line.strip())


def test_robustness_same_numbers_as_the_cli(cli, tmp_path):
    run_cli(cli, "robustness", "--example", "impact-oscillator", "--t-end", "20", "--jitter",
            "0,1e-3", "--trials", "2", "--threads", "2", "--no-figure", "--quiet", "--out",
            str(tmp_path / "cli"))
    r = impactkit.robustness(oscillator(), t_end=20, jitter=[0, 1e-3], trials=2, threads=2,
                             no_figure=True, out=str(tmp_path / "py"))
    cli_summary = read_json(tmp_path / "cli" / "summary.json")
    assert_same_summary(cli_summary, r.summary)
    assert sorted_lines(tmp_path / "cli" / "trials.jsonl") == \
        sorted_lines(tmp_path / "py" / "trials.jsonl")
    # 2 levels x 2 gates (none, window by default) x 2 trials.
    assert r.complete and r.trials_done == 8 and r.trials_failed == 0
    np.testing.assert_array_equal(r.trials["study"], np.repeat(np.arange(4), 2))
    np.testing.assert_array_equal(r.trials["trial"], np.tile(np.arange(2), 4))
    # levels: summary.json's results.levels as columns (nested objects flattened).
    levels = cli_summary["results"]["levels"]
    assert len(r.levels["level"]) == len(levels) == 4
    np.testing.assert_array_equal(r.levels["level"], [row["level"] for row in levels])
    np.testing.assert_array_equal(r.levels["gating"], [row["gating"] for row in levels])
    np.testing.assert_array_equal(r.levels["V_floor.q50"],
                                  [row["V_floor"]["q50"] for row in levels])
    # The median floor of a level is the median of its trials' floors (2 trials: their mean).
    for s in range(4):
        floors = r.trials["V_floor"][r.trials["study"] == s]
        assert r.levels["V_floor.q50"][s] == pytest.approx(np.median(floors), rel=1e-12)


@pytest.mark.parametrize("kwargs,keyword", [
    (dict(jitter=[-1e-3]), "jitter"), (dict(miss=[2.0]), "miss"),
    (dict(gating="both"), "gating"), (dict(trials=0), "trials"), (dict(tail=0.0), "tail"),
    (dict(v_sync=0.0), "v_sync"), (dict(slave_box=[[0, 1]]), "slave_box"),
    (dict(gating_move="maybe"), "gating_move"), (dict(t_end=-1.0), "t_end"),
    (dict(resume=True), "resume"), (dict(noise=1), "noise")])
def test_robustness_bad_input_names_the_keyword(kwargs, keyword):
    base = dict(t_end=5, jitter=[0.0], trials=1, gating="none")
    with pytest.raises(impactkit.InputError) as e:
        impactkit.robustness(oscillator(), **dict(base, **kwargs))
    assert e.value.field == keyword and str(e.value).startswith(keyword + ":")


def test_robustness_needs_a_noise_kind():
    # The library names the first kind (robustness.noise is --jitter in the CLI's table).
    with pytest.raises(impactkit.InputError, match="no noise kind given") as e:
        impactkit.robustness(oscillator(), t_end=5, trials=1)
    assert e.value.field == "jitter"


def test_bifurcation_ctrl_c_leaves_a_resumable_sweep(tmp_path):
    # With CVODE and 80 + 10 periods each value takes about 25 ms, the sweep half a second,
    # so the signal (sent after the second value, acted on within 50 ms) arrives in the middle.
    options = dict(BIFURCATION, values=24, transient_periods=80, direction="up", threads=1,
                   integrator="cvode", no_figure=True)
    out = tmp_path / "sweep"
    interrupt_after(impactkit.bifurcation, oscillator(), 2, out=str(out), **options)
    with open(out / "values.jsonl") as f:
        kept = [json.loads(line) for line in f if line.strip()]  # whole lines only
    assert 2 <= len(kept) < options["values"]
    resumed = impactkit.bifurcation(oscillator(), out=str(out), resume=True, **options)
    assert resumed.complete and resumed.values_done == options["values"]
    reference = impactkit.bifurcation(oscillator(), out=str(tmp_path / "ref"), **options)
    assert_same_summary(reference.summary, resumed.summary)
    assert_same_files(tmp_path / "ref", out, ["samples.csv", "values.jsonl"])


def test_basins_ctrl_c_leaves_a_resumable_grid(tmp_path):
    # 32 x 32 cells, the feasible ones about 2 ms each on one thread (the grid about a second):
    # the signal, sent after the 20th cell and acted on within 50 ms, arrives in the middle.
    options = dict(resolution=(32, 32), transient_periods=100, threads=1, no_figure=True)
    out = tmp_path / "grid"
    interrupt_after(impactkit.basins, oscillator(), 20, out=str(out), **options)
    with open(out / "cells.csv") as f:
        kept = [line for line in f.read().splitlines()[1:] if line]  # after the header
    assert all(len(line.split(",")) == 9 for line in kept)  # whole lines only
    assert 20 <= len(kept) < 32 * 32
    assert read_json(out / "summary.json")["status"] == "interrupted"
    resumed = impactkit.basins(oscillator(), out=str(out), resume=True, **options)
    assert resumed.complete and resumed.cells_done == 32 * 32
    reference = impactkit.basins(oscillator(), out=str(tmp_path / "ref"), **options)
    assert_same_summary(reference.summary, resumed.summary)
    assert_same_files(tmp_path / "ref", out, ["cells.csv"])


def test_robustness_ctrl_c_leaves_a_resumable_study(tmp_path):
    # 2 levels x 2 gates x 40 trials of about 6 ms each on one thread (the study about a
    # second): the signal, sent after the 4th trial, arrives in the middle.
    options = dict(t_end=100, jitter=[0, 1e-3], trials=40, threads=1, no_figure=True)
    out = tmp_path / "study"
    interrupt_after(impactkit.robustness, oscillator(), 4, out=str(out), **options)
    with open(out / "trials.jsonl") as f:
        kept = [json.loads(line) for line in f if line.strip()]  # whole lines only
    assert 4 <= len(kept) < 160
    resumed = impactkit.robustness(oscillator(), out=str(out), resume=True, **options)
    assert resumed.complete and resumed.trials_done == 160
    reference = impactkit.robustness(oscillator(), out=str(tmp_path / "ref"), **options)
    assert_same_summary(reference.summary, resumed.summary)
    assert sorted_lines(tmp_path / "ref" / "trials.jsonl") == sorted_lines(out / "trials.jsonl")
