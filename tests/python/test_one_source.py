"""Each value is checked once, in C++, and each default defined once: a bad value raises the same message
from the Python layer as from the C++ object it wraps, and the Python layer's defaults are read from C++."""

import inspect

import numpy as np
import pytest

import qdmp
from qdmp import _core
from qdmp.dmp import INTEGRATORS


def _demo():
    return qdmp.default_demo(samples=101)


def _fitted():
    d = _demo()
    dmp = qdmp.OrientationDMP(10).fit(d.t, d.q)
    dmp.reset()
    return dmp


def _with(values, index, bad):
    out = values.copy()
    out[index] = bad
    return out


def _cycles():
    t = np.linspace(0.0, 3.0, 301)
    return t, np.c_[np.sin(2 * np.pi * t), np.cos(2 * np.pi * t)]


def _arm():
    from qdmp import robot
    return robot.LWR4p()


JOINTS = np.full(7, 0.3)
_LOOP = dict(period=1e-3, duration=0.01, wall_clock=False, realtime=False, damping=1e-2, manipulability_damping=False,
             clik=True, position_gain=100.0, orientation_gain=100.0, feed_robot_to_dmp=True, log_capacity=0,
             limit_avoidance_gain=1.0)


def _loop(**setting):
    from qdmp import _robot
    return _robot.LoopConfig(**{**_LOOP, **setting})


def _run_loop(**setting):
    from qdmp import robot
    return robot.run_loop(_fitted(), _arm(), JOINTS, **setting)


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
    "q NaN": (lambda: qdmp.OrientationDMP(10).fit(_demo().t, _with(_demo().q, (7, 2), np.nan)),
              lambda: _core.OrientationDMP(10, _core.Gains(), _core.Formulation.ERROR, _core.LinearGate.NONE).fit(
                  [_demo().t], [_with(_demo().q, (7, 2), np.nan)], None, None, _core.FitOptions())),
    "t NaN": (lambda: qdmp.PositionDMP(10).fit(_with(_demo().t, 3, np.nan), _demo().y),
              lambda: _core.PositionDMP(10, _core.Gains(), _core.LinearGate.NONE).fit(
                  [_with(_demo().t, 3, np.nan)], [_demo().y], None, None, _core.FitOptions())),
    "second demo's y Inf": (
        lambda: qdmp.PositionDMP(10).fit([_demo().t] * 2, [_demo().y, _with(_demo().y, (5, 1), np.inf)]),
        lambda: _core.PositionDMP(10, _core.Gains(), _core.LinearGate.NONE).fit(
            [_demo().t] * 2, [_demo().y, _with(_demo().y, (5, 1), np.inf)], None, None, _core.FitOptions())),
    "n_kernels": (lambda: qdmp.OrientationDMP(0), lambda: _core.OrientationDMP(0, _core.Gains(), _core.Formulation.ERROR,
                                                                              _core.LinearGate.NONE)),
    "rhythmic n_kernels": (lambda: qdmp.RhythmicPositionDMP(1), lambda: _core.RhythmicPositionDMP(1, _core.Gains())),
    "change": (lambda: qdmp.RhythmicPositionDMP(10).fit(*_cycles()).rollout(change=(float("nan"), {"period": 1.0})),
               lambda: qdmp.RhythmicPositionDMP(10).fit(*_cycles())._core.rollout(
                   dt=1e-3, switch_time=float("nan"), switch_period=1.0)),
    "ik threshold": (lambda: _arm().ik_velocity(JOINTS, np.zeros(3), np.zeros(3), threshold=-1.0),
                     lambda: _arm()._chain.ik_velocity(JOINTS, np.zeros(3), np.zeros(3), 1e-2, False, -1.0)),
    "ik damping": (lambda: _arm().ik_velocity(JOINTS, np.zeros(3), np.zeros(3), damping=float("nan")),
                   lambda: _arm()._chain.ik_velocity(JOINTS, np.zeros(3), np.zeros(3), float("nan"), False, 1e-2)),
    "ik tolerance": (lambda: _arm().inverse_kinematics(np.zeros(3), IDENTITY, JOINTS, tolerance=0.0),
                     lambda: _arm()._chain.inverse_kinematics(np.zeros(3), IDENTITY, JOINTS, 0.0, 500)),
    "ik max_iterations": (lambda: _arm().inverse_kinematics(np.zeros(3), IDENTITY, JOINTS, max_iterations=0),
                          lambda: _arm()._chain.inverse_kinematics(np.zeros(3), IDENTITY, JOINTS, 1e-10, 0)),
    "apply_limits dt": (lambda: _arm().apply_limits(JOINTS, JOINTS, 0.0), lambda: _arm()._chain.apply_limits(JOINTS, JOINTS, 0.0)),
    "loop period": (lambda: _run_loop(period=0.0), lambda: _loop(period=0.0)),
    "loop damping": (lambda: _run_loop(damping=-1.0), lambda: _loop(damping=-1.0)),
    "loop gain": (lambda: _run_loop(orientation_gain=float("inf")), lambda: _loop(orientation_gain=float("inf"))),
    "loop avoidance": (lambda: _run_loop(limit_avoidance_gain=-1.0), lambda: _loop(limit_avoidance_gain=-1.0)),
    "sim dt": (lambda: qdmp.sim.run(_fitted(), dt=0.0), lambda: _core.rollout_samples(0.0, 1.0)),
    "sim stiffness": (lambda: qdmp.sim.run(_fitted(), stiffness=-1.0),
                      lambda: _core.sim.run(_fitted()._core, 1e-3, 10, -1.0, 1.0, 0.0, 0.0, 0.0, 0.0, np.zeros(3))),
    "disturbance": (lambda: qdmp.sim.Trapezoid(rise=-0.1),
                    lambda: _core.sim.trapezoid(np.zeros(0), 0.0, -0.1, 0.0, 0.0, np.zeros(3))),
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


def test_the_modulation_and_integrator_defaults_are_the_cpp_ones():
    modulation = _core.Modulation()
    kinds = (qdmp.PositionDMP, qdmp.OrientationDMP, qdmp.CartesianDMP, qdmp.RhythmicPositionDMP,
             qdmp.RhythmicOrientationDMP, qdmp.RhythmicCartesianDMP)
    for kind in kinds:
        assert _default(kind, "stop_gain") == _default(kind.set_modulation, "stop_gain") == modulation.stop_gain
        assert _default(kind, "coupling_gain") == modulation.coupling_gain
        assert INTEGRATORS[_default(kind, "integrator")] == _core.DEFAULT_INTEGRATOR
        assert _default(kind.rollout, "dt") == _core.CONTROL_PERIOD
    for kind in (qdmp.CartesianDMP, qdmp.RhythmicCartesianDMP):
        assert _default(kind, "rotation_weight") == modulation.rotation_weight
    core = _core.OrientationDMP(10, _core.Gains(), _core.Formulation.ERROR, _core.LinearGate.NONE)
    assert core.integrator == _core.DEFAULT_INTEGRATOR
    assert _default(qdmp.sim.run, "dt") == _core.CONTROL_PERIOD


def test_the_robot_defaults_are_the_cpp_ones():
    from qdmp import _robot, robot
    loop = _robot.LoopConfig()
    assert loop.period == _core.CONTROL_PERIOD
    for name in ("period", "damping", "manipulability_damping", "clik", "position_gain", "orientation_gain",
                 "feed_robot_to_dmp", "servo_time_constant", "log_capacity", "limit_avoidance_gain"):
        assert _default(robot.run_loop, name) == getattr(loop, name), name
    for name in ("damping", "manipulability_damping", "threshold"):
        assert _default(robot.KinematicChain.ik_velocity, name) == getattr(loop, name), name
    assert _default(robot.KinematicChain.inverse_kinematics, "tolerance") == _robot.IK_TOLERANCE
    assert _default(robot.KinematicChain.inverse_kinematics, "max_iterations") == _robot.IK_MAX_ITERATIONS
    # The one difference, on purpose: the C++ loop drives an arm at its clock, run_loop a simulated one back to back.
    assert loop.wall_clock and loop.realtime
    assert not _default(robot.run_loop, "wall_clock") and not _default(robot.run_loop, "realtime")
