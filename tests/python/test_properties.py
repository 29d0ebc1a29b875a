"""Hypothesis property tests over random demos, and hard-but-valid inputs through Python."""

import resource

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import qdmp
from qdmp import quat

unit = st.lists(st.floats(-1, 1), min_size=4, max_size=4).map(np.array).filter(
    lambda v: np.linalg.norm(v) > 0.2).map(lambda v: v / np.linalg.norm(v))


@st.composite
def demos(draw):
    q0, goal = draw(unit), draw(unit)
    samples = draw(st.integers(20, 400))
    duration = draw(st.floats(0.2, 5.0))
    return qdmp.default_demo(duration=duration, samples=samples, q0=q0, goal=goal,
                             axis_excursion=draw(st.floats(0.0, 1.5)), wind_up=draw(st.floats(0.0, 0.5)),
                             start_progress=draw(st.floats(0.0, 0.3)), noise=draw(st.sampled_from([0.0, 0.002])),
                             seed=draw(st.integers(1, 1000)))


@settings(max_examples=40, deadline=None)
@given(demos(), st.sampled_from(["error", "ude"]), st.integers(5, 60), st.sampled_from([15.0, 60.0]))
def test_random_demos_end_at_the_goal_and_stay_finite(demo, formulation, n_kernels, alpha_z):
    e0 = np.linalg.norm(quat.error(demo.q[-1], demo.q[0]))
    dmp = qdmp.OrientationDMP(n_kernels, alpha_z, formulation=formulation)
    try:
        dmp.fit(demo.t, demo.q)
    except ValueError as exc:  # Ude's documented refusals: a full turn, or a path its (8) would leave
        assert formulation == "ude" and ("follows less than a full turn" in str(exc)
                                         or "would amplify a deviation" in str(exc)
                                         or "leaves this demo" in str(exc)), exc
        return
    tr = dmp.rollout(dt=demo.t[-1] / 500, duration=4 * dmp.model.tau)
    assert np.all(np.isfinite(tr.q)) and np.all(np.isfinite(tr.omega)) and np.all(np.isfinite(tr.domega))
    assert np.allclose(np.linalg.norm(tr.q, axis=1), 1.0, atol=1e-12)
    if e0 < 2 * np.pi - 0.3:  # away from the log's singularity at 2 pi
        assert np.linalg.norm(quat.error(dmp.model.goal, tr.q[-1])) < 1e-2


@settings(max_examples=30, deadline=None)
@given(demos())
def test_error_converges_to_zero_monotonically_at_the_end(demo):
    dmp = qdmp.OrientationDMP(30).fit(demo.t, demo.q)
    tr = dmp.rollout(dt=demo.t[-1] / 500, duration=6 * dmp.model.tau)
    e = np.linalg.norm(tr.error(dmp.model.goal), axis=1)
    tail = e[len(e) // 2:]
    assert tail[-1] <= tail[0] + 1e-9 and tail[-1] < 1e-3


def test_fewer_samples_than_kernels():
    demo = qdmp.default_demo(samples=8)
    for f in ("error", "ude"):
        # 8 samples: Ude leaves them; its check off, the finite run is what is tested
        tr = qdmp.OrientationDMP(60, formulation=f).fit(demo.t, demo.q, ude_max_deviation=float("inf")).rollout(
            duration=3.0)
        assert np.all(np.isfinite(tr.q))
        assert np.linalg.norm(quat.error(demo.q[-1], tr.q[-1])) < 1e-2


def test_tiny_tau_and_coarse_dt():
    demo = qdmp.default_demo()
    dmp = qdmp.OrientationDMP().fit(demo.t, demo.q)
    tr = dmp.rollout(dt=1e-3, tau=1e-3, duration=0.02)
    assert np.all(np.isfinite(tr.q)) and np.linalg.norm(quat.error(dmp.model.goal, tr.q[-1])) < 1e-3
    coarse = dmp.rollout(dt=0.1)
    fine = dmp.rollout(dt=1e-3)
    assert np.linalg.norm(quat.error(coarse.q, fine.q[::100]), axis=1).max() < 0.1


def test_new_goal_on_the_other_hemisphere_is_aligned():
    demo = qdmp.default_demo()
    dmp = qdmp.OrientationDMP().fit(demo.t, demo.q)
    a = dmp.rollout(goal=-qdmp.default_demo().q[-1])
    b = dmp.rollout()
    assert np.array_equal(a.q, b.q)
    c = dmp.rollout(goal=-dmp.model.goal, align_goal=False, duration=3.0)
    assert np.all(np.isfinite(c.q))


def test_python_soak_keeps_memory_flat():
    demo = qdmp.default_demo()
    dmp = qdmp.OrientationDMP(stop="phase", stop_gain=20.0).fit(demo.t, demo.q)
    robot = demo.q[0]
    dmp.reset()
    for _ in range(20000):  # warm up the allocator
        dmp.step(1e-3, q_robot=robot)
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    for k in range(200000):
        if k % 20000 == 0:
            dmp.set_goal(quat.mul(quat.exp([0.1, 0.0, 0.0]), dmp.model.goal), filter_gain=5.0)
        s = dmp.step(1e-3, q_robot=robot)
    after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    assert np.all(np.isfinite(s.q)) and abs(np.linalg.norm(s.q) - 1) < 1e-12
    assert after - before < 2048  # kB
