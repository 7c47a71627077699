"""impactkit.System from Python: examples, files, matrices, properties, to_yaml, bad input."""

import numpy as np
import pytest

import impactkit


def test_double_mass_delassus_is_w_t_m_inverse_w():
    s = impactkit.System.example("double-mass")
    assert (s.dofs, s.contacts) == (2, 2)
    # G = W^T M^-1 W (eq. 19) by a second algorithm: numpy's solve.
    np.testing.assert_allclose(s.G, s.W.T @ np.linalg.solve(s.M, s.W), rtol=1e-14, atol=0)
    assert not s.M.flags.writeable


def test_to_yaml_reads_back_to_the_same_system(tmp_path):
    for name, variant in [("double-mass", {}), ("beam", {"node": 1, "modes": 4}),
                          ("impact-oscillator", {})]:
        s = impactkit.System.example(name, **variant)
        path = tmp_path / f"{name}.yaml"
        path.write_text(s.to_yaml())
        back = impactkit.System.from_file(str(path))
        for field in ("M", "C", "K", "W", "g_r", "G", "restitution"):
            np.testing.assert_array_equal(getattr(back, field), getattr(s, field), err_msg=field)
        assert (back.law, back.name, back.dofs, back.contacts) == (s.law, s.name, s.dofs, s.contacts)
        for state in ("master", "slave"):
            a, b = getattr(s, state), getattr(back, state)
            assert (a is None) == (b is None)
            if a is not None:
                np.testing.assert_array_equal(a["q0"], b["q0"])
                np.testing.assert_array_equal(a["u0"], b["u0"])
        assert back.to_yaml() == s.to_yaml()
        assert back.label == str(path)


def test_constructor_matches_the_file_reader(tmp_path):
    # The same system through System(...) and through a system file (docs/system-file.md).
    kw = dict(M=[[2.0, 0.0], [0.0, 1.0]], C=[[0.1, 0.0], [0.0, 0.1]], K=[[2.0, -1.0], [-1.0, 2.0]],
              W=[[1.0], [0.5]], g_r=[0.2], restitution=[0.8], law="newton", name="mine",
              forcing={"amplitude": [0.0, 1.0], "omega": 1.3, "phase": 0.25},
              master={"q0": [0.0, 0.0], "u0": [0.1, 0.0]}, slave=([0.1, 0.0], [0.0, 0.0]))
    s = impactkit.System(**kw)
    path = tmp_path / "mine.yaml"
    path.write_text(s.to_yaml())
    text = path.read_text()
    assert "newton" in text and "omega: 1.3" in text and "phase: 0.25" in text
    back = impactkit.System.from_file(path)
    np.testing.assert_array_equal(back.W, [[1.0], [0.5]])
    np.testing.assert_array_equal(back.slave["q0"], [0.1, 0.0])
    np.testing.assert_array_equal(s.gap([0.2, 0.4]), [0.2 + 0.2 + 0.5 * 0.4])
    (term,) = back.forcing
    np.testing.assert_array_equal(term["amplitude"], [0.0, 1.0])
    assert (term["omega"], term["phase"]) == (1.3, 0.25)
    assert back.gap_offset == []
    beam = impactkit.System.example("beam")  # the stop fixed in space: r(t) = -e0 cos(omega t)
    (r,) = beam.gap_offset
    assert r["omega"] == 9.5 and r["amplitude"][0] == pytest.approx(-0.03)
    assert s.Minv_W.shape == (2, 1)
    np.testing.assert_allclose(s.Minv_W, np.linalg.solve(s.M, s.W), rtol=1e-15)


def test_beam_variants_as_the_cli(cli, tmp_path):
    import subprocess

    printed = subprocess.run([cli, "example", "beam", "--node", "1", "--beam-stop", "moving",
                              "--modes", "5"], capture_output=True, text=True, check=True).stdout
    s = impactkit.System.example("beam", node=1, beam_stop="moving", modes=5)
    body = [line for line in printed.splitlines() if not line.startswith("#")]
    assert s.to_yaml().splitlines() == body
    assert s.dofs == 5


@pytest.mark.parametrize("name,kwargs,field", [
    ("triple-mass", {}, "example"),
    ("double-mass", {"node": 1}, "node"),
    ("beam", {"node": 3}, "node"),
    ("beam", {"beam_stop": "loose"}, "beam_stop"),
    ("beam", {"modes": 0}, "modes"),
    ("beam", {"contacts": 65}, "contacts"),
    ("beam", {"contacts": 2, "node": 1}, "node"),
    ("beam", {"modes": 2.5}, "modes"),
    ("beam", {"frobnicate": 1}, "frobnicate"),
    ("beam", {"modes": 20, "max_dofs": 10}, "max_dofs"),
])
def test_bad_examples(name, kwargs, field):
    with pytest.raises(impactkit.InputError) as info:
        impactkit.System.example(name, **kwargs)
    assert info.value.field == field, str(info.value)


def test_bad_files(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("M: [[1]]\nC: [[0.1]]\nK: [[-1]]\nW: [[1]]\n"
                   "impact_law: {type: newton, restitution: [0.5]}\n")
    with pytest.raises(impactkit.InputError) as info:
        impactkit.System.from_file(bad)
    assert info.value.field == "K" and str(info.value).startswith(str(bad))
    with pytest.raises(impactkit.InputError) as info:
        impactkit.System.from_file(tmp_path / "missing.yaml")
    assert "missing.yaml" in str(info.value)


def test_views_keep_the_system_alive():
    M = impactkit.System.example("double-mass").M  # the System itself is gone
    np.testing.assert_array_equal(M, np.diag([2.0, 2.0]))
    with pytest.raises(ValueError):
        M[0, 0] = 1.0
