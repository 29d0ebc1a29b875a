"""DMP properties through the Python API: temporal and spatial scaling, goal
filter, phase stopping, tau adaptation, coupling terms, the gate, and the
simulated robot (29)."""

import numpy as np
import pytest
from conftest import FIG6_GOAL

import qdmp
from qdmp import quat


@pytest.fixture(scope="module")
def fitted(demo):
    return {f: qdmp.OrientationDMP(formulation=f).fit(demo.t, demo.q) for f in ("error", "ude")}


def test_fig6_goal_scales_each_component_by_S_g(fitted):
    dmp = fitted["error"]
    base = dmp.rollout()
    moved = dmp.rollout(goal=FIG6_GOAL)
    e_base, e_moved = base.error(dmp.model.goal), moved.error(FIG6_GOAL)
    ratio = np.sum(e_base * e_moved, axis=0) / np.sum(e_base * e_base, axis=0)
    s_g = quat.error(FIG6_GOAL, dmp.model.q0) / quat.error(dmp.model.goal, dmp.model.q0)
    print("measured per-component scale", ratio.round(4), "paper diag(1.8, 0.5, 0.4)")
    assert np.allclose(ratio, s_g, atol=1e-6)
    assert np.allclose(ratio, [1.8, 0.5, 0.4], atol=0.05)


@pytest.mark.parametrize("formulation", ["error", "ude"])
def test_filtered_goal_change_is_smooth_and_arrives(fitted, formulation):
    dmp = fitted[formulation]
    new_goal = quat.mul(quat.exp([0.2, -0.3, 0.1]), dmp.model.goal)
    filtered = dmp.rollout(duration=3.0, goal_change=(0.4, new_goal), filter_gain=20.0)
    instant = dmp.rollout(duration=3.0, goal_change=(0.4, new_goal))
    assert np.linalg.norm(quat.error(new_goal, filtered.q[-1])) < 1e-3
    jump = lambda w: np.linalg.norm(np.diff(w, axis=0), axis=1).max()  # noqa: E731
    assert jump(filtered.omega) < 0.5 * jump(instant.omega)


def test_online_set_goal_with_filter(fitted):
    dmp = fitted["error"]
    dmp.reset()
    for _ in range(300):
        dmp.step(1e-3)
    dmp.set_goal(FIG6_GOAL, filter_gain=10.0)
    for _ in range(4000):
        s = dmp.step(1e-3)
    assert np.linalg.norm(quat.error(FIG6_GOAL, s.q)) < 1e-3


def test_tau_adaptation_under_the_trapezoidal_disturbance(fitted):
    dmp = fitted["error"]
    r = qdmp.sim.run(dmp, duration=8.0, disturbance=qdmp.sim.Trapezoid(), stop="tau", gain=100.0)
    print(f"tau_max = {r.tau.max():.2f} (paper, with its demo and disturbance: 48.58)")
    assert r.tau.max() > 10.0
    assert np.linalg.norm(quat.error(dmp.model.goal, r.q_dmp[-1])) < 1e-3
    assert np.linalg.norm(quat.error(dmp.model.goal, r.q_robot[-1])) < 1e-3
    assert r.t.shape == r.tau.shape == r.x.shape and r.q_robot.shape == r.q_dmp.shape
    assert dmp.stop is None  # the run's modulation is not left behind


def test_phase_stopping_holds_the_phase(fitted):
    dmp = fitted["error"]
    free = qdmp.sim.run(dmp, duration=1.0, disturbance=qdmp.sim.Trapezoid())
    held = qdmp.sim.run(dmp, duration=1.0, disturbance=qdmp.sim.Trapezoid(), stop="phase", gain=100.0)
    assert held.x[900] > 5 * free.x[900]
    assert np.all(held.tau == dmp.model.tau)


@pytest.mark.parametrize("formulation", ["error", "ude"])
def test_spatial_coupling_keeps_the_dmp_near_a_blocked_robot(fitted, formulation):
    dmp = fitted[formulation]
    gaps = []
    for coupling, gain in ((None, 0.0), ("spatial", 20.0), ("spatial", 100.0)):
        dmp.set_modulation(coupling=coupling, coupling_gain=gain)
        dmp.reset()
        for _ in range(300):
            s = dmp.step(1e-3, q_robot=dmp.model.q0)
        gaps.append(np.linalg.norm(quat.error(dmp.model.q0, s.q)))
    dmp.set_modulation()
    print(formulation, "gap to a blocked robot: free, gain 20, gain 100:", np.round(gaps, 3))
    assert gaps[1] < 0.9 * gaps[0] and gaps[2] < 0.7 * gaps[1]


def test_coupling_slots(fitted):
    dmp = fitted["error"]
    dmp.reset()
    a = [dmp.step(1e-3).q for _ in range(3)][-1]
    dmp.reset()
    b = [dmp.step(1e-3, e_c=[0.3, 0.0, 0.0], z_c=[0.0, 1.0, 0.0]).q for _ in range(3)][-1]
    assert not np.allclose(a, b)
    with pytest.raises(ValueError, match="e_c"):
        dmp.step(1e-3, e_c=[1.0, 2.0])
    with pytest.raises(ValueError, match="q_robot"):
        dmp.step(1e-3, q_robot=[1.0, 0.0, 0.0])


def test_gate_removes_the_initial_spike(demo):
    spikes = {}
    for gate in ("none", "phase"):
        tr = qdmp.OrientationDMP(gate=gate).fit(demo.t, demo.q).rollout()
        spikes[gate] = np.linalg.norm(tr.domega[:30], axis=1).max()
    print("initial |domega| max:", spikes)
    assert spikes["phase"] < 0.5 * spikes["none"]


def test_position_dmp_modulation(demo):
    dmp = qdmp.PositionDMP(stop="tau", stop_gain=1000.0).fit(demo.t, demo.y)
    dmp.reset()
    for _ in range(500):
        s = dmp.step(1e-3, y_robot=dmp.model.y0)
    assert s.tau > 2.0
    goal = np.array([0.6, 0.3, 0.5])
    tr = dmp.rollout(duration=3.0, goal_change=(0.5, goal), filter_gain=10.0)
    assert np.linalg.norm(tr.y[-1] - goal) < 1e-3


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda d: qdmp.OrientationDMP(stop="brake"), "stop"),
        (lambda d: qdmp.OrientationDMP(stop="tau", stop_gain=0.0), "stop_gain"),
        (lambda d: qdmp.OrientationDMP(coupling="spatial", coupling_gain=-1.0), "coupling_gain"),
        (lambda d: qdmp.OrientationDMP().fit(d.t, d.q).rollout(goal_change=(0.5,)), "goal_change"),
        (lambda d: qdmp.OrientationDMP().fit(d.t, d.q).rollout(goal_change=(0.5, [1, 0, 0, 0]), filter_gain=-2),
         "filter_gain"),
        (lambda d: qdmp.sim.run(qdmp.OrientationDMP().fit(d.t, d.q), disturbance="big"), "disturbance"),
        (lambda d: qdmp.sim.run("dmp"), "dmp"),
    ],
)
def test_bad_modulation_arguments(demo, call, message):
    with pytest.raises(ValueError, match=message):
        call(demo)


@pytest.mark.parametrize("formulation", ["error", "ude"])
def test_an_instant_goal_switch_keeps_omega_continuous(demo, formulation):
    """Only the acceleration may jump: omega's change across the switch falls about tenfold with dt."""
    jumps = []
    for dt in (1e-3, 1e-4):
        dmp = qdmp.OrientationDMP(60, formulation=formulation).fit(demo.t, demo.q)
        tr = dmp.rollout(dt=dt, duration=0.5, goal_change=(0.4, FIG6_GOAL))
        k = int(round(0.4 / dt))
        jumps.append(np.linalg.norm(tr.omega[k] - tr.omega[k - 1]))
    assert jumps[0] / jumps[1] > 5.0, jumps


def test_starting_with_the_demo_velocity(small_demo):
    demo = qdmp.default_demo(start_progress=0.3, noise=0.0)
    # from rest Ude leaves this moving start by 0.6 rad: its check off, the start velocity is what is tested
    dmp = qdmp.CartesianDMP(60, formulation="ude").fit(demo.t, demo.y, demo.q, ude_max_deviation=float("inf"))
    rest, moving = dmp.rollout(dt=1e-3), dmp.rollout(dt=1e-3, demo_velocity=True)
    assert np.allclose(moving.omega[0], dmp.model.orientation.omega0) and np.allclose(moving.yd[0],
                                                                                       dmp.model.position.yd0)
    dev = lambda tr: np.linalg.norm(quat.error(demo.q[:150], tr.q[:150]), axis=1).max()  # noqa: E731
    assert dev(moving) < 0.5 * dev(rest)
    slow = dmp.rollout(dt=1e-3, tau=2.0, demo_velocity=True)
    assert np.allclose(slow.omega[0], 0.5 * dmp.model.orientation.omega0)
    with pytest.raises(ValueError, match="omega0: cannot be given with demo_velocity"):
        dmp.rollout(omega0=[0, 0, 0], demo_velocity=True)
