// texforge repair IN -o OUT: a scan or a broken export -> a two-manifold, consistently oriented
// mesh with its holes filled (prepare/repair); every change is counted and reported.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "apps/commands.hpp"
#include "core/error.hpp"
#include "core/file.hpp"
#include "io/io.hpp"
#include "prepare/prepare.hpp"

namespace texforge::cli {

namespace {

nlohmann::ordered_json repair_json(const std::string& input, const std::string& output, const RepairReport& r) {
  nlohmann::ordered_json j;
  j["input"] = input;
  j["output"] = output;
  j["vertices"] = {{"before", r.vertices_before}, {"after", r.vertices_after}};
  j["faces"] = {{"before", r.faces_before}, {"after", r.faces_after}};
  j["invalid_faces"] = r.invalid_faces;
  j["degenerate_faces"] = r.degenerate_faces;
  j["duplicate_faces"] = r.duplicate_faces;
  j["unreferenced_vertices"] = r.unreferenced_vertices;
  j["nonmanifold_edges"] = r.nonmanifold_edges;
  j["nonmanifold_vertices"] = r.nonmanifold_vertices;
  j["faces_dropped_unresolved"] = r.faces_dropped_unresolved;
  j["flipped_faces"] = r.flipped_faces;
  j["components_removed"] = r.components_removed;
  j["faces_removed_in_components"] = r.faces_removed_in_components;
  j["vertices_removed_in_components"] = r.vertices_removed_in_components;
  j["holes"] = {{"found", r.holes_found},
                {"filled_flat", r.holes_filled_flat},
                {"filled_fair", r.holes_filled_fair},
                {"filled_refined", r.holes_filled_refined},
                {"closed_by_split", r.holes_closed_by_split},
                {"left_open", r.holes_left_open},
                {"too_large", r.holes_too_large},
                {"unfillable", r.holes_unfillable}};
  j["faces_added"] = r.faces_added;
  j["dropped_attributes"] = r.dropped_attributes;
  j["manifold"] = r.manifold;
  j["closed_manifold"] = r.closed_manifold;
  j["boundary_loops"] = r.boundary_loops_after;
  nlohmann::ordered_json secs = nlohmann::ordered_json::object();
  for (const RepairStage& s : r.times) secs[s.stage] = s.seconds;
  secs["total"] = r.seconds;
  j["seconds"] = secs;
  return j;
}

// One line per kind of change that happened (nothing printed for what was already fine).
void print_summary(const std::string& output, const RepairReport& r) {
  auto line = [](uint32_t n, const char* what) {
    if (n) std::printf("  %u %s\n", n, what);
  };
  std::printf("repaired %s: %u vertices, %u faces -> %u vertices, %u faces\n", output.c_str(), r.vertices_before, r.faces_before,
              r.vertices_after, r.faces_after);
  line(r.invalid_faces, "invalid faces dropped (index out of range or non-finite corner)");
  line(r.degenerate_faces, "degenerate faces dropped");
  line(r.duplicate_faces, "duplicate faces dropped");
  line(r.unreferenced_vertices, "unreferenced vertices dropped");
  line(r.nonmanifold_edges, "non-manifold edges split");
  line(r.nonmanifold_vertices, "vertices split (pinched fans, ends of split edges)");
  line(r.faces_dropped_unresolved, "faces dropped on edges that could not be split");
  line(r.flipped_faces, "faces flipped");
  line(r.components_removed, "small components removed");
  line(r.faces_removed_in_components, "faces removed with them");
  line(r.holes_filled_flat, "holes filled flat");
  line(r.holes_filled_fair, "holes filled with a faired patch");
  line(r.holes_filled_refined, "holes filled with a refined patch (fairing failed)");
  line(r.holes_closed_by_split, "sliver holes closed by splitting the face across");
  line(r.faces_added, "faces added");
  std::printf("  result: %s, %u boundary loops, %.2f s\n",
              r.closed_manifold ? "closed two-manifold" : r.manifold ? "two-manifold with boundary" : "NOT two-manifold",
              r.boundary_loops_after, r.seconds);
}

}  // namespace

Run add_repair(CLI::App& app, const GlobalOptions& g) {
  struct Opts {
    bool web = false;  // --web (apps/optimize.cpp)
    std::string input, output, report;
    RepairOptions r;
    bool json = false, no_orient = false;
  };
  auto o = std::make_shared<Opts>();
  add_web_flag(app, o->web);
  app.add_option("INPUT", o->input, "Input mesh (.obj .ply .off .stl .wrl .gltf .glb)")->required();
  app.add_option("-o,--output", o->output, "Repaired mesh; the format follows the extension")->required();
  app.add_option("--report", o->report, "Write a JSON report to this file");
  app.add_flag("--json", o->json, "Print the JSON report on stdout instead of the summary");
  app.add_option("--min-component-faces", o->r.min_component_faces, "Drop components with fewer faces")->capture_default_str();
  app.add_option("--min-component-fraction", o->r.min_component_fraction,
                 "Drop components with fewer than this fraction of the largest one's faces")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  app.add_option("--max-hole-edges", o->r.max_hole_edges, "Fill holes with up to this many edges (0 = no filling)")
      ->capture_default_str();
  app.add_option("--max-hole-span", o->r.max_hole_span,
                 "Leave open loops spanning more than this share of the bounding-box diagonal (an open surface's border)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_flag("--no-orient", o->no_orient, "Keep every face's orientation (edges whose faces disagree stay misoriented)");
  return [o, &g]() {
    if (!io::mesh_format_from_path(o->output))
      throw UsageError(o->output, "unknown output extension (expected .obj .ply .off .stl .wrl .gltf or .glb)");
    o->r.orient = !o->no_orient;
    io::ReadReport rr;
    const Mesh mesh = io::read_mesh(o->input, &rr);
    if (mesh.positions.empty()) throw Error(o->input, "empty mesh: no vertices");
    if (mesh.triangles.empty()) throw Error(o->input, "no faces (a point cloud?): nothing to repair");
    for (const std::string& w : rr.warnings) print_warning(w);  // after the checks: errors stay one line
    RepairReport r;
    const Mesh out = repair(mesh, o->r, &r);
    if (!r.dropped_attributes.empty()) {
      std::string names;
      for (const std::string& a : r.dropped_attributes) names += (names.empty() ? "" : ", ") + a;
      print_warning("dropped per-corner attributes repair does not carry: " + names);
    }
    if (r.holes_left_open)
      print_warning(std::to_string(r.holes_left_open) + " holes left open (" + std::to_string(r.holes_too_large) +
                    " over " + std::to_string(o->r.max_hole_edges) + " edges or the border of an open surface, " +
                    std::to_string(r.holes_unfillable) +
                    " with no fill that keeps the mesh two-manifold)");
    if (r.faces_dropped_unresolved) print_warning(std::to_string(r.faces_dropped_unresolved) + " faces dropped on edges that could not be split");
    if (!r.manifold) print_warning("the result is not two-manifold");

    io::WriteReport wr;
    if (const std::filesystem::path parent = std::filesystem::path(o->output).parent_path(); !parent.empty())
      std::filesystem::create_directories(parent);
    write_output_mesh(out, o->output, {}, &wr, o->web);
    for (const std::string& w : wr.warnings) print_warning(w);
    const nlohmann::ordered_json j = repair_json(o->input, o->output, r);
    if (!o->report.empty()) {
      const std::string text = j.dump(1) + "\n";
      write_file_atomic(o->report, text.data(), text.size());
    }
    if (o->json) std::printf("%s\n", j.dump(1).c_str());
    else if (!g.quiet) print_summary(o->output, r);
    return 0;
  };
}

}  // namespace texforge::cli
