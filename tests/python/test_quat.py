"""qdmp.quat: shapes, errors, the paper's numbers, Jacobians against finite
differences, the numpy reference, and hypothesis property tests."""

import numpy as np
import pytest
from conftest import FIG6_GOAL, PAPER_Q0, PAPER_QG
from hypothesis import example, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import qdmp
import reference as ref
from qdmp import quat

finite = st.floats(-1.0, 1.0, allow_nan=False, allow_infinity=False)
raw4 = arrays(np.float64, 4, elements=finite).filter(lambda v: np.linalg.norm(v) > 0.1)
unit_quats = raw4.map(lambda v: v / np.linalg.norm(v))
tangent_inside_pi = arrays(np.float64, 3, elements=st.floats(-1.8, 1.8)).filter(lambda v: np.linalg.norm(v) < np.pi - 1e-3)


def test_paper_error_numbers():
    assert np.allclose(quat.error(PAPER_QG, PAPER_Q0), [2.9199, -0.8740, -1.3364], atol=1e-3)
    # Four-digit quaternions in the paper: 1.3e-3 of rounding in e at |e| near 2 pi.
    assert np.allclose(quat.error(FIG6_GOAL, PAPER_Q0), [5.2725, -0.4505, -0.5420], atol=2e-3)


def test_single_and_stack_shapes():
    q = quat.normalize(np.array([[1.0, 0.1, 0.2, 0.3], [0.2, 0.9, -0.1, 0.1]]))
    assert quat.mul(q[0], q[1]).shape == (4,)
    assert quat.mul(q, q).shape == (2, 4)
    assert quat.mul(q[0], q).shape == (2, 4)  # broadcast
    assert quat.log(q).shape == (2, 3) and quat.log(q[0]).shape == (3,)
    assert quat.exp(np.zeros(3)).shape == (4,)
    assert quat.dq_dlog(q).shape == (2, 4, 3) and quat.dq_dlog(q[0]).shape == (4, 3)
    assert quat.dlog_dq(q).shape == (2, 3, 4) and quat.dlog_dq(q[0]).shape == (3, 4)
    assert quat.error(PAPER_QG, q).shape == (2, 3)
    assert quat.make_continuous(np.vstack([q, -q])).shape == (4, 4)


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda: quat.mul([1, 0, 0], [1, 0, 0, 0]), "a: must be a quaternion"),
        (lambda: quat.log(np.ones((2, 5))), "q: must be a quaternion"),
        (lambda: quat.exp([np.nan, 0, 0]), "v: contains NaN"),
        (lambda: quat.error(PAPER_QG, np.ones((3, 4)).T), "q: must be a quaternion"),
        (lambda: quat.mul(np.ones((2, 4)), np.ones((3, 4))), "rows"),
        (lambda: quat.log("abcd"), "q: must be an array of real numbers"),
        (lambda: quat.log([1 + 1j, 0, 0, 0]), "q: must be real"),
        (lambda: quat.normalize([0, 0, 0, 0]), "q: row 0 has norm ~0"),
    ],
)
def test_bad_input_names_the_argument(call, message):
    with pytest.raises(ValueError, match=message):
        call()


def test_scipy_order_round_trip():
    q = quat.normalize([0.5, 0.1, -0.7, 0.2])
    xyzw = quat.to_scipy(q)
    assert np.allclose(xyzw, [q[1], q[2], q[3], q[0]])
    assert np.allclose(quat.from_scipy(xyzw), q)


def test_matches_numpy_reference():
    rng = np.random.default_rng(0)
    q = quat.normalize(rng.normal(size=(20, 4)))
    g = quat.normalize(rng.normal(size=4))
    w = rng.normal(size=(20, 3))
    for k in range(20):
        assert np.allclose(quat.mul(g, q[k]), ref.qmul(g, q[k]), atol=1e-15)
        assert np.allclose(quat.log(q[k]), ref.qlog(q[k]), atol=1e-14)
        assert np.allclose(quat.dq_dlog(q[k]), ref.J_logQ(ref.qlog(q[k])), atol=1e-13)
        assert np.allclose(quat.dlog_dq(q[k]), ref.J_Q(q[k]), atol=1e-10)
        assert np.allclose(quat.edot_from_omega(g, q[k], w[k]), ref.edot_from_omega(g, q[k], w[k]), atol=1e-10)
        e = quat.error(g, q[k])
        assert np.allclose(quat.omega_from_edot(e, w[k]), ref.omega_from_edot(e, w[k]), atol=1e-12)


def _fd_jacobian(f, x, h=1e-6):
    cols = [(f(x + h * d) - f(x - h * d)) / (2 * h) for d in np.eye(len(x))]
    return np.column_stack(cols)


@pytest.mark.parametrize("theta", [0.0, 1e-9, 1e-4, 0.5, np.pi / 2, 2.5, np.pi - 1e-3])
def test_dq_dlog_against_finite_differences(theta):
    n = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
    u = theta * n
    q = quat.exp(u)
    assert np.allclose(quat.dq_dlog(q), _fd_jacobian(quat.exp, u), atol=1e-8)


@pytest.mark.parametrize("theta", [1e-6, 0.5, np.pi / 2, 2.5, np.pi - 1e-2])
def test_dlog_dq_against_finite_differences_on_the_sphere(theta):
    n = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
    q = quat.exp(theta * n)
    d = np.array([0.2, -0.4, 0.1, 0.7])
    d -= (d @ q) * q  # tangent to S^3 at q
    h = 1e-7
    fd = (quat.log(quat.normalize(q + h * d)) - quat.log(quat.normalize(q - h * d))) / (2 * h)
    assert np.allclose(quat.dlog_dq(q) @ d, fd, atol=1e-6 * max(1, np.linalg.norm(fd)))


@settings(max_examples=200, deadline=None)
@given(unit_quats)
@example(np.array([-1.0, 6.5e-158, 6.5e-158, 6.5e-158]))  # |vec|^2 subnormal: found by hypothesis
@example(np.array([1.0, 1e-160, -2e-160, 3e-160]))
@example(np.array([-1.0, 2.2e-311, 2.2e-311, 2.2e-311]))  # subnormal: theta / |vec| overflows
def test_exp_of_log_is_identity(q):
    assert np.allclose(quat.exp(quat.log(q)), q, atol=1e-12)


@settings(max_examples=200, deadline=None)
@given(tangent_inside_pi)
def test_log_of_exp_is_identity_inside_pi(v):
    assert np.allclose(quat.log(quat.exp(v)), v, atol=1e-10)


@settings(max_examples=200, deadline=None)
@given(unit_quats.filter(lambda q: q[0] > -0.999))
def test_dlog_dq_is_a_left_inverse_of_dq_dlog(q):
    assert np.allclose(quat.dlog_dq(q) @ quat.dq_dlog(q), np.eye(3), atol=1e-8)


@settings(max_examples=100, deadline=None)
@given(unit_quats, unit_quats)
def test_from_error_inverts_error(goal, q):
    assert np.allclose(quat.from_error(goal, quat.error(goal, q)), q, atol=1e-10)


def test_make_continuous_flips_sign_jumps():
    q = quat.exp(np.outer(np.linspace(0, 1, 5), [0, 0, 1.0]))
    jumpy = q * np.array([1, -1, 1, -1, -1])[:, None]
    fixed = quat.make_continuous(jumpy)
    assert np.all(np.sum(fixed[1:] * fixed[:-1], axis=1) >= 0)
    assert np.allclose(fixed, q)


def test_version_and_public_names():
    assert qdmp.__version__
    for name in qdmp.__all__:
        assert hasattr(qdmp, name)
    for name in quat.__all__:
        assert hasattr(quat, name)


def _path(t):
    """A smooth orientation path q(t) with base-frame omega(t) = 2 vec(dq/dt conj(q)) (by its own definition)."""
    v = np.stack([0.3 * np.sin(2 * t), 0.5 * t, 0.2 * np.cos(3 * t)], axis=-1)
    return quat.exp(v)


@pytest.mark.parametrize("t0", [0.1, 0.7, 1.3])
def test_every_rate_relation_is_the_derivative_its_docstring_names(t0):
    goal = quat.mul(quat.exp([0.4, -0.3, 0.8]), _path(0.0))
    h = 1e-5
    q_m, q0, q_p = _path(t0 - h), _path(t0), _path(t0 + h)
    qdot = (q_p - q_m) / (2 * h)
    qddot = (q_p - 2 * q0 + q_m) / h ** 2
    omega = 2 * quat.mul(qdot, quat.conj(q0))[1:]
    domega = 2 * quat.mul(qddot, quat.conj(q0))[1:]  # d/dt 2 vec(qdot conj q) = 2 vec(qddot conj q) for unit q
    e_m, e0, e_p = quat.error(goal, q_m), quat.error(goal, q0), quat.error(goal, q_p)
    edot = (e_p - e_m) / (2 * h)
    eddot = (e_p - 2 * e0 + e_m) / h ** 2
    assert np.allclose(quat.edot_from_omega(goal, q0, omega), edot, atol=1e-6)     # eq. (22) with omega
    assert np.allclose(quat.edot_from_qdot(goal, q0, qdot), edot, atol=1e-6)       # eq. (22)
    assert np.allclose(quat.qdot_from_edot(goal, q0, edot), qdot, atol=1e-6)       # eq. (21)
    assert np.allclose(quat.omega_from_edot(e0, edot), omega, atol=1e-6)           # eqs. (16), (21)
    assert np.allclose(quat.domega_from_eddot(e0, edot, eddot), domega, atol=1e-4)
    assert np.allclose(quat.eddot_from_domega(e0, edot, domega), eddot, atol=1e-4)
