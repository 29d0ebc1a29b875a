"""Prints the C++ benchmark medians (Google Benchmark JSON) against the
targets of bench/README.md, with each benchmark's fastest repetition beside
its median (on a shared machine the gap between the two shows how much of a
median is other tenants' load; the targets are checked on the median), and the growth of the kernel-count and demo-length sweeps as the
slope of log(time) against log(size) (1 = linear, 0 = constant)."""

import json
import sys

import numpy as np

TARGETS_NS = {  # the targets of bench/README.md
    "BM_step_orientation/0/60/0/0": (500, "orientation step, error formulation, 60 kernels, rk4"),
    "BM_step_orientation/1/60/0/0": (500, "orientation step, Ude, 60 kernels, rk4"),
    "BM_step_orientation/0/60/0/1": (200, "orientation step, error formulation, 60 kernels, euler"),
    "BM_step_orientation/1/60/0/1": (200, "orientation step, Ude, 60 kernels, euler"),
    "BM_loop_cycle": (5000, "1 kHz cycle: DMP step + FK + Jacobian + damped pinv"),
    "BM_via_point_update/0": (50000, "one via-point update, position, 60 kernels"),
    "BM_via_point_update/1": (50000, "one via-point update, orientation, 60 kernels"),
    "BM_via_point_update/2": (50000, "one via-point update, Cartesian, 60 kernels"),
}


def shown(ns: float) -> str:
    return f"{ns / 1e3:9.2f} us" if ns >= 1e4 else f"{ns:9.1f} ns"


def main(path: str) -> int:
    data = json.load(open(path))
    medians = {}
    fastest = {}
    labels = {}
    # bench_core.cpp's order (the JSON follows the interleaved runs)
    ordered = sorted(data["benchmarks"], key=lambda b: (b["family_index"], b["per_family_instance_index"]))
    for b in ordered:
        name = b["run_name"].removesuffix("/manual_time")  # benchmarks that time their steps themselves
        ns = b["real_time"] * {"ns": 1.0, "us": 1e3, "ms": 1e6}[b["time_unit"]]
        if b.get("aggregate_name") == "median":
            medians[name] = ns
            labels[name] = b.get("label", "")
        elif b.get("run_type") == "iteration":
            fastest[name] = min(ns, fastest.get(name, ns))
    ctx = data["context"]
    print(f"C++ benchmarks: {ctx.get('num_cpus')} CPUs at {ctx.get('mhz_per_cpu')} MHz, median of "
          f"{data['benchmarks'][0].get('repetitions', '?')} repetitions")
    print(f"{'benchmark':44} {'median':>12} {'fastest':>12}  {'target':>10}  note")
    for name, ns in medians.items():
        if name.startswith("sweep_"):
            continue
        target = TARGETS_NS.get(name)
        verdict = ""
        if target:
            verdict = f"{'met' if ns <= target[0] else 'MISSED'} (<= {target[0]} ns)"
        least = shown(fastest[name]) if name in fastest else "-"
        print(f"{name:44} {shown(ns):>12} {least:>12}  {verdict:>10}  {labels[name]}")
    print()
    for prefix, what in (("sweep_kernels_step", "step vs kernels"), ("sweep_kernels_fit", "fit vs kernels"),
                         ("sweep_samples_fit", "fit vs demo samples")):
        rows = sorted((int(n.split("/")[2 if "kernels_step" in prefix else (1 if "kernels" in prefix else 2)]), t)
                      for n, t in medians.items() if n.startswith(prefix))
        if len(rows) < 2:
            continue
        x = np.log([r[0] for r in rows])
        y = np.log([r[1] for r in rows])
        slope = np.polyfit(x, y, 1)[0]
        kind = "constant" if slope < 0.2 else ("linear" if slope < 1.2 else "super-linear")
        pts = ", ".join(f"{n}: {t / 1e3:.2f} us" for n, t in rows)
        print(f"{what:22} slope {slope:5.2f} ({kind}; at most linear: {'yes' if slope < 1.2 else 'NO'})  [{pts}]")
    # What the fast path buys: the plain path's step against the fast one (kept where it saves >= 20 %).
    for plain, fast, name in (("BM_step_plain_path/0", "BM_step_orientation/0/60/0/0", "error"),
                              ("BM_step_plain_path/1", "BM_step_orientation/1/60/0/0", "ude"),
                              ("BM_step_plain_path/2", "BM_step_position", "position"),
                              ("BM_step_plain_path/3", "BM_step_cartesian", "cartesian")):
        if plain in medians and fast in medians:
            saved = 1.0 - medians[fast] / medians[plain]
            print(f"fast path ({name}): {medians[fast]:.1f} ns against the plain path's {medians[plain]:.1f} ns, "
                  f"saves {100 * saved:.0f} % (pays its way, >= 20 %: {'yes' if saved >= 0.2 else 'NO'})")
    if "BM_step_cartesian_obstacles" in medians and "BM_step_cartesian" in medians:
        extra = medians["BM_step_cartesian_obstacles"] / medians["BM_step_cartesian"] - 1.0
        print(f"3 spheres on the path: a Cartesian step of {medians['BM_step_cartesian_obstacles']:.1f} ns against "
              f"{medians['BM_step_cartesian']:.1f} ns, +{100 * extra:.0f} % (the 30 % target is checked on "
              "instruction counts, bench/count_instructions.py)")
    # A step while the goal filter moves the goal, or under stopping with the robot measured: <= 2x a plain step.
    for modulated, base, name in (("BM_step_goal_filter/0", "BM_step_orientation/0/60/0/0", "error, goal filter"),
                                  ("BM_step_goal_filter/1", "BM_step_orientation/1/60/0/0", "ude, goal filter"),
                                  ("BM_step_orientation/0/60/1/0", "BM_step_orientation/0/60/0/0",
                                   "error, tau stop + spatial coupling"),
                                  ("BM_step_orientation/1/60/1/0", "BM_step_orientation/1/60/0/0",
                                   "ude, tau stop + spatial coupling"),
                                  ("BM_step_orientation/0/60/2/0", "BM_step_orientation/0/60/0/0",
                                   "error, phase stop"),
                                  ("BM_step_orientation/1/60/2/0", "BM_step_orientation/1/60/0/0",
                                   "ude, phase stop")):
        if modulated in medians and base in medians:
            ratio = medians[modulated] / medians[base]
            print(f"step with {name}: {medians[modulated]:.1f} ns, {ratio:.2f}x the unmodulated step "
                  f"(<= 2x: {'yes' if ratio <= 2.0 else 'NO'})")
    for f, name in ((0, "error"), (1, "ude")):
        during, after = medians.get(f"BM_step_after/{f}/0"), medians.get(f"BM_step_after/{f}/1")
        if during and after:
            ratio = after / during
            print(f"step at 1000 tau vs 0.5 tau ({name}): {after:.1f} ns vs {during:.1f} ns, ratio {ratio:.2f} "
                  f"(constant time: {'yes' if ratio < 1.5 else 'NO'})")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
