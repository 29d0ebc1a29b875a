"""Instructions of one C++ DMP step, counted by callgrind.

Runs bench/step_instructions.cpp under `valgrind --tool=callgrind` for 1000
and for 11000 steps and prints the difference over 10000 steps, for both
orientation formulations and both integrators: the fit and the set-up cancel
out; then both formulations' Runge-Kutta steps under the goal filter, phase
stopping and tau adaptation with spatial coupling, each beside its plain step.
Given bench/step_instructions_cartesian.cpp's program too, it counts the
Runge-Kutta step of a 3-D position DMP and of a Cartesian DMP the same way, and
given bench/step_instructions_rhythmic.cpp's, the rhythmic kinds' steps. Unlike
the times of bench_core.cpp, these counts repeat exactly whatever the load
of the machine, so they compare two versions of the code across sessions.

    python bench/count_instructions.py build/cpp/qdmp_step_instructions [build/cpp/qdmp_step_instructions_cartesian
        [build/cpp/qdmp_step_instructions_rhythmic]]
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

CASES = [("error", "rk4"), ("ude", "rk4"), ("error", "euler"), ("ude", "euler"), ("ude-beyond", "rk4")]
# The modulated Runge-Kutta steps of both formulations (step_instructions.cpp),
# each at most MODULATED_SHARE times its formulation's plain step.
MODULATIONS = ["goal-filter", "phase-stop", "tau-coupling"]
MODULATED_SHARE = 2.0
CARTESIAN_CASES = [("position", "rk4"), ("position", "euler"), ("cartesian", "rk4"), ("obstacles", "rk4")]
# The rhythmic kinds, named apart from the discrete ones in the table.
RHYTHMIC_CASES = [("position", "rk4"), ("orientation", "rk4"), ("orientation", "euler"), ("cartesian", "rk4")]
# The instruction budgets of one step (bench/README.md).
BUDGETS = {("error", "rk4"): 1600, ("ude", "rk4"): 2600, ("error", "euler"): 1000, ("ude", "euler"): 1000,
           ("position", "rk4"): 2000, ("position", "euler"): 1000, ("cartesian", "rk4"): 4200}
SHORT, LONG = 1000, 11000
# A Cartesian step with three obstacles on the path costs at most this much
# more than the plain one.
OBSTACLE_SHARE = 0.30


def instructions(program: Path, steps: int, formulation: str, integrator: str, modulation: str = "") -> int:
    with tempfile.TemporaryDirectory() as folder:
        run = subprocess.run(
            ["valgrind", "--tool=callgrind", f"--callgrind-out-file={folder}/out",
             str(program), str(steps), formulation, integrator, *([modulation] if modulation else [])],
            capture_output=True, text=True, check=True)
    found = re.search(r"Collected\s*:\s*(\d+)", run.stderr) or re.search(r"I\s+refs:\s*([\d,]+)", run.stderr)
    if not found:
        raise RuntimeError(f"no instruction count in callgrind's output:\n{run.stderr}")
    return int(found.group(1).replace(",", ""))


def per_step(program: Path, kind: str, integrator: str, modulation: str = "") -> float:
    return (instructions(program, LONG, kind, integrator, modulation)
            - instructions(program, SHORT, kind, integrator, modulation)) / (LONG - SHORT)


def main() -> int:
    if len(sys.argv) not in (2, 3, 4):
        print(__doc__.strip().splitlines()[-2].strip(), file=sys.stderr)
        return 2
    programs = [(Path(p), cases, prefix) for p, cases, prefix in
                zip(sys.argv[1:], (CASES, CARTESIAN_CASES, RHYTHMIC_CASES), ("", "", "rhythmic "))]
    if shutil.which("valgrind") is None:
        print("valgrind not found: instruction counts skipped")
        return 0
    print(f"Instructions of one step (callgrind, ({LONG} - {SHORT}) steps / {LONG - SHORT}; "
          "embedded demo, 60 kernels, 1 ms; error and ude: orientation; ude-beyond: toward the "
          "fig. 6 goal, |e_Q| > 3 pi / 2):")
    counts = {}
    for program, cases, prefix in programs:
        for kind, integrator in cases:
            count = per_step(program, kind, integrator)
            counts[prefix + kind, integrator] = count
            budget = None if prefix else BUDGETS.get((kind, integrator))
            verdict = f"  budget {budget}: {'met' if count <= budget else 'MISSED'}" if budget else ""
            if kind == "obstacles":
                extra = count / counts["cartesian", integrator] - 1.0
                verdict = (f"  3 spheres on the path: +{100 * extra:.0f} % of the plain Cartesian step, "
                           f"target {100 * OBSTACLE_SHARE:.0f} %: {'met' if extra <= OBSTACLE_SHARE else 'MISSED'}")
            print(f"  {prefix + kind:<22} {integrator:<6} {count:7.0f}{verdict}")
        if cases is CASES:
            for kind in ("error", "ude"):
                for modulation in MODULATIONS:
                    count = per_step(program, kind, "rk4", modulation)
                    share = count / counts[kind, "rk4"]
                    print(f"  {kind + ', ' + modulation:<22} {'rk4':<6} {count:7.0f}  {share:.2f}x the plain step, "
                          f"target {MODULATED_SHARE:.0f}x: {'met' if share <= MODULATED_SHARE else 'MISSED'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
