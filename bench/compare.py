"""qdmp against the libraries users would pick instead, in one process, on one demo.

The demo: qdmp's embedded default (1001 samples over 1 s, positions and a
large rotation with a turning axis), 60 kernels per dimension. Timed:
fit, a full rollout of 1000 steps at 1 ms, and one online step() call;
medians of repeated runs; ratio = peer time / qdmp time (> 1: qdmp faster).
Beside the speed, each library's rollout is compared with the demo
(largest position error, largest orientation angle), so that speed is not
bought with accuracy. Peers: movement_primitives 0.9.1 CartesianDMP (its
Cython step functions) and pydmps 0.2 (position only).
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import platform
import sys
import timeit
import warnings

import numpy as np

import qdmp
from qdmp import quat

REPEATS = 7


def median_time(fn, number: int, setup=None) -> float:
    """Median seconds per call over REPEATS runs of `number` calls."""
    times = []
    for _ in range(REPEATS):
        if setup:
            setup()
        times.append(timeit.timeit(fn, number=number) / number)
    return float(np.median(times))


def orientation_angle(q_run: np.ndarray, q_demo: np.ndarray) -> float:
    return float(np.linalg.norm(quat.error(quat.make_continuous(q_run), q_demo), axis=1).max())


def bench_qdmp(demo):
    out = {}
    dmp = qdmp.CartesianDMP(60)
    out["fit"] = median_time(lambda: dmp.fit(demo.t, demo.y, demo.q), 20)
    out["rollout"] = median_time(lambda: dmp.rollout(dt=1e-3), 20)
    out["step"] = median_time(lambda: dmp.step(1e-3), 1000, setup=dmp.reset)
    tr = dmp.rollout(dt=1e-3)
    out["pos_err"] = float(np.linalg.norm(tr.y - demo.y, axis=1).max())
    out["rot_err"] = orientation_angle(tr.q, demo.q)
    odmp = qdmp.OrientationDMP(60).fit(demo.t, demo.q)
    out["orientation_rollout"] = median_time(lambda: odmp.rollout(dt=1e-3), 20)
    out["orientation_step"] = median_time(lambda: odmp.step(1e-3), 1000, setup=odmp.reset)
    pdmp = qdmp.PositionDMP(60).fit(demo.t, demo.y)
    out["position_fit"] = median_time(lambda: pdmp.fit(demo.t, demo.y), 20)
    out["position_rollout"] = median_time(lambda: pdmp.rollout(dt=1e-3), 20)
    out["position_step"] = median_time(lambda: pdmp.step(1e-3), 1000, setup=pdmp.reset)
    tr = pdmp.rollout(dt=1e-3)
    out["position_pos_err"] = float(np.linalg.norm(tr.y - demo.y, axis=1).max())
    return out


def bench_movement_primitives(demo):
    from movement_primitives.dmp import CartesianDMP

    Y = np.hstack([demo.y, demo.q])
    dmp = CartesianDMP(execution_time=1.0, dt=0.001, n_weights_per_dim=60, int_dt=0.001)
    out = {"fit": median_time(lambda: dmp.imitate(demo.t, Y), 3)}
    dmp.imitate(demo.t, Y)
    dmp.configure(start_y=Y[0], goal_y=Y[-1])
    out["rollout"] = median_time(lambda: dmp.open_loop(), 3)
    state = {"y": Y[0].copy(), "yd": np.zeros(6)}

    def reset():
        dmp.reset()
        state["y"], state["yd"] = Y[0].copy(), np.zeros(6)

    def one_step():
        state["y"], state["yd"] = dmp.step(state["y"], state["yd"])

    out["step"] = median_time(one_step, 200, setup=reset)
    T, Yr = dmp.open_loop()
    n = min(len(T), len(demo.t))
    out["pos_err"] = float(np.linalg.norm(Yr[:n, :3] - demo.y[:n], axis=1).max())
    out["rot_err"] = orientation_angle(Yr[:n, 3:], demo.q[:n])
    return out


def bench_pydmps(demo):
    from pydmps.dmp_discrete import DMPs_discrete

    dmp = DMPs_discrete(n_dmps=3, n_bfs=60, dt=0.001)
    out = {"fit": median_time(lambda: dmp.imitate_path(y_des=demo.y.T), 3)}
    dmp.imitate_path(y_des=demo.y.T)
    out["rollout"] = median_time(lambda: dmp.rollout(), 3)
    out["step"] = median_time(lambda: dmp.step(), 1000, setup=dmp.reset_state)
    y, _, _ = dmp.rollout()
    n = min(len(y), len(demo.t))
    out["pos_err"] = float(np.linalg.norm(y[:n] - demo.y[:n], axis=1).max())
    return out


def fmt_time(seconds: float) -> str:
    if seconds < 1e-3:
        return f"{seconds * 1e6:.2f} us"
    return f"{seconds * 1e3:.2f} ms"


def main() -> int:
    demo = qdmp.default_demo()
    with warnings.catch_warnings(), contextlib.redirect_stdout(io.StringIO()):
        warnings.simplefilter("ignore")
        results = {"qdmp": bench_qdmp(demo)}
        for name, fn in (("movement_primitives", bench_movement_primitives), ("pydmps", bench_pydmps)):
            try:
                results[name] = fn(demo)
            except ImportError as exc:
                results[name] = {"missing": str(exc)}
    q = results["qdmp"]
    lines = [f"Python benchmark on {platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, "
             f"Python {platform.python_version()}, numpy {np.__version__}; median of {REPEATS} runs; "
             "demo: 1001 samples, 1 s, 60 kernels per dimension.", "",
             "| what | qdmp | movement_primitives CartesianDMP | ratio | pydmps (position only) | ratio |",
             "|---|---|---|---|---|---|"]
    mp, pd = results.get("movement_primitives", {}), results.get("pydmps", {})
    rows = (("fit (imitate) 1000 samples", "fit", "fit", "position_fit"),
            ("rollout of 1000 steps", "rollout", "rollout", "position_rollout"),
            ("one online step()", "step", "step", "position_step"))
    for label, key, peer_key, pos_key in rows:
        mp_cell = fmt_time(mp[peer_key]) if peer_key in mp else "n/a"
        mp_ratio = f"{mp[peer_key] / q[key]:.0f}x" if peer_key in mp else "n/a"
        pd_cell = fmt_time(pd[peer_key]) if peer_key in pd else "n/a"
        pd_ratio = f"{pd[peer_key] / q[pos_key]:.0f}x (vs qdmp PositionDMP {fmt_time(q[pos_key])})" \
            if peer_key in pd else "n/a"
        lines.append(f"| {label} | {fmt_time(q[key])} (CartesianDMP) | {mp_cell} | {mp_ratio} | {pd_cell} | {pd_ratio} |")
    lines.append(f"| max position error vs demo | {q['pos_err'] * 1e3:.2f} mm | "
                 f"{mp.get('pos_err', float('nan')) * 1e3:.2f} mm | | {pd.get('pos_err', float('nan')) * 1e3:.2f} mm "
                 f"(qdmp PositionDMP {q['position_pos_err'] * 1e3:.2f} mm) | |")
    lines.append(f"| max orientation error vs demo | {q['rot_err']:.4f} rad | {mp.get('rot_err', float('nan')):.4f} rad"
                 " | | - | |")
    lines += ["", f"qdmp OrientationDMP alone: rollout of 1000 steps {fmt_time(q['orientation_rollout'])}, "
                  f"step() {fmt_time(q['orientation_step'])}.", ""]
    targets = [("Python rollout of 1000 steps <= 0.5 ms", q["orientation_rollout"] <= 5e-4,
                fmt_time(q["orientation_rollout"])),
               ("... and >= 100x movement_primitives open_loop",
                "rollout" in mp and mp["rollout"] / q["rollout"] >= 100,
                f"{mp['rollout'] / q['rollout']:.0f}x" if "rollout" in mp else "n/a"),
               ("Python fit on 1000 samples, 60 kernels <= 1 ms", q["fit"] <= 1e-3, fmt_time(q["fit"])),
               ("... and >= 200x movement_primitives imitate",
                "fit" in mp and mp["fit"] / q["fit"] >= 200,
                f"{mp['fit'] / q['fit']:.0f}x" if "fit" in mp else "n/a"),
               ("Python step() <= 2 us", q["orientation_step"] <= 2e-6, fmt_time(q["orientation_step"]))]
    lines.append("Targets:")
    for what, ok, value in targets:
        lines.append(f"- {what}: {value}, {'met' if ok else 'MISSED'}")
    for name, r in results.items():
        if "missing" in r:
            lines.append(f"- {name} not installed ({r['missing']}): `make bench` installs it")
    text = "\n".join(lines)
    print(text)
    out = os.path.join(os.path.dirname(os.path.abspath(__file__)), "latest_python.md")
    with open(out, "w") as f:
        f.write(text + "\n")
    with open(os.path.join(os.path.dirname(out), "latest_python.json"), "w") as f:
        json.dump(results, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
