// texforge batch MANIFEST.jsonl -o OUT_DIR [--jobs N]: every job of a JSON Lines manifest run
// in-process on a local worker pool (apps/batch_job.cpp runs one job); a summary table on stdout,
// --report as JSON, exit status 1 when any job failed.
#include <CLI/CLI.hpp>
#include <tbb/info.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <mutex>
#include <thread>

#include "apps/batch_job.hpp"
#include "apps/commands.hpp"
#include "core/error.hpp"
#include "core/file.hpp"

namespace texforge::cli {

namespace fs = std::filesystem;

namespace {

constexpr const char* batch_footer = R"(Manifest: one JSON object a line (blank lines skipped), e.g.
  {"id": "chair-12", "command": "capture", "inputs": {"cameras": "chair/cameras.json", "images": "chair/images"},
   "options": {"faces": 3000, "resolution": 1024}, "output": "chair.glb"}
  id       unique; letters, digits, - _ . ; the job's folder is OUT_DIR/<id>/
  command  capture, unwrap, bake, texture or morph
  inputs   option -> path, relative to the manifest's folder or absolute (file or folder; hashed for resume);
           the positional input: unwrap "input", texture "mesh", morph "scan"
  options  option -> value without dashes: true (a flag), a number, a string, an array (several values)
  outputs  extra output options -> paths inside the job folder, e.g. {"layout": "layout.png"}
  output   the main output inside the job folder (default model.glb; bake: maps; morph: the folder)
Each job folder gets log.txt (its warnings and errors) and report.json (status, exit code, error,
times, input hash, files, the command's own report). A job whose inputs (file bytes), command and
options match its recorded report is skipped; a failed job leaves only log.txt and report.json.)";

}  // namespace

Run add_batch(CLI::App& app, const GlobalOptions& g) {
  struct Opts {
    std::string manifest, out, report;
    int jobs = 0, threads_per_job = 0;
    bool force = false;
  };
  auto o = std::make_shared<Opts>();
  app.add_option("MANIFEST", o->manifest, "Jobs, one JSON object a line (.jsonl)")->required();
  app.add_option("-o,--output", o->out, "Output folder: OUT_DIR/<id>/ per job")->required();
  app.add_option("-j,--jobs", o->jobs, "Jobs run at once (default: the cores / --threads-per-job)")->check(CLI::Range(1, 1024));
  app.add_option("--threads-per-job", o->threads_per_job, "TBB threads of each job (default: the cores / --jobs)")
      ->check(CLI::Range(1, 1024));
  app.add_flag("--force", o->force, "Run every job, also those whose recorded hash matches");
  app.add_option("--report", o->report, "Write the batch report (every job's report, totals) as JSON to this file");
  app.footer(batch_footer);
  return [o, &g]() {
    const auto t0 = std::chrono::steady_clock::now();
    const std::vector<batch::Job> jobs = batch::read_manifest(o->manifest);
    const fs::path manifest_dir = fs::absolute(fs::path(o->manifest)).parent_path();
    const fs::path out_dir = fs::absolute(fs::path(o->out)).lexically_normal();
    std::error_code ec;
    if (fs::exists(out_dir) && !fs::is_directory(out_dir)) throw Error(o->out, "exists and is not a folder");
    fs::create_directories(out_dir, ec);
    if (ec) throw Error(o->out, "cannot create: " + ec.message());

    // Cores: --threads, else all. Jobs x threads per job fill them unless told otherwise.
    const int cores = g.threads > 0 ? g.threads : std::max(1, tbb::info::default_concurrency());
    const int n = int(jobs.size());
    int workers = o->jobs, per_job = o->threads_per_job;
    if (!workers) workers = std::min(n, std::max(1, cores / std::max(1, per_job)));
    workers = std::min(workers, n);
    if (!per_job) per_job = std::max(1, cores / workers);

    std::vector<nlohmann::ordered_json> reports(jobs.size());
    std::atomic<size_t> next{0};
    std::mutex mutex;
    size_t done = 0, failed = 0, skipped = 0;
    const bool tty = !g.quiet && ::isatty(STDERR_FILENO);
    const auto worker = [&] {
      batch::RunSettings s;
      s.threads = per_job;
      s.force = o->force;
      for (size_t i; (i = next++) < jobs.size();) {
        nlohmann::ordered_json r;
        try {
          r = batch::run_job(jobs[i], manifest_dir, out_dir, s);
        } catch (const std::exception& e) {  // run_job reports a job's own failures; this is the file system
          r = {{"id", jobs[i].id}, {"command", jobs[i].command}, {"status", "failed"}, {"exit_code", 1}, {"error", e.what()}, {"seconds", 0.0}};
        }
        std::lock_guard lock(mutex);
        ++done;
        failed += r["status"] == "failed";
        skipped += r["status"] == "skipped";
        reports[i] = std::move(r);
        if (tty) {
          std::fprintf(stderr, "\rbatch %zu/%zu jobs (%zu failed, %zu skipped)", done, jobs.size(), failed, skipped);
          if (done == jobs.size()) std::fputc('\n', stderr);
          std::fflush(stderr);
        }
      }
    };
    std::vector<std::thread> pool;
    for (int w = 1; w < workers; ++w) pool.emplace_back(worker);
    worker();
    for (std::thread& t : pool) t.join();
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

    // The summary table.
    double job_seconds = 0;
    for (const nlohmann::ordered_json& r : reports) job_seconds += r.value("seconds", 0.0);
    const size_t ok = jobs.size() - failed - skipped;
    const std::string where = std::to_string(workers) + " worker(s) x " + std::to_string(per_job) + " thread(s)";
    std::fputs(batch::summary_table(reports, wall, where).c_str(), stdout);
    std::fflush(stdout);

    if (!o->report.empty()) {
      nlohmann::ordered_json j;
      j["manifest"] = o->manifest;
      j["output"] = out_dir.string();
      j["jobs"] = jobs.size();
      j["ok"] = ok;
      j["failed"] = failed;
      j["skipped"] = skipped;
      j["workers"] = workers;
      j["threads_per_job"] = per_job;
      j["seconds"] = {{"wall", wall}, {"jobs", job_seconds}};
      j["results"] = reports;
      const std::string text = j.dump(1) + "\n";
      write_file_atomic(o->report, text.data(), text.size());
    }
    return failed ? 1 : 0;
  };
}

}  // namespace texforge::cli
