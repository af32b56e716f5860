// Least-squares conformal maps (Levy et al. 2002): minimize, over all triangles, the area-weighted
// squared violation of the Cauchy-Riemann equations grad v = rot90(grad u), with two boundary
// vertices pinned. Each triangle is laid out in its own orthonormal 2D frame with its surface
// orientation, so the minimizer keeps the chart's winding.
#include <algorithm>
#include <cmath>

#include "unwrap/flatten.hpp"
#include "unwrap/flatten_util.hpp"
#include "unwrap/sparse.hpp"

namespace texforge::unwrap_impl {

UV lscm(const DiskChart& chart) {
  const uint32_t n = chart.vertex_count();
  // Not a structured binding: pin_value captures pa (clang 14 cannot capture bindings).
  const std::pair<uint32_t, uint32_t> pins = far_boundary_pair(chart);
  const uint32_t pa = pins.first, pb = pins.second;
  if (pa == pb) return {};
  const double d = length(chart.positions()[pb] - chart.positions()[pa]);
  // Variables: u_i -> i, v_i -> n + i; pinned ones are moved to the right-hand side. The free
  // ones are numbered in pairs (u and v of a vertex at 2k, 2k+1) for the paired ordering.
  std::vector<int> free_index(2 * size_t(n), -1);
  int nfree = 0;
  for (uint32_t v = 0; v < n; ++v) {
    if (v == pa || v == pb) continue;
    free_index[v] = nfree++;
    free_index[n + v] = nfree++;
  }
  double pinned[4] = {0, 0, d, 0};  // u_a, v_a, u_b, v_b
  auto pin_value = [&](uint32_t var) {
    const uint32_t v = var % n;
    const bool is_v = var >= n;
    return v == pa ? pinned[is_v ? 1 : 0] : pinned[is_v ? 3 : 2];
  };

  std::vector<Eigen::Triplet<double>> trip;
  trip.reserve(size_t(chart.face_count()) * 36);
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(nfree, 1);
  for (uint32_t f = 0; f < chart.face_count(); ++f) {
    double g[3][2], area;
    if (!triangle_gradients(chart, f, g, area)) continue;
    const Tri& t = chart.triangles()[f];
    // Rows: r_x = sum v_k gx_k + u_k gy_k ; r_y = sum v_k gy_k - u_k gx_k.
    uint32_t var[6];
    double row[2][6];
    for (int k = 0; k < 3; ++k) {
      var[k] = t[k];
      var[3 + k] = n + t[k];
      row[0][k] = g[k][1], row[0][3 + k] = g[k][0];
      row[1][k] = -g[k][0], row[1][3 + k] = g[k][1];
    }
    for (int i = 0; i < 6; ++i) {
      const int fi = free_index[var[i]];
      if (fi < 0) continue;
      for (int j = 0; j < 6; ++j) {
        const double h = area * (row[0][i] * row[0][j] + row[1][i] * row[1][j]);
        const int fj = free_index[var[j]];
        if (fj >= 0)
          trip.emplace_back(fi, fj, h);
        else
          rhs(fi, 0) -= h * pin_value(var[j]);
      }
    }
  }
  SparseMatrix A(nfree, nfree);
  A.setFromTriplets(trip.begin(), trip.end());
  Eigen::MatrixXd x;
  if (!solve_spd(A, rhs, x, /*pairs=*/true)) return {};
  UV uv(n);
  for (uint32_t i = 0; i < 2 * n; ++i) {
    const double value = free_index[i] >= 0 ? x(free_index[i], 0) : pin_value(i);
    uv[i % n][i >= n ? 1 : 0] = value;
  }
  return uv;
}

}  // namespace texforge::unwrap_impl
