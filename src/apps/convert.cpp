// texforge convert IN -o OUT: mesh format conversion, carrying every attribute the target holds.
#include <CLI/CLI.hpp>

#include <cstdio>

#include "apps/commands.hpp"
#include "core/error.hpp"
#include "io/io.hpp"

namespace texforge::cli {

Run add_convert(CLI::App& app, const GlobalOptions& g) {
  struct Opts {
    bool web = false;  // --web (apps/optimize.cpp)
    std::string input, output;
    bool ascii = false;
  };
  auto o = std::make_shared<Opts>();
  add_web_flag(app, o->web);
  app.add_option("INPUT", o->input, "Input mesh (.obj .ply .off .stl .wrl .gltf .glb)")->required();
  app.add_option("-o,--output", o->output, "Output mesh; the format follows the extension")->required();
  app.add_flag("--ascii", o->ascii, "Write PLY/STL as text instead of binary");
  return [o, &g]() {
    if (!io::mesh_format_from_path(o->output))
      throw UsageError(o->output, "unknown output extension (expected .obj .ply .off .stl .wrl .gltf or .glb)");
    const ProgressCallback progress = progress_bar(g);
    report(progress, "read", 0.0);
    io::ReadReport rr;
    const Mesh mesh = io::read_mesh(o->input, &rr);
    report(progress, "read", 1.0);
    for (const std::string& w : rr.warnings) print_warning(w);
    io::WriteOptions wo;
    wo.binary = !o->ascii;
    io::WriteReport wr;
    report(progress, "write", 0.0);
    write_output_mesh(mesh, o->output, wo, &wr, o->web);
    report(progress, "write", 1.0);
    for (const std::string& w : wr.warnings) print_warning(w);
    if (!g.quiet)
      std::fprintf(stderr, "wrote %s: %zu vertices, %zu triangles\n", o->output.c_str(), mesh.positions.size(),
                   mesh.triangles.size());
    return 0;
  };
}

}  // namespace texforge::cli
