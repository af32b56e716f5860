// texforge unwrap IN -o OUT: charts, flattening, packing; optional checker texture, layout picture
// and distortion report.
#include <CLI/CLI.hpp>

#include <cctype>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <map>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "apps/commands.hpp"
#include "core/error.hpp"
#include "core/file.hpp"
#include "io/io.hpp"
#include "unwrap/unwrap.hpp"

namespace texforge::cli {

namespace {

// Attaches `image` as the base colour texture of every material (adding one material and one
// segment when the mesh has none), embedded as PNG bytes.
void attach_checker(Mesh& m, const Image& image) {
  Texture t;
  t.uri = "checker.png";
  t.mime_type = "image/png";
  t.data = io::encode_image(image, ".png");
  m.textures.push_back(std::move(t));
  const int32_t tex = int32_t(m.textures.size() - 1);
  if (m.materials.empty()) {
    Material mat;
    mat.name = "checker";
    m.materials.push_back(mat);
    if (m.segments.empty()) {
      m.segments.push_back({"mesh", 0});
      m.face_segment.assign(m.triangles.size(), 0);
    }
    for (Segment& s : m.segments)
      if (s.material < 0) s.material = 0;
  }
  for (Material& mat : m.materials) mat.base_color_texture = tex;
}

// One integer label per line, in triangle order (blank lines and '#' comment lines are skipped);
// labels become segments named "label N". A line is a record: "3 4" is an error, not two labels.
void read_face_labels(const std::string& path, Mesh& m) {
  const std::vector<char> bytes = read_file(path);
  std::vector<int64_t> labels;
  const char* p = bytes.data();
  const char* end = p + bytes.size();
  uint64_t line = 0;
  auto blank = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; };
  while (p < end) {
    ++line;
    const char* nl = static_cast<const char*>(std::memchr(p, '\n', size_t(end - p)));
    const char* e = nl ? nl : end;
    while (p < e && blank(*p)) ++p;
    if (p < e && *p != '#') {
      int64_t v = 0;
      const char* b = p < e && *p == '+' ? p + 1 : p;
      const auto r = std::from_chars(b, e, v);
      if (r.ec != std::errc() || (r.ptr < e && !blank(*r.ptr)))
        throw Error::at_line(path, line, "expected an integer face label");
      const char* q = r.ptr;
      while (q < e && blank(*q)) ++q;
      if (q < e) throw Error::at_line(path, line, "expected one face label per line, found more");
      labels.push_back(v);
    }
    p = nl ? nl + 1 : end;
  }
  if (labels.size() != m.triangles.size())
    throw Error(path, std::to_string(labels.size()) + " labels for " + std::to_string(m.triangles.size()) + " triangles");
  std::map<int64_t, int32_t> ids;
  m.segments.clear();
  m.face_segment.resize(labels.size());
  for (size_t f = 0; f < labels.size(); ++f) {
    auto [it, fresh] = ids.emplace(labels[f], int32_t(ids.size()));
    if (fresh) m.segments.push_back({"label " + std::to_string(labels[f]), -1});
    m.face_segment[f] = it->second;
  }
}

}  // namespace

namespace {

// The options of texforge unwrap but INPUT, -o and --web: the one definition the CLI and the
// Python module (unwrap_in_memory) parse.
struct UnwrapCommandOptions {
  std::string method = "lscm", charts = "auto", report, layout;
  std::string checker, labels;
  UnwrapOptions u;
  int layout_size = 2048;
  bool json = false, layout_opaque = false;
};

void add_unwrap_options(CLI::App& app, const std::shared_ptr<UnwrapCommandOptions>& o) {
  std::string methods;
  for (std::string_view n : flatten_method_names()) methods += (methods.empty() ? "" : ", ") + std::string(n);
  app.add_option("--method", o->method, "Flattening method: " + methods)->capture_default_str();
  app.add_option("--charts", o->charts, "Chart source: auto, segments (groups/materials/labels), seams (keep UV seams)")
      ->check(CLI::IsMember({"auto", "segments", "seams"}))
      ->capture_default_str();
  app.add_option("--labels", o->labels, "Text file with one segment label (integer) per line, one line per triangle; implies --charts segments");
  app.add_option("--max-angle", o->u.charts.max_normal_deviation_deg, "Largest normal deviation inside a chart (degrees)")
      ->check(CLI::Range(1.0, 179.0))
      ->capture_default_str();
  app.add_option("--max-stretch", o->u.charts.max_stretch, "Split charts whose L2 stretch exceeds this")
      ->check(CLI::Range(1.0, 1e9))
      ->capture_default_str();
  app.add_option("--max-chart-aspect", o->u.charts.max_chart_aspect,
                 "Automatic charts: when they fill less than half of the atlas, cut charts longer than this (long / short side) "
                 "across and pack again (0 = never)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--max-angle-rms", o->u.charts.max_angle_rms_deg,
                 "Split charts whose angle distortion RMS exceeds this (degrees; 0 = no limit)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--segment-max-angle-rms", o->u.charts.segment_max_angle_rms_deg,
                 "--charts segments: keep a segment part as one chart (a disk, or a cylinder opened by one cut) when "
                 "its angle distortion RMS is at most this, else split it in two (degrees; 0 = no angle limit; "
                 "with --segment-max-stretch 0 too: one chart whenever the flattening is valid)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--segment-max-stretch", o->u.charts.segment_max_stretch,
                 "--charts segments: and its L2 stretch at most this, so texel density stays even (0 = no limit)")
      ->check(CLI::Range(0.0, 1000.0))
      ->capture_default_str();
  app.add_option("--resolution", o->u.pack.resolution, "Atlas width and height in texels")
      ->check(CLI::Range(8, 65536))
      ->capture_default_str();
  app.add_option("--texel-density", o->u.pack.texel_density, "Texels per mesh unit (default: as large as fits)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--padding", o->u.pack.padding, "Free texels between charts")->check(CLI::Range(0, 64))->capture_default_str();
  app.add_option("--max-atlases", o->u.pack.max_atlases, "Atlases to use when one is full")
      ->check(CLI::Range(1, 1024))
      ->capture_default_str();
  app.add_option("--axis", [o](const CLI::results_t& r) {
       if (r.size() != 3) return false;
       o->u.flatten.axis = {std::stod(r[0]), std::stod(r[1]), std::stod(r[2])};
       return true;
     }, "planar: projection axis X Y Z (default: best-fit plane per chart)")->expected(3);
  app.add_option("--eye", [o](const CLI::results_t& r) {
       if (r.size() != 3) return false;
       o->u.flatten.eye = {std::stod(r[0]), std::stod(r[1]), std::stod(r[2])};
       return true;
     }, "perspective: eye point X Y Z")->expected(3);
  app.add_option("--iterations", o->u.flatten.iterations, "Iterations of iterative methods (0 = method default)");
  app.add_option("--report", o->report, "Write a JSON report (distortion per mesh and chart, times)");
  app.add_option("--checker", o->checker, "Attach a checkerboard texture of this many squares (e.g. 32)")
      ->expected(0, 1)
      ->default_str("32");
  app.add_option("--layout", o->layout, "Draw the UV layout into this PNG");
  app.add_option("--layout-size", o->layout_size, "Layout picture size in pixels")->check(CLI::Range(16, 16384));
  app.add_flag("--layout-opaque", o->layout_opaque,
               "Layout picture on white without the triangle wireframe (default: RGBA, transparent background, "
               "wireframe)");
  app.add_flag("--json", o->json, "Print the report as JSON on stdout");
}

// Everything texforge unwrap does between reading INPUT and writing -o, plus the layout picture
// and the --report file; the report JSON is returned without "input"/"output".
nlohmann::ordered_json unwrap_mesh(Mesh& mesh, UnwrapCommandOptions& o, bool checker, const std::string& input,
                                   const std::string& output, const ProgressCallback& progress, bool keep_charts) {
  const std::optional<FlattenMethod> method = parse_flatten_method(o.method);
  if (!method) throw Error("unknown --method '" + o.method + "'");
  o.u.flatten.method = *method;
  o.u.charts.source = o.charts == "segments" ? ChartOptions::Source::segments
                      : o.charts == "seams"  ? ChartOptions::Source::seams
                                             : ChartOptions::Source::automatic;
  if (mesh.triangles.empty()) throw Error(input, "mesh has no triangles to unwrap");
  if (!o.labels.empty()) {
    read_face_labels(o.labels, mesh);
    o.u.charts.source = ChartOptions::Source::segments;
  }
  const UnwrapReport ur = unwrap(mesh, o.u, progress);
  if (checker) {
    const int squares = o.checker.empty() ? 32 : std::stoi(o.checker);
    attach_checker(mesh, checker_texture(1024, std::max(1, squares)));
  }
  std::optional<DistortionReport> dr;
  if (!o.report.empty() || o.json) dr = measure_distortion(mesh);
  // The charts are implicit in the UV seams; no output format stores the ids.
  std::vector<int32_t> charts = std::move(mesh.face_chart);
  mesh.face_chart.clear();
  if (!o.layout.empty()) {
    LayoutOptions lo;
    lo.transparent = lo.wireframe = !o.layout_opaque;
    io::write_image(draw_uv_layout(mesh, o.layout_size, lo), o.layout);
  }
  if (keep_charts) mesh.face_chart = std::move(charts);

  nlohmann::ordered_json j;
  if (!input.empty()) j["input"] = input;
  if (!output.empty()) j["output"] = output;
  j["method"] = o.method;
  j["charts"] = ur.charts;
  j["atlases"] = ur.atlases;
  j["resolution"] = o.u.pack.resolution;
  j["texel_density"] = ur.texel_density;
  j["split_charts"] = ur.split_charts;
  j["repaired_charts"] = ur.repaired_charts;
  j["cut_charts"] = ur.cut_charts;
  j["aspect_cuts"] = ur.aspect_cuts;
  j["max_chart_aspect"] = ur.max_chart_aspect;
  j["fill"] = ur.fill;
  nlohmann::ordered_json times = nlohmann::ordered_json::object();
  double total = 0;
  for (const StageTime& t : ur.times) times[t.stage] = t.seconds, total += t.seconds;
  times["total"] = total;
  j["seconds"] = times;
  if (dr) j["distortion"] = distortion_json(output, mesh, *dr);
  if (!o.report.empty()) {
    const std::string text = j.dump(1) + "\n";
    write_file_atomic(o.report, text.data(), text.size());
  }
  return j;
}

}  // namespace

nlohmann::ordered_json unwrap_in_memory(Mesh& mesh, const std::vector<std::string>& args, bool keep_charts) {
  CLI::App app{"texforge unwrap (in-process)"};
  app.name("unwrap");
  auto o = std::make_shared<UnwrapCommandOptions>();
  add_unwrap_options(app, o);
  std::vector<std::string> reversed(args.rbegin(), args.rend());  // CLI11 takes a vector back to front
  app.parse(reversed);
  // --json: the distortion is measured; nothing is printed in-process, the report is returned.
  return unwrap_mesh(mesh, *o, app.count("--checker") > 0, {}, {}, progress_bar(GlobalOptions{}), keep_charts);
}

Run add_unwrap(CLI::App& app, const GlobalOptions& g) {
  struct Opts {
    bool web = false;  // --web (apps/optimize.cpp)
    std::string input, output;
  };
  auto o = std::make_shared<Opts>();
  auto u = std::make_shared<UnwrapCommandOptions>();
  add_web_flag(app, o->web);
  app.add_option("INPUT", o->input, "Input mesh (.obj .ply .off .stl .wrl .gltf .glb)")->required();
  app.add_option("-o,--output", o->output, "Output mesh with UVs (.obj .ply .gltf .glb)")->required();
  add_unwrap_options(app, u);
  return [o, u, &g, &app]() {
    if (!io::mesh_format_from_path(o->output))
      throw UsageError(o->output, "unknown output extension (expected .obj .ply .gltf or .glb)");
    const std::optional<FlattenMethod> method = parse_flatten_method(u->method);
    if (!method) throw UsageError("unknown --method '" + u->method + "'");
    const ProgressCallback progress = progress_bar(g);
    io::ReadReport rr;
    Mesh mesh = io::read_mesh(o->input, &rr);
    for (const std::string& w : rr.warnings) print_warning(w);
    nlohmann::ordered_json j = unwrap_mesh(mesh, *u, app.count("--checker") > 0, o->input, o->output, progress, false);
    io::WriteReport wr;
    write_output_mesh(mesh, o->output, {}, &wr, o->web);
    for (const std::string& w : wr.warnings) print_warning(w);
    if (u->json) {
      j["distortion"].erase("per_chart");
      std::printf("%s\n", j.dump(1).c_str());
    } else if (!g.quiet) {
      std::string stages;
      for (const auto& [stage, seconds] : j["seconds"].items())
        if (stage != "total") stages += " " + stage + " " + std::to_string(int(seconds.get<double>() * 1000)) + " ms";
      std::fprintf(stderr, "wrote %s: %u charts in %u atlas(es), %.3f s (%s)\n", o->output.c_str(),
                   j["charts"].get<uint32_t>(), j["atlases"].get<uint32_t>(), j["seconds"]["total"].get<double>(),
                   stages.c_str() + 1);
    }
    return 0;
  };
}

}  // namespace texforge::cli
