// texforge batch's jobs (apps/batch_job.cpp): a manifest line -> a Job -> the argv of one texforge
// command, run in-process by run_cli inside its own tbb::task_arena, its diagnostics captured, its
// outputs written into a temporary folder renamed into OUT_DIR/<id>/ when it succeeds. The local
// worker pool (apps/batch.cpp) and in-process callers (Python / Dask workers) share run_job, so the
// same job gives the same output bytes wherever it runs.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

namespace texforge::batch {

namespace fs = std::filesystem;

// One manifest line:
//   {"id": "chair-12", "command": "capture",
//    "inputs": {"cameras": "chair/cameras.json", "images": "chair/images"},
//    "options": {"faces": 3000, "resolution": 1024},
//    "outputs": {"save-masks": "masks"}, "output": "chair.glb"}
// inputs: option name -> path relative to the manifest's folder, or absolute (files or folders; their bytes are
// hashed); the command's positional input has its own key (unwrap "input", texture "mesh", morph
// "scan"). options: option name -> value (true = flag, false/absent = not given, number, string,
// array = several values). outputs: extra output options -> paths inside OUT_DIR/<id>/. output:
// the main output inside OUT_DIR/<id>/ (default: model.glb; bake: maps; morph: the folder itself).
struct Job {
  std::string id, command, output;
  nlohmann::json inputs = nlohmann::json::object();   // name -> relative path
  nlohmann::json options = nlohmann::json::object();  // name -> value
  nlohmann::json outputs = nlohmann::json::object();  // name -> path inside the job folder
  uint64_t line = 0;                                  // manifest line (0: a single job line)
};

// The commands a job may run: capture, unwrap, bake, texture, morph.
const std::vector<std::string>& job_commands();

// One manifest line -> a Job. Throws texforge::Error naming `where` (and `line` when non-zero):
// invalid JSON, not an object, unknown keys or command, a bad id, an option batch sets itself
// (output, report, json, quiet, threads, help), a path that is absolute or leaves its folder.
Job parse_job(std::string_view text, const std::string& where, uint64_t line);

// Every job of a JSON Lines manifest, read record by record (blank lines skipped): the first bad
// line is an error naming the manifest and line number; duplicate ids and an empty manifest too.
std::vector<Job> read_manifest(const fs::path& manifest);

// The command line of `job` (argv[0] "texforge"): the command, its positional input, inputs
// resolved against `manifest_dir`, options (in name order), outputs and -o inside `job_dir`, -q, and --report
// `job_dir`/.command-report.json.
std::vector<std::string> job_argv(const Job& job, const fs::path& manifest_dir, const fs::path& job_dir);

// SHA-256 of bytes, lower-case hex (OpenSSL).
std::string sha256_hex(std::string_view bytes);
// SHA-256 of a file's bytes, or of a folder (every regular file below it, by relative path and
// content). Throws texforge::Error naming the path when it is missing or unreadable.
std::string content_hash(const fs::path& path);
// The job's hash: texforge version, command, options, outputs and output, and the content of every
// input (not its path: a moved manifest folder still resumes). A rerun skips a job whose recorded
// hash matches.
std::string job_hash(const Job& job, const fs::path& manifest_dir);

// A Job as a manifest line's JSON object (parse_job of its dump gives the same Job back).
nlohmann::ordered_json job_json(const Job& job);

// The report recorded in OUT_DIR/<id>/report.json when the job finished ("ok") with this hash and
// its output is still there, with status "skipped"; nullopt otherwise (run it).
std::optional<nlohmann::ordered_json> finished_report(const Job& job, const std::string& hash, const fs::path& out_dir);

// The summary table of a run: a row per job (id, command, status, exit code, seconds, error), then
// "N jobs: a ok, b failed, c skipped; W s wall, J s in jobs; WHERE". texforge batch and
// texforge-dask print it.
std::string summary_table(const std::vector<nlohmann::ordered_json>& reports, double wall_seconds, const std::string& where);

struct RunSettings {
  int threads = 1;     // TBB threads of this job (its own task_arena)
  bool force = false;  // run even when the recorded hash matches
};

// Runs one job: skipped (status "skipped", the recorded report) when OUT_DIR/<id>/report.json says
// "ok" with the same hash and its output exists; otherwise the command runs with outputs in
// OUT_DIR/.tmp-<id>, renamed to OUT_DIR/<id> on success. On failure OUT_DIR/<id> holds only log.txt
// and report.json. Never throws for a job's own failure; returns its report (also in report.json):
// id, command, status (ok / failed / skipped), exit_code, error, input_hash, threads, seconds,
// argv, files, command_report. Thread-safe: jobs with different ids may run at once.
nlohmann::ordered_json run_job(const Job& job, const fs::path& manifest_dir, const fs::path& out_dir,
                               const RunSettings& settings = {});
// The same for one manifest line (in-process callers: Python, Dask workers). A malformed line
// throws texforge::Error.
nlohmann::ordered_json run_job(const std::string& job_line, const fs::path& manifest_dir, const fs::path& out_dir,
                               const RunSettings& settings = {});

}  // namespace texforge::batch
