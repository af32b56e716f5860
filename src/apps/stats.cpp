// texforge stats MESH [--json] [--resolution N]: UV distortion and packing report of a mesh's UVs
// (measure_distortion; the definitions are those of ../shared/tools/uvmetrics.py).
#include <CLI/CLI.hpp>

#include <cstdio>
#include <nlohmann/json.hpp>

#include "apps/commands.hpp"
#include "core/error.hpp"
#include "io/io.hpp"
#include "unwrap/unwrap.hpp"

namespace texforge::cli {
namespace {

void put_stats(nlohmann::ordered_json& j, const DistortionStats& s) {
  j["faces"] = s.faces;
  j["angle_rms_deg"] = s.angle_rms_deg;
  j["angle_max_deg"] = s.angle_max_deg;
  j["l2_stretch"] = s.l2_stretch;
  j["linf_stretch"] = s.linf_stretch;
  j["area_distortion"] = s.area_distortion;
  j["flipped"] = s.flipped;
  j["mirrored_faces"] = s.mirrored_faces;
  j["degenerate_uv"] = s.degenerate_uv;
}

}  // namespace

// Top-level keys use uvmetrics' names where the quantity is the same ("charts" is the count).
nlohmann::ordered_json distortion_json(const std::string& path, const Mesh& m, const DistortionReport& r) {
  nlohmann::ordered_json j;
  j["file"] = path;
  j["vertices"] = m.positions.size();
  j["uv_vertices"] = m.uv.values.size();
  put_stats(j, r.mesh);
  j["charts"] = r.chart_count;
  j["uv_in_unit_square"] = r.uv_in_unit_square;
  j["raster_res"] = r.raster_resolution;
  j["utilization"] = r.utilization;
  j["overlap_texels"] = r.overlap_texels;
  j["overlap_fraction"] = r.overlap_fraction;
  j["seam_ratio"] = r.seam_ratio;
  j["chart_source"] = m.face_chart.empty() ? "uv_edges" : "face_chart";
  nlohmann::ordered_json charts = nlohmann::ordered_json::array();
  for (const ChartReport& c : r.charts) {
    nlohmann::ordered_json cj;
    cj["id"] = c.id;
    cj["atlas"] = c.atlas;
    cj["segment"] = c.segment;
    put_stats(cj, c.stats);
    charts.push_back(std::move(cj));
  }
  j["per_chart"] = std::move(charts);
  return j;
}

namespace {

void print_text(const std::string& path, const DistortionReport& r) {
  const DistortionStats& s = r.mesh;
  std::printf("%s: %u triangles, %u UV charts\n", path.c_str(), s.faces, r.chart_count);
  std::printf("  angle error: rms %.3f deg, max %.3f deg\n", s.angle_rms_deg, s.angle_max_deg);
  std::printf("  stretch: L2 %.4f, Linf %.4f (1 = none); area distortion %.4f\n", s.l2_stretch, s.linf_stretch,
              s.area_distortion);
  std::printf("  flipped %u, mirrored %u, degenerate %u triangles\n", s.flipped, s.mirrored_faces, s.degenerate_uv);
  std::printf("  atlas %u x %u: utilization %.2f%%, overlap %llu texels (%.3f%% of covered)%s\n", r.raster_resolution,
              r.raster_resolution, 100 * r.utilization, static_cast<unsigned long long>(r.overlap_texels),
              100 * r.overlap_fraction, r.uv_in_unit_square ? "" : "; UVs outside [0,1]^2");
  std::printf("  seams: %.2f%% of the 3D edge length\n", 100 * r.seam_ratio);
  // The worst chart by L2 stretch, when there are several: where to look first.
  const ChartReport* worst = nullptr;
  for (const ChartReport& c : r.charts)
    if (!worst || c.stats.l2_stretch > worst->stats.l2_stretch) worst = &c;
  if (worst && r.charts.size() > 1)
    std::printf("  most stretched chart: %u (%u triangles, L2 %.4f, angle rms %.3f deg)\n", worst->id,
                worst->stats.faces, worst->stats.l2_stretch, worst->stats.angle_rms_deg);
}

}  // namespace

namespace {

// The options of texforge stats but MESH: the one definition the CLI and stats_in_memory parse.
struct StatsOptions {
  bool json = false;
  uint32_t resolution = 2048;
};

void add_stats_options(CLI::App& app, StatsOptions& o) {
  app.add_flag("--json", o.json, "Print a JSON report (with one entry per chart) instead of text");
  app.add_option("--resolution", o.resolution, "Raster size for overlap and utilization (texels per side)")
      ->check(CLI::Range(1u, 16384u));
}

DistortionReport measure(const std::string& name, const Mesh& mesh, uint32_t resolution) {
  if (mesh.uv.empty()) throw Error(name, "mesh has no UVs (texture coordinates)");
  try {
    return measure_distortion(mesh, resolution);
  } catch (const Error& e) {
    throw Error(name, e.message());
  }
}

}  // namespace

nlohmann::ordered_json stats_in_memory(const Mesh& mesh, const std::vector<std::string>& args) {
  CLI::App app{"texforge stats (in-process)"};
  app.name("stats");
  StatsOptions o;
  add_stats_options(app, o);
  std::vector<std::string> reversed(args.rbegin(), args.rend());  // CLI11 takes a vector back to front
  app.parse(reversed);
  return distortion_json("", mesh, measure("mesh", mesh, o.resolution));
}

Run add_stats(CLI::App& app, const GlobalOptions&) {
  struct Opts {
    std::string input;
    StatsOptions s;
  };
  auto o = std::make_shared<Opts>();
  app.add_option("MESH", o->input, "Mesh file with UVs (.obj .ply .off .stl .wrl .gltf .glb)")->required();
  add_stats_options(app, o->s);
  return [o]() {
    io::ReadReport report;
    const Mesh mesh = io::read_mesh(o->input, &report);
    const DistortionReport r = measure(o->input, mesh, o->s.resolution);
    if (o->s.json) {
      std::printf("%s\n", distortion_json(o->input, mesh, r).dump(2).c_str());
    } else {
      for (const std::string& w : report.warnings) print_warning(w);
      print_text(o->input, r);
    }
    return 0;
  };
}

}  // namespace texforge::cli
