// Internal: fast, allocation-free scanning of text mesh formats (OBJ, OFF, PLY ascii, STL ascii,
// VRML). Lines are views into the file buffer; numbers are parsed with std::from_chars.
#pragma once

#include <charconv>
#include <cstdint>
#include <cstring>
#include <type_traits>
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

// The exact path of parse_float: std::from_chars (long mantissas, big exponents, nan, inf);
// float under/overflow rounds to 0 or inf. Returns the end of the number or nullptr.
const char* parse_float_exact(const char* p, const char* e, float& out);

inline constexpr double kPow10[] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,  1e8,  1e9,  1e10, 1e11,
                                    1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};

// A decimal number at p (optional sign), correctly rounded to float, as strtof would; returns the
// end of the number, or nullptr if there is none. What follows the number is the caller's concern.
// Fast path (Clinger): a mantissa below 2^53 and a power of ten up to 22 give a correctly rounded
// double in one operation; rounding that double to float is then exact unless it sits on a float
// rounding midpoint, which goes to from_chars like everything else unusual.
[[gnu::always_inline]] inline const char* parse_float(const char* p, const char* e, float& out) {
  const char* s = p;
  bool neg = false;
  if (s < e && (*s == '-' || *s == '+')) neg = *s++ == '-';
  uint64_t w = 0;
  int digits = 0, frac = 0;
  while (s < e && unsigned(*s - '0') < 10u) { w = w * 10 + unsigned(*s++ - '0'); ++digits; }
  if (s < e && *s == '.') {
    ++s;
    while (s < e && unsigned(*s - '0') < 10u) { w = w * 10 + unsigned(*s++ - '0'); ++digits; ++frac; }
  }
  if (digits == 0 || digits > 19) return parse_float_exact(p, e, out);
  int exp10 = 0;
  if (s < e && (*s == 'e' || *s == 'E')) {
    const char* t = s + 1;
    bool eneg = false;
    if (t < e && (*t == '-' || *t == '+')) eneg = *t++ == '-';
    if (t == e || unsigned(*t - '0') >= 10u) return parse_float_exact(p, e, out);
    while (t < e && unsigned(*t - '0') < 10u) {
      if (exp10 < 100000) exp10 = exp10 * 10 + int(*t - '0');
      ++t;
    }
    if (eneg) exp10 = -exp10;
    s = t;
  }
  const int k = exp10 - frac;
  if (w == 0) {
    out = neg ? -0.f : 0.f;
    return s;
  }
  if (w > (uint64_t(1) << 53) || k < -22 || k > 22) return parse_float_exact(p, e, out);
  double d = double(w);
  d = k < 0 ? d / kPow10[-k] : d * kPow10[k];
  uint64_t bits;
  std::memcpy(&bits, &d, sizeof bits);
  const uint64_t below = bits & ((uint64_t(1) << 29) - 1);  // the bits a float drops
  if (below - ((uint64_t(1) << 28) - 1) <= 2 || d < 1.2e-38 || d > 3.4e38) return parse_float_exact(p, e, out);
  out = float(neg ? -d : d);
  return s;
}

// Numbers: skip leading blanks, accept a leading '+', advance past the number on success.
template <typename T>
inline bool take_number(std::string_view& s, T& out) {
  skip_space(s);
  const char* b = s.data();
  const char* e = s.data() + s.size();
  if constexpr (std::is_same_v<T, float>) {
    const char* q = parse_float(b, e, out);
    if (!q) return false;
    s.remove_prefix(size_t(q - s.data()));
    return true;
  } else {
    if (b < e && *b == '+') ++b;
    const auto res = std::from_chars(b, e, out);
    if (res.ec != std::errc()) return false;
    s.remove_prefix(size_t(res.ptr - s.data()));
    return true;
  }
}

inline bool at_end(std::string_view s) {
  skip_space(s);
  return s.empty();
}

// The next line that is not blank; false at end of input.
inline bool next_nonblank_line(LineCursor& cur, std::string_view& line) {
  while (cur.next(line))
    if (!at_end(line)) return true;
  return false;
}

// A piece of file content safe to put in a one-line message: at most `max` bytes, control and
// non-ASCII bytes written as \xNN, "..." appended when cut.
std::string printable(std::string_view s, size_t max = 32);

// `s` as valid UTF-8: unchanged when it already is, else read as Latin-1 (ISO 8859-1, each byte one
// code point) and encoded as UTF-8. Names in OBJ/MTL/PLY/VRML files carry no encoding; old
// exporters wrote Latin-1, and every JSON writer (info --json, glTF, the viewer) needs UTF-8.
bool is_utf8(std::string_view s);
std::string to_utf8(std::string_view s);

}  // namespace texforge::io::detail
