"""Shaping through the Python API (docs/shaping.md): obstacles, cones, velocity limits,
via-points; their errors, the model file and what rollout(...) restores."""

import copy
import pickle

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import qdmp
from qdmp import quat


def min_jerk(s):
    return s ** 3 * (10 - 15 * s + 6 * s * s)


def line_demo(start=(0.0, 0.0, 0.0), end=(0.5, 0.0, 0.0), bump=0.0, n=501):
    t = np.linspace(0.0, 1.0, n)
    m = min_jerk(t)[:, None]
    y = np.asarray(start) + m * (np.asarray(end) - np.asarray(start))
    y[:, 1] += bump * np.sin(np.pi * m[:, 0]) ** 2
    return t, y


def rotation(angle, axis):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    return np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * axis])


def cone_demo(start, goal, bump, n=501):
    """The tool's z axis turns from world z by `start` to `goal` about x, with a bump of `bump` about y."""
    t = np.linspace(0.0, 1.0, n)
    m = min_jerk(t)
    q = np.array([quat.mul(rotation(bump * np.sin(np.pi * mi) ** 2, [0, 1, 0]),
                           rotation(start + mi * (goal - start), [1, 0, 0])) for mi in m])
    return t, q


@pytest.fixture(scope="module")
def position():
    t, y = line_demo()
    return qdmp.PositionDMP().fit(t, y)


@pytest.fixture(scope="module")
def cartesian():
    t, y = line_demo(bump=0.1)
    _, q = cone_demo(0.0, 0.8, 0.4)
    return qdmp.CartesianDMP().fit(t, y, q)


# ---- obstacles ---------------------------------------------------------------

@pytest.mark.parametrize("obstacle", [
    qdmp.SphereObstacle([0.25, 0.0, 0.0], 0.05),
    qdmp.SphereObstacle([0.063, 0.0, 0.0], 0.05),  # 3 mm from the start
    qdmp.Superquadric([0.25, 0.01, 0.0], [0.04, 0.08, 0.03], [8, 8, 4], rotation(0.6, [1, 2, 0.5])),
])
def test_obstacle_on_the_path_is_kept_clear_and_the_goal_reached(position, obstacle):
    free = position.rollout(duration=3.0)
    assert min(obstacle.distance(y) for y in free.y) < 0.0
    run = position.rollout(duration=3.0, obstacles=[obstacle])
    assert min(obstacle.distance(y) for y in run.y) > 0.0
    assert np.linalg.norm(run.y[-1] - [0.5, 0.0, 0.0]) < 1e-3
    assert position.obstacles == []  # rollout(obstacles=...) is for that rollout only


def test_obstacles_in_step_moved_every_cycle(position):
    dmp = copy.copy(position)
    dmp.reset()
    closest = np.inf
    for k in range(1, 3001):
        ball = qdmp.SphereObstacle([0.3, min(-0.15 + 0.2e-3 * k, 0.15), 0.0], 0.04)
        dmp.set_obstacles([ball])
        s = dmp.step(1e-3)
        closest = min(closest, ball.distance(s.y))
    assert closest > 0.0
    assert np.linalg.norm(dmp.sample.y - [0.5, 0.0, 0.0]) < 1e-3
    assert len(dmp.obstacles) == 1 and isinstance(dmp.obstacles[0], qdmp.Superquadric)


def test_cartesian_obstacles_and_cones(cartesian):
    ball = qdmp.SphereObstacle([0.25, 0.1, 0.0], 0.04)
    cone = qdmp.OrientationCone([0, 0, 1], [0, 0, 1], max_angle=0.9, reach=0.1)
    run = cartesian.rollout(duration=3.0, obstacles=[ball], cones=[cone])
    assert min(ball.distance(y) for y in run.y) > 0.0
    assert max(cone.angle(q) for q in run.q) < 0.9
    assert np.linalg.norm(run.y[-1] - [0.5, 0.0, 0.0]) < 1e-3


@given(x=st.floats(0.1, 0.4), side=st.floats(-0.03, 0.03), radius=st.floats(0.02, 0.07))
@settings(max_examples=15, deadline=None)
def test_any_sphere_on_the_line_is_avoided(position, x, side, radius):
    ball = qdmp.SphereObstacle([x, side, 0.0], radius)
    if ball.distance([0.0, 0.0, 0.0]) <= 0.0 or ball.distance([0.5, 0.0, 0.0]) <= 0.0:
        return
    run = position.rollout(duration=3.0, obstacles=[ball])
    assert min(ball.distance(y) for y in run.y) > 0.0
    assert np.linalg.norm(run.y[-1] - [0.5, 0.0, 0.0]) < 1e-3


def test_obstacle_errors_name_what_is_wrong(position):
    with pytest.raises(ValueError, match=r"obstacles\[0\]: holds the goal"):
        position.set_obstacles([qdmp.SphereObstacle([0.5, 0.0, 0.01], 0.05)])
    with pytest.raises(ValueError, match=r"obstacles\[1\]: must be a qdmp.SphereObstacle"):
        position.set_obstacles([qdmp.SphereObstacle([0.2, 0.3, 0.0], 0.01), (0.2, 0.0, 0.0)])
    with pytest.raises(ValueError, match="radius"):
        qdmp.SphereObstacle([0, 0, 0], -1.0)
    with pytest.raises(ValueError, match="exponents"):
        qdmp.Superquadric([0, 0, 0], [1, 1, 1], [1, 2, 2])
    with pytest.raises(ValueError, match="center"):
        qdmp.SphereObstacle([0, 0], 0.1)
    with pytest.raises(ValueError, match="obstacles: need a 3-D position DMP"):
        qdmp.PositionDMP().fit(*line_demo()[:1], line_demo()[1][:, :2]).set_obstacles(
            [qdmp.SphereObstacle([5, 5, 5], 0.1)])
    assert position.obstacles == []
    ori = qdmp.OrientationDMP().fit(*cone_demo(0.0, 0.5, 0.0))
    assert not hasattr(ori, "set_obstacles")  # an orientation DMP has no position to keep clear
    with pytest.raises(TypeError, match="obstacles"):
        ori.rollout(obstacles=[qdmp.SphereObstacle([0, 0, 0], 0.1)])


# ---- cones -------------------------------------------------------------------

@pytest.mark.parametrize("formulation", ["error", "ude"])
def test_cone_holds_the_tool_axis_with_omega_continuous(formulation):
    t, q = cone_demo(np.radians(25), np.radians(20), np.radians(50))
    cone = qdmp.OrientationCone([0, 0, 1], [0, 0, 1], max_angle=np.radians(30), reach=0.1)
    assert max(cone.angle(qi) for qi in q) > np.radians(45)
    dmp = qdmp.OrientationDMP(formulation=formulation).fit(t, q, ude_max_amplification=np.inf)
    run = dmp.rollout(duration=3.0, cones=[cone])
    assert max(cone.angle(qi) for qi in run.q) < np.radians(30)
    assert np.linalg.norm(quat.error(q[-1], run.q[-1])) < 1e-3
    jumps = np.linalg.norm(np.diff(run.omega, axis=0), axis=1)
    bound = 1e-3 * np.maximum(np.linalg.norm(run.domega[1:], axis=1), np.linalg.norm(run.domega[:-1], axis=1))
    assert np.all(jumps <= 2 * bound + 1e-9)
    assert dmp.cones == []


def test_cone_errors():
    dmp = qdmp.OrientationDMP().fit(*cone_demo(0.1, 0.3, 0.0))
    with pytest.raises(ValueError, match=r"cones\[0\]: does not hold the goal"):
        dmp.set_cones([qdmp.OrientationCone([0, 0, 1], [0, 0, 1], max_angle=0.25, reach=0.05)])
    with pytest.raises(ValueError, match="reach"):
        qdmp.OrientationCone([0, 0, 1], [0, 0, 1], max_angle=0.3, reach=0.5)
    with pytest.raises(ValueError, match="world_axis"):
        qdmp.OrientationCone([0, 0, 1], [0, 0, 0], max_angle=0.3)
    with pytest.raises(ValueError, match="max_angle"):
        qdmp.OrientationCone([0, 0, 1], [0, 0, 1], max_angle=4.0)
    with pytest.raises(ValueError, match="cones: must be a list"):
        dmp.set_cones(qdmp.OrientationCone([0, 0, 1], [0, 0, 1], max_angle=0.5))


# ---- limits ------------------------------------------------------------------

def test_speed_limit_keeps_the_path_and_reaches_the_goal():
    t, y = line_demo(bump=0.15)
    dmp = qdmp.PositionDMP().fit(t, y)
    free = dmp.rollout(dt=5e-4, duration=2.0)
    peak = np.linalg.norm(free.yd, axis=1).max()
    dmp.set_limits(max_velocity=0.5 * peak)
    assert dmp.limits == {"max_velocity": pytest.approx(0.5 * peak), "max_angular_velocity": None,
                          "max_acceleration": None, "max_angular_acceleration": None}
    run = dmp.rollout(duration=5.0)
    assert np.linalg.norm(run.yd, axis=1).max() <= 1.01 * 0.5 * peak
    assert np.linalg.norm(run.y[-1] - y[-1]) < 1e-3
    # the same path: each sample within 1 mm of the unlimited run's polyline
    for p in run.y[::25]:
        assert np.min(np.linalg.norm(free.y - p, axis=1)) < 1e-3
    dmp.set_limits()
    assert set(dmp.limits.values()) == {None}
    with pytest.raises(ValueError, match="max_velocity"):
        dmp.set_limits(max_velocity=0.0)
    with pytest.raises(ValueError, match="max_angular_velocity"):
        dmp.set_limits(max_angular_velocity=float("nan"))


@pytest.mark.parametrize("formulation", ["error", "ude"])
def test_acceleration_limits_slow_the_run_uniformly(formulation):
    t, y = line_demo(bump=0.15)
    _, q = cone_demo(0.0, 1.2, 0.5)
    dmp = qdmp.CartesianDMP(formulation=formulation).fit(t, y, q)
    free = dmp.rollout(dt=5e-4, duration=3.0)
    linear, angular = np.linalg.norm(free.ydd, axis=1).max(), np.linalg.norm(free.domega, axis=1).max()
    dmp.set_limits(max_acceleration=0.4 * linear, max_angular_acceleration=0.6 * angular)
    run = dmp.rollout(duration=8.0)
    assert np.linalg.norm(run.ydd, axis=1).max() <= 1.01 * 0.4 * linear
    assert np.linalg.norm(run.domega, axis=1).max() <= 1.01 * 0.6 * angular
    by_difference = np.linalg.norm(np.diff(run.yd, axis=0), axis=1).max() / 1e-3
    assert by_difference <= 1.01 * 0.4 * linear
    assert np.linalg.norm(run.y[-1] - y[-1]) < 1e-3
    for p in run.y[::25]:
        assert np.min(np.linalg.norm(free.y - p, axis=1)) < 1e-3
    with pytest.raises(ValueError, match="max_acceleration"):
        dmp.set_limits(max_acceleration=-1.0)


def test_angular_speed_limit():
    dmp = qdmp.OrientationDMP().fit(*cone_demo(0.0, 1.5, 0.6))
    peak = np.linalg.norm(dmp.rollout(duration=2.0).omega, axis=1).max()
    dmp.set_limits(max_angular_velocity=0.4 * peak)
    run = dmp.rollout(duration=6.0)
    assert np.linalg.norm(run.omega, axis=1).max() <= 1.01 * 0.4 * peak
    assert np.linalg.norm(quat.error(dmp.model.goal, run.q[-1])) < 1e-3


# ---- via-points --------------------------------------------------------------

def test_via_points_are_passed_and_then_removed(cartesian):
    dmp = copy.copy(cartesian)
    free = dmp.rollout(duration=2.0)
    k = 400
    y_via = free.y[k] + [0.0, 0.05, 0.0]
    q_via = quat.mul(rotation(np.radians(15), [0, 0.3, 1]), free.q[k])
    run = dmp.rollout(duration=2.0, via_points=[(0.4, y_via, q_via)])
    assert np.linalg.norm(run.y[k] - y_via) < 1e-4
    assert np.linalg.norm(quat.error(q_via, run.q[k])) < 1e-3
    assert np.linalg.norm(run.y[-1] - free.y[-1]) < 1e-4
    assert dmp.via_points == []
    dmp.set_via_points([(0.4, y_via, None), (0.9, None, q_via)])
    assert [p[0] for p in dmp.via_points] == [0.4, 0.9]
    dmp.set_via_points([])
    back = dmp.rollout(duration=2.0)
    np.testing.assert_array_equal(back.y, free.y)


def test_via_point_errors(cartesian, position):
    with pytest.raises(ValueError, match=r"via_points\[0\]: needs a position, an orientation or both"):
        cartesian.set_via_points([(0.5, None, None)])
    with pytest.raises(ValueError, match=r"via_points\[0\].time"):
        cartesian.set_via_points([(-1.0, [0, 0, 0], None)])
    with pytest.raises(ValueError, match=r"via_points\[0\]: must be a tuple \(t, y\)"):
        position.set_via_points([(0.5, [0, 0, 0], None)])
    with pytest.raises(ValueError, match="via_points: must be a list"):
        position.set_via_points((0.5, [0, 0, 0]))
    ude = qdmp.OrientationDMP(formulation="ude").fit(*cone_demo(0.0, 0.5, 0.0))
    with pytest.raises(ValueError, match="formulation='error'"):
        ude.set_via_points([(0.5, [1, 0, 0, 0])])


# ---- what is saved -----------------------------------------------------------

def test_limits_and_cones_are_saved_obstacles_are_not(tmp_path, cartesian):
    dmp = copy.copy(cartesian)
    dmp.set_limits(max_velocity=0.3, max_acceleration=2.0)
    cone = qdmp.OrientationCone([0, 0, 1], [0, 0, 1], max_angle=1.2)
    dmp.set_cones([cone])
    dmp.set_obstacles([qdmp.SphereObstacle([0.25, 0.3, 0.0], 0.04)])
    path = tmp_path / "shaped.json"
    qdmp.save(dmp, path)
    back = qdmp.load(path)
    assert back.limits["max_velocity"] == pytest.approx(0.3) and back.limits["max_acceleration"] == 2.0
    assert len(back.cones) == 1 and back.cones[0].max_angle == pytest.approx(1.2)
    assert back.obstacles == []
    unpickled = pickle.loads(pickle.dumps(dmp))
    assert unpickled.limits == dmp.limits
    a = back.rollout(duration=1.0)
    dmp.set_obstacles([])
    b = dmp.rollout(duration=1.0)
    np.testing.assert_allclose(a.y, b.y, atol=1e-12)


def test_scene_plot_draws_obstacles_and_via_points(tmp_path, cartesian):
    pytest.importorskip("matplotlib")
    import qdmp.plot

    ball = qdmp.SphereObstacle([0.25, 0.1, 0.0], 0.04)
    box = qdmp.Superquadric([0.4, -0.05, 0.0], [0.02, 0.03, 0.04], [6, 6, 4], margin=0.0)
    run = cartesian.rollout(duration=2.0, obstacles=[ball, box])
    points = [(0.4, [0.2, 0.15, 0.02], None)]
    fig = qdmp.plot.scene(run, obstacles=[ball, box], via_points=points, path=str(tmp_path / "scene.png"))
    ax = fig.axes[0]
    assert len(ax.collections) >= 3  # two bodies, a margin's wire frame, the via-point marker
    assert (tmp_path / "scene.png").stat().st_size > 0
    qdmp.plot.close(fig)
    fig = qdmp.plot.frames(run, obstacles=[ball], via_points=points)
    qdmp.plot.close(fig)
    with pytest.raises(ValueError, match="rollout: needs 3-D positions"):
        qdmp.plot.scene(qdmp.OrientationDMP().fit(*cone_demo(0.0, 0.5, 0.0)).rollout())
