// Desbrun, Meyer and Alliez 2002, "Intrinsic parameterizations of surface meshes": the discrete
// conformal map (DCP) minimizes the cotangent Dirichlet energy minus the UV area with a free
// (natural) boundary and two pinned vertices. Dirichlet minus area is exactly the LSCM energy, so
// with the same pins DCP and LSCM have the same minimizer; they differ only in how the matrix is
// assembled (edge cotangents + boundary area terms here, per-triangle Cauchy-Riemann rows there).
//
// The discrete authalic map (Chi energy) alone is ill-posed with a free boundary: with two pins and
// no coupling between u and v, the minimizer collapses onto the line through the pins (v = 0). So
// authalic() solves Desbrun's combined system lambda * conformal + mu * authalic, lambda = 1 and mu
// small (kAuthalicWeight = 0.1, made scale-free by the mean squared edge length), with the same
// pins. The Chi rows are applied at interior vertices only: at a free boundary vertex they do not
// vanish even for a flat chart (they pull the boundary inward; applied there, the cap test chart
// collapsed to L2 stretch 6), while conformal + interior Chi keeps a flat chart exactly. Measured
// on the test cap, the Chi term does not lower area distortion below LSCM's (it rises with mu).
#include <cmath>

#include <Eigen/SparseLU>

#include "unwrap/flatten_util.hpp"
#include "unwrap/sparse.hpp"

namespace texforge::unwrap_impl {
namespace {

using Triplets = std::vector<Eigen::Triplet<double>>;

// Relative weight of the authalic term against the conformal one (see the file comment).
constexpr double kAuthalicWeight = 0.1;

// The pins of lscm(): far_boundary_pair() at (0,0) and (d,0), d their 3D distance.
struct Pins {
  uint32_t a = 0, b = 0;
  double d = 0;
};

Pins choose_pins(const DiskChart& chart) {
  const auto [a, b] = far_boundary_pair(chart);
  return {a, b, length(chart.positions()[b] - chart.positions()[a])};
}

// Conformal operator on x = (u_0..u_{n-1}, v_0..v_{n-1}): x^T Q x = (Dirichlet - area) * 2, the
// cotangent Laplacian on u and on v minus the boundary's shoelace area form (symmetric).
Triplets conformal_operator(const DiskChart& chart) {
  const uint32_t n = chart.vertex_count();
  Triplets q;
  for (const EdgeWeight& e : cotangent_weights(chart)) {
    for (uint32_t off : {0u, n}) {
      q.emplace_back(off + e.i, off + e.i, e.w);
      q.emplace_back(off + e.i, off + e.j, -e.w);
    }
  }
  // 2 A = sum over boundary edges k -> l of (u_k v_l - u_l v_k), the boundary counter-clockwise.
  const auto& b = chart.boundary();
  for (size_t s = 0; s < b.size(); ++s) {
    const uint32_t k = b[s], l = b[(s + 1) % b.size()];
    q.emplace_back(k, n + l, -0.5), q.emplace_back(n + l, k, -0.5);
    q.emplace_back(l, n + k, 0.5), q.emplace_back(n + k, l, 0.5);
  }
  return q;
}

// Desbrun's authalic (Chi) operator, rows sum_j w_ij (x_i - x_j) on u and on v, with
// w_ij = (cot gamma_ij + cot delta_ij) / |p_i - p_j|^2, gamma and delta the angles at p_j of the
// two faces on edge ij. Not symmetric. Scaled by `scale`.
Triplets authalic_operator(const DiskChart& chart, double scale) {
  const uint32_t n = chart.vertex_count();
  const auto& p = chart.positions();
  const std::vector<double> cot = corner_cotangents(chart);
  Triplets q;
  for (uint32_t f = 0; f < chart.face_count(); ++f) {
    const Tri& t = chart.triangles()[f];
    for (int ci = 0; ci < 3; ++ci) {
      for (int dj : {1, 2}) {
        const int cj = (ci + dj) % 3;
        const uint32_t i = t[ci], j = t[cj];
        if (chart.on_boundary(i)) continue;
        const Vec3d e = p[i] - p[j];
        const double l2 = dot(e, e);
        if (!(l2 > 0)) continue;
        const double w = scale * cot[3 * size_t(f) + cj] / l2;
        for (uint32_t off : {0u, n}) {
          q.emplace_back(off + i, off + i, w);
          q.emplace_back(off + i, off + j, -w);
        }
      }
    }
  }
  return q;
}

// Solves Q x = 0 on the free variables (all but the pins' u and v), pins on the right-hand side.
UV solve_pinned(const DiskChart& chart, const Triplets& q, const Pins& pins, bool symmetric) {
  const uint32_t n = chart.vertex_count();
  std::vector<int> free_index(2 * size_t(n), -1);
  int nfree = 0;
  for (uint32_t i = 0; i < 2 * n; ++i)
    if (i % n != pins.a && i % n != pins.b) free_index[i] = nfree++;
  auto pin_value = [&](uint32_t var) { return (var % n == pins.b && var < n) ? pins.d : 0.0; };
  Triplets a;
  a.reserve(q.size());
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(nfree, 1);
  for (const auto& t : q) {
    const int r = free_index[t.row()], c = free_index[t.col()];
    if (r < 0) continue;
    if (c >= 0)
      a.emplace_back(r, c, t.value());
    else
      rhs(r, 0) -= t.value() * pin_value(uint32_t(t.col()));
  }
  SparseMatrix A(nfree, nfree);
  A.setFromTriplets(a.begin(), a.end());
  Eigen::MatrixXd x;
  if (symmetric) {
    if (!solve_spd(A, rhs, x)) return {};
  } else {
    A.makeCompressed();
    Eigen::SparseLU<SparseMatrix> lu(A);
    if (lu.info() != Eigen::Success) return {};
    x = lu.solve(rhs);
    if (lu.info() != Eigen::Success || !x.allFinite()) return {};
  }
  UV uv(n);
  for (uint32_t i = 0; i < 2 * n; ++i) uv[i % n][i >= n ? 1 : 0] = free_index[i] >= 0 ? x(free_index[i], 0) : pin_value(i);
  return is_finite_uv(chart, uv) ? uv : UV{};
}

double mean_squared_edge_length(const DiskChart& chart) {
  const auto& p = chart.positions();
  double sum = 0;
  for (const Tri& t : chart.triangles())
    for (int c = 0; c < 3; ++c) {
      const Vec3d e = p[t[(c + 1) % 3]] - p[t[c]];
      sum += dot(e, e);
    }
  return chart.face_count() ? sum / (3.0 * chart.face_count()) : 0;
}

}  // namespace

UV dcp(const DiskChart& chart) {
  const Pins pins = choose_pins(chart);
  if (pins.a == pins.b || !(pins.d > 0)) return {};
  return solve_pinned(chart, conformal_operator(chart), pins, true);
}

UV authalic(const DiskChart& chart) {
  const Pins pins = choose_pins(chart);
  if (pins.a == pins.b || !(pins.d > 0)) return {};
  Triplets q = conformal_operator(chart);
  const Triplets chi = authalic_operator(chart, kAuthalicWeight * mean_squared_edge_length(chart));
  q.insert(q.end(), chi.begin(), chi.end());
  return solve_pinned(chart, q, pins, false);
}

}  // namespace texforge::unwrap_impl
