"""A simulated robot under disturbance, eq. (29), run with an orientation DMP (loop in C++).

``D (omega_robot - omega_dmp) + K 2 log(Q_robot conj(Q_dmp)) = u_dist`` with
``K = 50``, ``D = 2 sqrt(50)`` by default, and a trapezoidal disturbance.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Optional

import numpy as np

from . import _core
from ._validate import number, real_array, vector
from .dmp import _MODULATION, OrientationDMP

__all__ = ["Trapezoid", "SimResult", "run"]


_START, _RISE, _HOLD, _FALL, _AMPLITUDE = _core.sim.DEFAULT_DISTURBANCE  # defined once, in sim.hpp


@dataclass(frozen=True)
class Trapezoid:
    """A trapezoidal disturbance (paper fig. 7): 0 until ``start``, linear rise
    over ``rise`` s, flat ``hold`` s, linear fall over ``fall`` s, times
    ``amplitude`` (3,) per direction."""

    start: float = _START
    rise: float = _RISE
    hold: float = _HOLD
    fall: float = _FALL
    amplitude: Any = tuple(_AMPLITUDE)

    def __post_init__(self) -> None:
        self(np.zeros(0))  # checked once, here, by the C++ disturbance, whose messages name the fields

    def __call__(self, t: Any) -> np.ndarray:
        """The disturbance at times ``t`` (M,), (M, 3)."""
        times = np.atleast_1d(real_array("t", t))
        return _core.sim.trapezoid(times, number("start", self.start), number("rise", self.rise),
                                   number("hold", self.hold), number("fall", self.fall),
                                   vector("amplitude", self.amplitude, 3))


@dataclass(frozen=True)
class SimResult:
    """Samples of a simulated run: times, DMP and robot orientations and
    angular velocities, the phase ``x`` and the effective ``tau``."""

    t: np.ndarray
    q_dmp: np.ndarray
    q_robot: np.ndarray
    omega_dmp: np.ndarray
    omega_robot: np.ndarray
    x: np.ndarray
    tau: np.ndarray


def run(dmp: OrientationDMP, dt: float = _core.CONTROL_PERIOD, duration: Optional[float] = None, *,
        disturbance: Optional[Trapezoid] = None, stop: Optional[str] = None, gain: float = _MODULATION.stop_gain,
        coupling: Optional[str] = None, coupling_gain: float = _MODULATION.coupling_gain,
        stiffness: float = _core.sim.DEFAULT_STIFFNESS, damping: float = _core.sim.DEFAULT_DAMPING, q0: Any = None,
        goal: Any = None, tau: Optional[float] = None) -> SimResult:
    """Steps the DMP and the robot of eq. (29) together for ``duration`` seconds.

    ``stop="phase"`` uses phase stopping (26), ``stop="tau"`` temporal-scaling
    adaptation (27), with gain ``gain``; ``coupling="spatial"`` adds the
    spatial coupling of (28). The DMP's own modulation is restored afterwards.
    """
    if not isinstance(dmp, OrientationDMP):
        raise ValueError(f"dmp: must be a qdmp.OrientationDMP, got {type(dmp).__name__}")
    dmp._require_fitted()
    disturbance = Trapezoid(amplitude=(0.0, 0.0, 0.0)) if disturbance is None else disturbance
    if not isinstance(disturbance, Trapezoid):
        raise ValueError(f"disturbance: must be a qdmp.sim.Trapezoid, got {type(disturbance).__name__}")
    dt = number("dt", dt)
    saved = dmp._core.modulation
    try:
        dmp.set_modulation(stop=stop, stop_gain=gain, coupling=coupling, coupling_gain=coupling_gain)
        dmp.reset(q0=q0, goal=goal, tau=tau)
        span = dmp.tau if duration is None else number("duration", duration)
        n = _core.rollout_samples(dt, span)
        out = _core.sim.run(dmp._core, dt, n, number("stiffness", stiffness), number("damping", damping),
                            number("disturbance.start", disturbance.start),
                            number("disturbance.rise", disturbance.rise),
                            number("disturbance.hold", disturbance.hold),
                            number("disturbance.fall", disturbance.fall),
                            vector("disturbance.amplitude", disturbance.amplitude, 3))
    finally:
        dmp._core.modulation = saved
    return SimResult(*out)
