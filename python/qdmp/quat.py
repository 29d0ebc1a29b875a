"""Unit-quaternion maths of the paper, over single quaternions or stacks.

Conventions (docs/conventions.md):

* quaternions are ``[w, x, y, z]``, shape ``(4,)`` or ``(N, 4)``;
* ``log(q) = theta * n`` with ``theta = atan2(|v|, w)`` in ``[0, pi]`` (no
  flip to ``w >= 0``), so ``error`` has norm up to ``2 pi``;
* angular velocity ``omega`` is in the base frame: ``dq/dt = 1/2 [0, omega] * q``;
* ``log``/``exp`` are the paper's half-angle maps: ``exp([0, 0, pi/2])`` is a
  turn of pi (180 degrees). scipy's rotation vectors are full-angle:
  ``from_rotvec``/``to_rotvec`` convert those (``from_rotvec(r) = exp(r / 2)``).

Every quaternion argument also takes a scipy ``Rotation`` (single or a stack).

Functions that the paper defines for unit quaternions (``log``, ``error``,
``from_error``, ``integrate``, the Jacobians and rate relations) reject a
quaternion whose norm is farther than ``UNIT_NORM_TOLERANCE`` from 1, and
every function rejects NaN and Inf. Every function takes single values or stacks (a single value broadcasts
against a stack) and returns a single value or a stack accordingly. The maths
is in C++ (``cpp/include/qdmp/lie/quaternion.hpp``).
"""

from __future__ import annotations

from typing import Any, Tuple

import numpy as np

from . import _core
from ._validate import quaternions, vectors

__all__ = [
    "mul", "conj", "log", "exp", "error", "from_error", "integrate", "dq_dlog", "dlog_dq",
    "edot_from_omega", "omega_from_edot", "qdot_from_edot", "edot_from_qdot",
    "domega_from_eddot", "eddot_from_domega", "make_continuous", "normalize",
    "from_scipy", "to_scipy", "from_rotvec", "to_rotvec", "identity", "same_hemisphere", "UNIT_NORM_TOLERANCE",
]

UNIT_NORM_TOLERANCE: float = _core.quat.UNIT_NORM_TOLERANCE
_q = _core.quat


def _units(name: str, value: Any) -> Tuple[np.ndarray, bool]:
    """A stack of unit quaternions (norm within UNIT_NORM_TOLERANCE of 1, finite)
    and whether a single one was given; ValueError naming the first bad row."""
    q, single = quaternions(name, value)
    bad = np.abs(np.linalg.norm(q, axis=1) - 1.0) > UNIT_NORM_TOLERANCE
    if np.any(bad):
        k = int(np.argmax(bad))
        raise ValueError(f"{name}: row {k} is not a unit quaternion [w, x, y, z] (norm {np.linalg.norm(q[k]):.6g})")
    return q, single


def _broadcast(*stacks: Tuple[np.ndarray, bool], names: Tuple[str, ...]) -> Tuple[list, bool]:
    """Broadcasts single rows against stacks; all stacks must share N."""
    n = max(s.shape[0] for s, _ in stacks)
    out = []
    for (s, _), name in zip(stacks, names):
        if s.shape[0] not in (1, n):
            raise ValueError(f"{name}: has {s.shape[0]} rows, expected 1 or {n}")
        out.append(np.ascontiguousarray(np.broadcast_to(s, (n, s.shape[1]))))
    return out, all(single for _, single in stacks)


def _result(stack: np.ndarray, single: bool) -> np.ndarray:
    return stack[0] if single else stack


def identity() -> np.ndarray:
    """The identity quaternion ``[1, 0, 0, 0]``."""
    return np.array([1.0, 0.0, 0.0, 0.0])


def mul(a: Any, b: Any) -> np.ndarray:
    """Quaternion product ``a * b`` (Hamilton)."""
    (a2, b2), single = _broadcast(quaternions("a", a), quaternions("b", b), names=("a", "b"))
    return _result(_q.mul(a2, b2), single)


def same_hemisphere(q: Any, reference: Any) -> np.ndarray:
    """The sign of ``q`` (the same rotation) with ``q . reference >= 0``."""
    (a, b), single = _broadcast(quaternions("q", q), quaternions("reference", reference), names=("q", "reference"))
    return _result(_q.same_hemisphere(a, b), single)


def conj(q: Any) -> np.ndarray:
    """Conjugate ``[w, -x, -y, -z]``, the inverse of a unit quaternion."""
    q2, single = quaternions("q", q)
    return _result(_q.conj(q2), single)


def log(q: Any) -> np.ndarray:
    """``log(q) = theta n``, theta = atan2(|v|, w) in [0, pi] (paper eq. 32).

    Half the rotation angle: ``2 log(q)`` is a rotation vector (see :func:`to_rotvec`)."""
    q2, single = _units("q", q)
    return _result(_q.log(q2), single)


def exp(v: Any) -> np.ndarray:
    """``exp(v) = [cos|v|, sin|v| v/|v|]`` (paper eq. 34): a turn of ``2 |v|`` about ``v``.

    Not scipy's ``Rotation.from_rotvec``, which turns by ``|v|``: that is :func:`from_rotvec`."""
    v2, single = vectors("v", v)
    return _result(_q.exp(v2), single)


def error(q_goal: Any, q: Any) -> np.ndarray:
    """Quaternion error ``e_Q = 2 log(q_goal * conj(q))`` (paper eq. 9), norm in [0, 2 pi]."""
    (g, q2), single = _broadcast(_units("q_goal", q_goal), _units("q", q), names=("q_goal", "q"))
    return _result(_q.error(g, q2), single)


def from_error(q_goal: Any, e: Any) -> np.ndarray:
    """The orientation with error ``e`` from the goal: ``exp(-e/2) * q_goal`` (corrected eq. 15)."""
    (g, e2), single = _broadcast(_units("q_goal", q_goal), vectors("e", e), names=("q_goal", "e"))
    return _result(_q.from_error(g, e2), single)


def integrate(q: Any, omega: Any, dt: float) -> np.ndarray:
    """``exp(omega dt / 2) * q`` (paper eq. 33), omega in the base frame."""
    (q2, w2), single = _broadcast(_units("q", q), vectors("omega", omega), names=("q", "omega"))
    return _result(_q.integrate(q2, w2, float(dt)), single)


def dq_dlog(q: Any) -> np.ndarray:
    """``J_logQ = dq / d(log q)``, 4x3 (paper eq. 19); (N, 4, 3) for a stack."""
    q2, single = _units("q", q)
    return _result(_q.dq_dlog(q2).reshape(-1, 4, 3), single)


def dlog_dq(q: Any) -> np.ndarray:
    """``J_Q = d(log q) / dq``, 3x4, for unit q (paper eq. 20, sign corrected); (N, 3, 4) for a stack."""
    q2, single = _units("q", q)
    return _result(_q.dlog_dq(q2).reshape(-1, 3, 4), single)


def edot_from_omega(q_goal: Any, q: Any, omega: Any) -> np.ndarray:
    """Error rate from base-frame omega (paper eq. 22 with ``dq = 1/2 [0, omega] q``)."""
    (g, q2, w), single = _broadcast(_units("q_goal", q_goal), _units("q", q), vectors("omega", omega),
                                    names=("q_goal", "q", "omega"))
    return _result(_q.edot_from_omega(g, q2, w), single)


def omega_from_edot(e: Any, edot: Any) -> np.ndarray:
    """Base-frame omega from the error and its rate (paper eqs. 16 and 21)."""
    (e2, d), single = _broadcast(vectors("e", e), vectors("edot", edot), names=("e", "edot"))
    return _result(_q.omega_from_edot(e2, d), single)


def qdot_from_edot(q_goal: Any, q: Any, edot: Any) -> np.ndarray:
    """Quaternion rate from the error rate (paper eq. 21)."""
    (g, q2, d), single = _broadcast(_units("q_goal", q_goal), _units("q", q), vectors("edot", edot),
                                    names=("q_goal", "q", "edot"))
    return _result(_q.qdot_from_edot(g, q2, d), single)


def edot_from_qdot(q_goal: Any, q: Any, qdot: Any) -> np.ndarray:
    """Error rate from the quaternion rate (paper eq. 22)."""
    (g, q2, d), single = _broadcast(_units("q_goal", q_goal), _units("q", q), quaternions("qdot", qdot),
                                    names=("q_goal", "q", "qdot"))
    return _result(_q.edot_from_qdot(g, q2, d), single)


def domega_from_eddot(e: Any, edot: Any, eddot: Any) -> np.ndarray:
    """Base-frame angular acceleration from the error and its first two derivatives."""
    (a, b, c), single = _broadcast(vectors("e", e), vectors("edot", edot), vectors("eddot", eddot),
                                   names=("e", "edot", "eddot"))
    return _result(_q.domega_from_eddot(a, b, c), single)


def eddot_from_domega(e: Any, edot: Any, domega: Any) -> np.ndarray:
    """Second derivative of the error from base-frame angular acceleration."""
    (a, b, c), single = _broadcast(vectors("e", e), vectors("edot", edot), vectors("domega", domega),
                                   names=("e", "edot", "domega"))
    return _result(_q.eddot_from_domega(a, b, c), single)


def make_continuous(q: Any) -> np.ndarray:
    """Flips rows so that consecutive quaternions have a non-negative dot product."""
    q2, single = quaternions("q", q)
    return _result(_q.make_continuous(q2), single)


def normalize(q: Any) -> np.ndarray:
    """Unit-norm copy; rejects a quaternion of norm ~0."""
    q2, single = quaternions("q", q)
    largest = np.max(np.abs(q2), axis=1, keepdims=True)  # scaled first: the squares of 1e300 overflow
    norms = np.linalg.norm(q2 / np.where(largest > 0.0, largest, 1.0), axis=1) * largest[:, 0]
    if np.any(norms < 1e-12):
        raise ValueError(f"q: row {int(np.argmax(norms < 1e-12))} has norm ~0 and cannot be normalised")
    return _result((q2 / largest) / (norms[:, None] / largest), single)


def from_scipy(xyzw: Any) -> np.ndarray:
    """``[x, y, z, w]`` (scipy's ``Rotation.as_quat()``, Eigen's ``coeffs()``) to ``[w, x, y, z]``."""
    q2, single = quaternions("xyzw", xyzw)
    return _result(np.ascontiguousarray(q2[:, [3, 0, 1, 2]]), single)


def to_scipy(q: Any) -> np.ndarray:
    """``[w, x, y, z]`` to ``[x, y, z, w]`` for scipy's ``Rotation.from_quat``."""
    q2, single = quaternions("q", q)
    return _result(np.ascontiguousarray(q2[:, [1, 2, 3, 0]]), single)


def from_rotvec(rotvec: Any) -> np.ndarray:
    """The quaternion of a rotation vector in scipy's full-angle convention
    (``Rotation.from_rotvec``: a turn of ``|rotvec|`` about ``rotvec``):
    ``exp(rotvec / 2)``, [w, x, y, z]."""
    r, single = vectors("rotvec", rotvec)
    return _result(_q.exp(np.ascontiguousarray(0.5 * r)), single)


def to_rotvec(q: Any) -> np.ndarray:
    """The rotation vector of a unit quaternion in scipy's full-angle convention
    (``Rotation.as_rotvec``): angle in [0, pi] about the axis, the sign of
    ``q`` chosen with ``w >= 0`` as scipy does, ``2 log(+-q)``."""
    q2, single = _units("q", q)
    signs = np.where(q2[:, :1] < 0.0, -1.0, 1.0)
    return _result(2.0 * _q.log(np.ascontiguousarray(signs * q2)), single)


