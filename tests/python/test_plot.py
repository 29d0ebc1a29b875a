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
