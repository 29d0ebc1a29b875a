// qdmp-rt: the paper's experiment (section 5) on a simulated KUKA LWR4+ in a
// 1 kHz loop. The orientation DMP drives the flange from Q0 to Qg while the
// flange position is held; prints the timing summary, optionally writes the log.
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "qdmp/example_demo.hpp"
#include "qdmp/orientation_dmp.hpp"
#include "qdmp/robot/experiment.hpp"
#include "qdmp/robot/kinematics.hpp"
#include "qdmp/robot/rt_loop.hpp"

namespace {

const char* kHelp =
    "usage: qdmp-rt [options]\n"
    "\n"
    "Runs the paper's experiment (section 5) on a simulated KUKA LWR4+: an orientation DMP,\n"
    "trained on the embedded demo from Q0 = [0.6659, 0.5281, 0.4669, -0.2443] to\n"
    "Qg = [0.146, 0.5587, 0.5857, 0.5688] over 5 s, drives the flange orientation while its position is held;\n"
    "each cycle reads the robot, steps the DMP, maps the twist to joint velocities with the damped\n"
    "pseudo-inverse (with CLIK) and commands the arm. Prints the tracking and timing summary.\n"
    "\n"
    "options:\n"
    "  --formulation error|ude   orientation DMP formulation (default error)\n"
    "  --duration SECONDS        run length (default: the demo's tau, 5 s)\n"
    "  --period SECONDS          control period (default 0.001)\n"
    "  --free-run                do not sleep between cycles (timing only measures compute)\n"
    "  --no-realtime             do not try mlockall / SCHED_FIFO\n"
    "  --no-clik                 no closed-loop correction (open-loop differential IK)\n"
    "  --damping LAMBDA          damping of the pseudo-inverse (default 0.01)\n"
    "  --servo SECONDS           first-order joint servo time constant of the simulated arm (default 0)\n"
    "  --log FILE.csv            write the per-cycle log after the run\n"
    "  --help                    this text\n"
    "\n"
    "Real-time scheduling needs root or CAP_SYS_NICE; without it the loop runs at normal priority\n"
    "and says so. A real robot is added by implementing qdmp::robot::RobotInterface.\n";

double number(const char* flag, const char* value) {
  char* end = nullptr;
  const double v = value ? std::strtod(value, &end) : 0.0;
  if (!value || *end != '\0') {
    std::fprintf(stderr, "qdmp-rt: %s needs a number\n", flag);
    std::exit(2);
  }
  return v;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace qdmp;
  using namespace qdmp::robot;
  Formulation formulation = Formulation::Error;
  LoopConfig config;
  double duration = -1.0, servo = 0.0;
  std::string log_path;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const char* next = i + 1 < argc ? argv[i + 1] : nullptr;
    if (a == "--help" || a == "-h") {
      std::fputs(kHelp, stdout);
      return 0;
    } else if (a == "--formulation" && next) {
      formulation = std::string(next) == "ude" ? Formulation::Ude : Formulation::Error;
      if (std::string(next) != "ude" && std::string(next) != "error") {
        std::fprintf(stderr, "qdmp-rt: --formulation must be error or ude\n");
        return 2;
      }
      ++i;
    } else if (a == "--duration") {
      duration = number("--duration", next), ++i;
    } else if (a == "--period") {
      config.period = number("--period", next), ++i;
    } else if (a == "--damping") {
      config.damping.damping = number("--damping", next), ++i;
    } else if (a == "--servo") {
      servo = number("--servo", next), ++i;
    } else if (a == "--log" && next) {
      log_path = next, ++i;
    } else if (a == "--free-run") {
      config.wall_clock = false;
    } else if (a == "--no-realtime") {
      config.realtime = false;
    } else if (a == "--no-clik") {
      config.clik = false;
    } else {
      std::fprintf(stderr, "qdmp-rt: unknown option %s (see --help)\n", a.c_str());
      return 2;
    }
  }
  try {
    const DemoSpec spec = experiment_demo_spec();
    const Demo demo = kinesthetic_demo(spec);
    OrientationDMP dmp(formulation, 60, Gains{60.0, 15.0, kDefaultAlphaX});
    dmp.fit(demo.t, demo.q);
    dmp.reset();
    config.duration = duration >= 0.0 ? duration : dmp.tau();

    KinematicChain arm = lwr4p();
    SimulatedArm robot(experiment_start(arm, dmp.model().q0), servo);

    ControlLoop loop(arm, robot, dmp, config);
    const TimingStats stats = loop.run();
    const LoopLog& log = loop.log();
    double position_drift = 0.0, orientation_gap = 0.0;
    for (Eigen::Index k = 0; k < log.rows(); ++k) {
      position_drift = std::max(position_drift, (log.position.row(k) - log.position.row(0)).norm());
      orientation_gap = std::max(orientation_gap, quat::error(log.q_dmp.row(k).transpose(),
                                                              log.orientation.row(k).transpose()).norm());
    }
    std::printf("qdmp-rt: %s formulation, %ld cycles of %.3f ms\n", formulation_name(formulation), stats.cycles,
                config.period * 1e3);
    std::printf("tracking: flange position drift max %.3e m, orientation gap to the DMP max %.3e rad\n",
                position_drift, orientation_gap);
    std::printf("timing: %s\n", stats.summary().c_str());
    if (!log_path.empty()) {
      if (!log.write_csv(log_path)) {
        std::fprintf(stderr, "qdmp-rt: cannot write %s\n", log_path.c_str());
        return 1;
      }
      std::printf("wrote %s\n", log_path.c_str());
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "qdmp-rt: %s\n", e.what());
    return 1;
  }
  return 0;
}
