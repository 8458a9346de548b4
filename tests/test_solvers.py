import numpy as np
import pytest

from uvs.control.solvers import SOLVERS, Solution, solve
from uvs.errors import ParameterError


def _lstsq(J, e):
    return np.linalg.lstsq(J, e, rcond=None)[0]


def _well_conditioned(rng, m, n):
    """Random m x n matrix with singular values in [1, 3]."""
    U, _ = np.linalg.qr(rng.standard_normal((m, m)))
    V, _ = np.linalg.qr(rng.standard_normal((n, n)))
    k = min(m, n)
    S = np.zeros((m, n))
    S[:k, :k] = np.diag(rng.uniform(1.0, 3.0, k))
    return U @ S @ V.T


def _near_singular(rng, m, n, tiny=1e-9):
    """Random m x n matrix with singular values (2, 1, ..., tiny)."""
    U, _ = np.linalg.qr(rng.standard_normal((m, m)))
    V, _ = np.linalg.qr(rng.standard_normal((n, n)))
    k = min(m, n)
    s = np.linspace(2.0, 1.0, k)
    s[-1] = tiny
    S = np.zeros((m, n))
    S[:k, :k] = np.diag(s)
    return U @ S @ V.T, s


@pytest.mark.parametrize("shape", [(3, 3), (6, 3), (7, 7), (8, 4)])
@pytest.mark.parametrize("method", ["pinv", "qr", "svd"])
def test_exact_methods_match_lstsq(shape, method):
    rng = np.random.default_rng(1)
    J = _well_conditioned(rng, *shape)
    e = rng.standard_normal(shape[0])
    sol = solve(J, e, method)
    assert isinstance(sol, Solution)
    np.testing.assert_allclose(sol.dq, _lstsq(J, e), rtol=0, atol=1e-8)
    assert 1.0 <= sol.condition <= 3.0 + 1e-9


@pytest.mark.parametrize("shape", [(3, 3), (6, 3), (7, 7), (2, 3), (4, 7)])
def test_dls_with_small_damping_close_to_lstsq(shape):
    rng = np.random.default_rng(2)
    J = _well_conditioned(rng, *shape)
    e = rng.standard_normal(shape[0])
    ref = _lstsq(J, e)
    dq = solve(J, e, "dls", damping=1e-2).dq
    assert np.linalg.norm(dq - ref) <= 1e-3 * np.linalg.norm(ref)


@pytest.mark.parametrize("shape", [(2, 3), (2, 7), (4, 7)])
@pytest.mark.parametrize("method", ["pinv", "qr", "svd"])
def test_wide_gives_minimum_norm_solution(shape, method):
    rng = np.random.default_rng(3)
    J = _well_conditioned(rng, *shape)
    e = rng.standard_normal(shape[0])
    dq = solve(J, e, method).dq
    np.testing.assert_allclose(J @ dq, e, atol=1e-10)
    np.testing.assert_allclose(dq, _lstsq(J, e), rtol=0, atol=1e-8)


@pytest.mark.parametrize("shape", [(3, 3), (6, 3), (2, 3), (4, 7)])
@pytest.mark.parametrize("method", ["qr", "svd", "dls", "pinv"])
def test_near_singular_bounded(shape, method):
    rng = np.random.default_rng(4)
    J, s = _near_singular(rng, *shape)
    e = rng.standard_normal(shape[0])
    sol = solve(J, e, method, rcond=1e-6, damping=0.05)
    # The retained singular values are >= 1; dls gain is at most 1 / (2 damping).
    bound = np.linalg.norm(e) / (2 * 0.05) if method == "dls" else np.linalg.norm(e) / s[-2]
    assert np.all(np.isfinite(sol.dq))
    assert np.linalg.norm(sol.dq) <= bound * (1 + 1e-6)
    assert sol.condition == pytest.approx(s[0] / s[-1], rel=1e-3)
    assert 1e9 < sol.condition < 1e10


@pytest.mark.parametrize("method", SOLVERS)
@pytest.mark.parametrize(
    "J",
    [
        np.zeros((2, 3)),
        np.array([[1.0, 2.0], [2.0, 4.0]]),
        np.array([[1.0, 0.0, 0.0], [1.0, 0.0, 0.0]]),
        np.array([[1.0, 2.0], [2.0, 4.0], [3.0, 6.0]]),
    ],
)
def test_exactly_singular_finite(method, J):
    e = np.arange(1.0, J.shape[0] + 1)
    sol = solve(J, e, method)
    assert sol.dq.shape == (J.shape[1],)
    assert np.all(np.isfinite(sol.dq))
    assert sol.condition == np.inf
    if method != "dls":
        np.testing.assert_allclose(sol.dq, np.linalg.pinv(J) @ e, atol=1e-9)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"J": np.ones(3), "e": np.ones(3)}, "J"),
        ({"J": np.ones((2, 0)), "e": np.ones(2)}, "J"),
        ({"J": np.array([[1.0, np.nan], [0.0, 1.0]]), "e": np.ones(2)}, "J"),
        ({"J": np.eye(2), "e": np.ones(3)}, "e"),
        ({"J": np.eye(2), "e": np.array([1.0, np.inf])}, "e"),
        ({"J": np.eye(2), "e": np.ones(2), "method": "lu"}, "method"),
        ({"J": np.eye(2), "e": np.ones(2), "rcond": 0.0}, "rcond"),
        ({"J": np.eye(2), "e": np.ones(2), "rcond": np.nan}, "rcond"),
        ({"J": np.eye(2), "e": np.ones(2), "damping": -1.0}, "damping"),
        ({"J": np.eye(2), "e": np.ones(2), "damping": 0.0}, "damping"),
    ],
)
def test_bad_input(kwargs, name):
    with pytest.raises(ParameterError, match=name) as info:
        solve(**kwargs)
    assert info.value.name == name
