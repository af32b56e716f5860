#include "io/text.hpp"

#include <cstring>

namespace texforge::io::detail {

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
