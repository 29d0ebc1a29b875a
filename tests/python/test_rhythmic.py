"""The rhythmic DMPs through the Python API: learning a cycle from a noisy recording of a few cycles, the
period estimate, online changes, saving, errors, and the C++ results against the numpy reference."""

import copy
import pickle

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import qdmp
import reference_rhythmic as ref

PERIOD = 1.3
START = 0.7
Q_CENTRE = qdmp.quat.exp(np.array([0.15, -0.35, 0.2]))


def y_true(t, period=PERIOD, start=START):
    a = 2 * np.pi * np.asarray(t) / period + start
    return np.c_[0.5 + 0.12 * np.sin(a), -0.2 + 0.05 * np.sin(2 * a) + 0.01 * np.cos(a)]


def q_true(t, period=PERIOD, start=START):
    a = 2 * np.pi * np.asarray(t) / period + start
    rotation = np.c_[0.4 * np.sin(a), 0.25 * np.sin(2 * a + 0.5), 0.15 * np.cos(a)]
    return qdmp.quat.mul(qdmp.quat.exp(0.5 * rotation), Q_CENTRE)


def recording(cycles=4.0, rate=200.0, position_noise=1e-4, angle_noise=1e-3, period=PERIOD, start=START, seed=1):
    rng = np.random.default_rng(seed)
    t = np.arange(int(cycles * period * rate) + 1) / rate
    y = y_true(t, period, start) + position_noise * rng.normal(size=(len(t), 2))
    q = qdmp.quat.mul(qdmp.quat.exp(0.5 * angle_noise * rng.normal(size=(len(t), 3))), q_true(t, period, start))
    return t, y, q


def angle(a, b):
    return np.linalg.norm(qdmp.quat.error(a, b * np.sign(np.sum(a * b, axis=-1))[:, None]), axis=-1)


@pytest.fixture(scope="module")
def fitted():
    t, y, q = recording()
    return qdmp.RhythmicPositionDMP().fit(t, y), qdmp.RhythmicOrientationDMP().fit(t, q)


@pytest.mark.parametrize("cycles", [3.0, 4.4, 6.0])
def test_a_noisy_recording_gives_the_noise_free_cycle(cycles):
    t, y, q = recording(cycles)
    position = qdmp.RhythmicPositionDMP().fit(t, y)
    orientation = qdmp.RhythmicOrientationDMP().fit(t, q)
    for dmp in (position, orientation):
        assert dmp.model.period == pytest.approx(PERIOD, rel=0.005)
    run = position.rollout(cycles=6)
    late = run.t >= 2 * position.model.period  # after the start from rest
    clock = run.t[late] * PERIOD / position.model.period  # the model's own period sets its clock
    assert np.abs(run.y[late] - y_true(clock)).max() < 1e-3
    run = orientation.rollout(cycles=6)
    late = run.t >= 2 * orientation.model.period
    clock = run.t[late] * PERIOD / orientation.model.period
    assert angle(run.q[late], q_true(clock)).max() < 0.01


def test_shapes_and_defaults(fitted):
    position, orientation = fitted
    run = position.rollout()
    assert run.t[-1] == pytest.approx(5 * position.model.period, abs=1e-3)  # five periods by default
    assert run.y.shape == run.yd.shape == run.ydd.shape == (len(run.t), 2)
    run = orientation.rollout(dt=0.01, duration=1.0)
    assert run.q.shape == (101, 4) and run.omega.shape == run.domega.shape == (101, 3)
    assert position.dims == 2
    assert np.allclose(position.amplitude, 1.0) and np.allclose(orientation.amplitude, 1.0)
    assert position.period == position.model.period
    assert np.allclose(position.model.anchor, [0.5, -0.2], atol=1e-3)
    assert 0.0 <= position.phase < 2 * np.pi
    assert "period=1.3" in repr(position) and "RhythmicOrientationModel" in repr(orientation.model)
    with pytest.raises(AttributeError, match="alpha_x"):
        position.alpha_x  # noqa: B018


def test_estimate_period_within_half_a_percent():
    for period in (0.5, 1.3, 3.0):
        for cycles in (3.0, 5.5):
            t, y, q = recording(cycles, period=period, start=2.0)
            assert qdmp.estimate_period(t, y) == pytest.approx(period, rel=0.005)
            assert qdmp.estimate_period(t, qdmp.quat.make_continuous(q)) == pytest.approx(period, rel=0.005)
    t, y, _ = recording(4.0)
    assert qdmp.estimate_period(t * 1e3, y, time_unit="ms") == pytest.approx(PERIOD, rel=0.005)


def test_a_given_period_overrides_the_estimate():
    t, y, _ = recording()
    assert qdmp.RhythmicPositionDMP().fit(t, y, period=1.31).model.period == 1.31


def test_several_recordings_of_one_task_fit_one_cycle():
    a = recording(3.5, seed=1)
    b = recording(4.0, period=1.33, start=START + 2.1, seed=2)
    position = qdmp.RhythmicPositionDMP().fit([a[0], b[0]], [a[1], b[1]])
    orientation = qdmp.RhythmicOrientationDMP().fit([a[0], b[0]], [a[2], b[2]])
    run = position.rollout(cycles=6)
    late = run.t >= 2 * position.model.period
    assert np.abs(run.y[late] - y_true(run.t[late] * PERIOD / position.model.period)).max() < 1e-3
    run = orientation.rollout(cycles=6)
    late = run.t >= 2 * orientation.model.period
    assert angle(run.q[late], q_true(run.t[late] * PERIOD / orientation.model.period)).max() < 0.01
    with pytest.raises(ValueError, match=r"demos\[1\]"):
        qdmp.RhythmicPositionDMP().fit([a[0], b[0]], [a[1], b[1][:, :1]])


def test_scipy_rotations_and_xyzw_order():
    Rotation = pytest.importorskip("scipy.spatial.transform").Rotation
    t, _, q = recording()
    wxyz = qdmp.RhythmicOrientationDMP().fit(t, q)
    xyzw = qdmp.RhythmicOrientationDMP().fit(t, q[:, [1, 2, 3, 0]], order="xyzw")
    rotations = qdmp.RhythmicOrientationDMP().fit(t, Rotation.from_quat(q[:, [1, 2, 3, 0]]))
    for other in (xyzw, rotations):
        assert np.allclose(other.model.weights, wxyz.model.weights, atol=1e-9)


def test_the_step_is_the_rollout(fitted):
    for dmp in fitted:
        run = dmp.rollout(dt=1e-3, duration=2.0)
        dmp.reset()
        steps = [dmp.step(1e-3) for _ in range(2000)]
        values = np.array([s.y if hasattr(s, "y") else s.q for s in steps])
        assert np.array_equal(values, (run.y if hasattr(run, "y") else run.q)[1:])


def test_a_period_change_is_smooth_and_takes_hold(fitted):
    position, _ = fitted
    jumps = []
    for dt in (1e-3, 1e-4):
        position.reset()
        for _ in range(int(2.0 / dt)):
            position.step(dt)
        before = position.sample.yd
        position.modulate(period=0.9, amplitude=1.4, filter_gain=20.0)
        jumps.append(np.abs(position.step(dt).yd - before).max())
    assert jumps[1] < 0.2 * jumps[0]
    run = position.rollout(duration=10.0, change=(2.0, {"period": 0.9}), filter_gain=20.0)
    x = run.y[:, 0] - run.y[run.t > 4.0, 0].mean()
    ups = [run.t[k] for k in range(1, len(x)) if run.t[k] > 4.0 and x[k - 1] < 0 <= x[k]]
    assert np.mean(np.diff(ups)) == pytest.approx(0.9, rel=0.005)


def test_modulate_keeps_what_is_not_given(fitted):
    position, orientation = fitted
    position.reset()
    position.modulate(amplitude=[2.0, 0.5])
    assert np.allclose(position.amplitude, [2.0, 0.5]) and position.period == position.model.period
    position.modulate(period=2.0)
    assert np.allclose(position.amplitude, [2.0, 0.5]) and position.period == 2.0
    position.modulate(amplitude=1.5)  # one factor for every component
    assert np.allclose(position.amplitude, 1.5)
    orientation.reset()
    new_anchor = qdmp.quat.mul(qdmp.quat.exp(np.array([0.0, 0.0, 0.2])), orientation.model.anchor)
    orientation.modulate(anchor=new_anchor)
    assert np.allclose(orientation.anchor, new_anchor) and orientation.period == orientation.model.period


def test_come_to_rest_stops_at_the_anchor(fitted):
    for dmp in fitted:
        dmp.reset()
        for _ in range(3000):
            dmp.step(1e-3)
        dmp.come_to_rest(cycles=1.5)
        for _ in range(int(2.0 * dmp.period / 1e-3)):
            sample = dmp.step(1e-3)
        if hasattr(sample, "y"):
            assert np.abs(sample.y - dmp.anchor).max() < 1e-4 and np.abs(sample.yd).max() < 1e-3
        else:
            assert angle(sample.q[None], dmp.anchor[None])[0] < 1e-3 and np.abs(sample.omega).max() < 1e-2


@settings(max_examples=15, deadline=None)
@given(st.floats(0.0, 3.0), st.floats(0.0, 3.0))
def test_the_amplitude_scales_the_cycle_about_the_anchor(a0, a1):
    position = test_the_amplitude_scales_the_cycle_about_the_anchor.dmp
    plain = position.rollout(cycles=4)
    scaled = position.rollout(cycles=4, amplitude=[a0, a1])
    late = plain.t > 3 * position.model.period
    anchor = position.model.anchor
    assert np.allclose(scaled.y[late] - anchor, (plain.y[late] - anchor) * [a0, a1], atol=1e-6)


test_the_amplitude_scales_the_cycle_about_the_anchor.dmp = qdmp.RhythmicPositionDMP().fit(*recording()[:2])


def test_save_load_pickle_and_copy_give_the_same_run(fitted, tmp_path):
    for dmp in fitted:
        dmp.set_modulation(stop="phase", stop_gain=5.0)
        path = tmp_path / "rhythmic.json"
        dmp.save(path)
        for other in (qdmp.load(path), pickle.loads(pickle.dumps(dmp)), copy.deepcopy(dmp)):
            assert type(other) is type(dmp) and other.stop == "phase"
            a, b = dmp.rollout(duration=2.0), other.rollout(duration=2.0)
            assert np.array_equal(a.t, b.t)
            assert np.array_equal(getattr(a, "y", None) if hasattr(a, "y") else a.q,
                                  getattr(b, "y", None) if hasattr(b, "y") else b.q)
        dmp.set_modulation()
        kind = qdmp.io.to_dict(dmp)["kind"]
        assert kind == ("rhythmic_position" if hasattr(dmp, "dims") else "rhythmic_orientation")


def test_a_model_file_of_a_rhythmic_kind_is_read_strictly(fitted, tmp_path):
    position, _ = fitted
    d = qdmp.io.to_dict(position)
    for change, match in [({"gate": "none"}, "unknown field 'gate'"), ({"period": -1.0}, "period"),
                          ({"n_kernels": 1}, "n_kernels"), ({"version": 4}, "format version 5"),
                          ({"anchor": [0.0]}, "y0")]:
        with pytest.raises(ValueError, match=match):
            qdmp.io.from_dict({**d, **change})


def test_the_cpp_fit_and_run_match_the_numpy_reference():
    t, y, q = recording(4.0)
    position = qdmp.RhythmicPositionDMP(integrator="euler").fit(t, y, period=PERIOD)
    weights, anchor = ref.fit_position(t, y, PERIOD)
    scale = np.abs(weights).max()
    assert np.abs(position.model.weights - weights).max() < 1e-8 * scale
    assert np.allclose(position.model.anchor, anchor, atol=1e-12)
    run = position.rollout(dt=1e-3, duration=3.0)
    expected = ref.rollout_position(weights, anchor, y[0], PERIOD, 1e-3, 3000)
    assert np.abs(run.y - expected).max() < 1e-7

    orientation = qdmp.RhythmicOrientationDMP(integrator="euler").fit(t, q, period=PERIOD)
    weights, anchor = ref.fit_orientation(t, q, PERIOD)
    assert np.abs(orientation.model.weights - weights).max() < 1e-8 * np.abs(weights).max()
    assert angle(orientation.model.anchor[None], anchor[None])[0] < 1e-12
    run = orientation.rollout(dt=1e-3, duration=3.0)
    expected = ref.rollout_orientation(weights, anchor, q[0], PERIOD, 1e-3, 3000)
    assert angle(run.q, expected).max() < 1e-7


def test_bad_input_is_refused_by_name(fitted):
    position, orientation = fitted
    t, y, q = recording()
    cases = [
        (lambda: qdmp.RhythmicPositionDMP().fit(t, np.zeros_like(y)), "y: does not move"),
        (lambda: qdmp.RhythmicPositionDMP().fit(t[:200], y[:200]), "repeating cycle"),
        (lambda: qdmp.RhythmicPositionDMP().fit(t, y, period=10.0), "less than one period"),
        (lambda: qdmp.RhythmicPositionDMP().fit(t, y, period=0.0), "period"),
        (lambda: qdmp.RhythmicPositionDMP(n_kernels=1), "n_kernels"),
        (lambda: position.modulate(amplitude=-1.0), "amplitude: entry 0 is -1"),
        (lambda: position.modulate(amplitude=[1.0, 1.0, 1.0]), "amplitude"),
        (lambda: position.modulate(period=-2.0), "period"),
        (lambda: position.modulate(anchor=[0.0, 0.0], filter_gain=-1.0), "filter_gain"),
        (lambda: position.rollout(duration=1.0, cycles=2), "cycles"),
        (lambda: position.rollout(period=1.0, time_scale=2.0), "time_scale"),
        (lambda: position.rollout(change=(1.0, {"speed": 2.0})), "change: knows"),
        (lambda: position.rollout(change=(1.0, 2.0)), "change: must be a pair"),
        (lambda: position.reset(period=1e9), "period"),
        (lambda: orientation.reset(anchor=[1.0, 0.0, 0.0]), "anchor"),
        (lambda: orientation.modulate(anchor=[2.0, 0.0, 0.0, 0.0]), "anchor"),
        (lambda: position.come_to_rest(cycles=0), "cycles"),
    ]
    for call, match in cases:
        position.reset()
        before = position.sample.y.copy()
        with pytest.raises(ValueError, match=match):
            call()
        assert np.array_equal(position.sample.y, before)
    wide = qdmp.quat.exp(np.c_[1.45 * np.sin(2 * np.pi * t / PERIOD), 0 * t, 0 * t])
    with pytest.raises(ValueError, match="0.9 pi"):
        qdmp.RhythmicOrientationDMP().fit(t, wide)


def test_untrained_calls_say_fit(fitted):
    for kind in (qdmp.RhythmicPositionDMP, qdmp.RhythmicOrientationDMP):
        dmp = kind()
        for call in (dmp.rollout, dmp.reset, lambda: dmp.step(1e-3), lambda: dmp.period, dmp.come_to_rest):
            with pytest.raises(ValueError, match="fit"):
                call()


def test_the_cartesian_kind_follows_both_parts_on_one_phase(tmp_path):
    t, y, q = recording(4.0)
    dmp = qdmp.RhythmicCartesianDMP().fit(t, y, q)
    y3 = np.c_[y, 0.1 + 0 * t]
    poses = qdmp.RhythmicCartesianDMP().fit(t, np.hstack([y3, q]))
    assert np.array_equal(poses.model.position.weights, qdmp.RhythmicCartesianDMP().fit(t, y3, q).model.position.weights)
    assert dmp.model.position.period == dmp.model.orientation.period == dmp.model.period
    assert dmp.model.period == pytest.approx(PERIOD, rel=0.005)
    run = dmp.rollout(cycles=6)
    late = run.t >= 2 * dmp.model.period
    clock = run.t[late] * PERIOD / dmp.model.period
    assert np.abs(run.y[late] - y_true(clock)).max() < 1e-3
    assert angle(run.q[late], q_true(clock)).max() < 0.01
    assert dmp.amplitude.shape == (5,) and dmp.y_anchor.shape == (2,) and dmp.q_anchor.shape == (4,)
    dmp.reset()
    for _ in range(1000):
        dmp.step(1e-3)
    dmp.modulate(period=0.9, y_amplitude=[1.5, 1.0], q_amplitude=0.5, filter_gain=10.0)
    for _ in range(2000):
        sample = dmp.step(1e-3)
    assert dmp.period == pytest.approx(0.9, rel=1e-6)
    assert np.allclose(dmp.amplitude, [1.5, 1.0, 0.5, 0.5, 0.5], atol=1e-6)
    assert sample.y.shape == (2,) and sample.q.shape == (4,)
    changed = dmp.rollout(duration=3.0, change=(1.0, {"period": 1.0, "q_anchor": q_true(0.0)[0]}), filter_gain=5.0)
    assert np.isfinite(changed.q).all()
    dmp.save(tmp_path / "c.json")
    again = qdmp.load(tmp_path / "c.json")
    assert type(again) is qdmp.RhythmicCartesianDMP
    assert np.array_equal(again.rollout(duration=1.0).q, dmp.rollout(duration=1.0).q)
    with pytest.raises(ValueError, match="amplitude: give amplitude"):
        dmp.modulate(amplitude=1.0, y_amplitude=1.0)
    with pytest.raises(ValueError, match="change: knows"):
        dmp.rollout(change=(1.0, {"anchor": q_true(0.0)[0]}))


def test_the_command_line_fits_and_rolls_out_rhythmic_models(tmp_path, capsys):
    from qdmp.cli import main

    t, y, q = recording(4.0)
    orientation_only = tmp_path / "q.csv"
    np.savetxt(orientation_only, np.c_[t, q], delimiter=",", header="t,qw,qx,qy,qz", comments="")
    poses = tmp_path / "pose.csv"
    np.savetxt(poses, np.c_[t, y, np.zeros(len(t)), q], delimiter=",", header="t,x,y,z,qw,qx,qy,qz", comments="")
    assert main(["fit", str(orientation_only), "--rhythmic", "--out", str(tmp_path / "o.json")]) == 0
    assert "RhythmicOrientationDMP (50 kernels)" in capsys.readouterr().out
    assert main(["fit", str(poses), "--rhythmic", "--period", "1.3", "--kernels", "40",
                 "--out", str(tmp_path / "c.json")]) == 0
    out = capsys.readouterr().out
    assert "RhythmicCartesianDMP (40 kernels)" in out and "period = 1.3000 s (given" in out
    assert type(qdmp.load(tmp_path / "c.json")) is qdmp.RhythmicCartesianDMP
    assert main(["rollout", str(tmp_path / "c.json"), "--cycles", "2", "--dt", "0.01",
                 "--out", str(tmp_path / "c.csv"), "--plot", str(tmp_path / "c.png"), "--demo", str(poses)]) == 0
    table = np.loadtxt(tmp_path / "c.csv", delimiter=",", skiprows=1)
    assert table.shape == (261, 11)  # t, x, y, z, qw..qz, wx..wz
    assert (tmp_path / "c.png").stat().st_size > 10000
    assert main(["rollout", str(tmp_path / "o.json"), "--duration", "1", "--period", "0.8",
                 "--out", str(tmp_path / "o.csv")]) == 0
    assert np.loadtxt(tmp_path / "o.csv", delimiter=",", skiprows=1).shape == (1001, 8)
    capsys.readouterr()
    assert main(["rollout", str(tmp_path / "o.json"), "--tau", "2", "--out", str(tmp_path / "x.csv")]) == 2
    assert "tau: a rhythmic model has an anchor and a period" in capsys.readouterr().err
    assert main(["fit", str(orientation_only), "--period", "1.3", "--out", str(tmp_path / "d.json")]) == 2
    assert "--period goes with --rhythmic" in capsys.readouterr().err
    assert main(["fit", str(orientation_only), "--rhythmic", "--formulation", "ude", "--out", str(tmp_path / "u.json")]) == 2
    assert "error formulation only" in capsys.readouterr().err


def test_plots_fold_the_recording_on_the_run(fitted, tmp_path):
    pytest.importorskip("matplotlib")
    from qdmp import plot

    t, y, q = recording(4.0)
    position, orientation = fitted
    for dmp, demo in ((position, qdmp.data.Demo(t=t, q=None, y=y)), (orientation, qdmp.data.Demo(t=t, q=q))):
        run = dmp.rollout(cycles=4)
        fig = plot.cycles(run, demo, dmp=dmp, path=tmp_path / "cycles.png")
        lines = [line for ax in fig.get_axes() for line in ax.get_lines() if len(line.get_xdata())]
        components = 2 if hasattr(run, "y") else 3
        assert len(lines) >= components * 5  # four recorded cycles and more, and the run's last
        assert all(0.0 <= line.get_xdata().min() and line.get_xdata().max() < 1.0 for line in lines)
        plot.close(fig)
        plot.close(plot.trajectory(run, demo, dmp=dmp))
    with pytest.raises(ValueError, match="rhythmic"):
        plot.cycles(run, demo, dmp=qdmp.OrientationDMP())


def test_the_report_shows_the_rhythmic_showcase(tmp_path):
    from qdmp.paper import reproduce

    result = reproduce(str(tmp_path), only=["rhythmic"], plots=False, log=lambda line: None)
    values = {r["measure"]: r["value"] for r in result.records if r["scenario"] == "rhythmic"}
    assert values["period error"] <= 0.5
    assert values["cycle followed: position gap after two cycles"] <= 1.0
    assert values["cycle followed: orientation gap after two cycles"] <= 0.01
    assert values["period measured on the output after the change"] == pytest.approx(1.05, rel=0.005)
    assert values["amplitude measured after the change (x excursion ratio)"] == pytest.approx(1.5, rel=0.01)
    assert values["distance to the anchor 2.5 periods after the stop"] < 0.1
    report = (tmp_path / "report.md").read_text()
    assert "## rhythmic" in report and "Not a claim of the paper" in report
    demo = qdmp.default_demo(samples=201)
    on_a_demo = reproduce(str(tmp_path / "own"), demo, name="mine", only=["rhythmic"], plots=False,
                          log=lambda line: None)
    assert "qdmp fit --rhythmic" in on_a_demo.skipped["rhythmic"]


def test_phase_stopping_holds_the_cycle_while_the_robot_is_held():
    t, y, q = recording(4.0)
    for dmp, held in ((qdmp.RhythmicPositionDMP(stop="phase", stop_gain=1e4).fit(t, y), "y"),
                      (qdmp.RhythmicOrientationDMP(stop="phase", stop_gain=1e4).fit(t, q), "q")):
        dmp.reset()
        for _ in range(2000):
            sample = dmp.step(1e-3)
        if held == "y":
            robot = {"y_robot": sample.y + [0.05, 0.0]}  # held 5 cm off the DMP
        else:
            robot = {"q_robot": qdmp.quat.mul(qdmp.quat.exp(np.array([0.0, 0.0, 0.025])), sample.q)}  # 0.05 rad off
        phase = dmp.phase
        for _ in range(1000):
            dmp.step(1e-3, **robot)
        advanced = (dmp.phase - phase) % (2 * np.pi)
        assert advanced < 2 * np.pi / PERIOD * 1.0 / 20  # 1 s at under 1/20 of the speed
        for _ in range(1000):
            dmp.step(1e-3)  # released: the cycle goes on
        assert (dmp.phase - phase) % (2 * np.pi) > advanced + 0.5 * 2 * np.pi / PERIOD * 0.5
