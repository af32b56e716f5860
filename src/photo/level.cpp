// Global seam levelling (after Lempitsky & Ivanov 2007 / Waechter et al. 2014): one colour offset
// g per (vertex, view) pair in use; minimize, over every seam vertex and every pair of views
// meeting there, (c_a(v) + g_{v,a} - c_b(v) - g_{v,b})^2, plus lambda * (g_{u,l} - g_{v,l})^2 over
// edges inside each view's patch (offsets vary smoothly), plus a tiny ridge that fixes the
// constant. c_l(v) is photo l's colour at v's projection (3x3 pixel mean, linear RGB). Sparse
// SPD system, conjugate gradients, three right-hand sides. Robust: seam pairs that differ by more
// than an exposure change can explain are left out, and offsets are clamped.
#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCore>

#include <algorithm>
#include <map>

#include "photo/photo_impl.hpp"

namespace texforge::photo_impl {

namespace {

bool vertex_color(const PhotoView& view, const ViewPixels& pixels, Vec3f p, Vec3f& out) {
  const auto q = project(view.camera, to_double(p));
  if (!q) return false;
  Vec3f sum{0, 0, 0};
  int n = 0;
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx) {
      Vec3f c;
      if (sample_view(pixels, {q->x + dx, q->y + dy}, c)) sum = sum + c, ++n;
    }
  if (n < 5) return false;
  out = sum * (1.f / float(n));
  return true;
}

}  // namespace

Leveling level_seams(const Mesh& mesh, const std::vector<PhotoView>& views, const std::vector<ViewPixels>& pixels,
                     const std::vector<uint32_t>& label, const std::vector<uint32_t>& adj) {
  const size_t F = mesh.triangles.size();
  Leveling out;
  out.offset_index.assign(3 * F, -1);
  // Variables: (vertex, label) pairs, label != 0.
  std::map<std::pair<uint32_t, uint32_t>, int32_t> var;
  for (size_t f = 0; f < F; ++f) {
    if (label[f] == 0) continue;
    for (int k = 0; k < 3; ++k) {
      const auto key = std::make_pair(mesh.triangles[f][k], label[f]);
      auto it = var.try_emplace(key, int32_t(var.size())).first;
      out.offset_index[3 * f + k] = it->second;
    }
  }
  const size_t n = var.size();
  if (n == 0) return out;
  std::vector<Eigen::Triplet<double>> trip;
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(Eigen::Index(n), 3);
  const double lambda = 0.1, ridge = 1e-4;
  constexpr float kMaxJump = 0.25f, kMaxOffset = 0.2f;  // linear RGB
  for (size_t i = 0; i < n; ++i) trip.emplace_back(int(i), int(i), ridge);
  // Seam terms at vertices where several views meet.
  size_t seam_terms = 0;
  for (auto it = var.begin(); it != var.end();) {
    auto end = it;
    while (end != var.end() && end->first.first == it->first.first) ++end;
    if (std::distance(it, end) >= 2) {
      const Vec3f p = mesh.positions[it->first.first];
      std::vector<std::pair<int32_t, Vec3f>> cols;
      for (auto j = it; j != end; ++j) {
        Vec3f c;
        if (vertex_color(views[j->first.second - 1], pixels[j->first.second - 1], p, c)) cols.emplace_back(j->second, c);
      }
      for (size_t a = 0; a < cols.size(); ++a)
        for (size_t b = a + 1; b < cols.size(); ++b) {
          const int i = cols[a].first, j = cols[b].first;
          // A jump this large is not exposure but a mismatch (an occluder, misregistration):
          // levelling it would smear a wrong colour over both patches.
          if (length(cols[a].second - cols[b].second) > kMaxJump) continue;
          // (c_a + g_i - c_b - g_j)^2: normal equations.
          trip.emplace_back(i, i, 1.0), trip.emplace_back(j, j, 1.0);
          trip.emplace_back(i, j, -1.0), trip.emplace_back(j, i, -1.0);
          const Vec3f d = cols[a].second - cols[b].second;
          rhs(i, 0) -= d.x, rhs(i, 1) -= d.y, rhs(i, 2) -= d.z;
          rhs(j, 0) += d.x, rhs(j, 1) += d.y, rhs(j, 2) += d.z;
          ++seam_terms;
        }
    }
    it = end;
  }
  if (seam_terms == 0) {
    out.offsets.assign(n, Vec3f{0, 0, 0});
    return out;
  }
  // Smoothness along edges inside a patch (each undirected edge once: from its lower face).
  for (size_t f = 0; f < F; ++f) {
    if (label[f] == 0) continue;
    for (int k = 0; k < 3; ++k) {
      const uint32_t g = adj[3 * f + k];
      if (g != kNoFace && g < f && label[g] == label[f]) continue;  // counted from g
      const int i = out.offset_index[3 * f + k], j = out.offset_index[3 * f + (k + 1) % 3];
      trip.emplace_back(i, i, lambda), trip.emplace_back(j, j, lambda);
      trip.emplace_back(i, j, -lambda), trip.emplace_back(j, i, -lambda);
    }
  }
  Eigen::SparseMatrix<double> A{Eigen::Index(n), Eigen::Index(n)};
  A.setFromTriplets(trip.begin(), trip.end());
  Eigen::ConjugateGradient<Eigen::SparseMatrix<double>, Eigen::Lower | Eigen::Upper> cg;
  cg.setTolerance(1e-6);
  cg.setMaxIterations(2000);
  cg.compute(A);
  out.offsets.assign(n, Vec3f{0, 0, 0});
  for (int c = 0; c < 3; ++c) {
    const Eigen::VectorXd x = cg.solve(rhs.col(c));
    for (size_t i = 0; i < n; ++i) {
      const float v = std::isfinite(x[Eigen::Index(i)]) ? std::clamp(float(x[Eigen::Index(i)]), -kMaxOffset, kMaxOffset) : 0.f;
      (c == 0 ? out.offsets[i].x : c == 1 ? out.offsets[i].y : out.offsets[i].z) = v;
    }
  }
  return out;
}

}  // namespace texforge::photo_impl
