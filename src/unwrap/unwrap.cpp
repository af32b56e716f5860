// The unwrap pipeline: charts -> disk charts -> flatten + check (repair or split) -> pack -> UVs.
#include "unwrap/unwrap.hpp"

#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>

#include <chrono>
#include <limits>
#include <cmath>
#include <map>
#include <optional>
#include <set>

#include "core/error.hpp"
#include "topology/topology.hpp"
#include "unwrap/chart.hpp"
#include "unwrap/flatten.hpp"
#include "unwrap/pack.hpp"
#include "unwrap/segment.hpp"
#include "unwrap/validity.hpp"

namespace texforge {
namespace {

using namespace unwrap_impl;

struct Flat {  // a finished chart: local triangles and UVs, and where they come from
  std::vector<uint32_t> faces;    // mesh faces, in local face order
  std::vector<Tri> triangles;     // local vertex ids
  std::vector<Vec2d> uv;          // per local vertex
  uint32_t block = 0;
  uint64_t signature = 0;         // face_set_signature(faces)
};

// An order-independent signature of a face set: the sum of a 64-bit mix of every face id, so the
// union of two disjoint sets has the sum of their signatures (collisions are negligible).
uint64_t face_signature(uint32_t f) {
  uint64_t z = uint64_t(f) + 0x9e3779b97f4a7c15ull;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}
uint64_t face_set_signature(std::span<const uint32_t> faces) {
  uint64_t s = 0;
  for (uint32_t f : faces) s += face_signature(f);
  return s;
}

struct ChartStats {
  uint32_t splits = 0, repairs = 0, cuts = 0;
  // Signatures of the face sets that failed and were split: merging their two halves back would
  // only fail again.
  std::vector<uint64_t> failed;
  void add(const ChartStats& o) {
    splits += o.splits, repairs += o.repairs, cuts += o.cuts;
    failed.insert(failed.end(), o.failed.begin(), o.failed.end());
  }
};

// Charts at least this large are split with their halves flattened in parallel (the large charts
// of a big mesh would otherwise be split on one thread while the others idle).
constexpr size_t kParallelSplitFaces = 20000;

class Timer {
 public:
  void stage(UnwrapReport& r, const char* name) {
    const auto now = std::chrono::steady_clock::now();
    r.times.push_back({name, std::chrono::duration<double>(now - last_).count()});
    last_ = now;
  }

 private:
  std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now();
};

struct Context {
  const Mesh& mesh;
  const Topology& topo;
  const FaceGeometry& geo;
  const UnwrapOptions& options;
};

// Flattens `faces` as one chart; nullopt unless the map is injective and within the stretch limit
// (a single triangle is always accepted). When the chosen method's map is not injective, LSCM is
// tried as the repair (counted in *repairs). In segments mode the limits are the segment angle RMS
// and stretch, and ABF is tried before LSCM. `cuts`: mesh half-edges cut open inside the chart.
std::optional<Flat> try_flatten(const Context& cx, std::span<const uint32_t> faces, uint32_t block,
                                uint32_t* repairs = nullptr, std::span<const uint32_t> cuts = {}) {
  std::optional<DiskChart> chart = DiskChart::build(cx.mesh, cx.topo, faces, cuts);
  if (!chart) return std::nullopt;
  const bool segments = cx.options.charts.source == ChartOptions::Source::segments;
  const double inf = std::numeric_limits<double>::infinity();
  const double segment_stretch = cx.options.charts.segment_max_stretch > 0 ? cx.options.charts.segment_max_stretch : inf;
  const double limit = faces.size() == 1 ? inf : segments ? segment_stretch : cx.options.charts.max_stretch;
  UV uv = flatten(*chart, cx.options.flatten);
  const double angle_limit = segments ? cx.options.charts.segment_max_angle_rms_deg : cx.options.charts.max_angle_rms_deg;
  auto good = [&](const UV& m) {
    return l2_stretch(*chart, m) <= limit && (angle_limit <= 0 || faces.size() == 1 || angle_rms_deg(*chart, m) <= angle_limit) &&
           check_chart(*chart, m).injective();
  };
  bool ok = good(uv);
  if (!ok && segments && cx.options.flatten.method != FlattenMethod::abf) {
    uv = abf(*chart, 0);
    ok = good(uv);
    if (ok && repairs) ++*repairs;
  }
  if (!ok && cx.options.flatten.method != FlattenMethod::lscm) {
    uv = lscm(*chart);
    ok = good(uv);
    if (ok && repairs) ++*repairs;
  }
  if (!ok) return std::nullopt;
  normalize_area(*chart, uv);
  Flat f;
  f.faces.resize(chart->face_count());
  for (uint32_t i = 0; i < chart->face_count(); ++i) f.faces[i] = chart->mesh_face(i);
  f.triangles = chart->triangles();
  f.uv = std::move(uv);
  f.block = block;
  f.signature = face_set_signature(faces);
  return f;
}

// Flattens `faces` as one chart when try_flatten accepts it; otherwise splits it in two and
// recurses. A face that cannot be a chart on its own (degenerate) gets an empty Flat, filled in
// later with a tiny triangle.
void flatten_or_split(const Context& cx, std::vector<uint32_t> faces, uint32_t block, std::vector<Flat>& out,
                      ChartStats& st) {
  if (std::optional<Flat> f = try_flatten(cx, faces, block, &st.repairs)) {
    out.push_back(std::move(*f));
    return;
  }
  if (faces.size() == 1) {
    Flat f;
    f.faces = faces;
    f.block = block;
    out.push_back(std::move(f));
    return;
  }
  ++st.splits;
  st.failed.push_back(face_set_signature(faces));
  auto halves = split_chart(cx.topo, cx.geo, faces);
  const size_t size = faces.size();
  faces.clear();
  faces.shrink_to_fit();
  if (size >= kParallelSplitFaces && !halves[0].empty() && !halves[1].empty()) {
    // The same charts in the same order as the sequential recursion: the second half's go after
    // the first's.
    std::vector<Flat> second;
    ChartStats st2;
    tbb::parallel_invoke([&] { flatten_or_split(cx, std::move(halves[0]), block, out, st); },
                         [&] { flatten_or_split(cx, std::move(halves[1]), block, second, st2); });
    for (Flat& f : second) out.push_back(std::move(f));
    st.add(st2);
    return;
  }
  for (auto& h : halves)
    if (!h.empty()) flatten_or_split(cx, std::move(h), block, out, st);
}

// Segments mode: a part stays one chart when it is a disk, or a genus-0 part with several
// boundary loops opened by shortest cut paths (a cylinder: one cut), and flattens within the
// segment limit; otherwise (a closed part, a handle, too much distortion) it is split in two along
// a straightened border and each half is treated the same way.
void flatten_segment(const Context& cx, std::vector<uint32_t> faces, uint32_t block, std::vector<Flat>& out,
                     ChartStats& st) {
  if (faces.size() > 1) {
    const PartShape shape = part_shape(cx.mesh, cx.topo, faces);
    if (shape.loops == 1 && shape.euler == 1) {
      if (std::optional<Flat> f = try_flatten(cx, faces, block, &st.repairs)) {
        out.push_back(std::move(*f));
        return;
      }
    } else if (shape.loops >= 2 && shape.euler == 2 - int64_t(shape.loops)) {
      const std::vector<uint32_t> cuts = loop_cuts(cx.mesh, cx.topo, faces);
      if (!cuts.empty())
        if (std::optional<Flat> f = try_flatten(cx, faces, block, &st.repairs, cuts)) {
          out.push_back(std::move(*f));
          ++st.cuts;
          return;
        }
    }
  } else if (std::optional<Flat> f = try_flatten(cx, faces, block, &st.repairs)) {
    out.push_back(std::move(*f));
    return;
  }
  if (faces.size() == 1) {
    Flat f;
    f.faces = faces;
    f.block = block;
    out.push_back(std::move(f));
    return;
  }
  ++st.splits;
  auto halves = smooth_split(cx.mesh, cx.topo, cx.geo, faces);
  faces.clear();
  faces.shrink_to_fit();
  for (auto& h : halves)
    if (!h.empty()) flatten_segment(cx, std::move(h), block, out, st);
}

// Merges neighbouring charts while the union still flattens well: in each round, a greedy
// matching of neighbour pairs by shared boundary (relative to the smaller perimeter) is tried in
// parallel and the successful unions replace their two charts. Fewer charts mean shorter seams
// and less padding in the atlas.
// `split_failed`: sorted signatures of face sets known not to flatten (charts that were split).
uint32_t merge_charts(const Context& cx, std::vector<Flat>& charts, uint32_t rounds,
                      const std::vector<uint64_t>& split_failed) {
  const Mesh& mesh = cx.mesh;
  const uint32_t nf = uint32_t(mesh.triangles.size());
  uint32_t merged_total = 0;
  std::set<std::pair<uint32_t, uint32_t>> failed;  // pairs of (smallest face id) that did not flatten
  for (uint32_t round = 0; round < rounds; ++round) {
    std::vector<uint32_t> chart_of(nf, kNone);
    for (uint32_t c = 0; c < charts.size(); ++c)
      for (uint32_t f : charts[c].faces) chart_of[f] = c;
    std::vector<double> perimeter(charts.size(), 0.0);
    std::map<std::pair<uint32_t, uint32_t>, double> shared;
    for (uint32_t f = 0; f < nf; ++f) {
      const uint32_t a = chart_of[f];
      if (a == kNone || charts[a].uv.empty()) continue;
      const Tri& t = mesh.triangles[f];
      for (int k = 0; k < 3; ++k) {
        const double len = length(to_double(mesh.positions[t[k]]) - to_double(mesh.positions[t[(k + 1) % 3]]));
        const uint32_t o = cx.topo.opposite[3 * size_t(f) + k];
        const uint32_t b = o == kNone ? kNone : chart_of[o / 3];
        if (b == a) continue;
        perimeter[a] += len;
        if (b != kNone && b > a && !charts[b].uv.empty() && charts[a].block == charts[b].block) shared[{a, b}] += len;
      }
    }
    struct Pair {
      double score;
      uint32_t a, b;
    };
    std::vector<Pair> pairs;
    for (const auto& [ab, len] : shared) {
      const auto key = std::minmax(charts[ab.first].faces.front(), charts[ab.second].faces.front());
      if (failed.count(key)) continue;
      // The union is a chart that already failed (the two halves of a split): skip the solve, so
      // both may be matched with other neighbours in this round.
      if (std::binary_search(split_failed.begin(), split_failed.end(),
                             charts[ab.first].signature + charts[ab.second].signature))
        continue;
      pairs.push_back({len / std::min(perimeter[ab.first], perimeter[ab.second]), ab.first, ab.second});
    }
    std::stable_sort(pairs.begin(), pairs.end(), [](const Pair& x, const Pair& y) { return x.score > y.score; });
    std::vector<uint8_t> used(charts.size(), 0);
    std::vector<Pair> matching;
    for (const Pair& p : pairs)
      if (p.score > 0.1 && !used[p.a] && !used[p.b]) used[p.a] = used[p.b] = 1, matching.push_back(p);
    if (matching.empty()) break;
    std::vector<std::optional<Flat>> result(matching.size());
    tbb::parallel_for(size_t(0), matching.size(), [&](size_t i) {
      std::vector<uint32_t> faces = charts[matching[i].a].faces;
      faces.insert(faces.end(), charts[matching[i].b].faces.begin(), charts[matching[i].b].faces.end());
      std::sort(faces.begin(), faces.end());
      result[i] = try_flatten(cx, faces, charts[matching[i].a].block);
    });
    uint32_t merged = 0;
    for (size_t i = 0; i < matching.size(); ++i) {
      const Pair& p = matching[i];
      if (!result[i]) {
        failed.insert(std::minmax(charts[p.a].faces.front(), charts[p.b].faces.front()));
        continue;
      }
      charts[p.a] = std::move(*result[i]);
      charts[p.b].faces.clear();
      ++merged;
    }
    std::erase_if(charts, [](const Flat& f) { return f.faces.empty(); });
    merged_total += merged;
    if (merged == 0) break;
  }
  return merged_total;
}

// Below this share of the atlas covered by charts, long charts are cut and packed again.
constexpr double kLowFill = 0.5;

// The charts with every chart longer than max_aspect : 1 cut in pieces (unwrap_impl::cut_long_chart).
// Pieces keep their parent's UVs, so they stay injective with the same distortion; only seams are
// added.
std::vector<Flat> cut_long_charts(const std::vector<Flat>& charts, double max_aspect) {
  std::vector<Flat> out;
  for (const Flat& f : charts) {
    uint32_t n = 1;
    const std::vector<uint32_t> label =
        f.triangles.size() < 2 ? std::vector<uint32_t>() : cut_long_chart(f.uv, f.triangles, max_aspect, &n);
    if (n <= 1) {
      out.push_back(f);
      continue;
    }
    std::vector<Flat> piece(n);
    std::vector<std::vector<uint32_t>> local(n, std::vector<uint32_t>(f.uv.size(), kNone));
    for (size_t i = 0; i < f.faces.size(); ++i) {
      Flat& p = piece[label[i]];
      std::vector<uint32_t>& map = local[label[i]];
      Tri t;
      for (int k = 0; k < 3; ++k) {
        uint32_t& v = map[f.triangles[i][k]];
        if (v == kNone) v = uint32_t(p.uv.size()), p.uv.push_back(f.uv[f.triangles[i][k]]);
        t[k] = v;
      }
      p.faces.push_back(f.faces[i]);
      p.triangles.push_back(t);
      p.block = f.block;
    }
    for (Flat& p : piece) out.push_back(std::move(p));
  }
  return out;
}

// A degenerate triangle gets its own small right triangle of `size` mesh units, so it has area in
// UV space and a winding.
void degenerate_chart(Flat& f, double size) {
  f.triangles = {Tri{0, 1, 2}};
  f.uv = {{0, 0}, {size, 0}, {0, size}};
}

}  // namespace

UnwrapReport unwrap(Mesh& mesh, const UnwrapOptions& options, const ProgressCallback& progress) {
  if (mesh.triangles.empty()) throw Error("mesh has no triangles to unwrap");
  UnwrapReport result;
  Timer timer;
  report(progress, "charts", 0);
  const Topology topo = build_topology(mesh);
  const FaceGeometry geo = face_geometry(mesh);
  const uint32_t nf = uint32_t(mesh.triangles.size());

  // Initial charts, each tagged with its block (user segment or 0).
  FaceGroups groups;
  std::vector<std::vector<uint32_t>> initial;
  switch (options.charts.source) {
    case ChartOptions::Source::automatic:
      initial = grow_charts(mesh, topo, geo, groups, options.charts);
      break;
    case ChartOptions::Source::segments:
      if (mesh.face_segment.empty()) throw Error("the mesh has no segments (groups, materials or face labels)");
      groups.assign(mesh.face_segment.begin(), mesh.face_segment.end());
      initial = connected_groups(topo, geo, groups);
      break;
    // (segments whose part does not flatten as one chart are cut or split inside it, below)
    case ChartOptions::Source::seams: {
      if (mesh.uv.empty()) throw Error("the mesh has no UVs whose seams could be kept");
      std::vector<uint32_t> face_chart;
      uv_chart_count(mesh, topo, &face_chart);
      groups = std::move(face_chart);
      initial = connected_groups(topo, geo, groups);
      break;
    }
  }
  timer.stage(result, "charts");

  // Flatten every chart (in parallel; each chart's result is deterministic).
  report(progress, "flatten", 0);
  const Context cx{mesh, topo, geo, options};
  std::vector<std::vector<Flat>> flats(initial.size());
  std::vector<ChartStats> stats(initial.size());
  if (options.charts.source == ChartOptions::Source::segments) {
    tbb::parallel_for(size_t(0), initial.size(), [&](size_t i) {
      const uint32_t block = groups[initial[i][0]];
      flatten_segment(cx, std::move(initial[i]), block, flats[i], stats[i]);
    });
  } else {
    tbb::parallel_for(size_t(0), initial.size(), [&](size_t i) {
      const uint32_t block = groups.empty() ? 0 : groups[initial[i][0]];
      flatten_or_split(cx, std::move(initial[i]), block, flats[i], stats[i]);
    });
  }
  std::vector<Flat> charts;
  std::vector<uint64_t> split_failed;
  for (size_t i = 0; i < flats.size(); ++i) {
    result.split_charts += stats[i].splits;
    result.repaired_charts += stats[i].repairs;
    result.cut_charts += stats[i].cuts;
    split_failed.insert(split_failed.end(), stats[i].failed.begin(), stats[i].failed.end());
    for (Flat& f : flats[i]) charts.push_back(std::move(f));
  }
  std::sort(split_failed.begin(), split_failed.end());
  merge_charts(cx, charts, options.charts.merge_rounds, split_failed);
  double mean_area = 0;
  uint32_t good = 0;
  for (uint32_t f = 0; f < nf; ++f)
    if (!geo.degenerate[f]) mean_area += geo.area[f], ++good;
  const double tiny = good ? 0.5 * std::sqrt(mean_area / good) : 1.0;
  for (uint32_t f = 0; f < nf; ++f)
    if (geo.degenerate[f]) {
      Flat d;
      d.faces = {f};
      d.block = groups.empty() ? 0 : groups[f];
      charts.push_back(std::move(d));
    }
  for (Flat& f : charts)
    if (f.uv.empty()) degenerate_chart(f, tiny);
  timer.stage(result, "flatten");

  // Pack. When the atlas stays mostly empty because of long charts, they are cut across their
  // long axis (pieces keep their UVs) and packed again; the fuller packing is kept.
  report(progress, "pack", 0);
  const bool by_block = options.charts.source != ChartOptions::Source::automatic;
  auto pack_all = [&](std::vector<Flat>& list) {
    std::vector<PackChart> pack;
    pack.reserve(list.size());
    for (Flat& f : list) pack.push_back({&f.uv, &f.triangles, f.block});
    return pack_charts(pack, options.pack, by_block);
  };
  std::vector<std::vector<Vec2d>> flat_uv;  // the charts' own UVs, kept for a second packing
  // (automatic charts only: segments keep as few charts as possible, seams keep the mesh's seams)
  if (options.charts.max_chart_aspect > 0 && options.pack.texel_density <= 0 && !by_block)
    for (const Flat& f : charts) flat_uv.push_back(f.uv);
  PackResult packed = pack_all(charts);
  if (!flat_uv.empty() && packed.fill < kLowFill && packed.max_aspect > options.charts.max_chart_aspect) {
    for (size_t c = 0; c < charts.size(); ++c) std::swap(charts[c].uv, flat_uv[c]);  // flat_uv: the packed UVs
    std::vector<Flat> cut = cut_long_charts(charts, options.charts.max_chart_aspect);
    PackResult again = pack_all(cut);
    if (again.fill > packed.fill) {
      result.aspect_cuts = uint32_t(cut.size() - charts.size());
      charts = std::move(cut);
      packed = std::move(again);
    } else {
      for (size_t c = 0; c < charts.size(); ++c) std::swap(charts[c].uv, flat_uv[c]);
    }
  }
  result.max_chart_aspect = packed.max_aspect;
  result.fill = packed.fill;
  timer.stage(result, "pack");

  // Write the atlas into the mesh: one UV value per chart-local vertex.
  mesh.uv.values.clear();
  mesh.uv.index.assign(nf, Tri{0, 0, 0});
  mesh.face_chart.assign(nf, 0);
  for (uint32_t c = 0; c < charts.size(); ++c) {
    const Flat& f = charts[c];
    const uint32_t base = uint32_t(mesh.uv.values.size());
    // Atlas k occupies the UDIM tile u in [k, k+1] (a single atlas is the unit square).
    const double tile = packed.chart_atlas.empty() ? 0.0 : double(packed.chart_atlas[c]);
    for (Vec2d p : f.uv) mesh.uv.values.push_back({float(p.x + tile), float(p.y)});
    for (size_t i = 0; i < f.faces.size(); ++i) {
      const Tri& t = f.triangles[i];
      mesh.uv.index[f.faces[i]] = {base + t[0], base + t[1], base + t[2]};
      mesh.face_chart[f.faces[i]] = int32_t(c);
    }
  }
  result.charts = uint32_t(charts.size());
  result.atlases = packed.atlases;
  result.texel_density = packed.texel_density;
  result.chart_atlas = packed.chart_atlas;
  timer.stage(result, "write");
  report(progress, "pack", 1);
  return result;
}

}  // namespace texforge
