#include "io/text.hpp"

#include <cstring>

namespace texforge::io::detail {

const char* parse_float_exact(const char* p, const char* e, float& out) {
  const char* b = p;
  if (b < e && *b == '+') ++b;
  auto r = std::from_chars(b, e, out);
  if (r.ec == std::errc::result_out_of_range) {
    // Underflow/overflow of float (1e-50, 1e39): take the double and let it round to 0 or inf.
    double d;
    r = std::from_chars(b, e, d);
    if (r.ec != std::errc()) return nullptr;
    out = float(d);
  } else if (r.ec != std::errc()) {
    return nullptr;
  }
  return r.ptr;
}

std::string printable(std::string_view s, size_t max) {
  static const char* hex = "0123456789abcdef";
  std::string out;
  for (size_t i = 0; i < s.size() && i < max; ++i) {
    const auto c = static_cast<unsigned char>(s[i]);
    if (c >= 0x20 && c < 0x7f) {
      out += char(c);
    } else {
      out += "\\x";
      out += hex[c >> 4];
      out += hex[c & 15];
    }
  }
  if (s.size() > max) out += "...";
  return out;
}

const void* LineCursor::memchr_(const char* p, const char* end) { return std::memchr(p, '\n', size_t(end - p)); }

}  // namespace texforge::io::detail
