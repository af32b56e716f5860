#include "io/io.hpp"

#include <filesystem>
#include <ostream>
#include <sstream>

#include "core/error.hpp"
#include "core/file.hpp"
#include "io/formats.hpp"
#include "io/text.hpp"

namespace texforge::io {

std::optional<MeshFormat> mesh_format_from_path(const std::string& path) {
  const std::string ext = extension_of(path);
  if (ext == "obj") return MeshFormat::obj;
  if (ext == "ply") return MeshFormat::ply;
  if (ext == "off") return MeshFormat::off;
  if (ext == "stl") return MeshFormat::stl;
  if (ext == "wrl" || ext == "vrml") return MeshFormat::vrml;
  if (ext == "gltf") return MeshFormat::gltf;
  if (ext == "glb") return MeshFormat::glb;
  return std::nullopt;
}

const char* format_name(MeshFormat f) {
  switch (f) {
    case MeshFormat::obj: return "obj";
    case MeshFormat::ply: return "ply";
    case MeshFormat::off: return "off";
    case MeshFormat::stl: return "stl";
    case MeshFormat::vrml: return "vrml";
    case MeshFormat::gltf: return "gltf";
    case MeshFormat::glb: return "glb";
  }
  return "?";
}

namespace detail {

std::string image_mime_type(const std::string& name) {
  const std::string ext = extension_of(name);
  if (ext == "png") return "image/png";
  if (ext == "jpg" || ext == "jpeg") return "image/jpeg";
  if (ext == "bmp") return "image/bmp";
  if (ext == "tga") return "image/x-tga";
  if (ext == "tif" || ext == "tiff") return "image/tiff";
  if (ext == "exr") return "image/x-exr";
  if (ext == "webp") return "image/webp";
  if (ext == "ktx2") return "image/ktx2";
  return {};
}

}  // namespace detail

namespace {

MeshFormat format_or_throw(const std::string& path) {
  if (auto f = mesh_format_from_path(path)) return *f;
  throw Error(path, "unknown mesh file extension (expected .obj .ply .off .stl .wrl .gltf or .glb)");
}

}  // namespace

Mesh read_mesh(std::string_view bytes, MeshFormat format, const Source& src, ReadReport* report) {
  ReadReport local;
  ReadReport& r = report ? *report : local;
  Mesh m;
  switch (format) {
    case MeshFormat::obj: m = detail::read_obj(bytes, src, r); break;
    case MeshFormat::ply: m = detail::read_ply(bytes, src, r); break;
    case MeshFormat::off: m = detail::read_off(bytes, src, r); break;
    case MeshFormat::stl: m = detail::read_stl(bytes, src, r); break;
    case MeshFormat::vrml: m = detail::read_vrml(bytes, src, r); break;
    case MeshFormat::gltf: m = detail::read_gltf(bytes, false, src, r); break;
    case MeshFormat::glb: m = detail::read_gltf(bytes, true, src, r); break;
  }
  // Names as UTF-8 (Latin-1 converted), so JSON writers never meet invalid bytes.
  bool converted = false;
  auto utf8 = [&](std::string& s) {
    if (detail::is_utf8(s)) return;
    s = detail::to_utf8(s);
    converted = true;
  };
  for (Material& mat : m.materials) utf8(mat.name);
  for (Segment& seg : m.segments) utf8(seg.name);
  for (Texture& t : m.textures) utf8(t.uri);
  if (converted) r.warnings.push_back(src.name + ": names that are not UTF-8 were read as Latin-1 and converted to UTF-8");
  // Faces were there but none became a triangle: an error, not an empty success.
  if (m.triangles.empty() && !r.faces_by_arity.empty()) {
    uint64_t faces = 0;
    for (const auto& [n, count] : r.faces_by_arity) faces += count;
    throw Error(src.name, "none of its " + std::to_string(faces) + " faces has 3 or more vertices (no triangles to read)");
  }
  validate(m, src.name);
  return m;
}

Mesh read_mesh(const std::string& path, ReadReport* report) {
  const MeshFormat format = format_or_throw(path);
  const MappedFile file(path);
  std::string dir = std::filesystem::path(path).parent_path().string();
  if (dir.empty()) dir = ".";
  return read_mesh(file.view(), format, Source{path, dir, [&file] { file.release_pages(); }}, report);
}

void write_mesh(const Mesh& mesh, const std::string& path, const WriteOptions& options, WriteReport* report) {
  const MeshFormat format = format_or_throw(path);
  validate(mesh, path);
  WriteReport local;
  WriteReport& r = report ? *report : local;
  write_file_atomic(path, [&](std::ostream& out) {
    switch (format) {
      case MeshFormat::obj: detail::write_obj(mesh, path, out, options, r); break;
      case MeshFormat::ply: detail::write_ply(mesh, path, out, options, r); break;
      case MeshFormat::off: detail::write_off(mesh, path, out, options, r); break;
      case MeshFormat::stl: detail::write_stl(mesh, path, out, options, r); break;
      case MeshFormat::vrml: detail::write_vrml(mesh, path, out, options, r); break;
      case MeshFormat::gltf: detail::write_gltf(mesh, path, out, false, options, r); break;
      case MeshFormat::glb: detail::write_gltf(mesh, path, out, true, options, r); break;
    }
  });
  r.files_written.insert(r.files_written.begin(), path);
}

// --- In-memory GLB (texforge optimize, issue 14) ---
std::vector<uint8_t> glb_bytes(const Mesh& mesh, WriteReport* report) {
  const std::string name = "in-memory.glb";
  validate(mesh, name);
  WriteReport local;
  std::ostringstream out(std::ios::binary);
  detail::write_gltf(mesh, name, out, true, WriteOptions{}, report ? *report : local);
  const std::string s = std::move(out).str();
  return std::vector<uint8_t>(s.begin(), s.end());
}
// --- end optimize block ---

}  // namespace texforge::io
