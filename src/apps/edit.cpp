// texforge edit MODEL --segment NAME|ID --image PATTERN -o OUT: paints a pattern into one segment
// of the model's base-colour texture, laid on the segment's flattened surface (edit/edit.hpp).
#include <CLI/CLI.hpp>

#include <charconv>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "apps/commands.hpp"
#include "core/error.hpp"
#include "core/file.hpp"
#include "edit/edit.hpp"
#include "io/io.hpp"
#include "unwrap/unwrap.hpp"

namespace texforge::cli {

namespace {

namespace fs = std::filesystem;

// A segment by exact name, else by index.
uint32_t find_segment(const Mesh& m, const std::string& key, const std::string& model) {
  if (m.segments.empty() || m.face_segment.size() != m.triangles.size())
    throw Error(model, "has no segments (make them with texforge unwrap --charts segments or --labels)");
  for (uint32_t i = 0; i < m.segments.size(); ++i)
    if (m.segments[i].name == key) return i;
  uint32_t id = 0;
  const auto r = std::from_chars(key.data(), key.data() + key.size(), id);
  if (r.ec == std::errc{} && r.ptr == key.data() + key.size() && id < m.segments.size()) return id;
  std::string names;
  for (uint32_t i = 0; i < m.segments.size(); ++i)
    names += (i ? ", " : "") + std::to_string(i) + " '" + m.segments[i].name + "'";
  throw Error(model, "no segment '" + key + "' (segments: " + names + ")");
}

Vec2d parse_offset(const std::string& text) {
  const size_t found = text.find(',');
  const bool ok_comma = found != std::string::npos;
  const size_t comma = ok_comma ? found : text.size();  // no pointer arithmetic past the end
  double v[2];
  const char* b[2] = {text.data(), text.data() + std::min(comma + 1, text.size())};
  const char* e[2] = {text.data() + comma, text.data() + text.size()};
  bool ok = ok_comma;
  for (int k = 0; k < 2 && ok; ++k) {
    const auto r = std::from_chars(b[k], e[k], v[k]);
    ok = r.ec == std::errc{} && r.ptr == e[k] && std::isfinite(v[k]);
  }
  if (!ok) throw UsageError("--offset: expected U,V (two numbers), got '" + text + "'");
  return {v[0], v[1]};
}

}  // namespace

Run add_edit(CLI::App& app, const GlobalOptions& g) {
  struct Opts {
    bool web = false;  // --web (apps/optimize.cpp)
    std::string model, output, segment, image, mode = "replace", fit = "tile", space = "surface", offset = "0,0";
    std::string layout, report;
    double scale = 0, rotate = 0;
    int layout_size = 1024;
    bool json = false;
  };
  auto o = std::make_shared<Opts>();
  add_web_flag(app, o->web);
  app.add_option("MODEL", o->model, "Textured mesh with UVs and segments (.glb .gltf .obj)")->required();
  app.add_option("-o,--output", o->output, "Output mesh with the edited texture (.glb .gltf .obj)")->required();
  app.add_option("--segment", o->segment, "Segment to paint: its name or index (texforge info lists them)")->required();
  app.add_option("--image", o->image, "Pattern image (.png .jpg .bmp .tga .tif .exr)")->required();
  app.add_option("--mode", o->mode, "replace, multiply (keeps the shading) or overlay (W3C, keeps shading and tones)")
      ->check(CLI::IsMember({"replace", "multiply", "overlay"}))
      ->capture_default_str();
  app.add_option("--fit", o->fit, "contain / cover the segment's flat bounding box, or tile the pattern")
      ->check(CLI::IsMember({"contain", "cover", "tile"}))
      ->capture_default_str();
  app.add_option("--scale", o->scale,
                 "tile: one tile's width in mesh units along the surface (0 = a quarter of the flat box's short side); "
                 "contain/cover: factor on the fitted size (0 = 1)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--rotate", o->rotate, "Rotate the pattern on the surface (degrees, counter-clockwise seen from outside)")
      ->capture_default_str();
  app.add_option("--offset", o->offset, "Shift the pattern by U,V pattern widths/heights (right, up)")->capture_default_str();
  app.add_option("--space", o->space, "surface (the segment's flattened surface) or uv (lay it on the UVs: the naive way, for comparisons)")
      ->check(CLI::IsMember({"surface", "uv"}))
      ->capture_default_str();
  app.add_option("--layout", o->layout, "Also draw the UV layout with the segment names into this PNG");
  app.add_option("--layout-size", o->layout_size, "Layout picture size in pixels")->check(CLI::Range(16, 16384))->capture_default_str();
  app.add_option("--report", o->report, "Write a JSON report (texels changed, segment area, charts, pattern map)");
  app.add_flag("--json", o->json, "Print the report as JSON on stdout");
  return [o, &g]() {
    const std::optional<io::MeshFormat> fmt = io::mesh_format_from_path(o->output);
    if (!fmt || (*fmt != io::MeshFormat::glb && *fmt != io::MeshFormat::gltf && *fmt != io::MeshFormat::obj))
      throw UsageError(o->output, "unknown output extension (expected .glb .gltf or .obj)");
    PaintOptions po;
    po.mode = o->mode == "multiply" ? PaintMode::multiply : o->mode == "overlay" ? PaintMode::overlay : PaintMode::replace;
    po.fit = o->fit == "contain" ? PaintFit::contain : o->fit == "cover" ? PaintFit::cover : PaintFit::tile;
    po.space = o->space == "uv" ? PaintSpace::uv : PaintSpace::surface;
    po.scale = o->scale;
    if (!std::isfinite(o->rotate)) throw UsageError("--rotate: expected a finite angle in degrees");
    po.rotate_deg = o->rotate;
    po.offset_uv = parse_offset(o->offset);

    io::ReadReport rr;
    Mesh mesh = io::read_mesh(o->model, &rr);
    for (const std::string& w : rr.warnings) if (!g.quiet) print_warning(w);
    if (mesh.triangles.empty()) throw Error(o->model, "mesh has no triangles");
    if (mesh.uv.empty()) throw Error(o->model, "mesh has no UVs (texture it first: texforge unwrap / texture / bake)");
    const uint32_t seg = find_segment(mesh, o->segment, o->model);
    int32_t mat = mesh.segments[seg].material;
    if (mat < 0 || size_t(mat) >= mesh.materials.size()) {
      // A segment without a material (e.g. made by unwrap --labels): the mesh's one base colour
      // texture, when there is exactly one, given to every segment that has no material.
      int32_t only = -1, tex = -1;
      bool unique = true;
      for (size_t i = 0; i < mesh.materials.size(); ++i) {
        const int32_t t = mesh.materials[i].base_color_texture;
        if (t < 0) continue;
        if (tex >= 0 && t != tex) unique = false;
        if (tex < 0) { tex = t; only = int32_t(i); }
      }
      if (only >= 0 && unique) {
        if (!g.quiet)
          print_warning(o->model + ": segment '" + mesh.segments[seg].name + "' has no material: using material '" +
                        mesh.materials[size_t(only)].name + "' (the only base colour texture) for the segments without one");
        for (Segment& s : mesh.segments)
          if (s.material < 0 || size_t(s.material) >= mesh.materials.size()) s.material = only;
        mat = only;
      }
    }
    const int32_t ti = mat >= 0 && size_t(mat) < mesh.materials.size() ? mesh.materials[size_t(mat)].base_color_texture : -1;
    if (ti < 0 || size_t(ti) >= mesh.textures.size())
      throw Error(o->model, "segment '" + mesh.segments[seg].name + "' has no base colour texture");
    const Texture& src = mesh.textures[size_t(ti)];
    const Image base = !src.data.empty() ? io::decode_image(src.data, o->model + ": " + (src.uri.empty() ? "embedded image" : src.uri))
                                         : io::read_image(src.path);
    Image pattern;
    try {
      pattern = io::read_image(o->image);
    } catch (const Error& e) {
      throw Error(std::string("--image: ") + e.what());
    }
    PaintResult res;
    try {
      res = paint_segment(mesh, base, seg, pattern, po);
    } catch (const Error& e) {
      throw Error(o->model, e.what());
    }

    // The edited texture replaces the segment's: embedded (glTF) or a PNG beside the OBJ.
    const fs::path out(o->output);
    std::vector<uint8_t> png = io::encode_image(res.texture, ".png");
    Texture t;
    t.uri = out.stem().string() + "_texture.png";
    t.mime_type = "image/png";
    t.sampler = mesh.textures[size_t(ti)].sampler;  // same texture space: keep how it is sampled
    t.transform = mesh.textures[size_t(ti)].transform;
    if (*fmt == io::MeshFormat::obj) {
      const fs::path png_path = (out.parent_path().empty() ? fs::path(".") : out.parent_path()) / t.uri;
      write_file_atomic(png_path.string(), png.data(), png.size());
      t.path = png_path.string();
    } else {
      t.data = std::move(png);
    }
    mesh.textures[size_t(ti)] = std::move(t);
    mesh.face_chart.clear();
    io::WriteReport wr;
    write_output_mesh(mesh, o->output, {}, &wr, o->web);
    for (const std::string& w : wr.warnings) if (!g.quiet) print_warning(w);
    if (!o->layout.empty()) io::write_image(draw_uv_layout(mesh, o->layout_size), o->layout);

    const PaintReport& r = res.report;
    nlohmann::ordered_json j;
    j["model"] = o->model;
    j["output"] = o->output;
    j["image"] = o->image;
    j["segment"] = r.segment;
    j["segment_name"] = r.segment_name;
    j["mode"] = o->mode;
    j["fit"] = o->fit;
    j["space"] = o->space;
    j["faces"] = r.faces;
    j["area"] = r.area;
    j["charts"] = r.charts;
    j["flattening"] = o->space == "uv" ? "uv" : r.whole ? "whole segment" : "per chart";
    j["whole_segment_aspect"] = r.whole_aspect;
    j["flat_size"] = {r.flat_size.x, r.flat_size.y};
    j["tile_size"] = {r.tile_size.x, r.tile_size.y};
    j["texture_size"] = {res.texture.width, res.texture.height};
    j["segment_texels"] = r.segment_texels;
    j["painted_texels"] = r.painted_texels;
    j["gutter_texels"] = r.gutter_texels;
    j["changed_texels"] = r.changed_texels;
    j["pattern_map"] = {{"aspect_mean", r.pattern.aspect_mean},
                        {"aspect_p95", r.pattern.aspect_p95},
                        {"aspect_max", r.pattern.aspect_max},
                        {"size_cv", r.pattern.size_cv},
                        {"size_p95_over_p5", r.pattern.size_p95_over_p5},
                        {"orientation_rms_deg", r.pattern.orientation_rms_deg},
                        {"seam_vertices", r.pattern.seam_vertices},
                        {"seam_jump_tiles", r.pattern.seam_jump_tiles}};
    const std::string text = j.dump(2) + "\n";
    if (!o->report.empty()) write_file_atomic(o->report, text.data(), text.size());
    if (o->json) std::fputs(text.c_str(), stdout);
    return 0;
  };
}

}  // namespace texforge::cli
