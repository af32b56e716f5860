// View selection: photo-consistency outlier rejection, the MRF (alpha-expansion over Potts with
// Boost's Boykov-Kolmogorov max-flow) and the editable-texture paper's angle rule.
#include <boost/graph/adjacency_list.hpp>
#include <boost/graph/boykov_kolmogorov_max_flow.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

#include "photo/photo_impl.hpp"

namespace texforge::photo_impl {

uint32_t reject_outliers(Candidates& c) {
  const size_t F = c.start.size() - 1;
  uint32_t removed = 0;
  std::vector<Candidate> kept;
  std::vector<uint32_t> start(F + 1, 0);
  kept.reserve(c.list.size());
  const float sigma = 0.08f;  // linear RGB
  for (size_t f = 0; f < F; ++f) {
    const uint32_t b = c.start[f], e = c.start[f + 1];
    start[f] = uint32_t(kept.size());
    if (e - b < 3) {
      kept.insert(kept.end(), c.list.begin() + b, c.list.begin() + e);
      continue;
    }
    // Mean shift from the per-channel median towards the densest colour mode.
    Vec3f mu;
    {
      std::vector<float> ch(e - b);
      float* m[3] = {&mu.x, &mu.y, &mu.z};
      for (int k = 0; k < 3; ++k) {
        for (uint32_t i = b; i < e; ++i) ch[i - b] = k == 0 ? c.list[i].color.x : k == 1 ? c.list[i].color.y : c.list[i].color.z;
        std::nth_element(ch.begin(), ch.begin() + ch.size() / 2, ch.end());
        *m[k] = ch[ch.size() / 2];
      }
    }
    for (int it = 0; it < 10; ++it) {
      Vec3f sum{0, 0, 0};
      float wsum = 0;
      for (uint32_t i = b; i < e; ++i) {
        const Vec3f d = c.list[i].color - mu;
        const float w = std::exp(-dot(d, d) / (2 * sigma * sigma));
        sum = sum + c.list[i].color * w, wsum += w;
      }
      if (!(wsum > 1e-6f)) break;
      const Vec3f next = sum * (1.f / wsum);
      const bool done = length(next - mu) < 1e-4f;
      mu = next;
      if (done) break;
    }
    const size_t before = kept.size();
    for (uint32_t i = b; i < e; ++i) {
      const Vec3f d = c.list[i].color - mu;
      if (dot(d, d) <= (2.5f * sigma) * (2.5f * sigma)) kept.push_back(c.list[i]);
    }
    if (kept.size() == before) {  // nothing near the mode: keep the best-quality view
      uint32_t best = b;
      for (uint32_t i = b; i < e; ++i)
        if (c.list[i].quality > c.list[best].quality) best = i;
      kept.push_back(c.list[best]);
    }
    removed += uint32_t((e - b) - (kept.size() - before));
  }
  start[F] = uint32_t(kept.size());
  c.list = std::move(kept);
  c.start = std::move(start);
  return removed;
}

namespace {

constexpr double kUnseenCost = 1e3;  // label 0 on a face some view sees

// Data cost of label l at face f: 1 - quality / the face's best quality (0 for its best view).
struct DataCosts {
  const Candidates& c;
  std::vector<float> best;
  explicit DataCosts(const Candidates& cand) : c(cand), best(cand.start.size() - 1, 0.f) {
    for (size_t f = 0; f + 1 < c.start.size(); ++f)
      for (uint32_t i = c.start[f]; i < c.start[f + 1]; ++i) best[f] = std::max(best[f], c.list[i].quality);
  }
  // +inf when the label is not allowed.
  double operator()(size_t f, uint32_t label) const {
    const uint32_t b = c.start[f], e = c.start[f + 1];
    if (label == 0) return b == e ? 0.0 : kUnseenCost;
    for (uint32_t i = b; i < e; ++i)
      if (c.list[i].view + 1 == label) return 1.0 - double(c.list[i].quality) / double(best[f]);
    return std::numeric_limits<double>::infinity();
  }
};

double energy(const DataCosts& D, const std::vector<uint32_t>& adj, const std::vector<uint32_t>& label, float w) {
  double e = 0;
  for (size_t f = 0; f < label.size(); ++f) {
    e += D(f, label[f]);
    for (int k = 0; k < 3; ++k) {
      const uint32_t g = adj[3 * f + k];
      if (g != kNoFace && g > f && label[g] != label[f]) e += w;
    }
  }
  return e;
}

using Traits = boost::adjacency_list_traits<boost::vecS, boost::vecS, boost::directedS>;
using Graph = boost::adjacency_list<
    boost::vecS, boost::vecS, boost::directedS,
    boost::property<boost::vertex_index_t, long,
                    boost::property<boost::vertex_color_t, boost::default_color_type,
                                    boost::property<boost::vertex_distance_t, long,
                                                    boost::property<boost::vertex_predecessor_t, Traits::edge_descriptor>>>>,
    boost::property<boost::edge_capacity_t, double,
                    boost::property<boost::edge_residual_capacity_t, double,
                                    boost::property<boost::edge_reverse_t, Traits::edge_descriptor>>>>;

// One alpha-expansion move: faces that may take `alpha` choose between keeping their label
// (x = 0, source side) and alpha (x = 1, sink side), by a minimum cut. Returns the new labels.
std::vector<uint32_t> expand(const DataCosts& D, const std::vector<uint32_t>& adj, const std::vector<uint32_t>& label,
                             uint32_t alpha, float w) {
  const size_t F = label.size();
  std::vector<int64_t> node(F, -1);
  std::vector<uint32_t> active;
  for (size_t f = 0; f < F; ++f)
    if (label[f] != alpha && std::isfinite(D(f, alpha))) node[f] = int64_t(active.size()), active.push_back(uint32_t(f));
  if (active.empty()) return label;
  const size_t n = active.size();
  Graph g(n + 2);
  const auto s = boost::vertex(n, g), t = boost::vertex(n + 1, g);
  auto cap = boost::get(boost::edge_capacity, g);
  auto rev = boost::get(boost::edge_reverse, g);
  auto add = [&](size_t a, size_t b, double c_ab, double c_ba) {
    const auto e1 = boost::add_edge(boost::vertex(a, g), boost::vertex(b, g), g).first;
    const auto e2 = boost::add_edge(boost::vertex(b, g), boost::vertex(a, g), g).first;
    cap[e1] = c_ab, cap[e2] = c_ba;
    rev[e1] = e2, rev[e2] = e1;
  };
  std::vector<double> e0(n, 0.0), e1(n, 0.0);  // unary cost of keeping / of alpha
  for (size_t i = 0; i < n; ++i) {
    const uint32_t f = active[i];
    e0[i] += D(f, label[f]);
    e1[i] += D(f, alpha);
    for (int k = 0; k < 3; ++k) {
      const uint32_t h = adj[3 * f + k];
      if (h == kNoFace) continue;
      if (node[h] < 0) {  // fixed neighbour: its term is unary here
        e0[i] += label[h] != label[f] ? w : 0.0;
        e1[i] += label[h] != alpha ? w : 0.0;
      } else if (h > f) {
        // E(x_f, x_h): A = E(0,0), B = E(0,1), C = E(1,0), D = E(1,1) = 0 (both alpha).
        const size_t j = size_t(node[h]);
        const double A = label[f] != label[h] ? w : 0.0, B = label[f] != alpha ? w : 0.0,
                     C = alpha != label[h] ? w : 0.0;
        // E = A + (C - A) x_f + (0 - C) x_h + (B + C - A) (1 - x_f) x_h
        e1[i] += C - A;
        e1[j] += -C;
        add(i, j, B + C - A, 0.0);  // paid when f keeps (source side) and h takes alpha (sink side)
      }
    }
  }
  for (size_t i = 0; i < n; ++i) {
    // Cost of x = 1 on the source edge (cut when i is on the sink side), x = 0 on the sink edge.
    const double m = std::min(e0[i], e1[i]);
    add(n, i, e1[i] - m, 0.0);
    add(i, n + 1, e0[i] - m, 0.0);
  }
  boost::boykov_kolmogorov_max_flow(g, s, t);
  auto color = boost::get(boost::vertex_color, g);
  const auto source_color = boost::get(color, s);
  std::vector<uint32_t> next = label;
  for (size_t i = 0; i < n; ++i)
    if (boost::get(color, boost::vertex(i, g)) != source_color) next[active[i]] = alpha;
  return next;
}

}  // namespace

Labeling select_views_mrf(const Candidates& c, const std::vector<uint32_t>& adj, float w) {
  const size_t F = c.start.size() - 1;
  const DataCosts D(c);
  Labeling out;
  out.label.assign(F, 0);
  uint32_t max_label = 0;
  for (size_t f = 0; f < F; ++f) {  // start from each face's best view
    float best = -1;
    for (uint32_t i = c.start[f]; i < c.start[f + 1]; ++i)
      if (c.list[i].quality > best) best = c.list[i].quality, out.label[f] = c.list[i].view + 1;
    max_label = std::max(max_label, out.label[f]);
  }
  for (const Candidate& k : c.list) max_label = std::max(max_label, k.view + 1);
  out.energy_initial = energy(D, adj, out.label, w);
  double e = out.energy_initial;
  for (int cycle = 0; cycle < 5; ++cycle) {
    bool improved = false;
    for (uint32_t alpha = 1; alpha <= max_label; ++alpha) {
      std::vector<uint32_t> next = expand(D, adj, out.label, alpha, w);
      const double en = energy(D, adj, next, w);
      if (en < e - 1e-9) e = en, out.label = std::move(next), improved = true;
    }
    if (!improved) break;
  }
  out.energy_final = e;
  return out;
}

Labeling select_views_angle(const Mesh& mesh, const std::vector<PhotoView>& views, const Candidates& c,
                            const std::vector<uint32_t>& adj, float threshold) {
  const size_t F = c.start.size() - 1;
  std::vector<Vec3f> dir(views.size());  // unit direction from the mesh towards each camera
  const Bounds bb = bounds(mesh);
  const Vec3d mid = to_double((bb.min + bb.max) * 0.5f);
  for (size_t v = 0; v < views.size(); ++v) {
    const Vec3d C = camera_center(views[v].camera);
    dir[v] = normalized(Vec3f{float(C.x - mid.x), float(C.y - mid.y), float(C.z - mid.z)});
  }
  auto face_normal = [&](size_t f) {
    const Tri& t = mesh.triangles[f];
    return normalized(cross(mesh.positions[t[1]] - mesh.positions[t[0]], mesh.positions[t[2]] - mesh.positions[t[0]]));
  };
  auto color_of = [&](size_t f, uint32_t label) -> const Candidate* {
    for (uint32_t i = c.start[f]; i < c.start[f + 1]; ++i)
      if (c.list[i].view + 1 == label) return &c.list[i];
    return nullptr;
  };
  Labeling out;
  out.label.assign(F, 0);
  for (size_t f = 0; f < F; ++f) {  // the most frontal visible view
    const Vec3f n = face_normal(f);
    float best = -2;
    for (uint32_t i = c.start[f]; i < c.start[f + 1]; ++i) {
      const float cs = dot(n, dir[c.list[i].view]);
      if (cs > best) best = cs, out.label[f] = c.list[i].view + 1;
    }
  }
  // Border faces whose colour jumps across the border move to the visible view closest to the
  // bisector of the two views.
  std::vector<uint32_t> next = out.label;
  for (size_t f = 0; f < F; ++f) {
    if (out.label[f] == 0) continue;
    for (int k = 0; k < 3; ++k) {
      const uint32_t g = adj[3 * f + k];
      if (g == kNoFace || out.label[g] == out.label[f] || out.label[g] == 0) continue;
      const Candidate* a = color_of(f, out.label[f]);
      const Candidate* b = color_of(g, out.label[g]);
      if (!a || !b || length(a->color - b->color) <= threshold) continue;
      const Vec3f bis = normalized(dir[out.label[f] - 1] + dir[out.label[g] - 1]);
      float best = -2;
      for (uint32_t i = c.start[f]; i < c.start[f + 1]; ++i) {
        const float cs = dot(bis, dir[c.list[i].view]);
        if (cs > best) best = cs, next[f] = c.list[i].view + 1;
      }
      break;
    }
  }
  out.label = std::move(next);
  return out;
}

}  // namespace texforge::photo_impl
