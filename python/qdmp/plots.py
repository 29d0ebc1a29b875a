"""Figures of the reproduction (matplotlib, written to PNG files)."""

from __future__ import annotations

import os
from typing import Any, Dict, List, Sequence, Tuple

import numpy as np

__all__ = ["Curve", "plot_components", "plot_phase_stop", "plot_lasa"]

COMPONENTS = ("x", "y", "z")
STYLE = {"demo": dict(color="black", linestyle="--", linewidth=1.6),
         "error": dict(color="tab:blue", linewidth=1.6),
         "ude": dict(color="tab:red", linewidth=1.3)}


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


Curve = Tuple[str, np.ndarray, np.ndarray, Dict[str, Any]]  # label, t (M,), values (M, 3), line style


def plot_components(path: str, title: str, ylabel: str, curves: Sequence[Curve], unit: str = "rad") -> str:
    """One panel per component x, y, z, every curve drawn in each."""
    plt = _pyplot()
    fig, axes = plt.subplots(3, 1, figsize=(8, 7.5), sharex=True)
    for c, ax in enumerate(axes):
        for label, t, values, style in curves:
            ax.plot(t, values[:, c], label=label, **style)
        ax.set_ylabel(f"${ylabel}_{COMPONENTS[c]}$ [{unit}]")
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("time [s]")
    axes[0].legend(loc="best", fontsize=9)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return os.path.basename(path)


def plot_phase_stop(path: str, t: np.ndarray, disturbance: np.ndarray, tau: np.ndarray) -> str:
    """Paper fig. 7: the disturbance (upper) and the adapted tau (lower)."""
    plt = _pyplot()
    fig, (a, b) = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    for c in range(3):
        a.plot(t, disturbance[:, c], label=f"u$_{COMPONENTS[c]}$", linewidth=1.4)
    a.set_ylabel("disturbance u [N m]")
    a.legend(loc="best", fontsize=9)
    a.grid(True, alpha=0.3)
    b.plot(t, tau, color="tab:green", linewidth=1.6)
    b.set_ylabel(r"$\tau$ [s]")
    b.set_xlabel("time [s]")
    b.grid(True, alpha=0.3)
    fig.suptitle(f"Trapezoidal disturbance and temporal-scaling adaptation (27), max tau = {tau.max():.2f}")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return os.path.basename(path)


def plot_lasa(path: str, rows: List[Dict[str, Any]]) -> str:
    """Median and worst deviation per formulation, for each tangent scale and goal."""
    plt = _pyplot()
    groups = sorted({(r["scale"], r["goal"], r["alpha_z"]) for r in rows})
    fig, ax = plt.subplots(figsize=(10, 5))
    x = np.arange(len(groups))
    width = 0.38
    for k, formulation in enumerate(("error", "ude")):
        med = [r["median_max_dev_rad"] for g in groups for r in rows
               if (r["scale"], r["goal"], r["alpha_z"]) == g and r["formulation"] == formulation]
        worst = [r["worst_max_dev_rad"] for g in groups for r in rows
                 if (r["scale"], r["goal"], r["alpha_z"]) == g and r["formulation"] == formulation]
        color = STYLE[formulation]["color"]
        ax.bar(x + (k - 0.5) * width, med, width, color=color, label=f"{formulation}: median")
        ax.scatter(x + (k - 0.5) * width, worst, color=color, marker="v", zorder=3, label=f"{formulation}: worst")
    ax.set_xticks(x)
    ax.set_xticklabels([f"x{s}\n{g}\naz={a:g}" for s, g, a in groups], fontsize=8)
    ax.set_yscale("log")
    ax.set_ylabel("max angle to the scaled demo [rad]")
    ax.set_title("LASA handwriting on S^3: 30 shapes, both formulations")
    ax.grid(True, axis="y", alpha=0.3)
    ax.legend(fontsize=8, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return os.path.basename(path)
