"""Position, orientation and Cartesian DMPs: a typed, validating layer over the C++ core.

One wrapper serves the three kinds, as one runner does in C++: the kinds
differ only in what they fit, where a run starts, what a goal is and what a
step takes. Names mean the same as in C++: ``model`` is the trained model (its
``tau``, start, ``goal``, ``weights``); ``tau``, ``goal``, ``phase`` and
``sample`` belong to the current run. Equations cited are those of the paper
(Koutras & Doulgeri, "A correct formulation for the orientation dynamic
movement primitives ..."), with the errata of ``docs/errata.md`` applied.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any, Callable, Dict, List, Optional, Tuple

import numpy as np
import numpy.typing as npt

from . import _core
from .shaping import _Cones, _Obstacles, _Shaping
from ._validate import (integer, number, optional_number, optional_vector, poses, positive, quaternion_order, quaternions,
                        real_array, time_vector, vectors)

__all__ = [
    "DEFAULT_ALPHA_X", "OrientationDMP", "PositionDMP", "CartesianDMP",
    "OrientationTrajectory", "PositionTrajectory", "CartesianTrajectory",
]

DEFAULT_ALPHA_X: float = _core.DEFAULT_ALPHA_X  # -ln(0.01): x(tau) = 0.01

FORMULATIONS = {"error": _core.Formulation.ERROR, "ude": _core.Formulation.UDE}
GATES = {"none": _core.LinearGate.NONE, "phase": _core.LinearGate.PHASE}
REGRESSIONS = {"lwr": _core.Regression.LOCALLY_WEIGHTED, "ridge": _core.Regression.RIDGE}
INTEGRATORS = {"rk4": _core.Integrator.RUNGE_KUTTA4, "euler": _core.Integrator.SEMI_IMPLICIT_EULER}
STOPS = {None: _core.Stop.NONE, "phase": _core.Stop.PHASE, "tau": _core.Stop.TAU}
COUPLINGS = {None: _core.Coupling.NONE, "spatial": _core.Coupling.SPATIAL}

# The defaults of fit and of the gains, read from the C++ structs that define them.
_FIT = _core.FitOptions()
_GAINS = _core.Gains()


def choice(name: str, value: Any, table: Dict[Any, Any]) -> Any:
    """``table[value]``, or ValueError naming ``name`` and the choices."""
    key = value.lower() if isinstance(value, str) else value
    if key not in table:
        options = ", ".join(repr(k) for k in table)
        raise ValueError(f"{name}: must be one of {options}, got {value!r}")
    return table[key]


def name_of(value: Any, table: Dict[Any, Any]) -> Any:
    """The key of ``value`` in ``table`` (the inverse of :func:`choice`)."""
    return next(k for k, v in table.items() if v == value)


# The modulation's and the step's defaults, read from C++ (modulation.hpp, integrator.hpp).
_MODULATION = _core.Modulation()
_INTEGRATOR = name_of(_core.DEFAULT_INTEGRATOR, INTEGRATORS)


def _optional_quaternion(name: str, value: Any, order: str = "wxyz") -> Optional[np.ndarray]:
    """One quaternion (4,) [w, x, y, z] from ``value`` in ``order`` or a single scipy ``Rotation``; None stays None."""
    if value is None:
        return None
    q, single = quaternions(name, value, order)
    if not single:
        raise ValueError(f"{name}: must be one quaternion of shape (4,), got {q.shape[0]} of them")
    return q[0]


def _vector3(name: str, value: Any) -> Optional[np.ndarray]:
    return optional_vector(name, value, 3)


def _filter_gain(value: Any) -> float:
    """alpha_g of the goal filter (25): 0 switches at once, > 0 filters (C++ checks its range)."""
    return number("filter_gain", value)


def _switch_time(goal_change: Any, form: str = "a pair (t_switch, goal)") -> Tuple[Optional[float], Tuple[Any, ...]]:
    """``(t_switch, goal parts)`` of a ``goal_change`` tuple of the given form, or ``(None, ())``."""
    if goal_change is None:
        return None, ()
    parts = form.count(",") + 1
    if not isinstance(goal_change, (tuple, list)) or len(goal_change) != parts:
        raise ValueError(f"goal_change: must be {form}")
    return number("goal_change", goal_change[0]), tuple(goal_change[1:])


def _stack(name: str, value: Any, rows: int, width: int, order: str = "wxyz") -> np.ndarray:
    """Samples (rows, width); width 4: quaternions in ``order`` or a scipy ``Rotation`` stack."""
    arr, single = quaternions(name, value, order) if width == 4 else vectors(name, value, width)
    if arr.shape != (rows, width) or single:
        shape = (width,) if single else arr.shape
        raise ValueError(f"{name}: must have shape ({rows}, {width}) to match t, got shape {shape}")
    return arr


def _several(t: Any) -> bool:
    """Whether ``t`` holds several demos: a list or tuple of arrays (not of numbers)."""
    return isinstance(t, (list, tuple)) and len(t) > 0 and all(np.ndim(item) >= 1 for item in t)


def _demos(t: Any, **series: Any) -> Tuple[int, list, Dict[str, list]]:
    """The demos of a fit: ``t`` and each named series as one entry per demo.

    A single demo gives lists of one; several give one entry each, named
    ``demos[i].<name>`` in errors (as the C++ side names them)."""
    if not _several(t):
        return 1, [("t", t)], {name: [(name, value)] for name, value in series.items()}
    ts = list(t)
    n = len(ts)
    if n > _core.MAX_DEMOS:
        raise ValueError(f"t: holds {n} demonstrations, more than {_core.MAX_DEMOS}")
    out: Dict[str, list] = {}
    for name, value in series.items():
        if value is None:
            out[name] = [(name, None)] * n
            continue
        if not isinstance(value, (list, tuple, np.ndarray)) or len(value) != n:
            got = len(value) if isinstance(value, (list, tuple, np.ndarray)) else type(value).__name__
            raise ValueError(f"{name}: with several demos in t, give a list of one array per demo ({n}), got {got}")
        out[name] = [(f"demos[{i}].{name}", item) for i, item in enumerate(value)]
    return n, [(f"demos[{i}].t", item) for i, item in enumerate(ts)], out


def _pose_demos(t: Any, y: Any, q: Any, order: str, time_unit: str) -> Tuple[list, list, list]:
    """The demos of a Cartesian fit as lists of times, positions and quaternions: ``y`` (N, D) with ``q``
    (N, 4), or ``y`` as poses (N, 7) with ``q`` None; lists of arrays for several demos."""
    order = quaternion_order(order)
    _, ts, series = _demos(t, y=y, q=q)
    t_list, y_list, q_list = [], [], []
    for (t_name, t_i), (y_name, y_i), (q_name, q_i) in zip(ts, series["y"], series["q"]):
        t_arr = time_vector(t_name, t_i, time_unit)
        t_list.append(t_arr)
        if q is None:
            name = y_name.replace(".y", ".poses") if y_name.startswith("demos[") else "poses"
            y_arr, q_arr = poses(name, y_i, order)
            if y_arr.shape[0] != t_arr.shape[0]:
                raise ValueError(f"{name}: has {y_arr.shape[0]} rows, t has {t_arr.shape[0]}")
            y_list.append(y_arr)
            q_list.append(q_arr)
            continue
        y_list.append(_rows(y_name, y_i, t_arr.shape[0]))
        q_list.append(_stack(q_name, q_i, t_arr.shape[0], 4, order))
    return t_list, y_list, q_list


def _checked(inputs: List[Tuple[str, Any, Callable[[str, Any], Any]]]) -> List[Any]:
    """Each (name, value, checker) as its checked array; None stays None."""
    return [None if value is None else check(name, value) for name, value, check in inputs]


def _trained_tau(dmp: Any) -> float:
    """The trained tau (the demo's duration), of a single DMP or of a Cartesian one's parts."""
    model = dmp._core.model
    return float(model.position.tau if hasattr(model, "position") else model.tau)


def _continuous_toward(q: np.ndarray, goal: np.ndarray) -> np.ndarray:
    """A recording's quaternions with one sign along the path, ending in the goal's hemisphere (as a fit
    makes them: a recorder's sign flips are not motion)."""
    from . import quat

    q = quat.make_continuous(q)
    return q if q[-1] @ goal >= 0.0 else -q


def _run_times(demo: Any, dmp: Any) -> np.ndarray:
    """A demo's times from 0, stretched to the run's tau."""
    t = time_vector("demo.t", demo.t)
    return (t - t[0]) * (dmp.tau / _trained_tau(dmp))


def _rows(name: str, value: Any, rows: int) -> np.ndarray:
    """Samples (N, D), a 1-D (N,) taken as one column."""
    arr = real_array(name, value)
    if arr.ndim == 1:
        arr = arr[:, None]
    if arr.ndim != 2 or arr.shape[0] != rows or arr.shape[1] < 1:
        raise ValueError(f"{name}: must have shape ({rows}, D) to match t, got shape {np.shape(value)}")
    return arr


@dataclass(frozen=True)
class OrientationTrajectory:
    """A rollout: times ``t`` (M,), quaternions ``q`` (M, 4) [w, x, y, z],
    base-frame angular velocity ``omega`` and acceleration ``domega`` (M, 3)."""

    t: npt.NDArray[np.float64]
    q: npt.NDArray[np.float64]
    omega: npt.NDArray[np.float64]
    domega: npt.NDArray[np.float64]

    def error(self, goal: Any) -> npt.NDArray[np.float64]:
        """The error trajectory ``2 log(goal * conj(q))`` (M, 3)."""
        from . import quat

        return quat.error(goal, self.q)


@dataclass(frozen=True)
class PositionTrajectory:
    """A rollout: times ``t`` (M,), positions ``y``, velocities ``yd``, accelerations ``ydd`` (M, D)."""

    t: npt.NDArray[np.float64]
    y: npt.NDArray[np.float64]
    yd: npt.NDArray[np.float64]
    ydd: npt.NDArray[np.float64]


@dataclass(frozen=True)
class CartesianTrajectory:
    """A rollout of position (``y``, ``yd``, ``ydd``) and orientation (``q``, ``omega``, ``domega``)."""

    t: npt.NDArray[np.float64]
    y: npt.NDArray[np.float64]
    yd: npt.NDArray[np.float64]
    ydd: npt.NDArray[np.float64]
    q: npt.NDArray[np.float64]
    omega: npt.NDArray[np.float64]
    domega: npt.NDArray[np.float64]

    @property
    def poses(self) -> npt.NDArray[np.float64]:
        """The poses ``[y, q]`` (M, D + 4): ``[x, y, z, qw, qx, qy, qz]`` rows for 3-D
        positions, the layout of pytransform3d and of ``CartesianDMP.fit(t, poses)``."""
        return np.hstack([self.y, self.q])


class _DMP:
    """What every DMP kind has; the C++ object behind it is ``self._core``."""

    _trajectory: Any = None

    def __init__(self, core: Any) -> None:
        self._core = core

    @classmethod
    def _from_core(cls, core: Any) -> "_DMP":
        dmp = cls.__new__(cls)
        _DMP.__init__(dmp, core)
        return dmp

    def __copy__(self) -> "_DMP":
        """A DMP of its own: the model, settings and current run copied (not shared)."""
        return type(self)._from_core(self._core.__copy__())

    def __deepcopy__(self, memo: Dict[int, Any]) -> "_DMP":
        return self.__copy__()

    def __reduce__(self) -> Tuple[Any, Tuple[str]]:
        """Pickled as its model file (docs/model-format.md): the model, the
        modulation and the integrator; it unpickles reset, at the start of a run."""
        if not self._core.trained:
            raise ValueError("dmp: is not trained: an untrained DMP has no model file to pickle; call fit() first")
        return _unpickled, (_core.to_json(self._core),)

    @staticmethod
    def _settings(n_kernels: Any, alpha_z: Any, beta_z: Any, alpha_x: Any, gate: Any) -> Tuple[int, Any, Any]:
        beta_z = optional_number("beta_z", beta_z)
        gains = _core.Gains(alpha_z=number("alpha_z", alpha_z), beta_z=beta_z, alpha_x=number("alpha_x", alpha_x))
        return integer("n_kernels", n_kernels), gains, choice("gate", gate, GATES)

    # -- settings ------------------------------------------------------------
    @property
    def n_kernels(self) -> int:
        return int(self._core.n_kernels)

    @property
    def alpha_z(self) -> float:
        return float(self._core.gains.alpha_z)

    @property
    def beta_z(self) -> float:
        return float(self._core.gains.beta_z)

    @property
    def alpha_x(self) -> float:
        return float(self._core.gains.alpha_x)

    @property
    def gate(self) -> str:
        return name_of(self._core.gate, GATES)

    @property
    def stop(self) -> Optional[str]:
        return name_of(self._core.modulation.stop, STOPS)

    @property
    def stop_gain(self) -> float:
        return float(self._core.modulation.stop_gain)

    @property
    def coupling(self) -> Optional[str]:
        return name_of(self._core.modulation.coupling, COUPLINGS)

    @property
    def coupling_gain(self) -> float:
        return float(self._core.modulation.coupling_gain)

    @property
    def integrator(self) -> str:
        """The scheme of ``step`` and ``rollout``: ``"rk4"`` (Runge-Kutta order 4,
        the default; for Ude's formulation in the chart of its own e_Q below
        ``|e_Q| = 3 pi / 2``, in the chart of its error from ``-Qg`` beyond, on
        the group under spatial coupling) or ``"euler"``
        (semi-implicit Euler, order 1)."""
        return name_of(self._core.integrator, INTEGRATORS)

    def set_integrator(self, integrator: str) -> None:
        """Chooses the scheme of ``step`` and ``rollout`` (see :attr:`integrator`)."""
        self._core.integrator = choice("integrator", integrator, INTEGRATORS)

    def set_modulation(self, stop: Optional[str] = None, stop_gain: float = _MODULATION.stop_gain,
                       coupling: Optional[str] = None, coupling_gain: float = _MODULATION.coupling_gain,
                       rotation_weight: Optional[float] = None) -> None:
        """Chooses the online modulation used by ``step(..., robot state)``.

        ``stop="phase"``: phase stopping, eq. (26), ``stop_gain`` = alpha_px.
        ``stop="tau"``: temporal-scaling adaptation, eq. (27), ``stop_gain`` = alpha_ptau.
        ``coupling="spatial"``: the spatial coupling term of eq. (28),
        ``coupling_gain`` = alpha_pe, pulling the DMP toward the robot.
        ``rotation_weight`` (Cartesian DMPs, default 1): the pose distance is
        ``|y_robot - y|^2 + (rotation_weight |2 log(q_robot conj(q))|)^2``.
        All or nothing: a bad value leaves the modulation as it was.
        """
        self._core.modulation = self._modulation(stop, stop_gain, coupling, coupling_gain, rotation_weight)

    def _modulation(self, stop: Optional[str], stop_gain: Any, coupling: Optional[str], coupling_gain: Any,
                    rotation_weight: Any = None) -> Any:
        stop_kind = choice("stop", stop, STOPS)
        coupling_kind = choice("coupling", coupling, COUPLINGS)
        weight = self._core.modulation.rotation_weight if rotation_weight is None else rotation_weight
        return _core.Modulation(stop=stop_kind, stop_gain=number("stop_gain", stop_gain), coupling=coupling_kind,
                                coupling_gain=number("coupling_gain", coupling_gain),
                                rotation_weight=number("rotation_weight", weight))

    # -- the trained model -------------------------------------------------
    @property
    def is_fitted(self) -> bool:
        return bool(self._core.trained)

    def _require_fitted(self) -> None:
        if not self._core.trained:
            raise ValueError("dmp: is not trained: call fit() first (or qdmp.load a saved model)")

    @property
    def model(self) -> Any:
        """The trained model (a copy): ``tau``, the start (``q0``/``y0``),
        ``goal``, ``weights`` (n_kernels, components), ``scaled``, ``gains``;
        a Cartesian model has ``.position`` and ``.orientation``."""
        self._require_fitted()
        return self._core.model

    @staticmethod
    def _fit_options(regression: str, ridge: float, scaling_atol: float, scaling_rtol: float,
                     ude_max_amplification: float = _FIT.ude_max_amplification,
                     ude_max_deviation: float = _FIT.ude_max_deviation) -> Any:
        return _core.FitOptions(regression=choice("regression", regression, REGRESSIONS),
                                ridge=number("ridge", ridge), scaling_atol=number("scaling_atol", scaling_atol),
                                scaling_rtol=number("scaling_rtol", scaling_rtol),
                                ude_max_amplification=number("ude_max_amplification", ude_max_amplification),
                                ude_max_deviation=number("ude_max_deviation", ude_max_deviation))

    def save(self, path: Any) -> None:
        """Writes the model as versioned JSON (docs/model-format.md, Writing): a
        regular or new file is replaced atomically, keeping its permissions, a
        symlink written through, a terminal or pipe written in place; anything
        else (a device, a directory, a write-protected file) is refused, OSError."""
        self._require_fitted()
        _core.save_model(self._core, os.fspath(path))

    # -- the current run ---------------------------------------------------
    @property
    def tau(self) -> float:
        """The current run's nominal tau, its duration in seconds: the trained one (the demo's) after ``fit``,
        or what ``reset``/``rollout`` set (tau adaptation changes ``sample.tau``)."""
        self._require_fitted()
        return float(self._core.tau)

    @property
    def phase(self) -> float:
        """The current run's phase x."""
        self._require_fitted()
        return float(self._core.phase)

    @property
    def sample(self) -> Any:
        """The current sample of the run (a copy: it does not change with later steps)."""
        self._require_fitted()
        return self._core.sample

    def _step_slow(self, dt: Any, *inputs: Tuple[str, Any, Callable[[str, Any], Any]]) -> Any:
        """After a TypeError of the binding's fast path: each input converted
        (lists, scipy Rotations) or a ValueError naming the bad one; then the step.
        ``inputs`` are (name, value, checker), in the order the core takes them."""
        self._require_fitted()
        return self._core.step(number("dt", dt), *_checked(list(inputs)))

    def _run_tau(self, tau: Any, time_scale: Any) -> Optional[float]:
        """The run's tau: ``tau``, its duration in seconds, or ``time_scale`` times the trained one
        (2: twice as slow); None for the trained tau."""
        return self._run_time("tau", "the run's duration, s", tau, time_scale, lambda: _trained_tau(self))

    def _run_time(self, name: str, what: str, value: Any, time_scale: Any, trained: Callable[[], float]) -> Optional[float]:
        """``value`` (seconds), or ``time_scale`` times ``trained()``; None for the trained one."""
        value = optional_number(name, value)
        scale = None if time_scale is None else positive("time_scale", time_scale)
        if scale is None:
            return value
        if value is not None:
            raise ValueError(f"time_scale: give {name} ({what}) or time_scale (a factor of the trained one), not "
                             f"both: got {name}={value:g}, time_scale={scale:g}")
        self._require_fitted()
        return scale * trained()

    def _rollout(self, dt: Any, duration: Any, switch_time: Optional[float], **start: Any) -> Any:
        self._require_fitted()
        out = self._core.rollout(dt=number("dt", dt), duration=optional_number("duration", duration),
                                 switch_time=switch_time, **start)
        return self._trajectory(*out)

    def __repr__(self) -> str:
        parts = [f"n_kernels={self.n_kernels}", f"alpha_z={self.alpha_z:g}", f"beta_z={self.beta_z:g}"]
        if hasattr(self._core, "formulation"):
            parts.append(f"formulation={name_of(self._core.formulation, FORMULATIONS)!r}")
        if self.gate != "none":
            parts.append(f"gate={self.gate!r}")
        if self.stop is not None:
            parts.append(f"stop={self.stop!r}, stop_gain={self.stop_gain:g}")
        if self.coupling is not None:
            parts.append(f"coupling={self.coupling!r}, coupling_gain={self.coupling_gain:g}")
        state = f"trained, tau={self._core.tau:g}" if self._core.trained else "untrained"
        return f"{type(self).__name__}({', '.join(parts)}) <{state}>"


class _Positions:
    """The position part's dimension and the check of a position-sized vector."""

    _core: Any
    _require_fitted: Any

    @property
    def dims(self) -> int:
        self._require_fitted()
        return int(self._core.dims)

    def _vector(self, name: str, value: Any) -> Optional[np.ndarray]:
        return optional_vector(name, value, self.dims)


class _OrientationStep(_DMP):
    """``step`` of the kinds driven by an orientation input (discrete and rhythmic)."""

    def step(self, dt: float, q_robot: Any = None, z_c: Any = None, e_c: Any = None) -> _core.OrientationSample:
        """Advances the run by ``dt`` and returns the new sample
        (``t, x, tau, q, omega, domega``; a rhythmic DMP's ``x`` is its phase angle).

        ``q_robot``: the robot's orientation ([w, x, y, z] or a scipy ``Rotation``), used by phase stopping (26),
        tau adaptation (27) and the spatial coupling (28) chosen with
        :meth:`set_modulation`. ``z_c``, ``e_c``: coupling terms of eq. (28)
        added to ``tau dz/dt`` and ``tau de_Q/dt`` (for Ude: to ``tau d eta/dt``
        and ``eta``).
        """
        try:  # the fast path converts nothing (a bool is an int to the binding); the core checks values and state
            if type(dt) is bool:
                raise TypeError
            return self._core.step(dt, q_robot, z_c, e_c)
        except TypeError:
            return self._step_slow(dt, ("q_robot", q_robot, _optional_quaternion), ("z_c", z_c, _vector3),
                                   ("e_c", e_c, _vector3))


class _PositionStep(_Positions, _DMP):
    """``step`` of the kinds driven by a position input (discrete and rhythmic)."""

    def step(self, dt: float, y_robot: Any = None, z_c: Any = None, y_c: Any = None) -> _core.PositionSample:
        """Advances by ``dt``; returns the sample (``t, x, tau, y, yd, ydd``; a rhythmic DMP's ``x`` is its
        phase angle).
        ``y_robot`` drives phase stopping / tau adaptation / spatial coupling;
        ``z_c``, ``y_c`` are the coupling terms of eq. (28)."""
        try:  # the fast path converts nothing (a bool is an int to the binding); the core checks values and state
            if type(dt) is bool:
                raise TypeError
            return self._core.step(dt, y_robot, z_c, y_c)
        except TypeError:
            return self._step_slow(dt, ("y_robot", y_robot, self._vector), ("z_c", z_c, self._vector),
                                   ("y_c", y_c, self._vector))


class _CartesianStep(_Positions, _DMP):
    """``step`` of the kinds driven by a pose input (discrete and rhythmic)."""

    def step(self, dt: float, y_robot: Any = None, q_robot: Any = None, *, z_c_position: Any = None,
             y_c: Any = None, z_c_orientation: Any = None, e_c: Any = None) -> _core.CartesianSample:
        """Advances by ``dt``; returns the sample (``t, x, tau, y, yd, ydd, q, omega, domega``; a rhythmic
        DMP's ``x`` is its phase angle).

        ``y_robot``, ``q_robot``: the measured pose, for phase stopping, tau
        adaptation and spatial coupling (the pose distance of the class doc).
        Coupling terms of eq. (28): ``z_c_position``, ``y_c`` for the position
        part, ``z_c_orientation``, ``e_c`` for the orientation part.
        """
        try:  # the fast path converts nothing (a bool is an int to the binding); the core checks values and state
            if type(dt) is bool:
                raise TypeError
            return self._core.step(dt, y_robot, q_robot, z_c_position, y_c, z_c_orientation, e_c)
        except TypeError:
            return self._step_slow(dt, ("y_robot", y_robot, self._vector), ("q_robot", q_robot, _optional_quaternion),
                                   ("z_c_position", z_c_position, self._vector), ("y_c", y_c, self._vector),
                                   ("z_c_orientation", z_c_orientation, _vector3), ("e_c", e_c, _vector3))


class OrientationDMP(_Shaping, _Cones, _OrientationStep):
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

    _trajectory = OrientationTrajectory

    def __init__(self, n_kernels: int = _core.DEFAULT_KERNELS, alpha_z: float = _GAINS.alpha_z, beta_z: Optional[float] = None,
                 alpha_x: float = DEFAULT_ALPHA_X, formulation: str = "error", *, gate: str = "none",
                 stop: Optional[str] = None, stop_gain: float = _MODULATION.stop_gain, coupling: Optional[str] = None,
                 coupling_gain: float = _MODULATION.coupling_gain, integrator: str = _INTEGRATOR) -> None:
        n, gains, gate_kind = self._settings(n_kernels, alpha_z, beta_z, alpha_x, gate)
        super().__init__(_core.OrientationDMP(n_kernels=n, gains=gains,
                                              formulation=choice("formulation", formulation, FORMULATIONS),
                                              gate=gate_kind))
        self.set_modulation(stop, stop_gain, coupling, coupling_gain)
        self.set_integrator(integrator)

    @property
    def formulation(self) -> str:
        return name_of(self._core.formulation, FORMULATIONS)

    def fit(self, t: Any, q: Any, omega: Any = None, domega: Any = None, *,
            regression: str = name_of(_FIT.regression, REGRESSIONS), ridge: float = _FIT.ridge,
            scaling_atol: float = _FIT.scaling_atol, scaling_rtol: float = _FIT.scaling_rtol,
            ude_max_amplification: float = _FIT.ude_max_amplification,
            ude_max_deviation: float = _FIT.ude_max_deviation, order: str = "wxyz",
            time_unit: str = "s") -> "OrientationDMP":
        """Learns the forcing term from one demonstration or several; then ``reset()``.

        Several demos: ``t``, ``q`` (and ``omega``, ``domega``) as lists with
        one array per demo (``fit([t1, t2], [q1, q2])``); their starts, goals
        and durations may differ. One forcing term is fitted to all, each
        demo in its own normalised space (its duration as tau, its start
        error as the spatial scale); the model's start, goal, duration and
        initial velocity are the first demo's. Errors name the demo:
        ``demos[2].q: ...``.

        ``t`` (N,) strictly increasing times in ``time_unit`` (``"s"``, the
        default, ``"ms"``, ``"us"`` or ``"ns"``; velocities given stay per
        second); ``q`` (N, 4) unit quaternions
        [w, x, y, z] (``order="xyzw"``: scipy's order [x, y, z, w]) or a
        scipy ``Rotation`` of N rotations (normalised, and made
        sign-continuous, q_k . q_{k-1} >= 0);
        ``omega``, ``domega`` (N, 3) base-frame angular velocity and
        acceleration, or None: then omega is estimated from the samples (the
        interval rotations ``2 log(q_{k+1} conj(q_k)) / h_k``, combined by
        second-order non-uniform central differences) and domega by
        differentiating omega the same way. ``tau = t[-1] - t[0]``; the
        trained goal is the last sample.

        Motions that turn a full turn or more relative to the goal (screwing,
        valve turning) are followed by the error formulation: e_Q is
        unwrapped past 2 pi along the demo and ``model.e0`` keeps the
        start's whole turns, which a new goal keeps too. A screw recorded by
        hand, whose axis wobbles, keeps its turns in its path rather than in
        e0 (``model.path_turn``, ``model.turns_in_path``): a new start or goal
        then runs the demo's own e_Q path about a goal that sweeps to the new
        one (the demo's whole turns and the goal's rotation). Ude's formulation
        cannot follow them and refuses such a demo (docs/conventions.md).
        Nor can it follow a demo whose |e_Q| stays large for long: (8) is
        unstable across its own path above about 2.53 rad (default gains),
        and a demo along which it would amplify a deviation more than
        ``ude_max_amplification``-fold (default 50) is refused too, and so is
        one that the model's own run from the demo's start to its goal leaves
        by more than ``ude_max_deviation`` rad (default 0.5: the recording's
        noise grown along the path; ``float("inf")``: no check;
        docs/conventions.md).

        Training: eq. (12) for Ude, the corrected eq. (23) for the error
        formulation; ``regression="ridge"`` (the default: regularised least
        squares over all kernels, ``ridge`` = lambda) or ``"lwr"`` (locally
        weighted regression, per kernel, the paper's method; less accurate at
        equal kernel count, bench/README.md).
        A component whose demo displacement is at most
        ``max(scaling_atol, scaling_rtol * its range)`` gets no spatial
        scaling (docs/conventions.md, "degenerate scaling"). All or nothing:
        a fit that fails leaves the DMP as it was.
        """
        if (omega is None) != (domega is None):
            raise ValueError("omega: give omega and domega together, or neither")
        order = quaternion_order(order)
        _, ts, series = _demos(t, q=q, omega=omega, domega=domega)
        t_list, q_list, w_list, dw_list = [], [], [], []
        for (t_name, t_i), (q_name, q_i), (w_name, w_i), (dw_name, dw_i) in zip(
                ts, series["q"], series["omega"], series["domega"]):
            t_arr = time_vector(t_name, t_i, time_unit)
            n = t_arr.shape[0]
            t_list.append(t_arr)
            q_list.append(_stack(q_name, q_i, n, 4, order))
            if omega is not None:
                w_list.append(_stack(w_name, w_i, n, 3))
                dw_list.append(_stack(dw_name, dw_i, n, 3))
        self._core.fit(t_list, q_list, w_list if omega is not None else None, dw_list if omega is not None else None,
                       self._fit_options(regression, ridge, scaling_atol, scaling_rtol, ude_max_amplification,
                                         ude_max_deviation))
        return self

    @property
    def goal(self) -> np.ndarray:
        """The current run's goal (moving under the goal filter); the trained one is ``model.goal``."""
        self._require_fitted()
        return np.array(self._core.goal)

    def reset(self, q0: Any = None, goal: Any = None, tau: Any = None, *, time_scale: Any = None, omega0: Any = None,
              align_goal: bool = True, demo_velocity: bool = False, order: str = "wxyz") -> None:
        """Starts an online run (see :meth:`step`). Unset values take the trained ones.

        A given ``goal`` is reached by the turn nearest the demo's, with the
        demo's own whole turns and never an extra one: a goal at the start
        does not move, one less than 45 deg behind it turns back (either
        sign of ``goal`` gives the same run; ``align_goal=False`` keeps its
        sign as given; docs/conventions.md), ``q0`` is moved to the trained start's
        hemisphere, and ``set_goal`` moves a goal to the hemisphere of the
        run's; a new goal scales each error
        component by ``S_g`` (paper section 3.2). Time: ``tau`` is the
        run's duration in seconds (the trained one is the demo's,
        ``model.tau``); ``time_scale`` sets it relative to that instead
        (``time_scale=2``: twice as slow, whatever the demo's length); give
        one of them. ``omega0``: initial angular velocity (rest by default);
        ``demo_velocity=True`` starts with the demo's own (``model.omega0``),
        scaled by ``S_g`` for a new goal and by ``model.tau / tau`` in time:
        a demo recorded while already moving is then followed from its start.
        ``q0``, ``goal``: [w, x, y, z], [x, y, z, w] with ``order="xyzw"``, or scipy ``Rotation``s.
        """
        self._require_fitted()
        order = quaternion_order(order)
        self._core.reset(q0=_optional_quaternion("q0", q0, order), goal=_optional_quaternion("goal", goal, order),
                         omega0=optional_vector("omega0", omega0, 3), tau=self._run_tau(tau, time_scale),
                         align_goal=bool(align_goal), demo_velocity=bool(demo_velocity))

    def set_goal(self, goal: Any, filter_gain: float = 0.0, *, order: str = "wxyz") -> None:
        """Changes the goal during a run: at once (``filter_gain=0``) or through
        the goal filter of eq. (25), ``omega_g = alpha_g 2 log(Qg_new conj(Qg))``
        with ``alpha_g = filter_gain``. ``goal``: as in :meth:`reset`."""
        self._require_fitted()
        g = _optional_quaternion("goal", goal, quaternion_order(order))
        if g is None:
            raise ValueError("goal: is required, got None")
        self._core.set_goal(g, filter_gain=_filter_gain(filter_gain))

    def rollout(self, dt: float = _core.CONTROL_PERIOD, duration: Optional[float] = None, tau: Optional[float] = None,
                q0: Any = None, goal: Any = None, *, time_scale: Any = None, omega0: Any = None,
                align_goal: bool = True, demo_velocity: bool = False, goal_change: Optional[Tuple[float, Any]] = None,
                filter_gain: float = 0.0, order: str = "wxyz", cones: Any = None,
                via_points: Any = None) -> OrientationTrajectory:
        """A whole run in one call, integrated at ``dt`` in C++.

        Runs from t = 0 to ``duration`` (default: the run's tau, i.e. the
        trained one, ``tau`` in seconds, or ``time_scale`` times the trained
        one; see :meth:`reset`), both ends included. Starts at rest unless
        ``omega0`` is given or ``demo_velocity=True`` (see :meth:`reset`). ``goal_change=(t_switch, goal)`` switches the goal
        at t_switch exactly (the step across it is split there; at a sample's time, right after that
        sample), through the filter (25)
        when ``filter_gain > 0``. Quaternions: as in :meth:`reset`. ``cones``, ``via_points``: for this
        rollout only, instead of the DMP's own (:meth:`set_cones`, :meth:`set_via_points`).
        """
        order = quaternion_order(order)
        switch_time, parts = _switch_time(goal_change)
        return self._shaped(None, cones, via_points, lambda: self._rollout(
                             dt, duration, switch_time, q0=_optional_quaternion("q0", q0, order),
                             goal=_optional_quaternion("goal", goal, order),
                             omega0=optional_vector("omega0", omega0, 3),
                             tau=self._run_tau(tau, time_scale), align_goal=bool(align_goal),
                             demo_velocity=bool(demo_velocity),
                             switch_goal=_optional_quaternion("goal_change", parts[0] if parts else None, order),
                             filter_gain=_filter_gain(filter_gain)), order)

    def goal_scale(self, goal: Any, *, order: str = "wxyz") -> np.ndarray:
        """S_g of the paper (section 2) for a run from the trained start to ``goal``:
        per component ``e'_0,k / e_0,k``; where the degenerate-scaling policy
        leaves the component unscaled, 1 for a motion at least as large as the
        demo's and the ratio of their sizes below that (docs/conventions.md), (3,)."""
        self._require_fitted()
        g = _optional_quaternion("goal", goal, quaternion_order(order))
        if g is None:
            raise ValueError("goal: is required, got None")
        return np.array(self._core.goal_scale(g))

    def scaled_demo(self, demo: Any) -> Any:
        """``demo`` as the current run should reproduce it (for a run from the trained start): its times from
        0 stretched by ``tau / model.tau``, its error to the trained goal scaled by S_g for the run's goal,
        ``q_ref = exp(-S_g e_d / 2) * goal`` (section 2), as qdmp reproduce compares a run. A ``qdmp.data.Demo``."""
        from . import quat
        from .data import Demo

        self._require_fitted()
        q = _continuous_toward(_stack("demo.q", demo.q, len(demo.t), 4), self.model.goal)
        e = quat.error(self.model.goal, q) * self.goal_scale(self.goal)
        return Demo(t=_run_times(demo, self), q=quat.from_error(self.goal, e))

    def forcing(self, x: float) -> np.ndarray:
        """The learned forcing term F(x) of eq. (2), (3,)."""
        self._require_fitted()
        return np.array(self._core.forcing(float(x)))


class PositionDMP(_Shaping, _Obstacles, _PositionStep):
    """A position DMP, eqs. (1)-(5), in any number of dimensions D on one phase.

    Spatial scaling by ``(g - y0)`` per dimension, with the degenerate-scaling
    policy of :meth:`OrientationDMP.fit`.
    """

    _trajectory = PositionTrajectory

    def __init__(self, n_kernels: int = _core.DEFAULT_KERNELS, alpha_z: float = _GAINS.alpha_z, beta_z: Optional[float] = None,
                 alpha_x: float = DEFAULT_ALPHA_X, *, gate: str = "none", stop: Optional[str] = None,
                 stop_gain: float = _MODULATION.stop_gain, coupling: Optional[str] = None,
                 coupling_gain: float = _MODULATION.coupling_gain, integrator: str = _INTEGRATOR) -> None:
        n, gains, gate_kind = self._settings(n_kernels, alpha_z, beta_z, alpha_x, gate)
        super().__init__(_core.PositionDMP(n_kernels=n, gains=gains, gate=gate_kind))
        self.set_modulation(stop, stop_gain, coupling, coupling_gain)
        self.set_integrator(integrator)

    def fit(self, t: Any, y: Any, yd: Any = None, ydd: Any = None, *,
            regression: str = name_of(_FIT.regression, REGRESSIONS), ridge: float = _FIT.ridge,
            scaling_atol: float = _FIT.scaling_atol, scaling_rtol: float = _FIT.scaling_rtol, time_unit: str = "s") -> "PositionDMP":
        """Learns eq. (5) from one demo or several: ``t`` (N,), ``y`` (N, D) or
        (N,); ``yd``, ``ydd`` like ``y`` or None to estimate them by
        second-order differences. Several demos, options: as
        :meth:`OrientationDMP.fit` (the displacement g - y0 of each demo is its
        spatial scale)."""
        if (yd is None) != (ydd is None):
            raise ValueError("yd: give yd and ydd together, or neither")
        _, ts, series = _demos(t, y=y, yd=yd, ydd=ydd)
        t_list, y_list, d1_list, d2_list = [], [], [], []
        for (t_name, t_i), (y_name, y_i), (d1_name, d1_i), (d2_name, d2_i) in zip(
                ts, series["y"], series["yd"], series["ydd"]):
            t_arr = time_vector(t_name, t_i, time_unit)
            y_arr = _rows(y_name, y_i, t_arr.shape[0])
            t_list.append(t_arr)
            y_list.append(y_arr)
            if yd is not None:
                d1_list.append(self._like(d1_name, d1_i, y_arr.shape))
                d2_list.append(self._like(d2_name, d2_i, y_arr.shape))
        self._core.fit(t_list, y_list, d1_list if yd is not None else None, d2_list if yd is not None else None,
                       self._fit_options(regression, ridge, scaling_atol, scaling_rtol))
        return self

    @staticmethod
    def _like(name: str, value: Any, shape: Tuple[int, ...]) -> np.ndarray:
        arr = _rows(name, value, shape[0])
        if arr.shape != shape:
            raise ValueError(f"{name}: must have shape {shape} like y, got shape {np.shape(value)}")
        return arr

    @property
    def goal(self) -> np.ndarray:
        """The current run's goal (moving under the goal filter); the trained one is ``model.goal``."""
        self._require_fitted()
        return np.array(self._core.goal)

    def reset(self, y0: Any = None, goal: Any = None, tau: Any = None, *, time_scale: Any = None, yd0: Any = None,
              demo_velocity: bool = False) -> None:
        """Starts an online run; unset values take the trained ones (``yd0``: rest;
        ``demo_velocity=True``: the demo's own, scaled as in :meth:`OrientationDMP.reset`)."""
        self._require_fitted()
        self._core.reset(y0=self._vector("y0", y0), goal=self._vector("goal", goal), yd0=self._vector("yd0", yd0),
                         tau=self._run_tau(tau, time_scale), demo_velocity=bool(demo_velocity))

    def goal_scale(self, goal: Any) -> np.ndarray:
        """S_g for a run from the trained start to ``goal``: per component ``(g' - y0) / (g - y0)``; where the
        degenerate-scaling policy leaves a component unscaled, 1 for a motion at least as large as the demo's
        and the ratio of their sizes below that (docs/conventions.md), (D,)."""
        self._require_fitted()
        g = self._vector("goal", goal)
        if g is None:
            raise ValueError("goal: is required, got None")
        return np.array(self._core.goal_scale(g))

    def scaled_demo(self, demo: Any) -> Any:
        """``demo`` as the current run should reproduce it (for a run from the trained start): times from 0
        stretched by ``tau / model.tau``, ``y_ref = y0 + S_g (y_d - y0)``. A ``qdmp.data.Demo`` (its ``q``: None)."""
        from .data import Demo

        self._require_fitted()
        t = _run_times(demo, self)
        y = _rows("demo.y", demo.y, len(t))
        y0 = np.asarray(self.model.y0)
        return Demo(t=t, q=None, y=y0 + (y - y0) * self.goal_scale(self.goal))

    def set_goal(self, goal: Any, filter_gain: float = 0.0) -> None:
        """Changes the goal during a run: at once (``filter_gain=0``) or through
        a first-order filter of gain ``filter_gain``."""
        self._require_fitted()
        g = self._vector("goal", goal)
        if g is None:
            raise ValueError("goal: is required, got None")
        self._core.set_goal(g, filter_gain=_filter_gain(filter_gain))

    def rollout(self, dt: float = _core.CONTROL_PERIOD, duration: Optional[float] = None, tau: Optional[float] = None,
                y0: Any = None, goal: Any = None, *, time_scale: Any = None, yd0: Any = None, demo_velocity: bool = False,
                goal_change: Optional[Tuple[float, Any]] = None, filter_gain: float = 0.0, obstacles: Any = None,
                via_points: Any = None) -> PositionTrajectory:
        """A whole run in one call (see :meth:`OrientationDMP.rollout`). ``obstacles``, ``via_points``:
        for this rollout only, instead of the DMP's own (:meth:`set_obstacles`, :meth:`set_via_points`)."""
        self._require_fitted()
        switch_time, parts = _switch_time(goal_change)
        return self._shaped(obstacles, None, via_points, lambda: self._rollout(
                             dt, duration, switch_time, y0=self._vector("y0", y0), goal=self._vector("goal", goal),
                             yd0=self._vector("yd0", yd0), tau=self._run_tau(tau, time_scale),
                             demo_velocity=bool(demo_velocity),
                             switch_goal=self._vector("goal_change", parts[0] if parts else None),
                             filter_gain=_filter_gain(filter_gain)))


class CartesianDMP(_Shaping, _Obstacles, _Cones, _CartesianStep):
    """Position (D-dimensional) and orientation DMPs sharing one phase.

    Every capability of the single DMPs, for both parts at once: new goals,
    goal switches with the filter (25), initial velocities, coupling terms,
    and phase stopping / tau adaptation / spatial coupling driven by the pose
    distance ``|y_robot - y|^2 + (rotation_weight |2 log(q_robot conj(q))|)^2``
    (``rotation_weight`` in length per radian, default 1; see :meth:`set_modulation`).
    """

    _trajectory = CartesianTrajectory

    def __init__(self, n_kernels: int = _core.DEFAULT_KERNELS, alpha_z: float = _GAINS.alpha_z, beta_z: Optional[float] = None,
                 alpha_x: float = DEFAULT_ALPHA_X, formulation: str = "error", *, gate: str = "none",
                 stop: Optional[str] = None, stop_gain: float = _MODULATION.stop_gain, coupling: Optional[str] = None,
                 coupling_gain: float = _MODULATION.coupling_gain,
                 rotation_weight: float = _MODULATION.rotation_weight, integrator: str = _INTEGRATOR) -> None:
        n, gains, gate_kind = self._settings(n_kernels, alpha_z, beta_z, alpha_x, gate)
        super().__init__(_core.CartesianDMP(n_kernels=n, gains=gains,
                                            formulation=choice("formulation", formulation, FORMULATIONS),
                                            gate=gate_kind))
        self.set_modulation(stop, stop_gain, coupling, coupling_gain, rotation_weight)
        self.set_integrator(integrator)

    @property
    def formulation(self) -> str:
        return name_of(self._core.formulation, FORMULATIONS)

    @property
    def rotation_weight(self) -> float:
        return float(self._core.modulation.rotation_weight)

    def fit(self, t: Any, y: Any, q: Any = None, *, regression: str = name_of(_FIT.regression, REGRESSIONS),
            ridge: float = _FIT.ridge, scaling_atol: float = _FIT.scaling_atol,
            scaling_rtol: float = _FIT.scaling_rtol, ude_max_amplification: float = _FIT.ude_max_amplification,
            ude_max_deviation: float = _FIT.ude_max_deviation, order: str = "wxyz",
            time_unit: str = "s") -> "CartesianDMP":
        """Learns both parts from one demo or several: ``t`` (N,), ``y`` (N, D),
        ``q`` (N, 4) (or a scipy ``Rotation``; ``order`` as in
        :meth:`OrientationDMP.fit`); or ``fit(t, poses)`` with ``q`` left out
        and ``poses`` (N, 7) ``[x, y, z, qw, qx, qy, qz]`` (pytransform3d's
        layout; ``[x, y, z, qx, qy, qz, qw]`` with ``order="xyzw"``).
        Several demos: lists with one array per demo. Both parts are fitted
        before either is kept. Options: as :meth:`OrientationDMP.fit`."""
        self._core.fit(*_pose_demos(t, y, q, order, time_unit),
                       self._fit_options(regression, ridge, scaling_atol, scaling_rtol, ude_max_amplification,
                                         ude_max_deviation))
        return self

    @property
    def y_goal(self) -> np.ndarray:
        """The current run's position goal; the trained one is ``model.position.goal``."""
        self._require_fitted()
        return np.array(self._core.y_goal)

    @property
    def q_goal(self) -> np.ndarray:
        """The current run's orientation goal; the trained one is ``model.orientation.goal``."""
        self._require_fitted()
        return np.array(self._core.q_goal)

    def reset(self, y0: Any = None, y_goal: Any = None, q0: Any = None, q_goal: Any = None, tau: Any = None, *,
              time_scale: Any = None, yd0: Any = None, omega0: Any = None, align_goal: bool = True, demo_velocity: bool = False,
              order: str = "wxyz") -> None:
        """Starts an online run; unset values take the trained ones (see the single DMPs' ``reset``)."""
        self._require_fitted()
        order = quaternion_order(order)
        self._core.reset(y0=self._vector("y0", y0), y_goal=self._vector("y_goal", y_goal),
                         yd0=self._vector("yd0", yd0), q0=_optional_quaternion("q0", q0, order),
                         q_goal=_optional_quaternion("q_goal", q_goal, order),
                         omega0=optional_vector("omega0", omega0, 3),
                         tau=self._run_tau(tau, time_scale), align_goal=bool(align_goal),
                         demo_velocity=bool(demo_velocity))

    def goal_scale(self, y_goal: Any, q_goal: Any, *, order: str = "wxyz") -> Tuple[np.ndarray, np.ndarray]:
        """S_g of each part for a run from the trained start to ``(y_goal, q_goal)``: ``(S_y (D,), S_q (3,))``,
        as :meth:`PositionDMP.goal_scale` and :meth:`OrientationDMP.goal_scale`."""
        self._require_fitted()
        y = self._vector("y_goal", y_goal)
        q = _optional_quaternion("q_goal", q_goal, quaternion_order(order))
        if y is None or q is None:
            raise ValueError("y_goal: y_goal and q_goal are both required")
        s_y, s_q = self._core.goal_scale(y, q)
        return np.array(s_y), np.array(s_q)

    def scaled_demo(self, demo: Any) -> Any:
        """``demo`` as the current run should reproduce it: both parts as in
        :meth:`PositionDMP.scaled_demo` and :meth:`OrientationDMP.scaled_demo`."""
        from . import quat
        from .data import Demo

        self._require_fitted()
        t = _run_times(demo, self)
        y = _rows("demo.y", demo.y, len(t))
        q = _continuous_toward(_stack("demo.q", demo.q, len(t), 4), self.model.orientation.goal)
        s_y, s_q = self.goal_scale(self.y_goal, self.q_goal)
        y0 = np.asarray(self.model.position.y0)
        e = quat.error(self.model.orientation.goal, q) * s_q
        return Demo(t=t, q=quat.from_error(self.q_goal, e), y=y0 + (y - y0) * s_y)

    def set_goal(self, y_goal: Any = None, q_goal: Any = None, filter_gain: float = 0.0, *,
                 order: str = "wxyz") -> None:
        """Changes the position goal, the orientation goal or both during a run:
        at once (``filter_gain=0``) or through the goal filter (25)."""
        self._require_fitted()
        if y_goal is None and q_goal is None:
            raise ValueError("y_goal: give y_goal, q_goal or both")
        self._core.set_goal(y_goal=self._vector("y_goal", y_goal),
                            q_goal=_optional_quaternion("q_goal", q_goal, quaternion_order(order)),
                            filter_gain=_filter_gain(filter_gain))

    def rollout(self, dt: float = _core.CONTROL_PERIOD, duration: Optional[float] = None, tau: Optional[float] = None,
                y0: Any = None, y_goal: Any = None, q0: Any = None, q_goal: Any = None, *,
                time_scale: Any = None, yd0: Any = None, omega0: Any = None, align_goal: bool = True, demo_velocity: bool = False,
                goal_change: Optional[Tuple[float, Any, Any]] = None, filter_gain: float = 0.0,
                order: str = "wxyz", obstacles: Any = None, cones: Any = None,
                via_points: Any = None) -> CartesianTrajectory:
        """A whole run in one call (see :meth:`OrientationDMP.rollout`).
        ``goal_change=(t_switch, y_goal, q_goal)``, either goal may be None. ``obstacles``, ``cones``,
        ``via_points``: for this rollout only, instead of the DMP's own."""
        self._require_fitted()
        order = quaternion_order(order)
        switch_time, parts = _switch_time(goal_change, "a triple (t_switch, y_goal, q_goal)")
        if switch_time is not None and parts[0] is None and parts[1] is None:
            raise ValueError("goal_change: needs y_goal, q_goal or both")
        y_switch, q_switch = parts if parts else (None, None)
        return self._shaped(obstacles, cones, via_points, lambda: self._rollout(
                             dt, duration, switch_time, y0=self._vector("y0", y0),
                             y_goal=self._vector("y_goal", y_goal), yd0=self._vector("yd0", yd0),
                             q0=_optional_quaternion("q0", q0, order),
                             q_goal=_optional_quaternion("q_goal", q_goal, order),
                             omega0=optional_vector("omega0", omega0, 3), tau=self._run_tau(tau, time_scale),
                             align_goal=bool(align_goal), demo_velocity=bool(demo_velocity),
                             switch_y_goal=self._vector("goal_change", y_switch),
                             switch_q_goal=_optional_quaternion("goal_change", q_switch, order),
                             filter_gain=_filter_gain(filter_gain)), order)


_WRAPPERS = {_core.OrientationDMP: OrientationDMP, _core.PositionDMP: PositionDMP, _core.CartesianDMP: CartesianDMP}


def wrap(core: Any) -> Any:
    """The Python DMP of a C++ one (a loaded model)."""
    return _WRAPPERS[type(core)]._from_core(core)


def _unpickled(text: str) -> Any:
    """A DMP from its model file's text: pickle's constructor (``__reduce__``)."""
    return wrap(_core.from_json(text, "pickle"))
