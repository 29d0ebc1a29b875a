"""The README's Python quick start: fit an orientation DMP to the embedded
demo, roll it out to a new goal, run it online one 1 ms step at a time, and
save the model for C++ (qdmp-rollout, qdmp-rt)."""

import os
import tempfile

import numpy as np

import qdmp

demo = qdmp.default_demo()  # t (N,), q (N, 4) [w, x, y, z], y (N, 3)
dmp = qdmp.OrientationDMP(n_kernels=60, formulation="error").fit(demo.t, demo.q)

goal = [0.3635, 0.6599, -0.5918, 0.2867]
tr = dmp.rollout(dt=1e-3, goal=goal)
print(f"rollout: {len(tr.t)} samples, final error {np.linalg.norm(qdmp.quat.error(goal, tr.q[-1])):.2e} rad")

dmp.reset()  # online: one sample a call
for k in range(1000):
    s = dmp.step(1e-3)  # s.q, s.omega (base frame), s.domega
    if k % 250 == 0:
        print(f"t = {s.t:.3f}  q = {np.round(s.q, 4)}")

path = os.path.join(tempfile.mkdtemp(), "orientation.json")
dmp.save(path)
print(f"saved to {path}; reloaded replays it exactly:",
      np.array_equal(qdmp.load(path).rollout(dt=1e-3).q, dmp.rollout(dt=1e-3).q))
