// Internal: a glTF document with its buffers in memory, the GLB container, accessor reading.
#pragma once

#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace texforge::optimize::detail {

using json = nlohmann::json;

struct Document {
  json j;
  std::vector<std::vector<uint8_t>> buffers;
  std::string name;
  uint64_t json_bytes = 0;  // the JSON chunk (GLB) or file (.gltf)
};

Document load_document(std::span<const uint8_t> bytes, bool binary, const std::string& name, const std::string& dir);
std::vector<uint8_t> glb_container(const std::string& json_text, const std::vector<uint8_t>& bin);

// The bytes of bufferView v (checked against its buffer).
std::span<const uint8_t> view_bytes(const Document& d, size_t v);

// One accessor as its layout; throws texforge::Error naming the document on a bad one.
struct Accessor {
  size_t view = 0, offset = 0, count = 0;
  int component_type = 0, components = 0;
  bool normalized = false;
  size_t element_size = 0, stride = 0;
};
Accessor accessor_layout(const Document& d, size_t a);
size_t component_count(const std::string& type);
size_t component_size(int component_type);
// Elements as float (normalized integers decoded, others converted): count x components.
std::vector<float> read_floats(const Document& d, size_t a);
// Element bytes packed at a stride rounded up to 4: count x padded_size.
std::vector<uint8_t> read_elements(const Document& d, size_t a, size_t padded_size);
std::vector<uint32_t> read_indices(const Document& d, size_t a);

// Every textureInfo ({"index": N, ...} under a key ending in "Texture") of a material, with its key.
void for_each_texture_info(json& material, const std::function<void(const std::string& key, json& info)>& f);

}  // namespace texforge::optimize::detail
