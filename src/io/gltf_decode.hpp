// Internal (io/gltf.cpp): compressed glTF geometry decoded into plain buffers before the reader's
// accessors see it, so the accessor code (bounds checks, normalized integers, sparse) stays one.
//   EXT_meshopt_compression: each compressed bufferView is decoded (meshoptimizer's vertex/index
//     codecs and its octahedral/quaternion/exponential filters) into its fallback buffer.
//   KHR_draco_mesh_compression: each Draco primitive is decoded (draco::Decoder); its attributes
//     and indices get new float / uint32 accessors in a new buffer.
//   KHR_mesh_quantization needs nothing here: integer attributes are read by the accessor code,
//   the dequantization is the node transform.
// Decoded sizes are bounded relative to the input (a few hostile bytes must not allocate GBs).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace tinygltf {
class Model;
}

namespace texforge::io::detail {

// A buffer that only EXT_meshopt_compression fills: its index and declared byteLength.
struct FallbackBuffer {
  int index = -1;
  uint64_t byte_length = 0;
};

// What tinygltf would refuse in a compressed file, rewritten in its JSON: a buffer without data (a
// meshopt fallback buffer has none) names the 1-byte in-memory file memory_prefix + (first_memory
// + k), k = 0, 1, ..., and is listed in `fallbacks`; a Draco primitive's "indices" (an accessor
// without a bufferView) is dropped (decode_compressed makes new ones). Returns the new JSON text, or an empty string when there is nothing to rewrite (or
// the JSON does not parse: tinygltf then reports what is wrong).
std::string rewrite_fallback_buffers(std::string_view json, const std::string& memory_prefix, size_t first_memory,
                                     std::vector<FallbackBuffer>& fallbacks);

// Decodes the model's meshopt bufferViews and Draco primitives in place. Throws texforge::Error
// naming `name` on a stream that does not decode or does not fit where it must go.
void decode_compressed(tinygltf::Model& model, const std::vector<FallbackBuffer>& fallbacks, const std::string& name,
                       size_t input_bytes);

}  // namespace texforge::io::detail
