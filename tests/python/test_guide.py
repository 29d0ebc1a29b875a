"""docs/guide.md runs as written: its Python blocks and shell commands in order, in one empty folder."""

import os
import re
import subprocess
import sys

import numpy as np
import pytest

import qdmp

GUIDE = os.path.join(os.path.dirname(__file__), "..", "..", "docs", "guide.md")


def _blocks():
    text = open(GUIDE, encoding="utf-8").read()
    return re.findall(r"```(python|sh)\n(.*?)```", text, re.S)


def test_the_guide_goes_from_a_recording_to_the_robot(tmp_path, monkeypatch):
    pytest.importorskip("rosbags")
    pytest.importorskip("pytransform3d")
    # The commands the guide names: qdmp, qdmp-rt and qdmp-rollout, installed in this environment.
    path = os.pathsep.join([os.path.dirname(sys.executable), os.environ.get("PATH", "")])
    env = dict(os.environ, PATH=path, MPLBACKEND="Agg")
    monkeypatch.chdir(tmp_path)
    names: dict = {}
    commands = 0
    for language, body in _blocks():
        if language == "python":
            exec(compile(body, "docs/guide.md", "exec"), names)
            continue
        for line in body.splitlines():
            if not line.strip() or line.lstrip().startswith("#"):
                continue
            run = subprocess.run(line, shell=True, cwd=tmp_path, env=env, capture_output=True, text=True)
            assert run.returncode == 0, f"{line}\n{run.stdout}\n{run.stderr}"
            commands += 1
            if line.startswith("qdmp-rt"):  # the arm follows the recording, as the guide says
                gap = re.search(r"orientation gap to the DMP max ([0-9.e+-]+) rad", run.stdout)
                assert gap and float(gap.group(1)) < 0.01, run.stdout
                if "--scene" in line:  # the flange kept clear of the scene's obstacle
                    clear = re.search(r"scene: obstacle 0: the flange came within ([0-9.e+-]+) m", run.stdout)
                    assert clear and float(clear.group(1)) > 0.0, run.stdout
    assert commands >= 9
    assert "## Claims of the paper" in (tmp_path / "study" / "report.md").read_text()
    for made in ("model.json", "model_from_bag.json", "model_ms.json", "rollout.png", "frames.png", "moved.png", "run.csv",
                 "rollout_cpp.csv", "model_python.json", "rollout_python.png", "frames_python.png", "around.png",
                 "model_limited.json", "scene.json"):
        assert (tmp_path / made).stat().st_size > 0, made
    # The bag and the TSV hold the same motion; the C++ rollout is Python's.
    from_bag, from_tsv = qdmp.load("model_from_bag.json"), qdmp.load("model.json")
    assert np.abs(from_bag.model.position.goal - names["demo"].y[-1]).max() < 1e-12
    python = from_tsv.rollout(dt=0.001)
    cpp = np.loadtxt("rollout_cpp.csv", delimiter=",", skiprows=1)
    assert cpp.shape[0] == len(python.t)
    assert np.abs(cpp[:, 1:4] - python.y).max() <= 1e-12
    # The millisecond recording is the same motion, in seconds from 0.
    assert qdmp.load("model_ms.json").model.position.tau == pytest.approx(from_tsv.model.position.tau, abs=1e-6)
    run = np.genfromtxt("run.csv", delimiter=",", names=True)
    assert len(run) > 4900  # one row a 1 ms cycle over the model's tau (5 s)
