"""Each value is checked once, in C++, and each default defined once: a bad value raises the same message
from the Python layer as from the C++ object it wraps, and the Python layer's defaults are read from C++."""

import inspect

import numpy as np
import pytest

import qdmp
from qdmp import _core


def _demo():
    return qdmp.default_demo(samples=101)


def _fitted():
    d = _demo()
    dmp = qdmp.OrientationDMP(10).fit(d.t, d.q)
    dmp.reset()
    return dmp


def _cycles():
    t = np.linspace(0.0, 3.0, 301)
    return t, np.c_[np.sin(2 * np.pi * t), np.cos(2 * np.pi * t)]


Z = np.array([0.0, 0.0, 1.0])
IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])

# (the Python layer's call, the C++ call it makes) with the same bad value.
PAIRS = {
    "alpha_z": (lambda: qdmp.OrientationDMP(alpha_z=0.0), lambda: _core.Gains(alpha_z=0.0)),
    "alpha_z-range": (lambda: qdmp.PositionDMP(alpha_z=1e5), lambda: _core.Gains(alpha_z=1e5)),
    "beta_z": (lambda: qdmp.CartesianDMP(beta_z=-1.0), lambda: _core.Gains(beta_z=-1.0)),
    "alpha_x": (lambda: qdmp.OrientationDMP(alpha_x=float("inf")), lambda: _core.Gains(alpha_x=float("inf"))),
    "stop_gain": (lambda: qdmp.OrientationDMP(stop="phase", stop_gain=-1.0),
                  lambda: _core.Modulation(stop=_core.Stop.PHASE, stop_gain=-1.0)),
    "coupling_gain": (lambda: qdmp.PositionDMP(coupling="spatial", coupling_gain=float("nan")),
                      lambda: _core.Modulation(coupling=_core.Coupling.SPATIAL, coupling_gain=float("nan"))),
    "ridge": (lambda: qdmp.OrientationDMP(10).fit(_demo().t, _demo().q, ridge=-1.0),
              lambda: _core.FitOptions(ridge=-1.0)),
    "scaling_atol": (lambda: qdmp.PositionDMP(10).fit(_demo().t, _demo().y, scaling_atol=float("nan")),
                     lambda: _core.FitOptions(scaling_atol=float("nan"))),
    "dt": (lambda: _fitted().step(-1e-3), lambda: _fitted()._core.rollout(dt=-1e-3)),
    "duration": (lambda: _fitted().rollout(duration=-1.0), lambda: _fitted()._core.rollout(dt=1e-3, duration=-1.0)),
    "tau": (lambda: _fitted().rollout(tau=0.0), lambda: _fitted()._core.rollout(dt=1e-3, tau=0.0)),
    "filter_gain": (lambda: _fitted().set_goal(IDENTITY, filter_gain=-1.0),
                    lambda: _fitted()._core.set_goal(IDENTITY, filter_gain=-1.0)),
    "period": (lambda: qdmp.RhythmicPositionDMP(10).fit(*_cycles(), period=-1.0),
               lambda: _core.RhythmicFitOptions(period=-1.0)),
    "limits": (lambda: _fitted().set_limits(max_angular_velocity=0.0),
               lambda: _core.MotionLimits(max_angular_velocity=0.0)),
    "exponents": (lambda: qdmp.Superquadric(np.zeros(3), np.ones(3), [1.0, 2.0, 2.0]),
                  lambda: _core.Obstacle(center=np.zeros(3), radii=np.ones(3), exponents=np.array([1.0, 2.0, 2.0]))),
    "margin": (lambda: qdmp.SphereObstacle(np.zeros(3), 0.1, margin=-1.0),
               lambda: _core.Obstacle(center=np.zeros(3), radii=np.full(3, 0.1), margin=-1.0)),
    "obstacle gain": (lambda: qdmp.Superquadric(np.zeros(3), np.ones(3), gain=0.0),
                      lambda: _core.Obstacle(center=np.zeros(3), radii=np.ones(3), gain=0.0)),
    "max_angle": (lambda: qdmp.OrientationCone(Z, Z, 4.0), lambda: _core.OrientationCone(Z, Z, 4.0)),
    "cone reach": (lambda: qdmp.OrientationCone(Z, Z, 0.3, reach=0.5),
                   lambda: _core.OrientationCone(Z, Z, 0.3, reach=0.5)),
    "tool_axis": (lambda: qdmp.OrientationCone(np.zeros(3), Z, 0.3),
                  lambda: _core.OrientationCone(np.zeros(3), Z, 0.3)),
}


@pytest.mark.parametrize("case", sorted(PAIRS))
def test_a_bad_value_gets_the_message_cpp_gives(case):
    python_call, core_call = PAIRS[case]
    with pytest.raises(ValueError) as from_python:
        python_call()
    with pytest.raises(ValueError) as from_core:
        core_call()
    assert str(from_python.value) == str(from_core.value)


def _default(call, name):
    return inspect.signature(call).parameters[name].default


def test_the_defaults_are_the_cpp_ones():
    gains, fit = _core.Gains(), _core.FitOptions()
    for kind in (qdmp.PositionDMP, qdmp.OrientationDMP, qdmp.CartesianDMP):
        assert _default(kind, "n_kernels") == _core.DEFAULT_KERNELS == kind().n_kernels
        assert _default(kind, "alpha_z") == gains.alpha_z and kind().beta_z == gains.beta_z
        assert kind().alpha_x == gains.alpha_x
        assert _default(kind.fit, "ridge") == fit.ridge
    for kind in (qdmp.RhythmicPositionDMP, qdmp.RhythmicOrientationDMP, qdmp.RhythmicCartesianDMP):
        assert _default(kind, "n_kernels") == _core.RHYTHMIC_KERNELS
        assert _default(kind, "alpha_z") == _core.RHYTHMIC_ALPHA_Z
    obstacle = _core.Obstacle(center=np.zeros(3))
    for name in ("margin", "reach", "gain"):
        assert _default(qdmp.Superquadric, name) == _default(qdmp.SphereObstacle, name) == getattr(obstacle, name)
    assert np.array_equal(_default(qdmp.Superquadric, "exponents"), obstacle.exponents)
    assert np.array_equal(_default(qdmp.Superquadric, "orientation"), obstacle.orientation)
    cone = _core.OrientationCone(Z, Z, 1.0)
    assert _default(qdmp.OrientationCone, "reach") == cone.reach
    assert _default(qdmp.OrientationCone, "gain") == cone.gain
