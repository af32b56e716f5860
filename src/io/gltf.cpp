// Placeholder until the gltf reader/writer lands (issue 2); throws so nothing silently succeeds.
#include "core/error.hpp"
#include "io/formats.hpp"

namespace texforge::io::detail {
Mesh read_gltf(std::string_view, bool, const Source& s, ReadReport&) { throw Error(s.name, "glTF reader not built yet"); }
void write_gltf(const Mesh&, const std::string& p, std::ostream&, bool, const WriteOptions&, WriteReport&) { throw Error(p, "glTF writer not built yet"); }
}
