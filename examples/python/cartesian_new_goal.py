"""A whole pose: fit a Cartesian DMP to a recorded demo (here the embedded
one, written to CSV as a recording would be), then replay it to a goal 5 cm
away and turned 20 degrees, twice as slow, and compare with the demo."""

import os
import tempfile

import numpy as np

import qdmp
from qdmp import quat

recording = os.path.join(tempfile.mkdtemp(), "recording.csv")
qdmp.data.save_demo(qdmp.default_demo(), recording)  # stands in for your own file

demo = qdmp.load_demo(recording)
dmp = qdmp.CartesianDMP(n_kernels=60, formulation="error").fit(demo.t, demo.poses)

y_goal = demo.y[-1] + [0.05, 0.0, 0.0]
q_goal = quat.mul(quat.from_rotvec([0.0, 0.0, np.radians(20.0)]), demo.q[-1])
tr = dmp.rollout(dt=1e-3, y_goal=y_goal, q_goal=q_goal, time_scale=2.0)

print(f"demo: {demo}, run: {tr.t[-1]:.2f} s")
print(f"position error at the end: {np.linalg.norm(tr.y[-1] - y_goal):.2e} m")
print(f"orientation error at the end: {np.linalg.norm(quat.error(q_goal, tr.q[-1])):.2e} rad")
