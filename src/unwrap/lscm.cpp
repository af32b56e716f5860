// Least-squares conformal maps (Levy et al. 2002): minimize, over all triangles, the area-weighted
// squared violation of the Cauchy-Riemann equations grad v = rot90(grad u), with two boundary
// vertices pinned. Each triangle is laid out in its own orthonormal 2D frame with its surface
// orientation, so the minimizer keeps the chart's winding.
#include <algorithm>
#include <cmath>

#include <Eigen/OrderingMethods>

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
  // vertices are numbered in a fill-reducing order (AMD on the vertex graph) and their u and v
  // get 2j, 2j+1, so the matrix is built already ordered and the solver needs no permutation.
  std::vector<uint32_t> free_vertex;
  free_vertex.reserve(n);
  std::vector<int> number(n, -1);
  for (uint32_t v = 0; v < n; ++v)
    if (v != pa && v != pb) number[v] = int(free_vertex.size()), free_vertex.push_back(v);
  const uint32_t nv_free = uint32_t(free_vertex.size());
  const int nfree = int(2 * nv_free);
  const auto& vfo = chart.vertex_face_offsets();
  const auto& vf = chart.vertex_faces();
  std::vector<uint32_t> ring;
  auto neighbours = [&](uint32_t v) {  // free vertices sharing a face with v (v too), by number
    ring.clear();
    for (uint32_t i = vfo[v]; i < vfo[v + 1]; ++i)
      for (uint32_t w : chart.triangles()[vf[i]])
        if (number[w] >= 0) ring.push_back(uint32_t(number[w]));
    std::sort(ring.begin(), ring.end());
    ring.erase(std::unique(ring.begin(), ring.end()), ring.end());
  };
  // Free vertex j's neighbours (sorted) in nb[nb_offset[j], nb_offset[j+1]).
  std::vector<uint32_t> nb_offset(nv_free + 1, 0), nb;
  nb.reserve(7 * size_t(nv_free));
  auto build_lists = [&] {
    nb.clear();
    for (uint32_t j = 0; j < nv_free; ++j) {
      neighbours(free_vertex[j]);
      nb.insert(nb.end(), ring.begin(), ring.end());
      nb_offset[j + 1] = uint32_t(nb.size());
    }
  };
  build_lists();
  if (nv_free > 1) {
    SparseMatrix graph(nv_free, nv_free);
    graph.resizeNonZeros(Eigen::Index(nb.size()));
    for (uint32_t j = 0; j <= nv_free; ++j) graph.outerIndexPtr()[j] = int(nb_offset[j]);
    for (size_t i = 0; i < nb.size(); ++i) graph.innerIndexPtr()[i] = int(nb[i]), graph.valuePtr()[i] = 1.0;
    Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> order;  // new position -> old
    Eigen::AMDOrdering<int>()(graph, order);
    std::vector<uint32_t> reordered(nv_free);
    for (uint32_t j = 0; j < nv_free; ++j) reordered[j] = free_vertex[uint32_t(order.indices()[j])];
    free_vertex = std::move(reordered);
    for (uint32_t j = 0; j < nv_free; ++j) number[free_vertex[j]] = int(j);
    build_lists();
  }
  std::vector<int> free_index(2 * size_t(n), -1);
  for (uint32_t j = 0; j < nv_free; ++j) {
    free_index[free_vertex[j]] = int(2 * j);
    free_index[n + free_vertex[j]] = int(2 * j + 1);
  }
  double pinned[4] = {0, 0, d, 0};  // u_a, v_a, u_b, v_b
  auto pin_value = [&](uint32_t var) {
    const uint32_t v = var % n;
    const bool is_v = var >= n;
    return v == pa ? pinned[is_v ? 1 : 0] : pinned[is_v ? 3 : 2];
  };

  // The matrix is assembled straight into compressed columns (no triplet list: 36 triplets per
  // face were the largest buffer of a big chart's solve). Free vertex j owns columns 2j, 2j+1;
  // both hold rows 2m, 2m+1 for every free vertex m sharing a face with it (m = j included), in
  // increasing m, so every column is sorted.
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
  // Index of free vertex m in the neighbour list of free vertex k.
  auto neighbour_index = [&](uint32_t m, uint32_t k) {
    const uint32_t* first = nb.data() + nb_offset[k];
    return uint32_t(std::lower_bound(first, first + (nb_offset[k + 1] - nb_offset[k]), m) - first);
  };
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(nfree, 1);
  for (uint32_t f = 0; f < chart.face_count(); ++f) {
    double g[3][2], area;
    if (!triangle_gradients(chart, f, g, area)) continue;
    const Tri& t = chart.triangles()[f];
    // Rows: r_x = sum v_k gx_k + u_k gy_k ; r_y = sum v_k gy_k - u_k gx_k. Local variables:
    // u of corner k is k, v of corner k is 3 + k.
    uint32_t var[6];
    double row[2][6];
    for (int k = 0; k < 3; ++k) {
      var[k] = t[k];
      var[3 + k] = n + t[k];
      row[0][k] = g[k][1], row[0][3 + k] = g[k][0];
      row[1][k] = -g[k][0], row[1][3 + k] = g[k][1];
    }
    double h[6][6];
    for (int i = 0; i < 6; ++i)
      for (int j = 0; j < 6; ++j) h[i][j] = area * (row[0][i] * row[0][j] + row[1][i] * row[1][j]);
    for (int l = 0; l < 3; ++l) {  // column vertex
      if (free_index[t[l]] < 0) continue;
      const uint32_t kl = uint32_t(free_index[t[l]] / 2);
      const uint32_t d = nb_offset[kl + 1] - nb_offset[kl];
      const uint32_t base = 4 * nb_offset[kl];
      for (int k = 0; k < 3; ++k) {  // row vertex
        if (free_index[t[k]] < 0) continue;
        const uint32_t at = base + 2 * neighbour_index(uint32_t(free_index[t[k]] / 2), kl);
        value[at] += h[k][l];
        value[at + 1] += h[3 + k][l];
        value[at + 2 * d] += h[k][3 + l];
        value[at + 2 * d + 1] += h[3 + k][3 + l];
      }
    }
    for (int i = 0; i < 6; ++i) {
      const int fi = free_index[var[i]];
      if (fi < 0) continue;
      for (int j = 0; j < 6; ++j)
        if (free_index[var[j]] < 0) rhs(fi, 0) -= h[i][j] * pin_value(var[j]);
    }
  }
  Eigen::MatrixXd x;
  if (!solve_spd_ordered(A, rhs, x)) return {};
  UV uv(n);
  for (uint32_t i = 0; i < 2 * n; ++i) {
    const double value = free_index[i] >= 0 ? x(free_index[i], 0) : pin_value(i);
    uv[i % n][i >= n ? 1 : 0] = value;
  }
  return uv;
}

}  // namespace texforge::unwrap_impl
