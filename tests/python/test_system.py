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
