// libFuzzer target for per-vertex value files (io/vertex_values.hpp). The first byte picks the
// vertex count the file must match (0..255), the rest is the file. texforge::Error is the
// documented way to reject input; any other exception escaping is a bug.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "core/error.hpp"
#include "io/vertex_values.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  try {
    texforge::io::parse_vertex_values(std::string_view(reinterpret_cast<const char*>(data) + 1, size - 1), data[0],
                                      "values.txt");
  } catch (const texforge::Error&) {
  }
  return 0;
}
