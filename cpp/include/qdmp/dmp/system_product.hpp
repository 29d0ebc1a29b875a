// Two transformation systems side by side on one phase and one tau: the flow
// half of the runner's system interface (dmp.hpp) written once for any pair.
// The integrated state is the first system's, then the second's; an input
// and a sample hold one part per system. A product such as CartesianSystem
// derives from it and adds what belongs to the pair (its model, fit, start
// and goal); it names the parts of its input with
// `static const First::Input& first_input(const Input&)` and `second_input`.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <utility>

#include "qdmp/dmp/dmp.hpp"
#include "qdmp/dmp/modulation.hpp"

namespace qdmp {

template <class Product, class First, class Second>
class SystemProduct {
 public:
  static constexpr int kStateSize = First::kStateSize == Eigen::Dynamic || Second::kStateSize == Eigen::Dynamic
                                        ? Eigen::Dynamic
                                        : First::kStateSize + Second::kStateSize;
  Eigen::Index state_size() const { return first_.state_size() + second_.state_size(); }

  const First& first() const { return first_; }
  const Second& second() const { return second_; }
  // Both parts run on one phase, so they share the trained tau and alpha_x.
  double trained_tau() const { return first_.trained_tau(); }
  double alpha_x() const { return first_.alpha_x(); }

  void require_trained() const {
    first_.require_trained();
    second_.require_trained();
  }

  template <class Input>
  void check(const Input& in) const {
    first_.check(Product::first_input(in));
    second_.check(Product::second_input(in));
  }
  template <class Input>
  void prepare(const Input& in) {
    first_.prepare(Product::first_input(in));
    second_.prepare(Product::second_input(in));
  }

  template <class State, class Input, class Out>
  EIGEN_ALWAYS_INLINE void derivative(const State& s, double x, const Timing& timing, const Modulation& m, const Input& in, Out&& out) {
    first_.derivative(first_part(s), x, timing, m, Product::first_input(in), first_part(out));
    second_.derivative(second_part(s), x, timing, m, Product::second_input(in), second_part(out));
  }
  template <class State>
  void project(State&& s) {
    first_.project(first_part(s));
    second_.project(second_part(s));
  }
  template <class Tangent>
  void kick(Tangent&& v, double h, double tau) const {
    first_.kick(first_part(v), h, tau);
    second_.kick(second_part(v), h, tau);
  }
  template <class State, class Tangent, class Sample>
  void write(const State& s, const Tangent& k, Sample& out) {
    first_.write(first_part(s), first_part(k), out);
    second_.write(second_part(s), second_part(k), out);
  }
  template <class Sample>
  static bool finite(const Sample& s) {
    return First::finite(s) && Second::finite(s);
  }

  template <class Sample>
  static double linear_acceleration(const Sample& s) {
    return std::max(First::linear_acceleration(s), Second::linear_acceleration(s));
  }
  template <class Sample>
  static double angular_acceleration(const Sample& s) {
    return std::max(First::angular_acceleration(s), Second::angular_acceleration(s));
  }

  template <class Sample>
  static void add_tau_change(double rate, Sample& sample) {
    First::add_tau_change(rate, sample);
    Second::add_tau_change(rate, sample);
  }

  void set_step_path(StepPath path) {
    first_.set_step_path(path);
    second_.set_step_path(path);
  }

  bool goal_moves() const { return first_.goal_moves() || second_.goal_moves(); }

  // The robot-to-DMP distance of (26)/(27) over both parts, the second's
  // weighted by rotation_weight: for a position and an orientation part the
  // pose distance of modulation.hpp, |dy|^2 + (rotation_weight |d theta|)^2.
  template <class State, class Input>
  double distance2(const State& s, const Input& in, const Modulation& m) const {
    return first_.distance2(first_part(s), Product::first_input(in), m) +
           m.rotation_weight * m.rotation_weight * second_.distance2(second_part(s), Product::second_input(in), m);
  }
  template <class Input, class Sample>
  double distance2_rate(const Input& in, const Modulation& m, const Sample& sample) const {
    return first_.distance2_rate(Product::first_input(in), m, sample) +
           m.rotation_weight * m.rotation_weight * second_.distance2_rate(Product::second_input(in), m, sample);
  }

  // The tau at which both parts keep the limits (shaping.hpp).
  template <class State, class Tangent, class Limits>
  double limited_tau(const State& s, const Tangent& k, double tau, const Limits& limits) const {
    return std::max(first_.limited_tau(first_part(s), first_part(k), tau, limits),
                    second_.limited_tau(second_part(s), second_part(k), tau, limits));
  }

  template <class Input>
  double fastest_rate(double tau, const Modulation& m, const Input& in) const {
    return std::max(first_.fastest_rate(tau, m, Product::first_input(in)),
                    second_.fastest_rate(tau, m, Product::second_input(in)));
  }

 protected:
  SystemProduct(First first, Second second) : first_(std::move(first)), second_(std::move(second)) {}

  // Sets both parts' models, or neither where one is refused.
  template <class FirstModel, class SecondModel>
  void set_models(const FirstModel& first_model, const SecondModel& second_model) {
    First first = first_;
    Second second = second_;
    first.set_model(first_model);
    second.set_model(second_model);
    first_ = std::move(first);
    second_ = std::move(second);
  }

  // The parts of a state or tangent, fixed-size where a part's size is.
  template <class V>
  auto first_part(V&& v) const { return part_of(first_, v, 0); }
  template <class V>
  auto second_part(V&& v) const { return part_of(second_, v, v.size() - second_.state_size()); }
  template <class Part, class V>
  static auto part_of(const Part& part, V&& v, Eigen::Index start) {
    if constexpr (Part::kStateSize == Eigen::Dynamic)
      return v.segment(start, part.state_size());
    else
      return v.template segment<Part::kStateSize>(start);
  }

  First first_;
  Second second_;
};

}  // namespace qdmp
