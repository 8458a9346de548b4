import numpy as np
import pytest

from uvs.control.broyden import broyden_update
from uvs.errors import ParameterError


def _learn(A, J, eps, steps=400, alpha=0.5, seed=0):
    rng = np.random.default_rng(seed)
    for _ in range(steps):
        dq = 0.1 * rng.standard_normal(A.shape[1])
        J, updated = broyden_update(J, dq, A @ dq, alpha=alpha, eps=eps)
        assert updated
    return J


@pytest.mark.parametrize("shape", [(2, 3), (4, 3), (6, 7)])
def test_converges_to_linear_map(shape):
    rng = np.random.default_rng(1)
    A = rng.standard_normal(shape)
    J0 = A + rng.standard_normal(shape)
    start = np.linalg.norm(J0 - A)
    assert np.linalg.norm(_learn(A, J0, eps=1e-9) - A) < 1e-8 * start
    # eps = 0.01 against step norms ~0.1-0.3 slows convergence but still gets close.
    assert np.linalg.norm(_learn(A, J0, eps=0.01) - A) < 1e-3 * start


def test_one_update_reduces_prediction_error():
    rng = np.random.default_rng(2)
    A = rng.standard_normal((4, 3))
    J = A + rng.standard_normal((4, 3))
    dq = rng.standard_normal(3)
    dy = A @ dq
    J_new, updated = broyden_update(J, dq, dy)
    assert updated
    assert np.linalg.norm(J_new @ dq - dy) < np.linalg.norm(J @ dq - dy)
    # Full step with tiny eps satisfies the secant condition.
    J_full, _ = broyden_update(J, dq, dy, alpha=1.0, eps=1e-12)
    np.testing.assert_allclose(J_full @ dq, dy, atol=1e-9)


def test_uses_previous_estimate_formula():
    J = np.array([[1.0, 0.0], [0.0, 2.0]])
    dq = np.array([1.0, 1.0])
    dy = np.array([2.0, 1.0])
    J_new, _ = broyden_update(J, dq, dy, alpha=0.5, eps=0.01)
    expected = J + 0.5 * np.outer(dy - J @ dq, dq) / (2.0 + 0.01)
    np.testing.assert_allclose(J_new, expected)


def test_alpha_scales_change_linearly():
    rng = np.random.default_rng(3)
    J = rng.standard_normal((3, 4))
    dq, dy = rng.standard_normal(4), rng.standard_normal(3)
    quarter = broyden_update(J, dq, dy, alpha=0.25)[0] - J
    half = broyden_update(J, dq, dy, alpha=0.5)[0] - J
    assert np.linalg.norm(quarter) / np.linalg.norm(half) == pytest.approx(0.5, rel=1e-12)
    np.testing.assert_allclose(2 * quarter, half, rtol=1e-12)


def test_negligible_step_leaves_jacobian_unchanged():
    J = np.arange(6.0).reshape(2, 3)
    J_new, updated = broyden_update(J, np.full(3, 1e-8), np.ones(2), min_step=1e-6)
    assert not updated
    np.testing.assert_array_equal(J_new, J)
    assert J_new is not J
    J_new[0, 0] = 99.0
    assert J[0, 0] == 0.0


def test_input_not_modified():
    J = np.eye(2)
    broyden_update(J, np.ones(2), np.array([3.0, -1.0]))
    np.testing.assert_array_equal(J, np.eye(2))


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"alpha": 0.0}, "alpha"),
        ({"alpha": 1.5}, "alpha"),
        ({"alpha": np.nan}, "alpha"),
        ({"alpha": -0.5}, "alpha"),
        ({"eps": 0.0}, "eps"),
        ({"eps": np.inf}, "eps"),
        ({"min_step": -1.0}, "min_step"),
        ({"J": np.ones(3)}, "J"),
        ({"J": np.array([[np.nan, 0.0, 0.0], [0.0, 0.0, 0.0]])}, "J"),
        ({"dq": np.ones(2)}, "dq"),
        ({"dq": np.array([1.0, np.inf, 0.0])}, "dq"),
        ({"dy": np.ones(3)}, "dy"),
        ({"dy": np.array([np.nan, 0.0])}, "dy"),
    ],
)
def test_bad_input(kwargs, name):
    args = {"J": np.ones((2, 3)), "dq": np.ones(3), "dy": np.ones(2)} | kwargs
    with pytest.raises(ParameterError, match=name) as info:
        broyden_update(**args)
    assert info.value.name == name
