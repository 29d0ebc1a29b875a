"""A rhythmic orientation DMP: learn a tool's rocking from four noisy cycles recorded from the middle of a
cycle, replay it, make it faster and wider while it runs, and bring it to rest at the anchor."""

import numpy as np

import qdmp

rng = np.random.default_rng(2)
t = np.arange(0, 4 * 1.2, 0.005)  # 200 Hz, period 1.2 s
a = 2 * np.pi * t / 1.2 + 1.0
rocking = np.c_[0.3 * np.sin(a), 0.2 * np.sin(2 * a), 0.1 * np.cos(a)] + 1e-3 * rng.normal(size=(len(t), 3))
q = qdmp.quat.exp(0.5 * rocking)

dmp = qdmp.RhythmicOrientationDMP().fit(t, q)  # the period estimated
print(f"period {dmp.model.period:.4f} s (recorded at 1.2 s), anchor {np.round(dmp.model.anchor, 4)}")

run = dmp.rollout(cycles=4)
print(f"rollout: {len(run.t)} samples over {run.t[-1]:.2f} s")

dmp.reset()
for k in range(6000):
    if k == 2000:
        dmp.modulate(period=0.9, amplitude=1.3, filter_gain=8.0)  # faster and wider, smoothly
    if k == 4000:
        dmp.come_to_rest(cycles=1.5)
    s = dmp.step(1e-3)
print(f"after {s.t:.1f} s: {np.linalg.norm(qdmp.quat.error(dmp.anchor, s.q)):.1e} rad from the anchor")
