// Per-vertex scalar files (vertex_values.hpp).
#include "io/vertex_values.hpp"

#include <cmath>
#include <cstdio>

#include "core/error.hpp"
#include "core/file.hpp"
#include "io/text.hpp"

namespace texforge::io {

using namespace detail;

namespace {
std::string number(float v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", double(v));
  return buf;
}
}  // namespace

std::vector<float> parse_vertex_values(std::string_view text, size_t count, const std::string& name, float lo, float hi) {
  LineCursor lines(text);
  std::vector<float> out;
  out.reserve(count);
  std::string_view line;
  while (lines.next(line)) {
    std::string_view rest = line;
    skip_space(rest);
    if (rest.empty() || rest[0] == '#') continue;
    const std::string_view tok = take_token(rest);
    skip_space(rest);
    float v = 0;
    const char* end = parse_float(tok.data(), tok.data() + tok.size(), v);
    if (!end || end != tok.data() + tok.size() || !rest.empty())
      throw Error::at_line(name, lines.line_number(), "expected one number per line, got '" + printable(line, 60) + "'");
    if (!(v >= lo && v <= hi))
      throw Error::at_line(name, lines.line_number(),
                           "value " + printable(tok, 24) + " is outside [" + number(lo) + ", " + number(hi) + "]");
    if (out.size() == count)
      throw Error::at_line(name, lines.line_number(), "more values than the mesh's " + std::to_string(count) + " vertices");
    out.push_back(v);
  }
  if (out.size() != count) throw Error(name, std::to_string(out.size()) + " values for the mesh's " + std::to_string(count) + " vertices");
  return out;
}

std::vector<float> read_vertex_values(const std::string& path, size_t count, float lo, float hi) {
  const std::vector<char> bytes = read_file(path);
  return parse_vertex_values(std::string_view(bytes.data(), bytes.size()), count, path, lo, hi);
}

}  // namespace texforge::io
