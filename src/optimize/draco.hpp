// Internal (optimize.cpp): one triangle primitive as a KHR_draco_mesh_compression stream
// (draco::Encoder, edgebreaker), decoded back at once so the accessors describe what a reader
// gets (Draco may drop unused or split non-manifold points, and quantizes the values).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace texforge::optimize::detail {

struct DracoAttribute {
  std::string semantic;     // POSITION, NORMAL, TEXCOORD_n, COLOR_n, other (generic)
  int components = 0;       // 1..4
  std::vector<float> values;  // vertices x components
  int bits = 0;             // quantization bits (0: none)
};

struct DracoEncoded {
  std::vector<uint8_t> bytes;
  size_t points = 0, faces = 0;
  std::vector<uint32_t> ids;   // per attribute: its Draco unique id
  std::vector<float> lo, hi;   // per component of attribute 0 (POSITION): decoded min/max
};

// Throws texforge::Error naming `name` when Draco cannot encode the primitive.
DracoEncoded encode_draco(const std::vector<uint32_t>& indices, size_t vertices, const std::vector<DracoAttribute>& attributes,
                          int speed, const std::string& name);

}  // namespace texforge::optimize::detail
