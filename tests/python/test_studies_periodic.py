"""The sweeping studies from Python (docs/python.md): bifurcation, basins and robustness against
the CLI on the same input (summary.json field by field, the tables byte for byte against the
CLI's files and as arrays equal to them), and on bad input (InputError naming the keyword)."""

import json

import numpy as np
import pytest

import impactkit

from study_compare import assert_same_summary, run_cli


def read_json(path):
    with open(path) as f:
        return json.load(f)


def csv_table(path):
    """A CSV of the CLI as the module reads its own (numpy.genfromtxt, one named field per
    column)."""
    return np.genfromtxt(path, delimiter=",", names=True, dtype=None, encoding="utf-8", ndmin=1)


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
    ("sample_periods", 0), ("colour", 1)])
def test_bifurcation_bad_input_names_the_keyword(keyword, value):
    kwargs = dict(BIFURCATION, **{keyword: value})
    with pytest.raises(impactkit.InputError) as e:
        impactkit.bifurcation(oscillator(), **kwargs)
    assert keyword in str(e.value)


def test_bifurcation_needs_its_range():
    with pytest.raises(impactkit.InputError, match="from_"):
        impactkit.bifurcation(oscillator(), parameter="omega", to=1.0, values=3)
