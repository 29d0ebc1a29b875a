"""The reproduction's figures (matplotlib): error and omega components of both
formulations against the demo, tau under the disturbance, the LASA summary and
the sensitivity map. Written through ``qdmp.plot.save``."""

from __future__ import annotations

import os
from typing import Any, Dict, List, Sequence, Tuple

import numpy as np

from qdmp.plot import save

__all__ = ["Curve", "STYLE", "FORMULATION_LABELS", "plot_components", "plot_phase_stop", "plot_lasa",
           "plot_sensitivity"]

COMPONENTS = ("x", "y", "z")
STYLE = {"demo": dict(color="black", linestyle="--", linewidth=1.6),
         "error": dict(color="tab:blue", linewidth=1.6),
         "ude": dict(color="tab:red", linewidth=1.3)}
FORMULATION_LABELS = {"error": "quaternion error (proposed)", "ude": "Ude et al. (classic)"}


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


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
    save(fig, path, 110)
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
    save(fig, path, 110)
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
    save(fig, path, 110)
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
    save(fig, path, 100)
    plt.close(fig)
    return os.path.basename(path)
