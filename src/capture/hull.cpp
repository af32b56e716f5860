// visual_hull: bounding box, octree carving of grid points, marching tetrahedra (capture.hpp).
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <string>

#include "capture/capture.hpp"
#include "capture/grid.hpp"
#include "core/error.hpp"

namespace texforge {

using capture_impl::kInside;
using capture_impl::LabelGrid;

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// One silhouette, ready for the point and cell tests.
struct View {
  const Camera* cam = nullptr;
  const Image* mask = nullptr;
  bool pinhole = true;          // no distortion: projection by the 3x4 matrix P = K [R | t]
  std::array<double, 12> P{};
  cv::Mat dist_in, dist_out;    // per pixel: distance to the nearest outside / inside pixel centre

  bool project(const Vec3d& p, double& u, double& v) const {
    if (pinhole) {
      const double z = P[8] * p.x + P[9] * p.y + P[10] * p.z + P[11];
      if (!(z > 0)) return false;
      u = (P[0] * p.x + P[1] * p.y + P[2] * p.z + P[3]) / z;
      v = (P[4] * p.x + P[5] * p.y + P[6] * p.z + P[7]) / z;
      return true;
    }
    const auto px = texforge::project(*cam, p);
    if (!px) return false;
    u = px->x, v = px->y;
    return true;
  }
  bool in_image(double u, double v) const { return u >= 0 && v >= 0 && u < mask->width && v < mask->height; }
  bool object_at(double u, double v) const { return mask->row<uint8_t>(int(v))[int(u)] >= 128; }
};

View make_view(const SilhouetteView& s) {
  View v;
  v.cam = &s.camera;
  v.mask = &s.mask;
  const Camera& c = s.camera;
  v.pinhole = c.k1 == 0 && c.k2 == 0 && c.k3 == 0 && c.p1 == 0 && c.p2 == 0;
  const double K[3][3] = {{c.fx, 0, c.cx}, {0, c.fy, c.cy}, {0, 0, 1}};
  const double Rt[3][4] = {{c.R[0], c.R[1], c.R[2], c.t.x}, {c.R[3], c.R[4], c.R[5], c.t.y}, {c.R[6], c.R[7], c.R[8], c.t.z}};
  for (int r = 0; r < 3; ++r)
    for (int col = 0; col < 4; ++col) {
      double s2 = 0;
      for (int k = 0; k < 3; ++k) s2 += K[r][k] * Rt[k][col];
      v.P[size_t(r * 4 + col)] = s2;
    }
  // Distance transforms of the object and of the background (OpenCV: distance of every non-zero
  // pixel to the nearest zero pixel, between pixel centres).
  cv::Mat m(s.mask.height, s.mask.width, CV_8U, const_cast<uint8_t*>(s.mask.data.data()), s.mask.row_bytes());
  cv::Mat obj, bg;
  cv::threshold(m, obj, 127, 255, cv::THRESH_BINARY);
  cv::threshold(m, bg, 127, 255, cv::THRESH_BINARY_INV);
  cv::distanceTransform(obj, v.dist_in, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  cv::distanceTransform(bg, v.dist_out, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  return v;
}

// The exact test: inside every silhouette it projects into, and inside >= min_views images.
bool point_inside(const std::vector<View>& views, int min_views, const Vec3d& p) {
  int seen = 0;
  for (const View& v : views) {
    double u, w;
    if (!v.project(p, u, w)) return false;
    if (!v.in_image(u, w)) continue;
    if (!v.object_at(u, w)) return false;
    ++seen;
  }
  return seen >= min_views;
}

enum class CellClass : uint8_t { outside, inside, mixed };

// Conservative test of the cube (centre, half size h). Under a pinhole projection the cube's image
// lies in the convex hull of its corners' images, so inside the disk around the projected centre
// reaching the farthest projected corner; any pixel it touches has its centre within r + 1.5 of the
// centre pixel's centre, which the distance transforms compare against.
CellClass classify_cell(const std::vector<View>& views, int min_views, const Vec3d& c, double h) {
  int full = 0, partial = 0;
  bool uncertain = false;
  for (const View& v : views) {
    double u = 0, w = 0;
    const bool centre_ok = v.project(c, u, w);
    double r2 = 0;
    int behind = !centre_ok;
    for (int k = 0; k < 8; ++k) {
      const Vec3d q{c.x + ((k & 1) ? h : -h), c.y + ((k & 2) ? h : -h), c.z + ((k & 4) ? h : -h)};
      double qu, qw;
      if (!v.project(q, qu, qw)) {
        ++behind;
        continue;
      }
      if (centre_ok) r2 = std::max(r2, (qu - u) * (qu - u) + (qw - w) * (qw - w));
    }
    if (behind == 9) return CellClass::outside;  // wholly behind the camera (a convex cell)
    if (behind > 0) {                            // crosses the camera plane: undecided here
      ++partial, uncertain = true;
      continue;
    }
    const double r = std::sqrt(r2);
    const int W = v.mask->width, H = v.mask->height;
    if (u + r < 0 || w + r < 0 || u - r >= W || w - r >= H) continue;  // wholly outside the image
    if (u - r < 0 || w - r < 0 || u + r >= W || w + r >= H) {          // straddles the image border
      ++partial, uncertain = true;
      continue;
    }
    ++full;
    const int x = int(u), y = int(w);
    const double margin = r + 1.5;
    if (v.object_at(u, w)) {
      if (!(v.dist_in.at<float>(y, x) > margin)) uncertain = true;
    } else {
      if (v.dist_out.at<float>(y, x) > margin) return CellClass::outside;
      uncertain = true;
    }
  }
  if (full + partial < min_views) return CellClass::outside;
  if (uncertain) return CellClass::mixed;
  return full >= min_views ? CellClass::inside : CellClass::mixed;
}

// Point nearest (least squares) to every camera's optical axis: sum (I - d d^T)(x - o) = 0.
Vec3d convergence_point(const std::vector<SilhouetteView>& views) {
  double A[3][3] = {}, b[3] = {};
  for (const SilhouetteView& s : views) {
    const Vec3d o = camera_center(s.camera), d = normalized(viewing_direction(s.camera));
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        const double m = (i == j ? 1.0 : 0.0) - d[i] * d[j];
        A[i][j] += m;
        b[i] += m * o[j];
      }
  }
  const double det = A[0][0] * (A[1][1] * A[2][2] - A[1][2] * A[2][1]) - A[0][1] * (A[1][0] * A[2][2] - A[1][2] * A[2][0]) +
                     A[0][2] * (A[1][0] * A[2][1] - A[1][1] * A[2][0]);
  if (!(std::abs(det) > 1e-9 * double(views.size() * views.size() * views.size())))
    throw Error("visual hull: the cameras' optical axes do not converge (need views from different directions)");
  Vec3d x;
  for (int k = 0; k < 3; ++k) {  // Cramer's rule
    double M[3][3];
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) M[i][j] = j == k ? b[i] : A[i][j];
    x[k] = (M[0][0] * (M[1][1] * M[2][2] - M[1][2] * M[2][1]) - M[0][1] * (M[1][0] * M[2][2] - M[1][2] * M[2][0]) +
            M[0][2] * (M[1][0] * M[2][1] - M[1][1] * M[2][0])) / det;
  }
  return x;
}

using Grid = LabelGrid;

// Bounding box of the hull: a coarse cell classification over a generous box around the
// cameras' convergence point; the cells not carved bound the hull.
void hull_box(const std::vector<SilhouetteView>& sviews, const std::vector<View>& views, int min_views, Vec3d& lo, Vec3d& hi) {
  const Vec3d c = convergence_point(sviews);
  double half = 0;
  for (const SilhouetteView& s : sviews) {
    const double d = length(camera_center(s.camera) - c);
    half = std::max(half, d * std::max(s.camera.width / std::abs(s.camera.fx), s.camera.height / std::abs(s.camera.fy)));
  }
  if (!(half > 0) || !std::isfinite(half)) throw Error("visual hull: cameras give no bounding volume");
  constexpr int n = 64;
  const double cell = 2 * half / n;
  const Vec3d o = c - Vec3d{half, half, half};
  std::vector<uint8_t> keep(size_t(n) * n * n, 0);
  tbb::parallel_for(0, n, [&](int k) {
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        keep[size_t(i) + size_t(n) * (size_t(j) + size_t(n) * size_t(k))] =
            classify_cell(views, min_views, o + Vec3d{i + 0.5, j + 0.5, k + 0.5} * cell, cell / 2) != CellClass::outside;
  });
  int b0[3] = {n, n, n}, b1[3] = {-1, -1, -1};
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        if (keep[size_t(i) + size_t(n) * (size_t(j) + size_t(n) * size_t(k))]) {
          const int q[3] = {i, j, k};
          for (int a = 0; a < 3; ++a) b0[a] = std::min(b0[a], q[a]), b1[a] = std::max(b1[a], q[a]);
        }
  if (b1[0] < 0) throw Error("visual hull: every point is carved (silhouettes disagree, or the cameras do not see a common object)");
  lo = o + Vec3d{double(b0[0]), double(b0[1]), double(b0[2])} * cell;
  hi = o + Vec3d{double(b1[0] + 1), double(b1[1] + 1), double(b1[2] + 1)} * cell;
}

// Octree labelling of the grid points in the block of `size` cells at (i0, j0, k0); only points
// inside the owned half-open range [own0, own1) are written, so parallel blocks never share one.
struct Labeller {
  const Grid& g;
  const std::vector<View>& views;
  int min_views;
  std::vector<uint8_t>& label;
  std::atomic<uint64_t> cells{0}, exact{0};

  void fill(int i0, int j0, int k0, int size, const int own0[3], const int own1[3]) {
    const int lo[3] = {std::max(i0, own0[0]), std::max(j0, own0[1]), std::max(k0, own0[2])};
    const int hi[3] = {std::min(i0 + size + 1, own1[0]), std::min(j0 + size + 1, own1[1]), std::min(k0 + size + 1, own1[2])};
    if (lo[0] >= hi[0] || lo[1] >= hi[1] || lo[2] >= hi[2]) return;
    const double h = 0.5 * size * g.voxel;
    const CellClass c = classify_cell(views, min_views, g.point(i0 + 0.5 * size, j0 + 0.5 * size, k0 + 0.5 * size), h);
    cells.fetch_add(1, std::memory_order_relaxed);
    if (c == CellClass::mixed && size > 2) {
      const int s = size / 2;
      for (int q = 0; q < 8; ++q) fill(i0 + (q & 1 ? s : 0), j0 + (q & 2 ? s : 0), k0 + (q & 4 ? s : 0), s, own0, own1);
      return;
    }
    uint64_t tested = 0;
    for (int k = lo[2]; k < hi[2]; ++k)
      for (int j = lo[1]; j < hi[1]; ++j)
        for (int i = lo[0]; i < hi[0]; ++i) {
          uint8_t in = c == CellClass::inside;
          if (c == CellClass::mixed) in = point_inside(views, min_views, g.point(i, j, k)), ++tested;
          label[g.index(size_t(i), size_t(j), size_t(k))] = in;
        }
    exact.fetch_add(tested, std::memory_order_relaxed);
  }
};

// Kuhn split of the unit cube into 6 tetrahedra along the diagonal 000-111: one per axis order,
// vertices 000, e_a, e_a + e_b, 111. Corners as bit masks (x = 1, y = 2, z = 4). Every tetrahedron
// edge goes from a corner to one whose mask is a superset, so it is named by its lower end and
// the direction mask (1..7): 7 edges per grid point.
constexpr int kTets[6][4] = {{0, 1, 3, 7}, {0, 1, 5, 7}, {0, 2, 3, 7}, {0, 2, 6, 7}, {0, 4, 5, 7}, {0, 4, 6, 7}};

}  // namespace

double enclosed_volume(const Mesh& m) {
  double v = 0;
  for (const Tri& t : m.triangles) {
    const Vec3d a = to_double(m.positions[t[0]]), b = to_double(m.positions[t[1]]), c = to_double(m.positions[t[2]]);
    v += dot(a, cross(b, c));
  }
  return v / 6;
}

namespace capture_impl {

HullGrid hull_grid(const std::vector<SilhouetteView>& sviews, const HullOptions& o, HullReport& r, const ProgressCallback& progress) {
  if (sviews.empty()) throw Error("visual hull: no views");
  for (size_t i = 0; i < sviews.size(); ++i) {
    const SilhouetteView& s = sviews[i];
    if (s.mask.empty() || s.mask.type != PixelType::u8 || s.mask.channels != 1)
      throw Error("visual hull: view " + std::to_string(i) + ": the mask must be a 1-channel 8-bit image");
    if (s.mask.width != s.camera.width || s.mask.height != s.camera.height)
      throw Error("visual hull: view " + std::to_string(i) + ": mask is " + std::to_string(s.mask.width) + "x" +
                  std::to_string(s.mask.height) + " but its camera is " + std::to_string(s.camera.width) + "x" +
                  std::to_string(s.camera.height));
  }
  const auto t0 = Clock::now();
  // The views own copies of the cameras and masks, so the point test outlives the caller's views.
  auto owned = std::make_shared<std::vector<SilhouetteView>>(sviews);
  auto views_ptr = std::make_shared<std::vector<View>>(sviews.size());
  std::vector<View>& views = *views_ptr;
  tbb::parallel_for(size_t(0), sviews.size(), [&](size_t i) { views[i] = make_view((*owned)[i]); });
  const int min_views = o.min_views > 0 ? std::min(o.min_views, int(views.size())) : std::max(1, (3 * int(views.size()) + 3) / 4);

  // 1. The grid's box and spacing.
  Vec3d lo, hi;
  hull_box(sviews, views, min_views, lo, hi);
  const Vec3d ext = hi - lo;
  const double longest = std::max({ext.x, ext.y, ext.z});
  double voxel = o.voxel > 0 ? o.voxel : o.accuracy > 0 ? o.accuracy : longest / std::max(8, o.resolution);
  HullGrid h;
  Grid& g = h.grid;
  g.voxel = voxel;
  g.origin = lo - Vec3d{2 * voxel, 2 * voxel, 2 * voxel};
  double points = 1;
  for (int a = 0; a < 3; ++a) {
    g.n[a] = int(std::ceil(ext[a] / voxel)) + 4;
    points *= g.n[a] + 1.0;
  }
  if (points > double(1u << 28))
    throw Error("visual hull: voxel " + std::to_string(voxel) + " gives " + std::to_string(uint64_t(points)) +
                " grid points (limit 2^28): use a larger --voxel / --accuracy");
  r.voxel = voxel;
  r.box_min = g.origin;
  r.box_max = g.point(g.n[0], g.n[1], g.n[2]);
  for (int a = 0; a < 3; ++a) r.cells[a] = g.n[a];
  report(progress, "carve", 0);

  // 2. Label the grid points, blocks of 16 cells in parallel.
  g.label.assign(g.px() * g.py() * g.pz(), 0);
  std::vector<uint8_t>& label = g.label;
  Labeller lab{g, views, min_views, label};
  constexpr int B = 16;
  const int nb[3] = {(g.n[0] + B) / B, (g.n[1] + B) / B, (g.n[2] + B) / B};
  const int blocks = nb[0] * nb[1] * nb[2];
  tbb::parallel_for(0, blocks, [&](int b) {
    const int bi = b % nb[0], bj = (b / nb[0]) % nb[1], bk = b / (nb[0] * nb[1]);
    const int own0[3] = {bi * B, bj * B, bk * B};
    const int own1[3] = {std::min((bi + 1) * B, g.n[0] + 1), std::min((bj + 1) * B, g.n[1] + 1), std::min((bk + 1) * B, g.n[2] + 1)};
    lab.fill(own0[0], own0[1], own0[2], B, own0, own1);
  });
  // The outer layer is outside, so the surface closes even where the object fills the box.
  for (size_t k = 0; k < g.pz(); ++k)
    for (size_t j = 0; j < g.py(); ++j)
      for (size_t i = 0; i < g.px(); ++i)
        if (i == 0 || j == 0 || k == 0 || i + 1 == g.px() || j + 1 == g.py() || k + 1 == g.pz()) label[g.index(i, j, k)] = 0;
  r.octree_cells = lab.cells;
  r.exact_points = lab.exact;
  r.inside_points = 0;
  for (uint8_t l : label) r.inside_points += l;
  if (r.inside_points == 0) throw Error("visual hull: every grid point is carved (try a smaller --voxel)");
  report(progress, "carve", 1);
  r.seconds_carve = seconds_since(t0);
  h.min_views = min_views;
  h.inside = [views_ptr, owned, min_views](const Vec3d& p) { return point_inside(*views_ptr, min_views, p); };
  return h;
}

Mesh grid_surface(const LabelGrid& g, const PointTest& inside, int refine_steps) {
  const std::vector<uint8_t>& label = g.label;
  auto in_at = [&](size_t v) -> uint8_t { return label[v] == kInside; };
  // 3a. Grid edges whose ends disagree, in (k, j, i, direction) order: sorted edge ids.
  auto edge_end = [&](size_t i, size_t j, size_t k, int dir, size_t& i2, size_t& j2, size_t& k2) {
    i2 = i + (dir & 1), j2 = j + ((dir >> 1) & 1), k2 = k + ((dir >> 2) & 1);
    return i2 < g.px() && j2 < g.py() && k2 < g.pz();
  };
  std::vector<std::vector<uint64_t>> slab_edges(g.pz());
  tbb::parallel_for(size_t(0), g.pz(), [&](size_t k) {
    for (size_t j = 0; j < g.py(); ++j)
      for (size_t i = 0; i < g.px(); ++i) {
        const uint8_t a = in_at(g.index(i, j, k));
        for (int dir = 1; dir < 8; ++dir) {
          size_t i2, j2, k2;
          if (edge_end(i, j, k, dir, i2, j2, k2) && in_at(g.index(i2, j2, k2)) != a)
            slab_edges[k].push_back(uint64_t(g.index(i, j, k)) * 7 + uint64_t(dir - 1));
        }
      }
  });
  std::vector<uint64_t> edges;
  for (auto& s : slab_edges) edges.insert(edges.end(), s.begin(), s.end()), std::vector<uint64_t>().swap(s);

  // 3b. Each surface vertex: bisection between the edge's inside and outside ends.
  Mesh mesh;
  mesh.positions.resize(edges.size());
  const int steps = inside ? std::max(0, refine_steps) : 0;
  tbb::parallel_for(size_t(0), edges.size(), [&](size_t e) {
    const size_t v = size_t(edges[e] / 7);
    const int dir = int(edges[e] % 7) + 1;
    const size_t i = v % g.px(), j = (v / g.px()) % g.py(), k = v / (g.px() * g.py());
    Vec3d a = g.point(double(i), double(j), double(k));
    Vec3d b = a + Vec3d{double(dir & 1), double((dir >> 1) & 1), double((dir >> 2) & 1)} * g.voxel;
    if (!in_at(v)) std::swap(a, b);  // a inside, b outside
    for (int s = 0; s < steps; ++s) {
      const Vec3d m = (a + b) * 0.5;
      (inside(m) ? a : b) = m;
    }
    const Vec3d m = (a + b) * 0.5;
    mesh.positions[e] = {float(m.x), float(m.y), float(m.z)};
  });

  // 3c. Marching tetrahedra, cells in (k, j, i) slabs in parallel, concatenated in order.
  std::vector<std::vector<Tri>> slab_tris(size_t(g.n[2]));
  tbb::parallel_for(0, g.n[2], [&](int k) {
    std::vector<Tri>& out = slab_tris[size_t(k)];
    for (int j = 0; j < g.n[1]; ++j)
      for (int i = 0; i < g.n[0]; ++i) {
        size_t corner[8];
        uint8_t in[8];
        int count = 0;
        for (int q = 0; q < 8; ++q) {
          corner[q] = g.index(size_t(i + (q & 1)), size_t(j + ((q >> 1) & 1)), size_t(k + ((q >> 2) & 1)));
          in[q] = in_at(corner[q]);
          count += in[q];
        }
        if (count == 0 || count == 8) continue;
        auto vertex = [&](int qa, int qb) -> uint32_t {  // the surface vertex on corner edge qa-qb
          const int lo = std::min(qa, qb), hi = std::max(qa, qb);  // hi's mask is a superset of lo's
          const uint64_t id = uint64_t(corner[lo]) * 7 + uint64_t((hi ^ lo) - 1);
          return uint32_t(std::lower_bound(edges.begin(), edges.end(), id) - edges.begin());
        };
        auto midpoint = [&](int qa, int qb) {
          return Vec3d{((qa & 1) + (qb & 1)) * 0.5, (((qa >> 1) & 1) + ((qb >> 1) & 1)) * 0.5, (((qa >> 2) & 1) + ((qb >> 2) & 1)) * 0.5};
        };
        for (const auto& tet : kTets) {
          int ins[4], outs[4], ni = 0, no = 0;
          for (int q : tet) (in[q] ? ins[ni++] : outs[no++]) = q;
          if (ni == 0 || no == 0) continue;
          Vec3d ci{}, co{};
          for (int a = 0; a < ni; ++a) ci = ci + midpoint(ins[a], ins[a]);
          for (int a = 0; a < no; ++a) co = co + midpoint(outs[a], outs[a]);
          const Vec3d outward = co * (1.0 / no) - ci * (1.0 / ni);
          // Orientation from the edge midpoints (never degenerate), so refinement cannot flip it.
          auto emit = [&](std::array<std::array<int, 2>, 3> e) {
            const Vec3d m0 = midpoint(e[0][0], e[0][1]), m1 = midpoint(e[1][0], e[1][1]), m2 = midpoint(e[2][0], e[2][1]);
            if (dot(cross(m1 - m0, m2 - m0), outward) < 0) std::swap(e[1], e[2]);
            out.push_back({vertex(e[0][0], e[0][1]), vertex(e[1][0], e[1][1]), vertex(e[2][0], e[2][1])});
          };
          if (ni == 1 || no == 1) {
            const int apex = ni == 1 ? ins[0] : outs[0];
            const int* rest = ni == 1 ? outs : ins;
            emit({{{apex, rest[0]}, {apex, rest[1]}, {apex, rest[2]}}});
          } else {  // two and two: the quad ac, ad, bd, bc
            const int a = ins[0], b = ins[1], c = outs[0], d = outs[1];
            emit({{{a, c}, {a, d}, {b, d}}});
            emit({{{a, c}, {b, d}, {b, c}}});
          }
        }
      }
  });
  for (auto& s : slab_tris) mesh.triangles.insert(mesh.triangles.end(), s.begin(), s.end()), std::vector<Tri>().swap(s);
  return mesh;
}

}  // namespace capture_impl

Mesh visual_hull(const std::vector<SilhouetteView>& sviews, const HullOptions& o, HullReport* out,
                 const ProgressCallback& progress) {
  HullReport r;
  const capture_impl::HullGrid h = capture_impl::hull_grid(sviews, o, r, progress);
  const auto t1 = Clock::now();
  Mesh mesh = capture_impl::grid_surface(h.grid, h.inside, o.refine_steps);
  report(progress, "surface", 1);
  r.seconds_surface = seconds_since(t1);
  r.vertices = uint32_t(mesh.positions.size());
  r.faces = uint32_t(mesh.triangles.size());
  r.volume = enclosed_volume(mesh);
  if (out) *out = r;
  return mesh;
}

}  // namespace texforge
