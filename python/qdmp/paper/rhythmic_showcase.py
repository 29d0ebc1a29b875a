"""The rhythmic showcase of ``qdmp reproduce`` (not a claim of the paper): a wiping motion recorded for a few
cycles, its estimated period, the cycle followed, a period and amplitude change during the run, and a stop.
Everything is measured on the run, with the public API (qdmp.RhythmicCartesianDMP)."""

from __future__ import annotations

from typing import Any, Dict, List, Tuple

import numpy as np

from qdmp import quat
from qdmp.data import Demo
from qdmp.plot import close, cycles
from qdmp.rhythmic import RhythmicCartesianDMP

from .figures import plot_components

__all__ = ["WIPING", "recording", "run"]

# The generated recording: a figure eight over a table and a tool rocking with it, recorded at 250 Hz for
# 4.3 cycles from the middle of a cycle, with 0.1 mm and 1 mrad of noise.
WIPING = {"period": 1.4, "cycles": 4.3, "rate": 250.0, "start": 2.0, "position_noise": 1e-4, "angle_noise": 1e-3,
          "centre": np.array([0.5, 0.0, 0.3]), "tool": quat.exp(np.array([0.0, 1.5, 0.0]))}
CHANGE = {"at_cycles": 3.0, "period": 1.05, "amplitude": 1.5, "filter_gain": 8.0}
STOP = {"at_cycles": 7.0, "cycles": 2.0}


def _cycle(t: np.ndarray, period: float) -> Tuple[np.ndarray, np.ndarray]:
    """The noise-free wiping pose at times t for a period."""
    a = 2 * np.pi * np.asarray(t) / period + WIPING["start"]
    y = WIPING["centre"] + np.c_[0.12 * np.sin(a), 0.05 * np.sin(2 * a), 0.01 * np.cos(a)]
    rocking = np.c_[0.25 * np.sin(a), 0.15 * np.sin(2 * a + 0.4), 0.1 * np.cos(a)]
    return y, quat.mul(quat.exp(0.5 * rocking), WIPING["tool"])


def recording(seed: int = 5) -> Demo:
    rng = np.random.default_rng(seed)
    n = int(WIPING["cycles"] * WIPING["period"] * WIPING["rate"]) + 1
    t = np.arange(n) / WIPING["rate"]
    y, q = _cycle(t, WIPING["period"])
    y = y + WIPING["position_noise"] * rng.normal(size=y.shape)
    q = quat.mul(quat.exp(0.5 * WIPING["angle_noise"] * rng.normal(size=(n, 3))), q)
    return Demo(t=t, q=q, y=y)


def _crossing_period(t: np.ndarray, x: np.ndarray) -> float:
    """The mean interval between upward crossings of x's mean."""
    x = x - x.mean()
    ups = [t[k - 1] + (0 - x[k - 1]) / (x[k] - x[k - 1]) * (t[k] - t[k - 1]) for k in range(1, len(x))
           if x[k - 1] < 0 <= x[k]]
    return float(np.mean(np.diff(ups)))


def run(ctx: Any) -> Tuple[List[Dict[str, Any]], List[str], List[str]]:
    """The showcase's records, figures and notes (the scenario's Outcome), on ``ctx.dt``, ``ctx.plots``, ``ctx.path``."""
    demo = recording()
    dmp = RhythmicCartesianDMP().fit(demo.t, demo.y, demo.q)
    period = float(dmp.model.period)
    records: List[Dict[str, Any]] = []

    def record(measure: str, value: float, unit: str, target: str) -> None:
        records.append({"scenario": "rhythmic", "measure": measure, "value": float(value), "unit": unit,
                        "target": target})

    record("period estimated from the recording", period, "s", f"{WIPING['period']:g} s within 0.5 %")
    record("period error", abs(period / WIPING["period"] - 1) * 100, "%", "<= 0.5")
    plain = dmp.rollout(dt=ctx.dt, cycles=6)
    late = plain.t >= 2 * period  # the start from rest has settled
    y_ref, q_ref = _cycle(plain.t[late] * WIPING["period"] / period, WIPING["period"])
    record("cycle followed: position gap after two cycles", np.linalg.norm(plain.y[late] - y_ref, axis=1).max() * 1e3,
           "mm", "<= 1 mm of the noise-free cycle")
    record("cycle followed: orientation gap after two cycles",
           np.linalg.norm(quat.error(q_ref, quat.same_hemisphere(plain.q[late], q_ref)), axis=1).max(), "rad",
           "<= 0.01 rad")
    figures: List[str] = []
    if ctx.plots:  # drawn now: the figure folds the recording on the run as it stands, before it is modulated
        close(cycles(plain, demo, dmp=dmp, title="Rhythmic showcase: the run's last cycle on the recording's cycles",
                     path=ctx.path("rhythmic_cycles.png")))
        figures.append("rhythmic_cycles.png")

    # Online: a faster, wider cycle through the filter, then a stop, stepped at 1 ms as a control loop would.
    dt = 1e-3
    dmp.reset()
    change_step = int(round(CHANGE["at_cycles"] * period / dt))
    stop_step = change_step + int(round((STOP["at_cycles"] - CHANGE["at_cycles"]) * CHANGE["period"] / dt))
    end_step = stop_step + int(round((STOP["cycles"] + 0.5) * CHANGE["period"] / dt))
    t, y, q, yd, omega = [], [], [], [], []
    for k in range(end_step):
        if k == change_step:
            dmp.modulate(period=CHANGE["period"], amplitude=CHANGE["amplitude"], filter_gain=CHANGE["filter_gain"])
        if k == stop_step:
            dmp.come_to_rest(cycles=STOP["cycles"])
        s = dmp.step(dt)
        t.append(s.t), y.append(s.y), q.append(s.q), yd.append(s.yd), omega.append(s.omega)
    t_, y_, q_, yd_, w_ = (np.array(v) for v in (t, y, q, yd, omega))
    jump = lambda v: np.abs(v[change_step] - v[change_step - 1]).max()  # noqa: E731
    steady = lambda v: np.abs(np.diff(v[change_step - 200:change_step - 1], axis=0)).max()  # noqa: E731
    record("velocity change over the step of the switch", jump(yd_), "m/s",
           f"as over a step before it ({steady(yd_):.3g} m/s): no jump")
    record("angular velocity change over the step of the switch", jump(w_), "rad/s",
           f"as over a step before it ({steady(w_):.3g} rad/s): no jump")
    settled = (t_ >= t_[change_step] + 2 * CHANGE["period"]) & (t_ < t_[stop_step])
    measured = _crossing_period(t_[settled], y_[settled, 0])
    record("period measured on the output after the change", measured, "s",
           f"{CHANGE['period']:g} s within 0.5 % ({abs(measured / CHANGE['period'] - 1) * 100:.3f} %)")
    before = (t_ >= t_[change_step] - period) & (t_ < t_[change_step])
    after = (t_ >= t_[stop_step] - CHANGE["period"]) & (t_ < t_[stop_step])
    record("amplitude measured after the change (x excursion ratio)",
           np.ptp(y_[after, 0]) / np.ptp(y_[before, 0]), "", f"{CHANGE['amplitude']:g}")
    record(f"distance to the anchor {STOP['cycles'] + 0.5:g} periods after the stop",
           np.linalg.norm(y_[-1] - dmp.y_anchor) * 1e3, "mm", f"at rest at the anchor ({STOP['cycles']:g} cycles)")
    record("speed at the end", np.linalg.norm(yd_[-1]), "m/s", "at rest")

    if ctx.plots:
        e = quat.error(dmp.q_anchor, quat.same_hemisphere(q_, dmp.q_anchor))
        marks = f"change at {t_[change_step]:.2f} s, stop at {t_[stop_step]:.2f} s"
        figures.append(plot_components(ctx.path("rhythmic_online_position.png"),
                                       f"Rhythmic showcase online: faster and wider, then a stop ({marks})", "y",
                                       [("rhythmic Cartesian DMP", t_, y_, dict(color="tab:blue", linewidth=1.3))],
                                       unit="m"))
        figures.append(plot_components(ctx.path("rhythmic_online_error.png"),
                                       f"Rhythmic showcase online: the tool's error from the anchor ({marks})", "e",
                                       [("rhythmic Cartesian DMP", t_, e, dict(color="tab:blue", linewidth=1.3))]))
    notes = ["Not a claim of the paper: qdmp's rhythmic DMPs (docs/rhythmic.md) on a generated wiping recording "
             f"({WIPING['cycles']:g} cycles of {WIPING['period']:g} s at {WIPING['rate']:g} Hz from the middle of a "
             f"cycle, {WIPING['position_noise'] * 1e3:g} mm and {WIPING['angle_noise'] * 1e3:g} mrad of noise), "
             "learned by a RhythmicCartesianDMP (50 kernels, alpha_z = 10) with its period estimated; the online "
             f"run changes to a period of {CHANGE['period']:g} s and {CHANGE['amplitude']:g} times the amplitude "
             f"(filter gain {CHANGE['filter_gain']:g}) after {CHANGE['at_cycles']:g} cycles, then comes to rest at "
             f"the anchor in {STOP['cycles']:g} cycles."]
    return records, figures, notes
