// texforge bake --high H --low L -o OUT: transfer high-poly detail into maps on the low-poly atlas.
// OUT is a folder (maps only) or a mesh file (.glb .gltf .obj): the low-poly mesh written with the
// maps attached as material textures (normal, occlusion, base colour) and its tangents.
#include <CLI/CLI.hpp>
#include <tbb/task_group.h>

#include <chrono>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "apps/commands.hpp"
#include "bake/bake.hpp"
#include "core/error.hpp"
#include "core/file.hpp"
#include "io/io.hpp"
#include "unwrap/unwrap.hpp"

namespace texforge::cli {

namespace {

namespace fs = std::filesystem;


// The file type a map is written as: --format, or PNG 8-bit for unit-range maps and 16-bit for
// ranged ones (height, position, thickness).
struct MapFile {
  PixelType type;
  const char* ext;
};
MapFile map_file(BakeMap m, const std::string& format) {
  if (format == "exr") return {PixelType::f32, ".exr"};
  if (format == "png16") return {PixelType::u16, ".png"};
  if (format == "png8") return {PixelType::u8, ".png"};
  const bool ranged = m == BakeMap::height || m == BakeMap::position || m == BakeMap::thickness;
  return {ranged ? PixelType::u16 : PixelType::u8, ".png"};
}

// Gives the low-poly mesh one material holding the baked textures (all segments use it).
void attach_maps(Mesh& m, const std::vector<std::pair<BakeMap, Texture>>& textures) {
  Material mat;
  mat.name = "baked";
  m.materials = {mat};
  m.textures.clear();
  if (m.segments.empty()) {
    m.segments.push_back({"mesh", 0});
    m.face_segment.assign(m.triangles.size(), 0);
  }
  for (Segment& s : m.segments) s.material = 0;
  for (const auto& [map, tex] : textures) {
    int32_t* slot = map == BakeMap::normal  ? &m.materials[0].normal_texture
                    : map == BakeMap::ao    ? &m.materials[0].occlusion_texture
                    : map == BakeMap::color ? &m.materials[0].base_color_texture
                                            : nullptr;
    if (!slot) continue;
    m.textures.push_back(tex);
    *slot = int32_t(m.textures.size() - 1);
  }
}

std::vector<BakeMap> parse_maps(const std::string& list) {
  std::vector<BakeMap> maps;
  std::stringstream ss(list);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (item.empty()) continue;
    const auto m = parse_bake_map(item);
    if (!m) {
      std::string names;
      for (std::string_view n : bake_map_names()) names += (names.empty() ? "" : ", ") + std::string(n);
      throw UsageError("--maps", "unknown map '" + item + "' (expected " + names + ")");
    }
    maps.push_back(*m);
  }
  if (maps.empty()) throw UsageError("--maps", "no map named");
  return maps;
}

// Option checks run by CLI11 while parsing, so a bad value is refused before any input is read.
CLI::Validator square_samples() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        int n = 0;
        try {
          size_t used = 0;
          n = std::stoi(text, &used);
          if (used != text.size()) return "expected a square number from 1 to 64 (1, 4, 9, 16, ...), got '" + text + "'";
        } catch (const std::exception&) {
          return "expected a square number from 1 to 64 (1, 4, 9, 16, ...), got '" + text + "'";
        }
        for (int k = 1; k * k <= 64; ++k)
          if (k * k == n) return {};
        return "must be a square number from 1 to 64 (1, 4, 9, 16, ...), not " + text;
      },
      "SQUARE");
}

CLI::Validator map_list() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        try {
          parse_maps(text);
        } catch (const Error& e) {
          return e.message();
        }
        return {};
      },
      "MAPS");
}

}  // namespace

Run add_bake(CLI::App& app, const GlobalOptions& g) {
  struct Opts {
    bool web = false;  // --web (apps/optimize.cpp)
    std::string high, low, output, cage, maps = "normal", format = "auto", convention = "opengl";
    std::string coverage, report;
    int resolution = 1024;
    float ray_fraction = 0.01f;
    BakeOptions b;
    bool json = false;
  };
  auto o = std::make_shared<Opts>();
  add_web_flag(app, o->web);
  std::string map_names;
  for (std::string_view n : bake_map_names()) map_names += (map_names.empty() ? "" : ",") + std::string(n);
  app.add_option("--high", o->high, "High-poly source mesh")->required();
  app.add_option("--low", o->low,
                 "Low-poly target mesh (unwrapped on the fly when it has no UVs; with a folder output the unwrapped mesh "
                 "is written there as LOW_unwrapped.obj)")
      ->required();
  app.add_option("-o,--output", o->output,
                 "Output: a folder for the maps, or a mesh (.glb .gltf .obj) with the maps attached")
      ->required();
  app.add_option("--maps", o->maps, "Comma-separated maps: " + map_names)->check(map_list())->capture_default_str();
  app.add_option("--resolution", o->resolution, "Map width and height in texels")->check(CLI::Range(1, 32768))->capture_default_str();
  app.add_option("--samples", o->b.samples, "Sub-texel rays per texel (a square: 1, 4, 9, 16, ... 64)")
      ->check(square_samples())
      ->capture_default_str();
  app.add_option("--ray-distance", o->b.ray_distance, "Max distance from the low-poly surface (mesh units)")
      ->check(CLI::PositiveNumber);
  app.add_option("--ray-fraction", o->ray_fraction, "Max distance as a fraction of the low-poly bbox diagonal")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--cage", o->cage, "Cage mesh (the low-poly's vertices pushed out): rays run cage -> low");
  app.add_option("--ao-rays", o->b.ao_rays, "Occlusion (and thickness) rays per texel")
      ->check(CLI::Range(1, 4096))
      ->capture_default_str();
  app.add_option("--ao-distance", o->b.ao_distance, "Occlusion ray length (default 10% of the high bbox diagonal)")
      ->check(CLI::PositiveNumber);
  app.add_option("--normal-convention", o->convention, "Tangent-space green channel: opengl (+Y, glTF) or directx (-Y)")
      ->check(CLI::IsMember({"opengl", "directx"}))
      ->capture_default_str();
  app.add_option("--format", o->format, "Map files: auto (PNG 8-bit; 16-bit for height/position/thickness), png8, png16, exr")
      ->check(CLI::IsMember({"auto", "png8", "png16", "exr"}))
      ->capture_default_str();
  app.add_option("--padding", o->b.padding, "Gutter dilation in texels (-1 = fill the whole background)")
      ->check(CLI::Range(-1, 1 << 20))
      ->capture_default_str();
  app.add_option("--coverage", o->coverage, "Write the coverage mask (255 = texel under a chart) to this PNG");
  app.add_option("--report", o->report, "Write a JSON report to this file");
  app.add_flag("--json", o->json, "Print the JSON report on stdout");

  return [o, &g]() {
    const auto out_format = io::mesh_format_from_path(o->output);
    if (out_format && *out_format != io::MeshFormat::glb && *out_format != io::MeshFormat::gltf &&
        *out_format != io::MeshFormat::obj)
      throw UsageError(o->output, "a baked mesh is written as .glb, .gltf or .obj (or give a folder for the maps)");
    BakeOptions& b = o->b;
    b.maps = parse_maps(o->maps);
    b.width = b.height = o->resolution;
    b.convention = o->convention == "directx" ? NormalConvention::directx : NormalConvention::opengl;
    const ProgressCallback progress = progress_bar(g);

    // The two meshes are read at the same time (a 2M-triangle high takes most of a second alone);
    // errors and warnings come out in the order of a serial read: the high's first.
    using Clock = std::chrono::steady_clock;
    const auto t_read = Clock::now();
    io::ReadReport rh, rl;
    Mesh high, low;
    std::exception_ptr high_error, low_error;
    {
      tbb::task_group reads;
      reads.run([&] {
        try {
          high = io::read_mesh(o->high, &rh);
        } catch (...) {
          high_error = std::current_exception();
        }
      });
      try {
        low = io::read_mesh(o->low, &rl);
      } catch (...) {
        low_error = std::current_exception();
      }
      reads.wait();
    }
    if (high_error) std::rethrow_exception(high_error);
    for (const std::string& w : rh.warnings) print_warning(w);
    if (high.triangles.empty()) throw Error(o->high, "mesh has no triangles");
    if (low_error) std::rethrow_exception(low_error);
    for (const std::string& w : rl.warnings) print_warning(w);
    const double seconds_read = std::chrono::duration<double>(Clock::now() - t_read).count();
    if (low.triangles.empty()) throw Error(o->low, "mesh has no triangles");
    bool unwrapped = false;
    if (low.uv.empty()) {
      UnwrapOptions uo;
      uo.pack.resolution = uint32_t(o->resolution);
      const UnwrapReport ur = unwrap(low, uo, progress);
      unwrapped = true;
      if (!g.quiet) std::fprintf(stderr, "%s has no UVs: unwrapped into %u charts\n", o->low.c_str(), ur.charts);
    }
    Mesh cage;
    if (!o->cage.empty()) {
      cage = io::read_mesh(o->cage);
      if (cage.triangles != low.triangles || cage.positions.size() != low.positions.size())
        throw Error(o->cage, "the cage must have the low-poly mesh's vertices and triangles (same count and order)");
      b.cage = &cage;
    }
    if (b.ray_distance <= 0.f) {
      const Bounds bb = bounds(low);
      b.ray_distance = o->ray_fraction * length(bb.max - bb.min);
    }
    const std::vector<Image> textures = load_textures(high, o->high);
    b.high_textures = &textures;

    const BakeReport r = bake(high, low, b, progress);
    for (const std::string& w : r.warnings) print_warning(o->low + ": " + w);
    const auto t_write = Clock::now();

    // Encode everything before writing anything, so a failure leaves no partial output.
    std::vector<std::pair<std::string, std::vector<uint8_t>>> files;
    std::vector<std::pair<BakeMap, Texture>> attached;
    const bool mesh_out = out_format.has_value();
    const fs::path out(o->output);
    const std::string stem = mesh_out ? out.stem().string() + "_" : std::string();
    const fs::path dir = mesh_out ? out.parent_path() : out;
    nlohmann::ordered_json jmaps = nlohmann::ordered_json::array();
    for (const BakedMap& m : r.maps) {
      MapFile mf = map_file(m.map, o->format);
      const bool attach = mesh_out && (m.map == BakeMap::normal || m.map == BakeMap::ao || m.map == BakeMap::color);
      if (attach && mf.type != PixelType::u8 && *out_format != io::MeshFormat::obj) mf = {PixelType::u8, ".png"};  // glTF: PNG/JPEG only
      const std::string name = stem + std::string(bake_map_name(m.map)) + mf.ext;
      std::vector<uint8_t> bytes = io::encode_image(encode_baked_map(m, mf.type), mf.ext);
      nlohmann::ordered_json jm;
      jm["map"] = bake_map_name(m.map);
      jm["value_min"] = m.value_min;
      jm["value_max"] = m.value_max;
      if (attach) {
        Texture t;
        t.uri = name;
        t.mime_type = "image/png";
        if (*out_format == io::MeshFormat::obj) t.path = (dir / name).string();
        else t.data = bytes;
        attached.emplace_back(m.map, std::move(t));
      }
      if (!attach || *out_format == io::MeshFormat::obj) {
        jm["file"] = (dir / name).string();
        files.emplace_back((dir / name).string(), std::move(bytes));
      } else {
        jm["file"] = o->output;
      }
      jmaps.push_back(jm);
    }
    // A low mesh unwrapped here gets its atlas from this run only: the maps are useless without
    // it, so with a folder output it is written there too (OBJ + MTL using the maps).
    std::string unwrapped_path;
    Mesh unwrapped_low;
    if (unwrapped && !mesh_out) {
      unwrapped_path = (dir / (fs::path(o->low).stem().string() + "_unwrapped.obj")).string();
      std::vector<std::pair<BakeMap, Texture>> used;
      for (size_t k = 0; k < r.maps.size(); ++k) {
        const BakeMap m = r.maps[k].map;
        if (m != BakeMap::normal && m != BakeMap::ao && m != BakeMap::color) continue;
        Texture t;
        t.path = files[k].first;
        t.uri = fs::path(files[k].first).filename().string();
        t.mime_type = fs::path(t.uri).extension() == ".exr" ? "image/x-exr" : "image/png";
        used.emplace_back(m, std::move(t));
      }
      unwrapped_low = low;
      attach_maps(unwrapped_low, used);
      unwrapped_low.face_chart.clear();
      unwrapped_low.tangent = {};
    }
    if (!dir.empty()) fs::create_directories(dir);
    for (const auto& [path, bytes] : files) write_file_atomic(path, bytes.data(), bytes.size());
    if (!unwrapped_path.empty()) {
      io::WriteReport wr;
      io::write_mesh(unwrapped_low, unwrapped_path, {}, &wr);
      for (const std::string& w : wr.warnings) print_warning(w);
      if (!g.quiet)
        std::fprintf(stderr, "wrote %s: the unwrapped low-poly mesh the maps belong to (%s has no UVs)\n",
                     unwrapped_path.c_str(), o->low.c_str());
    }
    if (mesh_out) {
      attach_maps(low, attached);
      low.face_chart.clear();
      // OBJ has no tangents; viewers recompute MikkTSpace ones, which is what the map was baked with.
      if (*out_format == io::MeshFormat::obj) low.tangent = {};
      io::WriteReport wr;
      write_output_mesh(low, o->output, {}, &wr, o->web);
      for (const std::string& w : wr.warnings) print_warning(w);
    }
    if (!o->coverage.empty()) {
      Image mask = make_image(b.width, b.height, 1, PixelType::u8, ColorSpace::linear);
      for (size_t i = 0; i < r.coverage.size(); ++i) mask.data[i] = r.coverage[i] ? 255 : 0;
      io::write_image(mask, o->coverage);
    }

    const double seconds_write = std::chrono::duration<double>(Clock::now() - t_write).count();

    nlohmann::ordered_json j;
    j["high"] = o->high;
    j["low"] = o->low;
    j["output"] = o->output;
    j["high_triangles"] = high.triangles.size();
    j["low_triangles"] = low.triangles.size();
    j["low_unwrapped"] = unwrapped;
    j["unwrapped_low_mesh"] = unwrapped_path.empty() ? nlohmann::ordered_json() : nlohmann::ordered_json(unwrapped_path);
    j["resolution"] = o->resolution;
    j["samples"] = b.samples;
    j["ray_distance"] = r.ray_distance;
    j["cage"] = o->cage.empty() ? nlohmann::ordered_json() : nlohmann::ordered_json(o->cage);
    j["normal_convention"] = o->convention;
    j["covered_texels"] = r.covered_texels;
    j["samples_total"] = r.total_samples;
    j["samples_missed"] = r.missed_samples;
    j["miss_fraction"] = r.total_samples ? double(r.missed_samples) / double(r.total_samples) : 0.0;
    j["rays"] = r.rays;
    j["maps"] = jmaps;
    j["warnings"] = r.warnings;
    j["seconds"] = {{"setup", r.seconds_setup}, {"transfer", r.seconds_transfer}, {"gutters", r.seconds_dilate},
                    {"total", r.seconds_setup + r.seconds_transfer + r.seconds_dilate},
                    // outside the bake stage: reading both meshes; encoding and writing every file
                    {"read_meshes", seconds_read}, {"write_files", seconds_write}};
    if (!o->report.empty()) {
      const std::string text = j.dump(1) + "\n";
      write_file_atomic(o->report, text.data(), text.size());
    }
    if (o->json) {
      std::printf("%s\n", j.dump(1).c_str());
    } else if (!g.quiet) {
      std::fprintf(stderr, "wrote %s: %zu map(s) %dx%d, %llu texels, %.2f%% samples missed, %.3f s\n",
                   o->output.c_str(), r.maps.size(), b.width, b.height, (unsigned long long)r.covered_texels,
                   100.0 * double(j["miss_fraction"]), double(j["seconds"]["total"]));
    }
    return 0;
  };
}

}  // namespace texforge::cli
