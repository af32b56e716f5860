// Internal: fast, allocation-free scanning of text mesh formats (OBJ, OFF, PLY ascii, STL ascii,
// VRML). Lines are views into the file buffer; numbers are parsed with std::from_chars.
#pragma once

#include <charconv>
#include <cstdint>
#include <string>
#include <string_view>

namespace texforge::io::detail {

// Yields the lines of a buffer (without "\n" or "\r\n") and counts them, 1-based.
class LineCursor {
 public:
  explicit LineCursor(std::string_view text) : p_(text.data()), end_(text.data() + text.size()) {}
  bool next(std::string_view& line) {
    if (p_ >= end_) return false;
    const char* nl = static_cast<const char*>(memchr_(p_, end_));
    const char* stop = nl ? nl : end_;
    const char* e = stop;
    if (e > p_ && e[-1] == '\r') --e;
    line = std::string_view(p_, size_t(e - p_));
    p_ = nl ? nl + 1 : end_;
    ++line_;
    return true;
  }
  uint64_t line_number() const { return line_; }
  size_t offset(const char* base) const { return size_t(p_ - base); }

 private:
  static const void* memchr_(const char* p, const char* end);
  const char* p_;
  const char* end_;
  uint64_t line_ = 0;
};

inline bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

inline void skip_space(std::string_view& s) {
  size_t i = 0;
  while (i < s.size() && is_space(s[i])) ++i;
  s.remove_prefix(i);
}

// Next whitespace-separated token (empty at end of line).
inline std::string_view take_token(std::string_view& s) {
  skip_space(s);
  size_t i = 0;
  while (i < s.size() && !is_space(s[i]) && s[i] != '\n') ++i;
  std::string_view tok = s.substr(0, i);
  s.remove_prefix(i);
  return tok;
}

// Numbers: skip leading blanks, accept a leading '+', advance past the number on success.
template <typename T>
inline bool take_number(std::string_view& s, T& out) {
  skip_space(s);
  const char* b = s.data();
  const char* e = s.data() + s.size();
  if (b < e && *b == '+') ++b;
  const auto res = std::from_chars(b, e, out);
  if (res.ec != std::errc()) return false;
  s.remove_prefix(size_t(res.ptr - s.data()));
  return true;
}

inline bool at_end(std::string_view s) {
  skip_space(s);
  return s.empty();
}

// A piece of file content safe to put in a one-line message: at most `max` bytes, control and
// non-ASCII bytes written as \xNN, "..." appended when cut.
std::string printable(std::string_view s, size_t max = 32);

}  // namespace texforge::io::detail
