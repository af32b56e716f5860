// UVs from corner angles, the reconstruction step of ABF++ (Sheffer et al. 2005), posed as LSCM
// with prescribed triangle shapes: each face gets a reference triangle with its given angles
// (edge ratios from the sine law, laid out counter-clockwise), and the map minimizes the summed
// squared violation of the Cauchy-Riemann equations against those references, two boundary
// vertices pinned. Angles that close into a flat disk are reproduced exactly (zero residual);
// the result is scaled so the UV area equals the 3D area.
#include <cmath>

#include "unwrap/flatten.hpp"
#include "unwrap/sparse.hpp"

namespace texforge::unwrap_impl {
namespace {

// Two boundary vertices far apart in 3D: the boundary vertex farthest from an arbitrary one,
// then the one farthest from that (as LSCM pins them).
std::pair<uint32_t, uint32_t> far_boundary_pair(const DiskChart& chart) {
  const auto& p = chart.positions();
  const auto& b = chart.boundary();
  auto farthest = [&](uint32_t from) {
    uint32_t best = b[0];
    double bd = -1;
    for (uint32_t v : b) {
      const Vec3d d = p[v] - p[from];
      const double dd = dot(d, d);
      if (dd > bd) bd = dd, best = v;
    }
    return best;
  };
  const uint32_t a = farthest(b[0]);
  return {a, farthest(a)};
}

// Gradients of the barycentric functions of the reference triangle with angles a[0..2], edge
// 0->1 of length `l` (the energy does not depend on it; it only keeps numbers near mesh units),
// and the reference area. False when the angles give no proper triangle.
bool reference_gradients(const double* a, double l, double g[3][2], double& area) {
  const double s1 = std::sin(a[1]), s2 = std::sin(a[2]);
  if (!(s1 > 0) || !(s2 > 0) || !(l > 0)) return false;
  const double e2 = l * s1 / s2;  // |0->2| / |0->1| = sin a1 / sin a2
  const double q[3][2] = {{0, 0}, {l, 0}, {e2 * std::cos(a[0]), e2 * std::sin(a[0])}};
  const double twice_area = l * q[2][1];
  if (!(twice_area > 0) || !std::isfinite(twice_area)) return false;
  for (int k = 0; k < 3; ++k) {
    const double* p = q[(k + 1) % 3];
    const double* r = q[(k + 2) % 3];
    g[k][0] = -(r[1] - p[1]) / twice_area;
    g[k][1] = (r[0] - p[0]) / twice_area;
  }
  area = 0.5 * twice_area;
  return true;
}

}  // namespace

UV uv_from_angles(const DiskChart& chart, const std::vector<double>& angles) {
  const uint32_t n = chart.vertex_count(), nf = chart.face_count();
  if (angles.size() != 3 * size_t(nf) || chart.boundary().empty()) return {};
  // Not a structured binding: the lambda below captures pb (clang 14 cannot capture bindings).
  const std::pair<uint32_t, uint32_t> pins = far_boundary_pair(chart);
  const uint32_t pa = pins.first, pb = pins.second;
  if (pa == pb) return {};
  const auto& pos = chart.positions();
  const double d = length(pos[pb] - pos[pa]);
  // Variables: u_i -> i, v_i -> n + i; the pinned ones move to the right-hand side.
  std::vector<int> free_index(2 * size_t(n), -1);
  int nfree = 0;
  for (uint32_t i = 0; i < 2 * n; ++i)
    if (i % n != pa && i % n != pb) free_index[i] = nfree++;
  auto pin_value = [&](uint32_t var) { return var % n == pb && var < n ? d : 0.0; };  // a=(0,0), b=(d,0)

  std::vector<Eigen::Triplet<double>> trip;
  trip.reserve(size_t(nf) * 36);
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(nfree, 1);
  for (uint32_t f = 0; f < nf; ++f) {
    const Tri& t = chart.triangles()[f];
    double g[3][2], area;
    if (!reference_gradients(&angles[3 * size_t(f)], length(pos[t[1]] - pos[t[0]]), g, area)) continue;
    // Residuals of grad v = rot90(grad u): r_x = sum v_k gx_k + u_k gy_k, r_y = sum v_k gy_k - u_k gx_k.
    uint32_t var[6];
    double row[2][6];
    for (int k = 0; k < 3; ++k) {
      var[k] = t[k], var[3 + k] = n + t[k];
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
  if (!solve_spd(A, rhs, x)) return {};
  UV uv(n);
  for (uint32_t i = 0; i < 2 * n; ++i)
    uv[i % n][i >= n ? 1 : 0] = free_index[i] >= 0 ? x(free_index[i], 0) : pin_value(i);

  // Scale about the first pin so the UV area matches the 3D area.
  double uv_area = 0;
  for (const Tri& t : chart.triangles()) uv_area += 0.5 * cross(uv[t[1]] - uv[t[0]], uv[t[2]] - uv[t[0]]);
  if (!(uv_area > 0) || !std::isfinite(uv_area)) return {};
  const double s = std::sqrt(chart.area() / uv_area);
  if (!std::isfinite(s) || !(s > 0)) return {};
  for (Vec2d& q : uv) q = q * s;
  return uv;
}

}  // namespace texforge::unwrap_impl
