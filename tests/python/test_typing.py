"""The package's types as a user's type checker sees them: mypy --strict on a script that uses
them, and on one that misuses them (the stubs of qdmp._core and the typed layer must match)."""

import os
import subprocess
import sys
import textwrap

import pytest

pytest.importorskip("mypy")

GOOD = """
    import numpy as np
    import numpy.typing as npt
    import qdmp

    demo = qdmp.default_demo(samples=101)
    cart = qdmp.CartesianDMP(20).fit(demo.t, demo.poses)
    sample: qdmp.CartesianSample = cart.step(1e-3)
    q: npt.NDArray[np.float64] = sample.q
    poses: npt.NDArray[np.float64] = cart.rollout(dt=0.01).poses
    o = qdmp.OrientationDMP(10, formulation="ude").fit(demo.t, demo.q)
    so: qdmp.OrientationSample = o.step(1e-3, q_robot=demo.q[0])
    omega: npt.NDArray[np.float64] = o.rollout().omega
    p: qdmp.PositionSample = qdmp.PositionDMP(10).fit(demo.t, demo.y).step(1e-3)
    rotvec: np.ndarray = qdmp.quat.to_rotvec(demo.q)
    tau: float = cart.model.position.tau + sample.tau
"""

BAD = """
    import qdmp

    demo = qdmp.default_demo(samples=101)
    o = qdmp.OrientationDMP(10).fit(demo.t, demo.q)
    wrong: qdmp.PositionSample = o.step(1e-3)
    o.step(1e-3).y
"""


def _mypy(tmp_path, name, code):
    script = tmp_path / name
    script.write_text(textwrap.dedent(code))
    env = dict(os.environ, MYPY_CACHE_DIR=str(tmp_path / "cache"))
    return subprocess.run([sys.executable, "-m", "mypy", "--strict", "--no-error-summary", str(script)],
                          capture_output=True, text=True, env=env, cwd=tmp_path)


def test_a_users_script_type_checks_and_misuse_is_caught(tmp_path):
    good = _mypy(tmp_path, "good.py", GOOD)
    assert good.returncode == 0, good.stdout + good.stderr
    bad = _mypy(tmp_path, "bad.py", BAD)
    assert bad.returncode == 1, bad.stdout + bad.stderr
    assert 'Incompatible types in assignment (expression has type "OrientationSample"' in bad.stdout
    assert '"OrientationSample" has no attribute "y"' in bad.stdout
