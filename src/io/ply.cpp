// Placeholder until the ply reader/writer lands (issue 2); throws so nothing silently succeeds.
#include "core/error.hpp"
#include "io/formats.hpp"

namespace texforge::io::detail {
Mesh read_ply(std::string_view, const Source& s, ReadReport&) { throw Error(s.name, "PLY reader not built yet"); }
void write_ply(const Mesh&, const std::string& p, std::ostream&, const WriteOptions&, WriteReport&) { throw Error(p, "PLY writer not built yet"); }
}
