// libFuzzer target for texforge optimize's glTF document reader and transform
// (optimize/document.cpp, optimize.cpp): GLB bytes in, GLB bytes out. Textures are kept as they
// are (no WebP encoding) so that the fuzzer spends its time in the parsing and the geometry.
// texforge::Error is the documented way to reject input; any other exception escaping is a bug.
#include <cstddef>
#include <cstdint>
#include <span>

#include "core/error.hpp"
#include "optimize/optimize.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  texforge::optimize::OptimizeOptions o;
  o.texture_format = texforge::optimize::TextureFormat::keep;
  try {
    texforge::optimize::optimize_gltf(std::span<const uint8_t>(data, size), true, "fuzz.glb", ".", o);
  } catch (const texforge::Error&) {
  }
  return 0;
}
