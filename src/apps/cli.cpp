// The texforge command line as a function: global options, subcommand dispatch, and the error
// policy, one rule for every command: usage errors (an unknown command or option, a bad, empty or
// missing option value, a value out of range, options that do not go together) exit 2; errors in
// the data and files (cannot read, malformed, nothing to work on) exit 1. Both print one line
// "texforge: error: ...". main.cpp calls it; so can anything that runs a texforge command
// in-process (texforge batch, Python).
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
    throw UsageError(option, "expected a non-zero direction X,Y,Z, got '" + text + "'");
  return {x, y, z};
}
void print_error(const std::string& message) { diagnostic("error", message); }

namespace {

constexpr const char* kUsageHint = "Run 'texforge --help' or 'texforge COMMAND --help' for usage.\n";

// The usage hint after a usage error: into the job's log inside texforge batch, on stderr otherwise.
void usage_hint() {
  if (job_log) job_log->append(kUsageHint);
  else std::fputs(kUsageHint, stderr);
}

// argv[1] when it names no command (and is not an option such as --help): CLI11 would only say
// "A subcommand is required".
std::string unknown_command(const CLI::App& app, int argc, const char* const* argv) {
  if (argc < 2 || argv[1][0] == '-') return {};
  const std::string word = argv[1];
  std::string names;
  for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; })) {
    if (sub->get_name() == word) return {};
    names += (names.empty() ? "" : ", ") + sub->get_name();
  }
  return "unknown command '" + word + "' (commands: " + names + ")";
}

// An empty value ("") for any option or argument of the command: named here, before a reader or
// writer reports it as a file without a name.
void check_empty_values(const CLI::App& sub) {
  for (const CLI::Option* opt : sub.get_options()) {
    if (opt->count() == 0) continue;
    for (const std::string& v : opt->results()) {
      if (!v.empty()) continue;
      const std::string what = opt->get_positional() ? "argument '" + opt->get_name(true) + "'" : "option " + opt->get_name();
      throw UsageError(sub.get_name() + ": empty value for " + what);
    }
  }
}

}  // namespace


const std::vector<CommandSpec>& command_specs() {
  static const std::vector<CommandSpec> specs{
      {"info", "Describe a mesh: counts, topology, attributes, UV charts, textures", add_info},
      {"convert", "Convert a mesh between OBJ, PLY, OFF, STL, VRML 2.0, glTF and GLB", add_convert},
      {"repair", "Repair a mesh to two-manifold: degenerate/duplicate faces, non-manifold edges and vertices, orientation, holes", add_repair},
      {"unwrap", "Cut into charts, flatten with low distortion and pack into a UV atlas", add_unwrap},
      {"bake", "Bake a high-poly mesh into normal, AO, height, position, curvature, thickness and colour maps", add_bake},
      {"fuse", "Fuse a relief (decolorized normal map) into a colour texture: overlay, soft light, multiply, pyramid", add_fuse},
      {"texture", "Texture a mesh from calibrated photos (view selection, seam levelling) onto its atlas", add_texture},
      {"capture", "Photos of an object -> visual hull -> light textured GLB (silhouettes, simplify, unwrap, texture)", add_capture},
      {"render", "Render a mesh to PNG: orbit views, calibrated cameras, turntable contact sheets and frames", add_render},
      {"map", "Map one photo onto a mesh in the browser: pick 3+ points on each, Map, inspect, save the textured mesh", add_map},
      {"view", "Show a model in the web viewer (local server; photos at photographed views) or export it as a static site", add_view},
      {"morph", "Scan -> light model whose colour texture shows the relief (repair, decimate, unwrap, bake, decolourise, fuse)", add_morph},
      {"weather", "Weathered surfaces: a material sample from one photo (albedo, normals, weathering degrees); weather a mesh with it", add_weather},
      {"edit", "Paint a pattern into one segment of a textured model, laid on the segment's own surface", add_edit},
      {"optimize", "Compact GLB for the web: quantized meshopt geometry, resized WebP/JPEG textures, a size report", add_optimize},
      {"batch", "Run a JSON Lines manifest of jobs (capture, unwrap, bake, texture, morph) on a local worker pool; resumable", add_batch},
      {"stats", "UV distortion report: angle/stretch/area distortion, flips, overlaps, utilization, seams", add_stats},
  };
  return specs;
}

Run add_command(CLI::App& sub, const CommandSpec& spec, GlobalOptions& g) {
  sub.add_flag("-q,--quiet", g.quiet, "No progress output");
  sub.add_option("--threads", g.threads, "Worker threads (0 = all cores)")->check(CLI::NonNegativeNumber);
  return spec.add(sub, g);
}

int run_cli(int argc, const char* const* argv) {
  CLI::App app{"texforge: meshes and photos to textured, ready-to-ship assets"};
  app.name("texforge");
  app.require_subcommand(1);
  app.footer(
      "Exit status: 0 success; 1 an error in the data or files (cannot read, malformed, nothing to work on); "
      "2 a usage error (unknown command or option, a bad, empty or missing option value, options that do not go "
      "together). Errors are one line on stderr: 'texforge: error: ...'.\n");
  app.set_version_flag("--version", std::string("texforge ") + TEXFORGE_VERSION);
  GlobalOptions g;

  std::map<CLI::App*, Run> commands;
  for (const CommandSpec& spec : command_specs()) {
    CLI::App* sub = app.add_subcommand(spec.name, spec.help);
    commands[sub] = add_command(*sub, spec, g);
  }

  if (const std::string bad = unknown_command(app, argc, argv); !bad.empty()) {
    print_error(bad);
    usage_hint();
    return 2;
  }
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
    usage_hint();
    return 2;
  }

  // --threads caps every TBB parallel loop in the library for the whole command.
  std::optional<tbb::global_control> threads;
  if (g.threads > 0 && !job_log) threads.emplace(tbb::global_control::max_allowed_parallelism, size_t(g.threads));

  try {
    for (auto& [sub, run] : commands) {
      if (!sub->parsed()) continue;
      check_empty_values(*sub);
      return run();
    }
  } catch (const UsageError& e) {
    print_error(e.what());
    usage_hint();
    return 2;
  } catch (const CLI::ParseError& e) {  // a command's own option check, in CLI11's terms
    print_error(e.what());
    usage_hint();
    return 2;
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
