// libFuzzer target for io::decode_image (OpenCV imgcodecs behind it). Only texforge::Error may
// escape as a rejection; anything else is reported as a crash.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/error.hpp"
#include "io/io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::vector<uint8_t> bytes(data, data + size);
  try {
    const texforge::Image img = texforge::io::decode_image(bytes, "fuzz");
    (void)img;
  } catch (const texforge::Error&) {
  }
  return 0;
}
