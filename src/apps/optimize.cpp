// texforge optimize IN -o OUT.glb: a compact GLB for the web (quantized, meshopt-compressed
// geometry; textures resized to the density the mesh needs and re-encoded), and the --web hook
// every command that writes a GLB shares (write_output_mesh).
#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "apps/commands.hpp"
#include "core/error.hpp"
#include "core/file.hpp"
#include "io/io.hpp"
#include "optimize/optimize.hpp"

namespace texforge::cli {

namespace {

namespace fs = std::filesystem;

std::string human(uint64_t n) {
  char buf[32];
  if (n >= 1000000) std::snprintf(buf, sizeof buf, "%.2f MB", double(n) / 1e6);
  else if (n >= 1000) std::snprintf(buf, sizeof buf, "%.1f kB", double(n) / 1e3);
  else std::snprintf(buf, sizeof buf, "%llu B", static_cast<unsigned long long>(n));
  return buf;
}

std::string short_mime(const std::string& m) { return m.rfind("image/", 0) == 0 ? m.substr(6) : m; }

nlohmann::ordered_json report_json(const std::string& in, const std::string& out, const std::string& preset,
                                   const optimize::OptimizeOptions& o, const optimize::OptimizeReport& r) {
  nlohmann::ordered_json j;
  j["input"] = in;
  j["output"] = out;
  j["preset"] = preset;
  j["texture_format"] = optimize::texture_format_name(o.texture_format);
  j["texture_quality"] = o.texture_quality;
  j["normal_quality"] = o.normal_quality;
  j["screen_pixels"] = o.screen_pixels;
  j["position_bits"] = o.position_bits;
  j["meshopt"] = o.meshopt;
  j["geometry"] = o.draco ? "draco" : o.meshopt ? "meshopt" : "none";
  j["bytes_before"] = r.bytes_before;
  j["bytes_after"] = r.bytes_after;
  j["ratio"] = r.bytes_before ? double(r.bytes_after) / double(r.bytes_before) : 0.0;
  j["primitives_optimized"] = r.primitives_optimized;
  j["primitives_kept"] = r.primitives_kept;
  j["extensions_used"] = r.extensions_used;
  nlohmann::ordered_json parts = nlohmann::ordered_json::array();
  for (const optimize::PartSize& p : r.parts) {
    nlohmann::ordered_json x = {{"part", p.part}, {"kind", p.kind}, {"bytes_before", p.bytes_before}, {"bytes_after", p.bytes_after}};
    if (p.kind == "image") {
      x["role"] = p.role;
      x["before"] = {{"mime", p.mime_before}, {"width", p.width_before}, {"height", p.height_before}};
      x["after"] = {{"mime", p.mime_after}, {"width", p.width_after}, {"height", p.height_after}};
    }
    parts.push_back(x);
  }
  j["parts"] = parts;
  j["warnings"] = r.warnings;
  return j;
}

void print_report(const optimize::OptimizeReport& r) {
  std::fprintf(stderr, "%-34s %12s %12s\n", "part", "before", "after");
  for (const optimize::PartSize& p : r.parts) {
    std::string label = p.part;
    if (label.size() > 34) label = label.substr(0, 31) + "...";
    std::fprintf(stderr, "%-34s %12s %12s", label.c_str(), human(p.bytes_before).c_str(), human(p.bytes_after).c_str());
    if (p.kind == "image")
      std::fprintf(stderr, "  %s %dx%d %s -> %dx%d %s", p.role.c_str(), p.width_before, p.height_before, short_mime(p.mime_before).c_str(),
                   p.width_after, p.height_after, short_mime(p.mime_after).c_str());
    std::fprintf(stderr, "\n");
  }
  std::fprintf(stderr, "%-34s %12s %12s  (%.1f%%)\n", "file", human(r.bytes_before).c_str(), human(r.bytes_after).c_str(),
               r.bytes_before ? 100.0 * double(r.bytes_after) / double(r.bytes_before) : 0.0);
}

// The optimized GLB of a mesh file: glTF/GLB documents as they are (keeping whatever they hold),
// other formats through read_mesh and the GLB texforge would write.
std::vector<uint8_t> optimize_file(const std::string& in, const optimize::OptimizeOptions& o, optimize::OptimizeReport& r) {
  const auto fmt = io::mesh_format_from_path(in);
  if (!fmt) throw Error(in, "unknown mesh file extension (expected .obj .ply .off .stl .wrl .gltf or .glb)");
  if (*fmt == io::MeshFormat::glb || *fmt == io::MeshFormat::gltf) {
    const std::vector<char> bytes = read_file(in);
    const std::string dir = fs::path(in).parent_path().empty() ? "." : fs::path(in).parent_path().string();
    return optimize::optimize_gltf({reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size()}, *fmt == io::MeshFormat::glb, in, dir, o, &r);
  }
  io::ReadReport rr;
  const Mesh mesh = io::read_mesh(in, &rr);
  for (const std::string& w : rr.warnings) print_warning(w);
  io::WriteReport wr;
  const std::vector<uint8_t> glb = io::glb_bytes(mesh, &wr);
  for (const std::string& w : wr.warnings) print_warning(in + ": " + w);
  std::vector<uint8_t> out = optimize::optimize_gltf(glb, true, in, "", o, &r);
  r.bytes_before = glb.size();  // the GLB texforge would write for this mesh
  return out;
}

}  // namespace

void add_web_flag(CLI::App& app, bool& web) {
  app.add_flag("--web", web, "Write the GLB through texforge optimize's web preset (quantized, meshopt, WebP textures)");
}

void write_output_mesh(const Mesh& mesh, const std::string& path, const io::WriteOptions& wo, io::WriteReport* wr, bool web) {
  if (!web) return io::write_mesh(mesh, path, wo, wr);
  if (io::mesh_format_from_path(path) != io::MeshFormat::glb) throw UsageError(path, "--web writes a GLB: the output must end in .glb");
  io::WriteReport local;
  io::WriteReport& r = wr ? *wr : local;
  const std::vector<uint8_t> glb = io::glb_bytes(mesh, &r);
  optimize::OptimizeReport orep;
  const std::vector<uint8_t> out = optimize::optimize_gltf(glb, true, path, "", optimize::preset_options(optimize::Preset::web), &orep);
  for (const std::string& w : orep.warnings) r.warnings.push_back(w);
  write_file_atomic(path, out.data(), out.size());
  r.files_written.insert(r.files_written.begin(), path);
}

Run add_optimize(CLI::App& app, const GlobalOptions& g) {
  struct Opts {
    std::string input, output, preset = "web", report, texture_format, geometry;
    int lods = 0;
    int texture_quality = -1, normal_quality = -1, max_texture_size = -1, screen_pixels = -1, position_bits = -1, normal_bits = -1;
    bool no_meshopt = false, no_quantize = false, no_reorder = false, webp_fallback = false, json = false;
  };
  auto o = std::make_shared<Opts>();
  app.add_option("INPUT", o->input, "Input mesh (.glb .gltf keep everything they hold; .obj .ply .off .stl .wrl are read first)")->required();
  app.add_option("-o,--output", o->output, "Output GLB")->required();
  app.add_option("--preset", o->preset,
                 "web: 14-bit positions, meshopt, WebP textures at quality 80 (normal maps 90) sized for a 2048-px view, at most 2048; "
                 "archive: 16-bit positions, meshopt, textures kept")
      ->capture_default_str();
  app.add_option("--texture-format", o->texture_format, "webp (EXT_texture_webp), jpeg, png or keep (normal maps stay lossless)");
  app.add_option("--texture-quality", o->texture_quality, "Lossy texture quality, 1..100")->check(CLI::Range(1, 100));
  app.add_option("--normal-quality", o->normal_quality, "Normal maps as WebP at this quality (0 = lossless; JPEG/PNG output: PNG)")
      ->check(CLI::Range(0, 100));
  app.add_option("--max-texture-size", o->max_texture_size, "Halve textures until their longest side is at most this (0 = no limit)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--screen-pixels", o->screen_pixels,
                 "Texel density rule: the model's diagonal shown across this many pixels; textures are halved while they still "
                 "give a texel per pixel (0 = no density resizing)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--position-bits", o->position_bits, "Position quantization bits, 1..16")->check(CLI::Range(1, 16));
  app.add_option("--normal-bits", o->normal_bits, "Normal/tangent quantization bits, 2..8")->check(CLI::Range(2, 8));
  app.add_option("--geometry", o->geometry,
                 "Geometry compression: meshopt (KHR_mesh_quantization + EXT_meshopt_compression, the default), draco "
                 "(KHR_draco_mesh_compression per primitive; primitives sharing vertex data fall back to meshopt) or none");
  app.add_flag("--no-meshopt", o->no_meshopt, "No EXT_meshopt_compression (the same as --geometry none)");
  app.add_flag("--no-quantize", o->no_quantize, "No KHR_mesh_quantization (float attributes)");
  app.add_flag("--no-reorder", o->no_reorder, "Keep the vertex and triangle order");
  app.add_flag("--webp-fallback", o->webp_fallback, "Keep a JPEG/PNG image beside each WebP one (EXT_texture_webp not required)");
  app.add_option("--lods", o->lods,
                 "Also write N levels of detail beside OUT: OUT.lod1.glb, OUT.lod2.glb, ... with about 1/2, 1/4, ... of the "
                 "triangles (meshoptimizer simplification within 5% of the mesh's extent), the same textures")
      ->check(CLI::Range(0, 4));
  app.add_option("--report", o->report, "Write the JSON size report to this file");
  app.add_flag("--json", o->json, "Print the JSON size report on stdout");
  return [o, &g]() {
    if (io::mesh_format_from_path(o->output) != io::MeshFormat::glb) throw UsageError(o->output, "texforge optimize writes a GLB: the output must end in .glb");
    optimize::OptimizeOptions opt;
    try {  // option text only: a bad name is a usage error
      opt = optimize::preset_options(optimize::parse_preset(o->preset));
      if (!o->texture_format.empty()) opt.texture_format = optimize::parse_texture_format(o->texture_format);
    } catch (const Error& e) {
      throw UsageError(e.what());
    }
    if (o->texture_quality != -1) opt.texture_quality = o->texture_quality;
    if (o->normal_quality != -1) opt.normal_quality = o->normal_quality;
    if (o->max_texture_size != -1) opt.max_texture_size = o->max_texture_size;
    if (o->screen_pixels != -1) {
      if (o->screen_pixels < 0) throw UsageError("--screen-pixels must be >= 0");
      opt.screen_pixels = o->screen_pixels;
    }
    if (o->position_bits != -1) opt.position_bits = o->position_bits;
    if (o->normal_bits != -1) opt.normal_bits = o->normal_bits;
    if (o->no_meshopt) opt.meshopt = false;
    if (o->geometry == "draco") opt.draco = true;
    else if (o->geometry == "none") opt.meshopt = false;
    else if (!o->geometry.empty() && o->geometry != "meshopt")
      throw UsageError("--geometry: unknown value '" + o->geometry + "' (expected meshopt, draco or none)");
    if (opt.draco && o->no_meshopt) throw UsageError("--geometry draco and --no-meshopt: choose one");
    if (o->no_quantize) opt.quantize = false;
    if (o->no_reorder) opt.reorder = false;
    opt.webp_fallback = o->webp_fallback;
    optimize::OptimizeReport r;
    const std::vector<uint8_t> out = optimize_file(o->input, opt, r);
    for (const std::string& w : r.warnings) print_warning(w);
    write_file_atomic(o->output, out.data(), out.size());
    nlohmann::ordered_json j = report_json(o->input, o->output, o->preset, opt, r);
    // Levels of detail: separate files beside OUT (a viewer picks one by distance or bandwidth).
    const std::string stem = o->output.substr(0, o->output.size() - 4);
    std::vector<std::string> lod_lines;
    for (int k = 1; k <= o->lods; ++k) {
      optimize::OptimizeOptions lo = opt;
      lo.lod_ratio = std::pow(0.5, k);
      optimize::OptimizeReport lr;
      const std::vector<uint8_t> lod = optimize_file(o->input, lo, lr);
      const std::string path = stem + ".lod" + std::to_string(k) + ".glb";
      write_file_atomic(path, lod.data(), lod.size());
      j["lods"].push_back({{"output", path}, {"triangle_ratio", lo.lod_ratio}, {"bytes", lod.size()}});
      lod_lines.push_back("LOD " + std::to_string(k) + " (~1/" + std::to_string(1 << k) + " of the triangles): " + path + ", " + human(lod.size()));
    }
    if (!o->report.empty()) {
      const std::string text = j.dump(2) + "\n";
      write_file_atomic(o->report, text.data(), text.size());
    }
    if (o->json) {
      std::printf("%s\n", j.dump(2).c_str());
    } else if (!g.quiet) {
      print_report(r);
      for (const std::string& l : lod_lines) std::fprintf(stderr, "%s\n", l.c_str());
    }
    return 0;
  };
}

}  // namespace texforge::cli
