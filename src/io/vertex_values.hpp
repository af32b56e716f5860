// Per-vertex scalar files: one number per vertex, one per line, in vertex order (e.g. the
// weathering degrees of `texforge weather apply --degree values:FILE`). Blank lines and lines
// starting with '#' are skipped; anything else must be exactly one number. Read record by record:
// a line with two numbers, a word, a value outside [lo, hi] (NaN included), or more or fewer
// values than `count` is an error naming the file and the line.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace texforge::io {

std::vector<float> parse_vertex_values(std::string_view text, size_t count, const std::string& name, float lo = 0.f,
                                       float hi = 1.f);
std::vector<float> read_vertex_values(const std::string& path, size_t count, float lo = 0.f, float hi = 1.f);

}  // namespace texforge::io
