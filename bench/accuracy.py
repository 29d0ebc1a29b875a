"""Accuracy of the default fit against the peers, at equal kernel count.

Each library learns a demo with its default fit and rolls it out at the
demo's own start, goal and duration (1 kHz); the table gives the largest
orientation angle (rad) and position distance (mm) between rollout and demo.
Demos: "smooth" (a minimum-jerk pose motion from rest to rest), "recorded"
(qdmp's embedded kinesthetic-like demo: sensor noise, low-pass filtered, a
wind-up past |e_Q| = pi) and "fast start" (the smooth demo cut 25 % into its
motion: it starts at speed; every library starts at rest). Peers:
movement_primitives 0.9.1 CartesianDMP and pydmps 0.2 (position only).
qdmp is measured with its default (ridge least squares, starting at rest),
with the paper's locally weighted regression (lwr), and starting with the
demo's velocity (demo_velocity=True).
"""

from __future__ import annotations

import contextlib
import io
import os
import sys
import warnings

import numpy as np

import qdmp
from qdmp import quat

KERNELS = (20, 30, 60, 100)


def smooth_demo(cut: float = 0.0):
    t = np.linspace(0.0, 1.0, 1001)
    u = cut + (1.0 - cut) * t
    s = u ** 3 * (10.0 - 15.0 * u + 6.0 * u ** 2)
    bump = np.sin(np.pi * u) ** 2
    e = np.stack([1.4 * (1 - s) + 0.3 * bump, -0.9 * (1 - s) + 0.2 * bump * u, 0.5 * (1 - s) - 0.25 * bump], axis=1)
    goal = quat.exp(np.array([0.2, -0.1, 0.3]))
    q = quat.mul(quat.exp(-0.5 * e), np.tile(goal, (len(t), 1)))
    y = np.stack([0.4 + 0.3 * (1 - s), 0.1 * bump * (1 - u), 0.5 - 0.2 * s + 0.05 * bump], axis=1)
    return qdmp.data.Demo(t=t * (1.0 - cut), q=q, y=y)


def angle(q_run, q_demo):
    n = min(len(q_run), len(q_demo))
    return float(np.linalg.norm(quat.error(quat.make_continuous(q_run[:n]), q_demo[:n]), axis=1).max())


def distance(y_run, y_demo):
    n = min(len(y_run), len(y_demo))
    return float(np.linalg.norm(y_run[:n] - y_demo[:n], axis=1).max())


def run_qdmp(demo, kernels, regression, demo_velocity=False):
    dt = demo.t[1] - demo.t[0]
    dmp = qdmp.CartesianDMP(kernels).fit(demo.t, demo.y, demo.q, regression=regression)
    tr = dmp.rollout(dt=dt, demo_velocity=demo_velocity)
    return angle(tr.q, demo.q), distance(tr.y, demo.y)


def run_movement_primitives(demo, kernels):
    from movement_primitives.dmp import CartesianDMP

    dt = demo.t[1] - demo.t[0]
    Y = np.hstack([demo.y, demo.q])
    dmp = CartesianDMP(execution_time=demo.t[-1], dt=dt, n_weights_per_dim=kernels, int_dt=dt)
    dmp.imitate(demo.t, Y)
    dmp.configure(start_y=Y[0], goal_y=Y[-1])
    _, Yr = dmp.open_loop()
    return angle(Yr[:, 3:], demo.q), distance(Yr[:, :3], demo.y)


def run_pydmps(demo, kernels):
    from pydmps.dmp_discrete import DMPs_discrete

    dt = demo.t[1] - demo.t[0]
    dmp = DMPs_discrete(n_dmps=3, n_bfs=kernels, dt=dt / demo.t[-1])  # pydmps runs over unit time
    dmp.imitate_path(y_des=demo.y.T)
    y, _, _ = dmp.rollout()
    return float("nan"), distance(y, demo.y)


def main() -> int:
    demos = {"smooth": smooth_demo(), "recorded": qdmp.default_demo(), "fast start": smooth_demo(cut=0.25)}
    rows = []
    with warnings.catch_warnings(), contextlib.redirect_stdout(io.StringIO()):
        warnings.simplefilter("ignore")
        for name, demo in demos.items():
            for k in KERNELS:
                cells = {"qdmp": run_qdmp(demo, k, "ridge"), "qdmp lwr": run_qdmp(demo, k, "lwr"),
                         "qdmp demo_velocity": run_qdmp(demo, k, "ridge", demo_velocity=True)}
                for peer, fn in (("movement_primitives", run_movement_primitives), ("pydmps", run_pydmps)):
                    try:
                        cells[peer] = fn(demo, k)
                    except ImportError:
                        cells[peer] = (float("nan"), float("nan"))
                rows.append((name, k, cells))
    lines = ["| demo | kernels | qdmp (default) rad / mm | qdmp lwr rad / mm | qdmp demo_velocity rad / mm "
             "| movement_primitives rad / mm | pydmps mm | qdmp default at least as accurate |",
             "|---|---|---|---|---|---|---|---|"]
    for name, k, c in rows:
        q_rot, q_pos = c["qdmp"]
        m_rot, m_pos = c["movement_primitives"]
        p_pos = c["pydmps"][1]
        peers_ok = all(not np.isfinite(v) or q <= v * 1.0001 for q, v in ((q_rot, m_rot), (q_pos, m_pos), (q_pos, p_pos)))
        lines.append(f"| {name} | {k} | {q_rot:.4f} / {q_pos * 1e3:.2f} | {c['qdmp lwr'][0]:.4f} / "
                     f"{c['qdmp lwr'][1] * 1e3:.2f} | {c['qdmp demo_velocity'][0]:.4f} / {c['qdmp demo_velocity'][1] * 1e3:.2f} | {m_rot:.4f} / {m_pos * 1e3:.2f} | {p_pos * 1e3:.2f} | "
                     f"{'yes' if peers_ok else 'NO'} |")
    text = "\n".join(lines)
    print(text)
    with open(os.path.join(os.path.dirname(os.path.abspath(__file__)), "latest_accuracy.md"), "w") as f:
        f.write(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
