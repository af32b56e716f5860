// Scalable locally injective maps (Rabinovich, Poranne, Panozzo and Sorkine-Hornung 2017): minimize
// the symmetric Dirichlet energy sum_t A_t (|J_t|^2 + |J_t^-1|^2) with a free boundary. Each
// iteration solves the reweighted proxy sum_t A_t |W_t (J_t - R_t)|^2 (R_t the closest rotation,
// W_t from the energy's singular-value derivatives), then searches along the step to the proxy's
// minimizer, never past the first time any triangle would collapse (Smith and Schaefer 2015), with
// backtracking until the true energy falls and the exact orientation test finds no flip. Started
// flip-free, every iterate is flip-free.
#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/LU>
#include <Eigen/SVD>

#include "unwrap/flatten_util.hpp"
#include "unwrap/predicates.hpp"
#include "unwrap/sparse.hpp"

namespace texforge::unwrap_impl {
namespace {

constexpr uint32_t kDefaultIterations = 20;

// Barycentric gradients and area of each triangle in its local frame; degenerate triangles carry
// no energy (they are still kept from flipping).
struct SlimFace {
  double g[3][2];
  double area = 0;
  bool valid = false;
};

std::vector<SlimFace> slim_faces(const DiskChart& chart) {
  std::vector<SlimFace> faces(chart.face_count());
  for (uint32_t f = 0; f < chart.face_count(); ++f) faces[f].valid = triangle_gradients(chart, f, faces[f].g, faces[f].area);
  return faces;
}

// Jacobian of the map local frame -> UV: row 0 grad u, row 1 grad v.
Eigen::Matrix2d jacobian(const SlimFace& s, const Tri& t, const UV& uv) {
  Eigen::Matrix2d j = Eigen::Matrix2d::Zero();
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 2; ++k) j(0, k) += uv[t[i]].x * s.g[i][k], j(1, k) += uv[t[i]].y * s.g[i][k];
  return j;
}

// Symmetric Dirichlet energy; +inf when a triangle is flipped or collapsed.
double energy(const DiskChart& chart, const std::vector<SlimFace>& faces, const UV& uv) {
  double e = 0;
  for (uint32_t f = 0; f < chart.face_count(); ++f) {
    if (!faces[f].valid) continue;
    const Eigen::Matrix2d j = jacobian(faces[f], chart.triangles()[f], uv);
    const double det = j.determinant(), fro = j.squaredNorm();
    if (!(det > 0)) return std::numeric_limits<double>::infinity();
    e += faces[f].area * (fro + fro / (det * det));
  }
  return e;
}

// Smallest t > 0 where triangle (a + t da, b + t db, c + t dc) has zero area, or +inf.
double collapse_time(Vec2d a, Vec2d b, Vec2d c, Vec2d da, Vec2d db, Vec2d dc) {
  const Vec2d e1 = b - a, e2 = c - a, d1 = db - da, d2 = dc - da;
  const double q2 = cross(d1, d2), q1 = cross(e1, d2) + cross(d1, e2), q0 = cross(e1, e2);
  const double inf = std::numeric_limits<double>::infinity();
  double best = inf;
  auto take = [&](double r) {
    if (r > 0 && r < best) best = r;
  };
  if (q2 == 0) {
    if (q1 != 0) take(-q0 / q1);
    return best;
  }
  const double disc = q1 * q1 - 4 * q2 * q0;
  if (disc < 0) return inf;
  // Numerically stable roots of q2 t^2 + q1 t + q0.
  const double q = -0.5 * (q1 + std::copysign(std::sqrt(disc), q1));
  take(q / q2);
  if (q != 0) take(q0 / q);
  return best;
}

double max_step(const DiskChart& chart, const UV& uv, const UV& d) {
  double t = std::numeric_limits<double>::infinity();
  for (const Tri& tr : chart.triangles())
    t = std::min(t, collapse_time(uv[tr[0]], uv[tr[1]], uv[tr[2]], d[tr[0]], d[tr[1]], d[tr[2]]));
  return t;
}

// The proxy's minimizer: per triangle the closest rotation R = U V^T of J = U S V^T (both U and V
// proper rotations) and W = U diag(w) U^T with w^2 = (1 + s)(1 + s^2) / s^3, the ratio of the
// symmetric Dirichlet derivative 2 s - 2 s^-3 to the proxy's 2 (s - 1). One vertex is held; a small
// proximal term keeps vertices of degenerate triangles in place. Empty when the solve fails.
UV proxy_minimizer(const DiskChart& chart, const std::vector<SlimFace>& faces, const UV& uv) {
  const uint32_t n = chart.vertex_count(), pin = chart.boundary()[0];
  auto var = [&](uint32_t v, int c) { const int k = v < pin ? int(v) : int(v) - 1; return v == pin ? -1 : 2 * k + c; };
  const int nfree = 2 * int(n - 1);
  std::vector<Eigen::Triplet<double>> trip;
  std::vector<double> rhs;
  int row = 0;
  double total_area = 0;
  for (uint32_t f = 0; f < chart.face_count(); ++f) {
    const SlimFace& s = faces[f];
    if (!s.valid) continue;
    const Tri& t = chart.triangles()[f];
    const Eigen::JacobiSVD<Eigen::Matrix2d> svd(jacobian(s, t, uv), Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix2d U = svd.matrixU(), V = svd.matrixV();
    Eigen::Vector2d sv = svd.singularValues();
    if (U.determinant() < 0) U.col(1) *= -1, sv(1) *= -1;
    if (V.determinant() < 0) V.col(1) *= -1, sv(1) *= -1;
    Eigen::Vector2d w;
    for (int k = 0; k < 2; ++k) {
      const double x = std::max(sv(k), 1e-8);
      w(k) = std::sqrt((1 + x) * (1 + x * x) / (x * x * x));
    }
    const Eigen::Matrix2d W = U * w.asDiagonal() * U.transpose(), WR = W * U * V.transpose();
    const double sq = std::sqrt(s.area);
    total_area += s.area;
    // Rows (a, k): sum_i g_i[k] (W_a0 u_i + W_a1 v_i) = (W R)_ak, weighted by sqrt(area).
    for (int a = 0; a < 2; ++a)
      for (int k = 0; k < 2; ++k, ++row) {
        double b = sq * WR(a, k);
        for (int i = 0; i < 3; ++i)
          for (int c = 0; c < 2; ++c) {
            const double coef = sq * s.g[i][k] * W(a, c);
            const int col = var(t[i], c);
            if (col >= 0)
              trip.emplace_back(row, col, coef);
            else
              b -= coef * uv[t[i]][c];
          }
        rhs.push_back(b);
      }
  }
  SparseMatrix A(row, nfree);
  A.setFromTriplets(trip.begin(), trip.end());
  const Eigen::Map<const Eigen::VectorXd> bvec(rhs.data(), Eigen::Index(rhs.size()));
  const SparseMatrix At = A.transpose();
  SparseMatrix N = At * A;
  Eigen::MatrixXd b = At * bvec;
  const double prox = 1e-9 * std::max(total_area, 1e-300) / std::max(1u, chart.face_count());
  for (uint32_t v = 0; v < n; ++v)
    for (int c = 0; c < 2; ++c)
      if (const int col = var(v, c); col >= 0) b(col, 0) += prox * uv[v][c];
  SparseMatrix P(nfree, nfree);
  P.setIdentity();
  N += prox * P;
  Eigen::MatrixXd x;
  if (!solve_spd(N, b, x)) return {};
  UV out = uv;
  for (uint32_t v = 0; v < n; ++v)
    if (v != pin) out[v] = {x(var(v, 0), 0), x(var(v, 1), 0)};
  return out;
}

bool flip_free(const DiskChart& chart, const UV& uv) { return is_finite_uv(chart, uv) && count_flipped(chart, uv) == 0; }

}  // namespace

UV slim(const DiskChart& chart, uint32_t iterations, const UV* start) {
  if (iterations == 0) iterations = kDefaultIterations;
  UV uv = start && flip_free(chart, *start) ? *start : fixed_boundary(chart, BoundaryWeights::uniform);
  // A start with flips (Tutte in floating point on a degenerate chart) cannot be repaired by a
  // flip-preventing line search: return it as it is, unwrap() sees the flips.
  if (uv.empty() || !flip_free(chart, uv)) return uv;
  const std::vector<SlimFace> faces = slim_faces(chart);
  double e = energy(chart, faces, uv);
  const uint32_t n = chart.vertex_count();
  UV d(n), candidate(n);
  for (uint32_t it = 0; it < iterations && std::isfinite(e); ++it) {
    const UV target = proxy_minimizer(chart, faces, uv);
    if (target.empty()) break;
    for (uint32_t v = 0; v < n; ++v) d[v] = target[v] - uv[v];
    double t = std::min(1.0, 0.8 * max_step(chart, uv, d));
    double next = e;
    for (int halving = 0; halving < 40 && next == e; ++halving, t *= 0.5) {
      for (uint32_t v = 0; v < n; ++v) candidate[v] = uv[v] + d[v] * t;
      if (!flip_free(chart, candidate)) continue;
      if (const double ec = energy(chart, faces, candidate); ec < e) next = ec, uv.swap(candidate);
    }
    // No descent left, or too little to matter.
    if (!(next < e * (1 - 1e-12))) break;
    e = next;
  }
  return uv;
}

}  // namespace texforge::unwrap_impl
