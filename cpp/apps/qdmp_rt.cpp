// qdmp-rt: a DMP driving a simulated arm in a 1 kHz loop. Without --model it
// runs the paper's experiment (section 5) on the KUKA LWR4+; with --model it
// runs the user's saved orientation or Cartesian model (qdmp.save or
// qdmp::save_model) on the LWR4+ or a URDF chain. Prints the tracking and
// timing summary, optionally writes the per-cycle log.
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <string>
#include <variant>

#include "qdmp/paper/kinesthetic_demo.hpp"
#include "qdmp/io/model_json.hpp"
#include "qdmp/io/scene_json.hpp"
#include "qdmp/dmp/orientation_dmp.hpp"
#include "qdmp/paper/experiment.hpp"
#include "qdmp/robot/kinematics.hpp"
#include "qdmp/robot/rt_loop.hpp"
#include "qdmp/version.hpp"

namespace {

const char* kHelp =
    "usage: qdmp-rt [options]\n"
    "\n"
    "Runs a DMP on a simulated arm in a fixed-period loop: each cycle reads the robot, steps the DMP,\n"
    "maps the twist to joint velocities with the damped pseudo-inverse (with CLIK), applies the\n"
    "joint limits and commands the arm. Prints the tracking and timing summary.\n"
    "\n"
    "Without --model: the paper's experiment (section 5) on a KUKA LWR4+. An orientation DMP trained on\n"
    "the embedded demo from Q0 = [0.6659, 0.5281, 0.4669, -0.2443] to Qg = [0.146, 0.5587, 0.5857, 0.5688]\n"
    "over 5 s drives the flange orientation while its position is held.\n"
    "\n"
    "options:\n"
    "  --model FILE.json         run a saved model (orientation: the flange position is held;\n"
    "                            cartesian: 3-D positions and orientation; discrete or rhythmic),\n"
    "                            starting from the IK solution of the model's start pose\n"
    "  --scene FILE.json         obstacles, cones and velocity limits for the run (docs/shaping.md;\n"
    "                            obstacles: Cartesian models; discrete models only)\n"
    "  --position x,y,z          orientation models: the flange position held, m (default: where the\n"
    "                            IK seed puts the flange)\n"
    "  --urdf FILE --base LINK --tip LINK\n"
    "                            the arm from a URDF file (default: the KUKA LWR4+)\n"
    "  --q-init q1,...,qn        IK seed, rad (default: the experiment's seed on the LWR4+, else the\n"
    "                            middle of each joint's range)\n"
    "  --formulation error|ude   orientation DMP formulation of the embedded experiment (default error)\n"
    "  --duration SECONDS        run length (default: the model's tau; rhythmic: 5 periods)\n"
    "  --period SECONDS          control period (default 0.001)\n"
    "  --free-run                do not sleep between cycles (timing only measures compute)\n"
    "  --no-realtime             do not try mlockall / SCHED_FIFO\n"
    "  --no-clik                 no closed-loop correction (open-loop differential IK)\n"
    "  --damping LAMBDA          damping of the pseudo-inverse (default 0.01)\n"
    "  --servo SECONDS           first-order joint servo time constant of the simulated arm (default 0);\n"
    "                            the position limits allow for its lag\n"
    "  --log FILE.csv            write the per-cycle log after the run\n"
    "  --version                 print the version\n"
    "  --help                    this text\n"
    "\n"
    "Real-time scheduling needs root or CAP_SYS_NICE; without it the loop runs at normal priority\n"
    "and says so. A real robot is added by implementing qdmp::robot::RobotInterface.\n";

[[noreturn]] void usage_error(const std::string& what) {
  std::fprintf(stderr, "qdmp-rt: %s (see --help)\n", what.c_str());
  std::exit(2);
}

double number(const std::string& flag, const char* value) {
  if (!value) usage_error(flag + " needs a number");
  char* end = nullptr;
  const double v = std::strtod(value, &end);
  if (end == value || *end != '\0' || !std::isfinite(v)) usage_error(flag + " needs a finite number, got '" + value + "'");
  return v;
}

Eigen::VectorXd numbers(const std::string& flag, const char* value) {
  if (!value) usage_error(flag + " needs comma-separated numbers");
  std::vector<double> out;
  std::string text(value);
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t comma = text.find(',', start);
    const std::string item = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    out.push_back(number(flag, item.c_str()));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return Eigen::Map<Eigen::VectorXd>(out.data(), static_cast<Eigen::Index>(out.size()));
}

const char* required(const std::string& flag, const char* value) {
  if (!value) usage_error(flag + " needs a value");
  return value;
}

struct Options {
  qdmp::Formulation formulation = qdmp::Formulation::Error;
  qdmp::robot::LoopConfig config;
  std::optional<double> duration;
  double servo = 0.0;
  std::string log_path, model_path, urdf_path, base_link, tip_link, scene_path;
  std::optional<Eigen::VectorXd> q_init;
  std::optional<Eigen::VectorXd> position;
};

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const char* next = i + 1 < argc ? argv[i + 1] : nullptr;
    if (a == "--help" || a == "-h") {
      std::fputs(kHelp, stdout);
      std::exit(0);
    } else if (a == "--version") {
      std::printf("qdmp-rt %s\n", qdmp::kVersion);
      std::exit(0);
    } else if (a == "--formulation") {
      const std::string f = required(a, next);
      if (f != "ude" && f != "error") usage_error("--formulation must be error or ude");
      o.formulation = f == "ude" ? qdmp::Formulation::Ude : qdmp::Formulation::Error;
      ++i;
    } else if (a == "--duration") {
      o.duration = number(a, next), ++i;
    } else if (a == "--period") {
      o.config.period = number(a, next), ++i;
    } else if (a == "--damping") {
      o.config.damping.damping = number(a, next), ++i;
    } else if (a == "--servo") {
      o.servo = number(a, next), ++i;
    } else if (a == "--log") {
      o.log_path = required(a, next), ++i;
    } else if (a == "--scene") {
      o.scene_path = required(a, i + 1 < argc ? argv[++i] : nullptr);
    } else if (a == "--model") {
      o.model_path = required(a, next), ++i;
    } else if (a == "--urdf") {
      o.urdf_path = required(a, next), ++i;
    } else if (a == "--base") {
      o.base_link = required(a, next), ++i;
    } else if (a == "--tip") {
      o.tip_link = required(a, next), ++i;
    } else if (a == "--q-init") {
      o.q_init = numbers(a, next), ++i;
    } else if (a == "--position") {
      o.position = numbers(a, next), ++i;
      if (o.position->size() != 3) usage_error("--position needs 3 numbers x,y,z");
    } else if (a == "--free-run") {
      o.config.wall_clock = false;
    } else if (a == "--no-realtime") {
      o.config.realtime = false;
    } else if (a == "--no-clik") {
      o.config.clik = false;
    } else {
      usage_error("unknown option " + a);
    }
  }
  if (!o.urdf_path.empty() && (o.base_link.empty() || o.tip_link.empty())) usage_error("--urdf needs --base and --tip");
  if (o.urdf_path.empty() && (!o.base_link.empty() || !o.tip_link.empty())) usage_error("--base and --tip go with --urdf");
  if (!o.model_path.empty() && argc > 1) {
    for (int i = 1; i < argc; ++i)
      if (std::string(argv[i]) == "--formulation") usage_error("--formulation is the model's own with --model");
  }
  return o;
}

// The IK seed: --q-init, the experiment's seed on the LWR4+, or mid-range.
qdmp::robot::JointVector seed(const Options& o, const qdmp::robot::KinematicChain& arm) {
  if (o.q_init) {
    if (o.q_init->size() != arm.dof())
      usage_error("--q-init has " + std::to_string(o.q_init->size()) + " values but the arm has " +
                  std::to_string(arm.dof()) + " joints");
    return *o.q_init;
  }
  if (o.urdf_path.empty()) return qdmp::robot::experiment_seed();
  return 0.5 * (arm.limits().lower + arm.limits().upper);
}

// SIGINT and SIGTERM during a run: the loop commands zero velocity, stops,
// and the log and summary are still written.
volatile std::sig_atomic_t g_stop_request = 0;
extern "C" void request_stop(int) { g_stop_request = 1; }

// The scene's obstacles, cones and limits on a discrete DMP (each kind takes what it can).
template <class Dmp>
void apply_scene(Dmp& dmp, const qdmp::Scene& scene, const std::string& where) {
  using namespace qdmp;
  if constexpr (Dmp::kPeriodic) {
    throw InvalidArgument(where, "is for discrete models: a rhythmic model takes no scene");
  } else {
    if constexpr (std::is_same_v<Dmp, CartesianDMP>) {
      dmp.set_obstacles(scene.obstacles);
    } else if (!scene.obstacles.empty()) {
      throw InvalidArgument(where, "has obstacles, which need a Cartesian model (an orientation model holds the "
                                   "flange's position)");
    }
    dmp.set_cones(scene.cones);
    if (scene.limits) dmp.set_limits(*scene.limits);
  }
}

// How the arm kept the scene: the flange's closest approach to each
// obstacle's inflated volume, the tool axis's widest angle in each cone.
void report_scene(const qdmp::Scene& scene, const qdmp::robot::LoopLog& log) {
  using namespace qdmp;
  for (size_t i = 0; i < scene.obstacles.size(); ++i) {
    const ObstacleField field(scene.obstacles[i], i);
    double closest = 1e300;
    for (Eigen::Index k = 0; k < log.rows(); ++k) closest = std::min(closest, field.distance(log.position.row(k).transpose()));
    std::printf("scene: obstacle %zu: the flange came within %.4g m of its inflated volume%s\n", i, closest,
                closest > 0.0 ? "" : " (INSIDE)");
  }
  for (size_t i = 0; i < scene.cones.size(); ++i) {
    const ConeField field(scene.cones[i], i);
    double widest = 0.0;
    for (Eigen::Index k = 0; k < log.rows(); ++k)
      widest = std::max(widest, field.angle(log.orientation.row(k).transpose()));
    std::printf("scene: cone %zu: the tool axis came within %.4g rad of its side (widest %.4g of %.4g rad)\n", i,
                scene.cones[i].max_angle - widest, widest, scene.cones[i].max_angle);
  }
}

template <class Dmp>
int run(Dmp& dmp, const Options& o, qdmp::robot::KinematicChain& arm, const qdmp::robot::JointVector& q_start,
        const char* what) {
  using namespace qdmp;
  using namespace qdmp::robot;
  std::optional<Scene> scene;
  if (!o.scene_path.empty()) {
    scene = load_scene(o.scene_path);
    apply_scene(dmp, *scene, o.scene_path);
  }
  LoopConfig config = o.config;
  config.servo_time_constant = o.servo;  // the limits allow for the simulated servo's lag
  dmp.reset();
  // A discrete run lasts its tau; a rhythmic one (tau = period / 2 pi) its rollout's periods.
  const double whole = Dmp::kPeriodic ? kRhythmicRolloutCycles * 2.0 * kPi * dmp.tau() : dmp.tau();
  config.duration = o.duration ? *o.duration : whole;
  // A run longer than the log keeps its last kMaxLogRows cycles.
  const bool ring = rollout_samples(config.period, config.duration) > kMaxLogRows;
  if (ring) config.log_capacity = kMaxLogRows;
  if (!o.log_path.empty()) check_writable(o.log_path);  // before the run, not after it
  SimulatedArm robot(q_start, o.servo);
  ControlLoop loop(arm, robot, dmp, config);
  loop.watch(&g_stop_request);
  std::signal(SIGINT, request_stop);
  std::signal(SIGTERM, request_stop);
  const TimingStats stats = loop.run();
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  if (ring) std::printf("qdmp-rt: the run has more cycles than the log keeps: the log holds the last %ld\n", kMaxLogRows);
  const LoopLog& log = loop.log();
  double position_gap = 0.0, orientation_gap = 0.0;
  long at_velocity_limit = 0, at_position_limit = 0, limited = 0;
  for (Eigen::Index k = 0; k < log.rows(); ++k) {
    position_gap = std::max(position_gap, (log.position.row(k) - log.y_dmp.row(k)).norm());
    orientation_gap =
        std::max(orientation_gap, quat::error(log.q_dmp.row(k).transpose(), log.orientation.row(k).transpose()).norm());
    at_velocity_limit += (log.limit_flags[k] & 1) != 0;
    at_position_limit += (log.limit_flags[k] & 2) != 0;
    limited += (log.limit_flags[k] & 3) != 0;
  }
  std::printf("qdmp-rt: %s, %ld cycles of %.3f ms\n", what, stats.cycles, config.period * 1e3);
  std::printf("tracking: flange position gap to the reference max %.3e m, orientation gap to the DMP max %.3e rad\n",
              position_gap, orientation_gap);
  std::printf("limits: %ld of %ld logged cycles held a joint at a position limit, %ld at a velocity limit\n",
              at_position_limit, static_cast<long>(log.rows()), at_velocity_limit);
  // Past these the arm did not do what the DMP asked: said, not only logged.
  constexpr double kPositionGapWarning = 5e-3, kOrientationGapWarning = 0.05;  // m, rad
  if (position_gap > kPositionGapWarning || orientation_gap > kOrientationGapWarning)
    std::fprintf(stderr,
                 "qdmp-rt: warning: the arm fell behind the DMP by up to %.3g m and %.3g rad (joint limits held it on "
                 "%ld cycles): see the log's limits column\n",
                 position_gap, orientation_gap, limited);
  if (scene) report_scene(*scene, log);
  std::printf("timing: %s\n", stats.summary().c_str());
  if (!o.log_path.empty()) {
    try {
      log.write_csv(o.log_path);
    } catch (const FileError& e) {
      std::fprintf(stderr, "qdmp-rt: %s\n", e.what());
      return 1;
    }
    std::printf("wrote %s\n", o.log_path.c_str());
  }
  if (!stats.stopped.empty()) {
    std::fprintf(stderr, "qdmp-rt: %s\n", stats.stopped.c_str());
    return 1;
  }
  return 0;
}

// The joints at the run's start pose; where the IK finds none, the message
// shows the pose and the options that change it.
qdmp::robot::JointVector start_joints(qdmp::robot::KinematicChain& arm, const qdmp::robot::Pose& pose,
                                      const qdmp::robot::JointVector& seed) {
  try {
    return qdmp::robot::inverse_kinematics(arm, pose, seed);
  } catch (const qdmp::InvalidArgument&) {
    char text[400];
    std::snprintf(text, sizeof text,
                  "the start pose (position %.4g, %.4g, %.4g m; orientation [w, x, y, z] %.4g, %.4g, %.4g, %.4g) is "
                  "not reachable by inverse kinematics from the seed nor from 64 other starts: give --position "
                  "(orientation models: the flange position held) or --q-init (a seed near that pose)",
                  pose.position.x(), pose.position.y(), pose.position.z(), pose.orientation[0], pose.orientation[1],
                  pose.orientation[2], pose.orientation[3]);
    throw qdmp::InvalidArgument("start", text);
  }
}

}  // namespace

int main(int argc, char** argv) {
  using namespace qdmp;
  using namespace qdmp::robot;
  const Options o = parse(argc, argv);
  try {
    KinematicChain arm = o.urdf_path.empty() ? lwr4p() : KinematicChain::from_urdf(o.urdf_path, o.base_link, o.tip_link);
    const JointVector q_seed = seed(o, arm);
    const Eigen::Vector3d seed_position = arm.forward(q_seed).position;
    const Eigen::Vector3d held_position = o.position ? Eigen::Vector3d(*o.position) : seed_position;
    if (o.model_path.empty()) {
      const Demo demo = kinesthetic_demo(experiment_demo_spec());
      OrientationDMP dmp(60, Gains{60.0, 15.0, kDefaultAlphaX}, o.formulation);
      dmp.fit(demo.t, demo.q);
      const JointVector q_start = start_joints(arm, Pose{held_position, dmp.model().q0}, q_seed);
      const std::string what = std::string("the paper's experiment, ") + formulation_name(o.formulation) + " formulation";
      return run(dmp, o, arm, q_start, what.c_str());
    }
    AnyDMP model = load_model(o.model_path);
    if (auto* orientation = std::get_if<OrientationDMP>(&model)) {
      const JointVector q_start = start_joints(arm, Pose{held_position, orientation->model().q0}, q_seed);
      const std::string what = o.model_path + " (orientation, " + formulation_name(orientation->model().formulation) +
                               "; flange position held)";
      return run(*orientation, o, arm, q_start, what.c_str());
    }
    if (auto* cartesian = std::get_if<CartesianDMP>(&model)) {
      if (o.position) throw InvalidArgument("position", "a Cartesian model has its own positions; --position is for "
                                                        "orientation models");
      if (cartesian->system().dims() != 3)
        throw InvalidArgument(o.model_path, "holds a Cartesian model of " + std::to_string(cartesian->system().dims()) +
                                                "-D positions; the arm needs 3-D positions");
      const CartesianModel& m = cartesian->model();
      const Eigen::Vector3d y0 = m.position.y0.head<3>();
      const JointVector q_start = start_joints(arm, Pose{y0, m.orientation.q0}, q_seed);
      const std::string what = o.model_path + " (cartesian, " + formulation_name(m.orientation.formulation) + ")";
      return run(*cartesian, o, arm, q_start, what.c_str());
    }
    if (auto* rhythmic = std::get_if<RhythmicOrientationDMP>(&model)) {
      const JointVector q_start = start_joints(arm, Pose{held_position, rhythmic->model().q0}, q_seed);
      return run(*rhythmic, o, arm, q_start, (o.model_path + " (rhythmic orientation; flange position held)").c_str());
    }
    if (auto* rhythmic = std::get_if<RhythmicCartesianDMP>(&model)) {
      if (o.position) throw InvalidArgument("position", "a Cartesian model has its own positions; --position is for "
                                                        "orientation models");
      if (rhythmic->system().dims() != 3)
        throw InvalidArgument(o.model_path, "holds a rhythmic Cartesian model of " +
                                                std::to_string(rhythmic->system().dims()) +
                                                "-D positions; the arm needs 3-D positions");
      const RhythmicCartesianModel& m = rhythmic->model();
      const JointVector q_start = start_joints(arm, Pose{m.position.y0.head<3>(), m.orientation.q0}, q_seed);
      return run(*rhythmic, o, arm, q_start, (o.model_path + " (rhythmic cartesian)").c_str());
    }
    throw InvalidArgument(o.model_path, std::string("holds a ") + kind_name(model) +
                                            " model; qdmp-rt runs orientation or Cartesian models, discrete or rhythmic");
  } catch (const InvalidArgument& e) {
    std::fprintf(stderr, "qdmp-rt: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "qdmp-rt: %s\n", e.what());
    return 1;
  }
}
