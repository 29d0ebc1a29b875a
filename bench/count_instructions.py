"""Instructions of one C++ orientation step, counted by callgrind.

Runs bench/step_instructions.cpp under `valgrind --tool=callgrind` for 1000
and for 11000 steps and prints the difference over 10000 steps, for both
formulations and both integrators: the fit and the set-up cancel out. Unlike
the times of bench_core.cpp, these counts repeat exactly whatever the load
of the machine, so they compare two versions of the code across sessions.

    python bench/count_instructions.py build/cpp/qdmp_step_instructions
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

CASES = [("error", "rk4"), ("ude", "rk4"), ("error", "euler"), ("ude", "euler")]
SHORT, LONG = 1000, 11000


def instructions(program: Path, steps: int, formulation: str, integrator: str) -> int:
    with tempfile.TemporaryDirectory() as folder:
        run = subprocess.run(
            ["valgrind", "--tool=callgrind", f"--callgrind-out-file={folder}/out",
             str(program), str(steps), formulation, integrator],
            capture_output=True, text=True, check=True)
    found = re.search(r"Collected\s*:\s*(\d+)", run.stderr) or re.search(r"I\s+refs:\s*([\d,]+)", run.stderr)
    if not found:
        raise RuntimeError(f"no instruction count in callgrind's output:\n{run.stderr}")
    return int(found.group(1).replace(",", ""))


def main() -> int:
    if len(sys.argv) != 2:
        print(__doc__.strip().splitlines()[-1].strip(), file=sys.stderr)
        return 2
    program = Path(sys.argv[1])
    if shutil.which("valgrind") is None:
        print("valgrind not found: instruction counts skipped")
        return 0
    print(f"Instructions of one orientation step (callgrind, ({LONG} - {SHORT}) steps / {LONG - SHORT}; "
          "embedded demo, 60 kernels, 1 ms):")
    for formulation, integrator in CASES:
        per_step = (instructions(program, LONG, formulation, integrator)
                    - instructions(program, SHORT, formulation, integrator)) / (LONG - SHORT)
        print(f"  {formulation:<6} {integrator:<6} {per_step:7.0f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
