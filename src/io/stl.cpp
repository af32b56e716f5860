// Placeholder until the stl reader/writer lands (issue 2); throws so nothing silently succeeds.
#include "core/error.hpp"
#include "io/formats.hpp"

namespace texforge::io::detail {
Mesh read_stl(std::string_view, const Source& s, ReadReport&) { throw Error(s.name, "STL reader not built yet"); }
void write_stl(const Mesh&, const std::string& p, std::ostream&, const WriteOptions&, WriteReport&) { throw Error(p, "STL writer not built yet"); }
}
