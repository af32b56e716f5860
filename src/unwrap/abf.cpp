// ABF++ (Sheffer, Levy, Mogilnitsky, Bogomyakov 2005): angle-based flattening solved by Newton's
// method on the Lagrangian, each step reduced to a small SPD system.
//
// Unknowns: the corner angles a (3 per face), multipliers l_t (one per face) and l_p, l_w (vertex
// and wheel constraint, one each per interior vertex). A Newton step solves
//   [ H  J1' J2' ] [da ]   [-grad_a L]
//   [ J1  0   0  ] [dl1] = [-C_tri   ]
//   [ J2  0   0  ] [dl2]   [-C_2     ]
// with H diagonal, J1 the triangle constraints (each corner in one), J2 the vertex and wheel
// constraints. Eliminating da (H^-1 is trivial) and then dl1 (J1 H^-1 J1' is diagonal, one entry
// per face) leaves M dl2 = r with M = sum over faces of B P B', where B (6x3) holds the face's
// rows of J2 (vertex and wheel constraint of each of its three vertices, zero at boundary
// vertices) and P = D - d d' / sum(d), d = diag(H^-1) on the face. M is SPD of size
// 2 * interior vertices; its pattern depends only on the chart, so the ordering and symbolic
// factorization are done once and each step writes the numbers into fixed slots.
#include "unwrap/abf.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "unwrap/flatten.hpp"
#include "unwrap/sparse.hpp"

namespace texforge::unwrap_impl {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kMinTarget = 1e-3;   // target angles are kept in [kMinTarget, pi - kMinTarget]
constexpr double kMinAngle = 1e-7;    // iterates are kept in (0, pi) so log sin stays finite
constexpr uint32_t kDefaultIterations = 20;
constexpr double kTolerance = 1e-8;   // KKT residual at which ABF++ stops
constexpr double kAcceptable = 1e-6;  // residual below which unconverged angles are still used
constexpr double kChordGain = 8;      // a reused factorization must shrink the residual this much

class AngleNewton {
 public:
  AngleNewton(const DiskChart& chart, std::vector<double> target, std::vector<double> start, bool second_order)
      : nf_(chart.face_count()), target_(std::move(target)), second_order_(second_order), alpha_(std::move(start)) {
    const uint32_t nc = 3 * nf_;
    row_.assign(nc, -1);
    std::vector<int32_t> interior(chart.vertex_count(), -1);
    int32_t ni = 0;
    for (uint32_t v = 0; v < chart.vertex_count(); ++v)
      if (!chart.on_boundary(v)) interior[v] = ni++;
    rows_ = 2 * ni;
    for (uint32_t f = 0; f < nf_; ++f)
      for (int c = 0; c < 3; ++c) {
        const int32_t i = interior[chart.triangles()[f][c]];
        row_[3 * f + c] = i < 0 ? -1 : 2 * i;
      }
    weight_.resize(nc);
    for (uint32_t k = 0; k < nc; ++k) weight_[k] = 1.0 / (target_[k] * target_[k]);
    lambda_tri_.assign(nf_, 0.0);
    lambda2_ = Eigen::VectorXd::Zero(rows_);
    grad_.resize(nc);
    c_tri_.resize(nf_);
    c2_.resize(rows_);
    sin_.resize(nc), cot_.resize(nc), log_sin_.resize(nc);
    build_pattern();
  }

  const std::vector<double>& angles() const { return alpha_; }

  // Gradient of the Lagrangian and constraint values at the current state (cached for step());
  // returns the 2-norm of both together.
  double residual() {
    const uint32_t nc = 3 * nf_;
    for (uint32_t k = 0; k < nc; ++k) {
      sin_[k] = std::sin(alpha_[k]);
      cot_[k] = std::cos(alpha_[k]) / sin_[k];
      log_sin_[k] = std::log(sin_[k]);
    }
    c2_.setZero();
    for (uint32_t f = 0; f < nf_; ++f) {
      const uint32_t k = 3 * f;
      c_tri_[f] = alpha_[k] + alpha_[k + 1] + alpha_[k + 2] - kPi;
      for (int c = 0; c < 3; ++c) {
        const int32_t r = row_[k + c];
        if (r < 0) continue;
        c2_[r] += alpha_[k + c];
        c2_[r + 1] += log_sin_[k + (c + 1) % 3] - log_sin_[k + (c + 2) % 3];
      }
    }
    for (int32_t r = 0; r < rows_; r += 2) c2_[r] -= 2 * kPi;
    double sum = c2_.squaredNorm();
    for (uint32_t f = 0; f < nf_; ++f) {
      sum += c_tri_[f] * c_tri_[f];
      double jt[3];
      transposed_j2(f, cot_, lambda2_, jt);
      for (int c = 0; c < 3; ++c) {
        const uint32_t k = 3 * f + c;
        grad_[k] = 2 * weight_[k] * (alpha_[k] - target_[k]) + lambda_tri_[f] + jt[c];
        sum += grad_[k] * grad_[k];
      }
    }
    return std::sqrt(sum);
  }

  // One Newton step direction from the state residual() last evaluated; move() applies it.
  // With fresh_jacobian the Hessian and the constraint Jacobian are taken at the current state
  // and the reduced system is factorized again; without, the last factorization and the Jacobian
  // it was built from are reused (a chord step: one solve, linear convergence). False when the
  // system cannot be factorized or the direction is not finite.
  bool step(bool fresh_jacobian) {
    if (fresh_jacobian || !factored_) {
      factored_ = false;
      jcot_ = cot_;
      set_hessian();
      assemble();
      if (!solver_.factorize(M_)) return false;
      factored_ = true;
    }
    const std::vector<double>& d = inv_h_;
    // r = sum over faces of B (P b1 + d b2_tri / s) - b2_2, with b1 = -grad, b2 = -C.
    Eigen::VectorXd r = c2_;
    for (uint32_t f = 0; f < nf_; ++f) {
      const uint32_t k = 3 * f;
      const double* df = &d[k];
      const double s = df[0] + df[1] + df[2];
      double B[6][3], P[3][3], y[3];
      face_b(f, B);
      face_p(f, P);
      for (int i = 0; i < 3; ++i)
        y[i] = -(P[i][0] * grad_[k] + P[i][1] * grad_[k + 1] + P[i][2] * grad_[k + 2]) - df[i] * c_tri_[f] / s;
      for (int c = 0; c < 3; ++c) {
        const int32_t g = row_[k + c];
        if (g < 0) continue;
        r[g] += B[2 * c][0] * y[0] + B[2 * c][1] * y[1] + B[2 * c][2] * y[2];
        r[g + 1] += B[2 * c + 1][0] * y[0] + B[2 * c + 1][1] * y[1] + B[2 * c + 1][2] * y[2];
      }
    }
    if (!solver_.solve(r, dl2_)) return false;

    // Back substitution: dl1 per face, then da.
    da_.resize(3 * nf_), dl1_.resize(nf_);
    for (uint32_t f = 0; f < nf_; ++f) {
      const uint32_t k = 3 * f;
      const double* df = &d[k];
      const double s = df[0] + df[1] + df[2];
      double g[3];
      transposed_j2(f, jcot_, dl2_, g);
      double db = 0;
      for (int c = 0; c < 3; ++c) db += df[c] * (-grad_[k + c] - g[c]);
      dl1_[f] = (db + c_tri_[f]) / s;
      for (int c = 0; c < 3; ++c) {
        da_[k + c] = df[c] * (-grad_[k + c] - dl1_[f] - g[c]);
        if (!std::isfinite(da_[k + c])) return false;
      }
    }
    base_alpha_ = alpha_, base_lambda_tri_ = lambda_tri_, base_lambda2_ = lambda2_;
    return std::isfinite(dl2_.squaredNorm());
  }

  // The state at fraction t of the last step() direction, from the state step() started at;
  // returns residual() there.
  double move(double t) {
    for (size_t k = 0; k < alpha_.size(); ++k)
      alpha_[k] = std::clamp(base_alpha_[k] + t * da_[k], kMinAngle, kPi - kMinAngle);
    for (uint32_t f = 0; f < nf_; ++f) lambda_tri_[f] = base_lambda_tri_[f] + t * dl1_[f];
    lambda2_ = base_lambda2_ + t * dl2_;
    return residual();
  }

 private:
  // Inverse diagonal Hessian of the Lagrangian at the current state, into inv_h_.
  void set_hessian() {
    inv_h_.resize(3 * nf_);
    for (uint32_t f = 0; f < nf_; ++f)
      for (int c = 0; c < 3; ++c) {
        const uint32_t k = 3 * f + c;
        double h = 2 * weight_[k];
        if (second_order_) {
          // d/da cot a = -1 / sin^2 a, times the multipliers of the wheels that hold this corner;
          // floored at 1% of 2w so the reduced system stays positive definite. Near-pi angles with
          // large wheel multipliers reach the floor; where many do (big charts with slivers),
          // Newton converges linearly (about 7x per step) instead of quadratically.
          const double mu = wheel_multiplier(f, (c + 2) % 3, lambda2_) - wheel_multiplier(f, (c + 1) % 3, lambda2_);
          h = std::max(h - mu / (sin_[k] * sin_[k]), 0.01 * h);
        }
        inv_h_[k] = 1.0 / h;
      }
  }

  // P = D - d d' / sum(d) of face f, d its three entries of inv_h_.
  void face_p(uint32_t f, double P[3][3]) const {
    const double* df = &inv_h_[3 * f];
    const double s = df[0] + df[1] + df[2];
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) P[i][j] = (i == j ? df[i] : 0.0) - df[i] * df[j] / s;
  }

  // M = sum over faces of B P B', written into the analysed pattern (lower triangle).
  void assemble() {
    std::fill(M_.valuePtr(), M_.valuePtr() + M_.nonZeros(), 0.0);
    double* values = M_.valuePtr();
    for (uint32_t f = 0; f < nf_; ++f) {
      double B[6][3], P[3][3], Q[6][3];
      face_b(f, B);
      face_p(f, P);
      for (int a = 0; a < 6; ++a)
        for (int j = 0; j < 3; ++j) Q[a][j] = B[a][0] * P[0][j] + B[a][1] * P[1][j] + B[a][2] * P[2][j];
      const int32_t* slot = &slot_[36 * size_t(f)];
      // M_t is symmetric: each local pair once, into whichever of (a,b), (b,a) is in the lower triangle.
      for (int a = 0; a < 6; ++a)
        for (int b = 0; b <= a; ++b) {
          const int32_t at = slot[6 * a + b] >= 0 ? slot[6 * a + b] : slot[6 * b + a];
          if (at >= 0) values[at] += Q[a][0] * B[b][0] + Q[a][1] * B[b][1] + Q[a][2] * B[b][2];
        }
    }
  }

  // The face's rows of J2 at the Jacobian's angles: row 2c is the vertex constraint of corner c's
  // vertex, row 2c+1 its wheel constraint (d/da log sin a = cot a); zero rows at boundary vertices.
  void face_b(uint32_t f, double B[6][3]) const {
    const uint32_t k = 3 * f;
    for (int c = 0; c < 3; ++c) {
      double* plan = B[2 * c];
      double* wheel = B[2 * c + 1];
      plan[0] = plan[1] = plan[2] = wheel[0] = wheel[1] = wheel[2] = 0;
      if (row_[k + c] < 0) continue;
      plan[c] = 1;
      wheel[(c + 1) % 3] = jcot_[k + (c + 1) % 3];
      wheel[(c + 2) % 3] = -jcot_[k + (c + 2) % 3];
    }
  }

  // Wheel multiplier of the vertex at corner c of face f (0 at boundary vertices).
  double wheel_multiplier(uint32_t f, int c, const Eigen::VectorXd& l2) const {
    const int32_t r = row_[3 * f + c];
    return r < 0 ? 0.0 : l2[r + 1];
  }

  // (J2' l2) restricted to the three corners of face f.
  void transposed_j2(uint32_t f, const std::vector<double>& cot, const Eigen::VectorXd& l2, double out[3]) const {
    const uint32_t k = 3 * f;
    for (int c = 0; c < 3; ++c) {
      const int32_t r = row_[k + c];
      out[c] = (r < 0 ? 0.0 : l2[r]) +
               cot[k + c] * (wheel_multiplier(f, (c + 2) % 3, l2) - wheel_multiplier(f, (c + 1) % 3, l2));
    }
  }

  // The lower triangle of M's pattern and, per face, where each of its 36 local entries goes.
  void build_pattern() {
    std::vector<Eigen::Triplet<double>> trip;
    trip.reserve(21 * size_t(nf_));
    auto global = [&](uint32_t f, int a) { return row_[3 * f + a / 2] < 0 ? -1 : row_[3 * f + a / 2] + a % 2; };
    for (uint32_t f = 0; f < nf_; ++f)
      for (int a = 0; a < 6; ++a)
        for (int b = 0; b < 6; ++b) {
          const int32_t ga = global(f, a), gb = global(f, b);
          if (ga >= 0 && gb >= 0 && ga >= gb) trip.emplace_back(ga, gb, 0.0);
        }
    M_.resize(rows_, rows_);
    M_.setFromTriplets(trip.begin(), trip.end());
    M_.makeCompressed();
    slot_.assign(36 * size_t(nf_), -1);
    const int* outer = M_.outerIndexPtr();
    const int* inner = M_.innerIndexPtr();
    for (uint32_t f = 0; f < nf_; ++f)
      for (int a = 0; a < 6; ++a)
        for (int b = 0; b < 6; ++b) {
          const int32_t ga = global(f, a), gb = global(f, b);
          if (ga < 0 || gb < 0 || ga < gb) continue;
          const int* at = std::lower_bound(inner + outer[gb], inner + outer[gb + 1], ga);
          slot_[36 * size_t(f) + 6 * a + b] = int32_t(at - inner);
        }
    analyzed_ = solver_.analyze(M_);
  }

  uint32_t nf_;
  std::vector<double> target_, weight_;
  bool second_order_;
  std::vector<double> alpha_, lambda_tri_;
  std::vector<int32_t> row_;  // per corner: 2 * interior index of its vertex, or -1
  int32_t rows_ = 0;
  Eigen::VectorXd lambda2_;   // (vertex, wheel) multiplier pairs per interior vertex
  std::vector<double> grad_, c_tri_, sin_, cot_, log_sin_;
  std::vector<double> jcot_, inv_h_;  // cotangents and inverse Hessian of the factorized system
  bool factored_ = false;
  std::vector<double> da_, dl1_, base_alpha_, base_lambda_tri_;  // last direction, its start
  Eigen::VectorXd dl2_, base_lambda2_;
  Eigen::VectorXd c2_;
  SparseMatrix M_;
  std::vector<int32_t> slot_;
  SpdFactorization solver_;
  bool analyzed_ = false;

 public:
  bool analyzed() const { return analyzed_; }
};

}  // namespace

AngleSolution solve_angle_system(const DiskChart& chart, std::vector<double> target, std::vector<double> start,
                                 uint32_t max_steps, double tolerance, bool second_order) {
  AngleSolution out;
  const size_t nc = 3 * size_t(chart.face_count());
  if (target.size() != nc || start.size() != nc) return out;
  for (size_t k = 0; k < nc; ++k)
    if (!(target[k] > 0 && target[k] < kPi && start[k] > 0 && start[k] < kPi)) return out;
  AngleNewton newton(chart, std::move(target), std::move(start), second_order);
  if (!newton.analyzed()) return out;
  double res = newton.residual();
  // Newton steps with a fresh Jacobian until the residual falls fast, then chord steps on the same
  // factorization while each still divides the residual by kChordGain; a chord step that does
  // not is taken back and redone fresh.
  bool fresh = true;
  while (!(res < tolerance) && out.iterations < max_steps) {
    if (!newton.step(fresh)) {
      if (fresh) return out;
      fresh = true;
      continue;
    }
    out.factorizations += fresh;
    double t = 1, next = newton.move(t);
    if (!fresh && !(next * kChordGain <= res)) {
      res = newton.move(0);
      fresh = true;
      continue;
    }
    ++out.iterations;
    // Backtracking on the residual norm: full Newton steps near the solution (quadratic
    // convergence), shorter ones where slivers make the wheel constraints far from linear. A
    // single-step solve (linear ABF) is the full step by definition.
    for (int halvings = 0; max_steps > 1 && !(next <= (1 - 1e-4 * t) * res) && halvings < 8; ++halvings)
      next = newton.move(t *= 0.5);
    fresh = !(next * kChordGain <= res);
    res = next;
    if (!std::isfinite(res)) return out;
  }
  out.residual = res;
  out.converged = res < tolerance;
  out.angles = newton.angles();
  return out;
}

AngleSolution abf_angles(const DiskChart& chart, uint32_t max_iterations) {
  // Optimal angles (ABF): the 3D angles, scaled at each interior vertex to sum 2 pi. Newton
  // starts from the 3D angles themselves, not from the targets: they satisfy the triangle and
  // wheel constraints exactly, while scaling a near-pi sliver angle can push it to pi and make
  // log sin (the wheel constraint) explode.
  std::vector<double> start = corner_angles(chart);
  for (double& a : start) a = std::clamp(a, kMinTarget, kPi - kMinTarget);
  std::vector<double> beta = start;
  std::vector<double> sum(chart.vertex_count(), 0.0);
  const auto& tri = chart.triangles();
  for (uint32_t k = 0; k < beta.size(); ++k) sum[tri[k / 3][k % 3]] += beta[k];
  for (uint32_t k = 0; k < beta.size(); ++k) {
    const uint32_t v = tri[k / 3][k % 3];
    if (!chart.on_boundary(v) && sum[v] > 0) beta[k] *= 2 * kPi / sum[v];
    beta[k] = std::clamp(beta[k], kMinTarget, kPi - kMinTarget);
  }
  const uint32_t steps = max_iterations ? max_iterations : kDefaultIterations;
  return solve_angle_system(chart, std::move(beta), std::move(start), steps, kTolerance, true);
}

// When Newton fails (singular step, non-finite values, residual above kAcceptable after the
// iteration budget), the UVs are rebuilt from the 3D angles themselves: they already satisfy
// the triangle constraints, so this is their projection onto them, and the least-squares
// reconstruction of them is LSCM's energy (same map as lscm() up to scale).
UV abf(const DiskChart& chart, uint32_t iterations) {
  const AngleSolution s = abf_angles(chart, iterations);
  if (!s.angles.empty() && s.residual < kAcceptable) {
    UV uv = uv_from_angles(chart, s.angles);
    if (!uv.empty()) return uv;
  }
  return uv_from_angles(chart, corner_angles(chart));
}

}  // namespace texforge::unwrap_impl
