"""qdmp.robot: LWR4+ kinematics against finite differences, IK, limits, URDF, and the loop."""

import os

import numpy as np
import pytest

import qdmp
from qdmp import quat
from qdmp.robot import EXPERIMENT_SEED, KinematicChain, LWR4p, run_loop

DATA = os.path.join(os.path.dirname(__file__), "..", "data")


@pytest.fixture(scope="module")
def arm():
    return LWR4p()


@pytest.fixture(scope="module")
def experiment_demo():
    return qdmp.robot.experiment_demo()


def test_fk_at_zero(arm):
    p, q = arm.fk(np.zeros(7))
    assert np.allclose(p, [0, 0, 1.1785]) and np.allclose(q, [1, 0, 0, 0])
    assert arm.jacobian(np.zeros(7)).shape == (6, 7)


def test_jacobian_against_finite_differences(arm):
    rng = np.random.default_rng(0)
    q = rng.uniform(-1.5, 1.5, 7)
    J = arm.jacobian(q)
    h = 1e-6
    for j in range(7):
        dq = np.zeros(7)
        dq[j] = h
        (pa, qa), (pb, qb) = arm.fk(q + dq), arm.fk(q - dq)
        if qa @ qb < 0:
            qa = -qa
        assert np.allclose(J[:3, j], (pa - pb) / (2 * h), atol=1e-8)
        assert np.allclose(J[3:, j], quat.error(qa, qb) / (2 * h), atol=1e-8)


def test_ik_velocity_reproduces_the_twist(arm):
    q = EXPERIMENT_SEED
    v, w = np.array([0.02, -0.01, 0.03]), np.array([0.3, 0.1, -0.2])
    qdot = arm.ik_velocity(q, v, w, damping=1e-7)
    assert np.allclose(arm.jacobian(q) @ qdot, np.r_[v, w], atol=1e-9)


def test_limits_are_flagged(arm):
    qdot, scaled, clamped = arm.apply_limits(np.zeros(7), np.full(7, 10.0), 1e-3)
    assert scaled and not clamped
    assert np.all(np.abs(qdot) <= arm.limits["velocity"] + 1e-12)


def test_urdf_chain_matches(arm):
    chain = KinematicChain.from_urdf(os.path.join(DATA, "lwr4p.urdf"), "base", "flange")
    q = np.linspace(-1, 1, 7)
    assert np.allclose(chain.fk(q)[0], arm.fk(q)[0])
    with pytest.raises(ValueError, match="tip_link"):
        KinematicChain.from_urdf(os.path.join(DATA, "lwr4p.urdf"), "base", "nowhere")


@pytest.mark.parametrize("change, message", [
    (('<axis xyz="0 0 1"/>', '<axis xyz="0 0 0"/>'), "joint 'joint1' has no rotation axis"),
    (('velocity="1.9198621771937625"', 'velocity="0"'), "joint 'joint1' needs a velocity limit > 0"),
    (('velocity="1.9198621771937625"', 'velocity="-2"'), "joint 'joint1' needs a velocity limit > 0"),
])
def test_a_urdf_joint_without_an_axis_or_a_velocity_limit_is_refused(tmp_path, change, message):
    text = open(os.path.join(DATA, "lwr4p.urdf"), encoding="utf-8").read()
    old, new = change
    assert old in text
    path = tmp_path / "arm.urdf"
    path.write_text(text.replace(old, new, 1))
    with pytest.raises(ValueError, match=message):
        KinematicChain.from_urdf(str(path), "base", "flange")


def test_a_continuous_urdf_joint_without_a_limit_element_is_refused(tmp_path):
    text = open(os.path.join(DATA, "lwr4p.urdf"), encoding="utf-8").read()
    start = text.index('<joint name="joint1"')
    end = text.index("</joint>", start)
    joint = text[start:end]
    limit = joint[joint.index("<limit"):joint.index("/>", joint.index("<limit")) + 2]
    path = tmp_path / "arm.urdf"
    path.write_text(text[:start] + joint.replace('type="revolute"', 'type="continuous"').replace(limit, "") + text[end:])
    with pytest.raises(ValueError, match="joint 'joint1' needs a velocity limit > 0 .*got none"):
        KinematicChain.from_urdf(str(path), "base", "flange")


def test_dh_chain_and_bad_input():
    chain = KinematicChain([[0, 0, 0.5, 0], [0.3, 0, 0, 0]], lower=[-3, -3], upper=[3, 3], velocity=[1, 1])
    assert chain.dof == 2
    assert np.allclose(chain.fk([0, 0])[0], [0.3, 0, 0.5])
    with pytest.raises(ValueError, match="dh"):
        KinematicChain([[0, 0, 0.5]], lower=[-1], upper=[1], velocity=[1])
    with pytest.raises(ValueError, match="q"):
        chain.fk([0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="limits"):
        KinematicChain([[0, 0, 0.5, 0]], lower=[1], upper=[-1], velocity=[1])


@pytest.mark.parametrize("formulation", ["error", "ude"])
def test_experiment_holds_the_position_and_follows_the_dmp(arm, experiment_demo, formulation):
    dmp = qdmp.OrientationDMP(formulation=formulation).fit(experiment_demo.t, experiment_demo.q)
    q0 = qdmp.robot.experiment_start(arm, dmp.model.q0)
    assert np.allclose(arm.fk(q0)[0], arm.fk(EXPERIMENT_SEED)[0], atol=1e-9)
    r = run_loop(dmp, arm, q0)
    drift = np.linalg.norm(r.position - r.position[0], axis=1).max()
    gap = np.linalg.norm(quat.error(r.q_dmp, r.orientation), axis=1).max()
    print(f"{formulation}: drift {drift:.2e} m, gap {gap:.2e} rad; {r.timing['summary']}")
    assert drift < 1e-3 and gap < 1e-3
    assert r.q_joints.shape == (5001, 7) and not r.limit_flags.any()
    assert r.timing["cycles"] == 5001 and r.timing["compute_median_s"] > 0


def test_loop_with_a_cartesian_dmp(arm, experiment_demo):
    p, _ = arm.fk(EXPERIMENT_SEED)
    demo = experiment_demo
    y = p + np.outer(np.linspace(0, 1, len(demo.t)) ** 2, [0.03, 0.02, -0.03])
    dmp = qdmp.CartesianDMP(30).fit(demo.t, y, demo.q)
    q0 = arm.inverse_kinematics(p, demo.q[0], EXPERIMENT_SEED)
    r = run_loop(dmp, arm, q0)
    assert np.linalg.norm(r.position - r.y_dmp, axis=1).max() < 1e-3


def test_run_loop_rejects_bad_arguments(arm, experiment_demo):
    dmp = qdmp.OrientationDMP(10).fit(experiment_demo.t, experiment_demo.q)
    with pytest.raises(ValueError, match="robot"):
        run_loop(dmp, "kuka", np.zeros(7))
    with pytest.raises(ValueError, match="q_joints0"):
        run_loop(dmp, arm, np.zeros(6))
    with pytest.raises(ValueError, match="period"):
        run_loop(dmp, arm, np.zeros(7), period=0.0)
    with pytest.raises(ValueError, match="orientation_gain"):
        run_loop(dmp, arm, np.zeros(7), orientation_gain=5000.0)


def test_a_start_outside_the_limits_is_refused_naming_the_joint(arm, experiment_demo):
    dmp = qdmp.OrientationDMP(10).fit(experiment_demo.t, experiment_demo.q)
    q0 = qdmp.robot.experiment_start(arm, dmp.model.q0)
    q0[1] = arm.limits["upper"][1] + 0.3
    with pytest.raises(ValueError, match=r"q_joints0: joint 2 is at .* outside its limits"):
        run_loop(dmp, arm, q0)


@pytest.mark.parametrize("offset", [-0.3, -1e-3, 0.0, 0.3])
def test_a_command_respects_position_and_velocity_limits_together(arm, offset):
    lim = arm.limits
    q = np.zeros(7)
    q[3] = lim["upper"][3] + offset  # at, just inside or (for the check itself) past the limit
    qdot = np.full(7, 50.0)
    limited, scaled, clamped = arm.apply_limits(q, qdot, 1e-3)
    assert scaled and np.all(np.abs(limited) <= lim["velocity"] + 1e-12)
    if offset <= 0.0:
        assert q[3] + 1e-3 * limited[3] <= lim["upper"][3] + 1e-12
        assert clamped == (offset > -1e-3 * lim["velocity"][3])  # only where one step would pass the limit
    else:  # outside: moved back, at most at the velocity limit
        assert limited[3] == pytest.approx(-lim["velocity"][3])


def _coming_to_rest(q_joints, servo, period=1e-3):
    """Where a first-order servo's joints stop if zero is commanded after the last logged reading."""
    coast = 1.0 / np.expm1(period / servo)
    return q_joints + coast * np.diff(q_joints, axis=0, prepend=q_joints[:1])


@pytest.mark.parametrize("servo", [0.005, 0.02, 0.1, 0.2])
@pytest.mark.parametrize("kind", ["into a limit", "against a limit at speed"])
def test_the_limits_hold_for_where_a_lagging_servo_goes(arm, servo, kind):
    # A motion that drives joint 1 into its lower limit (the plain damped
    # pseudo-inverse, no null-space help), run on an arm whose servo lags:
    # the joints, and where they come to rest, never pass a limit.
    q0 = np.array([-2.917, -0.024, 1.659, 1.559, 0.988, -0.959, 0.214])
    p0, o0 = arm.fk(q0)
    duration = 2.0 if kind == "into a limit" else 0.5
    t = np.linspace(0.0, duration, 1001)
    s = t / duration
    y = p0 + np.outer(10 * s ** 3 - 15 * s ** 4 + 6 * s ** 5, [-0.0675, -0.0675, 0.1156])
    dmp = qdmp.CartesianDMP(30).fit(t, y, np.tile(o0, (len(t), 1)))
    r = run_loop(dmp, arm, q0, limit_avoidance_gain=0.0, servo_time_constant=servo, duration=duration + 0.5)
    lim = arm.limits
    assert r.limit_flags.any()
    for q in (r.q_joints, _coming_to_rest(r.q_joints, servo)):
        assert np.all(q >= lim["lower"] - 1e-9) and np.all(q <= lim["upper"] + 1e-9), \
            (np.min(q - lim["lower"]), np.min(lim["upper"] - q))
    assert np.all(np.abs(r.qdot) <= lim["velocity"] + 1e-12)


def test_an_orientation_motion_from_near_a_joint_limit_keeps_the_task_while_the_joint_is_held(arm):
    # Reachable orientation motions (the goal pose has an IK solution inside
    # the limits) from starts 0.03 rad from a joint limit: where the motion
    # drives that joint into its limit, it is held there and the other six
    # keep the task, with or without the null-space term: the arm follows the
    # DMP and the flange stays where it was.
    lim = arm.limits
    rng = np.random.default_rng(7)
    held = 0
    for _ in range(12):
        joint, side, axis = int(rng.integers(0, 7)), rng.random() < 0.5, rng.normal(size=3)
        q0 = np.array(EXPERIMENT_SEED, dtype=float)
        q0[joint] = lim["upper"][joint] - 0.03 if side else lim["lower"][joint] + 0.03
        p0, o0 = arm.fk(q0)
        goal = quat.mul(quat.exp(0.3 * axis / np.linalg.norm(axis)), o0)
        try:
            arm.inverse_kinematics(p0, goal, q0)
        except ValueError:
            continue  # not reachable inside the limits: not this test's case
        t = np.linspace(0.0, 2.0, 1001)
        s = t / 2.0
        left = 1.0 - (10 * s ** 3 - 15 * s ** 4 + 6 * s ** 5)
        q = quat.mul(quat.exp(-0.5 * np.outer(left, quat.error(goal, o0))), np.tile(goal, (len(t), 1)))
        dmp = qdmp.OrientationDMP(30).fit(t, q)
        for gain in (0.0, 1.0):
            r = run_loop(dmp, arm, q0, duration=2.5, limit_avoidance_gain=gain)
            held += int(r.limit_flags.any())
            lag = np.linalg.norm(quat.error(r.q_dmp, quat.same_hemisphere(r.orientation, r.q_dmp)), axis=1)
            assert lag.max() < 1e-3 and np.linalg.norm(r.position - p0, axis=1).max() < 1e-4
            assert np.all(r.q_joints >= lim["lower"] - 1e-12) and np.all(r.q_joints <= lim["upper"] + 1e-12)
    assert held >= 4  # the cases where a joint sat at its limit


def test_redundancy_keeps_a_reachable_motion_off_a_joint_limit(arm):
    # Joint 1 starts 0.05 rad from its lower limit, and the damped
    # pseudo-inverse drives it into the limit (it stopped the flange 0.2 m
    # short while the limits were only clamped after the IK). Held there, the
    # other joints complete the motion; the null-space projection keeps the
    # joint off its limit altogether.
    q0 = np.array([-2.917, -0.024, 1.659, 1.559, 0.988, -0.959, 0.214])
    p0, o0 = arm.fk(q0)
    t = np.linspace(0.0, 2.0, 2001)
    s = t / 2.0
    y = p0 + np.outer(10 * s ** 3 - 15 * s ** 4 + 6 * s ** 5, [-0.0675, -0.0675, 0.1156])
    dmp = qdmp.CartesianDMP(30).fit(t, y, np.tile(o0, (len(t), 1)))
    plain = run_loop(dmp, arm, q0, limit_avoidance_gain=0.0)
    avoid = run_loop(dmp, arm, q0)
    assert plain.limit_flags.any() and np.linalg.norm(plain.position[-1] - y[-1]) < 1e-3
    assert not avoid.limit_flags.any() and np.linalg.norm(avoid.position[-1] - y[-1]) < 1e-3
    lim = arm.limits
    for r in (plain, avoid):
        assert np.all(r.q_joints >= lim["lower"] - 1e-12) and np.all(r.q_joints <= lim["upper"] + 1e-12)
        assert np.all(np.abs(r.qdot) <= lim["velocity"] + 1e-12)
