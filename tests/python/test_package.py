"""The package's surface: the stubs (__init__.pyi) name what the module has, and the run
functions accept every keyword the stubs list, with the stubs' defaults (which are the CLI's)."""

import ast
import pathlib
import re

import pytest

import impactkit

STUB = pathlib.Path(impactkit.__file__).with_name("__init__.pyi")


def stub_tree():
    return ast.parse(STUB.read_text())


def stub_aliases():
    """The stub's `alias = name` lines (continue_ = continuation)."""
    return {t.id: node.value.id for node in stub_tree().body if isinstance(node, ast.Assign)
            and isinstance(node.value, ast.Name) for t in node.targets}


def test_stub_names_are_the_module_names():
    top = {node.name for node in stub_tree().body if isinstance(node, (ast.FunctionDef, ast.ClassDef))}
    top |= set(stub_aliases())
    public = {name for name in dir(impactkit) if not name.startswith("_")}
    assert public == top


def stub_defaults(function):
    """The stub's keyword defaults of `function`, checked against its docstring, which must state
    the same default (printed from the C++ defaults)."""
    name = stub_aliases().get(function, function)
    node = next(n for n in stub_tree().body if isinstance(n, ast.FunctionDef) and n.name == name)
    keywords = {a.arg: ast.literal_eval(d) for a, d in zip(node.args.kwonlyargs, node.args.kw_defaults)
                if d is not None}
    doc = getattr(impactkit, function).__doc__
    for name, default in keywords.items():
        if default is None or isinstance(default, bool):
            continue
        m = re.search(rf"\b{name}=([^:,\s]+)", doc)
        assert m, f"{name} is not in help({function})"
        stated = m.group(1).strip("'")
        assert (stated == default if isinstance(default, str) else float(stated) == default), name
    return {k: v for k, v in keywords.items() if v is not None}


@pytest.mark.parametrize("function", ["simulate", "observe"])
def test_every_stub_keyword_is_accepted_with_its_default(function):
    given = stub_defaults(function)
    assert "rtol" in given and "dt_output" in given
    system = impactkit.System.example("double-mass")
    r = getattr(impactkit, function)(system, t_end=0.5, **given)
    assert r.t[-1] == 0.5


def test_continuation_and_measure_accept_their_stub_keywords():
    assert impactkit.continue_ is impactkit.continuation
    given = stub_defaults("continuation")
    assert "max_points" in given
    r = impactkit.continuation(impactkit.System.example("impact-oscillator"), parameter="omega",
                               from_=2.5, to=2.51, **given)
    assert r.summary["parameter"]["to"] == 2.51
    given = stub_defaults("measure")
    assert "jitter" in given and "seed" in given
    m = impactkit.measure(impactkit.System.example("double-mass"), t_end=5.0, **given)
    assert m.summary["kept"] == m.summary["true_entries"] > 0  # the defaults: a perfect sensor
