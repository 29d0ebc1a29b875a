"""Position, orientation and Cartesian DMPs: a typed, validating layer over the C++ core.

Equations cited are those of the paper (Koutras & Doulgeri, "A correct
formulation for the orientation dynamic movement primitives ..."), with the
errata of ``docs/errata.md`` applied.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Optional, Tuple

import numpy as np

from . import _core
from ._validate import count, finite_number, optional_vector, positive, quaternions, real_array, time_vector, vector, vectors

__all__ = [
    "DEFAULT_ALPHA_X", "OrientationDMP", "PositionDMP", "CartesianDMP",
    "OrientationTrajectory", "PositionTrajectory", "CartesianTrajectory",
]

DEFAULT_ALPHA_X: float = _core.DEFAULT_ALPHA_X  # -ln(0.01): x(tau) = 0.01

_FORMULATIONS = {"error": _core.Formulation.ERROR, "ude": _core.Formulation.UDE}
_GATES = {"none": _core.LinearGate.NONE, "phase": _core.LinearGate.PHASE}
_REGRESSIONS = {"lwr": _core.Regression.LOCALLY_WEIGHTED, "ridge": _core.Regression.RIDGE}
_STOPS = {None: _core.Stop.NONE, "phase": _core.Stop.PHASE, "tau": _core.Stop.TAU}
_COUPLINGS = {None: _core.Coupling.NONE, "spatial": _core.Coupling.SPATIAL}


def _choice(name: str, value: Any, table: dict) -> Any:
    key = value.lower() if isinstance(value, str) else value
    if key not in table:
        options = ", ".join(repr(k) for k in table)
        raise ValueError(f"{name}: must be one of {options}, got {value!r}")
    return table[key]


def _name_of(value: Any, table: dict) -> Any:
    return next(k for k, v in table.items() if v == value)


def _optional_positive(name: str, value: Any) -> Optional[float]:
    return None if value is None else positive(name, value)


def _optional_quaternion(name: str, value: Any) -> Optional[np.ndarray]:
    if value is None:
        return None
    q, single = quaternions(name, value)
    if not single:
        raise ValueError(f"{name}: must be one quaternion [w, x, y, z] of shape (4,), got shape {np.shape(value)}")
    return q[0]


def _filter_gain(value: Any) -> float:
    if value is None:
        return 0.0
    return positive("filter_gain", value)


def _goal_change(value: Any) -> Tuple[Any, Any]:
    if value is None:
        return None, None
    try:
        time, goal = value
    except (TypeError, ValueError):
        raise ValueError("goal_change: must be a pair (t_switch, goal)") from None
    time = finite_number("goal_change", time)
    return time, goal


@dataclass(frozen=True)
class OrientationTrajectory:
    """A rollout: times ``t`` (M,), quaternions ``q`` (M, 4) [w, x, y, z],
    base-frame angular velocity ``omega`` and acceleration ``domega`` (M, 3)."""

    t: np.ndarray
    q: np.ndarray
    omega: np.ndarray
    domega: np.ndarray

    def error(self, goal: Any) -> np.ndarray:
        """The error trajectory ``2 log(goal * conj(q))`` (M, 3)."""
        from . import quat

        return quat.error(goal, self.q)


@dataclass(frozen=True)
class PositionTrajectory:
    """A rollout: times ``t`` (M,), positions ``y``, velocities ``yd``, accelerations ``ydd`` (M, D)."""

    t: np.ndarray
    y: np.ndarray
    yd: np.ndarray
    ydd: np.ndarray


@dataclass(frozen=True)
class CartesianTrajectory:
    """A rollout of position (``y``, ``yd``, ``ydd``) and orientation (``q``, ``omega``, ``domega``)."""

    t: np.ndarray
    y: np.ndarray
    yd: np.ndarray
    ydd: np.ndarray
    q: np.ndarray
    omega: np.ndarray
    domega: np.ndarray


class _DMPBase:
    """Constructor arguments and modulation settings shared by every DMP."""

    def __init__(self, n_kernels: int, alpha_z: float, beta_z: Optional[float], alpha_x: float, gate: str,
                 stop: Optional[str], stop_gain: float, coupling: Optional[str], coupling_gain: float) -> None:
        self._n_kernels = count("n_kernels", n_kernels)
        alpha_z = positive("alpha_z", alpha_z)
        beta_z = alpha_z / 4.0 if beta_z is None else positive("beta_z", beta_z)
        self._gains = _core.Gains(alpha_z=alpha_z, beta_z=beta_z, alpha_x=positive("alpha_x", alpha_x))
        self._gate = _choice("gate", gate, _GATES)
        self._modulation = self._make_modulation(stop, stop_gain, coupling, coupling_gain)
        self._fitted = False

    @staticmethod
    def _make_modulation(stop: Optional[str], stop_gain: float, coupling: Optional[str], coupling_gain: float) -> Any:
        stop_kind = _choice("stop", stop, _STOPS)
        coupling_kind = _choice("coupling", coupling, _COUPLINGS)
        stop_gain = float(stop_gain) if stop is None else positive("stop_gain", stop_gain)
        coupling_gain = float(coupling_gain) if coupling is None else positive("coupling_gain", coupling_gain)
        return _core.Modulation(stop=stop_kind, stop_gain=stop_gain, coupling=coupling_kind,
                                coupling_gain=coupling_gain)

    def set_modulation(self, stop: Optional[str] = None, stop_gain: float = 0.0, coupling: Optional[str] = None,
                       coupling_gain: float = 0.0) -> None:
        """Chooses the online modulation used by ``step(..., robot state)``.

        ``stop="phase"``: phase stopping, eq. (26), ``stop_gain`` = alpha_px.
        ``stop="tau"``: temporal-scaling adaptation, eq. (27), ``stop_gain`` = alpha_ptau.
        ``coupling="spatial"``: the spatial coupling term of eq. (28),
        ``coupling_gain`` = alpha_pe, pulling the DMP toward the robot.
        """
        self._modulation = self._make_modulation(stop, stop_gain, coupling, coupling_gain)
        self._core.modulation = self._modulation

    @property
    def n_kernels(self) -> int:
        return self._n_kernels

    @property
    def alpha_z(self) -> float:
        return self._gains.alpha_z

    @property
    def beta_z(self) -> float:
        return self._gains.beta_z

    @property
    def alpha_x(self) -> float:
        return self._gains.alpha_x

    @property
    def gate(self) -> str:
        return _name_of(self._gate, _GATES)

    @property
    def stop(self) -> Optional[str]:
        return _name_of(self._modulation.stop, _STOPS)

    @property
    def stop_gain(self) -> float:
        return self._modulation.stop_gain

    @property
    def coupling(self) -> Optional[str]:
        return _name_of(self._modulation.coupling, _COUPLINGS)

    @property
    def coupling_gain(self) -> float:
        return self._modulation.coupling_gain

    @property
    def is_fitted(self) -> bool:
        return self._fitted

    def _require_fitted(self) -> None:
        if not self._fitted:
            raise ValueError("dmp: is not trained: call fit() first (or qdmp.load a saved model)")

    def save(self, path: Any) -> None:
        """Writes the model as versioned JSON (atomically: write, then rename)."""
        from .io import save

        save(self, path)

    @staticmethod
    def _fit_kwargs(regression: str, ridge: float, scaling_atol: float, scaling_rtol: float) -> dict:
        return dict(regression=_choice("regression", regression, _REGRESSIONS), ridge=float(ridge),
                    scaling_atol=float(scaling_atol), scaling_rtol=float(scaling_rtol))


class _SingleModel(_DMPBase):
    """The trained model of a DMP with one transformation system."""

    @property
    def tau(self) -> float:
        """The demo's duration (the trained tau)."""
        self._require_fitted()
        return self._core.model.tau

    @property
    def goal(self) -> np.ndarray:
        """The trained goal (last demo sample)."""
        self._require_fitted()
        return np.array(self._core.model.goal)

    @property
    def weights(self) -> np.ndarray:
        """Forcing-term weights, (n_kernels, components)."""
        self._require_fitted()
        return np.array(self._core.model.weights)

    @property
    def scaled(self) -> np.ndarray:
        """Which components get spatial scaling (bool per component)."""
        self._require_fitted()
        return np.array(self._core.model.scaled, dtype=bool)


class OrientationDMP(_SingleModel):
    """An orientation DMP on unit quaternions [w, x, y, z].

    ``formulation="error"``: the quaternion-error DMP of the paper, eq. (14):
    ``tau dz = -alpha_z (beta_z e_Q + z) + diag(2 log(Qg conj(Q0))) F(x)``,
    ``tau de_Q = z``, output ``Q = exp(-e_Q / 2) * Qg`` (corrected eq. 15) and
    omega from eqs. (16)/(21).
    ``formulation="ude"``: the classic DMP of Ude et al., eq. (8), integrated
    with the exponential map (33).

    Gains default to the paper's case 1 (alpha_z = 60) and critically damped,
    ``beta_z = alpha_z / 4``. ``gate="phase"`` multiplies the linear part by
    ``(1 - x)^2`` (removes the initial acceleration spike of the paper's fig. 4).
    ``stop``/``coupling``: see :meth:`set_modulation`.
    """

    def __init__(self, n_kernels: int = 60, alpha_z: float = 60.0, beta_z: Optional[float] = None,
                 alpha_x: float = DEFAULT_ALPHA_X, formulation: str = "error", *, gate: str = "none",
                 stop: Optional[str] = None, stop_gain: float = 0.0, coupling: Optional[str] = None,
                 coupling_gain: float = 0.0) -> None:
        super().__init__(n_kernels, alpha_z, beta_z, alpha_x, gate, stop, stop_gain, coupling, coupling_gain)
        self._formulation = _choice("formulation", formulation, _FORMULATIONS)
        self._core = _core.OrientationDMP(formulation=self._formulation, n_kernels=self._n_kernels,
                                          gains=self._gains, gate=self._gate)
        self._core.modulation = self._modulation

    @property
    def formulation(self) -> str:
        return _name_of(self._formulation, _FORMULATIONS)

    def fit(self, t: Any, q: Any, omega: Any = None, domega: Any = None, *, regression: str = "lwr",
            ridge: float = 1e-9, scaling_atol: float = 1e-3, scaling_rtol: float = 0.05) -> "OrientationDMP":
        """Learns the forcing term from one demonstration.

        ``t`` (N,) strictly increasing seconds; ``q`` (N, 4) unit quaternions
        [w, x, y, z] (normalised, and made sign-continuous, q_k . q_{k-1} >= 0);
        ``omega``, ``domega`` (N, 3) base-frame angular velocity and
        acceleration, or None: then omega is estimated from the samples (the
        interval rotations ``2 log(q_{k+1} conj(q_k)) / h_k``, combined by
        second-order non-uniform central differences) and domega by
        differentiating omega the same way. ``tau = t[-1] - t[0]``; the
        trained goal is the last sample.

        Training: eq. (12) for Ude, the corrected eq. (23) for the error
        formulation; ``regression="lwr"`` (locally weighted regression, per
        kernel) or ``"ridge"`` (regularised least squares, ``ridge`` = lambda).
        A component whose demo displacement is at most
        ``max(scaling_atol, scaling_rtol * its range)`` gets no spatial
        scaling (docs/conventions.md, "degenerate scaling").
        """
        t_arr = time_vector("t", t)
        q_arr, _ = quaternions("q", q)
        if q_arr.shape[0] != t_arr.shape[0] or np.ndim(q) != 2:
            raise ValueError(f"q: must have shape ({t_arr.shape[0]}, 4) to match t, got shape {np.shape(q)}")
        if (omega is None) != (domega is None):
            raise ValueError("omega: give omega and domega together, or neither")
        w = dw = None
        if omega is not None:
            w, _ = vectors("omega", omega)
            dw, _ = vectors("domega", domega)
            for name, arr in (("omega", w), ("domega", dw)):
                if arr.shape != (t_arr.shape[0], 3):
                    raise ValueError(f"{name}: must have shape ({t_arr.shape[0]}, 3), got shape {arr.shape}")
        self._core.fit(t_arr, q_arr, w, dw, **self._fit_kwargs(regression, ridge, scaling_atol, scaling_rtol))
        self._fitted = True
        return self

    @property
    def q0(self) -> np.ndarray:
        """The trained start orientation (first demo sample)."""
        self._require_fitted()
        return np.array(self._core.model.q0)

    # -- running -----------------------------------------------------------
    def reset(self, q0: Any = None, goal: Any = None, tau: Any = None, *, omega0: Any = None,
              align_goal: bool = True) -> None:
        """Starts an online run (see :meth:`step`). Unset values take the trained ones.

        A given ``goal`` is moved to the trained goal's hemisphere (unless
        ``align_goal=False``) and ``q0`` to the trained start's; a new goal
        scales each error component by ``S_g`` (paper section 3.2), a new tau
        stretches the run in time. ``omega0``: initial angular velocity (rest
        by default).
        """
        self._require_fitted()
        self._core.reset(q0=_optional_quaternion("q0", q0), goal=_optional_quaternion("goal", goal),
                         tau=_optional_positive("tau", tau), omega0=optional_vector("omega0", omega0, 3),
                         align_goal=bool(align_goal))

    def set_goal(self, goal: Any, filter_gain: Optional[float] = None, align: bool = True) -> None:
        """Changes the goal during a run: at once (``filter_gain=None``) or through
        the goal filter of eq. (25), ``omega_g = alpha_g 2 log(Qg_new conj(Qg))``."""
        self._require_fitted()
        g = _optional_quaternion("goal", goal)
        if g is None:
            raise ValueError("goal: is required, got None")
        self._core.set_goal(g, filter_gain=_filter_gain(filter_gain), align=bool(align))

    def step(self, dt: float, q_robot: Any = None, z_c: Any = None, e_c: Any = None) -> Any:
        """Advances the run by ``dt`` and returns the new sample
        (``t, x, tau, q, omega, domega``).

        ``q_robot``: the robot's orientation, used by phase stopping (26),
        tau adaptation (27) and the spatial coupling (28) chosen with
        :meth:`set_modulation`. ``z_c``, ``e_c``: coupling terms of eq. (28)
        added to ``tau dz/dt`` and ``tau de_Q/dt`` (for Ude: to ``tau d eta/dt``
        and ``eta``).
        """
        try:
            return self._core.step(dt, q_robot, z_c, e_c)
        except TypeError:
            positive("dt", dt)
            _optional_quaternion("q_robot", q_robot)
            optional_vector("z_c", z_c, 3)
            optional_vector("e_c", e_c, 3)
            raise

    @property
    def sample(self) -> Any:
        """The current sample of the online run."""
        return self._core.sample

    def rollout(self, dt: float = 1e-3, duration: Optional[float] = None, tau: Optional[float] = None,
                q0: Any = None, goal: Any = None, *, omega0: Any = None, align_goal: bool = True,
                goal_change: Optional[Tuple[float, Any]] = None,
                filter_gain: Optional[float] = None) -> OrientationTrajectory:
        """A whole run in one call, integrated at ``dt`` in C++.

        Runs from t = 0 to ``duration`` (default: the run's tau, i.e. the
        trained one or ``tau``), both ends included. Starts at rest unless
        ``omega0`` is given. ``goal_change=(t_switch, goal)`` switches the goal
        at ``t_switch``, through the filter (25) when ``filter_gain`` is given.
        """
        self._require_fitted()
        switch_time, switch_goal = _goal_change(goal_change)
        t, q, w, dw = self._core.rollout(
            dt=positive("dt", dt), duration=None if duration is None else finite_number("duration", duration),
            q0=_optional_quaternion("q0", q0), goal=_optional_quaternion("goal", goal),
            tau=_optional_positive("tau", tau), omega0=optional_vector("omega0", omega0, 3),
            align_goal=bool(align_goal), switch_time=switch_time,
            switch_goal=_optional_quaternion("goal_change", switch_goal), filter_gain=_filter_gain(filter_gain))
        return OrientationTrajectory(t=t, q=q, omega=w, domega=dw)

    def forcing(self, x: float) -> np.ndarray:
        """The learned forcing term F(x) of eq. (2), (3,)."""
        self._require_fitted()
        return np.array(self._core.forcing(float(x)))


class PositionDMP(_SingleModel):
    """A position DMP, eqs. (1)-(5), in any number of dimensions D on one phase.

    Spatial scaling by ``(g - y0)`` per dimension, with the degenerate-scaling
    policy of :meth:`OrientationDMP.fit`.
    """

    def __init__(self, n_kernels: int = 60, alpha_z: float = 60.0, beta_z: Optional[float] = None,
                 alpha_x: float = DEFAULT_ALPHA_X, *, gate: str = "none", stop: Optional[str] = None,
                 stop_gain: float = 0.0, coupling: Optional[str] = None, coupling_gain: float = 0.0) -> None:
        super().__init__(n_kernels, alpha_z, beta_z, alpha_x, gate, stop, stop_gain, coupling, coupling_gain)
        self._core = _core.PositionDMP(n_kernels=self._n_kernels, gains=self._gains, gate=self._gate)
        self._core.modulation = self._modulation

    def fit(self, t: Any, y: Any, yd: Any = None, ydd: Any = None, *, regression: str = "lwr", ridge: float = 1e-9,
            scaling_atol: float = 1e-3, scaling_rtol: float = 0.05) -> "PositionDMP":
        """Learns eq. (5) from one demo: ``t`` (N,), ``y`` (N, D) or (N,); ``yd``,
        ``ydd`` (N, D) or None to estimate them by second-order differences."""
        t_arr = time_vector("t", t)
        y_arr = real_array("y", y)
        if y_arr.ndim == 1:
            y_arr = y_arr[:, None]
        if y_arr.ndim != 2 or y_arr.shape[0] != t_arr.shape[0] or y_arr.shape[1] < 1:
            raise ValueError(f"y: must have shape ({t_arr.shape[0]}, D) to match t, got shape {np.shape(y)}")
        if (yd is None) != (ydd is None):
            raise ValueError("yd: give yd and ydd together, or neither")
        d1 = d2 = None
        if yd is not None:
            d1, d2 = (self._like(name, value, y_arr.shape) for name, value in (("yd", yd), ("ydd", ydd)))
        self._core.fit(t_arr, y_arr, d1, d2, **self._fit_kwargs(regression, ridge, scaling_atol, scaling_rtol))
        self._fitted = True
        return self

    @staticmethod
    def _like(name: str, value: Any, shape: Tuple[int, ...]) -> np.ndarray:
        arr = real_array(name, value)
        if arr.ndim == 1:
            arr = arr[:, None]
        if arr.shape != shape:
            raise ValueError(f"{name}: must have shape {shape} like y, got shape {np.shape(value)}")
        return arr

    @property
    def dims(self) -> int:
        self._require_fitted()
        return int(self._core.dims)

    @property
    def y0(self) -> np.ndarray:
        """The trained start (first demo sample)."""
        self._require_fitted()
        return np.array(self._core.model.y0)

    def reset(self, y0: Any = None, goal: Any = None, tau: Any = None, *, yd0: Any = None) -> None:
        """Starts an online run; unset values take the trained ones."""
        self._require_fitted()
        d = self.dims
        self._core.reset(y0=optional_vector("y0", y0, d), goal=optional_vector("goal", goal, d),
                         tau=_optional_positive("tau", tau), yd0=optional_vector("yd0", yd0, d))

    def set_goal(self, goal: Any, filter_gain: Optional[float] = None) -> None:
        """Changes the goal during a run, at once or through a first-order filter."""
        self._require_fitted()
        self._core.set_goal(vector("goal", goal, self.dims), filter_gain=_filter_gain(filter_gain))

    def step(self, dt: float, y_robot: Any = None, z_c: Any = None, y_c: Any = None) -> Any:
        """Advances by ``dt``; returns the sample (``t, x, tau, y, yd, ydd``).
        ``y_robot`` drives phase stopping / tau adaptation / spatial coupling;
        ``z_c``, ``y_c`` are the coupling terms of eq. (28)."""
        try:
            return self._core.step(dt, y_robot, z_c, y_c)
        except TypeError:
            positive("dt", dt)
            for name, value in (("y_robot", y_robot), ("z_c", z_c), ("y_c", y_c)):
                optional_vector(name, value, self.dims)
            raise

    @property
    def sample(self) -> Any:
        return self._core.sample

    def rollout(self, dt: float = 1e-3, duration: Optional[float] = None, tau: Optional[float] = None,
                y0: Any = None, goal: Any = None, *, yd0: Any = None, goal_change: Optional[Tuple[float, Any]] = None,
                filter_gain: Optional[float] = None) -> PositionTrajectory:
        """A whole run in one call (see :meth:`OrientationDMP.rollout`)."""
        self._require_fitted()
        d = self.dims
        switch_time, switch_goal = _goal_change(goal_change)
        t, y, yd, ydd = self._core.rollout(
            dt=positive("dt", dt), duration=None if duration is None else finite_number("duration", duration),
            y0=optional_vector("y0", y0, d), goal=optional_vector("goal", goal, d),
            tau=_optional_positive("tau", tau), yd0=optional_vector("yd0", yd0, d), switch_time=switch_time,
            switch_goal=optional_vector("goal_change", switch_goal, d), filter_gain=_filter_gain(filter_gain))
        return PositionTrajectory(t=t, y=y, yd=yd, ydd=ydd)


class CartesianDMP(_DMPBase):
    """Position (D-dimensional) and orientation DMPs sharing one phase.

    The modulation (phase stopping, tau adaptation) uses the squared sum of
    the position and orientation distances between robot and DMP.
    """

    def __init__(self, n_kernels: int = 60, alpha_z: float = 60.0, beta_z: Optional[float] = None,
                 alpha_x: float = DEFAULT_ALPHA_X, formulation: str = "error", *, gate: str = "none",
                 stop: Optional[str] = None, stop_gain: float = 0.0, coupling: Optional[str] = None,
                 coupling_gain: float = 0.0) -> None:
        super().__init__(n_kernels, alpha_z, beta_z, alpha_x, gate, stop, stop_gain, coupling, coupling_gain)
        self._formulation = _choice("formulation", formulation, _FORMULATIONS)
        self._core = _core.CartesianDMP(formulation=self._formulation, n_kernels=self._n_kernels,
                                        gains=self._gains, gate=self._gate)
        self._core.modulation = self._modulation

    @property
    def formulation(self) -> str:
        return _name_of(self._formulation, _FORMULATIONS)

    def fit(self, t: Any, y: Any, q: Any, *, regression: str = "lwr", ridge: float = 1e-9,
            scaling_atol: float = 1e-3, scaling_rtol: float = 0.05) -> "CartesianDMP":
        """Learns both parts from one demo: ``t`` (N,), ``y`` (N, D), ``q`` (N, 4)."""
        t_arr = time_vector("t", t)
        y_arr = real_array("y", y)
        if y_arr.ndim != 2 or y_arr.shape[0] != t_arr.shape[0]:
            raise ValueError(f"y: must have shape ({t_arr.shape[0]}, D) to match t, got shape {np.shape(y)}")
        q_arr, _ = quaternions("q", q)
        if q_arr.shape[0] != t_arr.shape[0] or np.ndim(q) != 2:
            raise ValueError(f"q: must have shape ({t_arr.shape[0]}, 4) to match t, got shape {np.shape(q)}")
        self._core.fit(t_arr, y_arr, q_arr, **self._fit_kwargs(regression, ridge, scaling_atol, scaling_rtol))
        self._fitted = True
        return self

    @property
    def dims(self) -> int:
        self._require_fitted()
        return int(np.size(self._core.position_model.y0))

    @property
    def tau(self) -> float:
        self._require_fitted()
        return self._core.position_model.tau

    def reset(self, y0: Any = None, y_goal: Any = None, q0: Any = None, q_goal: Any = None, tau: Any = None, *,
              align_goal: bool = True) -> None:
        self._require_fitted()
        d = self.dims
        self._core.reset(y0=optional_vector("y0", y0, d), y_goal=optional_vector("y_goal", y_goal, d),
                         q0=_optional_quaternion("q0", q0), q_goal=_optional_quaternion("q_goal", q_goal),
                         tau=_optional_positive("tau", tau), align_goal=bool(align_goal))

    def set_goal(self, y_goal: Any, q_goal: Any, filter_gain: Optional[float] = None, align: bool = True) -> None:
        self._require_fitted()
        g = _optional_quaternion("q_goal", q_goal)
        if g is None:
            raise ValueError("q_goal: is required, got None")
        self._core.set_goal(vector("y_goal", y_goal, self.dims), g, filter_gain=_filter_gain(filter_gain),
                            align=bool(align))

    def step(self, dt: float, y_robot: Any = None, q_robot: Any = None) -> Any:
        """Advances by ``dt``; returns the sample (``t, x, tau, y, yd, ydd, q, omega, domega``)."""
        try:
            return self._core.step(dt, y_robot, q_robot)
        except TypeError:
            positive("dt", dt)
            optional_vector("y_robot", y_robot, self.dims)
            _optional_quaternion("q_robot", q_robot)
            raise

    def rollout(self, dt: float = 1e-3, duration: Optional[float] = None, tau: Optional[float] = None,
                y0: Any = None, y_goal: Any = None, q0: Any = None, q_goal: Any = None, *,
                align_goal: bool = True) -> CartesianTrajectory:
        self._require_fitted()
        d = self.dims
        out = self._core.rollout(
            dt=positive("dt", dt), duration=None if duration is None else finite_number("duration", duration),
            y0=optional_vector("y0", y0, d), y_goal=optional_vector("y_goal", y_goal, d),
            q0=_optional_quaternion("q0", q0), q_goal=_optional_quaternion("q_goal", q_goal),
            tau=_optional_positive("tau", tau), align_goal=bool(align_goal))
        return CartesianTrajectory(*out)
