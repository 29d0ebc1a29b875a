"""Motions that turn a full turn or more relative to their goal (screwing,
valve turning): followed by the error formulation, refused by Ude's, which
also refuses a demo short of a full turn that its (8) would leave."""

import re

import numpy as np
import pytest

import qdmp
from qdmp import quat

AXIS = np.array([0.2, -0.3, 1.0]) / np.linalg.norm([0.2, -0.3, 1.0])
GOAL = quat.exp(np.array([0.3, 0.3, 0.0]))


def screw(turn, duration=1.5, rate=500):
    """`turn` radians about AXIS toward GOAL, minimum jerk, with a sideways sway."""
    t = np.linspace(0.0, duration, int(duration * rate) + 1)
    u = t / duration
    left = 1.0 - u ** 3 * (10.0 - 15.0 * u + 6.0 * u ** 2)
    side = np.cross(AXIS, [1.0, 0.0, 0.0])
    side /= np.linalg.norm(side)
    e = turn * left[:, None] * AXIS + 0.3 * (np.sin(np.pi * u) ** 2)[:, None] * side
    q = quat.mul(quat.exp(-0.5 * e), np.tile(GOAL, (len(t), 1)))  # Q = exp(-e/2) Qg
    return t, q


def turned_about(q, axis):
    """The sum of the interval rotations of sampled quaternions about an axis."""
    q = quat.make_continuous(q)
    return float((quat.error(q[1:], q[:-1]) @ axis).sum())


@pytest.mark.parametrize("degrees", [360, 370, 720])
def test_the_error_formulation_follows_a_multi_turn_demo(degrees):
    turn = np.radians(degrees)
    t, q = screw(turn)
    dmp = qdmp.OrientationDMP(50).fit(t, q)
    assert dmp.model.e0 @ AXIS == pytest.approx(turn, abs=1e-6)
    tr = dmp.rollout(dt=2e-3)
    angle = np.linalg.norm(quat.error(quat.make_continuous(tr.q), q), axis=1)
    assert angle.max() < 0.02
    assert turned_about(tr.q, AXIS) == pytest.approx(turned_about(q, AXIS), abs=0.01)
    # a new goal 0.2 rad further about the axis: the demo's turns and 0.2 more
    goal = quat.mul(quat.exp(0.1 * AXIS), GOAL)
    tr = dmp.rollout(dt=2e-3, goal=goal)
    assert turned_about(tr.q, AXIS) == pytest.approx(turned_about(q, AXIS) + 0.2, abs=0.02)
    assert np.linalg.norm(quat.error(goal, quat.same_hemisphere(tr.q[-1], goal))) < 2e-3
    # saved and loaded, the turns are kept
    again = qdmp.io.from_dict(qdmp.io.to_dict(dmp))
    assert np.array_equal(again.model.e0, dmp.model.e0)


@pytest.mark.parametrize("degrees", [360, 370, 720])
def test_ude_refuses_a_full_turn_and_names_the_limit(degrees):
    t, q = screw(np.radians(degrees))
    dmp = qdmp.OrientationDMP(50, formulation="ude")
    with pytest.raises(ValueError, match=r"^q: turns .* full turn.*formulation='error'"):
        dmp.fit(t, q)
    assert not dmp.is_fitted


def largest_deviation(tr, q, dt, t=None):
    """The largest angle between the rollout and the demo at the demo's samples (times t, default 500 Hz)."""
    t = np.arange(len(q)) / 500.0 if t is None else np.asarray(t) - t[0]
    rows = np.minimum(np.round(t / dt).astype(int), len(tr.q) - 1)
    return float(np.linalg.norm(quat.error(quat.same_hemisphere(tr.q[rows], q), q), axis=1).max())


def test_ude_follows_a_screw_short_of_the_limit():
    t, q = screw(np.radians(200))
    dmp = qdmp.OrientationDMP(50, formulation="ude").fit(t, q)
    assert dmp.model.e0 @ AXIS == pytest.approx(np.radians(200), abs=1e-6)
    assert largest_deviation(dmp.rollout(dt=1e-3), q, 1e-3) < 0.01


@pytest.mark.parametrize("degrees", [300, 340, 355])
def test_ude_refuses_a_demo_its_formulation_would_leave(degrees):
    """Short of a full turn, (8) is unstable across its path where |e_Q| is large: refused, naming the
    limit; with the check off the rollout shows why (the error formulation follows the same demo)."""
    t, q = screw(np.radians(degrees))
    dmp = qdmp.OrientationDMP(50, formulation="ude")
    with pytest.raises(ValueError, match=r"^q: along this demo the classic formulation \(8\) would amplify a deviation "
                                         r"across its path .*-fold \(ude_max_amplification = 50\).*2\.53 rad.*"
                                         r"formulation='error'"):
        dmp.fit(t, q)
    assert not dmp.is_fitted
    dmp.fit(t, q, ude_max_amplification=float("inf"),
              ude_max_deviation=float("inf"))
    assert largest_deviation(dmp.rollout(dt=1e-3), q, 1e-3) > 1.0
    error = qdmp.OrientationDMP(50).fit(t, q)
    assert largest_deviation(error.rollout(dt=1e-3), q, 1e-3) < 0.01


def test_the_amplification_limit_is_checked_and_reaches_the_cartesian_fit():
    t, q = screw(np.radians(300))
    with pytest.raises(ValueError, match=r"^ude_max_amplification: must be >= 1"):
        qdmp.OrientationDMP(20, formulation="ude").fit(t, q, ude_max_amplification=0.5)
    with pytest.raises(ValueError, match=r"^ude_max_amplification: must be a number"):
        qdmp.OrientationDMP(20, formulation="ude").fit(t, q, ude_max_amplification="many")
    y = np.outer(t, [0.1, 0.0, 0.0])
    with pytest.raises(ValueError, match=r"would amplify a deviation"):
        qdmp.CartesianDMP(20, formulation="ude").fit(t, y, q)
    qdmp.CartesianDMP(20, formulation="ude").fit(t, y, q, ude_max_amplification=1e12, ude_max_deviation=float("inf"))


def path_length(tr):
    """The angle turned along a rollout: the integral of |omega|."""
    speed = np.linalg.norm(tr.omega, axis=1)
    return float(np.sum(0.5 * (speed[1:] + speed[:-1]) * np.diff(tr.t)))


@pytest.mark.parametrize("formulation", ["error", "ude"])
def test_a_goal_at_the_start_moves_nothing_and_one_nearby_little(formulation):
    """The embedded demo turns 191 degrees: asked to stay at its start (either sign), the DMP stays; a goal a
    few degrees away is reached turning a few degrees, not a whole turn the demo does not have."""
    demo = qdmp.default_demo()
    dmp = qdmp.OrientationDMP(50, formulation=formulation).fit(demo.t, demo.q)
    for goal in (demo.q[0], -demo.q[0]):
        assert path_length(dmp.rollout(goal=goal)) < 1e-9
    cartesian = qdmp.CartesianDMP(50, formulation=formulation).fit(demo.t, demo.poses)
    tr = cartesian.rollout(y_goal=demo.y[0], q_goal=-demo.q[0])
    assert path_length(tr) < 1e-9
    assert np.abs(tr.y - demo.y[0]).max() < 1e-12
    rng = np.random.default_rng(4)
    for degrees in (1.0, 2.0, 5.0, 10.0):
        axis = rng.normal(size=3)
        goal = quat.mul(quat.exp(0.5 * np.radians(degrees) * axis / np.linalg.norm(axis)), demo.q[0])
        tr = dmp.rollout(goal=goal)
        assert path_length(tr) < 8.0 * np.radians(degrees)
        assert np.linalg.norm(quat.error(goal, quat.same_hemisphere(tr.q[-1], goal))) < 2e-3


@pytest.mark.parametrize("formulation", ["error", "ude"])
def test_the_trained_goal_of_either_sign_gives_the_demos_own_run(formulation):
    demo = qdmp.default_demo()
    dmp = qdmp.OrientationDMP(50, formulation=formulation).fit(demo.t, demo.q)
    plain = dmp.rollout()
    for goal in (dmp.model.goal, -dmp.model.goal):
        assert np.abs(dmp.rollout(goal=goal).q - plain.q).max() < 1e-12


@pytest.mark.parametrize("degrees", [360, 370, 720])
def test_a_goal_at_the_start_of_a_multi_turn_demo_turns_its_whole_turns(degrees):
    t, q = screw(np.radians(degrees))
    dmp = qdmp.OrientationDMP(50).fit(t, q)
    whole = 2.0 * np.pi * np.floor(degrees / 360.0 + 0.125)
    tr = dmp.rollout(goal=q[0])
    assert path_length(tr) == pytest.approx(whole, abs=0.15)
    assert np.linalg.norm(quat.error(q[0], quat.same_hemisphere(tr.q[-1], q[0]))) < 2e-3


def held(degrees, hold=0.8, duration=1.6, rate=500, noise=1e-3, seed=3):
    """A demo held `degrees` from GOAL about AXIS for `hold` s, then brought there (minimum jerk), recorded with
    `noise` rad of orientation noise per sample."""
    t = np.linspace(0.0, duration, int(duration * rate) + 1)
    u = np.clip((t - hold) / (duration - hold), 0.0, 1.0)
    left = 1.0 - u ** 3 * (10.0 - 15.0 * u + 6.0 * u ** 2)
    e = np.radians(degrees) * left[:, None] * AXIS
    e += noise * np.random.default_rng(seed).normal(size=e.shape)
    return t, quat.mul(quat.exp(-0.5 * e), np.tile(GOAL, (len(t), 1)))


@pytest.mark.parametrize("degrees", [200, 220, 240])
def test_ude_refuses_a_demo_held_far_from_its_goal_that_it_would_leave(degrees):
    """Held beyond 2.53 rad, (8) is unstable along the demo's own path: the recording noise alone grows by the
    amplification the check computes, so the default limit refuses it; past the limit Ude leaves the demo and the
    error formulation follows it."""
    t, q = held(degrees)
    with pytest.raises(ValueError, match=r"would amplify a deviation across its path .*-fold "
                                         r"\(ude_max_amplification = 50\)"):
        qdmp.OrientationDMP(50, formulation="ude").fit(t, q)
    ude = qdmp.OrientationDMP(50, formulation="ude").fit(t, q, ude_max_amplification=float("inf"),
              ude_max_deviation=float("inf"))
    error = qdmp.OrientationDMP(50).fit(t, q)
    assert largest_deviation(ude.rollout(dt=1e-3), q, 1e-3) > 0.2
    assert largest_deviation(error.rollout(dt=1e-3), q, 1e-3) < 0.05


def test_ude_accepts_a_demo_held_well_inside_its_stable_region():
    t, q = held(120)
    ude = qdmp.OrientationDMP(50, formulation="ude").fit(t, q)
    assert largest_deviation(ude.rollout(dt=1e-3), q, 1e-3) < 0.05


@pytest.mark.parametrize("degrees, noise", [(175, 3e-3), (180, 1e-3), (170, 3e-3)])
def test_ude_refuses_a_noisy_demo_held_near_half_a_turn_that_its_own_run_leaves(degrees, noise):
    """Held 170-180 degrees from the goal, (8) amplifies the recording's noise 12-37-fold, under
    ude_max_amplification; how far its run then goes depends on the noise drawn (0.07-1.4 rad over ten draws),
    with these draws 0.6-0.9 rad (the paper's own case: 0.36 rad): its fit runs the model and refuses the demo;
    the error formulation follows it."""
    t, q = held(degrees, noise=noise)
    with pytest.raises(ValueError, match=r"^q: the classic formulation \(8\) leaves this demo by .* rad at t = "
                                         r".* s \(ude_max_deviation = 0\.5 rad\).*formulation='error'"):
        qdmp.OrientationDMP(50, formulation="ude").fit(t, q)
    ude = qdmp.OrientationDMP(50, formulation="ude").fit(t, q, ude_max_deviation=float("inf"))
    assert largest_deviation(ude.rollout(dt=1e-3), q, 1e-3) > 0.5
    assert largest_deviation(qdmp.OrientationDMP(50).fit(t, q).rollout(dt=1e-3), q, 1e-3) < 0.1


@pytest.mark.parametrize("seed", range(6))
def test_a_ude_model_its_fit_accepts_follows_its_demo_within_the_limit(seed):
    """Whatever Ude's fit accepts, its run from the demo's start stays within ude_max_deviation of the demo;
    also for several demos, each checked from its own start."""
    rng = np.random.default_rng(seed)
    demos = [held(float(rng.uniform(100, 185)), noise=float(rng.uniform(0, 3e-3)), seed=seed + k) for k in range(2)]
    dmp = qdmp.OrientationDMP(50, formulation="ude")
    try:
        dmp.fit(*demos[0])
    except ValueError as exc:
        assert "leaves this demo" in str(exc) or "would amplify" in str(exc)
    else:
        assert largest_deviation(dmp.rollout(dt=1e-3), demos[0][1], 1e-3) < 0.5
    try:
        dmp.fit([d[0] for d in demos], [d[1] for d in demos])
    except ValueError as exc:
        assert re.match(r"^demos\[[01]\]\.q: ", str(exc))


def test_ude_still_fits_the_embedded_demo_which_it_leaves_by_the_papers_amount():
    demo = qdmp.default_demo()
    ude = qdmp.OrientationDMP(50, formulation="ude").fit(demo.t, demo.q)
    assert 0.3 < largest_deviation(ude.rollout(dt=1e-3), demo.q, 1e-3, demo.t) < 0.5
    with pytest.raises(ValueError, match=r"^ude_max_deviation: must be a number of radians > 0"):
        qdmp.OrientationDMP(50, formulation="ude").fit(demo.t, demo.q, ude_max_deviation=-1.0)
    with pytest.raises(ValueError, match=r"leaves this demo by 0\.3"):
        qdmp.OrientationDMP(50, formulation="ude").fit(demo.t, demo.q, ude_max_deviation=0.1)


def wobbly_screw(degrees, wobble_degrees=5.0, duration=1.5, rate=500, cycles=3.0):
    """A screw recorded by hand: `degrees` about an axis that wobbles off AXIS by `wobble_degrees` (`cycles`
    times), integrated from its angular velocity, minimum jerk."""
    t = np.linspace(0.0, duration, int(duration * rate) + 1)
    s = t / duration
    speed = np.radians(degrees) * (30 * s ** 2 - 60 * s ** 3 + 30 * s ** 4) / duration
    u = np.cross(AXIS, [1.0, 0.0, 0.0])
    u /= np.linalg.norm(u)
    v = np.cross(AXIS, u)
    w = np.radians(wobble_degrees)
    phase = 2 * np.pi * cycles * s
    axis = np.cos(w) * AXIS + np.sin(w) * (np.cos(phase)[:, None] * u + np.sin(phase)[:, None] * v)
    omega = speed[:, None] * axis
    q = np.zeros((len(t), 4))
    q[0] = GOAL
    for k in range(len(t) - 1):
        q[k + 1] = quat.mul(quat.exp(0.25 * (omega[k] + omega[k + 1]) * (t[k + 1] - t[k])), q[k])
    return t, q


@pytest.mark.parametrize("degrees", [365, 540, 720])
@pytest.mark.parametrize("wobble", [3.0, 7.0])
def test_a_hand_recorded_screw_that_wobbles_keeps_the_turns_of_its_path(degrees, wobble):
    """Unwrapped sample by sample, a wobbling screw's e_Q turns back near the 2 pi k shells, so e0 holds fewer
    turns than the path: the model counts them along the path, and a new start or goal sweeps the goal (the
    demo's own e_Q path, its goal turned with the run's progress): the demo's whole turns and the goal's rotation,
    at about the demo's speed."""
    t, q = wobbly_screw(degrees, wobble_degrees=wobble)
    dmp = qdmp.OrientationDMP(150).fit(t, q)
    model = dmp.model
    assert model.turns_in_path
    assert np.linalg.norm(model.path_turn) == pytest.approx(turned_about(q, AXIS), rel=0.01)
    plain = dmp.rollout(dt=1e-3)
    assert largest_deviation(plain, q, 1e-3) < 0.01
    peak = np.linalg.norm(plain.omega, axis=1).max()
    whole = 2.0 * np.pi * np.floor(degrees / 360.0 + 0.125)
    for goal in (q[0], -q[0]):  # no motion asked for: the path's whole turns, no extra one
        tr = dmp.rollout(goal=goal)
        assert path_length(tr) == pytest.approx(whole, rel=0.1)
        assert np.linalg.norm(quat.error(q[0], quat.same_hemisphere(tr.q[-1], q[0]))) < 1e-4
    for degrees_more in (-60.0, 20.0, 75.0):
        goal = quat.mul(quat.exp(0.5 * np.radians(degrees_more) * AXIS), q[-1])
        tr = dmp.rollout(goal=goal)
        assert turned_about(tr.q, AXIS) == pytest.approx(turned_about(q, AXIS) + np.radians(degrees_more),
                                                          abs=np.radians(25.0))
        assert np.linalg.norm(tr.omega, axis=1).max() < 1.3 * peak * (1.0 + abs(degrees_more) / degrees)
        assert np.linalg.norm(quat.error(goal, quat.same_hemisphere(tr.q[-1], goal))) < 1e-4
    saved = qdmp.io.from_dict(qdmp.io.to_dict(dmp))
    assert np.array_equal(saved.model.path_turn, model.path_turn) and saved.model.turns_in_path


def test_a_wobbling_screw_swept_to_a_new_goal_gives_rates_that_are_its_derivatives():
    t, q = wobbly_screw(540)
    dmp = qdmp.OrientationDMP(150).fit(t, q)
    goal = quat.mul(quat.exp(0.5 * 0.8 * np.array([1.0, 0.0, 0.0])), q[-1])
    dt = 1e-4
    tr = dmp.rollout(dt=dt, goal=goal)
    omega = quat.error(tr.q[2:], tr.q[:-2]) / (2 * dt)
    assert np.abs(omega - tr.omega[1:-1]).max() < 1e-4 * (1.0 + np.abs(tr.omega).max())
    domega = (tr.omega[2:] - tr.omega[:-2]) / (2 * dt)
    assert np.abs(domega - tr.domega[1:-1]).max() < 1e-3 * (1.0 + np.abs(tr.domega).max())


def test_a_format_6_model_of_a_wobbling_screw_loads_as_it_ran():
    """Format 6 had no path_turn: such a file loads with path_turn = e0, so its runs are those qdmp 0.4.0 made."""
    t, q = wobbly_screw(720)
    d = qdmp.io.to_dict(qdmp.OrientationDMP(60).fit(t, q))
    assert d["version"] == 7 and len(d["path_turn"]) == 3
    old = {key: value for key, value in d.items() if key != "path_turn"}
    old["version"] = 6
    loaded = qdmp.io.from_dict(old)
    assert np.array_equal(loaded.model.path_turn, loaded.model.e0) and not loaded.model.turns_in_path
    with pytest.raises(ValueError, match=r"field 'path_turn' is not a field of format version 6"):
        qdmp.io.from_dict({**old, "path_turn": d["path_turn"]})


def test_ude_refuses_a_wobbling_screw_past_a_full_turn_along_its_path():
    t, q = wobbly_screw(365)
    with pytest.raises(ValueError, match=r"^q: turns .* along its path.*formulation='error'"):
        qdmp.OrientationDMP(50, formulation="ude").fit(t, q)


def test_a_cartesian_dmp_sweeps_the_goal_of_its_wobbling_screw():
    t, q = wobbly_screw(720)
    y = np.outer(t / t[-1], [0.2, 0.0, -0.1])
    dmp = qdmp.CartesianDMP(150).fit(t, y, q)
    tr = dmp.rollout(q_goal=q[0])
    assert path_length(tr) == pytest.approx(4.0 * np.pi, rel=0.06)
    assert np.abs(tr.y[-1] - y[-1]).max() < 1e-3
