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

  // The matrix is assembled straight into compressed columns (no triplet list: 36 triplets per
  // face were the largest buffer of a big chart's solve). Free vertex k owns columns 2k, 2k+1;
  // both hold rows 2m, 2m+1 for every free vertex m sharing a face with it (m = k included), in
  // increasing m, so every column is sorted.
  const uint32_t nv_free = uint32_t(nfree / 2);
  std::vector<uint32_t> nb_offset(nv_free + 1, 0), nb;
  nb.reserve(7 * size_t(nv_free));
  {
    const auto& vfo = chart.vertex_face_offsets();
    const auto& vf = chart.vertex_faces();
    std::vector<uint32_t> ring;
    for (uint32_t v = 0, k = 0; v < n; ++v) {
      if (free_index[v] < 0) continue;
      ring.clear();
      for (uint32_t i = vfo[v]; i < vfo[v + 1]; ++i)
        for (uint32_t w : chart.triangles()[vf[i]])
          if (free_index[w] >= 0) ring.push_back(uint32_t(free_index[w] / 2));
      std::sort(ring.begin(), ring.end());
      ring.erase(std::unique(ring.begin(), ring.end()), ring.end());
      nb.insert(nb.end(), ring.begin(), ring.end());
      nb_offset[++k] = uint32_t(nb.size());
    }
  }
  SparseMatrix A(nfree, nfree);
  A.resizeNonZeros(Eigen::Index(4 * nb.size()));
  int* outer = A.outerIndexPtr();
  int* inner = A.innerIndexPtr();
  double* value = A.valuePtr();
  for (uint32_t k = 0; k < nv_free; ++k) {
    const uint32_t d = nb_offset[k + 1] - nb_offset[k];
    for (int b = 0; b < 2; ++b) {
      const uint32_t col_start = 4 * nb_offset[k] + uint32_t(b) * 2 * d;
      outer[2 * k + b] = int(col_start);
      for (uint32_t i = 0; i < d; ++i) {
        inner[col_start + 2 * i] = int(2 * nb[nb_offset[k] + i]);
        inner[col_start + 2 * i + 1] = int(2 * nb[nb_offset[k] + i] + 1);
        value[col_start + 2 * i] = value[col_start + 2 * i + 1] = 0;
      }
    }
  }
  outer[nfree] = int(4 * nb.size());
  // Position of row var (vertex m, component a) in column var (vertex k, component b).
  auto slot = [&](uint32_t m, int a, uint32_t k, int b) {
    const uint32_t d = nb_offset[k + 1] - nb_offset[k];
    const uint32_t* first = nb.data() + nb_offset[k];
    const uint32_t i = uint32_t(std::lower_bound(first, first + d, m) - first);
    return 4 * nb_offset[k] + uint32_t(b) * 2 * d + 2 * i + uint32_t(a);
  };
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
          value[slot(uint32_t(fi / 2), fi & 1, uint32_t(fj / 2), fj & 1)] += h;
        else
          rhs(fi, 0) -= h * pin_value(var[j]);
      }
    }
  }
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
