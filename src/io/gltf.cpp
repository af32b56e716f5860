// glTF 2.0 (.gltf JSON and .glb binary), read through tinygltf and written directly.
//
// Reading: the default scene's node tree (or every root node when there is no scene) is walked and
// each mesh instance's primitives are appended with the node's world transform applied. Every
// primitive becomes one Segment carrying its material. TRIANGLES, TRIANGLE_STRIP and TRIANGLE_FAN
// are read; POINTS and LINES are skipped with a warning.
//
// Vertices: glTF vertices are unique per (position, normal, uv, ...), so a cube has 24 of them.
// texforge keeps per-corner attributes with their own index triples, so the reader keeps one
// uv/normal/tangent value per glTF vertex and *welds positions*: glTF vertices whose transformed
// position (and colour, which texforge stores per position) are bit-for-bit equal share one
// texforge vertex. A closed glTF mesh therefore reads as a closed mesh (BoxTextured: 24 glTF
// vertices, 8 positions, 12 triangles) while uv seams and creases stay exact.
//
// UVs: glTF's origin is top-left, texforge's bottom-left: v' = 1 - v on read and on write.
// Colours: glTF COLOR_0 is linear, texforge's Mesh::colors sRGB-encoded: converted both ways
// (so a round trip is exact to about 1e-6, not bit for bit).
//
// Writing: one mesh, one primitive per segment (one in all when there are no segments), sharing
// one set of vertex accessors. Corners are de-indexed into unique glTF vertices by
// (position, uv, normal, tangent) index. Textures are embedded (GLB: buffer views; .gltf: data URIs
// unless WriteOptions::embed_textures is false, then a .bin and external image files are used).
// Textures that are not PNG or JPEG (the only glTF core image types) are re-encoded as PNG.
// Materials keep glTF's metallic-roughness model both ways (factors, metallicRoughness/emissive/
// normal/occlusion textures, alphaMode/alphaCutoff, doubleSided, samplers, KHR_texture_transform,
// KHR_materials_emissive_strength, KHR_materials_unlit); a Material's defaults (metallic 0,
// roughness 1: an OBJ-sourced asset must not look like chrome) are written as they are. Images
// used by several textures or materials are embedded once. A mesh without normals gets smooth
// normals split at creases (core/tangents.hpp crease_normals), so viewers do not flat-shade it.
// Reading warns once about what the Mesh cannot hold (animations, skins, morph targets,
// cameras, lights, unsupported extensions) and refuses required extensions it cannot honour.
//
// Safety (tinygltf trusts its input more than texforge does): the GLB container, JSON nesting
// depth, every accessor/buffer-view range, sparse indices, vertex indices, node cycles and shared
// children, and the output size of node instancing are checked here before use. Images in buffer
// views are copied by us with bounds checks (tinygltf's own copy does not check them).
#include <tiny_gltf.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <map>
#include <optional>
#include <memory>
#include <set>
#include <tuple>
#include <nlohmann/json.hpp>
#include <ostream>
#include <sstream>

#include "core/base64.hpp"
#include "core/error.hpp"
#include "core/file.hpp"
#include "core/image.hpp"
#include "core/tangents.hpp"
#include "io/formats.hpp"
#include "io/gltf_decode.hpp"
#include "io/io.hpp"
#include "io/text.hpp"
#include "io/weld.hpp"

namespace texforge::io::detail {
namespace fs = std::filesystem;

namespace {

// Open-addressing index of distinct keys: keys live in `keys` (id = position there), the table
// holds ids. No allocation per element, unlike std::unordered_map; used to weld positions on
// read and to de-index corners on write.
template <typename Key, typename Hash>
class KeyIndex {
 public:
  std::vector<Key> keys;

  // The id of `k`, adding it if new; `added` tells which. Slots hold (hash << 32 | id), so a
  // probe compares keys only when the hashes agree.
  uint32_t insert(const Key& k, bool& added) {
    if ((keys.size() + 1) * 2 > slots_.size()) grow();
    const uint64_t h = Hash{}(k);
    const uint64_t tag = h >> 32 << 32;
    const size_t mask = slots_.size() - 1;
    for (size_t i = h & mask;; i = (i + 1) & mask) {
      const uint64_t slot = slots_[i];
      if (slot == kEmpty) {
        const uint32_t id = uint32_t(keys.size());
        slots_[i] = tag | id;
        keys.push_back(k);
        added = true;
        return id;
      }
      if ((slot & ~uint64_t(0xffffffff)) == tag && keys[uint32_t(slot)] == k) {
        added = false;
        return uint32_t(slot);
      }
    }
  }
  void reserve(size_t n) {
    keys.reserve(n);
    while (slots_.size() < n * 2) grow();
  }

 private:
  static constexpr uint64_t kEmpty = ~uint64_t(0);
  void grow() {
    std::vector<uint64_t> bigger(std::max<size_t>(64, slots_.size() * 2), kEmpty);
    const size_t mask = bigger.size() - 1;
    for (uint32_t id = 0; id < keys.size(); ++id) {
      const uint64_t h = Hash{}(keys[id]);
      size_t i = h & mask;
      while (bigger[i] != kEmpty) i = (i + 1) & mask;
      bigger[i] = (h >> 32 << 32) | id;
    }
    slots_.swap(bigger);
  }
  std::vector<uint64_t> slots_;
};

// ---------------------------------------------------------------------------------------------
// Reading

// Filesystem access for tinygltf: nothing at all when the Source has no folder (fuzzing).
// Buffer data URIs are decoded by us (tinygltf's base64 decoder does a string search per
// character, ~10x slower than the rest of reading) and handed to tinygltf as in-memory "files"
// named kMemPrefix + N.
constexpr std::string_view kMemPrefix = "texforge-mem:";

struct FsPolicy {
  bool allowed = false;
  std::vector<std::vector<uint8_t>> memory;  // decoded buffer data URIs

  // The in-memory file a path names (tinygltf prefixes the base folder), or null.
  const std::vector<uint8_t>* memory_file(const std::string& path) const {
    const size_t at = path.rfind(kMemPrefix);
    if (at == std::string::npos || (at > 0 && path[at - 1] != '/')) return nullptr;
    size_t n = 0;
    for (size_t i = at + kMemPrefix.size(); i < path.size(); ++i) {
      if (path[i] < '0' || path[i] > '9' || n > memory.size()) return nullptr;
      n = n * 10 + size_t(path[i] - '0');
    }
    return n < memory.size() ? &memory[n] : nullptr;
  }
};

// Replaces every buffer data URI in the JSON text by a memory-file name; URIs that do not decode
// are left for tinygltf to report.
std::string extract_buffer_uris(std::string_view json, FsPolicy& policy) {
  static constexpr std::string_view kinds[] = {"\"data:application/octet-stream;base64,", "\"data:application/gltf-buffer;base64,"};
  std::string out;
  size_t copied = 0, at = 0;
  while (true) {
    size_t best = std::string_view::npos, len = 0;
    for (std::string_view k : kinds) {
      const size_t p = json.find(k, at);
      if (p < best) { best = p; len = k.size(); }
    }
    if (best == std::string_view::npos) break;
    const size_t end = json.find('"', best + len);
    if (end == std::string_view::npos) break;
    std::vector<uint8_t> bytes;
    if (decode_base64(json.substr(best + len, end - best - len), bytes)) {
      if (out.empty()) out.reserve(json.size() / 8);
      out.append(json.substr(copied, best - copied));
      out.append("\"").append(kMemPrefix).append(std::to_string(policy.memory.size())).append("\"");
      policy.memory.push_back(std::move(bytes));
      copied = end + 1;
    }
    at = end + 1;
  }
  if (policy.memory.empty()) return {};
  out.append(json.substr(copied));
  return out;
}

// Image files are never read here: the reader records their resolved path and checks that it
// exists itself, so a 4K texture is not loaded just to be dropped. (A buffer whose file name
// has an image extension would be refused too; glTF buffers are .bin in practice.)
bool is_image_name(const std::string& path) {
  const std::string ext = extension_of(path);
  return ext == "png" || ext == "jpg" || ext == "jpeg" || ext == "webp" || ext == "ktx2" || ext == "bmp" || ext == "gif";
}
bool fs_exists(const std::string& path, void* user) {
  const auto* policy = static_cast<FsPolicy*>(user);
  if (policy->memory_file(path)) return true;
  if (!policy->allowed || is_image_name(path)) return false;
  std::error_code ec;
  return fs::is_regular_file(path, ec);
}
std::string fs_expand(const std::string& path, void*) { return path; }
bool fs_read(std::vector<unsigned char>* out, std::string* err, const std::string& path, void* user) {
  const auto* policy = static_cast<FsPolicy*>(user);
  if (const auto* mem = policy->memory_file(path)) {
    *out = *mem;
    return true;
  }
  if (!policy->allowed || is_image_name(path)) return false;
  try {
    const std::vector<char> bytes = read_file(path);
    out->assign(bytes.begin(), bytes.end());
    return true;
  } catch (const Error& e) {
    if (err) *err += std::string(e.what()) + "\n";
    return false;
  }
}
bool fs_write(std::string*, const std::string&, const std::vector<unsigned char>&, void*) { return false; }

// Images are kept encoded: the bytes of embedded ones (data URIs) are stored as is; images in
// buffer views are read by us later (with bounds checks tinygltf does not make); external files
// are referenced by path.
bool keep_encoded(tinygltf::Image* image, const int, std::string*, std::string*, int, int, const unsigned char* bytes,
                  int size, void*) {
  if (image->uri.rfind(kMemPrefix, 0) == 0) image->uri.clear();  // a data URI we decoded
  if (image->bufferView < 0 && image->uri.empty() && size > 0) image->image.assign(bytes, bytes + size);
  return true;
}

// tinygltf reports several lines; texforge wants one.
std::string one_line(const std::string& text) {
  std::string out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
    if (line.empty()) continue;
    if (!out.empty()) out += "; ";
    out += line;
  }
  if (!out.empty() && out.back() == '.') out.pop_back();
  // nlohmann::json's "[json.exception.parse_error.101] parse error at line 1, ..." -> "invalid JSON: ..."
  if (out.rfind("[json.exception.", 0) == 0) {
    const size_t close = out.find("] ");
    if (close != std::string::npos) out = "invalid JSON: " + out.substr(close + 2);
  }
  // Our in-memory names for decoded data URIs mean nothing to the user.
  for (size_t p; (p = out.find(kMemPrefix)) != std::string::npos;) {
    size_t e = p + kMemPrefix.size();
    while (e < out.size() && std::isdigit(static_cast<unsigned char>(out[e]))) ++e;
    const size_t b = out.rfind(' ', p) == std::string::npos ? 0 : out.rfind(' ', p) + 1;  // with the folder tinygltf put in front
    out.replace(b, e - b, "data uri buffer " + out.substr(p + kMemPrefix.size(), e - p - kMemPrefix.size()));
  }
  if (out.rfind("Failed to decode 'uri' : data:", 0) == 0) out = "buffer data uri is not valid base64";
  if (out.rfind("File not found : ", 0) == 0) out = "buffer file " + out.substr(17) + " not found";
  if (!out.empty()) out[0] = char(std::tolower(static_cast<unsigned char>(out[0])));
  return printable(out, 200);
}

uint32_t le32(const char* p) {
  uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}

// tinygltf converts "extras" recursively: bound the JSON nesting before it sees the text.
void check_json_depth(std::string_view j, size_t base, const Source& src) {
  constexpr int kMaxDepth = 200;
  int depth = 0;
  bool in_string = false;
  for (size_t i = 0; i < j.size(); ++i) {
    const char c = j[i];
    if (in_string) {
      if (c == '\\') ++i;
      else if (c == '"') in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if (c == '{' || c == '[') {
      if (++depth > kMaxDepth) throw Error::at_byte(src.name, base + i, "JSON nested deeper than " + std::to_string(kMaxDepth) + " levels");
    } else if (c == '}' || c == ']') {
      --depth;
    }
  }
}

// The GLB container, checked before tinygltf sees it, so that errors carry byte offsets.
void check_glb(std::string_view b, const Source& src) {
  if (b.empty()) throw Error(src.name, "empty file: expected a GLB header");
  if (b.size() < 12) throw Error::at_byte(src.name, 0, "file too short for a GLB header (" + std::to_string(b.size()) + " bytes)");
  if (b.substr(0, 4) != "glTF") throw Error::at_byte(src.name, 0, "not a GLB file: bad magic '" + printable(b.substr(0, 4)) + "'");
  if (const uint32_t v = le32(b.data() + 4); v != 2) throw Error::at_byte(src.name, 4, "unsupported GLB version " + std::to_string(v) + " (expected 2)");
  const uint32_t length = le32(b.data() + 8);
  if (length != b.size()) {
    throw Error::at_byte(src.name, 8, "GLB header length " + std::to_string(length) + " does not match the file size " + std::to_string(b.size()));
  }
  size_t at = 12;
  int chunk = 0;
  while (at < b.size()) {
    if (b.size() - at < 8) throw Error::at_byte(src.name, at, "truncated GLB chunk header");
    const uint64_t n = le32(b.data() + at);
    const uint32_t type = le32(b.data() + at + 4);
    if (n > b.size() - at - 8) {
      throw Error::at_byte(src.name, at, "GLB chunk length " + std::to_string(n) + " runs past the end of the file");
    }
    if (chunk == 0 && type != 0x4E4F534Au) throw Error::at_byte(src.name, at + 4, "first GLB chunk is not JSON");
    if (chunk == 0 && n == 0) throw Error::at_byte(src.name, at, "empty GLB JSON chunk");
    if (chunk == 0) check_json_depth(b.substr(at + 8, size_t(n)), at + 8, src);
    at += 8 + size_t(n);
    ++chunk;
  }
  if (chunk == 0) throw Error::at_byte(src.name, 12, "GLB file has no JSON chunk");
}

// The top-level "extensionsRequired" array, found by a scan of the JSON text (no full parse);
// empty when absent or not an array of strings (tinygltf then reports what is wrong).
std::vector<std::string> required_extensions(std::string_view j) {
  std::vector<std::string> out;
  const size_t key = j.find("\"extensionsRequired\"");
  if (key == std::string_view::npos) return out;
  size_t i = key + 20;
  while (i < j.size() && (std::isspace(static_cast<unsigned char>(j[i])) || j[i] == ':')) ++i;
  if (i >= j.size() || j[i] != '[') return out;
  size_t e = i + 1;
  for (bool in_string = false; e < j.size(); ++e) {
    if (in_string) {
      if (j[e] == '\\') ++e;
      else if (j[e] == '"') in_string = false;
    } else if (j[e] == '"') {
      in_string = true;
    } else if (j[e] == ']') {
      break;
    }
  }
  if (e >= j.size()) return out;
  const nlohmann::json a = nlohmann::json::parse(j.substr(i, e - i + 1), nullptr, false);
  if (!a.is_array()) return out;
  for (const auto& v : a)
    if (v.is_string()) out.push_back(v.get<std::string>());
  return out;
}

void check_required_extension(const std::string& ext, const Source& src) {
  static const char* const kSupported[] = {"KHR_mesh_quantization", "KHR_materials_emissive_strength", "KHR_texture_transform",
                                           "KHR_materials_unlit", "EXT_meshopt_compression", "KHR_draco_mesh_compression",
                                           "EXT_texture_webp"};
  for (const char* s : kSupported)
    if (ext == s) return;
  std::string why;
  if (ext == "KHR_texture_basisu") why = " (KTX2/Basis Universal textures cannot be decoded by this build)";
  throw Error(src.name, "required extension " + printable(ext, 80) + " is not supported" + why);
}

// One warning per kind of content texforge's Mesh cannot hold, with its count.
void warn_dropped(const tinygltf::Model& model, const Source& src, ReadReport& report) {
  size_t targets = 0;
  for (const auto& mesh : model.meshes)
    for (const auto& p : mesh.primitives) targets += p.targets.size();
  std::string dropped;
  auto add = [&](size_t n, const char* one, const char* many) {
    if (n == 0) return;
    dropped += (dropped.empty() ? "" : ", ") + std::to_string(n) + " " + (n == 1 ? one : many);
  };
  add(model.animations.size(), "animation", "animations");
  add(model.skins.size(), "skin", "skins");
  add(targets, "morph target", "morph targets");
  add(model.cameras.size(), "camera", "cameras");
  add(model.lights.size(), "light", "lights");
  if (!dropped.empty()) report.warnings.push_back(src.name + ": dropped on read (texforge keeps static geometry and materials): " + dropped);
  static const char* const kKept[] = {"KHR_mesh_quantization", "KHR_materials_emissive_strength", "KHR_texture_transform",
                                      "KHR_materials_unlit", "KHR_lights_punctual",  // lights: counted above
                                      "EXT_meshopt_compression", "KHR_draco_mesh_compression", "EXT_texture_webp"};
  std::string ignored;
  size_t n = 0;
  for (const std::string& ext : model.extensionsUsed) {
    bool kept = false;
    for (const char* k : kKept) kept |= ext == k;
    if (kept) continue;
    ++n;
    ignored += (ignored.empty() ? "" : ", ") + printable(ext, 80);
  }
  if (n) report.warnings.push_back(src.name + ": " + std::to_string(n) + " unsupported extension" + (n == 1 ? "" : "s") + " ignored: " + ignored);
}

struct Mat4 {
  std::array<double, 16> m{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};  // column-major
  double& at(int r, int c) { return m[size_t(c * 4 + r)]; }
  double at(int r, int c) const { return m[size_t(c * 4 + r)]; }
  friend Mat4 operator*(const Mat4& a, const Mat4& b) {
    Mat4 out;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) {
        double s = 0;
        for (int k = 0; k < 4; ++k) s += a.at(r, k) * b.at(k, c);
        out.at(r, c) = s;
      }
    return out;
  }
  bool identity() const { return *this == Mat4{}; }
  bool operator==(const Mat4&) const = default;
};

Mat4 local_transform(const tinygltf::Node& n) {
  Mat4 out;
  if (n.matrix.size() == 16) {
    std::copy(n.matrix.begin(), n.matrix.end(), out.m.begin());
    return out;
  }
  Mat4 t, r, s;
  if (n.translation.size() == 3)
    for (int i = 0; i < 3; ++i) t.at(i, 3) = n.translation[size_t(i)];
  if (n.rotation.size() == 4) {
    const double x = n.rotation[0], y = n.rotation[1], z = n.rotation[2], w = n.rotation[3];
    r.at(0, 0) = 1 - 2 * (y * y + z * z); r.at(0, 1) = 2 * (x * y - z * w);     r.at(0, 2) = 2 * (x * z + y * w);
    r.at(1, 0) = 2 * (x * y + z * w);     r.at(1, 1) = 1 - 2 * (x * x + z * z); r.at(1, 2) = 2 * (y * z - x * w);
    r.at(2, 0) = 2 * (x * z - y * w);     r.at(2, 1) = 2 * (y * z + x * w);     r.at(2, 2) = 1 - 2 * (x * x + y * y);
  }
  if (n.scale.size() == 3)
    for (int i = 0; i < 3; ++i) s.at(i, i) = n.scale[size_t(i)];
  return t * r * s;
}

// One accessor's elements, bounds-checked, decoded to floats (normalized integers mapped to
// [0,1] / [-1,1], as the spec says), with sparse substitution applied.
class AccessorReader {
 public:
  AccessorReader(const tinygltf::Model& model, const Source& src) : model_(model), src_(src) {}

  std::vector<float> floats(int index, int want_min, int want_max, const char* what, int& components) const {
    const tinygltf::Accessor& a = accessor(index, what);
    components = tinygltf::GetNumComponentsInType(uint32_t(a.type));
    if (components < want_min || components > want_max) {
      throw fail(index, std::string(what) + " has " + std::to_string(components) + " components");
    }
    const int csize = component_size(index, a.componentType);
    if (a.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT) throw fail(index, std::string(what) + " cannot be unsigned int");
    std::vector<float> out;
    Span s = span(a, index, size_t(csize) * size_t(components));
    if (a.bufferView < 0 && !a.sparse.isSparse && std::string_view(what) == "POSITION") {
      throw fail(index, "POSITION has no buffer view (nor sparse values): every vertex would be at the origin");
    }
    out.resize(a.count * size_t(components), 0.f);
    if (s.base) {
      for (size_t i = 0; i < a.count; ++i) decode(s.base + i * s.stride, a.componentType, a.normalized, components, &out[i * size_t(components)]);
    }
    if (a.sparse.isSparse) apply_sparse(a, index, csize, components, out);
    return out;
  }

  std::vector<uint32_t> indices(int index) const {
    const tinygltf::Accessor& a = accessor(index, "indices");
    if (a.type != TINYGLTF_TYPE_SCALAR) throw fail(index, "indices accessor is not scalar");
    const int ct = a.componentType;
    if (ct != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE && ct != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
        ct != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT) {
      throw fail(index, "indices must be unsigned byte, short or int");
    }
    const int csize = component_size(index, ct);
    Span s = span(a, index, size_t(csize));
    std::vector<uint32_t> out(a.count, 0);
    if (s.base)
      for (size_t i = 0; i < a.count; ++i) out[i] = read_uint(s.base + i * s.stride, ct);
    if (a.sparse.isSparse) {
      std::vector<uint32_t> targets, values;
      sparse_entries(a, index, csize, targets, values);
      for (size_t i = 0; i < targets.size(); ++i) out[targets[i]] = values[i];
    }
    return out;
  }

  size_t count(int index, const char* what) const { return accessor(index, what).count; }

 private:
  struct Span {
    const uint8_t* base = nullptr;  // null: no buffer view (all zeros before sparse)
    size_t stride = 0;
  };

  Error fail(int index, const std::string& what) const { return Error(src_.name, "accessor " + std::to_string(index) + ": " + what); }

  const tinygltf::Accessor& accessor(int index, const char* what) const {
    if (index < 0 || size_t(index) >= model_.accessors.size()) {
      throw Error(src_.name, std::string(what) + " accessor " + std::to_string(index) + " does not exist");
    }
    const tinygltf::Accessor& a = model_.accessors[size_t(index)];
    if (a.count == 0) throw fail(index, "count is 0 (glTF requires at least 1)");
    switch (a.componentType) {
      case TINYGLTF_COMPONENT_TYPE_BYTE: case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: case TINYGLTF_COMPONENT_TYPE_SHORT:
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: case TINYGLTF_COMPONENT_TYPE_FLOAT:
        break;
      default:
        throw fail(index, "componentType " + std::to_string(a.componentType) + " is not a glTF component type (5120-5123, 5125, 5126)");
    }
    return a;
  }

  int component_size(int index, int type) const {
    const int n = tinygltf::GetComponentSizeInBytes(uint32_t(type));
    if (n <= 0) throw fail(index, "unknown component type " + std::to_string(type));
    return n;
  }

  // The bytes [offset, offset + length) of a buffer view, checked against its buffer.
  const uint8_t* view_bytes(int view, size_t offset, size_t length, int index, size_t* stride_out) const {
    if (view < 0 || size_t(view) >= model_.bufferViews.size()) throw fail(index, "buffer view " + std::to_string(view) + " does not exist");
    const tinygltf::BufferView& bv = model_.bufferViews[size_t(view)];
    if (bv.buffer < 0 || size_t(bv.buffer) >= model_.buffers.size()) throw fail(index, "buffer " + std::to_string(bv.buffer) + " does not exist");
    const tinygltf::Buffer& b = model_.buffers[size_t(bv.buffer)];
    if (bv.byteOffset > b.data.size() || bv.byteLength > b.data.size() - bv.byteOffset) {
      throw fail(index, "buffer view " + std::to_string(view) + " (offset " + std::to_string(bv.byteOffset) + ", length " +
                            std::to_string(bv.byteLength) + ") is outside its buffer of " + std::to_string(b.data.size()) + " bytes");
    }
    if (offset > bv.byteLength || length > bv.byteLength - offset) {
      throw fail(index, "data (offset " + std::to_string(offset) + ", " + std::to_string(length) + " bytes) runs past buffer view " +
                            std::to_string(view) + " of " + std::to_string(bv.byteLength) + " bytes");
    }
    if (stride_out) *stride_out = bv.byteStride;
    return b.data.data() + bv.byteOffset + offset;
  }

  Span span(const tinygltf::Accessor& a, int index, size_t element) const {
    Span s;
    if (a.bufferView < 0) {
      // All zeros plus sparse values: no bytes back the count, so bound it by the data present.
      size_t bytes = 0;
      for (const auto& b : model_.buffers) bytes += b.data.size();
      if (a.count > bytes + 1024) throw fail(index, "count " + std::to_string(a.count) + " without a buffer view exceeds what the file holds");
      return s;
    }
    if (a.count == 0) return s;
    size_t stride = 0;
    view_bytes(a.bufferView, 0, 0, index, &stride);
    if (stride == 0) stride = element;
    if (stride < element) throw fail(index, "byte stride " + std::to_string(stride) + " is smaller than an element");
    const tinygltf::BufferView& bv = model_.bufferViews[size_t(a.bufferView)];
    if (a.count > bv.byteLength / stride + 1) throw fail(index, "count " + std::to_string(a.count) + " does not fit its buffer view");
    const size_t length = (a.count - 1) * stride + element;
    s.base = view_bytes(a.bufferView, a.byteOffset, length, index, nullptr);
    s.stride = stride;
    return s;
  }

  static uint32_t read_uint(const uint8_t* p, int type) {
    switch (type) {
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return p[0];
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: { uint16_t v; std::memcpy(&v, p, 2); return v; }
      default: { uint32_t v; std::memcpy(&v, p, 4); return v; }
    }
  }

  static void decode(const uint8_t* p, int type, bool normalized, int n, float* out) {
    for (int c = 0; c < n; ++c) {
      float v = 0;
      switch (type) {
        case TINYGLTF_COMPONENT_TYPE_FLOAT: std::memcpy(&v, p + 4 * c, 4); break;
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: v = normalized ? p[c] / 255.f : float(p[c]); break;
        case TINYGLTF_COMPONENT_TYPE_BYTE: { const int8_t x = int8_t(p[c]); v = normalized ? std::max(x / 127.f, -1.f) : float(x); break; }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: { uint16_t x; std::memcpy(&x, p + 2 * c, 2); v = normalized ? x / 65535.f : float(x); break; }
        case TINYGLTF_COMPONENT_TYPE_SHORT: { int16_t x; std::memcpy(&x, p + 2 * c, 2); v = normalized ? std::max(x / 32767.f, -1.f) : float(x); break; }
        default: { uint32_t x; std::memcpy(&x, p + 4 * c, 4); v = float(x); break; }
      }
      out[c] = v;
    }
  }

  // The sparse substitution's bounds-checked index and value bytes.
  struct Sparse {
    const uint8_t* idx = nullptr;
    const uint8_t* val = nullptr;
    size_t count = 0, isize = 0, esize = 0;
    int itype = 0;
  };
  Sparse sparse(const tinygltf::Accessor& a, int index, size_t esize) const {
    const auto& sp = a.sparse;
    Sparse s;
    if (sp.count < 0 || size_t(sp.count) > a.count) throw fail(index, "sparse count " + std::to_string(sp.count) + " exceeds the accessor count");
    if (sp.count == 0) return s;
    const int it = sp.indices.componentType;
    if (it != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE && it != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT && it != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT) {
      throw fail(index, "sparse indices must be unsigned byte, short or int");
    }
    if (sp.indices.byteOffset < 0 || sp.values.byteOffset < 0) throw fail(index, "negative sparse byte offset");
    s.count = size_t(sp.count);
    s.isize = size_t(tinygltf::GetComponentSizeInBytes(uint32_t(it)));
    s.esize = esize;
    s.itype = it;
    s.idx = view_bytes(sp.indices.bufferView, size_t(sp.indices.byteOffset), s.isize * s.count, index, nullptr);
    s.val = view_bytes(sp.values.bufferView, size_t(sp.values.byteOffset), esize * s.count, index, nullptr);
    return s;
  }
  uint32_t sparse_target(const Sparse& s, size_t i, const tinygltf::Accessor& a, int index) const {
    const uint32_t target = read_uint(s.idx + i * s.isize, s.itype);
    if (target >= a.count) throw fail(index, "sparse index " + std::to_string(target) + " out of range (0.." + std::to_string(a.count - 1) + ")");
    return target;
  }

  void apply_sparse(const tinygltf::Accessor& a, int index, int csize, int n, std::vector<float>& out) const {
    const Sparse s = sparse(a, index, size_t(csize) * size_t(n));
    for (size_t i = 0; i < s.count; ++i) {
      decode(s.val + i * s.esize, a.componentType, a.normalized, n, &out[size_t(sparse_target(s, i, a, index)) * size_t(n)]);
    }
  }
  void sparse_entries(const tinygltf::Accessor& a, int index, int csize, std::vector<uint32_t>& targets, std::vector<uint32_t>& values) const {
    const Sparse s = sparse(a, index, size_t(csize));
    for (size_t i = 0; i < s.count; ++i) {
      targets.push_back(sparse_target(s, i, a, index));
      values.push_back(read_uint(s.val + i * s.esize, a.componentType));
    }
  }

  const tinygltf::Model& model_;
  const Source& src_;
};

// A key of N 32-bit words for KeyIndex, hashed with FNV-1a and a murmur finalizer.
template <size_t N>
struct WordKey {
  std::array<uint32_t, N> i;
  bool operator==(const WordKey&) const = default;
};
struct WordKeyHash {
  template <size_t N>
  size_t operator()(const WordKey<N>& k) const {
    uint64_t h = 1469598103934665603ull;
    for (uint32_t b : k.i) h = (h ^ b) * 1099511628211ull;
    h ^= h >> 33;
    h *= 0xff51afd7ed558ccdull;
    return size_t(h ^ (h >> 33));
  }
};
using PositionKey = WordKey<7>;  // x y z, then colour r g b a (or zeros); or a vertex id key
using CornerKey = WordKey<4>;    // position, uv, normal, tangent index (kNone when absent)

// Application-specific attribute (glTF 2.0 section 3.7.2.1: names start with "_") holding, per
// glTF vertex, the index of the texforge vertex it came from, as VEC2 unsigned short (low, high
// 16 bits): attributes may not use UNSIGNED_INT, and float would be exact only below 2^24.
constexpr const char* kVertexIdAttribute = "_TEXFORGE_VERTEX";

uint32_t float_bits(float f) {
  f += 0.0f;  // -0 and +0 weld
  uint32_t b;
  std::memcpy(&b, &f, 4);
  return b;
}

class Reader {
 public:
  Reader(const tinygltf::Model& model, const Source& src, ReadReport& report, size_t input_bytes)
      : model_(model), src_(src), report_(report), acc_(model, src) {
    // Instancing may repeat a mesh, but not without bound: cap the output relative to the input.
    size_t bytes = input_bytes;
    for (const auto& b : model.buffers) bytes += b.data.size();
    max_triangles_ = 8 * bytes + 4096;
  }

  Mesh run() {
    read_materials();
    walk_scene();
    finish_attributes();
    return std::move(mesh_);
  }

 private:
  // Cached glTF vertex ranges: a mesh's primitives often share one set of accessors.
  struct VertexKey {
    std::array<int, 6> accessors;  // POSITION NORMAL TANGENT TEXCOORD_0 COLOR_0 _TEXFORGE_VERTEX
    int node;
    int bake;  // material whose UV dequantization transform is applied, or -1
    bool operator<(const VertexKey& o) const { return std::tie(accessors, node, bake) < std::tie(o.accessors, o.node, o.bake); }
  };
  struct VertexRange {
    uint32_t first;                    // first glTF vertex (index into corner values)
    std::vector<uint32_t> position;    // glTF vertex -> welded texforge position
    bool uv, normal, tangent, mirrored;
  };

  void warn(const std::string& what) { report_.warnings.push_back(src_.name + ": " + what); }

  static TextureTransform parse_transform(const tinygltf::ExtensionMap& ext) {
    TextureTransform tt;
    if (const auto it = ext.find("KHR_texture_transform"); it != ext.end() && it->second.IsObject()) {
      const tinygltf::Value& v = it->second;
      auto num = [&](const tinygltf::Value& x, float fallback) { return x.IsNumber() ? float(x.GetNumberAsDouble()) : fallback; };
      if (const auto& o = v.Get("offset"); o.IsArray() && o.ArrayLen() == 2) tt.offset = {num(o.Get(0), 0.f), num(o.Get(1), 0.f)};
      if (const auto& sc = v.Get("scale"); sc.IsArray() && sc.ArrayLen() == 2) tt.scale = {num(sc.Get(0), 1.f), num(sc.Get(1), 1.f)};
      tt.rotation = num(v.Get("rotation"), 0.f);
      if (const auto& tc = v.Get("texCoord"); tc.IsInt()) tt.tex_coord = tc.Get<int>();
    }
    return tt;
  }

  // KHR_mesh_quantization's UV dequantization: a material whose every texture carries the same
  // offset/scale transform (no rotation, TEXCOORD_0), used only by primitives whose TEXCOORD_0 is
  // a normalized integer accessor, gets the transform applied to those UVs (texforge optimize
  // writes this for UVs outside [0,1]), so commands that ignore texture transforms (render)
  // see the same picture. Other transforms stay on the textures.
  void find_uv_dequantization() {
    std::vector<int> uses(model_.materials.size(), 0);  // 1: only quantized uvs, -1: some float uvs
    for (const auto& gm : model_.meshes)
      for (const auto& p : gm.primitives) {
        if (p.material < 0 || size_t(p.material) >= uses.size()) continue;
        const int a = attribute(p, "TEXCOORD_0");
        bool quantized = false;
        if (a >= 0 && size_t(a) < model_.accessors.size()) {
          const auto& acc = model_.accessors[size_t(a)];
          quantized = acc.normalized && (acc.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE ||
                                         acc.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT);
        }
        int& u = uses[size_t(p.material)];
        u = (quantized && u >= 0) ? 1 : -1;
      }
    bake_.assign(model_.materials.size(), std::nullopt);
    for (size_t m = 0; m < model_.materials.size(); ++m) {
      if (uses[m] != 1) continue;
      const tinygltf::Material& gm = model_.materials[m];
      const auto& pbr = gm.pbrMetallicRoughness;
      const std::pair<int, const tinygltf::ExtensionMap*> slots[] = {
          {pbr.baseColorTexture.index, &pbr.baseColorTexture.extensions}, {pbr.metallicRoughnessTexture.index, &pbr.metallicRoughnessTexture.extensions},
          {gm.normalTexture.index, &gm.normalTexture.extensions}, {gm.occlusionTexture.index, &gm.occlusionTexture.extensions},
          {gm.emissiveTexture.index, &gm.emissiveTexture.extensions}};
      const int tex_coords[] = {pbr.baseColorTexture.texCoord, pbr.metallicRoughnessTexture.texCoord, gm.normalTexture.texCoord,
                                gm.occlusionTexture.texCoord, gm.emissiveTexture.texCoord};
      std::optional<TextureTransform> common;
      bool ok = true;
      for (size_t k = 0; k < 5; ++k) {
        if (slots[k].first < 0) continue;
        const TextureTransform tt = parse_transform(*slots[k].second);
        if (tex_coords[k] != 0 || tt.tex_coord > 0 || tt.rotation != 0.f || (common && !(*common == tt))) ok = false;
        common = tt;
      }
      if (ok && common && !common->is_identity() && std::isfinite(common->offset.x) && std::isfinite(common->offset.y) &&
          std::isfinite(common->scale.x) && std::isfinite(common->scale.y))
        bake_[m] = *common;
    }
  }

  void read_materials() {
    find_uv_dequantization();
    for (size_t i = 0; i < model_.textures.size(); ++i) mesh_.textures.push_back(read_texture(int(i)));
    const size_t base = mesh_.textures.size();
    std::vector<int> clone_of;  // texforge texture base + k is glTF texture clone_of[k] under a transform
    bool other_uv_set = false;
    bool baking = false;  // set per material below
    auto tex = [&](int index, int tex_coord, const tinygltf::ExtensionMap& ext) -> int32_t {
      if (index < 0) return -1;
      if (size_t(index) >= base) {
        warn("material refers to missing texture " + std::to_string(index));
        return -1;
      }
      if (tex_coord != 0) other_uv_set = true;
      const TextureTransform tt = baking ? TextureTransform{} : parse_transform(ext);  // baked: applied to the UVs
      if (tt.tex_coord > 0) other_uv_set = true;
      if (tt.is_identity()) return index;
      for (size_t k = 0; k < clone_of.size(); ++k)
        if (clone_of[k] == index && mesh_.textures[base + k].transform == tt) return int32_t(base + k);
      Texture t = mesh_.textures[size_t(index)];
      t.transform = tt;
      mesh_.textures.push_back(std::move(t));
      clone_of.push_back(index);
      return int32_t(mesh_.textures.size() - 1);
    };
    for (const tinygltf::Material& gm : model_.materials) {
      baking = bake_[size_t(&gm - model_.materials.data())].has_value();
      Material m;
      m.name = gm.name;
      const auto& pbr = gm.pbrMetallicRoughness;
      const auto& f = pbr.baseColorFactor;
      if (f.size() == 4) m.base_color = {float(f[0]), float(f[1]), float(f[2]), float(f[3])};
      m.base_color_texture = tex(pbr.baseColorTexture.index, pbr.baseColorTexture.texCoord, pbr.baseColorTexture.extensions);
      m.metallic = float(pbr.metallicFactor);
      m.roughness = float(pbr.roughnessFactor);
      m.metallic_roughness_texture =
          tex(pbr.metallicRoughnessTexture.index, pbr.metallicRoughnessTexture.texCoord, pbr.metallicRoughnessTexture.extensions);
      m.normal_texture = tex(gm.normalTexture.index, gm.normalTexture.texCoord, gm.normalTexture.extensions);
      m.normal_scale = float(gm.normalTexture.scale);
      m.occlusion_texture = tex(gm.occlusionTexture.index, gm.occlusionTexture.texCoord, gm.occlusionTexture.extensions);
      m.occlusion_strength = float(gm.occlusionTexture.strength);
      m.emissive_texture = tex(gm.emissiveTexture.index, gm.emissiveTexture.texCoord, gm.emissiveTexture.extensions);
      if (gm.emissiveFactor.size() == 3) m.emissive = {float(gm.emissiveFactor[0]), float(gm.emissiveFactor[1]), float(gm.emissiveFactor[2])};
      if (gm.alphaMode == "MASK") m.alpha_mode = AlphaMode::mask;
      else if (gm.alphaMode == "BLEND") m.alpha_mode = AlphaMode::blend;
      else if (gm.alphaMode != "OPAQUE") warn("material '" + printable(gm.name) + "': unknown alphaMode '" + printable(gm.alphaMode) + "' read as OPAQUE");
      m.alpha_cutoff = float(gm.alphaCutoff);
      m.double_sided = gm.doubleSided;
      for (const auto& [name, value] : gm.extensions) {
        if (name == "KHR_materials_emissive_strength") {
          if (const auto& es = value.Get("emissiveStrength"); es.IsNumber()) m.emissive_strength = float(es.GetNumberAsDouble());
        } else if (name == "KHR_materials_unlit") {
          m.unlit = true;
        }  // others: reported once per file from extensionsUsed (warn_dropped)
      }
      mesh_.materials.push_back(std::move(m));
    }
    if (other_uv_set) warn("some textures use a texture coordinate set other than TEXCOORD_0; texforge reads TEXCOORD_0 only");
  }

  Texture read_texture(int index) {
    Texture t;
    const int sampler = model_.textures[size_t(index)].sampler;
    if (sampler >= 0 && size_t(sampler) < model_.samplers.size()) {
      const tinygltf::Sampler& gs = model_.samplers[size_t(sampler)];
      t.sampler.mag_filter = std::max(gs.magFilter, 0);
      t.sampler.min_filter = std::max(gs.minFilter, 0);
      t.sampler.wrap_s = gs.wrapS;
      t.sampler.wrap_t = gs.wrapT;
    }
    int source = model_.textures[size_t(index)].source;
    // EXT_texture_webp: the WebP image when there is no core (PNG/JPEG fallback) image.
    if (const auto& ext = model_.textures[size_t(index)].extensions; source < 0 && ext.count("EXT_texture_webp")) {
      const tinygltf::Value& w = ext.at("EXT_texture_webp");
      if (w.IsObject() && w.Get("source").IsInt()) source = w.Get("source").Get<int>();
    }
    if (source < 0 || size_t(source) >= model_.images.size()) {
      warn("texture " + std::to_string(index) + " has no image");
      return t;
    }
    const tinygltf::Image& im = model_.images[size_t(source)];
    t.mime_type = im.mimeType;
    if (im.bufferView >= 0) {
      const auto& bv = model_.bufferViews.at(size_t(im.bufferView));  // index checked by tinygltf
      const auto& b = model_.buffers.at(size_t(bv.buffer));
      if (bv.byteOffset > b.data.size() || bv.byteLength > b.data.size() - bv.byteOffset) {
        throw Error(src_.name, "image " + std::to_string(source) + ": buffer view " + std::to_string(im.bufferView) + " is outside its buffer");
      }
      t.data.assign(b.data.begin() + std::ptrdiff_t(bv.byteOffset), b.data.begin() + std::ptrdiff_t(bv.byteOffset + bv.byteLength));
      check_webp(t, source);
    } else if (!im.uri.empty()) {
      t.uri = im.uri;
      if (t.mime_type.empty()) t.mime_type = image_mime_type(im.uri);
      if (src_.dir.empty()) {
        warn("external image '" + printable(im.uri) + "' not resolved (no folder)");
      } else {
        std::string decoded;  // percent-decoding of the URI
        for (size_t i = 0; i < im.uri.size(); ++i) {
          if (im.uri[i] == '%' && i + 2 < im.uri.size() && std::isxdigit(uint8_t(im.uri[i + 1])) && std::isxdigit(uint8_t(im.uri[i + 2]))) {
            decoded += char(std::stoi(im.uri.substr(i + 1, 2), nullptr, 16));
            i += 2;
          } else {
            decoded += im.uri[i];
          }
        }
        t.path = (fs::path(src_.dir) / decoded).lexically_normal().string();
        std::error_code ec;
        if (!fs::is_regular_file(t.path, ec)) warn("texture file " + t.path + " not found");
      }
    } else {
      t.data.assign(im.image.begin(), im.image.end());
      if (t.data.empty()) warn("image " + std::to_string(source) + " is empty");
      check_webp(t, source);
    }
    return t;
  }

  // Embedded WebP (EXT_texture_webp, what texforge optimize writes) is decoded once here, so a
  // corrupt image is an error on read, not a texture that silently goes missing later. PNG/JPEG
  // stay as they were (decoded by the commands that use them).
  void check_webp(const Texture& t, int source) const {
    const bool webp = t.mime_type == "image/webp" ||
                      (t.data.size() >= 12 && std::memcmp(t.data.data(), "RIFF", 4) == 0 && std::memcmp(t.data.data() + 8, "WEBP", 4) == 0);
    if (webp && !t.data.empty()) (void)decode_image(t.data, src_.name + ": image " + std::to_string(source));
  }

  void walk_scene() {
    std::vector<int> roots;
    if (!model_.scenes.empty()) {
      int s = model_.defaultScene;
      if (s < 0 || size_t(s) >= model_.scenes.size()) s = 0;
      roots = model_.scenes[size_t(s)].nodes;
    } else if (!model_.nodes.empty()) {
      std::vector<bool> child(model_.nodes.size(), false);
      for (const auto& n : model_.nodes)
        for (int c : n.children)
          if (c >= 0 && size_t(c) < child.size()) child[size_t(c)] = true;
      for (size_t i = 0; i < child.size(); ++i)
        if (!child[i]) roots.push_back(int(i));
    } else {
      for (size_t i = 0; i < model_.meshes.size(); ++i) add_mesh(int(i), Mat4{}, -1);
      return;
    }
    // Depth-first, pre-order, children in file order; iterative so a long chain cannot overflow
    // the stack. glTF's hierarchy is a forest: a node reached twice means a cycle or a shared
    // child, both invalid (and a shared child could multiply the geometry exponentially).
    std::vector<bool> seen(model_.nodes.size(), false);
    std::vector<std::pair<int, Mat4>> stack;
    for (auto r = roots.rbegin(); r != roots.rend(); ++r) stack.emplace_back(*r, Mat4{});
    while (!stack.empty()) {
      const auto [node, parent] = stack.back();
      stack.pop_back();
      if (node < 0 || size_t(node) >= model_.nodes.size()) throw Error(src_.name, "node " + std::to_string(node) + " does not exist");
      if (seen[size_t(node)]) {
        throw Error(src_.name, "node " + std::to_string(node) + " is reached twice (a cycle or a node with two parents)");
      }
      seen[size_t(node)] = true;
      const tinygltf::Node& n = model_.nodes[size_t(node)];
      const Mat4 world = parent * local_transform(n);
      if (n.mesh >= 0) add_mesh(n.mesh, world, node);
      for (auto c = n.children.rbegin(); c != n.children.rend(); ++c) stack.emplace_back(*c, world);
    }
  }

  void add_mesh(int index, const Mat4& world, int node) {
    if (size_t(index) >= model_.meshes.size()) throw Error(src_.name, "mesh " + std::to_string(index) + " does not exist");
    const tinygltf::Mesh& gm = model_.meshes[size_t(index)];
    for (size_t p = 0; p < gm.primitives.size(); ++p) add_primitive(gm, int(p), world, node);
  }

  static int attribute(const tinygltf::Primitive& p, const char* name) {
    const auto it = p.attributes.find(name);
    return it == p.attributes.end() ? -1 : it->second;
  }

  const VertexRange& vertices(const tinygltf::Primitive& p, const Mat4& world, int node, int prim_label) {
    const VertexKey key{{attribute(p, "POSITION"), attribute(p, "NORMAL"), attribute(p, "TANGENT"), attribute(p, "TEXCOORD_0"),
                         attribute(p, "COLOR_0"), attribute(p, kVertexIdAttribute)},
                        world.identity() ? -1 : node,
                        p.material >= 0 && size_t(p.material) < bake_.size() && bake_[size_t(p.material)] ? p.material : -1};
    if (auto it = cache_.find(key); it != cache_.end()) return it->second;
    if (key.accessors[0] < 0) throw Error(src_.name, "primitive " + std::to_string(prim_label) + " has no POSITION");

    int nc = 0;
    const std::vector<float> pos = acc_.floats(key.accessors[0], 3, 3, "POSITION", nc);
    const size_t count = pos.size() / 3;
    auto same_count = [&](int a, const char* what) {
      if (a >= 0 && acc_.count(a, what) != count) {
        throw Error(src_.name, std::string(what) + " accessor " + std::to_string(a) + " has " + std::to_string(acc_.count(a, what)) +
                                   " elements, POSITION has " + std::to_string(count));
      }
    };
    same_count(key.accessors[1], "NORMAL");
    same_count(key.accessors[2], "TANGENT");
    same_count(key.accessors[3], "TEXCOORD_0");
    same_count(key.accessors[4], "COLOR_0");
    same_count(key.accessors[5], kVertexIdAttribute);
    // texforge's own files carry the original vertex of each glTF vertex, so coincident but
    // distinct vertices (a mesh's own seams, touching parts) are not welded on the way back.
    std::vector<uint32_t> ids;
    if (key.accessors[5] >= 0) {
      int id_n = 0;
      const std::vector<float> halves = acc_.floats(key.accessors[5], 2, 2, kVertexIdAttribute, id_n);
      ids.resize(count);
      for (size_t i = 0; i < count; ++i) {
        const float lo = halves[2 * i], hi = halves[2 * i + 1];
        if (!(lo >= 0 && lo < 65536 && hi >= 0 && hi < 65536)) throw Error(src_.name, std::string(kVertexIdAttribute) + " value out of range");
        ids[i] = uint32_t(lo) | (uint32_t(hi) << 16);
      }
    }
    if (count > std::numeric_limits<uint32_t>::max() - corner_values_) throw Error(src_.name, "too many vertices");

    // Linear part for directions: normals use the inverse transpose; a mirror flips winding and
    // tangent handedness.
    double l[3][3], nm[3][3];
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) l[r][c] = world.at(r, c);
    const double det = l[0][0] * (l[1][1] * l[2][2] - l[1][2] * l[2][1]) - l[0][1] * (l[1][0] * l[2][2] - l[1][2] * l[2][0]) +
                       l[0][2] * (l[1][0] * l[2][1] - l[1][1] * l[2][0]);
    // Cofactor matrix = det * inverse transpose: the right direction up to scale (normalized below).
    nm[0][0] = l[1][1] * l[2][2] - l[1][2] * l[2][1]; nm[0][1] = l[1][2] * l[2][0] - l[1][0] * l[2][2]; nm[0][2] = l[1][0] * l[2][1] - l[1][1] * l[2][0];
    nm[1][0] = l[0][2] * l[2][1] - l[0][1] * l[2][2]; nm[1][1] = l[0][0] * l[2][2] - l[0][2] * l[2][0]; nm[1][2] = l[0][1] * l[2][0] - l[0][0] * l[2][1];
    nm[2][0] = l[0][1] * l[1][2] - l[0][2] * l[1][1]; nm[2][1] = l[0][2] * l[1][0] - l[0][0] * l[1][2]; nm[2][2] = l[0][0] * l[1][1] - l[0][1] * l[1][0];
    if (det < 0)
      for (auto& row : nm)
        for (double& v : row) v = -v;
    const bool identity = world.identity();
    auto dir = [&](const double (&m)[3][3], const float* v) {
      if (identity) return Vec3f{v[0], v[1], v[2]};
      double o[3];
      for (int r = 0; r < 3; ++r) o[r] = m[r][0] * v[0] + m[r][1] * v[1] + m[r][2] * v[2];
      const double len = std::sqrt(o[0] * o[0] + o[1] * o[1] + o[2] * o[2]);
      if (len > 0)
        for (double& x : o) x /= len;
      return Vec3f{float(o[0]), float(o[1]), float(o[2])};
    };

    VertexRange range;
    range.first = uint32_t(corner_values_);
    range.position.resize(count);
    weld_.reserve(weld_.keys.size() + count);
    mesh_.positions.reserve(mesh_.positions.size() + count);
    colors_.reserve(colors_.size() + count);
    std::vector<float> col;
    int col_n = 0;
    if (key.accessors[4] >= 0) {
      col = acc_.floats(key.accessors[4], 3, 4, "COLOR_0", col_n);
      any_color_ = true;
    }
    for (size_t i = 0; i < count; ++i) {
      const float* p = &pos[3 * i];
      Vec3f q{p[0], p[1], p[2]};
      if (!identity) {
        double o[3];
        for (int r = 0; r < 3; ++r) o[r] = l[r][0] * p[0] + l[r][1] * p[1] + l[r][2] * p[2] + world.at(r, 3);
        q = {float(o[0]), float(o[1]), float(o[2])};
      }
      Vec4f c{1.f, 1.f, 1.f, 1.f};
      if (!col.empty()) {
        const float* s = &col[i * size_t(col_n)];
        // glTF vertex colours are linear; texforge stores them sRGB-encoded.
        c = {linear_to_srgb(s[0]), linear_to_srgb(s[1]), linear_to_srgb(s[2]), col_n == 4 ? s[3] : 1.f};
      }
      // An id key (vertex id, node, NaN pattern) can never equal a position key: positions are finite.
      const PositionKey k = ids.empty()
          ? PositionKey{{float_bits(q.x), float_bits(q.y), float_bits(q.z), float_bits(c.x), float_bits(c.y), float_bits(c.z), float_bits(c.w)}}
          : PositionKey{{ids[i], uint32_t(key.node), 0x7fc00000u, 0, 0, 0, 0}};
      bool added;
      range.position[i] = weld_.insert(k, added);
      if (added) {
        mesh_.positions.push_back(q);
        colors_.push_back(c);
      }
    }

    // Per-corner values: one per glTF vertex; missing attributes get a neutral value.
    range.uv = key.accessors[3] >= 0;
    range.normal = key.accessors[1] >= 0;
    range.tangent = key.accessors[2] >= 0;
    // Per-corner values: one per glTF vertex; primitives without an attribute get a neutral
    // value, filled in only once some primitive has that attribute.
    corner_values_ += count;
    if (range.uv) {
      const std::vector<float> t = acc_.floats(key.accessors[3], 2, 2, "TEXCOORD_0", nc);
      uv_.resize(range.first, Vec2f{0.f, 0.f});
      if (key.bake >= 0) {
        const TextureTransform& tt = *bake_[size_t(key.bake)];
        for (size_t i = 0; i < count; ++i) uv_.push_back({tt.offset.x + tt.scale.x * t[2 * i], 1.f - (tt.offset.y + tt.scale.y * t[2 * i + 1])});
      } else {
        for (size_t i = 0; i < count; ++i) uv_.push_back({t[2 * i], 1.f - t[2 * i + 1]});
      }
      any_uv_ = true;
    }
    if (range.normal) {
      const std::vector<float> n = acc_.floats(key.accessors[1], 3, 3, "NORMAL", nc);
      normal_.resize(range.first, Vec3f{0.f, 0.f, 1.f});
      for (size_t i = 0; i < count; ++i) normal_.push_back(dir(nm, &n[3 * i]));
      any_normal_ = true;
    }
    if (range.tangent) {
      const std::vector<float> t = acc_.floats(key.accessors[2], 4, 4, "TANGENT", nc);
      tangent_.resize(range.first, Vec4f{1.f, 0.f, 0.f, 1.f});
      for (size_t i = 0; i < count; ++i) {
        const Vec3f d = dir(l, &t[4 * i]);
        tangent_.push_back({d.x, d.y, d.z, det < 0 ? -t[4 * i + 3] : t[4 * i + 3]});
      }
      any_tangent_ = true;
    }
    range.mirrored = det < 0;
    return cache_.emplace(key, std::move(range)).first->second;
  }

  void add_primitive(const tinygltf::Mesh& gm, int p, const Mat4& world, int node) {
    const tinygltf::Primitive& prim = gm.primitives[size_t(p)];
    const int label = primitive_counter_++;
    const int mode = prim.mode < 0 ? TINYGLTF_MODE_TRIANGLES : prim.mode;
    if (mode == TINYGLTF_MODE_POINTS || mode == TINYGLTF_MODE_LINE || mode == TINYGLTF_MODE_LINE_LOOP || mode == TINYGLTF_MODE_LINE_STRIP) {
      if (!warned_lines_) warn("points and lines primitives skipped");
      warned_lines_ = true;
      return;
    }
    if (mode != TINYGLTF_MODE_TRIANGLES && mode != TINYGLTF_MODE_TRIANGLE_STRIP && mode != TINYGLTF_MODE_TRIANGLE_FAN) {
      throw Error(src_.name, "primitive " + std::to_string(label) + " has unknown mode " + std::to_string(mode));
    }
    if (prim.material >= 0 && size_t(prim.material) >= model_.materials.size()) {
      throw Error(src_.name, "primitive " + std::to_string(label) + " uses material " + std::to_string(prim.material) + " that does not exist");
    }
    const VertexRange& vr = vertices(prim, world, node, label);
    const bool mirrored = vr.mirrored;
    const size_t nverts = vr.position.size();

    std::vector<uint32_t> idx;
    if (prim.indices >= 0) {
      idx = acc_.indices(prim.indices);
      for (uint32_t i : idx)
        if (i >= nverts) {
          throw Error(src_.name, "primitive " + std::to_string(label) + ": vertex index " + std::to_string(i) + " out of range (0.." +
                                     std::to_string(int64_t(nverts) - 1) + ")");
        }
    } else {
      idx.resize(nverts);
      for (size_t i = 0; i < nverts; ++i) idx[i] = uint32_t(i);
    }

    const int32_t segment = int32_t(mesh_.segments.size());
    Segment s;
    // Segment name: the primitive's extras.name (texforge writes it), else mesh name / index.
    if (const tinygltf::Value& n = prim.extras.Get("name"); prim.extras.IsObject() && n.IsString() && !n.Get<std::string>().empty())
      s.name = n.Get<std::string>();
    else
      s.name = (gm.name.empty() ? "mesh" : gm.name) + "/" + std::to_string(p);
    s.material = prim.material;
    mesh_.segments.push_back(std::move(s));

    auto emit = [&](uint32_t a, uint32_t b, uint32_t c) {
      if (mirrored) std::swap(b, c);
      mesh_.triangles.push_back({vr.position[a], vr.position[b], vr.position[c]});
      corner_.push_back({vr.first + a, vr.first + b, vr.first + c});
      mesh_.face_segment.push_back(segment);
    };
    const size_t before = mesh_.triangles.size();
    const size_t want = before + idx.size();  // an upper bound for every mode
    if (want / 3 > max_triangles_) {
      throw Error(src_.name, "node instancing expands to over " + std::to_string(max_triangles_) + " triangles, far more than the file holds");
    }
    if (mesh_.triangles.capacity() < want) {
      const size_t cap = std::max(want, mesh_.triangles.capacity() * 2);
      mesh_.triangles.reserve(cap);
      corner_.reserve(cap);
      mesh_.face_segment.reserve(cap);
    }
    if (mode == TINYGLTF_MODE_TRIANGLES) {
      if (idx.size() % 3) warn("primitive " + std::to_string(label) + ": index count " + std::to_string(idx.size()) + " is not a multiple of 3");
      for (size_t i = 0; i + 2 < idx.size(); i += 3) emit(idx[i], idx[i + 1], idx[i + 2]);
    } else if (mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
      for (size_t i = 0; i + 2 < idx.size(); ++i) {
        const uint32_t a = idx[i], b = idx[i + 1], c = idx[i + 2];
        if (a == b || b == c || a == c) continue;  // degenerate joins between strips
        if (i % 2 == 0) emit(a, b, c); else emit(b, a, c);
      }
    } else {
      for (size_t i = 1; i + 1 < idx.size(); ++i) emit(idx[i], idx[i + 1], idx[0]);
    }
    if (mesh_.triangles.size() > before) report_.faces_by_arity[3] += mesh_.triangles.size() - before;
    if (range_has_all_ && !(vr.uv && vr.normal && vr.tangent)) range_has_all_ = false;
    missing_uv_ |= !vr.uv;
    missing_normal_ |= !vr.normal;
    missing_tangent_ |= !vr.tangent;
  }

  void finish_attributes() {
    if (any_uv_) uv_.resize(corner_values_, Vec2f{0.f, 0.f});
    if (any_normal_) normal_.resize(corner_values_, Vec3f{0.f, 0.f, 1.f});
    if (any_tangent_) tangent_.resize(corner_values_, Vec4f{1.f, 0.f, 0.f, 1.f});
    auto corner = [&](auto& attr, auto& values, bool any, bool missing, const char* what) {
      if (!any || mesh_.triangles.empty()) return;
      if (missing) warn(std::string("some primitives have no ") + what + "; default values used there");
      attr.values = std::move(values);
      attr.index = corner_;
    };
    corner(mesh_.uv, uv_, any_uv_, missing_uv_, "TEXCOORD_0");
    weld_uvs();
    corner(mesh_.normal, normal_, any_normal_, missing_normal_, "NORMAL");
    corner(mesh_.tangent, tangent_, any_tangent_, missing_tangent_, "TANGENT");
    if (any_color_) mesh_.colors = std::move(colors_);
    if (mesh_.triangles.empty()) {
      mesh_.face_segment.clear();
    }
  }

  // glTF vertices split where any attribute differs (a normal crease): corners that share a
  // texforge position and a bit-equal uv share one uv value, so uv charts follow the uvs only.
  void weld_uvs() {
    if (mesh_.uv.empty()) return;
    KeyIndex<WordKey<3>, WordKeyHash> ids;
    ids.reserve(mesh_.uv.values.size());
    for (size_t f = 0; f < mesh_.triangles.size(); ++f)
      for (int c = 0; c < 3; ++c) {
        const Vec2f t = mesh_.uv.values[mesh_.uv.index[f][c]];
        bool added;
        mesh_.uv.index[f][c] = ids.insert(WordKey<3>{{mesh_.triangles[f][c], float_bits(t.x), float_bits(t.y)}}, added);
      }
    std::vector<Vec2f> values(ids.keys.size());
    for (size_t i = 0; i < values.size(); ++i) {
      float x, y;
      std::memcpy(&x, &ids.keys[i].i[1], 4);
      std::memcpy(&y, &ids.keys[i].i[2], 4);
      values[i] = {x, y};
    }
    mesh_.uv.values = std::move(values);
  }

  const tinygltf::Model& model_;
  const Source& src_;
  ReadReport& report_;
  AccessorReader acc_;
  Mesh mesh_;
  std::vector<Tri> corner_;
  std::vector<Vec2f> uv_;
  std::vector<Vec3f> normal_;
  std::vector<Vec4f> tangent_;
  std::vector<Vec4f> colors_;
  KeyIndex<PositionKey, WordKeyHash> weld_;
  std::map<VertexKey, VertexRange> cache_;
  std::vector<std::optional<TextureTransform>> bake_;  // per material: UV dequantization applied on read
  int primitive_counter_ = 0;
  size_t corner_values_ = 0;  // glTF vertices read so far (the length of uv_/normal_/tangent_ when present)
  size_t max_triangles_ = 0;
  bool any_uv_ = false, any_normal_ = false, any_tangent_ = false, any_color_ = false;
  bool missing_uv_ = false, missing_normal_ = false, missing_tangent_ = false;
  bool range_has_all_ = true, warned_lines_ = false;
};

}  // namespace

Mesh read_gltf(std::string_view bytes, bool binary, const Source& src, ReadReport& report) {
  if (bytes.size() > std::numeric_limits<uint32_t>::max()) throw Error(src.name, "file over 4 GiB");
  if (binary) {
    check_glb(bytes, src);
  } else {
    size_t i = 0;
    while (i < bytes.size() && std::isspace(static_cast<unsigned char>(bytes[i]))) ++i;
    if (i == bytes.size()) throw Error(src.name, "empty file: expected glTF JSON");
    if (bytes[i] != '{') throw Error::at_byte(src.name, i, "not glTF JSON: expected '{', found '" + printable(bytes.substr(i, 8)) + "'");
    check_json_depth(bytes, 0, src);
  }

  // Required extensions first: tinygltf would fail on what they change (a Draco primitive's
  // accessors have no buffer view) with a message that does not name them.
  std::string_view json_text = bytes;
  if (binary) json_text = bytes.substr(20, le32(bytes.data() + 12));  // chunk 0, checked by check_glb
  for (const std::string& ext : required_extensions(json_text)) check_required_extension(ext, src);

  FsPolicy policy;
  policy.allowed = !src.dir.empty();
  std::string rewritten;
  if (!binary) rewritten = extract_buffer_uris(bytes, policy);
  // EXT_meshopt_compression's fallback buffers hold no data: each becomes a 1-byte memory file
  // for tinygltf, and decode_compressed fills it afterwards.
  std::vector<FallbackBuffer> fallbacks;
  std::string glb;  // the GLB with its JSON chunk rewritten
  {
    const std::string_view j = binary ? json_text : (rewritten.empty() ? bytes : std::string_view(rewritten));
    std::string fixed = rewrite_fallback_buffers(j, std::string(kMemPrefix), policy.memory.size(), fallbacks);
    if (!fixed.empty()) {
      policy.memory.resize(policy.memory.size() + fallbacks.size(), std::vector<uint8_t>(1, 0));
      if (binary) {
        while (fixed.size() % 4) fixed += ' ';
        const std::string_view rest = bytes.substr(20 + json_text.size());
        auto put32 = [&](uint32_t v) { for (int k = 0; k < 4; ++k) glb += char((v >> (8 * k)) & 0xff); };
        glb.append(bytes.substr(0, 8));
        put32(uint32_t(12 + 8 + fixed.size() + rest.size()));
        put32(uint32_t(fixed.size()));
        glb.append(bytes.substr(16, 4));
        glb += fixed;
        glb.append(rest);
      } else {
        rewritten = std::move(fixed);
      }
    }
  }
  if (!glb.empty()) bytes = glb;
  const std::string_view text = rewritten.empty() ? bytes : std::string_view(rewritten);
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(keep_encoded, nullptr);
  loader.SetFsCallbacks(tinygltf::FsCallbacks{fs_exists, fs_expand, fs_read, fs_write, &policy});
  tinygltf::Model model;
  std::string err, warn;
  const std::string base = src.dir;
  bool ok;
  try {
    ok = binary ? loader.LoadBinaryFromMemory(&model, &err, &warn, reinterpret_cast<const unsigned char*>(bytes.data()),
                                              unsigned(bytes.size()), base)
                : loader.LoadASCIIFromString(&model, &err, &warn, text.data(), unsigned(text.size()), base);
  } catch (const std::exception& e) {
    throw Error(src.name, "glTF parse error: " + one_line(e.what()));
  }
  if (!ok || !err.empty()) {
    std::string what = one_line(err);
    if (what.empty()) what = "cannot parse glTF";
    throw Error(src.name, what);
  }
  // tinygltf accepts any version string; texforge reads 2.x only.
  if (model.asset.version.rfind("2.", 0) != 0) {
    throw Error(src.name, "unsupported glTF version '" + printable(model.asset.version) + "' (expected 2.0)");
  }
  for (const std::string& ext : model.extensionsRequired) check_required_extension(ext, src);
  decode_compressed(model, fallbacks, src.name, bytes.size());
  warn_dropped(model, src, report);
  (void)warn;  // tinygltf's warnings are about images it could not load: we report our own
  return Reader(model, src, report, bytes.size()).run();
}

// ---------------------------------------------------------------------------------------------
// Writing

namespace {

using nlohmann::json;


constexpr uint32_t kNone = std::numeric_limits<uint32_t>::max();
constexpr double kCreaseDegrees = 60.0;  // dihedral angle above which computed normals split

// The binary buffer being assembled, with 4-byte alignment of every view.
struct BinBuilder {
  std::vector<uint8_t> data;
  json views = json::array();

  int add(const void* bytes, size_t size, int target, size_t stride = 0) {
    while (data.size() % 4) data.push_back(0);
    json v = {{"buffer", 0}, {"byteOffset", data.size()}, {"byteLength", size}};
    if (target) v["target"] = target;
    if (stride) v["byteStride"] = stride;
    const auto* p = static_cast<const uint8_t*>(bytes);
    data.insert(data.end(), p, p + size);
    views.push_back(v);
    return int(views.size() - 1);
  }
};

std::string sniff_mime(const std::vector<uint8_t>& d) {
  if (d.size() >= 8 && std::memcmp(d.data(), "\x89PNG\r\n\x1a\n", 8) == 0) return "image/png";
  if (d.size() >= 3 && d[0] == 0xFF && d[1] == 0xD8 && d[2] == 0xFF) return "image/jpeg";
  return {};
}

uint64_t fnv1a(const std::vector<uint8_t>& d) {
  uint64_t h = 1469598103934665603ull;
  for (uint8_t b : d) h = (h ^ b) * 1099511628211ull;
  return h;
}

Vec3f unit(Vec3f v, bool& fixed) {
  const float l2 = v.x * v.x + v.y * v.y + v.z * v.z;
  if (std::abs(l2 - 1.f) <= 1e-4f) return v;
  fixed = true;
  if (!(l2 > 0.f) || !std::isfinite(l2)) return {0.f, 0.f, 1.f};
  const float l = std::sqrt(l2);
  return {v.x / l, v.y / l, v.z / l};
}

// True when two vertices share a position: a reader that welds by position (ours included)
// would merge them, so the writer then records vertex ids.
bool has_coincident_vertices(const Mesh& m) {
  ExactWelder<Vec3f> welder(m.positions.size());
  bool inserted = false;
  for (const Vec3f& p : m.positions) {
    welder.insert(p, inserted);
    if (!inserted) return true;
  }
  return false;
}

}  // namespace

void write_gltf(const Mesh& m, const std::string& path, std::ostream& out, bool binary, const WriteOptions& o, WriteReport& r) {
  // Without normals three.js (and others) flat-shade: write smooth ones, split at creases.
  const CornerAttribute<Vec3f> computed_normals = m.normal.empty() ? crease_normals(m, kCreaseDegrees) : CornerAttribute<Vec3f>{};
  const CornerAttribute<Vec3f>& normals = m.normal.empty() ? computed_normals : m.normal;
  const bool has_uv = !m.uv.empty(), has_n = !normals.empty(), has_t = !m.tangent.empty(), has_c = !m.colors.empty();
  const bool external = !binary && !o.embed_textures;

  // 1. De-index corners into unique glTF vertices.
  KeyIndex<CornerKey, WordKeyHash> unique;
  unique.reserve(m.positions.size() + m.positions.size() / 4);
  std::vector<uint32_t> corner_vertex(m.triangles.size() * 3);
  for (size_t f = 0; f < m.triangles.size(); ++f)
    for (int c = 0; c < 3; ++c) {
      const CornerKey k{{m.triangles[f][c], has_uv ? m.uv.index[f][c] : kNone, has_n ? normals.index[f][c] : kNone,
                         has_t ? m.tangent.index[f][c] : kNone}};
      bool added;
      corner_vertex[f * 3 + size_t(c)] = unique.insert(k, added);
    }
  const std::vector<CornerKey>& vertices = unique.keys;
  const size_t nv = vertices.size();
  if (m.triangles.empty() && !m.positions.empty()) {
    r.warnings.push_back(path + ": no triangles; glTF writer stores triangles only, " + std::to_string(m.positions.size()) + " vertices dropped");
  }

  BinBuilder bin;
  json accessors = json::array();
  auto add_accessor = [&](int view, int ctype, size_t count, const char* type, size_t offset = 0) {
    json a = {{"bufferView", view}, {"componentType", ctype}, {"count", count}, {"type", type}};
    if (offset) a["byteOffset"] = offset;
    accessors.push_back(a);
    return int(accessors.size() - 1);
  };

  // 2. Vertex attributes.
  json attributes = json::object();
  if (nv > 0) {
    std::vector<float> buf(nv * 4);
    Vec3f lo{INFINITY, INFINITY, INFINITY}, hi{-INFINITY, -INFINITY, -INFINITY};
    for (size_t v = 0; v < nv; ++v) {
      const Vec3f p = m.positions[vertices[v].i[0]];
      for (int k = 0; k < 3; ++k) {
        buf[v * 3 + size_t(k)] = p[k];
        lo[k] = std::min(lo[k], p[k]);
        hi[k] = std::max(hi[k], p[k]);
      }
    }
    int a = add_accessor(bin.add(buf.data(), nv * 12, 34962), 5126, nv, "VEC3");
    accessors[size_t(a)]["min"] = {lo.x, lo.y, lo.z};
    accessors[size_t(a)]["max"] = {hi.x, hi.y, hi.z};
    attributes["POSITION"] = a;
    if (has_coincident_vertices(m)) {
      std::vector<uint16_t> ids(2 * nv);
      for (size_t v = 0; v < nv; ++v) {
        ids[2 * v] = uint16_t(vertices[v].i[0] & 0xffffu);
        ids[2 * v + 1] = uint16_t(vertices[v].i[0] >> 16);
      }
      attributes[kVertexIdAttribute] = add_accessor(bin.add(ids.data(), nv * 4, 34962), 5123, nv, "VEC2");
    }
    bool fixed = false;
    if (has_n) {
      for (size_t v = 0; v < nv; ++v) {
        const Vec3f n = unit(normals.values[vertices[v].i[2]], fixed);
        buf[v * 3] = n.x; buf[v * 3 + 1] = n.y; buf[v * 3 + 2] = n.z;
      }
      attributes["NORMAL"] = add_accessor(bin.add(buf.data(), nv * 12, 34962), 5126, nv, "VEC3");
    }
    if (has_t) {
      for (size_t v = 0; v < nv; ++v) {
        const Vec4f t = m.tangent.values[vertices[v].i[3]];
        const Vec3f d = unit({t.x, t.y, t.z}, fixed);
        if (t.w != 1.f && t.w != -1.f) fixed = true;
        buf[v * 4] = d.x; buf[v * 4 + 1] = d.y; buf[v * 4 + 2] = d.z; buf[v * 4 + 3] = t.w < 0 ? -1.f : 1.f;
      }
      attributes["TANGENT"] = add_accessor(bin.add(buf.data(), nv * 16, 34962), 5126, nv, "VEC4");
    }
    if (fixed) r.warnings.push_back(path + ": non-unit normals/tangents normalized (glTF requires unit length)");
    if (has_uv) {
      for (size_t v = 0; v < nv; ++v) {
        const Vec2f t = m.uv.values[vertices[v].i[1]];
        buf[v * 2] = t.x; buf[v * 2 + 1] = 1.f - t.y;
      }
      attributes["TEXCOORD_0"] = add_accessor(bin.add(buf.data(), nv * 8, 34962), 5126, nv, "VEC2");
    }
    if (has_c) {
      for (size_t v = 0; v < nv; ++v) {
        const Vec4f c = m.colors[vertices[v].i[0]];
        for (int k = 0; k < 4; ++k) {
          const float x = std::clamp(c[k], 0.f, 1.f);
          buf[v * 4 + size_t(k)] = k < 3 ? srgb_to_linear(x) : x;  // glTF COLOR_0 is linear
        }
      }
      attributes["COLOR_0"] = add_accessor(bin.add(buf.data(), nv * 16, 34962), 5126, nv, "VEC4");
    }
  }

  // 3. One primitive per segment, indices in one element-array view.
  const bool seg = !m.face_segment.empty() && !m.segments.empty();
  const size_t groups = seg ? m.segments.size() : 1;
  std::vector<std::vector<uint32_t>> group_idx(groups);
  for (size_t f = 0; f < m.triangles.size(); ++f) {
    const size_t g = seg ? size_t(m.face_segment[f]) : 0;
    for (int c = 0; c < 3; ++c) group_idx[g].push_back(corner_vertex[f * 3 + size_t(c)]);
  }
  const bool small = nv < 65535;
  std::vector<uint8_t> index_bytes;
  std::vector<std::pair<size_t, size_t>> group_range(groups);  // byte offset, count
  for (size_t g = 0; g < groups; ++g) {
    while (index_bytes.size() % 4) index_bytes.push_back(0);
    group_range[g] = {index_bytes.size(), group_idx[g].size()};
    for (uint32_t i : group_idx[g]) {
      if (small) { const uint16_t s = uint16_t(i); index_bytes.insert(index_bytes.end(), reinterpret_cast<const uint8_t*>(&s), reinterpret_cast<const uint8_t*>(&s) + 2); }
      else index_bytes.insert(index_bytes.end(), reinterpret_cast<const uint8_t*>(&i), reinterpret_cast<const uint8_t*>(&i) + 4);
    }
  }
  json primitives = json::array();
  if (!m.triangles.empty()) {
    const int iview = bin.add(index_bytes.data(), index_bytes.size(), 34963);
    for (size_t g = 0; g < groups; ++g) {
      if (group_range[g].second == 0) continue;
      json p = {{"attributes", attributes}, {"mode", 4}};
      p["indices"] = add_accessor(iview, small ? 5123 : 5125, group_range[g].second, "SCALAR", group_range[g].first);
      const int32_t mat = seg ? m.segments[g].material : (m.materials.empty() ? -1 : 0);
      if (mat >= 0 && size_t(mat) < m.materials.size()) p["material"] = mat;
      if (seg && !m.segments[g].name.empty()) p["extras"] = {{"name", m.segments[g].name}};  // glTF primitives have no name
      primitives.push_back(p);
    }
  }

  // Data URIs are written after the JSON is serialized: placeholders now, bytes later.
  std::vector<std::pair<std::string, std::shared_ptr<std::vector<uint8_t>>>> blobs;
  auto blob = [&](std::string prefix, const std::vector<uint8_t>& bytes) {
    blobs.emplace_back(std::move(prefix), std::make_shared<std::vector<uint8_t>>(bytes));
    return "texforge-blob:" + std::to_string(blobs.size() - 1);
  };

  // 4. Textures (only those materials use), then materials. An image is embedded once however
  // many textures use it (same file on disk, or the same bytes); a glTF texture is an (image,
  // sampler) pair, also written once; KHR_texture_transform goes on each texture reference.
  json images = json::array(), textures = json::array(), samplers = json::array(), materials = json::array();
  std::vector<int> texture_slot(m.textures.size(), -2);  // -2 not yet tried, -1 unavailable
  std::map<std::string, int> image_by_path;
  std::multimap<uint64_t, std::pair<int, std::shared_ptr<const std::vector<uint8_t>>>> image_by_hash;  // bytes hash -> image
  std::map<std::pair<int, int>, int> gltf_texture;  // (image, sampler or -1) -> texture
  std::vector<Sampler> sampler_values;
  auto image = [&](int32_t t) -> int {
    const Texture& tex = m.textures[size_t(t)];
    if (tex.data.empty() && !tex.path.empty())
      if (auto it = image_by_path.find(tex.path); it != image_by_path.end()) return it->second;
    std::vector<uint8_t> bytes = tex.data;
    const std::string name = tex.path.empty() ? tex.uri : tex.path;
    if (bytes.empty() && !tex.path.empty()) {
      try {
        const std::vector<char> file = read_file(tex.path);
        bytes.assign(file.begin(), file.end());
      } catch (const Error&) {
        r.warnings.push_back(path + ": texture file " + tex.path + " not found; texture dropped");
        return image_by_path[tex.path] = -1;
      }
    }
    if (bytes.empty()) {
      r.warnings.push_back(path + ": texture " + std::to_string(t) + " has no image data; dropped");
      return -1;
    }
    const uint64_t h = fnv1a(bytes);
    for (auto [it, end] = image_by_hash.equal_range(h); it != end; ++it)
      if (*it->second.second == bytes) {
        if (tex.data.empty() && !tex.path.empty()) image_by_path[tex.path] = it->second.first;
        return it->second.first;
      }
    auto original = std::make_shared<const std::vector<uint8_t>>(bytes);
    std::string mime = sniff_mime(bytes);
    if (mime.empty()) {  // glTF core holds PNG and JPEG only: re-encode anything else as PNG
      try {
        bytes = encode_image(decode_image(bytes, name), "png");
        mime = "image/png";
      } catch (const Error& e) {
        r.warnings.push_back(path + ": texture " + printable(name) + " is not PNG or JPEG and cannot be converted; dropped");
        if (tex.data.empty() && !tex.path.empty()) image_by_path[tex.path] = -1;
        return -1;
      }
    }
    json im;
    const int index = int(images.size());
    if (binary) {
      im = {{"bufferView", bin.add(bytes.data(), bytes.size(), 0)}, {"mimeType", mime}};
    } else if (external) {
      const std::string file = fs::path(path).stem().string() + "_tex" + std::to_string(index) + (mime == "image/png" ? ".png" : ".jpg");
      const std::string full = (fs::path(path).parent_path() / file).string();
      write_file_atomic(full, bytes.data(), bytes.size());
      r.files_written.push_back(full);
      im = {{"uri", file}};
    } else {
      im = {{"uri", blob("data:" + mime + ";base64,", bytes)}};
    }
    images.push_back(im);
    image_by_hash.emplace(h, std::make_pair(index, original));
    if (tex.data.empty() && !tex.path.empty()) image_by_path[tex.path] = index;
    return index;
  };
  auto texture = [&](int32_t t) -> int {
    if (t < 0 || size_t(t) >= m.textures.size()) return -1;
    if (texture_slot[size_t(t)] != -2) return texture_slot[size_t(t)];
    const int im = image(t);
    if (im < 0) return texture_slot[size_t(t)] = -1;
    const Sampler& sm = m.textures[size_t(t)].sampler;
    int sampler = -1;
    if (!sm.is_default()) {
      sampler = int(std::find(sampler_values.begin(), sampler_values.end(), sm) - sampler_values.begin());
      if (size_t(sampler) == sampler_values.size()) {
        sampler_values.push_back(sm);
        json js = {{"wrapS", sm.wrap_s}, {"wrapT", sm.wrap_t}};
        if (sm.mag_filter) js["magFilter"] = sm.mag_filter;
        if (sm.min_filter) js["minFilter"] = sm.min_filter;
        samplers.push_back(js);
      }
    }
    auto [it, added] = gltf_texture.try_emplace({im, sampler}, int(textures.size()));
    if (added) {
      json jt = {{"source", im}};
      if (sampler >= 0) jt["sampler"] = sampler;
      textures.push_back(jt);
    }
    return texture_slot[size_t(t)] = it->second;
  };
  std::set<std::string> extensions_used;
  // A textureInfo (with KHR_texture_transform when the texture has one), or null.
  auto texture_info = [&](int32_t t) -> json {
    const int index = texture(t);
    if (index < 0) return nullptr;
    json info = {{"index", index}};
    const TextureTransform& tt = m.textures[size_t(t)].transform;
    if (!tt.is_identity()) {
      json e = json::object();
      if (tt.offset.x != 0.f || tt.offset.y != 0.f) e["offset"] = {tt.offset.x, tt.offset.y};
      if (tt.rotation != 0.f) e["rotation"] = tt.rotation;
      if (tt.scale.x != 1.f || tt.scale.y != 1.f) e["scale"] = {tt.scale.x, tt.scale.y};
      if (tt.tex_coord >= 0) e["texCoord"] = tt.tex_coord;
      info["extensions"] = {{"KHR_texture_transform", e}};
      extensions_used.insert("KHR_texture_transform");
    }
    return info;
  };
  auto clamp01 = [](float x) { return std::isfinite(x) ? std::clamp(x, 0.f, 1.f) : 0.f; };
  bool bump_dropped = false;
  for (const Material& mat : m.materials) {
    json pbr = {{"baseColorFactor", {clamp01(mat.base_color.x), clamp01(mat.base_color.y), clamp01(mat.base_color.z), clamp01(mat.base_color.w)}},
                {"metallicFactor", clamp01(mat.metallic)}, {"roughnessFactor", clamp01(mat.roughness)}};
    json jm = json::object();
    if (!mat.name.empty()) jm["name"] = mat.name;
    if (json t = texture_info(mat.base_color_texture); !t.is_null()) pbr["baseColorTexture"] = t;
    if (json t = texture_info(mat.metallic_roughness_texture); !t.is_null()) pbr["metallicRoughnessTexture"] = t;
    if (json t = texture_info(mat.normal_texture); !t.is_null()) {
      if (mat.normal_scale != 1.f && std::isfinite(mat.normal_scale)) t["scale"] = mat.normal_scale;
      jm["normalTexture"] = t;
    }
    if (json t = texture_info(mat.occlusion_texture); !t.is_null()) {
      if (mat.occlusion_strength != 1.f) t["strength"] = clamp01(mat.occlusion_strength);
      jm["occlusionTexture"] = t;
    }
    if (json t = texture_info(mat.emissive_texture); !t.is_null()) jm["emissiveTexture"] = t;
    // emissiveFactor holds at most 1 per channel; more goes into the strength.
    Vec3f e{std::max(0.f, mat.emissive.x), std::max(0.f, mat.emissive.y), std::max(0.f, mat.emissive.z)};
    float strength = std::isfinite(mat.emissive_strength) ? std::max(0.f, mat.emissive_strength) : 1.f;
    if (const float peak = std::max({e.x, e.y, e.z}); peak > 1.f && std::isfinite(peak)) {
      e = {e.x / peak, e.y / peak, e.z / peak};
      strength *= peak;
    }
    if (!(std::isfinite(e.x) && std::isfinite(e.y) && std::isfinite(e.z))) e = {0.f, 0.f, 0.f};
    const bool emits = e.x > 0.f || e.y > 0.f || e.z > 0.f;
    if (emits) jm["emissiveFactor"] = {e.x, e.y, e.z};
    if (emits && strength != 1.f) {
      jm["extensions"]["KHR_materials_emissive_strength"] = {{"emissiveStrength", strength}};
      extensions_used.insert("KHR_materials_emissive_strength");
    }
    if (mat.alpha_mode == AlphaMode::mask) {
      jm["alphaMode"] = "MASK";
      if (mat.alpha_cutoff != 0.5f) jm["alphaCutoff"] = std::isfinite(mat.alpha_cutoff) ? std::max(0.f, mat.alpha_cutoff) : 0.5f;
    } else if (mat.alpha_mode == AlphaMode::blend) {
      jm["alphaMode"] = "BLEND";
    }
    if (mat.double_sided) jm["doubleSided"] = true;
    if (mat.unlit) {
      jm["extensions"]["KHR_materials_unlit"] = json::object();
      extensions_used.insert("KHR_materials_unlit");
    }
    if (mat.bump_texture >= 0) bump_dropped = true;
    jm["pbrMetallicRoughness"] = pbr;
    materials.push_back(jm);
  }
  if (bump_dropped) r.warnings.push_back(path + ": glTF has no bump (height) map slot; bump textures dropped");
  if (!m.face_chart.empty()) r.warnings.push_back(path + ": glTF cannot store chart ids; dropped");

  // 5. The document.
  json doc = {{"asset", {{"version", "2.0"}, {"generator", "texforge"}}}, {"scene", 0}};
  if (!primitives.empty()) {
    doc["scenes"] = {{{"nodes", {0}}}};
    doc["nodes"] = {{{"mesh", 0}}};
    doc["meshes"] = {{{"primitives", primitives}}};
  } else {
    doc["scenes"] = json::array({json::object()});
  }
  if (!accessors.empty()) doc["accessors"] = accessors;
  if (!materials.empty()) doc["materials"] = materials;
  if (!textures.empty()) {
    doc["textures"] = textures;
    doc["images"] = images;
  }
  if (!samplers.empty()) doc["samplers"] = samplers;
  if (!extensions_used.empty()) doc["extensionsUsed"] = json(std::vector<std::string>(extensions_used.begin(), extensions_used.end()));
  while (bin.data.size() % 4) bin.data.push_back(0);
  if (!bin.data.empty()) {
    doc["bufferViews"] = bin.views;
    json buffer = {{"byteLength", bin.data.size()}};
    if (external) {
      const std::string file = fs::path(path).stem().string() + ".bin";
      const std::string full = (fs::path(path).parent_path() / file).string();
      write_file_atomic(full, bin.data.data(), bin.data.size());
      r.files_written.push_back(full);
      buffer["uri"] = file;
    } else if (!binary) {
      buffer["uri"] = blob("data:application/octet-stream;base64,", bin.data);
    }
    doc["buffers"] = json::array({buffer});  // not {buffer}: compilers disagree whether that is a copy or an array
  }

  // Names reach here as UTF-8 (readers convert Latin-1); anything still invalid is replaced, not thrown.
  std::string text = doc.dump(binary ? -1 : 1, ' ', false, json::error_handler_t::replace);
  if (!binary) {
    // Splice the data URIs in at the placeholders (nlohmann would escape-scan megabytes of base64).
    std::vector<std::pair<size_t, size_t>> marks;  // position in text, blob index (JSON keys are sorted)
    for (size_t i = 0; i < blobs.size(); ++i) marks.emplace_back(text.find("\"texforge-blob:" + std::to_string(i) + "\""), i);
    std::sort(marks.begin(), marks.end());
    size_t at = 0;
    for (const auto& [p, i] : marks) {
      const size_t mark_size = std::string("\"texforge-blob:" + std::to_string(i) + "\"").size();
      out.write(text.data() + at, std::streamsize(p - at));
      out << '"' << blobs[i].first;
      const std::string b64 = encode_base64({reinterpret_cast<const char*>(blobs[i].second->data()), blobs[i].second->size()});
      out.write(b64.data(), std::streamsize(b64.size()));
      out << '"';
      at = p + mark_size;
    }
    out.write(text.data() + at, std::streamsize(text.size() - at));
    out << '\n';
    return;
  }
  while (text.size() % 4) text += ' ';
  const bool has_bin = !bin.data.empty();
  const uint64_t total = 12 + 8 + text.size() + (has_bin ? 8 + bin.data.size() : 0);
  if (total > std::numeric_limits<uint32_t>::max()) throw Error(path, "GLB would exceed 4 GiB");
  auto put32 = [&](uint32_t v) { out.write(reinterpret_cast<const char*>(&v), 4); };
  out.write("glTF", 4);
  put32(2);
  put32(uint32_t(total));
  put32(uint32_t(text.size()));
  put32(0x4E4F534Au);
  out.write(text.data(), std::streamsize(text.size()));
  if (has_bin) {
    put32(uint32_t(bin.data.size()));
    put32(0x004E4942u);
    out.write(reinterpret_cast<const char*>(bin.data.data()), std::streamsize(bin.data.size()));
  }
}

}  // namespace texforge::io::detail
