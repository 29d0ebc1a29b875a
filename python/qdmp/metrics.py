"""Numbers that compare a DMP run with its (scaled) demonstration."""

from __future__ import annotations

from typing import Any, Dict

import numpy as np

from ._validate import real_array

__all__ = ["deviation", "orientation_gap", "count_reversals", "excess_reversals", "per_component_scale"]


def deviation(run: Any, reference: Any) -> Dict[str, float]:
    """Largest and RMS distance between two error trajectories sampled alike
    ((M, 3) each): ``max_dev_rad`` and ``rms_dev_rad``."""
    a, b = real_array("run", run), real_array("reference", reference)
    if a.shape != b.shape or a.ndim != 2:
        raise ValueError(f"reference: must have the shape of run {a.shape}, got {b.shape}")
    d = np.linalg.norm(a - b, axis=1)
    return {"max_dev_rad": float(d.max()), "rms_dev_rad": float(np.sqrt(np.mean(d ** 2)))}


def orientation_gap(q_ref: Any, q: Any) -> np.ndarray:
    """The angle |2 log(q_ref conj(q))| between two orientation trajectories (M,): a distance on
    SO(3), meaningful also where an error trajectory leaves the |e| < 2 pi range of log."""
    from . import quat

    return np.linalg.norm(quat.error(q_ref, q), axis=1)


def count_reversals(omega: Any, threshold: Any) -> int:
    """Sign changes of each component of ``omega`` (M, 3), counted with
    hysteresis: a component must swing from above ``+threshold`` to below
    ``-threshold`` (or back), so noise around zero does not count.
    ``threshold`` is one number or one per component."""
    w = real_array("omega", omega)
    if w.ndim != 2:
        raise ValueError(f"omega: must have shape (M, 3), got {w.shape}")
    thr = np.broadcast_to(real_array("threshold", threshold), (w.shape[1],))
    signs = np.where(w > thr, 1, np.where(w < -thr, -1, 0))
    total = 0
    for c in range(w.shape[1]):
        outside = signs[signs[:, c] != 0, c]  # the band |omega| <= threshold keeps the last sign
        total += int(np.count_nonzero(outside[1:] != outside[:-1]))
    return total


def excess_reversals(omega_run: Any, omega_demo: Any, fraction: float = 0.05) -> int:
    """Reversals of the run beyond the demo's own, with the threshold set to
    ``fraction`` of the demo's peak |omega| per component."""
    demo = real_array("omega_demo", omega_demo)
    threshold = fraction * np.abs(demo).max(axis=0)
    return count_reversals(omega_run, threshold) - count_reversals(demo, threshold)


def per_component_scale(base: Any, scaled: Any) -> np.ndarray:
    """Least-squares factor per component with ``scaled ~ base * factor``."""
    a, b = real_array("base", base), real_array("scaled", scaled)
    if a.shape != b.shape:
        raise ValueError(f"scaled: must have the shape of base {a.shape}, got {b.shape}")
    return np.sum(a * b, axis=0) / np.sum(a * a, axis=0)
