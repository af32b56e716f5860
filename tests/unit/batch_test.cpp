// texforge batch's pure parts: manifest lines -> jobs (and their errors), a job's argv, SHA-256
// and content hashes of inputs, the per-thread diagnostics capture.
#include <gtest/gtest.h>

#include <fstream>
#include <thread>

#include "apps/batch_job.hpp"
#include "apps/commands.hpp"
#include "test_util.hpp"

namespace texforge {
namespace {

namespace fs = std::filesystem;
using batch::Job;

void write(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << text;
}

TEST(BatchHash, Sha256KnownVectors) {
  EXPECT_EQ(batch::sha256_hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(batch::sha256_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  const fs::path dir = test::temp_dir("batch_sha");
  write(dir / "abc.txt", "abc");
  EXPECT_EQ(batch::content_hash(dir / "abc.txt"), batch::sha256_hex("abc"));
}

TEST(BatchManifest, ParsesAJobWithDefaults) {
  const Job j = batch::parse_job(
      R"({"id": "spot-1", "command": "unwrap", "inputs": {"input": "m/spot.obj"}, "options": {"resolution": 256, "checker": true, "method": "abf", "axis": [0, 0, 1], "web": false}})",
      "m.jsonl", 4);
  EXPECT_EQ(j.id, "spot-1");
  EXPECT_EQ(j.command, "unwrap");
  EXPECT_EQ(j.output, "model.glb");
  EXPECT_EQ(j.line, 4u);
  EXPECT_EQ(batch::parse_job(R"({"id": "b", "command": "bake", "inputs": {"high": "h.obj", "low": "l.obj"}})", "m", 1).output, "maps");
  EXPECT_EQ(batch::parse_job(R"({"id": "c", "command": "morph", "inputs": {"scan": "s.ply"}})", "m", 1).output, ".");

  const std::vector<std::string> argv = batch::job_argv(j, "/data", "/out/.tmp-spot-1");
  // Options in name order (the same argv for the same job, however its line orders them).
  const std::vector<std::string> want = {"texforge", "unwrap", "/data/m/spot.obj", "--axis", "0", "0", "1", "--checker", "--method",
                                         "abf", "--resolution", "256", "-o", "/out/.tmp-spot-1/model.glb", "--report",
                                         "/out/.tmp-spot-1/.command-report.json", "-q"};
  EXPECT_EQ(argv, want);

  // An absolute input stays as it is (shared storage); outputs stay inside the job folder.
  const Job b = batch::parse_job(
      R"({"id": "b", "command": "bake", "inputs": {"high": "/shared/h.ply", "low": "l.obj"}, "outputs": {"coverage": "c/mask.png"}})", "m", 1);
  const std::vector<std::string> want_b = {"texforge", "bake", "--high", "/shared/h.ply", "--low", "/data/l.obj", "--coverage",
                                           "/job/c/mask.png", "-o", "/job/maps", "--report", "/job/.command-report.json", "-q"};
  EXPECT_EQ(batch::job_argv(b, "/data", "/job"), want_b);
}

TEST(BatchManifest, BadLinesAreErrorsNamingTheLine) {
  const auto err = [](const std::string& line) { return test::error_of([&] { batch::parse_job(line, "m.jsonl", 7); }); };
  EXPECT_NE(err(R"({"id": "a", "command": "unwrap",)").find("m.jsonl:7: invalid JSON"), std::string::npos);
  EXPECT_EQ(err("[1, 2]"), "m.jsonl:7: a job must be a JSON object");
  EXPECT_NE(err(R"({"id": "a", "command": "paint"})").find("m.jsonl:7: job 'a': unknown command 'paint' (expected capture, unwrap"),
            std::string::npos);
  EXPECT_NE(err(R"({"command": "unwrap"})").find("missing \"id\""), std::string::npos);
  EXPECT_NE(err(R"({"id": "../x", "command": "unwrap", "inputs": {"input": "a.obj"}})").find("id '../x'"), std::string::npos);
  EXPECT_NE(err(R"({"id": "a", "command": "unwrap"})").find("unwrap needs inputs.\"input\""), std::string::npos);
  EXPECT_NE(err(R"({"id": "a", "command": "unwrap", "inputs": {"input": "a.obj"}, "options": {"threads": 4}})")
                .find("option \"threads\": batch sets this option itself"),
            std::string::npos);
  EXPECT_NE(err(R"({"id": "a", "command": "unwrap", "inputs": {"input": "a.obj"}, "output": "../b.glb"})").find("\"output\""),
            std::string::npos);
  EXPECT_NE(err(R"({"id": "a", "command": "unwrap", "inputs": {"input": "a.obj"}, "outputs": {"layout": "/tmp/l.png"}})")
                .find("inside the job folder"),
            std::string::npos);
  EXPECT_NE(err(R"({"id": "a", "command": "unwrap", "inputs": {"input": "a.obj"}, "option": {}})").find("unknown key \"option\""),
            std::string::npos);
  EXPECT_NE(err(R"({"id": "a", "command": "unwrap", "inputs": {"input": "a.obj"}, "options": {"max-angle": {"x": 1}}})")
                .find("option \"max-angle\""),
            std::string::npos);
}

TEST(BatchManifest, ReadsRecordByRecordAndRefusesDuplicates) {
  const fs::path dir = test::temp_dir("batch_manifest");
  const std::string a = R"({"id": "a", "command": "unwrap", "inputs": {"input": "a.obj"}})";
  const std::string b = R"({"id": "b", "command": "unwrap", "inputs": {"input": "b.obj"}})";
  write(dir / "ok.jsonl", a + "\n\n" + b + "\n");
  const std::vector<Job> jobs = batch::read_manifest(dir / "ok.jsonl");
  ASSERT_EQ(jobs.size(), 2u);
  EXPECT_EQ(jobs[1].id, "b");
  EXPECT_EQ(jobs[1].line, 3u);
  write(dir / "dup.jsonl", a + "\n" + b + "\n" + a + "\n");
  EXPECT_EQ(test::error_of([&] { batch::read_manifest(dir / "dup.jsonl"); }),
            (dir / "dup.jsonl").string() + ":3: duplicate id 'a' (first on line 1)");
  write(dir / "bad.jsonl", a + "\nnot json\n");
  EXPECT_NE(test::error_of([&] { batch::read_manifest(dir / "bad.jsonl"); }).find("bad.jsonl:2: invalid JSON"), std::string::npos);
  write(dir / "empty.jsonl", "\n  \n");
  EXPECT_NE(test::error_of([&] { batch::read_manifest(dir / "empty.jsonl"); }).find("no jobs"), std::string::npos);
}

TEST(BatchHash, FollowsContentOptionsAndCommandNotPathsOrKeyOrder) {
  const fs::path dir = test::temp_dir("batch_hash");
  write(dir / "a/mesh.obj", "v 0 0 0\n");
  write(dir / "b/copy.obj", "v 0 0 0\n");
  write(dir / "imgs/1.png", "one");
  write(dir / "imgs/sub/2.png", "two");
  const auto hash = [&](const std::string& line) { return batch::job_hash(batch::parse_job(line, "m", 1), dir); };
  const std::string base = hash(R"({"id": "x", "command": "unwrap", "inputs": {"input": "a/mesh.obj"}, "options": {"resolution": 256, "padding": 2}})");
  EXPECT_EQ(base.size(), 64u);
  // The id, the input's path and the order of the options do not matter.
  EXPECT_EQ(base, hash(R"({"id": "y", "command": "unwrap", "inputs": {"input": "b/copy.obj"}, "options": {"padding": 2, "resolution": 256}})"));
  EXPECT_NE(base, hash(R"({"id": "x", "command": "unwrap", "inputs": {"input": "a/mesh.obj"}, "options": {"resolution": 512, "padding": 2}})"));
  EXPECT_NE(base, hash(R"({"id": "x", "command": "unwrap", "inputs": {"input": "a/mesh.obj"}, "options": {"resolution": 256}})"));
  EXPECT_NE(base, hash(R"({"id": "x", "command": "unwrap", "inputs": {"input": "a/mesh.obj"}, "options": {"resolution": 256, "padding": 2}, "output": "m.obj"})"));
  write(dir / "a/mesh.obj", "v 0 0 1\n");
  EXPECT_NE(base, hash(R"({"id": "x", "command": "unwrap", "inputs": {"input": "a/mesh.obj"}, "options": {"resolution": 256, "padding": 2}})"));

  // A folder: every file's relative path and bytes.
  const std::string folder = batch::content_hash(dir / "imgs");
  write(dir / "imgs/sub/2.png", "TWO");
  const std::string changed = batch::content_hash(dir / "imgs");
  EXPECT_NE(folder, changed);
  fs::rename(dir / "imgs/sub/2.png", dir / "imgs/sub/3.png");
  EXPECT_NE(changed, batch::content_hash(dir / "imgs"));
  EXPECT_EQ(test::error_of([&] { batch::content_hash(dir / "nope.obj"); }), (dir / "nope.obj").string() + ": no such file or folder");
}

TEST(BatchLog, JobScopeCapturesThisThreadsDiagnostics) {
  std::string outer, inner;
  {
    cli::JobScope a(outer);
    cli::print_warning("first");
    {
      cli::JobScope b(inner);
      cli::print_error("second");
    }
    std::string other;
    std::thread([&] {
      cli::JobScope c(other);
      cli::print_warning("elsewhere");
    }).join();
    cli::print_warning("third");
    EXPECT_EQ(other, "texforge: warning: elsewhere\n");
  }
  EXPECT_EQ(outer, "texforge: warning: first\ntexforge: warning: third\n");
  EXPECT_EQ(inner, "texforge: error: second\n");
}

}  // namespace
}  // namespace texforge
