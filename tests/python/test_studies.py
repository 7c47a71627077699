"""The studies of impactkit from Python (docs/python.md): montecarlo against the CLI on the same
input (summary.json field by field, trials.jsonl line by line), under Ctrl-C (a resumable study
that resume=True finishes with an uninterrupted run's summary), and on bad input (InputError
naming the keyword)."""

import json
import subprocess

import numpy as np
import pytest

import impactkit

from study_compare import MACHINE_KEYS, assert_same_summary, interrupt_after, run_cli


def read_trials(path):
    with open(path) as f:
        return sorted((json.loads(line) for line in f if line.strip()), key=lambda t: t["index"])


MC_CASES = [
    ("double-mass", ["--t-end", "40", "--trials", "6", "--seed", "3", "--sync-tol", "1e-2"]),
    ("beam", ["--t-end", "4", "--trials", "4", "--seed", "5", "--slave-gauss",
              ",".join(["0.5"] * 6)]),
]


@pytest.mark.parametrize("example,args", MC_CASES)
def test_montecarlo_same_numbers_as_the_cli(cli, tmp_path, example, args):
    run_cli(cli, "montecarlo", "--example", example, *args, "--threads", "2", "--no-figure",
            "--quiet", "--out", str(tmp_path / "cli"))
    kwargs = dict(t_end=float(args[1]), trials=int(args[3]), seed=int(args[5]), threads=2)
    if "--slave-gauss" in args:
        kwargs["slave_gauss"] = [0.5] * 6
    if "--sync-tol" in args:
        kwargs["sync_tol"] = 1e-2
    r = impactkit.montecarlo(impactkit.System.example(example), **kwargs)
    assert r.out is None
    with open(tmp_path / "cli" / "summary.json") as f:
        assert_same_summary(json.load(f), r.summary)
    trials = read_trials(tmp_path / "cli" / "trials.jsonl")
    assert r.trials_done == len(trials) == kwargs["trials"] and r.complete
    # The trials as columns, in index order: the CLI's lines' values.
    np.testing.assert_array_equal(r.trials["index"], [t["index"] for t in trials])
    for key in trials[0]:
        if key in MACHINE_KEYS or isinstance(trials[0][key], (dict, str)):
            continue
        expected = [np.nan if t[key] is None else t[key] for t in trials]  # null: NaN
        np.testing.assert_array_equal(r.trials[key], np.asarray(expected), key)
    # The fraction is the share of trials with a synchronisation time (NaN: never); the
    # double-mass case has some of each (2 of 6 at sync_tol 1e-2 in 40 s).
    assert r.fraction_synchronized == np.mean(np.isfinite(r.trials["sync_time"]))
    assert r.summary["results"]["fraction_synchronized"] == r.fraction_synchronized


def test_montecarlo_out_writes_the_cli_files(cli, tmp_path):
    r = impactkit.montecarlo(impactkit.System.example("double-mass"), t_end=10, trials=3,
                             threads=1, out=tmp_path / "py", no_figure=True, path="per-trial",
                             integrator="cvode")
    assert r.out == str(tmp_path / "py")
    run_cli(cli, "montecarlo", "--example", "double-mass", "--t-end", "10", "--trials", "3",
            "--threads", "1", "--path", "per-trial", "--integrator", "cvode", "--no-figure",
            "--quiet", "--out", str(tmp_path / "cli"))
    with open(tmp_path / "py" / "summary.json") as f:
        written = json.load(f)
    assert written == r.summary
    with open(tmp_path / "cli" / "summary.json") as f:
        assert_same_summary(json.load(f), written)
    for py_trial, cli_trial in zip(read_trials(tmp_path / "py" / "trials.jsonl"),
                                   read_trials(tmp_path / "cli" / "trials.jsonl"), strict=True):
        assert_same_summary(cli_trial, py_trial, "trial")


def test_montecarlo_ctrl_c_leaves_a_resumable_study(tmp_path):
    system = impactkit.System.example("double-mass")
    # Per trial with CVODE: each trial takes milliseconds, the whole study a few seconds, so
    # the signal arrives in the middle of it.
    options = dict(t_end=20.0, trials=100, seed=11, threads=1, path="per-trial",
                   integrator="cvode", no_figure=True)
    out = tmp_path / "study"
    interrupt_after(impactkit.montecarlo, system, 3, out=out, **options)
    kept = read_trials(out / "trials.jsonl")
    assert 3 <= len(kept) < options["trials"]  # whole lines only (json.loads read each)
    resumed = impactkit.montecarlo(system, out=out, resume=True, **options)
    assert resumed.complete and resumed.trials_done == options["trials"]
    reference = impactkit.montecarlo(system, **options)
    assert_same_summary(reference.summary, resumed.summary)
    for key in ("index", "synchronized", "V0"):
        if key in reference.trials:
            np.testing.assert_array_equal(reference.trials[key], resumed.trials[key], key)


def test_montecarlo_progress_counts_trials():
    calls = []
    impactkit.montecarlo(impactkit.System.example("double-mass"), t_end=5, trials=4, threads=1,
                         progress=lambda done, total: calls.append((done, total)))
    assert calls and calls[-1] == (4, 4)
    assert all(d <= t for d, t in calls)


@pytest.mark.parametrize("kwargs,field", [
    (dict(bogus=1), "bogus"),
    (dict(trials="many"), "trials"),
    (dict(trials=0), "trials"),
    (dict(threads=-4), "threads"),
    (dict(sync_tol=0.5), "sync_tol"),
    (dict(path="fast"), "path"),
    (dict(path="ensemble", integrator="timestep"), "path"),
    (dict(center="middle"), "center"),
    (dict(control="hold-closed:x"), "control"),
    (dict(control="sometimes"), "control"),
    (dict(slave_box=[[-1, 1, 2]] * 4), "slave_box"),
    (dict(slave_box=[[-1, 1]] * 4, slave_gauss=[1.0] * 4), "slave_box, slave_gauss"),
    (dict(slave_gauss=[1.0, float("nan"), 1.0, 1.0]), "slave_gauss"),
    (dict(vary="restitution"), "vary"),
    (dict(vary=3), "vary"),
    (dict(seed=-1), "seed"),
    (dict(seed=1.5), "seed"),
    (dict(resume=True), "resume"),
    (dict(t_end=-1.0), "t_end"),
    (dict(trials=10**8, t_end=200), "trials, t_end"),
])
def test_montecarlo_bad_input_names_the_keyword(kwargs, field):
    options = dict(t_end=1.0, trials=1, threads=1)
    options.update(kwargs)
    with pytest.raises(impactkit.InputError) as e:
        impactkit.montecarlo(impactkit.System.example("double-mass"), **options)
    assert e.value.field == field, str(e.value)
    assert str(e.value).startswith(field + ":"), str(e.value)


def test_montecarlo_resume_into_another_study(tmp_path):
    system = impactkit.System.example("double-mass")
    impactkit.montecarlo(system, t_end=2, trials=2, seed=7, threads=1, out=tmp_path, no_figure=True)
    with pytest.raises(impactkit.InputError) as e:
        impactkit.montecarlo(system, t_end=2, trials=2, seed=8, threads=1, out=tmp_path,
                             resume=True, no_figure=True)
    assert e.value.field == "resume"
    assert "seed is 7 there, 8 here" in str(e.value)


def test_montecarlo_help_is_complete():
    doc = impactkit.montecarlo.__doc__
    for name in ("t_end", "trials", "seed", "threads", "slave_box", "slave_gauss", "center",
                 "vary", "trials_per_master", "pairs", "sync_tol", "control", "path", "out",
                 "resume", "progress"):
        assert name + "=" in doc or name + ":" in doc, name


def test_periodic_same_numbers_as_the_cli(cli, tmp_path):
    run_cli(cli, "periodic", "--example", "impact-oscillator", "--no-figure", "--quiet", "--out",
            str(tmp_path / "cli"))
    r = impactkit.periodic(impactkit.System.example("impact-oscillator"))
    assert r.out is None
    with open(tmp_path / "cli" / "summary.json") as f:
        cli_summary = json.load(f)
    assert_same_summary(cli_summary, r.summary)
    # The arrays are the summary's numbers.
    np.testing.assert_array_equal(r.x0, cli_summary["orbit"]["x0"])
    np.testing.assert_array_equal(r.multipliers.real, [mu["re"] for mu in cli_summary["multipliers"]])
    np.testing.assert_array_equal(r.multipliers.imag, [mu["im"] for mu in cli_summary["multipliers"]])
    assert r.period == cli_summary["orbit"]["period"]
    # A second algorithm: the multipliers are the monodromy matrix's eigenvalues (numpy's LAPACK
    # against the library's Eigen solver), and their product its determinant.
    eig = np.linalg.eigvals(r.monodromy)
    np.testing.assert_allclose(np.sort_complex(eig), np.sort_complex(r.multipliers), rtol=1e-12)
    np.testing.assert_allclose(np.prod(r.multipliers).real, np.linalg.det(r.monodromy), rtol=1e-12)
    assert r.stable == all(abs(r.multipliers) < 1)
    # One period sampled: it closes (x(kT) = x(0) up to the shooting's residual).
    np.testing.assert_allclose(r.x[-1], r.x[0], atol=10 * max(r.summary["orbit"]["residual"], 1e-12))


def test_periodic_out_writes_the_cli_files(cli, tmp_path):
    system = impactkit.System.example("impact-oscillator")
    r = impactkit.periodic(system, x0=[-0.6, 0.07], out=tmp_path / "py", no_figure=True)
    run_cli(cli, "periodic", "--example", "impact-oscillator", "--x0", "-0.6,0.07", "--no-figure",
            "--quiet", "--out", str(tmp_path / "cli"))
    for name in ("orbit.csv", "orbit_events.csv"):
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes()
    with open(tmp_path / "py" / "summary.json") as f:
        assert json.load(f) == r.summary
    assert r.summary["orbit"]["x0"] == pytest.approx(list(r.x0), abs=0)


@pytest.mark.parametrize("kwargs,field,error", [
    (dict(bogus=1), "bogus", impactkit.InputError),
    (dict(x0=[1, 2, 3]), "x0", impactkit.InputError),
    (dict(x0=[0, 0], from_run=10), "x0, from_run", impactkit.InputError),
    (dict(from_run=-1.0), "from_run", impactkit.InputError),
    (dict(from_run=float("inf")), "from_run", impactkit.InputError),
    (dict(max_iterations="many"), "max_iterations", impactkit.InputError),
    (dict(period_multiple=0), "period_multiple", impactkit.InputError),
    (dict(tolerance=-1.0), "tolerance", impactkit.InputError),
    (dict(x0=[-1, 2], max_iterations=1), None, impactkit.NumericalError),
])
def test_periodic_bad_input(kwargs, field, error):
    with pytest.raises(error) as e:
        impactkit.periodic(impactkit.System.example("impact-oscillator"), **kwargs)
    if field is not None:
        assert e.value.field == field, str(e.value)
        assert str(e.value).startswith(field + ":"), str(e.value)


LYAPUNOV_CASES = [
    ("double-mass", ["--t-end", "60", "--transient", "10"]),
    ("double-mass", ["--t-end", "40", "--transient", "5", "--observer"]),
    ("beam", ["--t-end", "5"]),
]


@pytest.mark.parametrize("example,args", LYAPUNOV_CASES)
def test_lyapunov_same_numbers_as_the_cli(cli, tmp_path, example, args):
    run_cli(cli, "lyapunov", "--example", example, *args, "--no-figure", "--quiet", "--out",
            str(tmp_path / "cli"))
    kwargs = dict(t_end=float(args[1]), observer="--observer" in args)
    if "--transient" in args:
        kwargs["transient"] = float(args[3])
    r = impactkit.lyapunov(impactkit.System.example(example), **kwargs)
    with open(tmp_path / "cli" / "summary.json") as f:
        cli_summary = json.load(f)
    assert_same_summary(cli_summary, r.summary)
    exponents = [-np.inf if x == "-inf" else x for x in cli_summary["spectrum"]["exponents"]]
    np.testing.assert_array_equal(r.exponents, exponents)
    assert (r.observer_exponent is not None) == kwargs["observer"]
    # running.csv's last row is the final estimate (a finite exponent: the same number).
    last = r.running[-1]
    for i, x in enumerate(exponents):
        if np.isfinite(x):
            assert last[f"lambda_{i + 1}"] == pytest.approx(x, rel=1e-9)


@pytest.mark.parametrize("kwargs,field", [
    (dict(bogus=1), "bogus"),
    (dict(exponents=-1), "exponents"),
    (dict(windows=1), "windows"),
    (dict(renormalise=0.0), "renormalise"),
    (dict(observer="yes"), "observer"),
    (dict(resume=True), "resume"),
    (dict(montecarlo="/nonexistent"), "montecarlo"),
])
def test_lyapunov_bad_input_names_the_keyword(kwargs, field):
    options = dict(t_end=5.0)
    options.update(kwargs)
    with pytest.raises(impactkit.InputError) as e:
        impactkit.lyapunov(impactkit.System.example("double-mass"), **options)
    assert e.value.field == field, str(e.value)


def test_lyapunov_ctrl_c_leaves_a_checkpoint_that_resume_finishes(tmp_path):
    # 3000 re-orthonormalisation intervals in about a second: the signal, sent after the 300th,
    # arrives in the middle; the study stops between two intervals.
    system = impactkit.System.example("double-mass")
    options = dict(t_end=1500.0, checkpoint_every=10, no_figure=True)
    out = tmp_path / "study"
    done, total = interrupt_after(impactkit.lyapunov, system, 300, out=str(out), **options)
    assert 300 <= done < total
    # Nothing half-written: the last checkpoint and running.csv, no summary.json.
    assert (out / "checkpoint.json").exists() and not (out / "summary.json").exists()
    resumed = impactkit.lyapunov(system, out=str(out), resume=True, **options)
    reference = impactkit.lyapunov(system, **options)
    # The same study; the resumed run's record says where it took over (run.resumed_from_t).
    assert 0 < resumed.summary["run"]["resumed_from_t"] < options["t_end"]
    for key in ("options", "spectrum"):
        assert_same_summary(reference.summary[key], resumed.summary[key], key)
    np.testing.assert_array_equal(reference.exponents, resumed.exponents)
    np.testing.assert_array_equal(reference.uncertainty, resumed.uncertainty)


def test_lyapunov_needs_a_master_state():
    s = impactkit.System(M=[[1.0]], C=[[0.1]], K=[[1.0]], W=[[1.0]], g_r=[1.0], restitution=[0.5])
    with pytest.raises(impactkit.InputError) as e:
        impactkit.lyapunov(s, t_end=5.0)
    assert e.value.field == "master"


CHECK_CASES = [
    ("double-mass", ["--t-end", "20", "--samples", "200"]),
    ("beam", ["--t-end", "2", "--samples", "100", "--seed", "4"]),
]


@pytest.mark.parametrize("example,args", CHECK_CASES)
def test_check_same_report_as_the_cli(cli, tmp_path, example, args):
    r = subprocess.run([cli, "check", "--example", example, *args, "--quiet", "--out",
                        str(tmp_path / "cli")], capture_output=True, text=True)
    assert r.returncode in (0, 1), r.stderr  # 1: a check failed (a verdict, not an error)
    kwargs = dict(t_end=float(args[1]), samples=int(args[3]))
    if "--seed" in args:
        kwargs["seed"] = int(args[5])
    py = impactkit.check(impactkit.System.example(example), **kwargs)
    with open(tmp_path / "cli" / "report.json") as f:
        cli_report = json.load(f)
    assert_same_summary(cli_report, py.summary, "report")
    # The status table the CLI prints on stdout, and its exit code.
    printed = dict(line.split() for line in r.stdout.splitlines() if line.strip())
    assert printed == py.checks
    assert py.passed == (r.returncode == 0)


@pytest.mark.parametrize("kwargs,field", [
    (dict(bogus=1), "bogus"),
    (dict(t_end=-1.0), "t_end"),
    (dict(t_end=float("nan")), "t_end"),
    (dict(samples=0), "samples"),
    (dict(only="no_such_check"), "only"),
    (dict(only=[3]), "only"),
    (dict(t_end=1e9), "t_end"),
])
def test_check_bad_input_names_the_keyword(kwargs, field):
    with pytest.raises(impactkit.InputError) as e:
        impactkit.check(impactkit.System.example("double-mass"), **kwargs)
    assert e.value.field == field, str(e.value)


CERTIFY_CASES = [
    ("double-mass", ["--samples", "2000"]),
    ("double-mass", ["--samples", "500", "--law", "newton", "--restitution", "0.9,0.3",
                     "--domain", "geometric", "--seed", "5"]),
    ("double-mass", ["--samples", "500", "--sweep", "--sweep-resolution", "5"]),
    ("beam", ["--samples", "500", "--closed", "0"]),
]


@pytest.mark.parametrize("example,args", CERTIFY_CASES)
def test_certify_same_report_as_the_cli(cli, tmp_path, example, args):
    r = run_cli(cli, "certify", "--example", example, *args, "--quiet", "--out",
                str(tmp_path / "cli"))
    kwargs = {}
    it = iter(args)
    for flag in it:
        name = flag[2:].replace("-", "_")
        if name == "sweep":
            kwargs[name] = True
            continue
        value = next(it)
        if name in ("restitution", "closed"):
            kwargs[name] = [float(v) if name == "restitution" else int(v) for v in value.split(",")]
        elif name in ("samples", "seed", "sweep_resolution"):
            kwargs[name] = int(value)
        else:
            kwargs[name] = value
    if "sweep" in kwargs:
        kwargs["out"] = tmp_path / "py"  # the sweep's figure needs a directory to go to
    py = impactkit.certify(impactkit.System.example(example), **kwargs)
    with open(tmp_path / "cli" / "report.json") as f:
        assert_same_summary(json.load(f), py.summary, "report")
    assert py.verdict_line == r.stdout.strip()
    assert py.monotone == (py.verdict == "monotone")
    # The verdict is the exact certificate's: L_S <= 1 + tol (Proposition 1).
    assert py.monotone == (py.L_S <= 1 + 1e-9)
    if "sweep" in kwargs:
        with open(tmp_path / "cli" / "sweep.csv") as f:
            rows = [line.split(",") for line in f.read().split("\n")[1:] if line.strip()]
        grid = {(float(a), float(b)): float(c) for a, b, c, _ in rows}
        n = kwargs["sweep_resolution"]
        assert py.sweep_L_S.shape == (n, n)
        for (e1, e2), value in grid.items():
            assert py.sweep_L_S[round(e2 * (n - 1)), round(e1 * (n - 1))] == value


@pytest.mark.parametrize("example,kwargs,field", [
    ("double-mass", dict(bogus=1), "bogus"),
    ("double-mass", dict(law="elastic"), "law"),
    ("double-mass", dict(restitution=[0.5]), "restitution"),
    ("double-mass", dict(restitution=[1.5, 0.5]), "restitution"),
    ("double-mass", dict(domain="everywhere"), "domain"),
    ("double-mass", dict(closed=[5]), "closed"),
    ("double-mass", dict(closed=[]), "closed"),
    ("double-mass", dict(closed=[-1]), "closed"),
    ("double-mass", dict(closed=[0], all_subsets=True), "closed, all_subsets"),
    ("double-mass", dict(samples=0), "samples"),
    ("double-mass", dict(margin_starts=0), "margin_starts"),
    ("double-mass", dict(sweep=True, sweep_resolution=1000000), "sweep_resolution"),
    ("double-mass", dict(monotonicity_tolerance=1e9), "monotonicity_tolerance"),
    ("double-mass", dict(full_dimension_tolerance=0.5), "full_dimension_tolerance"),
    ("beam", dict(sweep=True), "sweep"),
])
def test_certify_bad_input_names_the_keyword(example, kwargs, field):
    with pytest.raises(impactkit.InputError) as e:
        impactkit.certify(impactkit.System.example(example), samples=kwargs.pop("samples", 100),
                          **kwargs)
    assert e.value.field == field, str(e.value)


def test_certify_ctrl_c_stops_the_sweep_and_writes_nothing(tmp_path):
    # The (eps1, eps2) sweep at resolution 151: 151 columns of 151 exact certificates, about
    # 30 ms each (the run about 4 s). The signal, sent after the 3rd column, stops it at the next
    # column: KeyboardInterrupt long before the last one, and no report.
    out = tmp_path / "certify"
    done, total = interrupt_after(impactkit.certify, impactkit.System.example("double-mass"), 3,
                                  samples=1000, sweep=True, sweep_resolution=151, out=str(out))
    assert total == 151 and 3 <= done < total // 2
    assert list(out.iterdir()) == []  # no report.json, report.md or sweep.*


def test_check_ctrl_c_stops_between_checks_and_writes_no_report(tmp_path):
    # At t_end = 500 the suite takes about 4 s (the Theorem 1 and observer runs); the signal,
    # sent after the first of its 8 checks, stops it before the next one it reaches.
    out = tmp_path / "check"
    done, total = interrupt_after(impactkit.check, impactkit.System.example("double-mass"), 1,
                                  t_end=500.0, out=str(out))
    assert total == 8 and 1 <= done < total
    assert not (out / "report.json").exists() and not (out / "report.md").exists()


STUDY_CALLS = {
    # The study, its example and the sizes that keep the call short (the stub's other defaults
    # are passed as they are).
    "montecarlo": ("double-mass", dict(t_end=1.0, trials=2, threads=1)),
    "periodic": ("impact-oscillator", dict(samples=50)),
    "lyapunov": ("double-mass", dict(t_end=8.0)),
    "certify": ("double-mass", dict(samples=100)),
    "check": ("double-mass", dict(t_end=2.0, samples=50, only="energy_identity")),
}


@pytest.mark.parametrize("function", sorted(STUDY_CALLS))
def test_every_stub_keyword_is_accepted_with_its_default(function):
    import ast
    import pathlib
    import re

    stub = pathlib.Path(impactkit.__file__).with_name("__init__.pyi").read_text()
    node = next(n for n in ast.parse(stub).body
                if isinstance(n, ast.FunctionDef) and n.name == function)
    keywords = {a.arg: ast.literal_eval(d) for a, d in zip(node.args.kwonlyargs,
                                                           node.args.kw_defaults) if d is not None}
    doc = getattr(impactkit, function).__doc__
    for name, default in keywords.items():
        assert re.search(rf"\b{name}\b", doc), f"{name} is not in help({function})"
        m = re.search(rf"\b{name}=([^:,\s)]+)", doc)
        if m is None or default is None or isinstance(default, bool):
            continue
        stated = m.group(1).strip("'")
        # The docstring states the stub's default (printed from the C++ defaults).
        assert (stated == default if isinstance(default, str) else float(stated) == default), name
    example, sizes = STUDY_CALLS[function]
    given = {k: v for k, v in keywords.items() if v is not None and k != "progress"}
    given.update(sizes)
    r = getattr(impactkit, function)(impactkit.System.example(example), **given)
    assert isinstance(r.summary, dict) and r.out is None
