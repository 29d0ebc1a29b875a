"""Rhythmic DMPs for position and orientation: a periodic motion about an anchor, learned from a recording of
a few cycles (wiping, polishing, stirring, turning a crank).

The phase is an angle, ``d phi / dt = 2 pi / period``; the forcing term is periodic (von Mises kernels); the
transformation system pulls toward the anchor, the cycle's centre: for position ``y -> g``, for orientation
the quaternion-error formulation with the anchor as its goal, ``e = 2 log(Qa conj(Q))``,
``Q = exp(-e / 2) * Qa``. Anchor, amplitude (per component, 1: the demo's cycle) and period change online,
at once or through a filter that keeps the pose and velocity continuous (:meth:`modulate`); :meth:`come_to_rest` brings
the motion to rest at the anchor. Phase stopping, tau adaptation and the coupling terms act as for the discrete
kinds (docs/rhythmic.md).
"""

from __future__ import annotations

import math
from typing import Any, Callable, Dict, Optional, Tuple

import numpy as np

from . import _core
from ._validate import number, optional_number, optional_vector, positive, quaternion_order, time_vector
from .dmp import (_WRAPPERS, CartesianTrajectory, OrientationTrajectory, PositionTrajectory, _CartesianStep, _demos,
                  _DMP, _filter_gain, _INTEGRATOR, _MODULATION, _optional_quaternion, _OrientationStep, _pose_demos,
                  _PositionStep, _rows, _stack, _vector3)

__all__ = ["RhythmicPositionDMP", "RhythmicOrientationDMP", "RhythmicCartesianDMP", "estimate_period",
           "DEFAULT_RHYTHMIC_ALPHA_Z"]

DEFAULT_RHYTHMIC_ALPHA_Z: float = _core.RHYTHMIC_ALPHA_Z
_FIT = _core.RhythmicFitOptions()


def estimate_period(t: Any, values: Any, *, time_unit: str = "s") -> float:
    """The period (s) of a recording of a few cycles: ``values`` (N, D) or (N,) at times ``t`` (N,), e.g.
    positions or sign-continuous quaternions. Within 0.5 % on recordings of 3 cycles or more (docs/rhythmic.md);
    ValueError when the recording shows no repeating cycle."""
    t_arr = time_vector("t", t, time_unit)
    return float(_core.estimate_period(t_arr, _rows("values", values, t_arr.shape[0]), "values"))


def _cycle_times(demo: Any, dmp: Any) -> np.ndarray:
    """A recording's times from 0, stretched to the run's period."""
    t = time_vector("demo.t", demo.t)
    return (t - t[0]) * (dmp.period / float(dmp.model.period))


class _Rhythmic(_DMP):
    """What both rhythmic kinds have over the discrete ones' settings, modulation and run."""

    _dims = 3

    def __init__(self, core_type: Any, n_kernels: Any, alpha_z: Any, beta_z: Any, stop: Optional[str],
                 stop_gain: Any, coupling: Optional[str], coupling_gain: Any, integrator: str) -> None:
        n, gains, _ = self._settings(n_kernels, alpha_z, beta_z, _core.DEFAULT_ALPHA_X, "none")
        super().__init__(core_type(n_kernels=n, gains=gains))
        self.set_modulation(stop, stop_gain, coupling, coupling_gain)
        self.set_integrator(integrator)

    @property
    def alpha_x(self) -> float:
        raise AttributeError("alpha_x: a rhythmic DMP's phase is an angle advancing at 2 pi / period; it has no "
                             "decay rate")

    @property
    def gate(self) -> str:
        raise AttributeError("gate: a rhythmic DMP's linear part always acts; it has no gate")

    @property
    def tau(self) -> float:
        """The current run's time constant, ``period / (2 pi)`` at its nominal period."""
        return super().tau

    @property
    def phase(self) -> float:
        """The current run's phase angle phi in [0, 2 pi); 0 is the recording's first sample."""
        return super().phase

    @property
    def period(self) -> float:
        """The current run's period (s); it moves under the filter. The trained one is ``model.period``."""
        self._require_fitted()
        return float(self._core.period)

    @property
    def amplitude(self) -> np.ndarray:
        """The current amplitude per component (1: the demo's cycle); it moves under the filter."""
        self._require_fitted()
        return np.array(self._core.amplitude)

    def _amplitude(self, value: Any) -> Optional[np.ndarray]:
        """A scalar for every component, or one factor per component; each in [0, 100]."""
        if value is None:
            return None
        if np.ndim(value) == 0:
            value = np.full(self._dims, number("amplitude", value))
        return optional_vector("amplitude", value, self._dims)

    def _run_period(self, period: Any, time_scale: Any) -> Optional[float]:
        return self._run_time("period", "the run's period, s", period, time_scale, lambda: float(self._core.model.period))

    def modulate(self, anchor: Any = None, amplitude: Any = None, period: Optional[float] = None, *,
                 filter_gain: float = 0.0, **kwargs: Any) -> None:
        """Changes the run's anchor, amplitude (a factor, or one per component) and/or period; what is not
        given keeps its target. ``filter_gain=0``: at once (the pose and velocity are held across an anchor
        change; a new period changes the velocity at once). ``filter_gain > 0``: each moves to its new value
        as the goal filter moves a goal, ``d a / dt = filter_gain (a_new - a)``, the pose and velocity
        continuous. All or nothing: a bad value leaves the run as it was."""
        self._require_fitted()
        self._core.modulate(anchor=self._anchor(anchor, **kwargs), amplitude=self._amplitude(amplitude),
                            period=optional_number("period", period), filter_gain=_filter_gain(filter_gain))

    def come_to_rest(self, cycles: float = 2.0) -> None:
        """Brings the motion to rest at the anchor (a Cartesian DMP: each part at its own): the amplitude falls
        to 0 through the filter, to 1/1000 of the cycle after ``cycles`` periods (the motion is within about 1e-4
        of the cycle's size of the anchor after ``cycles + 0.5``; docs/rhythmic.md).
        ``modulate(amplitude=1, filter_gain=...)`` starts again."""
        cycles = positive("cycles", cycles)
        self.modulate(amplitude=0.0, filter_gain=math.log(1000.0) / (cycles * self.period))

    def _anchor(self, anchor: Any, **kwargs: Any) -> Any:
        raise NotImplementedError

    def _fit_recordings(self, ts: Any, recorded: Any, samples: Callable[[str, Any, int], np.ndarray], period: Any,
                        ridge: Any, time_unit: str) -> Any:
        """The fit of one part from its recordings (``_demos``' times and one series), each series converted by
        ``samples(name, values, n_samples)``."""
        t_list, sample_list = [], []
        for (t_name, t_i), (name, values) in zip(ts, recorded):
            t_arr = time_vector(t_name, t_i, time_unit)
            t_list.append(t_arr)
            sample_list.append(samples(name, values, t_arr.shape[0]))
        self._core.fit(t_list, sample_list, _core.RhythmicFitOptions(period=optional_number("period", period),
                                                                       ridge=number("ridge", ridge)))
        return self

    def _change(self, change: Any, **kwargs: Any) -> Dict[str, Any]:
        """The ``switch_*`` arguments of a rollout's ``change=(t, {"anchor": ..., "amplitude": ..., "period": ...})``."""
        if change is None:
            return {"switch_time": None}
        if not isinstance(change, (tuple, list)) or len(change) != 2 or not isinstance(change[1], dict):
            raise ValueError("change: must be a pair (t_switch, {'anchor': ..., 'amplitude': ..., 'period': ...})")
        fields = dict(change[1])
        unknown = set(fields) - {"anchor", "amplitude", "period"}
        if unknown:
            raise ValueError(f"change: knows 'anchor', 'amplitude' and 'period', got {sorted(unknown)}")
        return {"switch_time": number("change", change[0]),
                "switch_anchor": self._anchor(fields.get("anchor"), **kwargs),
                "switch_amplitude": self._amplitude(fields.get("amplitude")),
                "switch_period": optional_number("change period", fields.get("period"))}

    def _rollout_rhythmic(self, dt: Any, duration: Any, cycles: Any, **arguments: Any) -> Any:
        self._require_fitted()
        if duration is not None and cycles is not None:
            raise ValueError("cycles: give duration (s) or cycles (periods), not both")
        if cycles is not None:
            period = arguments.get("period")
            duration = positive("cycles", cycles) * (period if period is not None else float(self._core.model.period))
        out = self._core.rollout(dt=number("dt", dt), duration=optional_number("duration", duration), **arguments)
        return self._trajectory(*out)

    def forcing(self, phi: float) -> np.ndarray:
        """The learned periodic forcing term f(phi)."""
        self._require_fitted()
        return np.array(self._core.forcing(float(phi)))

    def __repr__(self) -> str:
        parts = [f"n_kernels={self.n_kernels}", f"alpha_z={self.alpha_z:g}", f"beta_z={self.beta_z:g}"]
        if self.stop is not None:
            parts.append(f"stop={self.stop!r}, stop_gain={self.stop_gain:g}")
        if self.coupling is not None:
            parts.append(f"coupling={self.coupling!r}, coupling_gain={self.coupling_gain:g}")
        if self.integrator != "rk4":
            parts.append(f"integrator={self.integrator!r}")
        state = f"trained, period={self._core.model.period:g}" if self._core.trained else "untrained"
        return f"{type(self).__name__}({', '.join(parts)}) <{state}>"


class RhythmicPositionDMP(_PositionStep, _Rhythmic):
    """A rhythmic position DMP in any number of dimensions D:
    ``tau dz/dt = alpha_z (beta_z (g - y) - z) + a f(phi)``, ``tau dy/dt = z``, ``tau = period / (2 pi)``.

    Gains: ``alpha_z`` (default 10, so that at 1 ms a period down to 0.63 s needs no substep) and
    ``beta_z = alpha_z / 4`` unless given. ``stop``/``coupling``: as :meth:`qdmp.PositionDMP.set_modulation`.
    """

    _trajectory = PositionTrajectory

    def __init__(self, n_kernels: int = _core.RHYTHMIC_KERNELS, alpha_z: float = DEFAULT_RHYTHMIC_ALPHA_Z, beta_z: Optional[float] = None,
                 *, stop: Optional[str] = None, stop_gain: float = _MODULATION.stop_gain,
                 coupling: Optional[str] = None, coupling_gain: float = _MODULATION.coupling_gain,
                 integrator: str = _INTEGRATOR) -> None:
        super().__init__(_core.RhythmicPositionDMP, n_kernels, alpha_z, beta_z, stop, stop_gain, coupling,
                         coupling_gain, integrator)

    @property
    def _dims(self) -> int:  # type: ignore[override]
        return self.dims

    def fit(self, t: Any, y: Any, *, period: Optional[float] = None, ridge: float = _FIT.ridge,
            time_unit: str = "s") -> "RhythmicPositionDMP":
        """Learns the cycle from a recording of a few cycles (``t`` (N,), ``y`` (N, D) or (N,)), or from several
        of one task (lists of arrays). It may start and end anywhere in a cycle. ``period`` (s): known, or None
        to estimate it (:func:`estimate_period`, each recording its own); each recording's cycle is the Fourier
        series fitted to all its samples (the cycles averaged, the noise with them), and its anchor that
        series' mean. The model's period, anchor and start (phase 0) are the first recording's; a later one
        joins at the phase where its cycle matches the first's. Then ``reset()``."""
        _, ts, series = _demos(t, y=y)
        return self._fit_recordings(ts, series["y"], _rows, period, ridge, time_unit)

    @property
    def anchor(self) -> np.ndarray:
        """The current anchor (moving under the filter); the trained one is ``model.anchor``."""
        self._require_fitted()
        return np.array(self._core.anchor)

    def _anchor(self, anchor: Any, **kwargs: Any) -> Optional[np.ndarray]:
        return self._vector("anchor", anchor)

    def scaled_demo(self, demo: Any) -> Any:
        """``demo`` as the current run should reproduce it: its times from 0 stretched to the run's period,
        its excursion from the trained anchor scaled by the run's amplitude about the run's anchor,
        ``y_ref = g + a (y_d - g_trained)``. A ``qdmp.data.Demo``."""
        from .data import Demo

        self._require_fitted()
        t = _cycle_times(demo, self)
        y = _rows("demo.y", demo.y, len(t))
        return Demo(t=t, q=None, y=self.anchor + (y - np.asarray(self.model.anchor)) * self.amplitude)

    def reset(self, y0: Any = None, anchor: Any = None, *, period: Optional[float] = None, time_scale: Any = None,
              amplitude: Any = None, yd0: Any = None) -> None:
        """Starts an online run at ``y0`` (default: the recording's first sample, at phase 0), at rest unless
        ``yd0`` is given; ``anchor``, ``amplitude`` and ``period`` (or ``time_scale``, a factor of the trained
        period: 2 is twice as slow) default to the trained cycle. The run settles into its cycle within a
        fraction of a period."""
        self._require_fitted()
        self._core.reset(y0=self._vector("y0", y0), yd0=self._vector("yd0", yd0), anchor=self._vector("anchor", anchor),
                         amplitude=self._amplitude(amplitude), period=self._run_period(period, time_scale))

    def rollout(self, dt: float = _core.CONTROL_PERIOD, duration: Optional[float] = None, *,
                cycles: Optional[float] = None, y0: Any = None, anchor: Any = None, period: Optional[float] = None,
                time_scale: Any = None, amplitude: Any = None, yd0: Any = None, change: Any = None,
                filter_gain: float = 0.0) -> PositionTrajectory:
        """A whole run in one call: ``duration`` seconds or ``cycles`` periods (default: 5 periods), from a
        start as :meth:`reset`. ``change=(t_switch, {"anchor": ..., "amplitude": ..., "period": ...})`` changes
        the cycle at t_switch exactly, through the filter when ``filter_gain > 0`` (see :meth:`modulate`)."""
        self._require_fitted()
        run_period = self._run_period(period, time_scale)
        return self._rollout_rhythmic(dt, duration, cycles, y0=self._vector("y0", y0), yd0=self._vector("yd0", yd0),
                                      anchor=self._vector("anchor", anchor), amplitude=self._amplitude(amplitude),
                                      period=run_period, filter_gain=_filter_gain(filter_gain), **self._change(change))


class RhythmicOrientationDMP(_OrientationStep, _Rhythmic):
    """A rhythmic orientation DMP on unit quaternions [w, x, y, z], in the quaternion-error formulation with the
    anchor Qa as its goal: ``e = 2 log(Qa conj(Q))``, ``tau dz/dt = -alpha_z (beta_z e + z) + a f(phi)``,
    ``tau de/dt = z``, ``Q = exp(-e / 2) * Qa``, omega from (16)/(21). The cycle may span any rotation within
    0.9 pi of its anchor. Ude's formulation is not offered for rhythmic motions: its (8) acts on
    ``2 log(Qa conj(Q))`` through omega, and with a periodic forcing it drifts off the cycle as it drifts off
    a discrete demo (docs/rhythmic.md). Gains and modulation: as :class:`RhythmicPositionDMP`.
    """

    _trajectory = OrientationTrajectory

    def __init__(self, n_kernels: int = _core.RHYTHMIC_KERNELS, alpha_z: float = DEFAULT_RHYTHMIC_ALPHA_Z, beta_z: Optional[float] = None,
                 *, stop: Optional[str] = None, stop_gain: float = _MODULATION.stop_gain,
                 coupling: Optional[str] = None, coupling_gain: float = _MODULATION.coupling_gain,
                 integrator: str = _INTEGRATOR) -> None:
        super().__init__(_core.RhythmicOrientationDMP, n_kernels, alpha_z, beta_z, stop, stop_gain, coupling,
                         coupling_gain, integrator)

    def fit(self, t: Any, q: Any, *, period: Optional[float] = None, ridge: float = _FIT.ridge,
            order: str = "wxyz", time_unit: str = "s") -> "RhythmicOrientationDMP":
        """Learns the cycle from a recording of a few cycles (``t`` (N,), ``q`` (N, 4) unit quaternions, or
        [x, y, z, w] with ``order="xyzw"``, or a scipy ``Rotation``; made sign-continuous), or several (lists).
        The anchor is the recording's mean orientation over its whole cycles; the cycle is the Fourier series
        of e fitted to all samples. Otherwise as :meth:`RhythmicPositionDMP.fit`."""
        order = quaternion_order(order)
        _, ts, series = _demos(t, q=q)
        return self._fit_recordings(ts, series["q"], lambda name, q_i, n: _stack(name, q_i, n, 4, order), period,
                                    ridge, time_unit)

    @property
    def anchor(self) -> np.ndarray:
        """The current anchor [w, x, y, z] (turning under the filter); the trained one is ``model.anchor``."""
        self._require_fitted()
        return np.array(self._core.anchor)

    def _anchor(self, anchor: Any, order: str = "wxyz") -> Optional[np.ndarray]:
        return _optional_quaternion("anchor", anchor, quaternion_order(order))

    def scaled_demo(self, demo: Any) -> Any:
        """``demo`` as the current run should reproduce it: times stretched to the run's period, its error from
        the trained anchor scaled by the run's amplitude, ``q_ref = exp(-a e_d / 2) * Qa``. A ``qdmp.data.Demo``."""
        from . import quat
        from .data import Demo

        self._require_fitted()
        t = _cycle_times(demo, self)
        q = _stack("demo.q", demo.q, len(t), 4)
        trained = np.asarray(self.model.anchor)
        e = quat.error(trained, quat.same_hemisphere(q, trained)) * self.amplitude
        return Demo(t=t, q=quat.from_error(self.anchor, e))

    def modulate(self, anchor: Any = None, amplitude: Any = None, period: Optional[float] = None, *,
                 filter_gain: float = 0.0, order: str = "wxyz") -> None:
        super().modulate(anchor, amplitude, period, filter_gain=filter_gain, order=order)

    modulate.__doc__ = _Rhythmic.modulate.__doc__

    def reset(self, q0: Any = None, anchor: Any = None, *, period: Optional[float] = None, time_scale: Any = None,
              amplitude: Any = None, omega0: Any = None, order: str = "wxyz") -> None:
        """Starts an online run at ``q0`` (default: the recording's first sample, at phase 0), at rest unless
        ``omega0`` (base frame) is given; otherwise as :meth:`RhythmicPositionDMP.reset`."""
        self._require_fitted()
        order = quaternion_order(order)
        self._core.reset(q0=_optional_quaternion("q0", q0, order), omega0=_vector3("omega0", omega0),
                         anchor=self._anchor(anchor, order), amplitude=self._amplitude(amplitude),
                         period=self._run_period(period, time_scale))

    def rollout(self, dt: float = _core.CONTROL_PERIOD, duration: Optional[float] = None, *,
                cycles: Optional[float] = None, q0: Any = None, anchor: Any = None, period: Optional[float] = None,
                time_scale: Any = None, amplitude: Any = None, omega0: Any = None, change: Any = None,
                filter_gain: float = 0.0, order: str = "wxyz") -> OrientationTrajectory:
        """A whole run in one call (see :meth:`RhythmicPositionDMP.rollout`); quaternions as in :meth:`reset`."""
        self._require_fitted()
        order = quaternion_order(order)
        return self._rollout_rhythmic(dt, duration, cycles, q0=_optional_quaternion("q0", q0, order),
                                      omega0=_vector3("omega0", omega0), anchor=self._anchor(anchor, order),
                                      amplitude=self._amplitude(amplitude),
                                      period=self._run_period(period, time_scale),
                                      filter_gain=_filter_gain(filter_gain), **self._change(change, order=order))


class RhythmicCartesianDMP(_CartesianStep, _Rhythmic):
    """A rhythmic position DMP (D-dimensional) and a rhythmic orientation DMP on one phase angle: one period,
    learned from both parts of a recording of poses and changed for both at once. Anchors and amplitudes are
    per part (``y_anchor``, ``q_anchor``, ``y_amplitude``, ``q_amplitude``); phase stopping and tau adaptation
    use the pose distance with ``rotation_weight`` as :class:`qdmp.CartesianDMP` does."""

    _trajectory = CartesianTrajectory

    def __init__(self, n_kernels: int = _core.RHYTHMIC_KERNELS, alpha_z: float = DEFAULT_RHYTHMIC_ALPHA_Z, beta_z: Optional[float] = None,
                 *, stop: Optional[str] = None, stop_gain: float = _MODULATION.stop_gain,
                 coupling: Optional[str] = None, coupling_gain: float = _MODULATION.coupling_gain,
                 rotation_weight: float = _MODULATION.rotation_weight, integrator: str = _INTEGRATOR) -> None:
        super().__init__(_core.RhythmicCartesianDMP, n_kernels, alpha_z, beta_z, stop, stop_gain, coupling,
                         coupling_gain, integrator)
        self.set_modulation(stop, stop_gain, coupling, coupling_gain, rotation_weight)

    def fit(self, t: Any, y: Any, q: Any = None, *, period: Optional[float] = None, ridge: float = _FIT.ridge,
            order: str = "wxyz", time_unit: str = "s") -> "RhythmicCartesianDMP":
        """Learns both parts from recordings of poses: ``y`` (N, D) positions and ``q`` (N, 4) quaternions, or
        ``y`` as poses (N, 7) [x, y, z, qw, qx, qy, qz] with ``q`` None; lists for several recordings. The period
        is the one given or each recording's estimate from its positions and orientations together; a later
        recording joins at the phase where both parts of its cycle match the first's."""
        self._core.fit(*_pose_demos(t, y, q, order, time_unit),
                       _core.RhythmicFitOptions(period=optional_number("period", period), ridge=number("ridge", ridge)))
        return self

    @property
    def _dims(self) -> int:  # type: ignore[override]
        return self.dims

    @property
    def rotation_weight(self) -> float:
        """Length per radian in the pose distance of phase stopping and tau adaptation."""
        return float(self._core.modulation.rotation_weight)

    @property
    def y_anchor(self) -> np.ndarray:
        """The current position anchor (moving under the filter)."""
        self._require_fitted()
        return np.array(self._core.y_anchor)

    @property
    def q_anchor(self) -> np.ndarray:
        """The current orientation anchor [w, x, y, z] (turning under the filter)."""
        self._require_fitted()
        return np.array(self._core.q_anchor)

    @property
    def amplitude(self) -> np.ndarray:
        """The current amplitudes: the position part's D, then the orientation part's 3."""
        self._require_fitted()
        return np.concatenate([self._core.y_amplitude, self._core.q_amplitude])

    def scaled_demo(self, demo: Any) -> Any:
        """``demo`` (poses: ``y`` and ``q``) as the current run should reproduce it: each part as the single
        kinds scale it (:meth:`RhythmicPositionDMP.scaled_demo`, :meth:`RhythmicOrientationDMP.scaled_demo`)."""
        from . import quat
        from .data import Demo

        self._require_fitted()
        t = _cycle_times(demo, self)
        y = _rows("demo.y", demo.y, len(t))
        q = _stack("demo.q", demo.q, len(t), 4)
        model, a = self.model, self.amplitude
        trained = np.asarray(model.orientation.anchor)
        e = quat.error(trained, quat.same_hemisphere(q, trained)) * a[self.dims:]
        return Demo(t=t, q=quat.from_error(self.q_anchor, e),
                    y=self.y_anchor + (y - np.asarray(model.position.anchor)) * a[:self.dims])

    def _part_amplitude(self, name: str, value: Any, size: int) -> Optional[np.ndarray]:
        if value is None:
            return None
        if np.ndim(value) == 0:
            value = np.full(size, number(name, value))
        return optional_vector(name, value, size)

    def _anchor(self, anchor: Any, **kwargs: Any) -> Any:
        raise ValueError("anchor: a Cartesian DMP has y_anchor and q_anchor")

    def modulate(self, y_anchor: Any = None, q_anchor: Any = None, *, y_amplitude: Any = None,  # type: ignore[override]
                 q_amplitude: Any = None, amplitude: Any = None, period: Optional[float] = None,
                 filter_gain: float = 0.0, order: str = "wxyz") -> None:
        """Changes either anchor, the amplitudes (``amplitude``: one factor for every component of both parts)
        and/or the period of both parts, at once or through the filter (see
        :meth:`RhythmicPositionDMP.modulate`)."""
        self._require_fitted()
        y_amplitude, q_amplitude = self._amplitudes(amplitude, y_amplitude, q_amplitude)
        self._core.modulate(y_anchor=self._vector("y_anchor", y_anchor),
                            q_anchor=_optional_quaternion("q_anchor", q_anchor, quaternion_order(order)),
                            y_amplitude=y_amplitude, q_amplitude=q_amplitude, period=optional_number("period", period),
                            filter_gain=_filter_gain(filter_gain))

    def _amplitudes(self, both: Any, y_amplitude: Any, q_amplitude: Any) -> Tuple[Any, Any]:
        if both is not None:
            if y_amplitude is not None or q_amplitude is not None:
                raise ValueError("amplitude: give amplitude (both parts) or y_amplitude / q_amplitude, not both")
            y_amplitude = q_amplitude = number("amplitude", both)
        return (self._part_amplitude("y_amplitude", y_amplitude, self.dims),
                self._part_amplitude("q_amplitude", q_amplitude, 3))

    def reset(self, y0: Any = None, q0: Any = None, *, y_anchor: Any = None, q_anchor: Any = None,
              period: Optional[float] = None, time_scale: Any = None, amplitude: Any = None, y_amplitude: Any = None,
              q_amplitude: Any = None, yd0: Any = None, omega0: Any = None, order: str = "wxyz") -> None:
        """Starts an online run of both parts (see :meth:`RhythmicPositionDMP.reset`)."""
        self._require_fitted()
        order = quaternion_order(order)
        y_amplitude, q_amplitude = self._amplitudes(amplitude, y_amplitude, q_amplitude)
        self._core.reset(y0=self._vector("y0", y0), yd0=self._vector("yd0", yd0),
                         y_anchor=self._vector("y_anchor", y_anchor), y_amplitude=y_amplitude,
                         q0=_optional_quaternion("q0", q0, order), omega0=_vector3("omega0", omega0),
                         q_anchor=_optional_quaternion("q_anchor", q_anchor, order), q_amplitude=q_amplitude,
                         period=self._run_period(period, time_scale))

    def rollout(self, dt: float = _core.CONTROL_PERIOD, duration: Optional[float] = None, *,
                cycles: Optional[float] = None, y0: Any = None, q0: Any = None, y_anchor: Any = None,
                q_anchor: Any = None, period: Optional[float] = None, time_scale: Any = None, amplitude: Any = None,
                y_amplitude: Any = None, q_amplitude: Any = None, yd0: Any = None, omega0: Any = None,
                change: Any = None, filter_gain: float = 0.0, order: str = "wxyz") -> CartesianTrajectory:
        """A whole run of both parts (see :meth:`RhythmicPositionDMP.rollout`); ``change=(t, {...})`` knows
        ``y_anchor``, ``q_anchor``, ``y_amplitude``, ``q_amplitude`` and ``period``."""
        self._require_fitted()
        order = quaternion_order(order)
        y_amplitude, q_amplitude = self._amplitudes(amplitude, y_amplitude, q_amplitude)
        switch: Dict[str, Any] = {"switch_time": None}
        if change is not None:
            if not isinstance(change, (tuple, list)) or len(change) != 2 or not isinstance(change[1], dict):
                raise ValueError("change: must be a pair (t_switch, {'y_anchor': ..., 'q_anchor': ..., "
                                 "'y_amplitude': ..., 'q_amplitude': ..., 'period': ...})")
            fields = dict(change[1])
            unknown = set(fields) - {"y_anchor", "q_anchor", "y_amplitude", "q_amplitude", "period"}
            if unknown:
                raise ValueError(f"change: knows 'y_anchor', 'q_anchor', 'y_amplitude', 'q_amplitude' and 'period', "
                                 f"got {sorted(unknown)}")
            switch = {"switch_time": number("change", change[0]),
                      "switch_y_anchor": self._vector("change y_anchor", fields.get("y_anchor")),
                      "switch_q_anchor": _optional_quaternion("change q_anchor", fields.get("q_anchor"), order),
                      "switch_y_amplitude": self._part_amplitude("change y_amplitude", fields.get("y_amplitude"),
                                                                 self.dims),
                      "switch_q_amplitude": self._part_amplitude("change q_amplitude", fields.get("q_amplitude"), 3),
                      "switch_period": optional_number("change period", fields.get("period"))}
        return self._rollout_rhythmic(dt, duration, cycles, y0=self._vector("y0", y0), yd0=self._vector("yd0", yd0),
                                      y_anchor=self._vector("y_anchor", y_anchor), y_amplitude=y_amplitude,
                                      q0=_optional_quaternion("q0", q0, order), omega0=_vector3("omega0", omega0),
                                      q_anchor=_optional_quaternion("q_anchor", q_anchor, order),
                                      q_amplitude=q_amplitude, period=self._run_period(period, time_scale),
                                      filter_gain=_filter_gain(filter_gain), **switch)

    def forcing(self, phi: float) -> np.ndarray:
        raise AttributeError("forcing: a Cartesian DMP has one per part: model.position.weights, "
                             "model.orientation.weights")


# A loaded or unpickled model file of a rhythmic kind becomes one of these (qdmp.dmp.wrap).
_WRAPPERS.update({_core.RhythmicPositionDMP: RhythmicPositionDMP, _core.RhythmicOrientationDMP: RhythmicOrientationDMP,
                  _core.RhythmicCartesianDMP: RhythmicCartesianDMP})
