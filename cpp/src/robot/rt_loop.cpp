// ControlLoop: the cycle, the clock, real-time setup and timing statistics.
#include "qdmp/robot/control_loop.hpp"
#include "qdmp/dmp/run_clock.hpp"

#include <sched.h>
#include <sys/mman.h>
#include <time.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <vector>

namespace qdmp::robot {

namespace {

double now_seconds() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

timespec to_timespec(double seconds) {
  timespec ts;
  ts.tv_sec = static_cast<time_t>(seconds);
  ts.tv_nsec = static_cast<long>((seconds - static_cast<double>(ts.tv_sec)) * 1e9);
  if (ts.tv_nsec >= 1000000000L) {
    ts.tv_sec += 1;
    ts.tv_nsec -= 1000000000L;
  }
  return ts;
}

// mlockall and SCHED_FIFO for the run's duration, undone afterwards.
class RealtimeScope {
 public:
  RealtimeScope(bool wanted, int priority) {
    if (!wanted) {
      message = "real-time scheduling not requested: normal priority";
      return;
    }
    std::string problems;
    if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) locked_ = true;
    else problems += std::string("mlockall failed (") + std::strerror(errno) + "); ";
    sched_param param{};
    param.sched_priority = priority;
    if (sched_getparam(0, &previous_param_) == 0) previous_policy_ = sched_getscheduler(0);
    if (sched_setscheduler(0, SCHED_FIFO, &param) == 0) fifo_ = true;
    else problems += std::string("SCHED_FIFO refused (") + std::strerror(errno) + ")";
    active = fifo_ && locked_;
    message = active ? "SCHED_FIFO priority " + std::to_string(priority) + ", memory locked"
                     : "running at normal priority: " + problems;
  }
  ~RealtimeScope() {
    if (fifo_) sched_setscheduler(0, previous_policy_, &previous_param_);
    if (locked_) munlockall();
  }
  bool active = false;
  std::string message;

 private:
  bool locked_ = false, fifo_ = false;
  int previous_policy_ = SCHED_OTHER;
  sched_param previous_param_{};
};

double percentile(std::vector<double> values, double p) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const std::size_t i = std::min(values.size() - 1, static_cast<std::size_t>(p * (values.size() - 1) + 0.5));
  return values[i];
}

}  // namespace

void LoopConfig::validate() const {
  require_positive(period, "period");
  require(std::isfinite(duration) && duration >= 0.0, "duration", "must be a finite number >= 0");
  require(priority >= 1 && priority <= 99, "priority", "must be in 1..99");
  damping.validate();
  require(std::isfinite(position_gain) && position_gain >= 0.0, "position_gain", "must be a finite number >= 0");
  require(std::isfinite(orientation_gain) && orientation_gain >= 0.0, "orientation_gain",
          "must be a finite number >= 0");
  require(std::isfinite(limit_avoidance_gain) && limit_avoidance_gain >= 0.0, "limit_avoidance_gain",
          "must be a finite number >= 0 (0: off)");
  require(std::isfinite(servo_time_constant) && servo_time_constant >= 0.0, "servo_time_constant",
          "must be a finite number >= 0 (0: the arm moves at the commanded velocity)");
  if (!(position_gain * period < 2.0))
    fail("position_gain", "times period must stay below 2 for the discrete CLIK loop to be stable: use less than " +
                              number_text(2.0 / period) + " 1/s at this period, got " + number_text(position_gain));
  if (!(orientation_gain * period < 2.0))
    fail("orientation_gain", "times period must stay below 2 for the discrete CLIK loop to be stable: use less than " +
                                 number_text(2.0 / period) + " 1/s at this period, got " + number_text(orientation_gain));
}

std::string TimingStats::summary() const {
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "%ld cycles; compute median %.2f us, p99 %.2f us, max %.2f us; wake-up lateness median %.1f us, "
                "p99 %.1f us, max %.1f us; %ld deadline misses; %s",
                cycles, compute_median * 1e6, compute_p99 * 1e6, compute_max * 1e6, lateness_median * 1e6,
                lateness_p99 * 1e6, lateness_max * 1e6, deadline_misses, realtime_message.c_str());
  return buf;
}

void LoopLog::allocate(Eigen::Index n, int dof) {
  t.setZero(n);
  q.setZero(n, dof);
  qdot.setZero(n, dof);
  position.setZero(n, 3);
  orientation.setZero(n, 4);
  q_dmp.setZero(n, 4);
  omega_dmp.setZero(n, 3);
  y_dmp.setZero(n, 3);
  limit_flags.setZero(n);
  compute.setZero(n);
  lateness.setZero(n);
  written = 0;
}

LoopLog LoopLog::ordered() const {
  LoopLog out = *this;
  const Eigen::Index n = rows(), first = written > capacity() ? written % capacity() : 0;
  auto rotate = [&](const auto& from, auto& to) {
    to.resize(n, from.cols());
    for (Eigen::Index k = 0; k < n; ++k) to.row(k) = from.row((first + k) % capacity());
  };
  rotate(t, out.t);
  rotate(q, out.q);
  rotate(qdot, out.qdot);
  rotate(position, out.position);
  rotate(orientation, out.orientation);
  rotate(q_dmp, out.q_dmp);
  rotate(omega_dmp, out.omega_dmp);
  rotate(y_dmp, out.y_dmp);
  rotate(limit_flags, out.limit_flags);
  rotate(compute, out.compute);
  rotate(lateness, out.lateness);
  return out;
}

void LoopLog::write_csv(const std::string& path) const {
  if (written > capacity()) return ordered().write_csv(path);
  std::string text = "t";
  char cell[40];
  const auto add = [&](const char* format, double v) {
    std::snprintf(cell, sizeof cell, format, v);
    text += cell;
  };
  for (Eigen::Index j = 0; j < q.cols(); ++j) text += ",q" + std::to_string(j + 1);
  text += ",x,y,z,qw,qx,qy,qz,qw_dmp,qx_dmp,qy_dmp,qz_dmp,wx_dmp,wy_dmp,wz_dmp,x_dmp,y_dmp,z_dmp,compute_s,lateness_s,"
          "limits\n";
  for (Eigen::Index k = 0; k < rows(); ++k) {
    add("%.17g", t[k]);
    for (Eigen::Index j = 0; j < q.cols(); ++j) add(",%.17g", q(k, j));
    for (int c = 0; c < 3; ++c) add(",%.17g", position(k, c));
    for (int c = 0; c < 4; ++c) add(",%.17g", orientation(k, c));
    for (int c = 0; c < 4; ++c) add(",%.17g", q_dmp(k, c));
    for (int c = 0; c < 3; ++c) add(",%.17g", omega_dmp(k, c));
    for (int c = 0; c < 3; ++c) add(",%.17g", y_dmp(k, c));
    add(",%.3e", compute[k]);
    add(",%.3e", lateness[k]);
    text += "," + std::to_string(static_cast<int>(limit_flags[k])) + "\n";
  }
  write_file_safely(path, text);
}

void ControlLoop::init(const LoopConfig& config) {
  config.validate();
  if (robot_.dof() != chain_.dof())
    fail("robot", "has " + std::to_string(robot_.dof()) + " joints but the chain has " + std::to_string(chain_.dof()));
  require(config.log_capacity >= 0 && config.log_capacity <= kMaxLogRows, "log_capacity",
          "must be in 0..1000000 (0: keep every cycle)");
  config_ = config;
  cycles_ = rollout_samples(config.period, config.duration);
  if (config.log_capacity == 0 && cycles_ > kMaxLogRows)
    fail("log_capacity", "is 0 (keep every cycle) but the run has " + std::to_string(cycles_) +
                             " cycles, more than the log can keep (1000000): set log_capacity to keep the last N");
}

void ControlLoop::prepare() {
  const int n = chain_.dof();
  const Eigen::Index capacity = config_.log_capacity > 0 ? std::min<Eigen::Index>(config_.log_capacity, cycles_) : cycles_;
  log_.allocate(capacity, n);
  q_.setZero(n);
  qdot_.setZero(n);
  jacobian_.setZero(6, n);
  ik_.allocate(n);
  robot_.read(q_);
  chain_.check_within_limits(q_, "robot");  // a start outside the limits is refused, naming the joint
  q_previous_ = q_;  // the arm starts at rest
  at_rest_ = q_;
  // A first-order servo, v <- v + a (command - v) each period with
  // a = 1 - exp(-period / T), moves on by period v (1 - a) / a in all after
  // zero is commanded: (1 - a) / a periods of its present velocity.
  const double servo = config_.servo_time_constant;
  coast_ = servo > 0.0 ? 1.0 / std::expm1(config_.period / servo) : 0.0;
  chain_.forward(q_, measured_);
  hold_position_ = measured_.position;
  stop_reason_.clear();
}

bool ControlLoop::cycle(Eigen::Index k) {
  if (stop_request_ && *stop_request_ && stop_reason_.empty()) stop_reason_ = "interrupted (a stop was requested)";
  robot_.read(q_);
  at_rest_ = q_ + coast_ * (q_ - q_previous_);  // the servo's velocity from the last two readings
  q_previous_ = q_;
  chain_.forward(q_, measured_);
  chain_.jacobian(q_, jacobian_);

  Eigen::Vector3d v_ref = Eigen::Vector3d::Zero();
  Vec3 omega_ref;
  if (!dmp_->reference(log_.t[log_.slot(k)], reference_, v_ref, omega_ref)) reference_.position = hold_position_;
  const bool dmp_finite = reference_.position.allFinite() && v_ref.allFinite() &&
                          reference_.orientation.allFinite() && omega_ref.allFinite();
  if (!dmp_finite && stop_reason_.empty()) stop_reason_ = "the DMP's output is not finite";
  // The limits are kept where the arm comes to rest: a command u moves that
  // point by period u (apply_limits' model), so zero stays allowed and the
  // servo's state never passes a limit.
  LimitReport limits;
  if (stop_reason_.empty()) {
    Vec6 twist;
    if (config_.clik) {
      twist = clik_twist(reference_, v_ref, omega_ref, measured_, config_.position_gain, config_.orientation_gain);
    } else {
      twist << v_ref, omega_ref;
    }
    limits = ik_.solve(jacobian_, twist, config_.damping, q_, at_rest_, chain_.limits(), config_.period,
                       config_.limit_avoidance_gain, qdot_);
  } else {
    qdot_.setZero();  // stopping: zero velocity
    limits = apply_limits(at_rest_, qdot_, chain_.limits(), config_.period);
  }
  if (limits.not_finite && stop_reason_.empty())
    stop_reason_ = q_.allFinite() ? "the joint command is not finite" : "the robot's joint reading is not finite";
  limits.not_finite = limits.not_finite || !stop_reason_.empty();
  robot_.write(qdot_, config_.period);

  const Eigen::Index row = log_.slot(k);
  log_.q.row(row) = q_.transpose();
  log_.qdot.row(row) = qdot_.transpose();
  log_.position.row(row) = measured_.position.transpose();
  log_.orientation.row(row) = quat::same_hemisphere(measured_.orientation, reference_.orientation).transpose();
  log_.q_dmp.row(row) = reference_.orientation.transpose();
  log_.omega_dmp.row(row) = omega_ref.transpose();
  log_.y_dmp.row(row) = reference_.position.transpose();
  log_.limit_flags[row] = limits.flags();
  log_.written = k + 1;

  if (!stop_reason_.empty()) return false;
  const Quat* robot_orientation = config_.feed_robot_to_dmp ? &measured_.orientation : nullptr;
  try {
    dmp_->step(config_.period, robot_orientation);
  } catch (const std::exception& e) {
    stop_reason_ = std::string("the DMP's step failed (") + e.what() + ")";  // the next cycle commands zero
  }
  return true;
}

TimingStats ControlLoop::run() {
  // The loop owns its chain and DMP for the whole run: another thread's call
  // into either throws ConcurrentUse (ownership.hpp) instead of racing.
  const Hold chain_hold(chain_.owner(), "chain");
  const Hold dmp_hold(dmp_->owner(), "dmp");
  prepare();
  TimingStats stats;
  RealtimeScope rt(config_.wall_clock && config_.realtime, config_.priority);
  stats.realtime = rt.active;
  stats.realtime_message = config_.wall_clock ? rt.message : "free-running (no wall clock): no real-time scheduling";
  const double start = now_seconds() + config_.period;
  for (Eigen::Index k = 0; k < cycles_; ++k) {
    const double deadline = start + static_cast<double>(k) * config_.period;
    if (config_.wall_clock) {
      const timespec wake = to_timespec(deadline);
      while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &wake, nullptr) == EINTR) {
      }
    }
    const double woke = now_seconds();
    const bool go_on = cycle(k);
    const double done = now_seconds();
    const Eigen::Index row = log_.slot(k);
    log_.compute[row] = done - woke;
    log_.lateness[row] = config_.wall_clock ? std::max(0.0, woke - deadline) : 0.0;
    stats.compute_max = std::max(stats.compute_max, log_.compute[row]);
    stats.lateness_max = std::max(stats.lateness_max, log_.lateness[row]);
    if (config_.wall_clock && done > deadline + config_.period) ++stats.deadline_misses;
    if (!go_on) {
      stats.stopped = "stopped at t = " + std::to_string(log_.t[row]) + " s: " + stop_reason_ +
                      "; zero joint velocity commanded";
      break;
    }
  }
  // Median and p99 over the kept cycles (the last log_capacity); max and
  // deadline misses over all of them. Nothing grows with the run's length.
  const Eigen::Index kept = log_.rows();
  const std::vector<double> compute(log_.compute.data(), log_.compute.data() + kept);
  const std::vector<double> lateness(log_.lateness.data(), log_.lateness.data() + kept);
  stats.cycles = static_cast<long>(log_.written);
  stats.compute_median = percentile(compute, 0.5);
  stats.compute_p99 = percentile(compute, 0.99);
  stats.lateness_median = percentile(lateness, 0.5);
  stats.lateness_p99 = percentile(lateness, 0.99);
  return stats;
}

}  // namespace qdmp::robot
