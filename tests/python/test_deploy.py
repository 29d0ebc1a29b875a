"""Train in Python, run in C++, and the reverse: one model format, read and
written by the C++ core.

- a model saved from Python rolls out in a C++ program built against the
  installed package (find_package(qdmp)) exactly as in Python;
- a model fitted and saved in C++ rolls out in Python exactly as in C++;
- ``qdmp-rt --model`` runs an orientation or Cartesian model saved from Python
  on the simulated LWR4+ and its DMP follows Python's rollout;
- files of format version 1 (qdmp 0.1) load and roll out as they did;
- qdmp built without its robot part imports, and qdmp.robot says what is missing.

``make test`` builds the consumer and configures qdmp without its robot part,
and passes their paths in QDMP_CONSUMER and QDMP_CORE_ONLY; run by hand
without them, those tests are skipped with the reason.
"""

import glob
import os
import re
import shutil
import subprocess
import sys

import numpy as np
import pytest

import qdmp
from qdmp import quat

DATA = os.path.join(os.path.dirname(__file__), "..", "data")


def _tool(env: str) -> str:
    path = os.environ.get(env)
    if not path:
        pytest.skip(f"{env} is not set (make test sets it)")
    assert os.path.exists(path), f"{env}={path} does not exist: the build step before the tests failed"
    return path


def _qdmp_rt() -> str:
    return _program("qdmp-rt")


def _models(demo):
    return {
        "position": qdmp.PositionDMP(30, alpha_z=40.0, stop="tau", stop_gain=30.0).fit(demo.t, demo.y),
        # gated, Ude leaves the demo by 0.9 rad: its check off, the parity of the languages is what is tested
        "orientation": qdmp.OrientationDMP(30, formulation="ude", gate="phase", coupling="spatial",
                                           coupling_gain=4.0).fit(demo.t, demo.q, ude_max_deviation=float("inf")),
        "cartesian": qdmp.CartesianDMP(30, formulation="error", stop="phase", stop_gain=10.0,
                                       rotation_weight=0.5).fit(demo.t, demo.y, demo.q),
        **_rhythmic_models(),
    }


def _rhythmic_models():
    t, y, q = _wiping(qdmp.robot.LWR4p())
    return {
        "rhythmic_position": qdmp.RhythmicPositionDMP(30, stop="phase", stop_gain=5.0).fit(t, y),
        "rhythmic_orientation": qdmp.RhythmicOrientationDMP(30, coupling="spatial", coupling_gain=2.0).fit(t, q),
        "rhythmic_cartesian": qdmp.RhythmicCartesianDMP(30, integrator="euler", rotation_weight=0.5).fit(t, y, q),
    }


def _columns(tr):
    if isinstance(tr, qdmp.PositionTrajectory):
        return np.column_stack([tr.t, tr.y, tr.yd])
    if isinstance(tr, qdmp.OrientationTrajectory):
        return np.column_stack([tr.t, tr.q, tr.omega])
    return np.column_stack([tr.t, tr.y, tr.yd, tr.q, tr.omega])


def _program(name: str) -> str:
    """A program the wheel installs next to ``python`` (qdmp-rollout, qdmp-rt)."""
    found = shutil.which(name, path=os.path.dirname(sys.executable) + os.pathsep + os.environ.get("PATH", ""))
    assert found, f"{name} is not on the environment's PATH: `pip install .` puts it next to `qdmp`"
    return found


def _example(name: str) -> str:
    """An example program of examples/cpp, built against the wheel by make test."""
    return os.path.join(os.path.dirname(_tool("QDMP_CONSUMER")), "examples", name)


def _rollout_csv(program: str, model, out) -> np.ndarray:
    run = subprocess.run([program, str(model), "--dt", "0.001", "--out", str(out)], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    return np.loadtxt(out, delimiter=",", skiprows=1)


@pytest.mark.parametrize("kind", ["position", "orientation", "cartesian", "rhythmic_position", "rhythmic_orientation",
                                  "rhythmic_cartesian"])
def test_a_model_saved_in_python_rolls_out_identically_in_a_cpp_program(kind, small_demo, tmp_path):
    dmp = _models(small_demo)[kind]
    path = tmp_path / "model.json"
    dmp.save(path)
    python = _columns(dmp.rollout(dt=1e-3))
    cpp = _rollout_csv(_program("qdmp-rollout"), path, tmp_path / "rollout.csv")  # examples/cpp/rollout_model.cpp
    assert cpp.shape == python.shape
    assert np.abs(cpp - python).max() <= 1e-12


def test_qdmp_rollout_writes_a_header_and_refuses_bad_arguments(small_demo, tmp_path):
    path = tmp_path / "model.json"
    _models(small_demo)["cartesian"].save(path)
    run = subprocess.run([_program("qdmp-rollout"), str(path)], capture_output=True, text=True, check=True)
    assert run.stdout.splitlines()[0] == "t,x,y,z,vx,vy,vz,qw,qx,qy,qz,wx,wy,wz"
    for args, message in (([str(path), "--dt", "-1"], "--dt: must be a positive number"),
                          ([str(tmp_path / "missing.json")], "missing.json"), ([], "usage")):
        run = subprocess.run([_program("qdmp-rollout"), *args], capture_output=True, text=True)
        assert run.returncode != 0 and message in run.stderr, run.stderr


def test_the_cpp_quick_start_example_runs():
    run = subprocess.run([_example("quickstart")], capture_output=True, text=True, check=True)
    assert "rollout: 1001 samples" in run.stdout


def test_the_cpp_rhythmic_example_runs():
    run = subprocess.run([_example("rhythmic_wipe")], capture_output=True, text=True, check=True)
    assert "period estimated: 1.4000 s" in run.stdout
    distance = float(re.search(r"after 7.0 s: ([0-9.e+-]+) m from the anchor", run.stdout).group(1))
    assert distance < 1e-4


@pytest.mark.parametrize("kind", ["position", "orientation", "cartesian"])
def test_a_model_saved_in_cpp_rolls_out_identically_in_python(kind, tmp_path):
    consumer = _tool("QDMP_CONSUMER")
    path = tmp_path / "model.json"
    subprocess.run([consumer, kind, str(path)], check=True, capture_output=True, text=True)
    dmp = qdmp.load(path)
    assert type(dmp).__name__ == {"position": "PositionDMP", "orientation": "OrientationDMP",
                                  "cartesian": "CartesianDMP"}[kind]
    assert dmp.stop == "phase" and dmp.stop_gain == 20.0
    cpp = _rollout_csv(_program("qdmp-rollout"), path, tmp_path / "rollout.csv")
    assert np.abs(cpp - _columns(dmp.rollout(dt=1e-3))).max() <= 1e-12
    # and Python writes the same text back
    assert qdmp.io.to_json(dmp) == path.read_text()


def _rt_log(path):
    with open(path, encoding="utf-8") as f:
        header = f.readline().strip().split(",")
    return header, np.loadtxt(path, delimiter=",", skiprows=1)


def _wiping(arm):
    """Four cycles of a wiping motion about the experiment's flange pose: a figure eight and a rocking tool."""
    p0, q0 = arm.fk(qdmp.robot.EXPERIMENT_SEED)
    t = np.arange(0, 4 * 1.5, 0.004)
    a = 2 * np.pi * t / 1.5
    y = p0 + np.c_[0.05 * np.sin(a), 0.03 * np.sin(2 * a), 0.0 * a]
    q = quat.mul(quat.exp(0.5 * np.c_[0.15 * np.sin(a), 0.1 * np.cos(a), 0.05 * np.sin(2 * a)]), q0)
    return t, y, q


@pytest.mark.parametrize("kind", ["orientation", "cartesian", "rhythmic_orientation", "rhythmic_cartesian"])
def test_qdmp_rt_runs_a_model_saved_in_python(kind, tmp_path):
    demo = qdmp.robot.experiment_demo()
    if kind == "orientation":
        dmp = qdmp.OrientationDMP(60, formulation="error").fit(demo.t, demo.q)
    elif kind.startswith("rhythmic"):
        t, y, q = _wiping(qdmp.robot.LWR4p())
        dmp = (qdmp.RhythmicCartesianDMP().fit(t, y, q) if kind == "rhythmic_cartesian"
               else qdmp.RhythmicOrientationDMP().fit(t, q))
    else:
        # A small reach around the experiment's flange position.
        arm = qdmp.robot.LWR4p()
        p0, _ = arm.fk(qdmp.robot.EXPERIMENT_SEED)
        s = np.linspace(0.0, 1.0, len(demo.t))
        y = p0 + np.outer(10 * s ** 3 - 15 * s ** 4 + 6 * s ** 5, [0.05, -0.03, 0.04])
        dmp = qdmp.CartesianDMP(60, formulation="ude").fit(demo.t, y, demo.q)
    model, log = tmp_path / "model.json", tmp_path / "log.csv"
    dmp.save(model)
    run = subprocess.run([_qdmp_rt(), "--model", str(model), "--free-run", "--no-realtime", "--duration", "2.0",
                          "--log", str(log)], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert "tracking:" in run.stdout and "timing:" in run.stdout
    header, rows = _rt_log(log)
    assert header[:8] == ["t", "q1", "q2", "q3", "q4", "q5", "q6", "q7"]
    assert header[-6:] == ["x_dmp", "y_dmp", "z_dmp", "compute_s", "lateness_s", "limits"]
    documented = open(os.path.join(os.path.dirname(__file__), "..", "..", "docs", "guide.md"), encoding="utf-8").read()
    for column in header:
        assert f"`{column}`" in documented or f"{column}," in documented or f", {column}`" in documented \
            or column in ("q1", "q2", "q3", "q4", "q5", "q6", "q7"), column
    tr = dmp.rollout(dt=1e-3, duration=2.0)
    q_dmp = rows[:, [header.index(c) for c in ("qw_dmp", "qx_dmp", "qy_dmp", "qz_dmp")]]
    assert rows.shape[0] == len(tr.t)
    assert np.abs(rows[:, 0] - tr.t).max() <= 1e-12
    assert np.linalg.norm(quat.error(tr.q, q_dmp), axis=1).max() <= 1e-12
    y_dmp = rows[:, [header.index(c) for c in ("x_dmp", "y_dmp", "z_dmp")]]
    if kind.endswith("cartesian"):
        assert np.abs(y_dmp - tr.y).max() <= 1e-12
    else:
        assert np.abs(y_dmp - y_dmp[0]).max() == 0.0  # the held position
    robot_q = rows[:, [header.index(c) for c in ("qw", "qx", "qy", "qz")]]
    assert np.linalg.norm(quat.error(q_dmp, robot_q), axis=1).max() < 1e-3
    assert rows[:, -1].max() == 0  # no joint limit was touched
    assert f"limits: 0 of {len(rows)} logged cycles held a joint at a position limit, 0 at a velocity limit" in run.stdout
    assert "warning" not in run.stderr


def test_qdmp_rt_reports_bad_models_and_options(tmp_path, small_demo):
    rt = _qdmp_rt()
    position = tmp_path / "position.json"
    qdmp.PositionDMP(10).fit(small_demo.t, small_demo.y).save(position)
    broken = tmp_path / "broken.json"
    broken.write_text('{"format": "qdmp-model", "version": 1}')
    for args, message in (([f"--model", str(position)], "holds a position model"),
                          ([f"--model", str(broken)], "missing field"),
                          ([f"--model", str(tmp_path / "none.json")], "cannot be read"),
                          (["--duration", "abc"], "--duration needs a finite number"),
                          (["--q-init", "1,2"], "--q-init has 2 values but the arm has 7 joints"),
                          (["--urdf", "arm.urdf"], "--urdf needs --base and --tip"),
                          (["--bogus"], "unknown option --bogus"),
                          (["--position", "3,0,0"], "start: the start pose (position 3, 0, 0 m; orientation [w, x, y, z] "),
                          (["--position", "3,0,0"], "give --position (orientation models: the flange position held) or "
                                                    "--q-init")):
        run = subprocess.run([rt, *args, "--free-run", "--duration", "0.01"] if args[0] != "--duration" else [rt, *args],
                             capture_output=True, text=True)
        assert run.returncode in (1, 2), (args, run.stdout)
        assert message in run.stderr, (args, run.stderr)
        assert "Traceback" not in run.stderr
    version = subprocess.run([rt, "--version"], capture_output=True, text=True, check=True)
    assert version.stdout.strip() == f"qdmp-rt {qdmp.__version__}"


@pytest.mark.parametrize("args", [
    ["--help"],
    ["--duration", "0.2", "--free-run"],  # its default model, the paper's experiment
    # a saved orientation model whose start the seed's flange position cannot reach: held elsewhere
    ["--model", os.path.join(DATA, "format_v2", "orientation.json"), "--position", "0.45,-0.1,0.6", "--free-run"],
], ids=["help", "default-model", "orientation-model-held-position"])
def test_qdmp_rt_runs(args):
    run = subprocess.run([_qdmp_rt(), *args], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert "Traceback" not in run.stderr and run.stdout


def test_qdmp_rt_runs_a_urdf_chain(tmp_path):
    demo = qdmp.robot.experiment_demo()
    model = tmp_path / "model.json"
    qdmp.OrientationDMP(30).fit(demo.t, demo.q).save(model)
    seed = ",".join(str(v) for v in qdmp.robot.EXPERIMENT_SEED)
    run = subprocess.run([_qdmp_rt(), "--model", str(model), "--urdf", os.path.join(DATA, "lwr4p.urdf"), "--base",
                          "base", "--tip", "flange", "--q-init", seed, "--free-run", "--duration", "0.2"],
                         capture_output=True, text=True)
    assert run.returncode == 0, run.stderr


@pytest.mark.parametrize("kind", ["orientation", "position", "cartesian"])
def test_files_of_format_version_1_still_load_and_roll_out_as_before(kind):
    """The step now takes the forcing term from its table (docs/conventions.md,
    The forcing term in the step), within 5e-12 of max |w| of the full kernel
    sum where qdmp 0.1 summed the kernels to 1e-10: that moves these rollouts
    by up to 9e-12, so they are compared with 0.1's to 1e-10."""
    dmp = qdmp.load(os.path.join(DATA, "format_v1", f"{kind}.json"))
    expected = np.load(os.path.join(DATA, "format_v1", "rollouts.npz"))
    assert dmp.integrator == "rk4"
    dmp.set_integrator("euler")  # qdmp 0.1 rolled them out with its first-order scheme
    tr = dmp.rollout(dt=0.01)
    if kind == "orientation":
        assert dmp.formulation == "ude" and dmp.gate == "phase" and dmp.stop == "tau"
        assert np.abs(tr.q - expected["o_q"]).max() <= 1e-10
        assert np.abs(tr.omega - expected["o_omega"]).max() <= 1e-9
    elif kind == "position":
        assert dmp.coupling == "spatial" and dmp.coupling_gain == 3.0
        assert np.abs(tr.y - expected["p_y"]).max() <= 1e-10
    else:
        assert dmp.stop == "phase" and dmp.rotation_weight == 1.0
        assert np.abs(tr.y - expected["c_y"]).max() <= 1e-10
        assert np.abs(tr.q - expected["c_q"]).max() <= 1e-10
    assert qdmp.io.to_dict(dmp)["version"] == qdmp.FORMAT_VERSION


@pytest.mark.parametrize("kind", ["orientation", "position", "cartesian"])
def test_files_of_format_version_2_still_load_and_roll_out_as_before(kind):
    """Written by qdmp 0.2.0; rolled out there with Runge-Kutta 4 at 10 ms.

    Since 0.2.0 the step takes the forcing term at its middle stages from
    the forcing term's table, and Ude's step integrates in the chart of its
    own e_Q below |e_Q| = 3 pi / 2 instead of on the group
    (docs/conventions.md, Integration): a scheme of the same order whose
    10 ms error differs from 0.2.0's. That moves these 10 ms rollouts by up
    to 2.3e-8 (the Cartesian file's Ude orientation; its error against the
    0.1 ms rollout falls from 2.8e-8 to 1.7e-8), less than the scheme's own
    error at that step: each rollout is compared with 0.2.0's to 5e-8 (a
    misread field would move it by far more), and its error against a
    0.1 ms rollout with 0.2.0's."""
    dmp = qdmp.load(os.path.join(DATA, "format_v2", f"{kind}.json"))
    expected = np.load(os.path.join(DATA, "format_v2", "rollouts.npz"))
    start = {"demo_velocity": True} if kind != "cartesian" else {}
    coarse, fine = dmp.rollout(dt=0.01, **start), dmp.rollout(dt=1e-4, **start)
    if kind == "orientation":
        assert dmp.formulation == "error" and dmp.stop == "phase"
        assert np.allclose(dmp.model.e0, quat.error(dmp.model.goal, dmp.model.q0), rtol=0, atol=1e-15)
        compared = [("q", "o_q")]
    elif kind == "position":
        assert dmp.gate == "phase"
        compared = [("y", "p_y")]
    else:
        assert dmp.formulation == "ude" and dmp.coupling == "spatial" and dmp.rotation_weight == 0.5
        compared = [("y", "c_y"), ("q", "c_q")]
    for field, key in compared:
        now, then, reference = getattr(coarse, field), expected[key], getattr(fine, field)[::100]
        assert now.shape == then.shape
        assert np.abs(now - then).max() <= 5e-8, field
        assert np.abs(now - reference).max() <= 2.0 * np.abs(then - reference).max(), field


def _robot_import_in_a_copy(tmp_path, prelude: str = "", ignore=("__pycache__",)) -> str:
    """Copies the installed package (less `ignore`) to tmp_path, runs `prelude`
    then `qdmp.robot` in a fresh interpreter on it, and returns what it printed
    (the ImportError's message, if one was raised)."""
    package = tmp_path / "qdmp"
    shutil.copytree(os.path.dirname(qdmp.__file__), package, ignore=shutil.ignore_patterns(*ignore))
    script = ("import qdmp\n" + prelude +
              "try:\n"
              "    qdmp.robot\n"
              "except ImportError as e:\n"
              "    print('ImportError:', e)\n")
    run = subprocess.run([sys.executable, "-c", script], cwd=tmp_path, capture_output=True, text=True,
                         env=dict(os.environ, PYTHONPATH=str(tmp_path)))
    assert run.returncode == 0, run.stderr
    return run.stdout


def test_qdmp_without_its_robot_part_imports_and_says_what_is_missing(tmp_path, small_demo):
    # Configured without its robot part, qdmp asks for no KDL and builds
    # qdmp._core (the wheel's: the same sources) and no qdmp._robot.
    core_only = _tool("QDMP_CORE_ONLY")
    cache = open(os.path.join(core_only, "CMakeCache.txt"), encoding="utf-8").read()
    assert "QDMP_KDL_LIBRARY" not in cache and "QDMP_URDFDOM_LIBRARY" not in cache
    ninja = open(os.path.join(core_only, "build.ninja"), encoding="utf-8").read()
    assert re.search(r"^build _core[^ :]*\.so:", ninja, re.M) and "_robot" not in ninja
    # The wheel's _core needs no library of KDL or urdfdom ...
    core = glob.glob(os.path.join(os.path.dirname(qdmp.__file__), "_core*.so"))
    assert len(core) == 1, core
    if shutil.which("readelf"):
        needed = subprocess.run(["readelf", "-d", core[0]], capture_output=True, text=True, check=True).stdout
        assert "NEEDED" in needed and "kdl" not in needed and "urdf" not in needed, needed
    # ... and its package without _robot imports, runs, and says what is missing.
    printed = _robot_import_in_a_copy(
        tmp_path, ignore=("_robot*.so", "__pycache__"),
        prelude=("d = qdmp.default_demo(samples=201)\n"
                 "tr = qdmp.CartesianDMP(20).fit(d.t, d.y, d.q).rollout(dt=0.01)\n"
                 "print('rolled out:', len(tr.t) > 10 and tr.q.shape == (len(tr.t), 4))\n"))
    assert "rolled out: True" in printed, printed
    assert "ImportError: qdmp.robot: this qdmp was built without its robot part" in printed
    assert "liborocos-kdl-dev" in printed


def test_a_robot_module_that_cannot_load_says_why_not_that_it_is_missing(tmp_path):
    # A _robot that is there but does not load (here not a library at all;
    # in practice a KDL or urdfdom library missing at run time) is reported
    # as Python's loader reports it, not as a qdmp built without its robot part.
    installed = glob.glob(os.path.join(os.path.dirname(qdmp.__file__), "_robot*.so"))
    assert len(installed) == 1, installed
    printed = _robot_import_in_a_copy(
        tmp_path, prelude=f"open(qdmp.__path__[0] + '/{os.path.basename(installed[0])}', 'wb').write(b'no library')\n")
    assert "ImportError:" in printed and "_robot" in printed, printed
    assert "built without its robot part" not in printed


@pytest.mark.parametrize("servo", ["0.05", "0.2"])
def test_qdmp_rt_keeps_the_limits_for_a_lagging_servo(tmp_path, servo):
    # A 300 deg turn about the base z axis drives a wrist joint into its
    # limit; through a first-order servo the arm carries on after each
    # command, and qdmp-rt keeps the limits for where it comes to rest.
    demo = qdmp.robot.experiment_demo()
    t = np.linspace(0.0, 2.0, 1001)
    s = t / 2.0
    left = 1.0 - (10 * s ** 3 - 15 * s ** 4 + 6 * s ** 5)
    e0 = np.radians(-300.0) * np.array([0.0, 0.0, 1.0])
    goal = quat.mul(quat.exp(-0.5 * e0), demo.q[0])
    q = quat.mul(quat.exp(-0.5 * np.outer(left, e0)), np.tile(goal, (len(t), 1)))
    model, log = tmp_path / "turn.json", tmp_path / "log.csv"
    qdmp.OrientationDMP(40).fit(t, q).save(model)
    run = subprocess.run([_qdmp_rt(), "--model", str(model), "--free-run", "--no-realtime", "--duration", "3",
                          "--servo", servo, "--log", str(log)], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    header, rows = _rt_log(log)
    held = int(((rows[:, -1].astype(int) & 3) != 0).sum())
    assert f"limits: {int(((rows[:, -1].astype(int) & 2) != 0).sum())} of {len(rows)} logged cycles held a joint at a " \
           "position limit" in run.stdout
    if "warning: the arm fell behind the DMP" in run.stderr:
        assert f"joint limits held it on {held} cycles" in run.stderr
    joints = rows[:, [header.index(f"q{i}") for i in range(1, 8)]]
    coast = 1.0 / np.expm1(1e-3 / float(servo))
    at_rest = joints + coast * np.diff(joints, axis=0, prepend=joints[:1])
    lim = qdmp.robot.LWR4p().limits
    assert (rows[:, -1] != 0).sum() > 100  # the joint sat at its limit
    for q_j in (joints, at_rest):
        assert np.all(q_j <= lim["upper"] + 1e-9) and np.all(q_j >= lim["lower"] - 1e-9)


def test_qdmp_rt_stops_a_diverging_model_at_zero_velocity_and_keeps_its_log(tmp_path):
    demo = qdmp.robot.experiment_demo()
    d = qdmp.io.to_dict(qdmp.OrientationDMP(10).fit(demo.t, demo.q))
    d["weights"] = np.full(np.shape(d["weights"]), 1e308).tolist()
    model, log = tmp_path / "diverging.json", tmp_path / "log.csv"
    qdmp.io.from_dict(d).save(model)
    run = subprocess.run([_qdmp_rt(), "--model", str(model), "--free-run", "--duration", "0.2", "--log", str(log)],
                         capture_output=True, text=True)
    assert run.returncode == 1, run.stdout + run.stderr
    assert "the DMP's step failed" in run.stderr and "zero joint velocity commanded" in run.stderr
    table = np.loadtxt(log, delimiter=",", skiprows=1, ndmin=2)
    assert 1 <= len(table) < 200 and int(table[-1, -1]) & 4


def test_qdmp_rt_refuses_an_unwritable_log_before_the_run(tmp_path):
    for log, message in ((tmp_path, "is a directory"), (tmp_path / "missing" / "log.csv", "cannot be written")):
        run = subprocess.run([_qdmp_rt(), "--free-run", "--duration", "0.05", "--log", str(log)],
                             capture_output=True, text=True)
        assert run.returncode == 1 and message in run.stderr, run.stderr
        assert "timing:" not in run.stdout  # refused before the run, not after it


@pytest.mark.parametrize("signal_name", ["SIGINT", "SIGTERM"])
def test_qdmp_rt_stops_at_zero_velocity_on_a_signal_and_keeps_its_log(tmp_path, signal_name):
    import signal
    import time

    log = tmp_path / "log.csv"
    proc = subprocess.Popen([_qdmp_rt(), "--duration", "30", "--log", str(log)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    time.sleep(1.0)
    proc.send_signal(getattr(signal, signal_name))
    out, err = proc.communicate(timeout=30)
    assert proc.returncode == 1, out + err
    assert "interrupted" in err and "zero joint velocity commanded" in err
    table = np.loadtxt(log, delimiter=",", skiprows=1, ndmin=2)
    assert 10 <= len(table) < 30000 and int(table[-1, -1]) & 4
