// As-rigid-as-possible parameterization (Liu, Zhang, Xu, Gotsman and Gortler 2008): alternate a
// local step, the rotation closest to each triangle's current Jacobian, and a global step, the
// cotangent-weighted Poisson solve that fits the triangles to those rotations. The global matrix
// (cotangent Laplacian, one vertex pinned) is the same every iteration, so it is factored once.
// Starts from LSCM; rotations (never reflections) keep the chart's orientation.
#include <cmath>

#include "unwrap/flatten_util.hpp"
#include "unwrap/sparse.hpp"

namespace texforge::unwrap_impl {
namespace {

constexpr uint32_t kDefaultIterations = 10;

// Each triangle's isometric layout and the cotangents of its corners (computed from the layout, so
// they are exact and finite for every non-degenerate triangle); degenerate triangles are skipped.
struct ArapFace {
  Vec2d q[3];
  double cot[3];
  bool valid = false;
};

std::vector<ArapFace> arap_faces(const DiskChart& chart) {
  std::vector<ArapFace> faces(chart.face_count());
  for (uint32_t f = 0; f < chart.face_count(); ++f) {
    ArapFace& a = faces[f];
    if (!triangle_layout(chart, f, a.q)) continue;
    a.valid = true;
    for (int c = 0; c < 3; ++c) {
      const Vec2d e1 = a.q[(c + 1) % 3] - a.q[c], e2 = a.q[(c + 2) % 3] - a.q[c];
      a.cot[c] = (e1.x * e2.x + e1.y * e2.y) / cross(e1, e2);
      a.valid = a.valid && std::isfinite(a.cot[c]);
    }
  }
  return faces;
}

// The rotation angle maximizing tr(R^T S) for the 2x2 cross-covariance S: the rotation part of S's
// polar decomposition, a proper rotation even when det S < 0.
double best_rotation(const ArapFace& a, const Tri& t, const UV& uv) {
  double s00 = 0, s01 = 0, s10 = 0, s11 = 0;
  for (int c = 0; c < 3; ++c) {
    const int i = (c + 1) % 3, j = (c + 2) % 3;  // the edge opposite corner c
    const Vec2d du = uv[t[i]] - uv[t[j]], dx = a.q[i] - a.q[j];
    s00 += a.cot[c] * du.x * dx.x, s01 += a.cot[c] * du.x * dx.y;
    s10 += a.cot[c] * du.y * dx.x, s11 += a.cot[c] * du.y * dx.y;
  }
  return std::atan2(s10 - s01, s00 + s11);
}

}  // namespace

UV arap(const DiskChart& chart, uint32_t iterations) {
  if (iterations == 0) iterations = kDefaultIterations;
  UV uv = lscm(chart);
  if (uv.empty()) return {};
  const uint32_t n = chart.vertex_count();
  const std::vector<ArapFace> faces = arap_faces(chart);
  const auto& tris = chart.triangles();
  // Global matrix: cotangent Laplacian over the free vertices (all but `pin`, held where LSCM put it).
  const uint32_t pin = chart.boundary()[0];
  auto index = [&](uint32_t v) { return v < pin ? int(v) : (v == pin ? -1 : int(v) - 1); };
  std::vector<Eigen::Triplet<double>> trip;
  for (uint32_t f = 0; f < chart.face_count(); ++f) {
    if (!faces[f].valid) continue;
    for (int c = 0; c < 3; ++c) {
      const int a = index(tris[f][(c + 1) % 3]), b = index(tris[f][(c + 2) % 3]);
      const double w = faces[f].cot[c];
      if (a >= 0) trip.emplace_back(a, a, w);
      if (b >= 0) trip.emplace_back(b, b, w);
      if (a >= 0 && b >= 0) trip.emplace_back(a, b, -w), trip.emplace_back(b, a, -w);
    }
  }
  SparseMatrix L(n - 1, n - 1);
  L.setFromTriplets(trip.begin(), trip.end());
  SpdFactorization solver;
  if (!solver.compute(L)) return {};

  Eigen::MatrixXd rhs(n - 1, 2), x;
  for (uint32_t it = 0; it < iterations; ++it) {
    rhs.setZero();
    for (uint32_t f = 0; f < chart.face_count(); ++f) {
      const ArapFace& a = faces[f];
      if (!a.valid) continue;
      const double th = best_rotation(a, tris[f], uv), cs = std::cos(th), sn = std::sin(th);
      for (int c = 0; c < 3; ++c) {
        const int i = (c + 1) % 3, j = (c + 2) % 3;
        const Vec2d dx = a.q[i] - a.q[j];
        const Vec2d r{a.cot[c] * (cs * dx.x - sn * dx.y), a.cot[c] * (sn * dx.x + cs * dx.y)};
        // Row a gets +w R dx, row b gets -w R dx; a pinned neighbour moves its term to the right.
        const uint32_t va = tris[f][i], vb = tris[f][j];
        const int ia = index(va), ib = index(vb);
        if (ia >= 0) rhs(ia, 0) += r.x, rhs(ia, 1) += r.y;
        if (ib >= 0) rhs(ib, 0) -= r.x, rhs(ib, 1) -= r.y;
        if (ia >= 0 && ib < 0) rhs(ia, 0) += a.cot[c] * uv[vb].x, rhs(ia, 1) += a.cot[c] * uv[vb].y;
        if (ib >= 0 && ia < 0) rhs(ib, 0) += a.cot[c] * uv[va].x, rhs(ib, 1) += a.cot[c] * uv[va].y;
      }
    }
    if (!solver.solve(rhs, x)) return {};
    for (uint32_t v = 0; v < n; ++v)
      if (index(v) >= 0) uv[v] = {x(index(v), 0), x(index(v), 1)};
  }
  return is_finite_uv(chart, uv) ? uv : UV{};
}

}  // namespace texforge::unwrap_impl
