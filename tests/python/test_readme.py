"""The README's Python code runs as written: its blocks in order, each seeing the names of those before."""

import os
import re


def test_readme_quick_start_runs(tmp_path, monkeypatch):
    readme = open(os.path.join(os.path.dirname(__file__), "..", "..", "README.md"), encoding="utf-8").read()
    blocks = re.findall(r"```python\n(.*?)```", readme, re.S)
    assert blocks, "README has no Python quick start"
    monkeypatch.chdir(tmp_path)  # it saves a model file
    names = {}
    for block in blocks:
        exec(compile(block, "README.md", "exec"), names)
    assert (tmp_path / "orientation.json").exists()
