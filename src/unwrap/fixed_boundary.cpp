// Fixed-boundary maps (Tutte 1963, harmonic / Eck et al. 1995, Floater 1997 and 2003): the boundary
// goes on a circle by 3D arc length, every interior vertex is a weighted mean of its neighbours.
// With positive weights (uniform, Floater, mean value) and a convex boundary the map is a
// triangulation without flips (Tutte's theorem); cotangent weights can be negative on obtuse
// triangles, so a harmonic map can fold.
#include <algorithm>
#include <cmath>
#include <numbers>

#include <Eigen/SparseLU>

#include "unwrap/flatten_util.hpp"
#include "unwrap/sparse.hpp"

namespace texforge::unwrap_impl {
namespace {

// tan(theta / 2) of the angle between a and b, stable near 0 and capped near pi.
double tan_half_angle(Vec3d a, Vec3d b) {
  const double s = length(cross(a, b));
  const double d = length(a) * length(b) + dot(a, b);
  if (!(d > 0)) return 1e4;
  return std::min(s / d, 1e4);
}

// The one-ring of interior vertex v in counter-clockwise order: ring[k] and ring[k+1] are the other
// corners of the k-th face around v. Empty when the fan does not close (v is not interior).
std::vector<uint32_t> ordered_ring(const DiskChart& chart, uint32_t v) {
  const auto& tris = chart.triangles();
  const uint32_t valence = chart.vertex_face_offsets()[v + 1] - chart.vertex_face_offsets()[v];
  const uint32_t start = chart.vertex_faces()[chart.vertex_face_offsets()[v]];
  std::vector<uint32_t> ring;
  uint32_t f = start;
  do {
    const Tri& t = tris[f];
    const int c = t[0] == v ? 0 : (t[1] == v ? 1 : 2);
    ring.push_back(t[(c + 1) % 3]);
    // The next face counter-clockwise shares the edge t[c+2] -> v.
    const uint32_t o = chart.opposite()[3 * f + (c + 2) % 3];
    if (o == kNone || ring.size() > valence) return {};
    f = o / 3;
  } while (f != start);
  return ring.size() == valence ? ring : std::vector<uint32_t>{};
}

// Floater's shape-preserving weights of interior vertex v: the one-ring laid out by its geodesic
// polar map (edge lengths kept, angles scaled to sum to 2 pi); for each neighbour l, the
// barycentric coordinates of v in the ring triangle (l, r, r+1) that contains it; the mean over l.
void floater_row(const DiskChart& chart, uint32_t v, std::vector<EdgeWeight>& out) {
  const auto& p = chart.positions();
  const std::vector<uint32_t> ring = ordered_ring(chart, v);
  const size_t d = ring.size();
  if (d < 3) return;
  std::vector<double> angle(d), len(d);
  double total = 0;
  for (size_t k = 0; k < d; ++k) {
    const Vec3d a = p[ring[k]] - p[v], b = p[ring[(k + 1) % d]] - p[v];
    angle[k] = std::atan2(length(cross(a, b)), dot(a, b));
    len[k] = length(a);
    total += angle[k];
  }
  if (!(total > 0)) return;
  std::vector<Vec2d> q(d);
  double phi = 0;
  for (size_t k = 0; k < d; ++k) {
    q[k] = {len[k] * std::cos(phi), len[k] * std::sin(phi)};
    phi += angle[k] * (2 * std::numbers::pi / total);
  }
  std::vector<double> w(d, 0.0);
  uint32_t used = 0;
  for (size_t l = 0; l < d; ++l) {
    // The triangle (l, r, r+1) that holds the origin best (largest smallest coordinate).
    double best_min = -1e300, best[3] = {0, 0, 0};
    size_t best_r = d;
    for (size_t r = 0; r < d; ++r) {
      const size_t s = (r + 1) % d;
      if (r == l || s == l) continue;
      const double area = cross(q[r] - q[l], q[s] - q[l]);
      if (!(area > 0)) continue;
      const double b[3] = {cross(q[r], q[s]) / area, cross(q[s], q[l]) / area, cross(q[l], q[r]) / area};
      const double m = std::min({b[0], b[1], b[2]});
      if (m > best_min) best_min = m, best_r = r, std::copy(b, b + 3, best);
    }
    if (best_r == d) continue;
    const double sum = std::max(best[0], 0.0) + std::max(best[1], 0.0) + std::max(best[2], 0.0);
    if (!(sum > 0)) continue;
    w[l] += std::max(best[0], 0.0) / sum;
    w[best_r] += std::max(best[1], 0.0) / sum;
    w[(best_r + 1) % d] += std::max(best[2], 0.0) / sum;
    ++used;
  }
  for (size_t k = 0; k < d; ++k) out.push_back({v, ring[k], used ? w[k] / used : 1.0});
}

}  // namespace

UV circle_boundary(const DiskChart& chart) {
  const auto& p = chart.positions();
  const auto& b = chart.boundary();
  std::vector<double> arc(b.size() + 1, 0.0);
  for (size_t k = 0; k < b.size(); ++k) arc[k + 1] = arc[k] + length(p[b[(k + 1) % b.size()]] - p[b[k]]);
  const double total = arc.back();
  if (!(total > 0) || !(chart.area() > 0) || !std::isfinite(total)) return {};
  const double radius = std::sqrt(chart.area() / std::numbers::pi);
  UV uv(chart.vertex_count(), Vec2d{0, 0});
  for (size_t k = 0; k < b.size(); ++k) {
    const double t = 2 * std::numbers::pi * arc[k] / total;
    uv[b[k]] = {radius * std::cos(t), radius * std::sin(t)};
  }
  return uv;
}

std::vector<EdgeWeight> interior_weights(const DiskChart& chart, BoundaryWeights weights) {
  std::vector<EdgeWeight> out;
  const auto& p = chart.positions();
  switch (weights) {
    case BoundaryWeights::cotangent:
      for (const EdgeWeight& e : cotangent_weights(chart))
        if (!chart.on_boundary(e.i)) out.push_back(e);
      break;
    case BoundaryWeights::floater:
      for (uint32_t v = 0; v < chart.vertex_count(); ++v)
        if (!chart.on_boundary(v)) floater_row(chart, v, out);
      break;
    case BoundaryWeights::uniform:
    case BoundaryWeights::mean_value:
      // Per face corner at an interior vertex: its share of the weights of the corner's two edges
      // (each interior edge has two faces, so uniform halves sum to 1).
      for (const Tri& t : chart.triangles()) {
        for (int c = 0; c < 3; ++c) {
          const uint32_t v = t[c], a = t[(c + 1) % 3], b = t[(c + 2) % 3];
          if (chart.on_boundary(v)) continue;
          if (weights == BoundaryWeights::uniform) {
            out.push_back({v, a, 0.5});
            out.push_back({v, b, 0.5});
            continue;
          }
          const Vec3d ea = p[a] - p[v], eb = p[b] - p[v];
          const double th = tan_half_angle(ea, eb);
          const double floor = 1e-12 * std::sqrt(chart.area());
          out.push_back({v, a, th / std::max(length(ea), floor)});
          out.push_back({v, b, th / std::max(length(eb), floor)});
        }
      }
      break;
  }
  return out;
}

UV solve_fixed_boundary(const DiskChart& chart, const std::vector<EdgeWeight>& weights, const UV& boundary_uv,
                        bool symmetric) {
  const uint32_t n = chart.vertex_count();
  if (boundary_uv.size() != n) return {};
  std::vector<int> index(n, -1);
  int ni = 0;
  for (uint32_t v = 0; v < n; ++v)
    if (!chart.on_boundary(v)) index[v] = ni++;
  std::vector<Eigen::Triplet<double>> trip;
  trip.reserve(2 * weights.size());
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(ni, 2);
  for (const EdgeWeight& e : weights) {
    const int r = index[e.i];
    if (r < 0) continue;
    trip.emplace_back(r, r, e.w);
    if (index[e.j] >= 0) {
      trip.emplace_back(r, index[e.j], -e.w);
    } else {
      rhs(r, 0) += e.w * boundary_uv[e.j].x;
      rhs(r, 1) += e.w * boundary_uv[e.j].y;
    }
  }
  SparseMatrix A(ni, ni);
  A.setFromTriplets(trip.begin(), trip.end());
  Eigen::MatrixXd x;
  if (symmetric) {
    if (!solve_spd(A, rhs, x)) return {};
  } else if (ni > 0) {
    A.makeCompressed();
    Eigen::SparseLU<SparseMatrix> lu;
    lu.compute(A);
    if (lu.info() != Eigen::Success) return {};
    x = lu.solve(rhs);
    if (lu.info() != Eigen::Success || !x.allFinite()) return {};
  }
  UV uv(n);
  for (uint32_t v = 0; v < n; ++v) uv[v] = index[v] < 0 ? boundary_uv[v] : Vec2d{x(index[v], 0), x(index[v], 1)};
  return is_finite_uv(chart, uv) ? uv : UV{};
}

UV fixed_boundary(const DiskChart& chart, BoundaryWeights weights) {
  const UV boundary = circle_boundary(chart);
  if (boundary.empty()) return {};
  const bool symmetric = weights == BoundaryWeights::uniform || weights == BoundaryWeights::cotangent;
  return solve_fixed_boundary(chart, interior_weights(chart, weights), boundary, symmetric);
}

}  // namespace texforge::unwrap_impl
