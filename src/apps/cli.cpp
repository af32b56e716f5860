// The texforge command line as a function: global options, subcommand dispatch, and the error
// policy (library errors -> "texforge: error: ..." and exit 1; usage errors -> exit 2). main.cpp
// calls it; so can anything that runs a texforge command in-process (texforge batch, Python).
#include <CLI/CLI.hpp>
#include <tbb/global_control.h>

#include <cmath>
#include <cstdio>
#include <exception>
#include <iostream>
#include <map>
#include <optional>

#include "apps/commands.hpp"
#include "core/error.hpp"

namespace texforge::cli {

namespace {
thread_local std::string* job_log = nullptr;  // set by a JobScope on this thread
void diagnostic(const char* kind, const std::string& message) {
  if (job_log)
    job_log->append("texforge: ").append(kind).append(": ").append(message).append("\n");
  else
    std::fprintf(stderr, "texforge: %s: %s\n", kind, message.c_str());
}
}  // namespace

JobScope::JobScope(std::string& log) : previous_(job_log) { job_log = &log; }
JobScope::~JobScope() { job_log = previous_; }

void print_warning(const std::string& message) { diagnostic("warning", message); }
Vec3f parse_direction(const std::string& text, const std::string& option) {
  float x = 0, y = 0, z = 0;
  char tail = 0;
  if (std::sscanf(text.c_str(), "%f,%f,%f%c", &x, &y, &z, &tail) != 3 || !std::isfinite(x) || !std::isfinite(y) ||
      !std::isfinite(z) || x * x + y * y + z * z < 1e-12f)
    throw texforge::Error(option, "expected a non-zero direction X,Y,Z, got '" + text + "'");
  return {x, y, z};
}
void print_error(const std::string& message) { diagnostic("error", message); }


int run_cli(int argc, const char* const* argv) {
  CLI::App app{"texforge: meshes and photos to textured, ready-to-ship assets"};
  app.name("texforge");
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("texforge ") + TEXFORGE_VERSION);
  GlobalOptions g;

  std::map<CLI::App*, Run> commands;
  auto add = [&](const char* name, const char* help, Run (*make)(CLI::App&, const GlobalOptions&)) {
    CLI::App* sub = app.add_subcommand(name, help);
    sub->add_flag("-q,--quiet", g.quiet, "No progress output");
    sub->add_option("--threads", g.threads, "Worker threads (0 = all cores)")->check(CLI::NonNegativeNumber);
    commands[sub] = make(*sub, g);
  };
  add("info", "Describe a mesh: counts, topology, attributes, UV charts, textures", add_info);
  add("convert", "Convert a mesh between OBJ, PLY, OFF, STL, VRML 2.0, glTF and GLB", add_convert);
  add("repair", "Repair a mesh to two-manifold: degenerate/duplicate faces, non-manifold edges and vertices, orientation, holes", add_repair);
  add("unwrap", "Cut into charts, flatten with low distortion and pack into a UV atlas", add_unwrap);
  add("bake", "Bake a high-poly mesh into normal, AO, height, position, curvature, thickness and colour maps", add_bake);
  add("fuse", "Fuse a relief (decolorized normal map) into a colour texture: overlay, soft light, multiply, pyramid", add_fuse);
  add("texture", "Texture a mesh from calibrated photos (view selection, seam levelling) onto its atlas", add_texture);
  add("capture", "Photos of an object -> visual hull -> light textured GLB (silhouettes, simplify, unwrap, texture)", add_capture);
  add("render", "Render a mesh to PNG: orbit views, calibrated cameras, turntable contact sheets and frames", add_render);
  add("map", "Map one photo onto a mesh in the browser: pick 3+ points on each, Map, inspect, save the textured mesh", add_map);
  add("view", "Show a model in the web viewer (local server; photos at photographed views) or export it as a static site", add_view);
  add("morph", "Scan -> light model whose colour texture shows the relief (repair, decimate, unwrap, bake, decolourise, fuse)", add_morph);
  add("weather", "Weathered surfaces: a material sample from one photo (albedo, normals, weathering degrees); weather a mesh with it", add_weather);
  add("edit", "Paint a pattern into one segment of a textured model, laid on the segment's own surface", add_edit);
  add("optimize", "Compact GLB for the web: quantized meshopt geometry, resized WebP/JPEG textures, a size report", add_optimize);
  add("batch", "Run a JSON Lines manifest of jobs (capture, unwrap, bake, texture, morph) on a local worker pool; resumable", add_batch);
  add("stats", "UV distortion report: angle/stretch/area distortion, flips, overlaps, utilization, seams", add_stats);

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    print_error(e.what());
    const char* hint = "Run 'texforge --help' or 'texforge COMMAND --help' for usage.\n";
    if (job_log) job_log->append(hint);
    else std::fputs(hint, stderr);
    return 2;
  }

  // --threads caps every TBB parallel loop in the library for the whole command.
  std::optional<tbb::global_control> threads;
  if (g.threads > 0 && !job_log) threads.emplace(tbb::global_control::max_allowed_parallelism, size_t(g.threads));

  try {
    for (auto& [sub, run] : commands)
      if (sub->parsed()) return run();
  } catch (const texforge::Error& e) {
    print_error(e.what());
    return 1;
  } catch (const std::bad_alloc&) {
    print_error("out of memory");
    return 1;
  } catch (const std::exception& e) {
    print_error(e.what());
    return 1;
  }
  return 2;
}

}  // namespace texforge::cli
