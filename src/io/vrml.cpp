// Placeholder until the vrml reader/writer lands (issue 2); throws so nothing silently succeeds.
#include "core/error.hpp"
#include "io/formats.hpp"

namespace texforge::io::detail {
Mesh read_vrml(std::string_view, const Source& s, ReadReport&) { throw Error(s.name, "VRML reader not built yet"); }
void write_vrml(const Mesh&, const std::string& p, std::ostream&, const WriteOptions&, WriteReport&) { throw Error(p, "VRML writer not built yet"); }
}
