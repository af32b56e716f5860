// The texforge CLI: one file per subcommand, each a thin shell over library calls.
// A command registers its options on the CLI11 app and returns the function that runs it.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "core/image.hpp"
#include "core/mesh.hpp"
#include "core/progress.hpp"
#include "io/io.hpp"
#include "unwrap/unwrap.hpp"

#include <nlohmann/json_fwd.hpp>

namespace CLI {
class App;
}

namespace texforge::cli {

struct GlobalOptions {
  bool quiet = false;
  int threads = 0;  // 0 = all cores
};

using Run = std::function<int()>;

// A bad or missing option value, or options that do not go together: the CLI's usage errors,
// exit status 2 (like CLI11's own parse errors). Errors in the data and files are texforge::Error,
// exit status 1. A command checks its options before it reads any input, so a usage error costs
// no work. Name the option first: UsageError("--samples", "must be a square number").
class UsageError : public Error {
 public:
  using Error::Error;
};

// Every subcommand, in the order `texforge --help` lists them: the one table that run_cli and the
// Python module (python/texforge_module.cpp) build their commands from.
struct CommandSpec {
  const char* name;
  const char* help;
  Run (*add)(CLI::App& app, const GlobalOptions& g);
};
const std::vector<CommandSpec>& command_specs();
// Registers one subcommand on `sub` as the CLI does: -q/--quiet and --threads into `g`, then the
// command's own options; returns the function that runs it.
Run add_command(CLI::App& sub, const CommandSpec& spec, GlobalOptions& g);

// The whole command line (argv[0] is the program name): parses, runs the subcommand, and returns
// the exit code (0 ok, 1 error, 2 usage). Errors and warnings go to stderr. apps/cli.cpp.
int run_cli(int argc, const char* const* argv);

Run add_info(CLI::App& app, const GlobalOptions& g);
Run add_convert(CLI::App& app, const GlobalOptions& g);
Run add_unwrap(CLI::App& app, const GlobalOptions& g);
Run add_stats(CLI::App& app, const GlobalOptions& g);
Run add_bake(CLI::App& app, const GlobalOptions& g);
Run add_fuse(CLI::App& app, const GlobalOptions& g);
Run add_texture(CLI::App& app, const GlobalOptions& g);
Run add_capture(CLI::App& app, const GlobalOptions& g);
Run add_render(CLI::App& app, const GlobalOptions& g);
Run add_view(CLI::App& app, const GlobalOptions& g);
Run add_map(CLI::App& app, const GlobalOptions& g);
Run add_repair(CLI::App& app, const GlobalOptions& g);
Run add_morph(CLI::App& app, const GlobalOptions& g);
Run add_weather(CLI::App& app, const GlobalOptions& g);
Run add_edit(CLI::App& app, const GlobalOptions& g);
Run add_optimize(CLI::App& app, const GlobalOptions& g);
Run add_batch(CLI::App& app, const GlobalOptions& g);  // apps/batch.cpp

// In-process runs of a command (texforge batch, Python): while a JobScope lives on a thread,
// print_warning / print_error on that thread (and run_cli's usage hint) append their lines to `log`
// instead of stderr, and run_cli on that thread sets no process-wide thread limit (the caller runs
// the command in a tbb::task_arena of its own). Scopes nest; apps/cli.cpp.
class JobScope {
 public:
  explicit JobScope(std::string& log);
  ~JobScope();
  JobScope(const JobScope&) = delete;
  JobScope& operator=(const JobScope&) = delete;

 private:
  std::string* previous_;
};

// The JSON form of a distortion report (texforge stats --json, texforge unwrap --report).
nlohmann::ordered_json distortion_json(const std::string& path, const Mesh& mesh, const DistortionReport& report);

// A ProgressCallback drawing a bar on stderr when it is a terminal and --quiet is not set;
// an empty callback otherwise.
ProgressCallback progress_bar(const GlobalOptions& g);

// Diagnostics on stderr, in the one format the whole CLI uses.
void print_warning(const std::string& message);

// "X,Y,Z" -> a finite, non-zero direction; throws texforge::Error naming `option` otherwise.
Vec3f parse_direction(const std::string& text, const std::string& option);

// The decoded images of a mesh's textures (an empty Image where one cannot be read: a warning,
// and that material goes untextured). Used by bake and render.
std::vector<Image> load_textures(const Mesh& mesh, const std::string& name);
void print_error(const std::string& message);

// --web (issue 14; apps/optimize.cpp): the one hook every command that writes a GLB shares.
// add_web_flag registers the flag; write_output_mesh is io::write_mesh, or with web the GLB through
// texforge optimize's web preset (the output must end in .glb).
void add_web_flag(CLI::App& app, bool& web);
void write_output_mesh(const Mesh& mesh, const std::string& path, const io::WriteOptions& options, io::WriteReport* report,
                       bool web);

// Opens `url` in the user's browser when there is a desktop (xdg-open), without waiting; says on
// stderr what to open otherwise. `command` names the subcommand in that message.
void open_browser(const std::string& url, const char* command);

// In-process callers (the Python module, python/): while a ProgressOverride lives on a thread,
// progress_bar() called on that thread returns its callback instead of the terminal bar.
class ProgressOverride {
 public:
  explicit ProgressOverride(ProgressCallback callback);
  ~ProgressOverride();
  ProgressOverride(const ProgressOverride&) = delete;
  ProgressOverride& operator=(const ProgressOverride&) = delete;

 private:
  ProgressCallback previous_;
};

// texforge info --json's report of a mesh; `path` names it (format null when the name has no
// mesh extension, e.g. an in-memory mesh). apps/info.cpp.
nlohmann::ordered_json describe_mesh(const std::string& path, const Mesh& mesh, const io::ReadReport& report);

// texforge unwrap on an in-memory mesh (the Python module): `args` are the command's options as
// on its command line, without INPUT, -o and --web (e.g. {"--max-angle", "30"}), parsed by the
// same CLI11 definition (names, defaults, checks, errors); returns the --report JSON without
// "input"/"output". keep_charts keeps mesh.face_chart (the CLI clears it: no format stores it).
nlohmann::ordered_json unwrap_in_memory(Mesh& mesh, const std::vector<std::string>& args, bool keep_charts);
// texforge stats --json on an in-memory mesh ("file" empty); args as on its command line but MESH.
nlohmann::ordered_json stats_in_memory(const Mesh& mesh, const std::vector<std::string>& args);

}  // namespace texforge::cli
