"""The DMP classes: shapes, errors, Python/C++ parity with the numpy
reference, step/rollout parity, scaling, and the paper's main claim."""

import numpy as np
import pytest
from conftest import FIG6_GOAL

import qdmp
import reference as ref
from qdmp import quat


@pytest.mark.parametrize("regression", ["ridge", "lwr"])
@pytest.mark.parametrize("formulation", ["error", "ude"])
def test_orientation_matches_numpy_reference(small_demo, formulation, regression):
    d = small_demo
    # the reference integrates with semi-implicit Euler: the same scheme here
    # Ude's checks off: this compares the equations, also where (8) leaves the demo (LWR: by 0.9 rad)
    dmp = qdmp.OrientationDMP(n_kernels=25, formulation=formulation, integrator="euler").fit(
        d.t, d.q, regression=regression, ude_max_deviation=float("inf"))
    oracle = ref.OrientationReference(formulation, n_kernels=25).fit(d.t, d.q, regression=regression)
    assert np.allclose(dmp.model.weights, oracle.w, rtol=1e-7, atol=1e-6 * np.abs(oracle.w).max())
    for goal in (None, FIG6_GOAL):
        tr = dmp.rollout(dt=2e-3, goal=goal)
        q_ref, w_ref = oracle.rollout(2e-3, dmp.model.tau, goal=goal)
        assert tr.q.shape == q_ref.shape
        assert np.abs(tr.q - q_ref).max() < 1e-8
        assert np.abs(tr.omega - w_ref).max() < 1e-6


def _three_demos(d):
    """The demo, a slower copy of its first 80 %, and a copy turned and sped up."""
    k = int(0.8 * len(d.t))
    turned = quat.mul(quat.exp(np.array([0.05, -0.1, 0.08])), d.q)
    return ([d.t, 1.3 * d.t[:k], 0.7 * d.t], [d.q, d.q[:k], turned],
            [d.y, d.y[:k], d.y + np.array([0.1, -0.05, 0.2])])


@pytest.mark.parametrize("formulation", ["error", "ude"])
def test_several_demos_match_numpy_reference(small_demo, formulation):
    ts, qs, ys = _three_demos(small_demo)
    dmp = qdmp.OrientationDMP(n_kernels=25, formulation=formulation, integrator="euler").fit(
        ts, qs, ude_max_deviation=float("inf"))  # the equations, also where (8) leaves a demo
    oracle = ref.OrientationReference(formulation, n_kernels=25).fit(ts, qs)
    assert np.allclose(dmp.model.weights, oracle.w, rtol=1e-7, atol=1e-6 * np.abs(oracle.w).max())
    assert np.array_equal(dmp.model.scaled, oracle.mask)
    q_ref, _ = oracle.rollout(2e-3, dmp.model.tau)
    assert np.abs(dmp.rollout(dt=2e-3).q - q_ref).max() < 1e-8
    p = qdmp.PositionDMP(n_kernels=30, integrator="euler").fit(ts, ys)
    p_ref = ref.PositionReference(n_kernels=30).fit(ts, ys)
    assert np.abs(p.rollout(dt=1e-3).y - p_ref.rollout(1e-3, p.model.tau)).max() < 1e-9


@pytest.mark.parametrize("regression", ["ridge", "lwr"])
def test_position_matches_numpy_reference(small_demo, regression):
    d = small_demo
    dmp = qdmp.PositionDMP(n_kernels=30, integrator="euler").fit(d.t, d.y, regression=regression)
    oracle = ref.PositionReference(n_kernels=30).fit(d.t, d.y, regression=regression)
    goal = np.array([0.3, 0.4, 0.5])
    for g in (None, goal):
        tr = dmp.rollout(dt=1e-3, goal=g)
        assert np.abs(tr.y - oracle.rollout(1e-3, dmp.model.tau, goal=g)).max() < 1e-9


def test_rollout_shapes_and_defaults(demo):
    dmp = qdmp.OrientationDMP().fit(demo.t, demo.q)
    tr = dmp.rollout()
    assert tr.t.shape == (1001,) and tr.q.shape == (1001, 4)
    assert tr.omega.shape == (1001, 3) and tr.domega.shape == (1001, 3)
    assert tr.t[0] == 0.0 and np.isclose(tr.t[-1], dmp.model.tau)
    assert np.allclose(tr.q[0], dmp.model.q0)
    assert np.allclose(tr.omega[0], 0.0)  # starts at rest
    assert np.allclose(np.linalg.norm(tr.q, axis=1), 1.0, atol=1e-12)
    longer = dmp.rollout(dt=0.01, duration=2.5)
    assert longer.t.shape == (251,)
    assert dmp.alpha_z == 60.0 and dmp.beta_z == 15.0 and dmp.formulation == "error"


def test_step_matches_rollout(demo):
    for formulation in ("error", "ude"):
        dmp = qdmp.OrientationDMP(formulation=formulation).fit(demo.t, demo.q)
        tr = dmp.rollout(dt=1e-3, duration=0.3)
        dmp.reset()
        qs = np.array([dmp.step(1e-3).q for _ in range(len(tr.t) - 1)])
        assert np.array_equal(qs, tr.q[1:])


def test_error_formulation_follows_the_demo_and_ude_deviates(demo):
    goal = demo.q[-1]
    e_demo = quat.error(goal, demo.q)
    dev = {}
    for formulation in ("error", "ude"):
        dmp = qdmp.OrientationDMP(60, 60.0, 15.0, formulation=formulation).fit(demo.t, demo.q)
        tr = dmp.rollout(dt=demo.t[1] - demo.t[0])
        dev[formulation] = np.linalg.norm(tr.error(goal) - e_demo, axis=1).max()
    print(f"max deviation from the demo: error {dev['error']:.4f} rad, ude {dev['ude']:.4f} rad")
    assert dev["error"] < 0.1
    assert dev["ude"] > 3 * dev["error"]


def test_new_goal_scales_each_error_component(demo):
    goal = demo.q[-1]
    e_demo = quat.error(goal, demo.q)
    e0_new = quat.error(FIG6_GOAL, demo.q[0])
    scaled_demo = e_demo * (e0_new / e_demo[0])
    dev = {}
    for formulation in ("error", "ude"):
        dmp = qdmp.OrientationDMP(formulation=formulation).fit(demo.t, demo.q)
        tr = dmp.rollout(dt=demo.t[1] - demo.t[0], goal=FIG6_GOAL)
        dev[formulation] = np.linalg.norm(tr.error(FIG6_GOAL) - scaled_demo, axis=1).max()
    print(f"fig. 6 goal, max deviation from S_g e_Q,d: error {dev['error']:.4f} rad, ude {dev['ude']:.4f} rad")
    assert dev["error"] < 0.15
    assert dev["ude"] > 3 * dev["error"]


def test_temporal_scaling_is_a_time_stretch(demo):
    dmp = qdmp.OrientationDMP().fit(demo.t, demo.q)
    fast = dmp.rollout(dt=1e-4)
    slow = dmp.rollout(dt=2e-4, tau=2.0 * dmp.model.tau)
    assert np.allclose(slow.t, 2 * fast.t)
    assert np.abs(slow.q - fast.q).max() < 1e-9
    assert np.abs(slow.omega - fast.omega / 2).max() < 1e-8
    assert np.abs(slow.domega - fast.domega / 4).max() < 1e-6


def test_save_load_rolls_out_identically(tmp_path, demo):
    models = [
        # gated, Ude leaves the demo by 0.9 rad: its check off, the file is what is tested
        qdmp.OrientationDMP(30, formulation="ude", gate="phase").fit(demo.t, demo.q, ude_max_deviation=float("inf")),
        qdmp.OrientationDMP(30, 15.0, stop="tau", stop_gain=5.0).fit(demo.t, demo.q),
        qdmp.PositionDMP(20).fit(demo.t, demo.y),
        qdmp.CartesianDMP(20).fit(demo.t, demo.y, demo.q),
    ]
    for k, dmp in enumerate(models):
        path = tmp_path / f"model{k}.json"
        dmp.save(path)
        back = qdmp.load(path)
        assert type(back) is type(dmp)
        a, b = dmp.rollout(dt=1e-3), back.rollout(dt=1e-3)
        for field in a.__dataclass_fields__:
            assert np.array_equal(getattr(a, field), getattr(b, field)), field
        assert back.stop == dmp.stop and back.gate == dmp.gate


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda d: qdmp.OrientationDMP(n_kernels=0), "n_kernels"),
        (lambda d: qdmp.OrientationDMP(alpha_z=-1.0), "alpha_z"),
        (lambda d: qdmp.OrientationDMP(beta_z=0.0), "beta_z"),
        (lambda d: qdmp.OrientationDMP(alpha_x=float("nan")), "alpha_x"),
        (lambda d: qdmp.OrientationDMP(formulation="pastor"), "formulation"),
        (lambda d: qdmp.OrientationDMP().fit(d.t, d.q[:, :3]), "q: must be"),
        (lambda d: qdmp.OrientationDMP().fit(d.t[:-1], d.q), "q: must have shape"),
        (lambda d: qdmp.OrientationDMP().fit(d.t, 2 * d.q), "q: row 0 is not a unit quaternion"),
        (lambda d: qdmp.OrientationDMP().fit(d.t[::-1], d.q), "t: must be strictly increasing"),
        (lambda d: qdmp.OrientationDMP().fit(d.t[:2], d.q[:2]), "t: needs at least 3 samples"),
        (lambda d: qdmp.OrientationDMP().fit(np.where(d.t == d.t[5], np.nan, d.t), d.q), "t: contains NaN"),
        (lambda d: qdmp.OrientationDMP().fit(d.t, d.q, omega=np.zeros((len(d.t), 3))), "omega"),
        (lambda d: qdmp.OrientationDMP().rollout(), "not trained"),
        (lambda d: qdmp.OrientationDMP().fit(d.t, d.q).rollout(dt=0.0), "dt"),
        (lambda d: qdmp.OrientationDMP().fit(d.t, d.q).rollout(tau=-1.0), "tau"),
        (lambda d: qdmp.OrientationDMP().fit(d.t, d.q).rollout(goal=[1, 0, 0]), "goal"),
        (lambda d: qdmp.OrientationDMP().fit(d.t, d.q).rollout(goal=[2, 0, 0, 0]), "goal: is not a unit quaternion"),
        (lambda d: qdmp.OrientationDMP().fit(d.t, d.q).rollout(duration=-1.0), "duration"),
        (lambda d: qdmp.OrientationDMP().fit(d.t, d.q).step(-1e-3), "dt"),
        (lambda d: qdmp.PositionDMP().fit(d.t, d.y[:-2]), "y: must have shape"),
        (lambda d: qdmp.PositionDMP().fit(d.t, d.y).rollout(goal=[1.0, 2.0]), "goal: must have shape"),
        (lambda d: qdmp.OrientationDMP().fit(d.t, d.q, regression="magic"), "regression"),
    ],
)
def test_bad_input_is_rejected_with_the_argument_named(demo, call, message):
    with pytest.raises(ValueError, match=message):
        call(demo)


def test_demo_with_sign_flips_is_made_continuous(demo):
    flipped = demo.q.copy()
    flipped[300:] *= -1
    a = qdmp.OrientationDMP(30).fit(demo.t, demo.q).rollout()
    b = qdmp.OrientationDMP(30).fit(demo.t, flipped).rollout()
    assert np.allclose(a.q, b.q)


def test_given_omega_is_used(demo):
    from reference import angular_velocity, gradient

    w = angular_velocity(demo.t, demo.q)
    dw = gradient(demo.t, w)
    a = qdmp.OrientationDMP(30).fit(demo.t, demo.q).rollout()
    b = qdmp.OrientationDMP(30).fit(demo.t, demo.q, omega=w, domega=dw).rollout()
    assert np.abs(a.q - b.q).max() < 1e-9


def test_one_axis_demo_has_unscaled_components_and_no_blow_up():
    t = np.linspace(0, 1, 400)
    p = 10 * t ** 3 - 15 * t ** 4 + 6 * t ** 5
    q = quat.exp(np.outer(p, [0.0, 0.0, 1.0]))
    for formulation in ("error", "ude"):
        dmp = qdmp.OrientationDMP(formulation=formulation).fit(t, q)
        assert list(dmp.model.scaled) == [False, False, True]
        tr = dmp.rollout(goal=quat.exp([0.3, -0.2, 0.8]), duration=3.0)
        assert np.all(np.isfinite(tr.q)) and np.all(np.isfinite(tr.omega))
        assert np.linalg.norm(quat.error(quat.exp([0.3, -0.2, 0.8]), tr.q[-1])) < 1e-2


def test_cartesian_dmp_shapes(demo):
    dmp = qdmp.CartesianDMP(30).fit(demo.t, demo.y, demo.q)
    tr = dmp.rollout()
    assert tr.y.shape == (1001, 3) and tr.q.shape == (1001, 4)
    s = dmp.step(1e-3)
    assert s.y.shape == (3,) and s.q.shape == (4,)
