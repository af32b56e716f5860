// libFuzzer target for one mesh reader, chosen at compile time by TEXFORGE_FUZZ_FORMAT (obj, ply,
// off, stl, vrml, gltf, glb). The reader gets the bytes with an empty Source::dir, so it must not
// touch the filesystem. texforge::Error is the documented way to reject input; any other
// exception escaping (std::out_of_range, std::bad_alloc, ...) is a bug and reaches libFuzzer as a
// crash. Allocation bombs are caught by -malloc_limit_mb / -rss_limit_mb, not here.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "core/error.hpp"
#include "io/io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace texforge;
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  try {
    io::ReadReport report;
    const Mesh m = io::read_mesh(bytes, io::MeshFormat::TEXFORGE_FUZZ_FORMAT, io::Source{"fuzz", ""}, &report);
    (void)m;
  } catch (const texforge::Error&) {
    // Rejected input: fine.
  }
  return 0;
}
