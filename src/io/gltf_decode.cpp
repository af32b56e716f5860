// Compressed glTF geometry (see gltf_decode.hpp): the only io file that includes meshoptimizer's
// decoder and Draco.
#include "io/gltf_decode.hpp"

#include <draco/compression/decode.h>
#include <meshoptimizer.h>
#include <tiny_gltf.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <nlohmann/json.hpp>

#include "core/error.hpp"

namespace texforge::io::detail {
namespace {

using json = nlohmann::json;

// Decoded bytes allowed per input byte: meshopt's codecs compress all-zero data about 64:1 (the
// vertex codec's 2-bit group headers), Draco a constant attribute further, but 256:1 plus 64 MiB
// holds every real asset.
uint64_t decode_budget(size_t input_bytes) { return uint64_t(input_bytes) * 256 + (uint64_t(64) << 20); }

// A non-negative integer property of an extension object, or `fallback` when absent; throws when
// present but not a non-negative integer below 2^53.
uint64_t uint_property(const tinygltf::Value& o, const char* key, uint64_t fallback, bool required, const std::string& name,
                       const std::string& what) {
  if (!o.Has(key)) {
    if (required) throw Error(name, what + ": '" + key + "' is missing");
    return fallback;
  }
  const tinygltf::Value& v = o.Get(key);
  const double d = v.IsNumber() ? v.GetNumberAsDouble() : -1.0;
  if (!(d >= 0 && d < 9007199254740992.0) || d != std::floor(d)) throw Error(name, what + ": '" + key + "' is not a non-negative integer");
  return uint64_t(d);
}

std::string string_property(const tinygltf::Value& o, const char* key, const std::string& fallback) {
  if (!o.Has(key) || !o.Get(key).IsString()) return fallback;
  return o.Get(key).Get<std::string>();
}

// The bytes [offset, offset + length) of buffer `buffer`, or an Error.
const uint8_t* buffer_range(const tinygltf::Model& model, uint64_t buffer, uint64_t offset, uint64_t length, const std::string& name,
                            const std::string& what) {
  if (buffer >= model.buffers.size()) throw Error(name, what + ": buffer " + std::to_string(buffer) + " does not exist");
  const auto& data = model.buffers[size_t(buffer)].data;
  if (offset > data.size() || length > data.size() - offset) {
    throw Error(name, what + ": bytes " + std::to_string(offset) + ".." + std::to_string(offset + length) + " are outside buffer " +
                          std::to_string(buffer) + " of " + std::to_string(data.size()) + " bytes");
  }
  return data.data() + offset;
}

void decode_meshopt_view(tinygltf::Model& model, size_t view, const tinygltf::Value& ext, const std::string& name, uint64_t& budget) {
  const std::string what = "buffer view " + std::to_string(view) + " (EXT_meshopt_compression)";
  if (!ext.IsObject()) throw Error(name, what + ": the extension is not an object");
  const uint64_t buffer = uint_property(ext, "buffer", 0, true, name, what);
  const uint64_t offset = uint_property(ext, "byteOffset", 0, false, name, what);
  const uint64_t length = uint_property(ext, "byteLength", 0, true, name, what);
  const uint64_t stride = uint_property(ext, "byteStride", 0, true, name, what);
  const uint64_t count = uint_property(ext, "count", 0, true, name, what);
  const std::string mode = string_property(ext, "mode", "");
  const std::string filter = string_property(ext, "filter", "NONE");
  // The decoders' own preconditions (asserts in meshoptimizer), checked so hostile values are errors.
  if (mode == "ATTRIBUTES") {
    if (stride == 0 || stride % 4 || stride > 256) throw Error(name, what + ": byteStride " + std::to_string(stride) + " must be 4..256, a multiple of 4");
  } else if (mode == "TRIANGLES" || mode == "INDICES") {
    if (stride != 2 && stride != 4) throw Error(name, what + ": index byteStride " + std::to_string(stride) + " must be 2 or 4");
    if (mode == "TRIANGLES" && count % 3) throw Error(name, what + ": TRIANGLES count " + std::to_string(count) + " is not a multiple of 3");
    if (filter != "NONE") throw Error(name, what + ": filter " + filter + " on indices");
  } else {
    throw Error(name, what + ": unknown mode '" + mode + "' (expected ATTRIBUTES, TRIANGLES or INDICES)");
  }
  if (filter == "OCTAHEDRAL" && stride != 4 && stride != 8) throw Error(name, what + ": OCTAHEDRAL filter needs byteStride 4 or 8");
  if (filter == "QUATERNION" && stride != 8) throw Error(name, what + ": QUATERNION filter needs byteStride 8");
  if (filter != "NONE" && filter != "OCTAHEDRAL" && filter != "QUATERNION" && filter != "EXPONENTIAL") {
    throw Error(name, what + ": unknown filter '" + filter + "'");
  }
  if (count > budget / std::max<uint64_t>(stride, 1)) throw Error(name, what + ": " + std::to_string(count) + " elements are more than the file can hold");
  const uint64_t bytes = count * stride;
  budget -= bytes;

  tinygltf::BufferView& bv = model.bufferViews[view];
  if (bv.byteLength < bytes) {
    throw Error(name, what + ": decodes to " + std::to_string(bytes) + " bytes, more than the view's byteLength " + std::to_string(bv.byteLength));
  }
  if (bv.buffer < 0) throw Error(name, what + ": the view has no buffer");
  buffer_range(model, uint64_t(bv.buffer), bv.byteOffset, bytes, name, what + " (decoded)");
  const uint8_t* src = buffer_range(model, buffer, offset, length, name, what);
  std::vector<uint8_t> out(static_cast<size_t>(bytes));
  int rc = 0;
  if (mode == "ATTRIBUTES") rc = meshopt_decodeVertexBuffer(out.data(), size_t(count), size_t(stride), src, size_t(length));
  else if (mode == "TRIANGLES") rc = meshopt_decodeIndexBuffer(out.data(), size_t(count), size_t(stride), src, size_t(length));
  else rc = meshopt_decodeIndexSequence(out.data(), size_t(count), size_t(stride), src, size_t(length));
  if (rc != 0) throw Error(name, what + ": the compressed stream is corrupt or truncated (meshoptimizer error " + std::to_string(rc) + ")");
  if (filter == "OCTAHEDRAL") meshopt_decodeFilterOct(out.data(), size_t(count), size_t(stride));
  else if (filter == "QUATERNION") meshopt_decodeFilterQuat(out.data(), size_t(count), size_t(stride));
  else if (filter == "EXPONENTIAL") meshopt_decodeFilterExp(out.data(), size_t(count), size_t(stride));
  if (bytes) std::memcpy(model.buffers[size_t(bv.buffer)].data.data() + bv.byteOffset, out.data(), out.size());
}

int accessor_type(int components) {
  switch (components) {
    case 1: return TINYGLTF_TYPE_SCALAR;
    case 2: return TINYGLTF_TYPE_VEC2;
    case 3: return TINYGLTF_TYPE_VEC3;
    default: return TINYGLTF_TYPE_VEC4;
  }
}

// Appends `data` as a new buffer view of buffer `buffer` and an accessor over it (a copy of
// `like` retyped); returns the accessor's index.
int add_accessor(tinygltf::Model& model, int buffer, const std::vector<uint8_t>& data, tinygltf::Accessor like, int component_type,
                 int type, size_t count) {
  auto& b = model.buffers[size_t(buffer)].data;
  while (b.size() % 4) b.push_back(0);
  tinygltf::BufferView bv;
  bv.buffer = buffer;
  bv.byteOffset = b.size();
  bv.byteLength = data.size();
  b.insert(b.end(), data.begin(), data.end());
  model.bufferViews.push_back(bv);
  like.bufferView = int(model.bufferViews.size() - 1);
  like.byteOffset = 0;
  like.componentType = component_type;
  like.normalized = false;
  like.type = type;
  like.count = count;
  like.sparse = decltype(like.sparse){};
  like.minValues.clear();
  like.maxValues.clear();
  model.accessors.push_back(like);
  return int(model.accessors.size() - 1);
}

void decode_draco_primitive(tinygltf::Model& model, tinygltf::Primitive& prim, const tinygltf::Value& ext, const std::string& what,
                            const std::string& name, uint64_t& budget) {
  if (!ext.IsObject()) throw Error(name, what + ": the extension is not an object");
  const uint64_t view = uint_property(ext, "bufferView", 0, true, name, what);
  if (view >= model.bufferViews.size()) throw Error(name, what + ": buffer view " + std::to_string(view) + " does not exist");
  const tinygltf::BufferView& bv = model.bufferViews[size_t(view)];
  if (bv.buffer < 0) throw Error(name, what + ": buffer view " + std::to_string(view) + " has no buffer");
  const uint8_t* bytes = buffer_range(model, uint64_t(bv.buffer), bv.byteOffset, bv.byteLength, name, what);
  if (!ext.Has("attributes") || !ext.Get("attributes").IsObject()) throw Error(name, what + ": 'attributes' is missing");
  const tinygltf::Value& attrs = ext.Get("attributes");

  draco::DecoderBuffer buf;
  buf.Init(reinterpret_cast<const char*>(bytes), size_t(bv.byteLength));
  draco::Decoder decoder;
  auto decoded = decoder.DecodeMeshFromBuffer(&buf);
  if (!decoded.ok()) throw Error(name, what + ": the Draco data does not decode (" + decoded.status().error_msg_string() + ")");
  const std::unique_ptr<draco::Mesh> mesh = std::move(decoded).value();
  if (!mesh) throw Error(name, what + ": the Draco data does not decode");
  const size_t points = mesh->num_points();
  const size_t faces = mesh->num_faces();
  if (points == 0 || faces == 0) throw Error(name, what + ": the Draco mesh is empty");

  const int buffer = int(model.buffers.size());
  model.buffers.emplace_back();
  for (const std::string& key : attrs.Keys()) {
    const std::string label = what + " attribute " + key;
    const uint64_t id = uint_property(attrs, key.c_str(), 0, true, name, what);
    const auto it = prim.attributes.find(key);
    if (it == prim.attributes.end()) throw Error(name, label + ": not an attribute of the primitive");
    if (it->second < 0 || size_t(it->second) >= model.accessors.size()) throw Error(name, label + ": accessor " + std::to_string(it->second) + " does not exist");
    const draco::PointAttribute* a = id <= std::numeric_limits<uint32_t>::max() ? mesh->GetAttributeByUniqueId(uint32_t(id)) : nullptr;
    if (!a) throw Error(name, label + ": Draco attribute " + std::to_string(id) + " does not exist");
    const tinygltf::Accessor& like = model.accessors[size_t(it->second)];
    const int comps = a->num_components();
    if (comps < 1 || comps > 4 || comps != tinygltf::GetNumComponentsInType(uint32_t(like.type))) {
      throw Error(name, label + ": Draco attribute has " + std::to_string(comps) + " components, accessor " + std::to_string(it->second) +
                            " has " + std::to_string(tinygltf::GetNumComponentsInType(uint32_t(like.type))));
    }
    const uint64_t n = uint64_t(points) * uint64_t(comps) * 4;
    if (n > budget) throw Error(name, label + ": decodes to more than the file can hold");
    budget -= n;
    std::vector<uint8_t> data(static_cast<size_t>(n));
    float v[4];
    for (size_t p = 0; p < points; ++p) {
      if (!a->ConvertValue<float>(a->mapped_index(draco::PointIndex(uint32_t(p))), int8_t(comps), v)) {
        throw Error(name, label + ": Draco value " + std::to_string(p) + " cannot be converted");
      }
      std::memcpy(data.data() + p * size_t(comps) * 4, v, size_t(comps) * 4);
    }
    it->second = add_accessor(model, buffer, data, like, TINYGLTF_COMPONENT_TYPE_FLOAT, accessor_type(comps), points);
  }
  const uint64_t n = uint64_t(faces) * 12;
  if (n > budget) throw Error(name, what + ": Draco indices decode to more than the file can hold");
  budget -= n;
  std::vector<uint8_t> data(static_cast<size_t>(n));
  for (size_t f = 0; f < faces; ++f) {
    const auto& face = mesh->face(draco::FaceIndex(uint32_t(f)));
    for (int c = 0; c < 3; ++c) {
      const uint32_t i = face[size_t(c)].value();
      std::memcpy(data.data() + (f * 3 + size_t(c)) * 4, &i, 4);
    }
  }
  tinygltf::Accessor like;
  if (prim.indices >= 0 && size_t(prim.indices) < model.accessors.size()) like = model.accessors[size_t(prim.indices)];
  prim.indices = add_accessor(model, buffer, data, like, TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, TINYGLTF_TYPE_SCALAR, faces * 3);
  prim.mode = TINYGLTF_MODE_TRIANGLES;
}

}  // namespace

std::string rewrite_fallback_buffers(std::string_view text, const std::string& memory_prefix, size_t first_memory,
                                     std::vector<FallbackBuffer>& fallbacks) {
  const bool meshopt = text.find("EXT_meshopt_compression") != std::string_view::npos;
  const bool draco = text.find("KHR_draco_mesh_compression") != std::string_view::npos;
  if (!meshopt && !draco) return {};
  json j = json::parse(text, nullptr, false);
  if (j.is_discarded() || !j.is_object()) return {};
  bool changed = false;
  // tinygltf requires a bufferView on every indices accessor; a Draco primitive's has none.
  // decode_compressed gives every Draco primitive new indices, so the old ones are dropped here.
  if (draco && j.contains("meshes") && j["meshes"].is_array())
    for (json& m : j["meshes"])
      if (m.is_object() && m.contains("primitives") && m["primitives"].is_array())
        for (json& p : m["primitives"])
          if (p.is_object() && p.contains("indices") && p.contains("extensions") && p["extensions"].is_object() &&
              p["extensions"].contains("KHR_draco_mesh_compression")) {
            p.erase("indices");
            changed = true;
          }
  if (!j.contains("buffers") || !j["buffers"].is_array()) return changed ? j.dump() : std::string();
  json& buffers = j["buffers"];
  for (size_t i = 0; i < buffers.size(); ++i) {
    json& b = buffers[i];
    if (!b.is_object() || b.contains("uri")) continue;
    const json* ext = nullptr;
    if (b.contains("extensions") && b["extensions"].is_object() && b["extensions"].contains("EXT_meshopt_compression"))
      ext = &b["extensions"]["EXT_meshopt_compression"];
    if (!ext || !ext->is_object() || !ext->contains("fallback") || !(*ext)["fallback"].is_boolean() || !(*ext)["fallback"].get<bool>()) continue;
    if (!b.contains("byteLength") || !b["byteLength"].is_number_unsigned()) continue;  // tinygltf reports it
    fallbacks.push_back({int(i), b["byteLength"].get<uint64_t>()});
    b["uri"] = memory_prefix + std::to_string(first_memory + fallbacks.size() - 1);
    b["byteLength"] = 1;
    changed = true;
  }
  if (!changed) return {};
  return j.dump();
}

void decode_compressed(tinygltf::Model& model, const std::vector<FallbackBuffer>& fallbacks, const std::string& name, size_t input_bytes) {
  uint64_t budget = decode_budget(input_bytes);
  for (const FallbackBuffer& f : fallbacks) {
    if (f.index < 0 || size_t(f.index) >= model.buffers.size()) continue;
    if (f.byte_length > budget) {
      throw Error(name, "buffer " + std::to_string(f.index) + " (EXT_meshopt_compression fallback): byteLength " +
                            std::to_string(f.byte_length) + " is more than the file can decode to");
    }
    model.buffers[size_t(f.index)].data.assign(size_t(f.byte_length), 0);
  }
  for (size_t v = 0; v < model.bufferViews.size(); ++v) {
    const auto it = model.bufferViews[v].extensions.find("EXT_meshopt_compression");
    if (it != model.bufferViews[v].extensions.end()) decode_meshopt_view(model, v, it->second, name, budget);
  }
  for (size_t m = 0; m < model.meshes.size(); ++m)
    for (size_t p = 0; p < model.meshes[m].primitives.size(); ++p) {
      tinygltf::Primitive& prim = model.meshes[m].primitives[p];
      const auto it = prim.extensions.find("KHR_draco_mesh_compression");
      if (it == prim.extensions.end()) continue;
      const tinygltf::Value ext = it->second;  // a copy: decoding appends to the model
      decode_draco_primitive(model, prim, ext, "mesh " + std::to_string(m) + " primitive " + std::to_string(p) + " (KHR_draco_mesh_compression)",
                             name, budget);
    }
}

}  // namespace texforge::io::detail
