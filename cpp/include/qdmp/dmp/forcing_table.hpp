// The trained forcing term (2) as piecewise polynomials of the phase x, on
// pieces of equal length in the phase's time s = -ln x, built once per model
// for the step: a step then evaluates one polynomial instead of about ten
// kernels, each with an exp.
#pragma once

#include <Eigen/Core>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <memory>
#include <mutex>
#include <vector>

#include "qdmp/dmp/basis.hpp"
#include "qdmp/types.hpp"

namespace qdmp {

// Where the last evaluation was: the kernel a kernel sum started from and
// the table's piece. A walk from there finds the next one in O(1) steps, as
// the phase moves a little from one step to the next; the results do not
// depend on it.
struct ForcingHint {
  int kernel = 0;
  int piece = 0;
};

// m(x) = sum_i w_i phi_i(x), phi_i = Psi_i / sum_j Psi_j (f = x m), is smooth
// in s = -ln x, in which the kernel centres are equally spaced
// (delta = alpha_x / (N - 1)). Each spacing from s = 0 to kExtraSpacings past
// the last centre is cut into `pieces` equal pieces in s, and on each piece
// every phi_i that matters there is interpolated at the Chebyshev nodes in x
// by a polynomial of degree kDegree (a piece is short enough in s that x and
// s are alike there, and x needs no log in the step). These polynomials
// depend on the basis alone (KernelTable, shared by the tables on an equal
// basis); a fit only sums them with its weights, piece by piece, into m's
// polynomials (ForcingTable). pieces starts at 2 and doubles until, at check
// points between the nodes of every piece, sum_i |error of phi_i| is within
// kRelativeTolerance, so that m is within kRelativeTolerance of max |w| (per
// column) there for any weights. A basis that needs more than kMaxPieces (a
// few kernels with a large alpha_x) or more than kMaxCoefficients numbers is
// not tabulated, and the step sums the kernels as GaussianBasis::forcing()
// does. Outside the table (x > 1, or past its end) the kernels are summed too.
//
// The kernel sum of forcing() leaves out kernels below 1e-10 of the most
// active one, which changes m by up to about 1e-10 of max |w|; the table's
// phi_i take every kernel down to exp(-kNodeLogTruncation) of the most active
// one at any point of a piece, so the table is the closer of the two to the
// full sum (tests/cpp/test_forcing_table.cpp).
class KernelTable {
 public:
  static constexpr int kDegree = 11;
  static constexpr int kCoefficients = kDegree + 1;
  static constexpr double kRelativeTolerance = 5e-12;
  static constexpr int kFirstPieces = 2;
  static constexpr int kMaxPieces = 64;
  static constexpr int kExtraSpacings = 8;
  static constexpr size_t kMaxCoefficients = size_t(1) << 22;  // 32 MiB
  static constexpr double kNodeLogTruncation = 36.0;
  static constexpr size_t kShared = 8;  // tables kept for the next equal basis

  // The table of `basis`: one of the last kShared tabulated where the basis
  // is equal (a Cartesian DMP's two parts, a DMP fitted again, models loaded
  // one after another), tabulated otherwise. Thread-safe; the step never
  // calls it.
  static std::shared_ptr<const KernelTable> of(const GaussianBasis& basis) {
    static std::mutex mutex;
    static std::vector<std::shared_ptr<const KernelTable>> recent;  // the most recent last
    const std::lock_guard<std::mutex> lock(mutex);
    for (size_t i = 0; i < recent.size(); ++i)
      if (recent[i]->n_kernels_ == basis.size() && recent[i]->alpha_x_ == basis.alpha_x()) {
        std::shared_ptr<const KernelTable> found = recent[i];
        recent.erase(recent.begin() + static_cast<std::ptrdiff_t>(i));
        recent.push_back(found);
        return found;
      }
    std::shared_ptr<const KernelTable> made = std::make_shared<const KernelTable>(basis);
    recent.push_back(made);
    if (recent.size() > kShared) recent.erase(recent.begin());
    return made;
  }

  explicit KernelTable(const GaussianBasis& basis) : n_kernels_(basis.size()), alpha_x_(basis.alpha_x()) {
    const int n = basis.size();
    if (n >= 2) {
      const double spacing = basis.alpha_x() / (n - 1);
      const int spacings = n - 1 + kExtraSpacings;
      for (int pieces = kFirstPieces; pieces <= kMaxPieces; pieces *= 2)
        if (try_tabulate(basis, spacing / pieces, spacings * pieces)) {
          pieces_ = pieces;
          return;
        }
    }
    // One kernel (f = w x, no sum to save) or a basis the table cannot hold.
    *this = KernelTable(n, basis.alpha_x());
  }

  bool tabulated() const { return pieces_ > 0; }
  int pieces_per_spacing() const { return pieces_; }
  int piece_count() const { return static_cast<int>(half_widths_.size()); }
  size_t size() const { return cardinal_.size(); }
  // Piece j: x in [bound(j + 1), bound(j)], t = (x - centre(j)) * inverse_half_width(j)
  // (a product: the step takes it twice, for t and for dt/dx).
  const double* bounds() const { return bounds_.data(); }
  double centre(int j) const { return centres_[j]; }
  double inverse_half_width(int j) const { return inverse_half_widths_[j]; }
  // Piece j's phi_i polynomials, kernels first(j) .. first(j) + count(j) - 1,
  // column-major (degree, kernel).
  int first(int j) const { return first_[j]; }
  int count(int j) const { return count_[j]; }
  const double* cardinal(int j) const { return cardinal_.data() + offset_[j]; }

 private:
  KernelTable(int n_kernels, double alpha_x) : n_kernels_(n_kernels), alpha_x_(alpha_x) {}

  // The Chebyshev nodes on [-1, 1], then the check points between them, and
  // the monomial coefficients from the values at the nodes.
  static constexpr int kChecks = 5;
  static constexpr int kPoints = kCoefficients + kChecks;
  struct Nodes {
    double t[kPoints];
    Eigen::Matrix<double, kCoefficients, kCoefficients> from_values;
    Eigen::Matrix<double, kChecks, kCoefficients> powers;  // t^k at the check points
  };
  static const Nodes& nodes() {
    static const Nodes n = [] {
      Nodes r;
      const double checks[kChecks] = {-0.995, -0.6, 0.07, 0.55, 0.993};
      Eigen::Matrix<double, kCoefficients, kCoefficients> vandermonde;
      for (int i = 0; i < kCoefficients; ++i) {
        r.t[i] = std::cos(kPi * (2 * i + 1) / (2.0 * kCoefficients));
        for (int k = 0; k < kCoefficients; ++k) vandermonde(i, k) = std::pow(r.t[i], k);
      }
      for (int i = 0; i < kChecks; ++i) {
        r.t[kCoefficients + i] = checks[i];
        for (int k = 0; k < kCoefficients; ++k) r.powers(i, k) = std::pow(checks[i], k);
      }
      r.from_values = vandermonde.fullPivLu().inverse();
      return r;
    }();
    return n;
  }

  // Pieces of `length` in s; false where a check fails or the table would
  // hold more than kMaxCoefficients numbers.
  bool try_tabulate(const GaussianBasis& basis, double length, int piece_count) {
    const Nodes& nd = nodes();
    bounds_.resize(piece_count + 1);
    centres_.resize(piece_count);
    half_widths_.resize(piece_count);
    inverse_half_widths_.resize(piece_count);
    first_.resize(piece_count);
    count_.resize(piece_count);
    offset_.resize(piece_count);
    cardinal_.clear();
    for (int j = 0; j <= piece_count; ++j) bounds_[j] = std::exp(-length * j);
    int hint = 0;
    Eigen::ArrayXXd phi;
    for (int j = 0; j < piece_count; ++j) {
      centres_[j] = 0.5 * (bounds_[j] + bounds_[j + 1]);
      half_widths_[j] = 0.5 * (bounds_[j] - bounds_[j + 1]);
      inverse_half_widths_[j] = 1.0 / half_widths_[j];
      cardinal_values(basis, j, nd, hint, phi);
      const int count = static_cast<int>(phi.cols());
      if (cardinal_.size() + size_t(kCoefficients) * count > kMaxCoefficients) return false;
      offset_[j] = cardinal_.size();
      count_[j] = count;
      cardinal_.resize(cardinal_.size() + size_t(kCoefficients) * count);
      Eigen::Map<Eigen::Matrix<double, kCoefficients, Eigen::Dynamic>> a(cardinal_.data() + offset_[j], kCoefficients,
                                                                         count);
      a.noalias() = nd.from_values.lazyProduct(phi.matrix().topRows(kCoefficients));  // small: no blocking
      const auto missed = (nd.powers.lazyProduct(a) - phi.matrix().bottomRows(kChecks)).cwiseAbs();
      if (!(missed.rowwise().sum().array() <= kRelativeTolerance).all()) return false;
    }
    return true;
  }

  // phi_i at piece j's points (its nodes, then its check points), one point
  // a row, for the kernels within exp(-kNodeLogTruncation) of the most active
  // one at any of them (first_[j] on); `hint`: the most active kernel.
  void cardinal_values(const GaussianBasis& basis, int j, const Nodes& nd, int& hint, Eigen::ArrayXXd& phi) {
    double x[kPoints], least[kPoints];
    int first = basis.size(), last = -1;
    for (int i = 0; i < kPoints; ++i) {
      x[i] = centres_[j] + half_widths_[j] * nd.t[i];
      hint = basis.most_active_from(x[i], hint);
      least[i] = basis.exponent(hint, x[i]);
      const double limit = least[i] + kNodeLogTruncation;
      int lo = hint, hi = hint;
      while (lo > 0 && !(basis.exponent(lo - 1, x[i]) > limit && basis.centres()[lo - 1] >= x[i])) --lo;
      while (hi + 1 < basis.size() && !(basis.exponent(hi + 1, x[i]) > limit && basis.centres()[hi + 1] <= x[i]))
        ++hi;
      first = std::min(first, lo);
      last = std::max(last, hi);
    }
    first_[j] = first;
    phi.resize(kPoints, last - first + 1);
    for (Eigen::Index k = 0; k < phi.cols(); ++k)
      for (int i = 0; i < kPoints; ++i) phi(i, k) = least[i] - basis.exponent(first + int(k), x[i]);
    phi = phi.exp();  // relative to the most active kernel's: at most 1, one is 1
    phi.colwise() /= phi.rowwise().sum();
  }

  int n_kernels_;
  double alpha_x_;
  std::vector<double> bounds_, centres_, half_widths_, inverse_half_widths_, cardinal_;
  std::vector<int> first_, count_;
  std::vector<size_t> offset_;
  int pieces_ = 0;  // per kernel spacing; 0: not tabulated
};

// The trained forcing term for the step: m's polynomials on the pieces of
// the basis's KernelTable, or the kernel sum where that has none.
template <class Weights>
class ForcingTable {
 public:
  static constexpr int kCoefficients = KernelTable::kCoefficients;
  static constexpr int kDegree = KernelTable::kDegree;

  // Tabulates the forcing term of `weights` (one kernel a row) on `basis`.
  void build(const GaussianBasis& basis, const Weights& weights) {
    basis_ = basis;
    weights_ = weights;
    dims_ = weights.cols();
    kernels_ = KernelTable::of(basis);
    coefficients_.clear();
    pieces_ = 0;
    const KernelTable& k = *kernels_;
    const size_t size = size_t(k.piece_count()) * kCoefficients * size_t(dims_);
    if (!k.tabulated() || size > KernelTable::kMaxCoefficients) return;
    coefficients_.assign(size, 0.0);
    Block sum(kCoefficients, dims_);
    for (int j = 0; j < k.piece_count(); ++j) add_to_piece(j, weights_, k.first(j), k.first(j) + k.count(j) - 1, sum);
    pieces_ = k.pieces_per_spacing();
    bounds_ = k.bounds();
    last_piece_ = k.piece_count() - 1;
    x_end_ = bounds_[k.piece_count()];
  }

  // Adds `delta` (one kernel a row, zero outside rows first..last) to the
  // weights: only the pieces where those kernels act change, so that a
  // via-point's change of a few kernels (via_points.hpp) costs a part of
  // build().
  void add(const Weights& delta, int first, int last) {
    weights_ += delta;
    if (!tabulated()) return;
    const KernelTable& k = *kernels_;
    Block sum(kCoefficients, dims_);
    for (int j = 0; j < k.piece_count(); ++j) {
      const int f = k.first(j), lo = std::max(f, first), hi = std::min(f + k.count(j) - 1, last);
      if (lo <= hi) add_to_piece(j, delta, lo, hi, sum);
    }
  }

  bool tabulated() const { return pieces_ > 0; }
  int pieces_per_spacing() const { return pieces_; }
  // x where the table holds: (x_end, 1].
  double x_end() const { return tabulated() ? x_end_ : 1.0; }
  bool covers(double x) const { return use_table_ && pieces_ > 0 && x <= 1.0 && x > x_end_; }
  // Off: forcing() sums every kernel everywhere (the plain path, StepPath::Plain).
  void use_table(bool on) { use_table_ = on; }
  const GaussianBasis& basis() const { return basis_; }
  const Weights& weights() const { return weights_; }

  // f(x) (2). Inlined into the step: a call would save and restore most
  // registers; the kernel sums off the table stay calls.
  template <class Out>
  EIGEN_ALWAYS_INLINE void forcing(double x, Out& out, ForcingHint& hint) const {
    if (!use_table_) return basis_.forcing_every_kernel(x, weights_, out);
    if (!covers(x)) return basis_.forcing(x, weights_, out, &hint.kernel);
    const double t = locate(x, hint.piece);
    evaluate<false>(hint.piece, t, out, out);
    out *= x;
  }

  // f(x) and its slope df/dx = m + x dm/dx.
  template <class Out>
  void forcing_and_slope(double x, Out& out, Out& slope, ForcingHint& hint) const {
    if (!covers(x)) return basis_.forcing_and_slope(x, weights_, out, slope, &hint.kernel);
    const double t = locate(x, hint.piece);
    evaluate<true>(hint.piece, t, out, slope);
    slope = out + x * slope;
    out *= x;
  }

 private:
  using Block = Eigen::Matrix<double, kCoefficients, Eigen::Dynamic>;

  // Adds to piece j's polynomials those of kernels lo..hi (of the piece's)
  // times their rows of `w` (one kernel a row). The sum over the kernels is
  // taken in `sum`, column by column down the coefficients (a vectorised
  // update a kernel), then added to the table, whose rows are coefficients.
  void add_to_piece(int j, const Weights& w, int lo, int hi, Block& sum) {
    const KernelTable& k = *kernels_;
    const Eigen::Map<const Block> phi(k.cardinal(j), kCoefficients, k.count(j));
    sum.setZero();
    for (int i = lo; i <= hi; ++i) sum.noalias() += phi.col(i - k.first(j)) * w.row(i);
    Eigen::Map<Eigen::Matrix<double, kCoefficients, Eigen::Dynamic, Eigen::RowMajor>> out(
        coefficients_.data() + size_t(j) * kCoefficients * dims_, kCoefficients, dims_);
    out += sum;
  }

  // The piece holding x, walking from `piece`, and x's place on it in [-1, 1].
  double locate(double x, int& piece) const {
    int j = std::min(std::max(piece, 0), last_piece_);
    while (j < last_piece_ && x <= bounds_[j + 1]) ++j;
    while (j > 0 && x > bounds_[j]) --j;
    piece = j;
    return (x - kernels_->centre(j)) * kernels_->inverse_half_width(j);
  }

  // m into out and, with kSlope, dm/dx into rate, from the piece's polynomial.
  template <bool kSlope, class Out>
  void evaluate(int piece, double t, Out& out, Out& rate) const {
    const double* a = coefficients_.data() + Eigen::Index(piece) * kCoefficients * dims_;
    const double dt_dx = kernels_->inverse_half_width(piece);
    if constexpr (Out::SizeAtCompileTime != Eigen::Dynamic) {
      typename Out::PlainObject p, d;
      polynomial<kSlope>(a, t, p, d);
      out = p;
      if (kSlope) rate = d * dt_dx;
    } else if (dims_ == 3) {  // element by element: a dynamic copy would call memcpy
      Eigen::Vector3d p, d;
      polynomial<kSlope>(a, t, p, d);
      for (int i = 0; i < 3; ++i) out[i] = p[i];
      if (kSlope)
        for (int i = 0; i < 3; ++i) rate[i] = d[i] * dt_dx;
    } else {
      polynomial<kSlope>(a, t, out, rate);
      if (kSlope) rate *= dt_dx;
    }
  }

  // p(t) and, with kSlope, dp/dt; coefficient k of column c at a[k * dims_ + c].
  // p of a fixed-size column set is grouped in powers t^2, t^4, t^8 (Estrin's
  // scheme), whose operations wait on each other 4 deep instead of 11; a
  // dynamic one (whose groups would be temporaries) by Horner's scheme, and
  // dp/dt by Horner's scheme apart, so that p is the same bit for bit with
  // the slope or without.
  template <bool kSlope, class V>
  void polynomial(const double* a, double t, V& p, V& d) const {
    using Row = Eigen::Map<const typename V::PlainObject>;
    // A fixed-size V is the whole row (evaluate()): its size is the stride, a constant.
    eigen_assert(V::SizeAtCompileTime == Eigen::Dynamic || V::SizeAtCompileTime == dims_);
    const auto row = [&](int k) {
      if constexpr (V::SizeAtCompileTime != Eigen::Dynamic)
        return Row(a + k * V::SizeAtCompileTime);
      else
        return Row(a + k * dims_, dims_);
    };
    if constexpr (V::SizeAtCompileTime != Eigen::Dynamic && kDegree == 11) {
      const double t2 = t * t, t4 = t2 * t2, t8 = t4 * t4;
      const auto pair = [&](int k) { return (row(k) + t * row(k + 1)).eval(); };
      const auto quad = [&](int k) { return (pair(k) + t2 * pair(k + 2)).eval(); };
      p = (quad(0) + t4 * quad(4)) + t8 * quad(8);
    } else {
      p = row(kDegree);
      for (int k = kDegree - 1; k >= 0; --k) p = p * t + row(k);
    }
    if constexpr (kSlope) {
      d = double(kDegree) * row(kDegree);
      for (int k = kDegree - 1; k >= 1; --k) d = d * t + double(k) * row(k);
    }
  }

  GaussianBasis basis_;
  Weights weights_;
  Eigen::Index dims_ = 0;
  std::shared_ptr<const KernelTable> kernels_;
  std::vector<double> coefficients_;  // piece, then degree, then column
  const double* bounds_ = nullptr;    // kernels_'s
  int pieces_ = 0;                    // per kernel spacing; 0: not tabulated
  int last_piece_ = 0;
  double x_end_ = 1.0;
  bool use_table_ = true;
};

// The forcing term at the last phase asked for: the stages of a Runge-Kutta
// step ask for it twice at its middle and twice at its end (the last stage
// and the sample), and the step's end is the next step's start. A model
// change must resize() it.
template <class Vector>
class ForcingMemo {
 public:
  // Forgets the entry, and the next evaluation walks from the start of the
  // phase (a reset, a change of the weights).
  void rewind() {
    hint_ = ForcingHint{};
    x_ = -1.0;
  }
  void resize(Eigen::Index n) {
    f_.setZero(n);
    x_ = -1.0;
  }

  // f(x).
  template <class Weights>
  EIGEN_ALWAYS_INLINE const Vector& at(const ForcingTable<Weights>& forcing, double x) {
    if (x != x_) {
      forcing.forcing(x, f_, hint_);
      x_ = x;
    }
    return f_;
  }

 private:
  double x_ = -1.0;  // phases are > 0: -1 is no entry
  Vector f_;
  ForcingHint hint_;
};

}  // namespace qdmp
