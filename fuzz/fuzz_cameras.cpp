// libFuzzer target for one camera file parser, chosen at compile time by
// TEXFORGE_FUZZ_CAMERA_FORMAT (colmap, middlebury, bundler, mve, openmvs, json). Formats made of
// two files (COLMAP cameras.txt + images.txt, Bundler bundle.out + list.txt) take the input split
// at its first NUL byte. Images are never opened: the lookup answers 640x480 for every name, so
// the parsers run without the filesystem. texforge::Error is the documented way to reject input;
// any other exception escaping is a bug and reaches libFuzzer as a crash.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "core/error.hpp"
#include "io/camera_formats.hpp"

namespace {

enum class Target { colmap, middlebury, bundler, mve, openmvs, json };
constexpr Target kTarget = Target::TEXFORGE_FUZZ_CAMERA_FORMAT;

texforge::io::detail::ImageInfo fixed_size(const std::string& ref, const std::string&, uint64_t) {
  return {ref, 640, 480};
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace texforge::io::detail;
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  const size_t nul = bytes.find('\0');
  const std::string_view first = bytes.substr(0, nul);
  const std::string_view second = nul == std::string_view::npos ? std::string_view() : bytes.substr(nul + 1);
  try {
    switch (kTarget) {
      case Target::colmap: parse_colmap(first, "cameras.txt", second, "images.txt", fixed_size); break;
      case Target::middlebury: parse_middlebury(bytes, "par.txt", 0.5, fixed_size); break;
      case Target::bundler: parse_bundler(first, "bundle.out", second, "list.txt", fixed_size); break;
      case Target::mve: parse_mve_cam(bytes, "a.cam", 640, 480); break;
      case Target::openmvs: parse_openmvs(bytes, "scene.mvs", fixed_size); break;
      case Target::json: parse_json(bytes, "cameras.json", fixed_size); break;
    }
  } catch (const texforge::Error&) {
    // Rejected input: fine.
  }
  return 0;
}
