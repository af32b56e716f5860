// texforge info FILE [--json]: counts, topology, attributes, UV charts and textures of a mesh.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <tbb/parallel_invoke.h>

#include "apps/commands.hpp"
#include "io/io.hpp"
#include "topology/topology.hpp"

namespace texforge::cli {

nlohmann::ordered_json describe_mesh(const std::string& path, const Mesh& m, const io::ReadReport& report) {
  Topology topo;
  std::vector<ComponentStats> comps;
  FaceDefects defects;
  tbb::parallel_invoke(
      [&] {
        topo = build_topology(m);
        comps = component_stats(topo);
      },
      [&] { defects = face_defects(m); });

  nlohmann::ordered_json j;
  j["vertices"] = m.positions.size();
  j["triangles"] = m.triangles.size();
  j["file"] = path;
  const auto format = io::mesh_format_from_path(path);
  j["format"] = format ? nlohmann::ordered_json(io::format_name(*format)) : nlohmann::ordered_json(nullptr);
  nlohmann::ordered_json arity = nlohmann::ordered_json::object();
  for (const auto& [n, count] : report.faces_by_arity) arity[std::to_string(n)] = count;
  j["faces_by_arity"] = arity;
  j["edges"] = topo.edges.size();
  j["components"] = topo.component_count;
  size_t boundary_edges = 0;
  for (uint32_t c : topo.edge_faces) boundary_edges += c == 1;
  j["boundary_edges"] = boundary_edges;
  j["boundary_loops"] = topo.boundary_loops.size();
  j["non_manifold_edges"] = topo.nonmanifold_edges.size();
  j["non_manifold_vertices"] = topo.nonmanifold_vertices.size();
  j["misoriented_edges"] = topo.misoriented_edges.size();
  j["degenerate_faces"] = defects.degenerate;
  j["duplicate_faces"] = defects.duplicate;
  j["unreferenced_vertices"] = unreferenced_vertex_count(topo);
  nlohmann::ordered_json genus = nlohmann::ordered_json::array(), details = nlohmann::ordered_json::array();
  for (const ComponentStats& c : comps) {
    genus.push_back(c.genus);
    details.push_back({{"faces", c.faces}, {"vertices", c.vertices}, {"edges", c.edges},
                       {"boundary_loops", c.boundary_loops}, {"euler", c.euler}, {"genus", c.genus},
                       {"closed", c.closed}, {"manifold", c.manifold}, {"orientable", c.orientable}});
  }
  j["genus"] = genus;
  j["component_details"] = details;
  if (!m.positions.empty()) {
    const Bounds b = bounds(m);
    j["bounding_box"] = {{"min", {b.min.x, b.min.y, b.min.z}}, {"max", {b.max.x, b.max.y, b.max.z}}};
  } else {
    j["bounding_box"] = nullptr;
  }
  j["attributes"] = {{"uv", !m.uv.empty()}, {"normals", !m.normal.empty()}, {"tangents", !m.tangent.empty()},
                     {"colors", !m.colors.empty()}, {"segments", !m.face_segment.empty()},
                     {"charts", !m.face_chart.empty()}};
  j["uv_values"] = m.uv.values.size();
  j["uv_charts"] = m.uv.empty() ? nlohmann::ordered_json(nullptr) : nlohmann::ordered_json(uv_chart_count(m, topo));
  nlohmann::ordered_json segs = nlohmann::ordered_json::array();
  std::vector<size_t> seg_faces(m.segments.size(), 0);
  for (int32_t s : m.face_segment) ++seg_faces[size_t(s)];
  for (size_t s = 0; s < m.segments.size(); ++s) {
    const Segment& seg = m.segments[s];
    segs.push_back({{"name", seg.name},
                    {"material", seg.material >= 0 ? nlohmann::ordered_json(m.materials[size_t(seg.material)].name) : nullptr},
                    {"triangles", seg_faces[s]}});
  }
  j["segments"] = segs;
  nlohmann::ordered_json mats = nlohmann::ordered_json::array();
  for (const Material& mat : m.materials) mats.push_back(mat.name);
  j["materials"] = mats;
  nlohmann::ordered_json tex = nlohmann::ordered_json::array();
  for (const Texture& t : m.textures) {
    tex.push_back({{"uri", t.uri}, {"path", t.path.empty() ? nlohmann::ordered_json(nullptr) : nlohmann::ordered_json(t.path)},
                   {"embedded_bytes", t.data.size()}});
  }
  j["textures"] = tex;
  j["warnings"] = report.warnings;
  return j;
}

namespace {

void print_text(const nlohmann::ordered_json& j) {
  std::printf("%s (%s)\n", j["file"].get<std::string>().c_str(), j["format"].get<std::string>().c_str());
  std::printf("  vertices %zu, triangles %zu", j["vertices"].get<size_t>(), j["triangles"].get<size_t>());
  std::string arity;
  for (const auto& [k, v] : j["faces_by_arity"].items()) arity += (arity.empty() ? "" : ", ") + k + "-gons " + v.dump();
  std::printf(" (file faces: %s)\n", arity.empty() ? "none" : arity.c_str());
  std::printf("  components %s, genus %s\n", j["components"].dump().c_str(), j["genus"].dump().c_str());
  std::printf("  boundary: %s edges in %s loops\n", j["boundary_edges"].dump().c_str(), j["boundary_loops"].dump().c_str());
  std::printf("  non-manifold: %s edges, %s vertices; misoriented edges %s\n", j["non_manifold_edges"].dump().c_str(),
              j["non_manifold_vertices"].dump().c_str(), j["misoriented_edges"].dump().c_str());
  std::printf("  degenerate faces %s, duplicate faces %s, unreferenced vertices %s\n", j["degenerate_faces"].dump().c_str(),
              j["duplicate_faces"].dump().c_str(), j["unreferenced_vertices"].dump().c_str());
  if (!j["bounding_box"].is_null())
    std::printf("  bounds %s .. %s\n", j["bounding_box"]["min"].dump().c_str(), j["bounding_box"]["max"].dump().c_str());
  std::string attrs;
  for (const auto& [k, v] : j["attributes"].items())
    if (v.get<bool>()) attrs += (attrs.empty() ? "" : ", ") + k;
  std::printf("  attributes: %s\n", attrs.empty() ? "positions only" : attrs.c_str());
  if (!j["uv_charts"].is_null()) std::printf("  uv charts %s\n", j["uv_charts"].dump().c_str());
  for (const auto& s : j["segments"]) std::printf("  segment %s (%s triangles)\n", s["name"].dump().c_str(), s["triangles"].dump().c_str());
  for (const auto& t : j["textures"]) {
    if (t["embedded_bytes"].get<size_t>() > 0)
      std::printf("  texture (embedded, %zu bytes)\n", t["embedded_bytes"].get<size_t>());
    else
      std::printf("  texture %s\n", t["uri"].get<std::string>().c_str());
  }
}

}  // namespace

Run add_info(CLI::App& app, const GlobalOptions&) {
  struct Opts {
    std::string input;
    bool json = false;
  };
  auto o = std::make_shared<Opts>();
  app.add_option("FILE", o->input, "Mesh file (.obj .ply .off .stl .wrl .gltf .glb)")->required();
  app.add_flag("--json", o->json, "Print a JSON report instead of text");
  return [o]() {
    io::ReadReport report;
    const Mesh mesh = io::read_mesh(o->input, &report);
    const nlohmann::ordered_json j = describe_mesh(o->input, mesh, report);
    if (o->json) {
      std::printf("%s\n", j.dump(2, ' ', false, nlohmann::ordered_json::error_handler_t::replace).c_str());  // paths may not be UTF-8
    } else {
      for (const std::string& w : report.warnings) print_warning(w);
      print_text(j);
    }
    return 0;
  };
}

}  // namespace texforge::cli
