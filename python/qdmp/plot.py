"""Figures (matplotlib): a rollout against its demo, a rhythmic run on its recording's cycles, and the path in
3D with orientation frames.

``trajectory(rollout, demo, dmp=dmp)`` draws positions, quaternion components
and the error e_Q, the demo (stretched and scaled to the run) dashed under
the DMP, one colour per component; ``cycles(rollout, demo, dmp=dmp)`` a
rhythmic run's last cycle on the recording's cycles folded on the period;
``frames(rollout, demo)`` the path in
3D with orientation frames (pytransform3d). Both return the matplotlib
``Figure`` and write it to ``path`` when one is given.
"""

from __future__ import annotations

import os
from typing import Any, List, Optional, Tuple

import numpy as np

from . import _files

__all__ = ["trajectory", "cycles", "frames", "scene", "save", "close"]

_COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:red")


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def close(fig: Any) -> None:
    """Frees a figure of :func:`trajectory` or :func:`frames` (matplotlib keeps every open one)."""
    _pyplot().close(fig)


def _finish(fig: Any, path: Optional[str]) -> Any:
    if path is not None:
        save(fig, path)
    return fig


def save(fig: Any, path: Any, dpi: int = 110) -> None:
    """``fig.savefig`` through qdmp's safe writer (a regular or new file replaced atomically, anything else
    refused; docs/model-format.md, Writing), in the format of the path's extension."""
    fmt = os.path.splitext(os.fspath(path))[1].lstrip(".").lower() or "png"
    _files.write_with(path, lambda b: fig.savefig(b, dpi=dpi, format=fmt))


def _series(obj: Any, name: str) -> Optional[np.ndarray]:
    value = getattr(obj, name, None)
    return None if value is None else np.asarray(value)


def _aligned(source: Any, goal: np.ndarray) -> Optional[np.ndarray]:
    """The quaternions of ``source`` with one sign along the curve, ending in the goal's hemisphere."""
    from . import quat

    q = _series(source, "q")
    if q is None:
        return None
    q = quat.make_continuous(q)
    return q if q[-1] @ goal >= 0.0 else -q


def trajectory(rollout: Any, demo: Any = None, *, dmp: Any = None, goal: Any = None, title: Optional[str] = None,
               path: Optional[str] = None) -> Any:
    """The rollout (solid) against the demo (dashed, the same colour per component):
    positions (when there are any), quaternion components [w, x, y, z] and the
    error ``e_Q = 2 log(goal conj(q))`` (when there are orientations); times from 0.

    ``rollout``, ``demo``: any object with ``t`` and ``y`` and/or ``q`` (a
    trajectory of ``rollout()``, a ``qdmp.data.Demo``; a raw recording's
    quaternions are made sign-continuous). ``dmp``: the DMP of the rollout,
    after it: the demo is then drawn as that run should reproduce it,
    stretched to its tau and scaled to its goal (``dmp.scaled_demo``), as
    ``qdmp reproduce`` compares them. ``goal``: of e_Q, by default the
    rollout's last orientation. Returns the Figure.
    """
    from . import quat

    plt = _pyplot()
    if demo is not None and dmp is not None:
        demo = dmp.scaled_demo(demo)
    y, q = _series(rollout, "y"), _series(rollout, "q")
    if y is None and q is None:
        raise ValueError("rollout: has neither positions (y) nor orientations (q)")
    panels = (["position"] if y is not None else []) + (["quaternion", "error"] if q is not None else [])
    fig, axes = plt.subplots(len(panels), 1, figsize=(8, 2.6 * len(panels) + 0.8), sharex=True, squeeze=False)
    g = None if q is None else quat.normalize(goal if goal is not None else q[-1])
    for ax, panel in zip(axes[:, 0], panels):
        # The demo is drawn last, dashed, wide and pale: where the rollout follows it, both show.
        for source, style in ((rollout, dict(linewidth=1.4)), (demo, dict(linestyle="--", linewidth=2.6, alpha=0.5))):
            if source is None:
                continue
            t = np.asarray(source.t, dtype=float)
            t = t - t[0]
            if panel == "position":
                values, names, unit = _series(source, "y"), ("x", "y", "z"), "m"
            elif panel == "quaternion":
                values, names, unit = _aligned(source, g), ("w", "x", "y", "z"), ""
            else:  # of the aligned quaternions: a recording's sign flip is no jump in e_Q
                qs = _aligned(source, g)
                values, names, unit = (None if qs is None else quat.error(g, qs)), ("x", "y", "z"), "rad"
            if values is None:
                continue
            for c in range(values.shape[1]):
                ax.plot(t, values[:, c], **dict(dict(color=_COLORS[c % len(_COLORS)]), **style))
        label = {"position": "position [m]", "quaternion": "quaternion", "error": "$e_Q$ [rad]"}[panel]
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        names = ("w", "x", "y", "z") if panel == "quaternion" else ("x", "y", "z")
        handles = [plt.Line2D([], [], color=_COLORS[c], linewidth=1.6) for c in range(len(names))]
        ax.legend(handles, names, loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=9, frameon=False)
    axes[-1, 0].set_xlabel("time [s]")
    kinds = [plt.Line2D([], [], color="grey", linewidth=1.6)]
    labels = ["DMP rollout (solid, a colour per component)"]
    if demo is not None:
        kinds.append(plt.Line2D([], [], color="grey", linestyle="--", linewidth=1.4))
        labels.append("demonstration (dashed)" if dmp is None else "demonstration, stretched and scaled to the run")
    fig.suptitle(title or "DMP rollout" + (" against the demonstration" if demo is not None else ""), y=0.995)
    fig.legend(kinds, labels, loc="upper center", bbox_to_anchor=(0.5, 0.965), ncol=len(labels), fontsize=9,
               frameon=False)
    fig.tight_layout(rect=(0, 0, 1, 0.93))
    return _finish(fig, path)


def cycles(rollout: Any, demo: Any, *, dmp: Any, title: Optional[str] = None, path: Optional[str] = None) -> Any:
    """A rhythmic run against its recording, folded on the period: every cycle of the recording (pale, as
    ``dmp.scaled_demo`` gives it for the run) and the run's last whole cycle (solid), against the phase in
    periods (0: the recording's first sample); positions and/or the error ``e = 2 log(Qa conj(q))`` from the
    run's anchor, one colour per component. ``dmp``: the rhythmic DMP of the rollout, after it, unmodulated
    during it. Returns the Figure."""
    from . import quat

    plt = _pyplot()
    if not hasattr(dmp, "come_to_rest"):
        raise ValueError(f"dmp: must be a rhythmic DMP, got {type(dmp).__name__}")
    scaled = dmp.scaled_demo(demo)
    period = float(dmp.period)
    t_run = np.asarray(rollout.t, dtype=float) - float(rollout.t[0])
    last = t_run >= t_run[-1] - period
    if t_run[-1] < period:
        raise ValueError("rollout: is shorter than one period")
    anchor = getattr(dmp, "q_anchor", None)
    anchor = dmp.anchor if anchor is None and _series(rollout, "q") is not None else anchor
    panels = (["position"] if _series(rollout, "y") is not None else []) + (
        ["error"] if _series(rollout, "q") is not None else [])
    fig, axes = plt.subplots(len(panels), 1, figsize=(8, 2.8 * len(panels) + 0.8), sharex=True, squeeze=False)
    for ax, panel in zip(axes[:, 0], panels):
        for source, times, mask, style in ((scaled, np.asarray(scaled.t, float), None,
                                            dict(linewidth=2.4, alpha=0.35)),
                                           (rollout, t_run, last, dict(linewidth=1.4))):
            if panel == "position":
                values = _series(source, "y")
            else:
                q = quat.make_continuous(_series(source, "q"))
                values = quat.error(anchor, quat.same_hemisphere(q, anchor))
            if values is None:
                continue
            phase = times / period
            if mask is not None:
                phase, values = phase[mask], values[mask]
            folded = phase - np.floor(phase)
            breaks = np.flatnonzero(np.diff(folded) < 0) + 1  # each cycle its own line
            for segment in np.split(np.arange(len(folded)), breaks):
                for c in range(values.shape[1]):
                    ax.plot(folded[segment], values[segment, c], **dict(dict(color=_COLORS[c % len(_COLORS)]), **style))
        ax.set_ylabel({"position": "position [m]", "error": "$e$ from the anchor [rad]"}[panel])
        ax.grid(True, alpha=0.3)
        names = ("x", "y", "z")
        handles = [plt.Line2D([], [], color=_COLORS[c], linewidth=1.6) for c in range(len(names))]
        ax.legend(handles, names, loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=9, frameon=False)
    axes[-1, 0].set_xlabel(f"phase [periods of {period:.4g} s]")
    kinds = [plt.Line2D([], [], color="grey", linewidth=1.6), plt.Line2D([], [], color="grey", linewidth=2.4, alpha=0.35)]
    fig.suptitle(title or "Rhythmic DMP: the run's last cycle on the recording's cycles", y=0.995)
    fig.legend(kinds, ["the run's last cycle", "the recording's cycles, folded"], loc="upper center",
               bbox_to_anchor=(0.5, 0.965), ncol=2, fontsize=9, frameon=False)
    fig.tight_layout(rect=(0, 0, 1, 0.93))
    return _finish(fig, path)


def _superquadric_surface(obstacle: Any, grow: float = 0.0, n: int = 24) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Points on an obstacle's surface (radii grown by ``grow``) on an n x n grid of directions: along each
    ray from the centre, the point where ``sum |p_i / a_i|^e_i = 1`` (found by bisection)."""
    theta, phi = np.meshgrid(np.linspace(0.0, np.pi, n), np.linspace(0.0, 2.0 * np.pi, n))
    u = np.stack([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)], axis=-1)
    radii, exponents = obstacle.radii + grow, obstacle.exponents
    low, high = np.zeros(theta.shape), np.full(theta.shape, float(np.sqrt(3.0) * radii.max()))
    for _ in range(40):
        mid = 0.5 * (low + high)
        inside = np.sum(np.abs(mid[..., None] * u / radii) ** exponents, axis=-1) <= 1.0
        low, high = np.where(inside, mid, low), np.where(inside, high, mid)
    R = _rotation_matrix(obstacle.orientation)
    p = (low[..., None] * u) @ R.T + obstacle.center
    return p[..., 0], p[..., 1], p[..., 2]


def _rotation_matrix(q: np.ndarray) -> np.ndarray:
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def _draw_scene(ax: Any, obstacles: Any, via_points: Any) -> List[np.ndarray]:
    """Obstacles (the body shaded, its margin as a wire frame) and via-points (crosses) in a 3-D axes;
    returns the points drawn, for the axes' limits."""
    drawn = []
    for i, o in enumerate(obstacles):
        x, y, z = _superquadric_surface(o)
        ax.plot_surface(x, y, z, color="tab:red", alpha=0.35, linewidth=0, label="obstacle" if i == 0 else None)
        if o.margin > 0:
            x, y, z = _superquadric_surface(o, o.margin, 16)
            ax.plot_wireframe(x, y, z, color="tab:red", linewidth=0.3, alpha=0.5)
        drawn.append(np.stack([x.ravel(), y.ravel(), z.ravel()], axis=1))
    points = [np.asarray(p[1], float) for p in via_points if len(p) >= 2 and p[1] is not None and np.size(p[1]) == 3]
    if points:
        v = np.array(points)
        ax.scatter(v[:, 0], v[:, 1], v[:, 2], marker="x", s=80, color="tab:green", depthshade=False, label="via-point")
        drawn.append(v)
    return drawn


def scene(rollout: Any, demo: Any = None, *, obstacles: Any = (), via_points: Any = (), title: Optional[str] = None,
          path: Optional[str] = None) -> Any:
    """The 3-D path of a position or Cartesian rollout, the demo's dashed, with the ``obstacles``
    (qdmp.SphereObstacle / qdmp.Superquadric: the body shaded, its margin as a wire frame) and
    ``via_points`` (the tuples given to ``set_via_points``: crosses at their positions). Returns the Figure."""
    plt = _pyplot()
    y = _series(rollout, "y")
    if y is None or y.ndim != 2 or y.shape[1] != 3:
        raise ValueError("rollout: needs 3-D positions y (a position or Cartesian rollout)")
    fig = plt.figure(figsize=(7, 6.5))
    ax = fig.add_subplot(projection="3d")
    ax.plot(y[:, 0], y[:, 1], y[:, 2], color="tab:blue", linewidth=2.0, label="DMP rollout")
    everything = [y]
    d = None if demo is None else _series(demo, "y")
    if d is not None:
        ax.plot(d[:, 0], d[:, 1], d[:, 2], color="black", linestyle="--", linewidth=1.2, label="demonstration")
        everything.append(d)
    everything += _draw_scene(ax, obstacles, via_points)
    _equal_axes(ax, np.vstack(everything), 0.0)
    ax.legend(loc="upper left", fontsize=9)
    ax.set_title(title or "Path in space")
    fig.tight_layout()
    return _finish(fig, path)


def _equal_axes(ax: Any, points: np.ndarray, pad: float) -> None:
    low, high = points.min(axis=0) - pad, points.max(axis=0) + pad
    centre, half = (low + high) / 2.0, float((high - low).max()) / 2.0 or 1.0
    for set_lim, c in ((ax.set_xlim, 0), (ax.set_ylim, 1), (ax.set_zlim, 2)):
        set_lim(centre[c] - half, centre[c] + half)  # equal scales: shapes are not distorted
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")


def frames(rollout: Any, demo: Any = None, *, n_frames: int = 10, frame_size: Optional[float] = None,
           title: Optional[str] = None, path: Optional[str] = None, obstacles: Any = (), via_points: Any = ()) -> Any:
    """The path in 3D with ``n_frames`` orientation frames (x red, y green,
    z blue) along it, drawn by pytransform3d; the demo's path dashed; ``obstacles`` and
    ``via_points`` as in :func:`scene`.
    Needs positions (a Cartesian rollout or a demo with ``y``) and pytransform3d
    (``pip install 'qdmp[plot]'``). ``frame_size``: the frames' axis length,
    by default a tenth of the path's extent. Returns the Figure."""
    try:
        from pytransform3d.trajectories import plot_trajectory
    except ImportError:
        raise ImportError("qdmp.plot.frames: needs pytransform3d: pip install 'qdmp[plot]'") from None
    plt = _pyplot()
    y, q = _series(rollout, "y"), _series(rollout, "q")
    if y is None or q is None or y.shape[1] != 3:
        raise ValueError("rollout: needs 3-D positions y and orientations q (a Cartesian rollout or demo)")
    if not isinstance(n_frames, int) or n_frames < 2:
        raise ValueError(f"n_frames: must be an integer >= 2, got {n_frames!r}")
    extent = float(np.ptp(y, axis=0).max()) or 1.0
    size = extent / 10.0 if frame_size is None else float(frame_size)
    fig = plt.figure(figsize=(7, 6.5))
    ax = fig.add_subplot(projection="3d")
    plot_trajectory(ax=ax, P=np.hstack([y, q]), n_frames=n_frames, s=size, show_direction=False,
                    label="DMP rollout", color="tab:blue")
    d = None if demo is None else _series(demo, "y")
    everything = [y]
    if d is not None:
        ax.plot(d[:, 0], d[:, 1], d[:, 2], color="black", linestyle="--", linewidth=1.2, label="demonstration")
        everything.append(d)
    everything += _draw_scene(ax, obstacles, via_points)
    _equal_axes(ax, np.vstack(everything), size)
    ax.legend(loc="upper left", fontsize=9)
    ax.set_title(title or "Path and orientation frames (x red, y green, z blue)")
    fig.tight_layout()
    return _finish(fig, path)
