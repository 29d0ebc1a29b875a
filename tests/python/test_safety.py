"""The online path, as a careless user or an attacker would use it: no input
crashes, bad online inputs are rejected before they touch the state, resources
are bounded, updates are all or nothing, one owner at a time, files are read
strictly and written atomically."""

import json
import os
import stat
import threading

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import qdmp
from qdmp import quat

KINDS = ("orientation", "position", "cartesian")


def _untrained(kind):
    return {"orientation": qdmp.OrientationDMP, "position": qdmp.PositionDMP, "cartesian": qdmp.CartesianDMP}[kind](10)


def _fitted(kind, demo, **kw):
    dmp = _untrained(kind)
    dmp = type(dmp)(10, **kw)
    if kind == "orientation":
        return dmp.fit(demo.t, demo.q)
    if kind == "position":
        return dmp.fit(demo.t, demo.y)
    return dmp.fit(demo.t, demo.y, demo.q)


@pytest.mark.parametrize("kind", ["error", "ude", "position", "cartesian"])
@pytest.mark.parametrize("n_kernels, alpha_x", [(3, 10.0), (3, 15.0), (4, 15.0), (5, 25.0)])
def test_few_kernels_far_apart_run_finite_to_the_goal(small_demo, kind, n_kernels, alpha_x):
    # Between two centres far apart in x the nearest kernel is not the most
    # active: taken relative to the nearest, the activations overflowed and
    # the run went NaN from t = 0.05 s.
    d = small_demo
    if kind == "position":
        dmp = qdmp.PositionDMP(n_kernels, alpha_x=alpha_x).fit(d.t, d.y)
    elif kind == "cartesian":
        dmp = qdmp.CartesianDMP(n_kernels, alpha_x=alpha_x).fit(d.t, d.y, d.q)
    else:
        # 2-5 kernels: Ude leaves the demo; its check off, the finite run is what is tested
        dmp = qdmp.OrientationDMP(n_kernels, alpha_x=alpha_x, formulation=kind).fit(d.t, d.q,
                                                                                    ude_max_deviation=float("inf"))
    tr = dmp.rollout(dt=1e-3, duration=2.0)
    for name in ("y", "q"):
        values = getattr(tr, name, None)
        if values is None:
            continue
        assert np.all(np.isfinite(values)), name
    if kind in ("position", "cartesian"):
        assert np.linalg.norm(tr.y[-1] - d.y[-1]) < 1e-3
    if kind != "position":
        assert np.linalg.norm(quat.error(d.q[-1], tr.q[-1])) < 1e-2


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("call", [
    lambda d: d.step(1e-3), lambda d: d.rollout(), lambda d: d.reset(), lambda d: d.sample, lambda d: d.tau,
    lambda d: d.phase, lambda d: d.model, lambda d: d.save("never.json"),
    lambda d: d.set_goal(q_goal=[1, 0, 0, 0]) if isinstance(d, qdmp.CartesianDMP) else d.set_goal([1, 0, 0, 0]),
])
def test_an_untrained_dmp_raises_value_error_for_every_call(kind, call, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ValueError, match="dmp: is not trained"):
        call(_untrained(kind))
    assert not os.path.exists("never.json")


BAD_QUATERNIONS = [[np.nan, 0, 0, 0], [0, 0, 0, 0], [2.0, 0, 0, 0], [np.inf, 0, 0, 0], [1, 0, 0], "abc"]


@pytest.mark.parametrize("formulation", ["error", "ude"])
def test_bad_samples_injected_into_a_run_leave_it_as_the_clean_run(small_demo, formulation):
    clean = qdmp.OrientationDMP(20, formulation=formulation, stop="tau", stop_gain=50.0,
                                coupling="spatial", coupling_gain=2.0).fit(small_demo.t, small_demo.q)
    dirty = qdmp.OrientationDMP(20, formulation=formulation, stop="tau", stop_gain=50.0,
                                coupling="spatial", coupling_gain=2.0).fit(small_demo.t, small_demo.q)
    robot = quat.mul(quat.exp([0.05, 0.0, 0.0]), small_demo.q[0])
    rejected = 0
    for k in range(400):
        if k % 7 == 0:
            for bad in ({"q_robot": BAD_QUATERNIONS[k % len(BAD_QUATERNIONS)]}, {"z_c": [np.nan, 0, 0]},
                        {"e_c": [0, np.inf, 0]}, {"dt": 0.0}, {"dt": np.nan}, {"dt": -1e-3}):
                args = dict(dt=1e-3, q_robot=robot)
                args.update(bad)
                with pytest.raises(ValueError):
                    dirty.step(args.pop("dt"), **args)
                rejected += 1
            with pytest.raises(ValueError):
                dirty.set_goal([np.nan, 0, 0, 0])
        a, b = clean.step(1e-3, q_robot=robot), dirty.step(1e-3, q_robot=robot)
        assert a.t == b.t and np.array_equal(a.q, b.q) and np.array_equal(a.omega, b.omega) and a.tau == b.tau
    assert rejected > 300


def test_bad_poses_injected_into_a_cartesian_run_leave_it_as_the_clean_run(small_demo):
    clean, dirty = (_fitted("cartesian", small_demo, stop="phase", stop_gain=30.0) for _ in range(2))
    y, q = small_demo.y[0] + 0.01, small_demo.q[0]
    for k in range(200):
        if k % 5 == 0:
            for bad in ({"y_robot": [np.nan, 0, 0]}, {"y_robot": [0.0, 0.0]}, {"q_robot": [0, 0, 0, 0]},
                        {"y_c": [np.inf, 0, 0]}, {"z_c_orientation": [np.nan] * 3}):
                with pytest.raises(ValueError):
                    dirty.step(1e-3, **{"y_robot": y, "q_robot": q, **bad})
        a, b = clean.step(1e-3, y_robot=y, q_robot=q), dirty.step(1e-3, y_robot=y, q_robot=q)
        assert np.array_equal(a.y, b.y) and np.array_equal(a.q, b.q) and a.x == b.x


def test_resources_are_bounded_before_anything_is_allocated(small_demo, tmp_path):
    with pytest.raises(ValueError, match="n_kernels: must be in 1..2000"):
        qdmp.OrientationDMP(n_kernels=10 ** 9)
    dmp = _fitted("orientation", small_demo)
    with pytest.raises(ValueError, match="duration: gives more than 10000000 samples"):
        dmp.rollout(dt=1e-9, duration=100.0)
    d = qdmp.io.to_dict(dmp)
    d["n_kernels"] = 10 ** 9
    with pytest.raises(ValueError, match="'n_kernels' must be in 1..2000"):
        qdmp.io.from_dict(d)
    huge = tmp_path / "huge.json"
    with open(huge, "wb") as f:
        f.truncate(qdmp._core.MAX_MODEL_FILE_BYTES + 1)  # sparse: no disk used
    with pytest.raises(ValueError, match="larger than"):
        qdmp.load(huge)


def test_failed_updates_leave_the_dmp_as_it_was(small_demo):
    dmp = _fitted("orientation", small_demo, stop="phase", stop_gain=5.0)
    goal, modulation = dmp.goal, (dmp.stop, dmp.stop_gain)
    with pytest.raises(ValueError):
        dmp.set_goal([0.0, 0.0, 0.0, 0.0], filter_gain=10.0)
    with pytest.raises(ValueError):
        dmp.set_goal(goal, filter_gain=-1.0)
    with pytest.raises(ValueError):
        dmp.set_modulation(stop="tau", stop_gain=np.nan)
    assert np.array_equal(dmp.goal, goal) and (dmp.stop, dmp.stop_gain) == modulation
    before = dmp.model.weights.copy()
    with pytest.raises(ValueError):
        dmp.fit(small_demo.t, np.vstack([small_demo.q[:-1], [[0, 0, 0, 0]]]))
    assert np.array_equal(dmp.model.weights, before)


def test_a_goal_switch_acts_at_its_time(small_demo):
    """At a sample's time the switch acts right after that sample; between two
    samples the step across it is split there; at t = 0 before the first step."""
    dmp = _fitted("orientation", small_demo)
    goal = quat.mul(quat.exp([0.2, 0.0, 0.0]), dmp.model.goal)
    base = dmp.rollout(dt=1e-3)
    for t_switch, first_changed in ((0.4, 401), (0.4005, 401), (0.0, 1)):
        tr = dmp.rollout(dt=1e-3, goal_change=(t_switch, goal))
        assert np.array_equal(tr.q[:first_changed], base.q[:first_changed])
        assert np.array_equal(tr.omega[:first_changed], base.omega[:first_changed])
        # the first sample after the switch differs
        assert tr.t[first_changed] > t_switch and not np.array_equal(tr.omega[first_changed], base.omega[first_changed])
    # between samples, the switch's time counts, not the sample it falls before
    late, early = (dmp.rollout(dt=1e-3, goal_change=(t, goal)) for t in (0.4009, 0.4001))
    assert not np.array_equal(late.q[401:], early.q[401:])


def test_time_does_not_drift_over_a_long_run(small_demo):
    dmp = _fitted("position", small_demo)
    tr = dmp.rollout(dt=1e-3, duration=100.0)
    assert tr.t[-1] == 100000 * 1e-3 and np.array_equal(tr.t, np.arange(len(tr.t)) * 1e-3)


def test_run_loop_owns_its_dmp(small_demo):
    demo = qdmp.robot.experiment_demo()
    dmp = qdmp.OrientationDMP(20).fit(demo.t, demo.q)
    arm = qdmp.robot.LWR4p()
    q0 = qdmp.robot.experiment_start(arm, dmp.model.q0)
    errors, done = [], threading.Event()

    def loop():
        try:
            qdmp.robot.run_loop(dmp, arm, q0, duration=200.0, log_capacity=1000)
        finally:
            done.set()

    runner = threading.Thread(target=loop)
    runner.start()
    done.wait(0.1)  # the loop (about 0.5 s of C++ with the GIL released) holds the DMP by now
    chain_errors = []
    while not done.is_set() and not (errors and chain_errors):
        try:
            dmp._core.step(1e-3)
        except RuntimeError as exc:
            errors.append(str(exc))
        try:
            arm.fk(q0)
        except RuntimeError as exc:
            chain_errors.append(str(exc))
        done.wait(0.01)
    runner.join()
    assert errors and "dmp is in use by another thread" in errors[0]
    assert chain_errors and "chain is in use by another thread" in chain_errors[0]
    dmp.step(1e-3)  # both released after the run
    arm.fk(q0)


@settings(max_examples=60, deadline=None)
@given(st.recursive(st.none() | st.booleans() | st.integers() | st.floats(allow_nan=False) | st.text(max_size=8),
                    lambda children: st.lists(children, max_size=4) | st.dictionaries(st.text(max_size=8), children,
                                                                                       max_size=4),
                    max_leaves=20))
def test_any_json_that_is_not_a_model_raises_value_error(data):
    with pytest.raises(ValueError):
        qdmp.io.from_dict(data)


@settings(max_examples=60, deadline=None)
@given(st.data())
def test_a_model_file_with_any_field_changed_raises_value_error_or_loads(small_demo, data):
    d = qdmp.io.to_dict(_fitted("cartesian", small_demo))
    part = data.draw(st.sampled_from(["", "position", "orientation"]))
    target = d if not part else d[part]
    key = data.draw(st.sampled_from(sorted(target)))
    target[key] = data.draw(st.none() | st.booleans() | st.integers(-10 ** 20, 10 ** 20) | st.floats() |
                            st.text(max_size=5) | st.lists(st.floats(), max_size=5))
    try:
        text = json.dumps(d)
    except ValueError:
        return
    try:
        qdmp.io.from_json(text)
    except ValueError:
        pass


def test_save_keeps_permissions_writes_through_links_and_fails_cleanly(small_demo, tmp_path):
    dmp = _fitted("orientation", small_demo)
    target, link = tmp_path / "model.json", tmp_path / "link.json"
    dmp.save(target)
    os.chmod(target, 0o640)
    os.symlink("model.json", link)
    other = _fitted("position", small_demo)
    other.save(link)
    assert os.path.islink(link) and stat.S_IMODE(os.stat(target).st_mode) == 0o640
    assert isinstance(qdmp.load(target), qdmp.PositionDMP)
    with pytest.raises(OSError):
        dmp.save(tmp_path / "missing" / "model.json")
    assert sorted(os.listdir(tmp_path)) == ["link.json", "model.json"]
    again = qdmp.load(link)
    assert np.array_equal(again.rollout(dt=1e-3).y, other.rollout(dt=1e-3).y)


@pytest.mark.parametrize("bad", [[1.5, 0, 0, 0], [0, 0, 0, 0], [np.nan, 0, 0, 0]])
@pytest.mark.parametrize("call", [quat.log, lambda q: quat.error(q, [1, 0, 0, 0]), quat.dq_dlog, quat.dlog_dq,
                                  lambda q: quat.from_error(q, [0, 0, 0]), lambda q: quat.integrate(q, [0, 0, 1], 0.1)])
def test_quat_checks_what_the_conventions_promise(bad, call):
    with pytest.raises(ValueError, match="q(_goal)?: "):
        call(bad)


def _diverging(small_demo):
    """A model the loader accepts whose run leaves the doubles: weights 1e308."""
    d = qdmp.io.to_dict(qdmp.OrientationDMP(10).fit(small_demo.t, small_demo.q))
    d["weights"] = np.full(np.shape(d["weights"]), 1e308).tolist()
    return qdmp.io.from_dict(d)


def test_a_step_that_leaves_the_doubles_raises_and_never_returns_nan(small_demo):
    dmp = _diverging(small_demo)
    dmp.reset()
    with pytest.raises(RuntimeError, match="not finite: the run diverged"):
        for _ in range(100):
            s = dmp.step(1e-3)
            assert np.isfinite(s.q).all() and np.isfinite(s.omega).all()
    with pytest.raises(RuntimeError, match="diverged"):
        dmp.step(1e-3)  # until reset()
    with pytest.raises(RuntimeError, match="diverged"):
        _diverging(small_demo).rollout(dt=1e-3)


def _state(dmp):
    s = dmp.step(1e-3)
    return s.t, np.array(s.q if hasattr(s, "q") else s.y)


@pytest.mark.parametrize("kind, inputs, message", [
    ("orientation", {"z_c": [1e300, -1e300, 1e300]}, r"z_c: entry 0 is 1e\+300, beyond \+-1e\+09"),
    ("orientation", {"e_c": [0.0, 2e9, 0.0]}, r"e_c: entry 1 is 2e\+09, beyond"),
    ("position", {"z_c": [0.0, 0.0, -1e154]}, r"z_c: entry 2 is -1e\+154"),
    ("position", {"y_c": [1e300, 0.0, 0.0]}, r"y_c: entry 0"),
    ("position", {"y_robot": [0.0, 1e200, 0.0]}, r"y_robot: entry 1"),
])
def test_a_huge_online_input_is_refused_and_the_run_goes_on(small_demo, kind, inputs, message):
    dmp, twin = _fitted(kind, small_demo), _fitted(kind, small_demo)
    dmp.reset()
    twin.reset()
    dmp.step(1e-3)
    twin.step(1e-3)
    with pytest.raises(ValueError, match=message):
        dmp.step(1e-3, **inputs)
    a, b = _state(dmp), _state(twin)
    assert a[0] == b[0] and np.array_equal(a[1], b[1])  # the rejected step left the run as it was


def _loaded(kind, small_demo, **fields):
    d = qdmp.io.to_dict(_fitted(kind, small_demo))
    d.update(fields)
    return qdmp.io.from_dict(d)


@pytest.mark.parametrize("call, message", [
    (lambda d: qdmp.OrientationDMP(alpha_z=1e300), r"alpha_z: must be a finite number in \(0, 10000\], got 1e\+300"),
    (lambda d: qdmp.PositionDMP(alpha_z=20000.0), r"alpha_z: must be a finite number in \(0, 10000\]"),
    (lambda d: qdmp.CartesianDMP(beta_z=1e5), r"beta_z: must be a finite number in \(0, 10000\], got 100000"),
    (lambda d: qdmp.OrientationDMP(alpha_x=1e-300), r"alpha_x: must be a finite number in \[0.001, 100\]"),
    (lambda d: qdmp.PositionDMP(alpha_x=700.0), r"alpha_x: must be a finite number in \[0.001, 100\]"),
    (lambda d: _fitted("orientation", d).set_modulation(stop="tau", stop_gain=1e308), r"stop_gain: must be a finite "
     r"number in \(0, 1e\+06\], got 1e\+308"),
    (lambda d: _fitted("position", d).set_modulation(coupling="spatial", coupling_gain=20000),
     r"coupling_gain: must be a finite number in \(0, 10000\], got 20000"),
    (lambda d: _fitted("orientation", d).set_goal([1, 0, 0, 0], filter_gain=1e6), r"filter_gain: must be a finite "
     r"number in \[0, 1e4\]"),
    (lambda d: _fitted("orientation", d).reset(omega0=[1e154, 0, 0]), r"omega0: entry 0 is 1e\+154"),
    (lambda d: _fitted("position", d).reset(yd0=[0, 0, 1e300]), r"yd0: entry 2 is 1e\+300"),
    (lambda d: _fitted("position", d).rollout(goal=[0, 0, 1e300]), r"goal: entry 2 is 1e\+300"),
    (lambda d: _fitted("orientation", d).rollout(tau=1e-300, duration=0.01), r"dt: is too long .*use dt <= 1\.\d+e-300$"),
    (lambda d: _loaded("orientation", d, alpha_x=1e-300), r"alpha_x"),
    (lambda d: _loaded("position", d, alpha_z=1e6), r"alpha_z"),
    (lambda d: qdmp.robot.run_loop(_fitted("orientation", d), qdmp.robot.LWR4p(), qdmp.robot.EXPERIMENT_SEED,
                                   position_gain=3000), r"^position_gain: times period must stay below 2 .*less than "
     r"2000 1/s at this period, got 3000"),
    (lambda d: qdmp.robot.run_loop(_fitted("orientation", d), qdmp.robot.LWR4p(), qdmp.robot.EXPERIMENT_SEED,
                                   orientation_gain="fast"), r"^orientation_gain: "),
    (lambda d: qdmp.robot.run_loop(_fitted("orientation", d), qdmp.robot.LWR4p(), qdmp.robot.EXPERIMENT_SEED,
                                   damping=[0.1, 0.2]), r"^damping: "),
    (lambda d: qdmp.robot.run_loop(_fitted("orientation", d), qdmp.robot.LWR4p(), qdmp.robot.EXPERIMENT_SEED,
                                   log_capacity=10.5), r"^log_capacity: must be an integer"),
    (lambda d: qdmp.robot.run_loop(_fitted("orientation", d), qdmp.robot.LWR4p(), qdmp.robot.EXPERIMENT_SEED,
                                   servo_time_constant=-0.1), r"^servo_time_constant: must be a finite number >= 0"),
    (lambda d: qdmp.sim.Trapezoid(rise="slow")([0.0]), r"^rise: "),
])
def test_a_parameter_out_of_its_documented_range_is_refused_where_it_enters(small_demo, call, message):
    with pytest.raises(ValueError, match=message):
        call(small_demo)


@pytest.mark.parametrize("kind", ["orientation", "cartesian"])
def test_a_diverging_dmp_stops_the_loop_at_zero_velocity_and_keeps_the_log(small_demo, kind):
    bad = _diverging(small_demo)
    if kind == "cartesian":
        d = qdmp.io.to_dict(qdmp.CartesianDMP(10).fit(small_demo.t, small_demo.y, small_demo.q))
        d["orientation"]["weights"] = np.full(np.shape(d["orientation"]["weights"]), 1e308).tolist()
        bad = qdmp.io.from_dict(d)
    arm = qdmp.robot.LWR4p()
    with pytest.warns(RuntimeWarning, match="the DMP's step failed"):
        r = qdmp.robot.run_loop(bad, arm, qdmp.robot.EXPERIMENT_SEED, duration=0.5, clik=False)
    assert 1 <= len(r.t) < 500 and r.timing["cycles"] == len(r.t)
    assert np.isfinite(r.qdot).all() and np.isfinite(r.q_joints).all()
    assert r.limit_flags[-1] & 4 and np.all(r.qdot[-1] == 0.0)
    assert "zero joint velocity commanded" in r.timing["stopped"]



@pytest.mark.parametrize("kind", ["position", "orientation", "cartesian"])
@pytest.mark.parametrize("dt", ["1e-3", True, np.bool_(True), b"1", [1e-3], None])
def test_step_takes_dt_as_a_number_only(small_demo, kind, dt):
    dmp = _fitted(kind, small_demo)
    dmp.reset()
    with pytest.raises(ValueError, match="dt: must be a number, got"):
        dmp.step(dt)
    assert dmp.step(np.float64(1e-3)).t == pytest.approx(1e-3) and dmp.step(np.array(1e-3)).t == pytest.approx(2e-3)


@pytest.mark.parametrize("bad", [np.array([1, 0, 0, 0], dtype=object), np.array([True, False, False, False]),
                                 ["1", "0", "0", "0"], np.array([1, 0, 0, 0], dtype=complex)])
def test_a_robot_orientation_of_anything_but_real_numbers_is_refused(small_demo, bad):
    dmp = _fitted("orientation", small_demo)
    dmp.reset()
    with pytest.raises(ValueError, match="q_robot: must be"):
        dmp.step(1e-3, q_robot=bad)
    assert dmp.step(1e-3, q_robot=[1, 0, 0, 0]).t == pytest.approx(1e-3)  # a list of numbers is fine


@pytest.mark.parametrize("scale", [1e-300, 1e-150, 1.0, 1e150, 1e300])
def test_normalize_and_exp_hold_for_huge_and_tiny_finite_values(scale):
    q = scale * np.array([0.5, -0.5, 0.5, 0.5])
    if scale < 1e-12:
        with pytest.raises(ValueError, match="norm ~0"):
            quat.normalize(q)
    else:
        assert np.allclose(quat.normalize(q), [0.5, -0.5, 0.5, 0.5], rtol=0, atol=1e-15)
    e = quat.exp([scale, 0.0, 0.0])
    assert np.isfinite(e).all() and np.linalg.norm(e) == pytest.approx(1.0, abs=1e-15)
    assert e == pytest.approx([np.cos(scale), np.sin(scale), 0.0, 0.0], abs=1e-15)


@pytest.mark.parametrize("kind", ["position", "orientation", "cartesian"])
def test_a_copy_is_a_dmp_of_its_own_and_a_pickle_is_its_model_file(small_demo, kind):
    import copy
    import pickle

    dmp = _fitted(kind, small_demo, integrator="euler")
    dmp.reset()
    dmp.step(1e-3)
    for twin in (copy.copy(dmp), copy.deepcopy(dmp)):
        assert twin._core is not dmp._core and type(twin) is type(dmp)
        assert twin.step(1e-3).t == pytest.approx(2e-3)  # the run was copied too
        assert dmp.sample.t == pytest.approx(1e-3)       # and the original did not move
    back = pickle.loads(pickle.dumps(dmp))
    assert type(back) is type(dmp) and back.integrator == "euler" and back.sample.t == 0.0
    field = "y" if kind == "position" else "q"
    assert np.array_equal(getattr(back.rollout(dt=0.01), field), getattr(dmp.rollout(dt=0.01), field))
    with pytest.raises(ValueError, match="not trained"):
        pickle.dumps(_untrained(kind))


@pytest.mark.parametrize("kind", ["position", "orientation", "cartesian"])
@pytest.mark.parametrize("gain", [2800.0, 5000.0, 1e4])
def test_a_stiff_spatial_coupling_is_integrated_stably_at_1khz(small_demo, kind, gain):
    # The substep rule follows the coupling gain: at 1 ms the error
    # formulation's omega reached 1e12 rad/s at gain 2800 and NaN at 5000, a
    # position DMP 4e139 at 3000. Pulled toward a robot held away, the DMP
    # settles on it and stays finite.
    dmp = _fitted(kind, small_demo)
    dmp.set_modulation(coupling="spatial", coupling_gain=gain)
    dmp.reset()
    y_robot = small_demo.y[0] + [0.05, -0.02, 0.03]
    q_robot = quat.mul(quat.exp([0.0, 0.15, 0.0]), small_demo.q[0])
    inputs = {"position": {"y_robot": y_robot}, "orientation": {"q_robot": q_robot},
              "cartesian": {"y_robot": y_robot, "q_robot": q_robot}}[kind]
    for _ in range(1500):
        s = dmp.step(1e-3, **inputs)
        for name in ("y", "yd", "q", "omega"):
            value = getattr(s, name, None)
            if value is not None:
                assert np.all(np.isfinite(value)) and np.abs(value).max() < 1e3, (name, value)
