// OFF (Geomview Object File Format), with the ST / C / N / 4 header prefixes:
//   [ST][C][N][4]OFF            header (counts may follow on the same line)
//   nv nf ne                    counts
//   x y z [nx ny nz] [r g b [a]] [s t]     nv vertex lines
//   n i0 .. in-1 [colour]       nf face lines (polygons are triangulated)
// '#' starts a comment anywhere. Colours may be integers 0..255 or floats 0..1.
#include <algorithm>
#include <cmath>
#include <ostream>

#include "core/error.hpp"
#include "io/formats.hpp"
#include "io/polygon.hpp"
#include "io/text.hpp"

namespace texforge::io::detail {
namespace {

struct OffHeader {
  bool st = false, color = false, normal = false, homogeneous = false;
};

// Next line with content, comments stripped; false at end of file.
bool next_content_line(LineCursor& cur, std::string_view& line) {
  while (cur.next(line)) {
    if (const size_t hash = line.find('#'); hash != std::string_view::npos) line = line.substr(0, hash);
    if (!at_end(line)) return true;
  }
  return false;
}

Vec4f parse_color(const float* c, int n) {
  const bool bytes = std::any_of(c, c + n, [](float x) { return x > 1.f; });
  const float s = bytes ? 1.f / 255.f : 1.f;
  return {c[0] * s, c[1] * s, c[2] * s, n == 4 ? c[3] * s : 1.f};
}

}  // namespace

Mesh read_off(std::string_view bytes, const Source& src, ReadReport& report) {
  LineCursor cur(bytes);
  std::string_view line;
  auto fail = [&](const std::string& what) { return Error::at_line(src.name, cur.line_number(), what); };

  if (!next_content_line(cur, line)) throw Error(src.name, "empty file: expected an OFF header");
  std::string_view rest = line;
  std::string_view keyword = take_token(rest);
  OffHeader h;
  {
    std::string_view k = keyword;
    if (k.substr(0, 2) == "ST") { h.st = true; k.remove_prefix(2); }
    if (!k.empty() && k[0] == 'C') { h.color = true; k.remove_prefix(1); }
    if (!k.empty() && k[0] == 'N') { h.normal = true; k.remove_prefix(1); }
    if (!k.empty() && k[0] == '4') { h.homogeneous = true; k.remove_prefix(1); }
    if (!k.empty() && k[0] == 'n') throw fail("n-dimensional OFF (nOFF) is not supported");
    if (k != "OFF") {
      // Headerless OFF (counts first) is legal; anything else is not OFF.
      rest = line;
      h = {};
      uint64_t probe;
      std::string_view t = rest;
      if (!take_number(t, probe)) throw fail("not an OFF file: expected 'OFF' header, found '" + printable(keyword) + "'");
    }
  }
  if (at_end(rest)) {
    if (!next_content_line(cur, line)) throw fail("missing vertex/face counts");
    rest = line;
  }
  int64_t nv = 0, nf = 0, ne = 0;
  if (!take_number(rest, nv) || !take_number(rest, nf)) throw fail("expected vertex and face counts");
  take_number(rest, ne);  // edge count is optional and unused
  if (nv < 0 || nf < 0) throw fail("negative vertex or face count");
  // Every vertex needs at least 6 bytes ("0 0 0\n") and every face at least 8; a header that
  // promises more than the file can hold is corrupt, and must not drive an allocation.
  if (uint64_t(nv) > bytes.size() / 6 + 1 || uint64_t(nf) > bytes.size() / 8 + 1) {
    throw fail("header counts (" + std::to_string(nv) + " vertices, " + std::to_string(nf) +
               " faces) exceed what the file size allows");
  }

  Mesh m;
  m.positions.resize(size_t(nv));
  std::vector<Vec3f> normals;
  std::vector<Vec2f> uvs;
  if (h.normal) normals.resize(size_t(nv));
  if (h.st) uvs.resize(size_t(nv));
  if (h.color) m.colors.resize(size_t(nv));

  float values[16];
  for (int64_t v = 0; v < nv; ++v) {
    if (!next_content_line(cur, line)) throw fail("file ends after " + std::to_string(v) + " of " + std::to_string(nv) + " vertices");
    std::string_view s = line;
    int count = 0;
    while (count < 16 && take_number(s, values[count])) ++count;
    if (!at_end(s)) throw fail("bad number in vertex line");
    int need = (h.homogeneous ? 4 : 3) + (h.normal ? 3 : 0) + (h.st ? 2 : 0);
    const int color_n = count - need;
    if (count < need || (h.color && color_n != 3 && color_n != 4) || (!h.color && color_n != 0)) {
      throw fail("vertex line has " + std::to_string(count) + " numbers, expected " + std::to_string(need) +
                 (h.color ? " plus 3 or 4 colour values" : ""));
    }
    int k = 0;
    Vec3f p{values[0], values[1], values[2]};
    k = 3;
    if (h.homogeneous) {
      const float w = values[k++];
      if (w == 0.f) throw fail("homogeneous vertex with w = 0");
      p = {p.x / w, p.y / w, p.z / w};
    }
    m.positions[size_t(v)] = p;
    if (h.normal) { normals[size_t(v)] = {values[k], values[k + 1], values[k + 2]}; k += 3; }
    if (h.color) { m.colors[size_t(v)] = parse_color(values + k, color_n); k += color_n; }
    if (h.st) uvs[size_t(v)] = {values[k], values[k + 1]};
  }

  std::vector<uint32_t> poly;
  std::vector<Vec3f> corners;
  std::vector<Tri> local;
  std::vector<uint32_t> scratch;
  uint64_t small_arity[16] = {};  // faces_by_arity for n < 16 without a map lookup per face
  m.triangles.reserve(size_t(nf));
  for (int64_t f = 0; f < nf; ++f) {
    if (!next_content_line(cur, line)) throw fail("file ends after " + std::to_string(f) + " of " + std::to_string(nf) + " faces");
    std::string_view s = line;
    int64_t n = 0;
    if (!take_number(s, n) || n < 0) throw fail("expected a face's vertex count");
    if (n > nv || n > int64_t(line.size())) throw fail("face with " + std::to_string(n) + " vertices is impossible here");
    poly.clear();
    for (int64_t i = 0; i < n; ++i) {
      int64_t idx;
      if (!take_number(s, idx)) throw fail("face lists fewer than " + std::to_string(n) + " vertex indices");
      if (idx < 0 || idx >= nv) throw fail("vertex index " + std::to_string(idx) + " out of range (0.." + std::to_string(nv - 1) + ")");
      poly.push_back(uint32_t(idx));
    }
    // After the indices a face colour may follow (ignored): a colour map index (1 value) or
    // r g b [a]. Anything else means the line does not hold what its count says.
    {
      int extra = 0;
      float c;
      while (extra < 5 && take_number(s, c)) ++extra;
      if (!at_end(s) && extra < 5) throw fail("bad value '" + printable(take_token(s)) + "' after the face's vertex indices");
      if (extra == 2 || extra > 4) {
        throw fail("face line has " + std::string(extra > 4 ? "more than 4" : "2") + " values after its " + std::to_string(n) +
                   " vertex indices (a face colour is 1, 3 or 4 values)");
      }
    }
    if (n < 16) ++small_arity[n];
    else ++report.faces_by_arity[uint32_t(n)];
    if (n < 3) continue;
    if (n == 3) {
      m.triangles.push_back({poly[0], poly[1], poly[2]});
      continue;
    }
    corners.clear();
    for (uint32_t i : poly) corners.push_back(m.positions[i]);
    local.clear();
    triangulate_polygon(corners.data(), uint32_t(n), local, scratch);
    for (const Tri& t : local) m.triangles.push_back({poly[t[0]], poly[t[1]], poly[t[2]]});
  }
  for (uint32_t a = 0; a < 16; ++a)
    if (small_arity[a]) report.faces_by_arity[a] += small_arity[a];
  if (small_arity[0] || small_arity[1] || small_arity[2]) {
    report.warnings.push_back(src.name + ": faces with fewer than 3 vertices were skipped");
  }

  // Per-vertex attributes become per-corner attributes indexed like the positions.
  if (h.normal) { m.normal.values = std::move(normals); m.normal.index = m.triangles; }
  if (h.st) { m.uv.values = std::move(uvs); m.uv.index = m.triangles; }
  return m;
}

namespace {

// True if every corner's attribute index equals its position index.
template <typename T>
bool indexed_like_positions(const CornerAttribute<T>& a, const Mesh& m) {
  return a.index == m.triangles && a.values.size() == m.positions.size();
}

}  // namespace

void write_off(const Mesh& m, const std::string& path, std::ostream& out, const WriteOptions&, WriteReport& r) {
  // OFF holds per-vertex attributes only: a seam (a vertex with two uvs) cannot be stored.
  const bool st = !m.uv.empty() && indexed_like_positions(m.uv, m);
  const bool nrm = !m.normal.empty() && indexed_like_positions(m.normal, m);
  const bool col = !m.colors.empty();
  if (!m.uv.empty() && !st) r.warnings.push_back(path + ": OFF cannot store per-corner UVs (seams); UVs dropped");
  if (!m.normal.empty() && !nrm) r.warnings.push_back(path + ": OFF cannot store per-corner normals; normals dropped");
  if (!m.materials.empty() || !m.segments.empty()) r.warnings.push_back(path + ": OFF cannot store materials or segments; dropped");

  out << (st ? "ST" : "") << (col ? "C" : "") << (nrm ? "N" : "") << "OFF\n";
  out << m.positions.size() << ' ' << m.triangles.size() << " 0\n";
  char buf[512];
  for (size_t v = 0; v < m.positions.size(); ++v) {
    const Vec3f p = m.positions[v];
    int len = std::snprintf(buf, sizeof buf, "%.9g %.9g %.9g", p.x, p.y, p.z);
    if (nrm) { const Vec3f n = m.normal.values[v]; len += std::snprintf(buf + len, sizeof buf - len, " %.9g %.9g %.9g", n.x, n.y, n.z); }
    if (col) { const Vec4f c = m.colors[v]; len += std::snprintf(buf + len, sizeof buf - len, " %.9g %.9g %.9g %.9g", c.x, c.y, c.z, c.w); }
    if (st) { const Vec2f t = m.uv.values[v]; len += std::snprintf(buf + len, sizeof buf - len, " %.9g %.9g", t.x, t.y); }
    buf[len++] = '\n';
    out.write(buf, len);
  }
  for (const Tri& t : m.triangles) {
    const int len = std::snprintf(buf, sizeof buf, "3 %u %u %u\n", t[0], t[1], t[2]);
    out.write(buf, len);
  }
}

}  // namespace texforge::io::detail
