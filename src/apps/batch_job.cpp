// texforge batch's jobs: manifest parsing, the argv of a job, content hashes (OpenSSL SHA-256) and
// running one job in-process with its own thread arena, log and atomic output folder.
#include "apps/batch_job.hpp"

#include <openssl/evp.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <map>
#include <memory>
#include <set>

#include "apps/commands.hpp"
#include "core/error.hpp"
#include "core/file.hpp"

namespace texforge::batch {

namespace {

struct CommandSpec {
  std::string name;
  std::string positional;      // the inputs key of the command's positional argument ("" = none)
  std::string default_output;  // inside the job folder; "." = the job folder itself
};

const std::vector<CommandSpec>& specs() {
  static const std::vector<CommandSpec> s = {
      {"capture", "", "model.glb"}, {"unwrap", "input", "model.glb"}, {"bake", "", "maps"},
      {"texture", "mesh", "model.glb"}, {"morph", "scan", "."},
  };
  return s;
}

const CommandSpec* find_spec(const std::string& name) {
  for (const CommandSpec& s : specs())
    if (s.name == name) return &s;
  return nullptr;
}

// Options batch sets itself (or that would print or escape the job folder).
const std::set<std::string>& reserved_options() {
  static const std::set<std::string> s = {"o", "output", "report", "json", "q", "quiet", "threads", "help", "h", "version"};
  return s;
}

[[noreturn]] void fail(const std::string& where, uint64_t line, const std::string& message) {
  if (line) throw Error::at_line(where, line, message);
  throw Error(where, message);
}

bool valid_id(const std::string& id) {
  if (id.empty() || id.size() > 128 || id[0] == '.' || id[0] == '-') return false;
  return std::all_of(id.begin(), id.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '-' || c == '_' || c == '.';
  });
}

// A relative path that stays inside its folder ("a/b.png"; not "/x", "../x", "a/../../x").
bool contained(const std::string& p) {
  if (p.empty()) return false;
  const fs::path path(p);
  if (path.is_absolute() || path.has_root_name()) return false;
  int depth = 0;
  for (const fs::path& part : path.lexically_normal()) {
    if (part == "..") --depth;
    else if (part != ".") ++depth;
    if (depth < 0) return false;
  }
  return true;
}

// inputs / outputs: an object of option name -> path string.
nlohmann::json paths_object(const nlohmann::json& j, const char* key, bool inside, const std::string& where, uint64_t line) {
  if (!j.contains(key)) return nlohmann::json::object();
  const nlohmann::json& o = j[key];
  if (!o.is_object()) fail(where, line, std::string("\"") + key + "\" must be an object of option name -> path");
  for (const auto& [name, value] : o.items()) {
    if (!value.is_string() || value.get<std::string>().empty())
      fail(where, line, std::string(key) + " \"" + name + "\": expected a path string");
    if (reserved_options().count(name)) fail(where, line, std::string(key) + " \"" + name + "\": batch sets this option itself");
    if (inside && !contained(value.get<std::string>()))
      fail(where, line, std::string(key) + " \"" + name + "\": '" + value.get<std::string>() + "' must be a relative path inside the job folder");
  }
  return o;
}

std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

// Every string in `j` that starts with `from` starts with `to` instead (the command's report names
// the temporary folder; the report names the final one).
void replace_prefix(nlohmann::ordered_json& j, const std::string& from, const std::string& to) {
  if (j.is_string()) {
    const std::string& s = j.get_ref<const std::string&>();
    if (s.compare(0, from.size(), from) == 0) j = to + s.substr(from.size());
  } else if (j.is_structured()) {
    for (auto& v : j) replace_prefix(v, from, to);
  }
}

std::string last_error_line(const std::string& log) {
  const std::string tag = "texforge: error: ";
  const size_t at = log.rfind(tag);
  if (at == std::string::npos) return {};
  const size_t end = log.find('\n', at);
  return log.substr(at + tag.size(), end == std::string::npos ? std::string::npos : end - at - tag.size());
}

void write_text(const fs::path& path, const std::string& text) { write_file_atomic(path.string(), text.data(), text.size()); }

struct Digest {
  std::unique_ptr<EVP_MD_CTX, void (*)(EVP_MD_CTX*)> ctx{EVP_MD_CTX_new(), EVP_MD_CTX_free};
  Digest() {
    if (!ctx || EVP_DigestInit_ex(ctx.get(), EVP_sha256(), nullptr) != 1) throw Error("SHA-256: cannot initialise OpenSSL");
  }
  void add(const void* data, size_t size) { EVP_DigestUpdate(ctx.get(), data, size); }
  void add(std::string_view s) { add(s.data(), s.size()); }
  std::string hex() {
    unsigned char md[EVP_MAX_MD_SIZE];
    unsigned int n = 0;
    EVP_DigestFinal_ex(ctx.get(), md, &n);
    static const char* digits = "0123456789abcdef";
    std::string out;
    for (unsigned i = 0; i < n; ++i) out += digits[md[i] >> 4], out += digits[md[i] & 15];
    return out;
  }
};

std::string file_hash(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path.string(), "cannot read");
  Digest d;
  std::vector<char> buf(1 << 20);
  while (in) {
    in.read(buf.data(), std::streamsize(buf.size()));
    d.add(buf.data(), size_t(in.gcount()));
  }
  if (in.bad()) throw Error(path.string(), "read failed");
  return d.hex();
}

}  // namespace

const std::vector<std::string>& job_commands() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (const CommandSpec& s : specs()) n.push_back(s.name);
    return n;
  }();
  return names;
}

Job parse_job(std::string_view text, const std::string& where, uint64_t line) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text.begin(), text.end());
  } catch (const nlohmann::json::parse_error& e) {
    std::string what = e.what();
    const size_t colon = what.find("; ");  // "[json.exception.parse_error.101] parse error at line 1, column 5: ..."
    fail(where, line, "invalid JSON" + (colon == std::string::npos ? std::string() : ": " + what.substr(colon + 2)));
  }
  if (!j.is_object()) fail(where, line, "a job must be a JSON object");
  static const std::set<std::string> keys = {"id", "command", "inputs", "options", "outputs", "output"};
  for (const auto& [k, v] : j.items())
    if (!keys.count(k)) fail(where, line, "unknown key \"" + k + "\" (expected id, command, inputs, options, outputs, output)");
  Job job;
  job.line = line;
  if (!j.contains("id") || !j["id"].is_string()) fail(where, line, "missing \"id\" (a string)");
  job.id = j["id"].get<std::string>();
  if (!valid_id(job.id))
    fail(where, line, "id '" + job.id + "': use letters, digits, '-', '_', '.' (not first), at most 128 characters");
  std::string names;
  for (const std::string& n : job_commands()) names += (names.empty() ? "" : ", ") + n;
  if (!j.contains("command") || !j["command"].is_string()) fail(where, line, "job '" + job.id + "': missing \"command\" (" + names + ")");
  job.command = j["command"].get<std::string>();
  const CommandSpec* spec = find_spec(job.command);
  if (!spec) fail(where, line, "job '" + job.id + "': unknown command '" + job.command + "' (expected " + names + ")");
  job.inputs = paths_object(j, "inputs", false, where, line);
  job.outputs = paths_object(j, "outputs", true, where, line);
  if (!spec->positional.empty() && !job.inputs.contains(spec->positional))
    fail(where, line, "job '" + job.id + "': " + job.command + " needs inputs.\"" + spec->positional + "\"");
  if (j.contains("options")) {
    if (!j["options"].is_object()) fail(where, line, "\"options\" must be an object of option name -> value");
    for (const auto& [name, value] : j["options"].items()) {
      if (reserved_options().count(name)) fail(where, line, "option \"" + name + "\": batch sets this option itself");
      if (name.empty() || name[0] == '-') fail(where, line, "option \"" + name + "\": give the name without dashes");
      const auto scalar = [](const nlohmann::json& v) { return v.is_boolean() || v.is_number() || v.is_string(); };
      bool ok = scalar(value);
      if (value.is_array()) ok = std::all_of(value.begin(), value.end(), [&](const nlohmann::json& v) { return scalar(v) && !v.is_boolean(); });
      if (!ok) fail(where, line, "option \"" + name + "\": expected true/false, a number, a string or an array of them");
    }
    job.options = j["options"];
  }
  job.output = spec->default_output;
  if (j.contains("output")) {
    if (!j["output"].is_string() || !contained(j["output"].get<std::string>()))
      fail(where, line, "\"output\" must be a relative path inside the job folder");
    job.output = j["output"].get<std::string>();
  }
  return job;
}

std::vector<Job> read_manifest(const fs::path& manifest) {
  std::ifstream in(manifest, std::ios::binary);
  if (!in) throw Error(manifest.string(), "cannot read the manifest");
  std::vector<Job> jobs;
  std::map<std::string, uint64_t> seen;
  std::string text;
  uint64_t line = 0;
  while (std::getline(in, text)) {
    ++line;
    if (text.find_first_not_of(" \t\r") == std::string::npos) continue;
    Job job = parse_job(text, manifest.string(), line);
    const auto [it, fresh] = seen.emplace(job.id, line);
    if (!fresh) throw Error::at_line(manifest.string(), line, "duplicate id '" + job.id + "' (first on line " + std::to_string(it->second) + ")");
    jobs.push_back(std::move(job));
  }
  if (in.bad()) throw Error(manifest.string(), "read failed");
  if (jobs.empty()) throw Error(manifest.string(), "no jobs in the manifest");
  return jobs;
}

std::vector<std::string> job_argv(const Job& job, const fs::path& manifest_dir, const fs::path& job_dir) {
  const CommandSpec* spec = find_spec(job.command);
  if (!spec) throw Error("unknown command '" + job.command + "'");
  std::vector<std::string> argv = {"texforge", job.command};
  const auto input = [&](const std::string& rel) { return (manifest_dir / rel).lexically_normal().string(); };
  if (!spec->positional.empty()) argv.push_back(input(job.inputs[spec->positional].get<std::string>()));
  for (const auto& [name, value] : job.inputs.items())
    if (name != spec->positional) argv.push_back("--" + name), argv.push_back(input(value.get<std::string>()));
  const auto text = [](const nlohmann::json& v) { return v.is_string() ? v.get<std::string>() : v.dump(); };
  for (const auto& [name, value] : job.options.items()) {
    if (value.is_boolean()) {
      if (value.get<bool>()) argv.push_back("--" + name);
      continue;
    }
    argv.push_back("--" + name);
    if (value.is_array())
      for (const nlohmann::json& v : value) argv.push_back(text(v));
    else
      argv.push_back(text(value));
  }
  for (const auto& [name, value] : job.outputs.items())
    argv.push_back("--" + name), argv.push_back((job_dir / value.get<std::string>()).lexically_normal().string());
  const fs::path out = (job_dir / job.output).lexically_normal();
  argv.push_back("-o");
  argv.push_back(job.output == "." ? job_dir.string() : out.string());
  argv.push_back("--report");
  argv.push_back((job_dir / ".command-report.json").string());
  argv.push_back("-q");
  return argv;
}

std::string sha256_hex(std::string_view bytes) {
  Digest d;
  d.add(bytes);
  return d.hex();
}

std::string content_hash(const fs::path& path) {
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (ec || !fs::exists(st)) throw Error(path.string(), "no such file or folder");
  if (!fs::is_directory(st)) return file_hash(path);
  std::vector<std::pair<std::string, fs::path>> files;
  for (const fs::directory_entry& e : fs::recursive_directory_iterator(path, ec))
    if (e.is_regular_file()) files.emplace_back(fs::relative(e.path(), path).generic_string(), e.path());
  if (ec) throw Error(path.string(), "cannot list the folder: " + ec.message());
  std::sort(files.begin(), files.end());
  Digest d;
  for (const auto& [rel, p] : files) {
    d.add(rel);
    d.add("\0", 1);
    d.add(file_hash(p));
    d.add("\n", 1);
  }
  return d.hex();
}

std::string job_hash(const Job& job, const fs::path& manifest_dir) {
  // nlohmann::json (not ordered_json) sorts object keys: the same options in any order hash alike.
  nlohmann::json h;
  h["texforge"] = TEXFORGE_VERSION;
  h["command"] = job.command;
  h["options"] = job.options;
  h["outputs"] = job.outputs;
  h["output"] = job.output;
  nlohmann::json inputs = nlohmann::json::object();
  for (const auto& [name, value] : job.inputs.items()) inputs[name] = content_hash(manifest_dir / value.get<std::string>());
  h["inputs"] = inputs;
  return sha256_hex(h.dump());
}

std::optional<nlohmann::ordered_json> finished_report(const Job& job, const std::string& hash, const fs::path& out_dir) {
  std::error_code ec;
  const fs::path final_dir = out_dir / job.id;
  const fs::path recorded = final_dir / "report.json";
  if (!fs::is_regular_file(recorded, ec)) return std::nullopt;
  try {
    const std::vector<char> bytes = read_file(recorded.string());
    nlohmann::ordered_json old = nlohmann::ordered_json::parse(bytes.begin(), bytes.end());
    if (old.value("status", "") != "ok" || old.value("input_hash", "") != hash || !fs::exists(final_dir / job.output, ec))
      return std::nullopt;
    old["status"] = "skipped";
    old["recorded_seconds"] = old.value("seconds", 0.0);
    return old;
  } catch (const std::exception&) {
    return std::nullopt;  // an unreadable report: the job runs again
  }
}

nlohmann::ordered_json job_json(const Job& job) {
  return {{"id", job.id},         {"command", job.command}, {"inputs", job.inputs},
          {"options", job.options}, {"outputs", job.outputs}, {"output", job.output}};
}

std::string summary_table(const std::vector<nlohmann::ordered_json>& reports, double wall_seconds, const std::string& where) {
  const auto secs = [](double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.2f", v);
    return std::string(buf);
  };
  const auto line = [](const char* format, auto... args) {
    const int n = std::snprintf(nullptr, 0, format, args...);
    std::string text(size_t(n) + 1, '\0');
    std::snprintf(text.data(), text.size(), format, args...);
    text.pop_back();
    return text;
  };
  int id_width = 2;
  for (const nlohmann::ordered_json& r : reports) id_width = std::max(id_width, int(r.value("id", "").size()));
  std::string out = line("%-*s  %-8s %-8s %4s %8s  %s\n", id_width, "id", "command", "status", "exit", "seconds", "error");
  double job_seconds = 0;
  size_t ok = 0, failed = 0, skipped = 0;
  for (const nlohmann::ordered_json& r : reports) {
    const double sec = r.value("seconds", 0.0);
    job_seconds += sec;
    const std::string status = r.value("status", "");
    ok += status == "ok";
    failed += status == "failed";
    skipped += status == "skipped";
    std::string error = r.contains("error") && r["error"].is_string() && status == "failed" ? r["error"].get<std::string>() : "";
    if (error.size() > 160) error = error.substr(0, 157) + "...";  // the whole line is in the job's report
    const int exit_code = r.contains("exit_code") && r["exit_code"].is_number() ? r["exit_code"].get<int>() : -1;
    out += line("%-*s  %-8s %-8s %4d %8s  %s\n", id_width, r.value("id", "").c_str(), r.value("command", "").c_str(),
                status.c_str(), exit_code, secs(sec).c_str(), error.c_str());
  }
  out += line("%zu jobs: %zu ok, %zu failed, %zu skipped; %s s wall, %s s in jobs; %s\n", reports.size(), ok, failed, skipped,
              secs(wall_seconds).c_str(), secs(job_seconds).c_str(), where.c_str());
  return out;
}

nlohmann::ordered_json run_job(const Job& job, const fs::path& manifest_dir, const fs::path& out_dir, const RunSettings& settings) {
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  const fs::path final_dir = out_dir / job.id;
  const fs::path tmp_dir = out_dir / (".tmp-" + job.id);
  const fs::path old_dir = out_dir / (".old-" + job.id);
  const int threads = std::max(1, settings.threads);

  nlohmann::ordered_json r;
  r["id"] = job.id;
  r["command"] = job.command;
  r["status"] = "failed";
  r["exit_code"] = 1;
  r["error"] = nullptr;
  r["input_hash"] = nullptr;
  r["started"] = utc_now();
  r["threads"] = threads;
  std::string log;
  const auto seconds = [&] { return std::chrono::duration<double>(clock::now() - t0).count(); };
  // A failed job: its folder holds only the log and this report (no earlier or partial outputs).
  // Messages name the job's folder, not the temporary one it ran in.
  const auto untmp = [&](std::string& text) {
    const std::string from = tmp_dir.string(), to = final_dir.string();
    for (size_t at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size())) text.replace(at, from.size(), to);
  };
  const auto failed = [&](std::string error) {
    untmp(error);
    untmp(log);
    r["error"] = error;
    r["seconds"] = seconds();
    std::error_code ec;
    fs::remove_all(tmp_dir, ec);
    fs::remove_all(final_dir, ec);
    fs::create_directories(final_dir, ec);
    if (ec) {
      r["error"] = error + "; and " + final_dir.string() + ": cannot create: " + ec.message();
      return r;
    }
    try {
      write_text(final_dir / "log.txt", log);
      write_text(final_dir / "report.json", r.dump(1) + "\n");
    } catch (const std::exception&) {
    }
    return r;
  };

  std::string hash;
  try {
    hash = job_hash(job, manifest_dir);
  } catch (const std::exception& e) {
    log += std::string("texforge: error: ") + e.what() + "\n";
    return failed(e.what());
  }
  r["input_hash"] = hash;

  // Resume: the recorded report says this very job finished, and its output is still there.
  if (!settings.force)
    if (std::optional<nlohmann::ordered_json> old = finished_report(job, hash, out_dir)) {
      (*old)["seconds"] = seconds();
      return *old;
    }

  std::error_code ec;
  fs::remove_all(tmp_dir, ec);
  fs::create_directories(tmp_dir, ec);
  if (ec) {
    log += "texforge: error: " + tmp_dir.string() + ": cannot create: " + ec.message() + "\n";
    return failed(tmp_dir.string() + ": cannot create: " + ec.message());
  }
  // The folders the outputs go in.
  for (const auto& [name, value] : job.outputs.items()) fs::create_directories((tmp_dir / value.get<std::string>()).parent_path(), ec);
  if (job.output != ".") fs::create_directories((tmp_dir / job.output).parent_path(), ec);
  const std::vector<std::string> args = job_argv(job, manifest_dir, tmp_dir);
  std::vector<const char*> argv;
  for (const std::string& a : args) argv.push_back(a.c_str());
  argv.push_back(nullptr);
  int rc = 1;
  {
    cli::JobScope scope(log);
    try {
      tbb::task_arena arena(threads);
      arena.execute([&] { rc = cli::run_cli(int(args.size()), argv.data()); });
    } catch (const std::exception& e) {
      cli::print_error(e.what());
      rc = 1;
    }
  }
  // The argv as the final folder will hold it.
  nlohmann::ordered_json jargs = args;
  replace_prefix(jargs, tmp_dir.string(), final_dir.string());
  r["argv"] = jargs;
  r["exit_code"] = rc;

  nlohmann::ordered_json command_report = nullptr;
  const fs::path report_path = tmp_dir / ".command-report.json";
  if (fs::is_regular_file(report_path, ec)) {
    try {
      const std::vector<char> bytes = read_file(report_path.string());
      command_report = nlohmann::ordered_json::parse(bytes.begin(), bytes.end());
      replace_prefix(command_report, tmp_dir.string(), final_dir.string());
    } catch (const std::exception&) {
    }
    fs::remove(report_path, ec);
  }
  if (rc != 0) {
    const std::string error = last_error_line(log);
    return failed(error.empty() ? job.command + " exited with status " + std::to_string(rc) : error);
  }

  // JSON files the command wrote into the job folder (morph.json) name the final folder, not the
  // temporary one: every string that starts with the temporary folder's path.
  for (const fs::directory_entry& e : fs::recursive_directory_iterator(tmp_dir, ec)) {
    if (!e.is_regular_file() || e.path().extension() != ".json") continue;
    try {
      const std::vector<char> bytes = read_file(e.path().string());
      std::string text(bytes.begin(), bytes.end());
      const std::string from = nlohmann::json(tmp_dir.string()).dump();  // "\"/out/.tmp-id\""
      const std::string needle = from.substr(0, from.size() - 1), to = nlohmann::json(final_dir.string()).dump();
      const std::string replacement = to.substr(0, to.size() - 1);
      bool changed = false;
      for (size_t at = text.find(needle); at != std::string::npos; at = text.find(needle, at + replacement.size())) {
        text.replace(at, needle.size(), replacement);
        changed = true;
      }
      if (changed) write_text(e.path(), text);
    } catch (const std::exception&) {
    }
  }

  // The outputs, by relative path (sorted: the same listing wherever the job runs).
  nlohmann::ordered_json files = nlohmann::ordered_json::object();
  std::vector<std::pair<std::string, uintmax_t>> listing;
  for (const fs::directory_entry& e : fs::recursive_directory_iterator(tmp_dir, ec))
    if (e.is_regular_file()) listing.emplace_back(fs::relative(e.path(), tmp_dir).generic_string(), e.file_size());
  std::sort(listing.begin(), listing.end());
  for (const auto& [name, size] : listing) files[name] = size;
  r["files"] = files;
  r["command_report"] = command_report;
  r["status"] = "ok";
  r["seconds"] = seconds();
  untmp(log);
  try {
    write_text(tmp_dir / "log.txt", log);
    write_text(tmp_dir / "report.json", r.dump(1) + "\n");
    // Swap the finished folder in: the old one aside, the new one in place, the old one removed.
    fs::remove_all(old_dir, ec);
    if (fs::exists(final_dir)) fs::rename(final_dir, old_dir);
    fs::rename(tmp_dir, final_dir);
    fs::remove_all(old_dir, ec);
  } catch (const std::exception& e) {
    log += std::string("texforge: error: ") + e.what() + "\n";
    r["status"] = "failed";
    r["exit_code"] = 1;
    r.erase("files");
    return failed(e.what());
  }
  return r;
}

nlohmann::ordered_json run_job(const std::string& job_line, const fs::path& manifest_dir, const fs::path& out_dir,
                               const RunSettings& settings) {
  return run_job(parse_job(job_line, "job", 0), manifest_dir, out_dir, settings);
}

}  // namespace texforge::batch
