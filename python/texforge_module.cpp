// _texforge: the compiled half of the Python module `texforge` (python/texforge/__init__.py is the
// other). The only file that includes pybind11. Meshes are texforge::Mesh objects whose arrays are
// numpy views of the C++ storage; commands parse their options with the CLI's own CLI11
// definitions (apps/commands.hpp), so names, defaults, ranges and errors are the CLI's.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <CLI/CLI.hpp>
#include <tbb/global_control.h>

#include <algorithm>
#include <cstring>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "apps/batch_job.hpp"
#include "apps/commands.hpp"
#include "core/error.hpp"
#include "core/mesh.hpp"
#include "io/io.hpp"

namespace py = pybind11;
using namespace texforge;

namespace {

static_assert(sizeof(Vec2f) == 2 * sizeof(float) && sizeof(Vec3f) == 3 * sizeof(float) &&
              sizeof(Vec4f) == 4 * sizeof(float) && sizeof(Tri) == 3 * sizeof(uint32_t));

std::string dump(const nlohmann::ordered_json& j) {
  return j.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace);  // paths may not be UTF-8
}

// --- numpy views of std::vector storage -------------------------------------------------------

// A (rows, cols) numpy array over v's elements, kept alive by `owner` (the Python Mesh): no copy.
// Writing into it writes the mesh; resizing the attribute (assigning a new array) detaches it.
template <typename Scalar, typename Elem>
py::array view_of(std::vector<Elem>& v, size_t cols, py::handle owner) {
  static_assert(sizeof(Elem) % sizeof(Scalar) == 0);
  std::vector<py::ssize_t> shape{py::ssize_t(v.size())}, strides{py::ssize_t(sizeof(Elem))};
  if (cols > 1) {
    shape.push_back(py::ssize_t(cols));
    strides.push_back(py::ssize_t(sizeof(Scalar)));
  }
  if (v.empty()) return py::array(py::dtype::of<Scalar>(), shape, strides);  // numpy owns a 0-size buffer
  return py::array(py::dtype::of<Scalar>(), shape, strides, reinterpret_cast<Scalar*>(v.data()), owner);
}

// Copies a numpy array (any dtype numpy can cast to Scalar) of shape (n, cols) into v, an attribute
// of the Python Mesh `self`. Same length: the values are copied into the existing storage (views
// see them). Another length: the old storage is retired into self._retired rather than freed, so
// views taken before stay valid (they keep showing the old values) instead of dangling.
template <typename Scalar, typename Elem>
void assign_from(py::handle self, std::vector<Elem>& v, const py::handle& obj, size_t cols, const char* name) {
  std::vector<Elem> fresh;
  if (!obj.is_none()) {
    auto a = py::array_t<Scalar, py::array::c_style | py::array::forcecast>::ensure(obj);
    if (!a) throw py::type_error(std::string(name) + ": expected an array of numbers");
    const bool ok = cols == 1 ? a.ndim() == 1 : (a.ndim() == 2 && size_t(a.shape(1)) == cols);
    if (!ok && a.size() != 0)
      throw py::value_error(std::string(name) + ": expected shape (n," + std::to_string(cols) + ")" +
                            (cols == 1 ? " or (n,)" : "") + ", got ndim " + std::to_string(a.ndim()));
    const size_t n = a.size() / cols;
    if (n == v.size()) {
      if (n) std::memcpy(static_cast<void*>(v.data()), a.data(), n * sizeof(Elem));
      return;
    }
    fresh.resize(n);
    if (n) std::memcpy(static_cast<void*>(fresh.data()), a.data(), n * sizeof(Elem));
  } else if (v.empty()) {
    return;
  }
  if (v.capacity() > 0) {
    auto* old = new std::vector<Elem>(std::move(v));
    py::capsule keep(old, [](void* p) { delete static_cast<std::vector<Elem>*>(p); });
    if (!py::hasattr(self, "_retired")) self.attr("_retired") = py::list();
    self.attr("_retired").attr("append")(keep);
  }
  v = std::move(fresh);
}

// --- progress callbacks into Python ----------------------------------------------------------

struct CallbackFailed : std::exception {
  const char* what() const noexcept override { return "progress callback raised"; }
};

// Calls `fn(stage, fraction)` with the GIL reacquired, at most once per 0.1% step or stage
// change, from whichever thread reports. A Python exception in fn stops the command (the
// library sees a C++ exception) and is raised again once the call returns.
struct PyProgress {
  py::handle fn;  // borrowed: the caller's argument outlives the call
  std::mutex mutex;
  std::string stage;
  int last = -1;
  std::optional<py::error_already_set> error;
};

ProgressCallback make_progress(const std::shared_ptr<PyProgress>& st) {
  if (!st) return [](std::string_view, double) {};  // no callback: no terminal bar either
  return [st](std::string_view stage, double fraction) {
    std::lock_guard<std::mutex> lock(st->mutex);
    if (st->error) throw CallbackFailed{};
    const int permille = fraction < 0 ? 0 : fraction > 1 ? 1000 : int(fraction * 1000);
    if (stage == st->stage && permille == st->last) return;
    st->stage = std::string(stage);
    st->last = permille;
    py::gil_scoped_acquire gil;
    try {
      st->fn(py::str(std::string(stage)), fraction);
    } catch (py::error_already_set& e) {
      st->error.emplace(std::move(e));
      throw CallbackFailed{};
    }
  };
}

std::shared_ptr<PyProgress> progress_state(const py::object& fn) {
  if (fn.is_none()) return nullptr;
  if (!PyCallable_Check(fn.ptr())) throw py::type_error("progress: expected a callable(stage, fraction) or None");
  auto st = std::make_shared<PyProgress>();
  st->fn = fn;
  return st;
}

// Runs `work` without the GIL, with progress routed to Python; rethrows a callback's exception.
template <typename F>
auto without_gil(const std::shared_ptr<PyProgress>& st, F&& work) {
  try {
    py::gil_scoped_release nogil;
    cli::ProgressOverride route(make_progress(st));
    return work();
  } catch (const CallbackFailed&) {
    if (st && st->error) {
      py::error_already_set e = std::move(*st->error);
      st->error.reset();
      throw e;
    }
    throw;
  } catch (const CLI::ParseError& e) {  // the CLI's option errors, raised as texforge.Error
    throw Error(e.what());
  }
}

// --- commands run as on the command line -----------------------------------------------------

// One subcommand's CLI11 app, built as run_cli builds it (cli::command_specs, cli::add_command).
struct Command {
  CLI::App app;
  cli::GlobalOptions g;
  cli::Run run;
  explicit Command(const std::string& name) : app("texforge " + name) {
    const auto& specs = cli::command_specs();
    const auto it = std::find_if(specs.begin(), specs.end(), [&](const cli::CommandSpec& c) { return c.name == name; });
    if (it == specs.end()) throw Error("unknown texforge command '" + name + "'");
    app.name(name);
    run = cli::add_command(app, *it, g);
  }
};

int run_command(const std::string& name, const std::vector<std::string>& args, const py::object& progress) {
  auto st = progress_state(progress);
  return without_gil(st, [&] {
    Command c(name);
    std::vector<std::string> reversed(args.rbegin(), args.rend());  // CLI11 takes a vector back to front
    c.app.parse(reversed);
    // --threads caps TBB for the call (process-wide, as in the CLI).
    std::optional<tbb::global_control> threads;
    if (c.g.threads > 0) threads.emplace(tbb::global_control::max_allowed_parallelism, size_t(c.g.threads));
    if (c.run) return c.run();
    return 0;
  });
}

std::string command_help(const std::string& name) {
  Command c(name);
  return c.app.help();
}

// --- images ---------------------------------------------------------------------------------

py::array image_array(Image&& image) {
  auto* owned = new Image(std::move(image));
  py::capsule free_when_done(owned, [](void* p) { delete static_cast<Image*>(p); });
  const size_t bpc = bytes_per_channel(owned->type);
  py::dtype dt = owned->type == PixelType::u8    ? py::dtype::of<uint8_t>()
                 : owned->type == PixelType::u16 ? py::dtype::of<uint16_t>()
                                                 : py::dtype::of<float>();
  std::vector<py::ssize_t> shape{owned->height, owned->width, owned->channels};
  std::vector<py::ssize_t> strides{py::ssize_t(owned->row_bytes()), py::ssize_t(owned->channels * bpc), py::ssize_t(bpc)};
  return py::array(dt, shape, strides, owned->data.data(), free_when_done);
}

}  // namespace

PYBIND11_MODULE(_texforge, m) {
  m.doc() = "texforge's compiled core; use the `texforge` package, not this module.";
  m.attr("__version__") = TEXFORGE_VERSION;

  // texforge::Error -> texforge.Error(message, file=...) (the class is defined in __init__.py).
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const Error& e) {
      py::object cls = py::module_::import("texforge").attr("Error");
      py::object exc = cls(py::str(e.what()), py::arg("file") = e.file(), py::arg("message") = e.message());
      PyErr_SetObject(cls.ptr(), exc.ptr());
    } catch (const CLI::ParseError& e) {
      py::object cls = py::module_::import("texforge").attr("Error");
      py::object exc = cls(py::str(e.what()));
      PyErr_SetObject(cls.ptr(), exc.ptr());
    }
  });

  py::class_<Mesh>(m, "Mesh", py::dynamic_attr(), R"doc(A triangle mesh (texforge::Mesh).

Array attributes are numpy views of the C++ storage (no copy; writes go into the mesh) and stay
valid while the Mesh lives; assigning an attribute copies the new array in (same length: into the
same storage, so earlier views show the new values; another length: new storage, earlier views keep
the old values):
  positions (N,3) float32, triangles (M,3) uint32,
  uv (K,2) float32 + uv_index (M,3) uint32 (per corner: corner c of face f uses uv[uv_index[f,c]]),
  normals (K,3) float32 + normal_index (M,3), tangents (K,4) float32 + tangent_index (M,3),
  colors (N,4) float32 (per vertex RGBA, sRGB as stored), face_segment (M,) int32,
  face_chart (M,) int32 (UV chart per face, set by unwrap).
segment_names, material_names and texture_uris are copies (lists of str).)doc")
      .def(py::init<>())
      .def("copy", [](const Mesh& self) { return Mesh(self); }, "A deep copy.")
      .def_property_readonly("vertex_count", &Mesh::vertex_count)
      .def_property_readonly("triangle_count", &Mesh::triangle_count)
      .def_property(
          "positions", [](py::object self) { return view_of<float>(self.cast<Mesh&>().positions, 3, self); },
          [](py::object self, py::handle a) { assign_from<float>(self, self.cast<Mesh&>().positions, a, 3, "positions"); })
      .def_property(
          "triangles", [](py::object self) { return view_of<uint32_t>(self.cast<Mesh&>().triangles, 3, self); },
          [](py::object self, py::handle a) { assign_from<uint32_t>(self, self.cast<Mesh&>().triangles, a, 3, "triangles"); })
      .def_property(
          "uv", [](py::object self) { return view_of<float>(self.cast<Mesh&>().uv.values, 2, self); },
          [](py::object self, py::handle a) { assign_from<float>(self, self.cast<Mesh&>().uv.values, a, 2, "uv"); })
      .def_property(
          "uv_index", [](py::object self) { return view_of<uint32_t>(self.cast<Mesh&>().uv.index, 3, self); },
          [](py::object self, py::handle a) { assign_from<uint32_t>(self, self.cast<Mesh&>().uv.index, a, 3, "uv_index"); })
      .def_property(
          "normals", [](py::object self) { return view_of<float>(self.cast<Mesh&>().normal.values, 3, self); },
          [](py::object self, py::handle a) { assign_from<float>(self, self.cast<Mesh&>().normal.values, a, 3, "normals"); })
      .def_property(
          "normal_index", [](py::object self) { return view_of<uint32_t>(self.cast<Mesh&>().normal.index, 3, self); },
          [](py::object self, py::handle a) { assign_from<uint32_t>(self, self.cast<Mesh&>().normal.index, a, 3, "normal_index"); })
      .def_property(
          "tangents", [](py::object self) { return view_of<float>(self.cast<Mesh&>().tangent.values, 4, self); },
          [](py::object self, py::handle a) { assign_from<float>(self, self.cast<Mesh&>().tangent.values, a, 4, "tangents"); })
      .def_property(
          "tangent_index", [](py::object self) { return view_of<uint32_t>(self.cast<Mesh&>().tangent.index, 3, self); },
          [](py::object self, py::handle a) { assign_from<uint32_t>(self, self.cast<Mesh&>().tangent.index, a, 3, "tangent_index"); })
      .def_property(
          "colors", [](py::object self) { return view_of<float>(self.cast<Mesh&>().colors, 4, self); },
          [](py::object self, py::handle a) { assign_from<float>(self, self.cast<Mesh&>().colors, a, 4, "colors"); })
      .def_property(
          "face_segment", [](py::object self) { return view_of<int32_t>(self.cast<Mesh&>().face_segment, 1, self); },
          [](py::object self, py::handle a) { assign_from<int32_t>(self, self.cast<Mesh&>().face_segment, a, 1, "face_segment"); })
      .def_property(
          "face_chart", [](py::object self) { return view_of<int32_t>(self.cast<Mesh&>().face_chart, 1, self); },
          [](py::object self, py::handle a) { assign_from<int32_t>(self, self.cast<Mesh&>().face_chart, a, 1, "face_chart"); })
      .def_property(
          "segment_names",
          [](const Mesh& me) {
            std::vector<std::string> names;
            for (const Segment& s : me.segments) names.push_back(s.name);
            return names;
          },
          [](Mesh& me, const std::vector<std::string>& names) {
            me.segments.resize(names.size());
            for (size_t i = 0; i < names.size(); ++i) me.segments[i].name = names[i];
          })
      .def_property_readonly("material_names",
                             [](const Mesh& me) {
                               std::vector<std::string> names;
                               for (const Material& x : me.materials) names.push_back(x.name);
                               return names;
                             })
      .def_property_readonly("texture_uris",
                             [](const Mesh& me) {
                               std::vector<std::string> uris;
                               for (const Texture& t : me.textures) uris.push_back(t.uri);
                               return uris;
                             })
      .def("validate", [](const Mesh& me) { validate(me, "mesh"); },
           "Raises texforge.Error when an index is out of range, an attribute has the wrong length or a position is "
           "not finite.")
      .def("__repr__", [](const Mesh& me) {
        return "<texforge.Mesh " + std::to_string(me.positions.size()) + " vertices, " +
               std::to_string(me.triangles.size()) + " triangles" + (me.uv.empty() ? "" : ", uv") + ">";
      });

  m.def(
      "read_mesh",
      [](const std::string& path) {
        auto mesh = std::make_unique<Mesh>();
        io::ReadReport report;
        {
          py::gil_scoped_release nogil;
          *mesh = io::read_mesh(path, &report);
        }
        return py::make_tuple(py::cast(std::move(mesh)), report.warnings);
      },
      py::arg("path"));
  m.def(
      "write_mesh",
      [](const Mesh& mesh, const std::string& path, bool binary, bool embed_textures, bool web) {
        io::WriteReport report;
        io::WriteOptions options;
        options.binary = binary;
        options.embed_textures = embed_textures;
        {
          py::gil_scoped_release nogil;
          validate(mesh, "mesh");
          if (!io::mesh_format_from_path(path))
            throw Error(path, "unknown mesh extension (expected .obj .ply .off .stl .wrl .gltf .glb)");
          cli::write_output_mesh(mesh, path, options, &report, web);
        }
        return report.warnings;
      },
      py::arg("mesh"), py::arg("path"), py::arg("binary") = true, py::arg("embed_textures") = true,
      py::arg("web") = false);
  m.def(
      "info_mesh",
      [](const Mesh& mesh, const std::string& name) {
        py::gil_scoped_release nogil;
        validate(mesh, "mesh");
        return dump(cli::describe_mesh(name, mesh, {}));
      },
      py::arg("mesh"), py::arg("name") = "");
  m.def(
      "info_path",
      [](const std::string& path) {
        py::gil_scoped_release nogil;
        io::ReadReport report;
        const Mesh mesh = io::read_mesh(path, &report);
        return dump(cli::describe_mesh(path, mesh, report));
      },
      py::arg("path"));
  m.def(
      "stats",
      [](const Mesh& mesh, const std::vector<std::string>& args) {
        return without_gil(nullptr, [&] {
          validate(mesh, "mesh");
          return dump(cli::stats_in_memory(mesh, args));
        });
      },
      py::arg("mesh"), py::arg("args"));
  m.def(
      "unwrap",
      [](const Mesh& in, const std::vector<std::string>& args, const py::object& progress) {
        auto out = std::make_unique<Mesh>();
        std::string report = without_gil(progress_state(progress), [&] {
          validate(in, "mesh");
          *out = in;
          return dump(cli::unwrap_in_memory(*out, args, false));
        });
        return py::make_tuple(py::cast(std::move(out)), report);
      },
      py::arg("mesh"), py::arg("args"), py::arg("progress") = py::none());
  m.def("run_command", &run_command, py::arg("name"), py::arg("args"), py::arg("progress") = py::none(),
        "Runs `texforge NAME ARGS...` in this process (GIL released); returns its exit code, raises texforge.Error.");
  // texforge batch's job runner, for texforge-dask's workers (texforge/dask_batch.py). Jobs are
  // manifest lines (JSON text), reports JSON text: the Python side loads them.
  m.def(
      "read_manifest",
      [](const std::string& path) {
        std::vector<std::string> jobs;
        py::gil_scoped_release nogil;
        for (const batch::Job& job : batch::read_manifest(path)) jobs.push_back(dump(batch::job_json(job)));
        return jobs;
      },
      py::arg("path"), "The jobs of a texforge batch manifest, each as its JSON text (errors name the line).");
  m.def(
      "run_job",
      [](const std::string& job, const std::string& manifest_dir, const std::string& out_dir, int threads, bool force) {
        py::gil_scoped_release nogil;
        batch::RunSettings settings;
        settings.threads = threads;
        settings.force = force;
        return dump(batch::run_job(job, manifest_dir, out_dir, settings));
      },
      py::arg("job"), py::arg("manifest_dir"), py::arg("out_dir"), py::arg("threads") = 1, py::arg("force") = false,
      "Runs one batch job in this process (GIL released) into OUT_DIR/<id>/; returns its report as JSON text.");
  m.def(
      "finished_report",
      [](const std::string& job_text, const std::string& manifest_dir, const std::string& out_dir) -> py::object {
        std::optional<nlohmann::ordered_json> r;
        {
          py::gil_scoped_release nogil;
          const batch::Job job = batch::parse_job(job_text, "job", 0);
          std::string hash;
          try {
            hash = batch::job_hash(job, manifest_dir);
          } catch (const Error&) {  // an input that cannot be hashed: the job runs and reports it
          }
          if (!hash.empty()) r = batch::finished_report(job, hash, out_dir);
        }
        if (!r) return py::none();
        return py::str(dump(*r));
      },
      py::arg("job"), py::arg("manifest_dir"), py::arg("out_dir"),
      "The recorded report (status 'skipped') when OUT_DIR/<id>/ holds this job finished with the same hash; None otherwise.");
  m.def(
      "batch_summary",
      [](const std::vector<std::string>& reports, double wall_seconds, const std::string& where) {
        std::vector<nlohmann::ordered_json> parsed;
        for (const std::string& r : reports) parsed.push_back(nlohmann::ordered_json::parse(r));
        return batch::summary_table(parsed, wall_seconds, where);
      },
      py::arg("reports"), py::arg("wall_seconds"), py::arg("where"), "texforge batch's summary table of these reports.");
  m.def("command_help", &command_help, py::arg("name"), "The --help text of `texforge NAME`.");
  m.def(
      "read_image",
      [](const std::string& path) {
        Image image;
        {
          py::gil_scoped_release nogil;
          image = io::read_image(path);
        }
        return image_array(std::move(image));
      },
      py::arg("path"));
}
