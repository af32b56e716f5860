// STL (stereolithography), binary and ascii:
//   binary: 80-byte header, uint32 triangle count, then per triangle 12 floats (normal, 3
//           vertices) and a uint16 attribute, all little-endian: exactly 84 + 50 * n bytes.
//   ascii:  solid NAME / facet normal ni nj nk / outer loop / vertex x y z (x3) / endloop /
//           endfacet / ... / endsolid NAME   (keywords case-insensitive, several solids allowed)
// STL stores each triangle's corners separately; identical positions (bit-exact, -0 == 0) are
// welded into shared vertices so topology (edges, boundaries, components) works. Facet normals
// are not kept: they are redundant with the winding and often zero. The writer computes them.
#include <cctype>
#include <cmath>
#include <cstring>
#include <ostream>

#include "core/error.hpp"
#include "io/formats.hpp"
#include "io/text.hpp"
#include "io/weld.hpp"

namespace texforge::io::detail {
namespace {

uint32_t le32(const char* p) {
  uint32_t v;
  std::memcpy(&v, p, 4);
  return v;  // little-endian host
}

// Text, not binary: no NUL byte in the first 512 (a binary STL's count or floats hold zero bytes
// unless the count is absurd, and then the size check fails anyway).
bool looks_like_text(std::string_view bytes) { return bytes.substr(0, 512).find('\0') == std::string_view::npos; }

Mesh read_binary(std::string_view bytes, uint32_t n, ReadReport& report) {
  Mesh m;
  m.triangles.reserve(n);  // not resize: zero-filling 12 bytes per facet first costs a pass
  ExactWelder<Vec3f> weld(n / 2 + 16);  // a closed mesh has about half as many vertices as faces
  // Consecutive facets usually share an edge (exporters walk the surface), so a corner is first
  // looked for among the previous facet's corners: that skips the hash table for most corners.
  uint32_t prev_bits[9] = {};
  bool have_prev = false;
  Tri prev{};
  const char* p = bytes.data() + 84;
  constexpr uint32_t ahead = 8;  // facets between a prefetch and its lookups
  for (uint32_t f = 0; f < n; ++f, p += 50) {
    if (ahead && f + ahead < n) {
      Vec3f a[3];
      std::memcpy(a, p + 50 * ahead + 12, 36);
      for (const Vec3f& x : a) weld.prefetch(x);
    }
    Vec3f v[3];
    uint32_t bits[9];
    std::memcpy(v, p + 12, 36);
    std::memcpy(bits, p + 12, 36);
    for (uint32_t& b : bits)
      if (b == 0x80000000u) b = 0;  // -0.0 == 0.0, as in the welder
    Tri t;
    for (int c = 0; c < 3; ++c) {
      const uint32_t* k = bits + 3 * c;
      int hit = -1;
      if (have_prev) {
        for (int q = 0; q < 3; ++q)
          if (k[0] == prev_bits[3 * q] && k[1] == prev_bits[3 * q + 1] && k[2] == prev_bits[3 * q + 2]) hit = q;
      }
      t[c] = hit >= 0 ? prev[hit] : weld.insert(v[c]);
    }
    m.triangles.push_back(t);
    std::memcpy(prev_bits, bits, sizeof bits);
    prev = t;
    have_prev = true;
  }
  m.positions = weld.take_values();
  if (n) report.faces_by_arity[3] += n;
  return m;
}

bool keyword_is(std::string_view tok, const char* kw) {
  const size_t n = std::strlen(kw);
  if (tok.size() != n) return false;
  for (size_t i = 0; i < n; ++i)
    if (std::tolower(static_cast<unsigned char>(tok[i])) != kw[i]) return false;
  return true;
}

class AsciiStl {
 public:
  AsciiStl(std::string_view bytes, const Source& src) : p_(bytes.data()), end_(bytes.data() + bytes.size()), src_(src) {}

  Mesh read(ReadReport& report) {
    Mesh m;
    // Every facet needs well over 60 bytes of text: a safe bound for reserving.
    const size_t guess = size_t(end_ - p_) / 64 + 1;
    m.triangles.reserve(guess);
    ExactWelder<Vec3f> weld(guess / 2 + 16);
    bool in_solid = false, any_solid = false;
    for (;;) {
      std::string_view tok = token();
      if (tok.empty()) break;
      if (!in_solid) {
        if (!keyword_is(tok, "solid")) throw fail("expected 'solid', found '" + printable(tok) + "'");
        skip_line();  // the solid's name
        in_solid = any_solid = true;
        continue;
      }
      if (keyword_is(tok, "endsolid")) {
        skip_line();
        in_solid = false;
        continue;
      }
      if (!keyword_is(tok, "facet")) throw fail("expected 'facet' or 'endsolid', found '" + printable(tok) + "'");
      expect("normal");
      float ignored[3];
      numbers(ignored, "facet normal");
      expect("outer");
      expect("loop");
      Tri t;
      for (int c = 0; c < 3; ++c) {
        expect("vertex");
        Vec3f v;
        numbers(&v.x, "vertex");
        t[c] = weld.insert(v);
      }
      std::string_view after = token();
      if (keyword_is(after, "vertex")) throw fail("facet with more than 3 vertices");
      if (!keyword_is(after, "endloop")) throw fail(after.empty() ? "file ends inside a facet" : "expected 'endloop', found '" + printable(after) + "'");
      expect("endfacet");
      m.triangles.push_back(t);
    }
    if (!any_solid) throw Error(src_.name, "empty file: expected 'solid'");
    m.positions = weld.take_values();
    if (in_solid) report.warnings.push_back(src_.name + ": ascii STL has no 'endsolid' line");
    if (!m.triangles.empty()) report.faces_by_arity[3] += m.triangles.size();
    return m;
  }

 private:
  Error fail(const std::string& what) const { return Error::at_line(src_.name, line_, what); }
  std::string_view token() {
    while (p_ < end_ && (is_space(*p_) || *p_ == '\n')) {
      if (*p_ == '\n') ++line_;
      ++p_;
    }
    const char* b = p_;
    while (p_ < end_ && !is_space(*p_) && *p_ != '\n') ++p_;
    return {b, size_t(p_ - b)};
  }
  void skip_line() {
    while (p_ < end_ && *p_ != '\n') ++p_;
  }
  void expect(const char* kw) {
    const std::string_view tok = token();
    if (tok.empty()) throw fail("file ends inside a facet");
    if (!keyword_is(tok, kw)) throw fail(std::string("expected '") + kw + "', found '" + printable(tok) + "'");
  }
  // The three numbers of a 'vertex' or 'facet normal' statement, on its own line: a line with
  // too few or too many is an error there, never read on into the next statement.
  void numbers(float* out, const char* what) {
    for (int k = 0; k < 3; ++k) {
      while (p_ < end_ && is_space(*p_)) ++p_;
      if (p_ >= end_) throw fail("file ends inside a facet");
      if (*p_ == '\n') throw fail(std::string("'") + what + "' line has " + std::to_string(k) + " numbers, expected 3");
      const std::string_view tok = token();
      const char* b = tok.data();
      const char* e = b + tok.size();
      if (*b == '+') ++b;
      const auto res = std::from_chars(b, e, out[k]);
      if (res.ec != std::errc() || res.ptr != e) throw fail(std::string("bad number '") + printable(tok) + "' in " + what);
    }
    while (p_ < end_ && is_space(*p_)) ++p_;
    if (p_ < end_ && *p_ != '\n') throw fail(std::string("'") + what + "' line has more than 3 numbers");
  }

  const char* p_;
  const char* end_;
  const Source& src_;
  uint64_t line_ = 1;
};

}  // namespace

Mesh read_stl(std::string_view bytes, const Source& src, ReadReport& report) {
  if (bytes.empty()) throw Error(src.name, "empty file: expected an STL header");
  // A binary file may start with "solid" too: the exact size decides first.
  if (bytes.size() >= 84) {
    const uint32_t n = le32(bytes.data() + 80);
    if (84 + 50 * uint64_t(n) == bytes.size()) return read_binary(bytes, n, report);
  }
  if (!looks_like_text(bytes)) {
    if (bytes.size() < 84) {
      throw Error(src.name, "not an STL file: " + std::to_string(bytes.size()) + " bytes of binary data, a binary STL needs 84 or more");
    }
    const uint32_t n = le32(bytes.data() + 80);
    throw Error::at_byte(src.name, 80,
                         "binary STL header says " + std::to_string(n) + " triangles (" +
                             std::to_string(84 + 50 * uint64_t(n)) + " bytes), but the file has " +
                             std::to_string(bytes.size()) + " bytes");
  }
  return AsciiStl(bytes, src).read(report);
}

namespace {

Vec3f facet_normal(const Mesh& m, const Tri& t) {
  const Vec3d a = to_double(m.positions[t[0]]);
  const Vec3d n = normalized(cross(to_double(m.positions[t[1]]) - a, to_double(m.positions[t[2]]) - a));
  return {float(n.x), float(n.y), float(n.z)};
}

}  // namespace

void write_stl(const Mesh& m, const std::string& path, std::ostream& out, const WriteOptions& o, WriteReport& r) {
  std::string dropped;
  auto drop = [&](bool present, const char* what) {
    if (present) dropped += (dropped.empty() ? "" : ", ") + std::string(what);
  };
  drop(!m.uv.empty(), "uv");
  drop(!m.normal.empty(), "normals");
  drop(!m.tangent.empty(), "tangents");
  drop(!m.colors.empty(), "colours");
  drop(!m.materials.empty() || !m.textures.empty(), "materials");
  drop(!m.segments.empty(), "segments");
  if (!dropped.empty()) r.warnings.push_back(path + ": STL stores only triangles; dropped " + dropped);
  if (m.triangles.size() > 0xffffffffull) throw Error(path, "too many triangles for STL");

  std::string buf;
  buf.reserve(1 << 20);
  auto flush = [&] {
    out.write(buf.data(), std::streamsize(buf.size()));
    buf.clear();
  };
  if (o.binary) {
    char header[84] = {};
    const char title[] = "binary STL written by texforge";  // must not start with "solid"
    std::memset(header, ' ', 80);
    std::memcpy(header, title, sizeof title - 1);
    const uint32_t n = uint32_t(m.triangles.size());
    std::memcpy(header + 80, &n, 4);
    buf.append(header, 84);
    for (const Tri& t : m.triangles) {
      float v[12];
      const Vec3f nrm = facet_normal(m, t);
      std::memcpy(v, &nrm, 12);
      for (int c = 0; c < 3; ++c) std::memcpy(v + 3 + 3 * c, &m.positions[t[c]], 12);
      buf.append(reinterpret_cast<const char*>(v), 48);
      buf.append(2, '\0');
      if (buf.size() > (1 << 20) - 64) flush();
    }
  } else {
    buf += "solid texforge\n";
    char line[160];
    for (const Tri& t : m.triangles) {
      const Vec3f nrm = facet_normal(m, t);
      int len = std::snprintf(line, sizeof line, " facet normal %.9g %.9g %.9g\n  outer loop\n", nrm.x, nrm.y, nrm.z);
      buf.append(line, size_t(len));
      for (int c = 0; c < 3; ++c) {
        const Vec3f p = m.positions[t[c]];
        len = std::snprintf(line, sizeof line, "   vertex %.9g %.9g %.9g\n", p.x, p.y, p.z);
        buf.append(line, size_t(len));
      }
      buf += "  endloop\n endfacet\n";
      if (buf.size() > (1 << 20) - 512) flush();
    }
    buf += "endsolid texforge\n";
  }
  flush();
}

}  // namespace texforge::io::detail
