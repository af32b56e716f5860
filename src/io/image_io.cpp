// Placeholder until image I/O lands (issue 2).
#include "core/error.hpp"
#include "io/io.hpp"
namespace texforge::io {
Image read_image(const std::string& p) { throw Error(p, "image reader not built yet"); }
Image decode_image(const std::vector<uint8_t>&, const std::string& n) { throw Error(n, "image decoder not built yet"); }
void write_image(const Image&, const std::string& p) { throw Error(p, "image writer not built yet"); }
std::vector<uint8_t> encode_image(const Image&, const std::string& e) { throw Error("image encoder not built yet"); }
}
