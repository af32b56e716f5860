// libFuzzer target for the landmarks JSON parser (io/landmarks.hpp). texforge::Error is the
// documented way to reject input; any other exception escaping is a bug.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "core/error.hpp"
#include "io/landmarks.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    texforge::io::parse_landmarks(std::string_view(reinterpret_cast<const char*>(data), size), "landmarks.json");
  } catch (const texforge::Error&) {
  }
  return 0;
}
