// Placeholder until the obj reader/writer lands (issue 2); throws so nothing silently succeeds.
#include "core/error.hpp"
#include "io/formats.hpp"

namespace texforge::io::detail {
Mesh read_obj(std::string_view, const Source& s, ReadReport&) { throw Error(s.name, "OBJ reader not built yet"); }
void write_obj(const Mesh&, const std::string& p, std::ostream&, const WriteOptions&, WriteReport&) { throw Error(p, "OBJ writer not built yet"); }
}
