"""Figures (matplotlib): a demo against its rollout for users, and the reproduction's figures.

``trajectory(rollout, demo, dmp=dmp)`` draws positions, quaternion components
and the error e_Q, the demo (stretched and scaled to the run) dashed under
the DMP, one colour per component; ``frames(rollout, demo)`` the path in
3D with orientation frames (pytransform3d). Both return the matplotlib
``Figure`` and write it to ``path`` when one is given.
"""

from __future__ import annotations

import os
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

from . import _files

__all__ = ["trajectory", "frames", "close", "Curve", "plot_components", "plot_phase_stop", "plot_lasa", "plot_sensitivity",
           "FORMULATION_LABELS"]

COMPONENTS = ("x", "y", "z")
STYLE = {"demo": dict(color="black", linestyle="--", linewidth=1.6),
         "error": dict(color="tab:blue", linewidth=1.6),
         "ude": dict(color="tab:red", linewidth=1.3)}
FORMULATION_LABELS = {"error": "quaternion error (proposed)", "ude": "Ude et al. (classic)"}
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
        _save(fig, path, 110)
    return fig


def _save(fig: Any, path: Any, dpi: int) -> None:
    """savefig through qdmp's safe writer, in the format of the path's extension."""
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
        # The demo is drawn last, dashed: where the rollout follows it, both show.
        for source, style in ((rollout, dict(linewidth=1.6)), (demo, dict(linestyle="--", linewidth=1.4))):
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


def frames(rollout: Any, demo: Any = None, *, n_frames: int = 10, frame_size: Optional[float] = None,
           title: Optional[str] = None, path: Optional[str] = None) -> Any:
    """The path in 3D with ``n_frames`` orientation frames (x red, y green,
    z blue) along it, drawn by pytransform3d; the demo's path dashed.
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
    if d is not None:
        ax.plot(d[:, 0], d[:, 1], d[:, 2], color="black", linestyle="--", linewidth=1.2, label="demonstration")
    low, high = y.min(axis=0) - size, y.max(axis=0) + size
    if d is not None:
        low, high = np.minimum(low, d.min(axis=0) - size), np.maximum(high, d.max(axis=0) + size)
    centre, half = (low + high) / 2.0, float((high - low).max()) / 2.0
    for set_lim, c in ((ax.set_xlim, 0), (ax.set_ylim, 1), (ax.set_zlim, 2)):
        set_lim(centre[c] - half, centre[c] + half)  # equal scales: frames are not distorted
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.legend(loc="upper left", fontsize=9)
    ax.set_title(title or "Path and orientation frames (x red, y green, z blue)")
    fig.tight_layout()
    return _finish(fig, path)


Curve = Tuple[str, np.ndarray, np.ndarray, Dict[str, Any]]  # label, t (M,), values (M, 3), line style


def plot_components(path: str, title: str, ylabel: str, curves: Sequence[Curve], unit: str = "rad") -> str:
    """One panel per component x, y, z, every curve drawn in each; the legend
    below the panels, where it covers no curve."""
    plt = _pyplot()
    fig, axes = plt.subplots(3, 1, figsize=(8, 8.2), sharex=True)
    for c, ax in enumerate(axes):
        for label, t, values, style in curves:
            ax.plot(t, values[:, c], label=label, **style)
        ax.set_ylabel(f"${ylabel}_{COMPONENTS[c]}$ [{unit}]")
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("time [s]")
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=2, fontsize=9, frameon=False)
    fig.suptitle(title)
    rows = (len(labels) + 1) // 2
    fig.tight_layout(rect=(0, 0.035 * rows + 0.01, 1, 1))
    _save(fig, path, 110)
    plt.close(fig)
    return os.path.basename(path)


def plot_phase_stop(path: str, t: np.ndarray, disturbance: np.ndarray, tau: np.ndarray) -> str:
    """Paper fig. 7: the disturbance (upper) and the adapted tau (lower)."""
    plt = _pyplot()
    fig, (a, b) = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    # Components equal to each other are one curve with one label: drawn
    # apart, all but the last would hide under it.
    groups: List[List[int]] = []
    for c in range(3):
        same = next((g for g in groups if np.array_equal(disturbance[:, g[0]], disturbance[:, c])), None)
        if same is None:
            groups.append([c])
        else:
            same.append(c)
    for g in groups:
        a.plot(t, disturbance[:, g[0]], label=" = ".join(f"u$_{COMPONENTS[c]}$" for c in g), linewidth=1.4)
    a.set_ylabel("disturbance u [N m]")
    a.legend(loc="upper right", fontsize=9)
    a.grid(True, alpha=0.3)
    b.plot(t, tau, color="tab:green", linewidth=1.6)
    b.set_ylabel(r"$\tau$ [s]")
    b.set_xlabel("time [s]")
    b.grid(True, alpha=0.3)
    fig.suptitle(f"Trapezoidal disturbance and temporal-scaling adaptation (27), max tau = {tau.max():.2f}")
    fig.tight_layout()
    _save(fig, path, 110)
    plt.close(fig)
    return os.path.basename(path)


def plot_lasa(path: str, rows: List[Dict[str, Any]]) -> str:
    """Median and worst deviation per formulation, for each tangent scale and goal."""
    plt = _pyplot()
    groups = sorted({(r["scale"], r["goal"], r["alpha_z"]) for r in rows})
    fig, ax = plt.subplots(figsize=(10, 5.6))
    x = np.arange(len(groups))
    width = 0.38
    for k, formulation in enumerate(("error", "ude")):
        med = [r["median_max_dev_rad"] for g in groups for r in rows
               if (r["scale"], r["goal"], r["alpha_z"]) == g and r["formulation"] == formulation]
        worst = [r["worst_max_dev_rad"] for g in groups for r in rows
                 if (r["scale"], r["goal"], r["alpha_z"]) == g and r["formulation"] == formulation]
        color = STYLE[formulation]["color"]
        name = FORMULATION_LABELS[formulation]
        ax.bar(x + (k - 0.5) * width, med, width, color=color, label=f"{name}: median of the shapes")
        ax.scatter(x + (k - 0.5) * width, worst, color=color, edgecolor="black", marker="v", zorder=3,
                   label=f"{name}: worst shape")
    ax.set_xticks(x)
    ax.set_xticklabels([f"x{s}\n{g}\n$\\alpha_z$={a:g}" for s, g, a in groups], fontsize=8)
    ax.set_yscale("log")
    ax.set_ylabel("max angle to the scaled demo [rad]")
    ax.set_title("LASA handwriting shapes on $S^3$: 30 shapes, both formulations\n"
                 "(tangent curve scaled x1/x2/x3, original or rotated goal)")
    ax.grid(True, axis="y", alpha=0.3)
    fig.legend(*ax.get_legend_handles_labels(), loc="lower center", fontsize=8, ncol=2, frameon=False)
    fig.tight_layout(rect=(0, 0.09, 1, 1))
    _save(fig, path, 110)
    plt.close(fig)
    return os.path.basename(path)


SWEEP_LABELS = {"alpha_z": r"$\alpha_z$ ($\beta_z = \alpha_z / 4$)", "goal_scale": r"goal scale s ($e'_{Q0} = s\,e_{Q0}$)",
                "magnitude": r"$|e_{Q0}|$ of the same shape [rad]", "start_velocity": "demo cut into its motion [fraction]"}
DATA_LABELS = {"embedded": "embedded demo", "control": "control demo (no wind-up, starts at rest)",
               "lasa": "30 LASA shapes on $S^3$ (median; worst dotted)"}


def plot_sensitivity(path: str, records: List[Dict[str, Any]]) -> str:
    """The sensitivity map: the largest deviation from the (scaled) demo against each swept value,
    a row a sweep and a column a demo set, a line a formulation (start velocity: from rest solid,
    from the demo's velocity dashed); log scale."""
    plt = _pyplot()
    records = [r for r in records if r.get("scenario") == "sensitivity"]
    sweeps = [s for s in SWEEP_LABELS if any(r["sweep"] == s for r in records)]
    datas = [d for d in DATA_LABELS if any(r["data"] == d for r in records)]
    fig, axes = plt.subplots(len(sweeps), len(datas), figsize=(4.3 * len(datas), 2.9 * len(sweeps) + 0.9),
                             squeeze=False, sharey=True)
    for i, name in enumerate(sweeps):
        for j, data in enumerate(datas):
            ax = axes[i, j]
            for formulation in ("ude", "error"):  # the proposed one on top, thinner: both show where they agree
                starts = ("rest", "demo velocity") if name == "start_velocity" else (None,)
                for start in starts:
                    rows = [r for r in records if (r["sweep"], r["data"], r["formulation"], r["start"]) ==
                            (name, data, formulation, start) and r["max_dev_rad"] is not None]
                    if not rows:
                        continue
                    x = [r["value"] for r in rows]
                    wide = formulation == "ude"
                    style = dict(color=STYLE[formulation]["color"], marker="o", markersize=4.5 if wide else 3.0,
                                 linewidth=2.4 if wide else 1.3, linestyle="--" if start == "demo velocity" else "-")
                    label = FORMULATION_LABELS[formulation] + (f", from {start}" if start else "")
                    ax.plot(x, [r["max_dev_rad"] for r in rows], label=label, **style)
                    if data == "lasa":
                        ax.plot(x, [r["worst_max_dev_rad"] for r in rows], **dict(style, linestyle=":",
                                                                                 linewidth=1.0, marker=None))
            ax.set_yscale("log")
            if name == "alpha_z":
                ax.set_xscale("log")
                ax.set_xticks([5, 10, 15, 30, 60, 120, 250], ["5", "10", "15", "30", "60", "120", "250"])
            ax.yaxis.set_minor_locator(plt.NullLocator())  # minor log ticks cost seconds and say little here
            ax.xaxis.set_minor_locator(plt.NullLocator())
            ax.grid(True, alpha=0.3)
            if i == 0:
                ax.set_title(DATA_LABELS[data], fontsize=10)
            if j == 0:
                ax.set_ylabel("max deviation [rad]")
            ax.set_xlabel(SWEEP_LABELS[name], fontsize=9)
            if name == "magnitude":
                ax.axvline(np.pi, color="grey", linewidth=0.8, linestyle=":")
                ax.text(np.pi, 0.97, r" $\pi$", transform=ax.get_xaxis_transform(), va="top", fontsize=9,
                        color="grey")
    handles: Dict[str, Any] = {}
    for ax in axes.ravel():
        for h, label in zip(*ax.get_legend_handles_labels()):
            handles.setdefault(label, h)
    fig.legend(list(handles.values()), list(handles), loc="lower center", ncol=3, fontsize=9, frameon=False)
    fig.suptitle("What drives each formulation off the demo: largest deviation from the (scaled) demo, "
                 "one property changed at a time", fontsize=11)
    fig.subplots_adjust(left=0.07, right=0.99, top=0.93, bottom=0.11, hspace=0.45, wspace=0.08)
    _save(fig, path, 100)
    plt.close(fig)
    return os.path.basename(path)
