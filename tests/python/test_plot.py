"""qdmp.plot: figures of a rollout against its demo, and the 3D path with frames."""

import numpy as np
import pytest

import qdmp
from qdmp import plot

pytest.importorskip("matplotlib")


@pytest.fixture(scope="module")
def fitted():
    demo = qdmp.default_demo(samples=201)
    return demo, qdmp.CartesianDMP(20).fit(demo.t, demo.poses)


def _lines(ax):
    return [line for line in ax.get_lines() if len(line.get_xdata()) > 0]


def test_trajectory_draws_positions_quaternions_and_error_of_rollout_and_demo(tmp_path, fitted):
    demo, dmp = fitted
    tr = dmp.rollout(dt=0.01)
    fig = plot.trajectory(tr, demo, path=tmp_path / "t.png")
    axes = fig.get_axes()
    assert [ax.get_ylabel() for ax in axes] == ["position [m]", "quaternion", "$e_Q$ [rad]"]
    assert [len(_lines(ax)) for ax in axes] == [6, 8, 6]  # rollout and demo, each component
    quaternion = _lines(axes[1])
    # The quaternion curves have no sign jumps, and rollout and demo end in one hemisphere.
    for line in quaternion:
        assert np.abs(np.diff(line.get_ydata())).max() < 0.2
    assert np.allclose([quaternion[c].get_ydata()[-1] for c in range(4)],
                       [quaternion[4 + c].get_ydata()[-1] for c in range(4)], atol=0.01)
    assert (tmp_path / "t.png").stat().st_size > 20000
    plot.close(fig)


def test_trajectory_of_the_single_kinds(fitted):
    demo, _ = fitted
    o = qdmp.OrientationDMP(20).fit(demo.t, demo.q).rollout(dt=0.01)
    p = qdmp.PositionDMP(20).fit(demo.t, demo.y).rollout(dt=0.01)
    fig_o, fig_p = plot.trajectory(o), plot.trajectory(p, demo)
    assert len(fig_o.get_axes()) == 2 and len(fig_p.get_axes()) == 1
    plot.close(fig_o)
    plot.close(fig_p)
    with pytest.raises(ValueError, match="has neither positions"):
        plot.trajectory(object())


def test_frames_draws_the_path_with_orientation_frames(tmp_path, fitted):
    pytest.importorskip("pytransform3d")
    demo, dmp = fitted
    fig = plot.frames(dmp.rollout(dt=0.01), demo, n_frames=6, path=tmp_path / "f.png")
    ax = fig.get_axes()[0]
    # pytransform3d draws each frame as three lines (x, y, z axes).
    colours = [tuple(np.round(line.get_color(), 3)) if not isinstance(line.get_color(), str) else line.get_color()
               for line in ax.get_lines()]
    assert sum(1 for c in colours if c in ("r", (1.0, 0.0, 0.0))) >= 6
    assert (tmp_path / "f.png").stat().st_size > 20000
    plot.close(fig)
    with pytest.raises(ValueError, match="needs 3-D positions"):
        plot.frames(qdmp.OrientationDMP(10).fit(demo.t, demo.q).rollout(dt=0.01))


def test_the_demo_is_stretched_and_scaled_to_the_run_in_the_rollouts_colours(fitted):
    demo, dmp = fitted
    y_goal = dmp.model.position.goal + [0.05, -0.02, 0.03]
    q_goal = qdmp.quat.mul(qdmp.quat.exp([0.0, 0.0, 0.2]), dmp.model.orientation.goal)
    tr = dmp.rollout(dt=0.01, y_goal=y_goal, q_goal=q_goal, time_scale=2.0)
    fig = plot.trajectory(tr, demo, dmp=dmp, goal=q_goal)
    for ax in fig.get_axes():
        lines = _lines(ax)
        half = len(lines) // 2
        for run, drawn in zip(lines[:half], lines[half:]):
            assert run.get_color() == drawn.get_color() and drawn.get_linestyle() == "--"
            assert drawn.get_xdata()[-1] == pytest.approx(tr.t[-1])  # stretched to the run's tau
    positions = _lines(fig.get_axes()[0])
    for c in range(3):  # the scaled demo ends at the run's goal, where the rollout ends
        assert positions[3 + c].get_ydata()[-1] == pytest.approx(y_goal[c], abs=1e-9)
        assert positions[c].get_ydata()[-1] == pytest.approx(y_goal[c], abs=2e-3)
    error = _lines(fig.get_axes()[2])
    assert max(abs(line.get_ydata()[-1]) for line in error[3:]) < 1e-9  # e_Q of the scaled demo ends at 0
    plot.close(fig)
    scaled = dmp.scaled_demo(demo)
    s_y, s_q = dmp.goal_scale(y_goal, q_goal)
    assert np.allclose(scaled.y - dmp.model.position.y0, (demo.y - dmp.model.position.y0) * s_y)
    assert np.allclose(qdmp.quat.error(q_goal, scaled.q), qdmp.quat.error(dmp.model.orientation.goal, demo.q) * s_q)


def test_a_raw_recording_is_drawn_from_zero_without_sign_jumps(fitted):
    demo, _ = fitted
    flipped = demo.q.copy()
    flipped[::7] *= -1.0  # a recorder that flips the sign now and then
    raw = qdmp.data.Demo(t=demo.t + 1.7e9, q=flipped, y=demo.y)
    o = qdmp.OrientationDMP(20).fit(demo.t, demo.q)
    for dmp in (None, o):  # drawn as it is, and scaled to the run (the DMP's own: the recording itself)
        fig = plot.trajectory(o.rollout(dt=0.01), raw, dmp=dmp, goal=o.model.goal)
        for ax in fig.get_axes():
            for line in _lines(ax):
                assert line.get_xdata()[0] == 0.0
                assert np.abs(np.diff(line.get_ydata())).max() < 0.2
        error = _lines(fig.get_axes()[1])
        assert max(abs(line.get_ydata()[-1]) for line in error[3:]) < 1e-9  # the recording ends at its goal
        plot.close(fig)


def test_goal_scale_of_the_position_dmp_follows_the_degenerate_scaling_policy(fitted):
    demo, _ = fitted
    p = qdmp.PositionDMP(20).fit(demo.t, demo.y)
    g0, y0 = p.model.goal, p.model.y0
    assert np.allclose(p.goal_scale(g0), 1.0)
    assert np.allclose(p.goal_scale(y0 + 2 * (g0 - y0)), 2.0)
    with pytest.raises(ValueError, match=r"goal: must have shape \(3,\)"):
        p.goal_scale([0.0, 1.0])
