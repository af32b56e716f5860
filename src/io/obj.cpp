// Wavefront OBJ + MTL, the polygonal subset:
//   v x y z [w]  |  v x y z r g b [a]    position (w ignored), optional per-vertex colour
//   vt u [v [w]]                         texture coordinate (origin bottom-left)
//   vn x y z                             normal
//   f a b c ...                          polygon; corners are v, v/vt, v//vn or v/vt/vn,
//                                        1-based or negative (relative to the last one defined)
//   g NAME... | o NAME | usemtl NAME     face segments: one per distinct (group-or-object, material)
//   mtllib FILE...                       materials (newmtl, Kd, d/Tr, map_Kd, norm, map_Bump/bump, map_ao)
//   s, l, p, curves and surfaces         ignored
// '#' starts a comment; a backslash at the end of a line continues it; CRLF is fine.
// The reader is one pass over the buffer after a cheap line pre-count (for reserve), with
// from_chars numbers and no allocation per element; polygons go through triangulate_polygon.
#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>
#include <ostream>
#include <unordered_map>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "core/error.hpp"
#include "core/file.hpp"
#include "io/formats.hpp"
#include "io/polygon.hpp"
#include "io/text.hpp"

namespace texforge::io::detail {
namespace fs = std::filesystem;
namespace {

constexpr uint32_t kMissing = UINT32_MAX;
// Ear clipping is quadratic (cubic when degenerate); larger polygons are fanned so a hostile
// file cannot stall the reader.
constexpr uint32_t kMaxEarClipCorners = 512;

// ---------------------------------------------------------------------------------------------
// Scanning primitives over [p, e).

inline bool blank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

inline void skip_blank(const char*& p, const char* e) {
  while (p < e && blank(*p)) ++p;
}

// A statement ends at '\n', at a comment, or at the end of the buffer.
inline bool statement_end(const char* p, const char* e) { return p == e || *p == '\n' || *p == '#'; }

// Past the '\n' that ends the line p is on (or the buffer end).
inline const char* next_line(const char* p, const char* e) {
  if (p < e && *p == '\n') return p + 1;
  const void* nl = p < e ? std::memchr(p, '\n', size_t(e - p)) : nullptr;
  return nl ? static_cast<const char*>(nl) + 1 : e;
}

inline const char* token_end(const char* p, const char* e) {
  while (p < e && !blank(*p) && *p != '\n') ++p;
  return p;
}

// A number must end at a blank, a comment or the end of the line ("1.5x" and "1/2" are not
// numbers). The parsing itself is text.hpp's parse_float.
[[gnu::always_inline]] inline bool parse_float(const char*& p, const char* e, float& out) {
  skip_blank(p, e);
  const char* q = detail::parse_float(p, e, out);
  if (!q || (q < e && !blank(*q) && *q != '#' && *q != '\n')) return false;
  p = q;
  return true;
}

// Reads floats until the end of the statement (p is left there); returns how many (at most
// `max`), max + 1 when a number follows the first `max`, or -1 when something that is not a
// number is found.
[[gnu::always_inline]] inline int parse_floats(const char*& p, const char* e, float* out, int max) {
  int n = 0;
  for (;;) {
    skip_blank(p, e);
    if (statement_end(p, e)) return n;
    if (n == max) {  // one number too many is max + 1; a bad token is -1
      float extra;
      return parse_float(p, e, extra) ? max + 1 : -1;
    }
    if (!parse_float(p, e, out[n])) return -1;
    ++n;
  }
}

// A signed decimal integer; digits beyond 18 saturate (the range check then fails).
[[gnu::always_inline]] inline bool parse_int(const char*& p, const char* e, int64_t& out) {
  bool neg = false;
  if (p < e && (*p == '-' || *p == '+')) neg = *p++ == '-';
  const char* s = p;
  uint64_t v = 0;
  while (p < e && unsigned(*p - '0') < 10u) {
    if (v < 100000000000000000ull) v = v * 10 + unsigned(*p - '0');
    ++p;
  }
  if (p == s) return false;
  out = neg ? -int64_t(v) : int64_t(v);
  return true;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && blank(s.front())) s.remove_prefix(1);
  while (!s.empty() && blank(s.back())) s.remove_suffix(1);
  return s;
}

// A name statement's argument (g, o, usemtl, newmtl, mtllib): the rest of the line, without a
// trailing comment (a '#' after a blank), trimmed.
std::string_view name_argument(std::string_view rest) {
  for (size_t i = 1; i < rest.size(); ++i) {
    if (rest[i] == '#' && blank(rest[i - 1])) {
      rest = rest.substr(0, i);
      break;
    }
  }
  return trim(rest);
}

bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    if (std::tolower(static_cast<unsigned char>(a[i])) != std::tolower(static_cast<unsigned char>(b[i]))) return false;
  }
  return true;
}

bool is_keyword(std::string_view k) {
  if (k.empty()) return false;
  for (char c : k) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_')) return false;
  }
  return true;
}

// ---------------------------------------------------------------------------------------------
// Pre-count of element lines, so the arrays are reserved once from what the file really holds.

struct LineCounts {
  size_t v = 0, vt = 0, vn = 0, f = 0;
};

LineCounts count_lines(std::string_view bytes) {
  LineCounts c;
  const char* b = bytes.data();
  const size_t n = bytes.size();
  auto line_at = [&](size_t i) {  // i: first byte of a line
    if (i + 1 >= n) return;
    const char c0 = b[i], c1 = b[i + 1];
    if (c0 == 'v') {
      c.v += blank(c1);
      c.vt += c1 == 't';
      c.vn += c1 == 'n';
    } else if (c0 == 'f') {
      c.f += blank(c1);
    }
  };
  auto newline_at = [&](size_t i) { line_at(i + 1); };
  line_at(0);
  size_t i = 0;
#if defined(__SSE2__)
  // 16 bytes at a time: a bit mask of the newlines, then one step per line.
  const __m128i nl = _mm_set1_epi8('\n');
  for (; i + 16 <= n; i += 16) {
    unsigned mask = unsigned(_mm_movemask_epi8(_mm_cmpeq_epi8(_mm_loadu_si128(reinterpret_cast<const __m128i*>(b + i)), nl)));
    while (mask) {
      newline_at(i + unsigned(__builtin_ctz(mask)));
      mask &= mask - 1;
    }
  }
#endif
  for (; i < n; ++i) {
    if (b[i] == '\n') newline_at(i);
  }
  return c;
}

// Line counts for reserve(): exact for small files; for large ones, extrapolated from 16 evenly
// spread 32 KiB samples (a full extra pass over a big file costs ~10% of the read), with 10%
// headroom. Only a hint: the arrays still grow if the file is uneven, and every estimate is
// bounded by what the file size can hold.
LineCounts estimate_lines(std::string_view bytes) {
  constexpr size_t kChunk = size_t(1) << 15, kSamples = 16;
  const size_t n = bytes.size();
  if (n <= kChunk * kSamples * 2) return count_lines(bytes);
  LineCounts sum;
  size_t scanned = 0;
  for (size_t k = 0; k < kSamples; ++k) {
    size_t at = k * (n / kSamples);
    if (k > 0) {
      const void* nl = std::memchr(bytes.data() + at, '\n', std::min(kChunk, n - at));
      if (!nl) continue;
      at = size_t(static_cast<const char*>(nl) - bytes.data()) + 1;
    }
    const std::string_view piece = bytes.substr(at, std::min(kChunk, n - at));
    const LineCounts c = count_lines(piece);
    sum.v += c.v;
    sum.vt += c.vt;
    sum.vn += c.vn;
    sum.f += c.f;
    scanned += piece.size();
  }
  const double scale = scanned ? 1.1 * double(n) / double(scanned) : 0.0;
  auto scaled = [&](size_t c, size_t min_line) { return std::min(size_t(double(c) * scale) + 1024, n / min_line + 1); };
  return {scaled(sum.v, 8), scaled(sum.vt, 5), scaled(sum.vn, 8), scaled(sum.f, 8)};
}

// ---------------------------------------------------------------------------------------------
// MTL: materials and their textures, merged into the mesh by name.

struct MaterialTable {
  Mesh& m;
  std::unordered_map<std::string, int32_t> by_name;
  std::unordered_map<std::string, int32_t> texture_by_path;

  int32_t get(std::string_view name) {
    auto [it, inserted] = by_name.try_emplace(std::string(name), int32_t(m.materials.size()));
    if (inserted) {
      Material mat;
      mat.name = std::string(name);
      m.materials.push_back(std::move(mat));
    }
    return it->second;
  }
};

// Skips the options before a texture file name ("-bm 1.0", "-o 0 0 0", "-clamp on", ...).
std::string_view texture_file_argument(std::string_view rest) {
  for (;;) {
    std::string_view probe = rest;
    std::string_view tok = take_token(probe);
    if (tok.size() < 2 || tok[0] != '-' || std::isdigit(static_cast<unsigned char>(tok[1]))) break;
    rest = probe;
    int args = 1;  // -blendu -blendv -bm -boost -cc -clamp -imfchan -texres -type
    bool variable = false;
    if (tok == "-mm") args = 2;
    else if (tok == "-o" || tok == "-s" || tok == "-t") { args = 3; variable = true; }
    for (int i = 0; i < args; ++i) {
      std::string_view q = rest;
      std::string_view arg = take_token(q);
      if (arg.empty()) break;
      if (variable && i > 0) {
        float x;
        const char* b = arg.data();
        if (std::from_chars(b + (arg[0] == '+'), b + arg.size(), x).ec != std::errc()) break;
      }
      rest = q;
    }
  }
  return name_argument(rest);
}

// "C:\maps\a.png" written on Windows: try the file as written, then with '/' separators.
std::string resolve_file(const fs::path& dir, std::string_view name, bool* found) {
  std::error_code ec;
  fs::path p = dir / fs::path(std::string(name));
  if (fs::is_regular_file(p, ec)) { *found = true; return p.string(); }
  if (name.find('\\') != std::string_view::npos) {
    std::string slashed(name);
    std::replace(slashed.begin(), slashed.end(), '\\', '/');
    fs::path q = dir / fs::path(slashed);
    if (fs::is_regular_file(q, ec)) { *found = true; return q.string(); }
  }
  *found = false;
  return p.string();
}

// "-clamp on" among a texture statement's options.
bool clamp_option(std::string_view rest) {
  for (std::string_view tok = take_token(rest); !tok.empty() && tok[0] == '-'; tok = take_token(rest)) {
    if (tok == "-clamp") return take_token(rest) == "on";
  }
  return false;
}

// MTL statements kept (with the PBR extension most exporters write): Kd, d/Tr, map_Kd, map_d,
// norm/map_Kn, map_Bump/bump, map_ao, Pr/map_Pr, Pm/map_Pm, Ke/map_Ke; "-clamp on" becomes a
// clamping sampler. d < 1 or a map_d makes the material alphaMode BLEND (glTF takes alpha from the
// base colour texture: a map_d naming another file is not kept). glTF packs roughness (G) and
// metallic (B) into one texture: map_Pr and map_Pm naming one file become it; a lone map_Pr
// (greyscale) becomes it too (metallic then comes from Pm times that grey, so Pm 0 stays 0).
void parse_mtl(std::string_view text, const std::string& mtl_path, MaterialTable& table, ReadReport& report) {
  const fs::path dir = fs::path(mtl_path).parent_path();
  LineCursor cur(text);
  std::string_view line;
  int32_t current = -1;
  auto warn = [&](const std::string& what) {
    report.warnings.push_back(mtl_path + ":" + std::to_string(cur.line_number()) + ": " + what);
  };
  auto texture = [&](std::string_view rest) -> int32_t {
    const std::string_view file = texture_file_argument(rest);
    if (file.empty()) {
      warn("texture statement without a file name");
      return -1;
    }
    bool found = false;
    std::string resolved = resolve_file(dir, file, &found);
    if (!found) report.warnings.push_back(mtl_path + ": texture file '" + printable(file, 200) + "' not found (" + resolved + ")");
    // One texture per file (a file used with and without -clamp is clamped: MTL has no better answer).
    auto [it, inserted] = table.texture_by_path.try_emplace(resolved, int32_t(table.m.textures.size()));
    if (inserted) {
      Texture t;
      t.path = std::move(resolved);
      t.uri = std::string(file);
      t.mime_type = image_mime_type(t.uri);
      table.m.textures.push_back(std::move(t));
    }
    if (clamp_option(rest)) {
      Sampler& s = table.m.textures[size_t(it->second)].sampler;
      s.wrap_s = s.wrap_t = 33071;  // CLAMP_TO_EDGE
    }
    return it->second;
  };
  struct Pending {  // resolved once the material's statements are all read (any order)
    int32_t map_d = -1, map_pr = -1, map_pm = -1;
    bool ke = false;
    uint64_t line_d = 0, line_pm = 0;
  };
  std::map<int32_t, Pending> pending;
  while (cur.next(line)) {
    std::string_view rest = line;
    const std::string_view key = take_token(rest);
    if (key.empty() || key[0] == '#') continue;
    if (key == "newmtl") {
      const std::string_view name = name_argument(rest);
      if (name.empty()) { warn("'newmtl' without a name"); current = -1; continue; }
      current = table.get(name);
      continue;
    }
    if (current < 0) continue;  // statements before the first newmtl have nothing to describe
    Material& mat = table.m.materials[size_t(current)];
    Pending& pend = pending[current];
    auto one_float = [&](float& out) {
      const char* q = rest.data();
      if (parse_floats(q, rest.data() + rest.size(), &out, 1) == 1 && std::isfinite(out)) return true;
      warn("bad '" + std::string(key) + "' line");
      return false;
    };
    if (key == "Kd") {
      float c[3];
      const char* q = rest.data();
      const int n = parse_floats(q, rest.data() + rest.size(), c, 3);
      if (n == 3) mat.base_color = {c[0], c[1], c[2], mat.base_color.w};
      else if (n == 1) mat.base_color = {c[0], c[0], c[0], mat.base_color.w};
      else warn("bad 'Kd' line (expected r g b)");
    } else if (key == "Ke") {
      float c[3];
      const char* q = rest.data();
      const int n = parse_floats(q, rest.data() + rest.size(), c, 3);
      if (n == 1) c[1] = c[2] = c[0];
      if ((n == 3 || n == 1) && std::isfinite(c[0]) && std::isfinite(c[1]) && std::isfinite(c[2])) {
        const float peak = std::max({c[0], c[1], c[2], 0.f});
        const float scale = peak > 1.f ? peak : 1.f;  // glTF: factor <= 1, the rest is strength
        mat.emissive = {std::max(c[0], 0.f) / scale, std::max(c[1], 0.f) / scale, std::max(c[2], 0.f) / scale};
        mat.emissive_strength = scale;
        pend.ke = true;
      } else {
        warn("bad 'Ke' line (expected r g b)");
      }
    } else if (key == "d" || key == "Tr") {
      float a;
      if (one_float(a)) {
        mat.base_color.w = std::clamp(key == "d" ? a : 1.f - a, 0.f, 1.f);
        mat.alpha_mode = mat.base_color.w < 1.f ? AlphaMode::blend : AlphaMode::opaque;
      }
    } else if (key == "Pr") {
      float v;
      if (one_float(v)) mat.roughness = std::clamp(v, 0.f, 1.f);
    } else if (key == "Pm") {
      float v;
      if (one_float(v)) mat.metallic = std::clamp(v, 0.f, 1.f);
    } else if (iequals(key, "map_Kd")) {
      mat.base_color_texture = texture(rest);
    } else if (iequals(key, "map_d")) {
      pend.map_d = texture(rest);
      pend.line_d = cur.line_number();
    } else if (iequals(key, "map_Pr")) {
      pend.map_pr = texture(rest);
    } else if (iequals(key, "map_Pm")) {
      pend.map_pm = texture(rest);
      pend.line_pm = cur.line_number();
    } else if (iequals(key, "map_Ke")) {
      mat.emissive_texture = texture(rest);
    } else if (iequals(key, "norm") || iequals(key, "map_Kn")) {
      mat.normal_texture = texture(rest);
    } else if (iequals(key, "map_Bump") || iequals(key, "bump")) {
      // map_Bump is a height map by the spec, but many exporters put a normal map there.
      const int32_t t = texture(rest);
      std::string lower = t >= 0 ? table.m.textures[size_t(t)].uri : std::string();
      std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return char(std::tolower(c)); });
      const bool normal_map = lower.find("normal") != std::string::npos || lower.find("nrm") != std::string::npos;
      (normal_map && mat.normal_texture < 0 ? mat.normal_texture : mat.bump_texture) = t;
    } else if (iequals(key, "map_ao")) {
      mat.occlusion_texture = texture(rest);
    }
    // Ka, Ks, Ns, illum, Ni, map_Ks, ... are not part of texforge's material model.
  }
  auto same_file = [&](int32_t a, int32_t b) {
    return a >= 0 && b >= 0 && table.m.textures[size_t(a)].path == table.m.textures[size_t(b)].path;
  };
  for (const auto& [index, p] : pending) {
    Material& mat = table.m.materials[size_t(index)];
    if (p.map_d >= 0) {
      mat.alpha_mode = AlphaMode::blend;
      if (!same_file(p.map_d, mat.base_color_texture)) {
        report.warnings.push_back(mtl_path + ":" + std::to_string(p.line_d) + ": map_d '" + printable(table.m.textures[size_t(p.map_d)].uri, 200) +
                                  "' is not the map_Kd image; not kept (alpha comes from the base colour texture)");
      }
    }
    if (p.map_pr >= 0) {
      mat.metallic_roughness_texture = p.map_pr;
      if (p.map_pm >= 0 && !same_file(p.map_pr, p.map_pm)) {
        report.warnings.push_back(mtl_path + ":" + std::to_string(p.line_pm) + ": map_Pm is not the map_Pr image; not kept (glTF packs both in one texture)");
      }
    } else if (p.map_pm >= 0) {
      report.warnings.push_back(mtl_path + ":" + std::to_string(p.line_pm) + ": map_Pm without map_Pr; not kept (glTF packs both in one texture)");
    }
    if (mat.emissive_texture >= 0 && !p.ke) mat.emissive = {1.f, 1.f, 1.f};  // map_Ke alone: the map as it is
  }
}

// ---------------------------------------------------------------------------------------------
// The OBJ reader proper.

class ObjReader {
 public:
  ObjReader(std::string_view bytes, const Source& src, ReadReport& report)
      : bytes_(bytes), src_(src), report_(report), materials_{m_, {}, {}} {}

  Mesh read() {
    if (bytes_.empty()) throw Error(src_.name, "empty file");
    const LineCounts c = estimate_lines(bytes_);
    m_.positions.reserve(c.v);
    uvs_.reserve(c.vt);
    normals_.reserve(c.vn);
    m_.triangles.reserve(c.f + c.f / 8);
    const char* p = bytes_.data();
    const char* e = p + bytes_.size();
    text_begin_ = p;
    if (bytes_.substr(0, 3) == "\xEF\xBB\xBF") p += 3;  // UTF-8 byte order mark (Windows tools)
    std::string joined;
    for (;;) {
      try {
        while (p < e) {
          ++line_;
          line_start_ = p;
          p = statement(p, e);
        }
        break;
      } catch (const Continuation&) {
        // A backslash at the end of a line, found where the statement went wrong (before it
        // changed anything): parse the rest of the file from a copy with the lines joined.
        p = join_continuations(joined, line_start_, e);
        e = p + joined.size();
        text_begin_ = p;
        --line_;
      }
    }
    finish();
    return std::move(m_);
  }

 private:
  struct Continuation {};

  [[noreturn]] void fail(const std::string& what) const {
    if (joined_at_.empty() && line_continues()) throw Continuation{};
    throw Error::at_line(src_.name, line_number(), what);
  }

  // Does the line being parsed end with a backslash (before "\n" or "\r\n")?
  bool line_continues() const {
    const char* e = bytes_.data() + bytes_.size();
    const char* p = line_start_;
    if (p < bytes_.data() || p >= e) return false;  // not in the original buffer
    const void* nl = std::memchr(p, '\n', size_t(e - p));
    if (!nl) return false;
    const char* q = static_cast<const char*>(nl);
    if (q > p && q[-1] == '\r') --q;
    return q > p && q[-1] == '\\';
  }

  // The line in the file: lines joined by a backslash count as the lines they were.
  uint64_t line_number() const {
    const size_t at = size_t(line_start_ - text_begin_);
    return line_ + uint64_t(std::upper_bound(joined_at_.begin(), joined_at_.end(), at) - joined_at_.begin());
  }

  // A copy of [p, e) with each backslash-newline turned into blanks (rare, so a copy is fine).
  const char* join_continuations(std::string& out, const char* p, const char* e) {
    out.assign(p, e);
    for (size_t i = 0; i < out.size(); ++i) {
      if (out[i] != '\\') continue;
      size_t j = i + 1;
      if (j < out.size() && out[j] == '\r') ++j;
      if (j < out.size() && out[j] == '\n') {
        for (size_t k = i; k <= j; ++k) out[k] = ' ';
        joined_at_.push_back(j);
        i = j;
      }
    }
    if (joined_at_.empty()) joined_at_.push_back(out.size());  // marks "joined" so fail() throws for real
    return out.data();
  }

  // One statement starting at p; returns the start of the next line.
  const char* statement(const char* p, const char* e) {
    if (blank(*p)) {
      skip_blank(p, e);
      if (p == e) return e;
    }
    const char c0 = *p;
    if (c0 == '\n') return p + 1;
    if (c0 == '#') return next_line(p, e);
    const char c1 = p + 1 < e ? p[1] : '\n';
    const bool short_key = blank(c1) || c1 == '\n';
    if (c0 == 'v') {
      if (short_key) return vertex(p + 1, e);
      const char c2 = p + 2 < e ? p[2] : '\n';
      if (blank(c2) || c2 == '\n') {
        if (c1 == 't') return texcoord(p + 2, e);
        if (c1 == 'n') return normal(p + 2, e);
      }
    } else if (c0 == 'f' && short_key) {
      return face(p + 1, e);
    }
    const char* q = token_end(p, e);
    const char* le = q < e ? static_cast<const char*>(std::memchr(q, '\n', size_t(e - q))) : nullptr;
    if (!le) le = e;
    const std::string_view key(p, size_t(q - p));
    const std::string_view rest(q, size_t(le - q));
    if (joined_at_.empty() && (key == "g" || key == "o" || key == "usemtl" || key == "mtllib") && line_continues()) {
      throw Continuation{};
    }
    if (key == "g" || key == "o") {
      // "g a b" puts the faces in groups a and b; texforge keeps one segment named "a b".
      std::string name;
      std::string_view r = name_argument(rest);
      for (std::string_view tok = take_token(r); !tok.empty(); tok = take_token(r)) {
        if (!name.empty()) name += ' ';
        name.append(tok);
      }
      if (name.empty()) name = "default";
      if (name != group_) { group_ = std::move(name); segment_ = -1; }
      segments_used_ = true;
    } else if (key == "usemtl") {
      const std::string_view name = name_argument(rest);
      const int32_t mat = name.empty() ? -1 : materials_.get(name);
      if (mat != material_) { material_ = mat; segment_ = -1; }
      segments_used_ = true;
    } else if (key == "mtllib") {
      mtllib(name_argument(rest));
    } else if (key == "s") {
      // smoothing groups: texforge keeps explicit normals only
    } else if (key == "l" || key == "p") {
      ++lines_and_points_;
    } else {
      // A keyword made of anything but letters, digits and '_' means this is not OBJ text.
      if (!is_keyword(key)) fail("not an obj file: unexpected '" + printable(key) + "'");
      if (unknown_count_++ == 0) { first_unknown_ = std::string(key); first_unknown_line_ = line_number(); }
    }
    return le < e ? le + 1 : e;
  }

  const char* vertex(const char* p, const char* e) {
    float x[8];
    const int n = parse_floats(p, e, x, 8);
    if (n < 0) fail("bad number in 'v' line");
    if (n != 3 && n != 4 && n != 6 && n != 7) fail("'v' line has " + (n > 8 ? std::string("more than 8") : std::to_string(n)) + " numbers, expected 3, 4 (x y z w), 6 or 7 (x y z r g b [a])");
    m_.positions.push_back({x[0], x[1], x[2]});
    if (n >= 6) {
      if (m_.colors.empty() && m_.positions.size() > 1) {
        m_.colors.reserve(m_.positions.capacity());
        m_.colors.assign(m_.positions.size() - 1, Vec4f{1.f, 1.f, 1.f, 1.f});
        uncoloured_ += m_.positions.size() - 1;
      }
      if (m_.colors.capacity() == 0) m_.colors.reserve(m_.positions.capacity());
      m_.colors.push_back({x[3], x[4], x[5], n == 7 ? x[6] : 1.f});
    } else if (!m_.colors.empty()) {
      m_.colors.push_back({1.f, 1.f, 1.f, 1.f});
      ++uncoloured_;
    }
    return next_line(p, e);
  }

  const char* texcoord(const char* p, const char* e) {
    float x[3] = {0, 0, 0};
    const int n = parse_floats(p, e, x, 3);
    if (n < 0) fail("bad number in 'vt' line");
    if (n == 0) fail("'vt' line without coordinates");
    if (n > 3) fail("'vt' line has more than 3 numbers, expected 1 to 3 (u [v [w]])");
    uvs_.push_back({x[0], x[1]});
    return next_line(p, e);
  }

  const char* normal(const char* p, const char* e) {
    float x[3];
    const int n = parse_floats(p, e, x, 3);
    if (n < 0) fail("bad number in 'vn' line");
    if (n != 3) fail("'vn' line has " + (n > 3 ? std::string("more than 3") : std::to_string(n)) + " numbers, expected 3");
    normals_.push_back({x[0], x[1], x[2]});
    return next_line(p, e);
  }

  // 1-based or negative OBJ index -> 0-based; [num, end) is the number as written.
  uint32_t resolve(int64_t i, size_t count, const char* what, const char* num, const char* end) const {
    if (i > 0 && uint64_t(i) <= count) return uint32_t(i - 1);
    if (i < 0 && uint64_t(-i) <= count) return uint32_t(int64_t(count) + i);
    bad_index(i, count, what, std::string_view(num, size_t(end - num)));
  }

  [[noreturn]] [[gnu::noinline]] void bad_index(int64_t i, size_t count, const char* what, std::string_view num) const {
    const std::string written = printable(num);
    if (i == 0) fail(std::string(what) + " index 0 is invalid (obj indices start at 1)");
    if (count == 0) {
      const std::string plural = std::strcmp(what, "vertex") == 0 ? "vertices" : std::string(what) + "s";
      fail(std::string(what) + " index " + written + " out of range (no " + plural + " defined before this line)");
    }
    const std::string n = std::to_string(count);
    if (i > 0) fail(std::string(what) + " index " + written + " out of range (1.." + n + ")");
    fail(std::string(what) + " index " + written + " out of range (-" + n + "..-1)");
  }

  const char* face(const char* p, const char* e) {
    cv_.clear();
    ct_.clear();
    cn_.clear();
    bool any_t = false, any_n = false;
    const size_t nv = m_.positions.size(), nt = uvs_.size(), nn = normals_.size();
    for (;;) {
      skip_blank(p, e);
      if (statement_end(p, e)) break;
      const char* tok = p;
      int64_t i;
      if (!parse_int(p, e, i)) fail("bad vertex index '" + corner_text(tok, e) + "' in 'f' line");
      cv_.push_back(resolve(i, nv, "vertex", tok, p));
      uint32_t t = kMissing, n = kMissing;
      if (p < e && *p == '/') {
        ++p;
        if (p < e && *p != '/' && !blank(*p) && *p != '\n') {
          const char* num = p;
          if (!parse_int(p, e, i)) fail("bad texture coordinate index in '" + corner_text(tok, e) + "'");
          t = resolve(i, nt, "texture coordinate", num, p);
        }
        if (p < e && *p == '/') {
          ++p;
          const char* num = p;
          if (!parse_int(p, e, i)) fail("bad normal index in '" + corner_text(tok, e) + "'");
          n = resolve(i, nn, "normal", num, p);
        }
      }
      if (!statement_end(p, e) && !blank(*p)) fail("bad face corner '" + corner_text(tok, e) + "'");
      ct_.push_back(t);
      cn_.push_back(n);
      any_t |= t != kMissing;
      any_n |= n != kMissing;
    }
    const uint32_t count = uint32_t(cv_.size());
    if (count < arity_.size()) ++arity_[count];
    else ++report_.faces_by_arity[count];
    const char* next = next_line(p, e);
    if (count < 3) {
      ++short_faces_;
      return next;
    }
    if (segments_used_ && segment_ < 0) segment_ = find_segment();
    if (any_t && !uv_index_on_) start_corner_index(m_.uv.index, uv_index_on_);
    if (any_n && !normal_index_on_) start_corner_index(m_.normal.index, normal_index_on_);
    if (count == 3) {
      emit(0, 1, 2);
      return next;
    }
    local_.clear();
    if (count > kMaxEarClipCorners) {
      for (uint32_t k = 1; k + 1 < count; ++k) local_.push_back({0, k, k + 1});
      ++fanned_;
    } else {
      corners_.clear();
      for (uint32_t v : cv_) corners_.push_back(m_.positions[v]);
      triangulate_polygon(corners_.data(), count, local_, scratch_);
    }
    for (const Tri& t : local_) emit(t[0], t[1], t[2]);
    return next;
  }

  std::string corner_text(const char* tok, const char* e) const {
    return printable(std::string_view(tok, size_t(token_end(tok, e) - tok)));
  }

  // The first face with a uv (or normal) after faces without: earlier triangles get "missing".
  void start_corner_index(std::vector<Tri>& index, bool& on) {
    index.reserve(m_.triangles.capacity());
    index.assign(m_.triangles.size(), Tri{kMissing, kMissing, kMissing});
    on = true;
  }

  void emit(uint32_t a, uint32_t b, uint32_t c) {
    m_.triangles.push_back({cv_[a], cv_[b], cv_[c]});
    if (uv_index_on_) m_.uv.index.push_back({ct_[a], ct_[b], ct_[c]});
    if (normal_index_on_) m_.normal.index.push_back({cn_[a], cn_[b], cn_[c]});
    if (segments_used_) m_.face_segment.push_back(segment_);
  }

  int32_t find_segment() {
    // Faces before the first g/o/usemtl form the "default" segment.
    if (m_.face_segment.empty() && !m_.triangles.empty()) {
      m_.face_segment.reserve(m_.triangles.capacity());
      m_.face_segment.assign(m_.triangles.size(), 0);
      segment_ids_.emplace(std::make_pair(std::string("default"), int32_t(-1)), 0);
      m_.segments.push_back({"default", -1});
    }
    auto [it, inserted] = segment_ids_.try_emplace({group_, material_}, int32_t(m_.segments.size()));
    if (inserted) m_.segments.push_back({group_, material_});
    return it->second;
  }

  void mtllib(std::string_view names) {
    if (names.empty()) {
      report_.warnings.push_back(src_.name + ":" + std::to_string(line_number()) + ": 'mtllib' without a file name");
      return;
    }
    if (src_.dir.empty()) {
      report_.warnings.push_back(src_.name + ": mtllib '" + printable(names, 200) + "' not loaded (no folder to resolve it against)");
      return;
    }
    // One file whose name has spaces, or several files separated by spaces.
    bool found = false;
    std::string whole = resolve_file(src_.dir, names, &found);
    if (found) return load_mtl(whole);
    std::string_view r = names;
    std::vector<std::string_view> parts;
    for (std::string_view tok = take_token(r); !tok.empty(); tok = take_token(r)) parts.push_back(tok);
    if (parts.size() < 2) {
      report_.warnings.push_back(src_.name + ": material library '" + printable(names, 200) + "' not found (" + whole + ")");
      return;
    }
    for (std::string_view part : parts) {
      std::string path = resolve_file(src_.dir, part, &found);
      if (found) load_mtl(path);
      else report_.warnings.push_back(src_.name + ": material library '" + printable(part, 200) + "' not found (" + path + ")");
    }
  }

  void load_mtl(const std::string& path) {
    std::vector<char> text;
    try {
      text = read_file(path);
    } catch (const Error& e) {
      report_.warnings.push_back(std::string(e.what()) + " (material library ignored)");
      return;
    }
    parse_mtl(std::string_view(text.data(), text.size()), path, materials_, report_);
  }

  template <typename T>
  void close_corner_attribute(CornerAttribute<T>& a, std::vector<T>& values, bool on, T fallback, const char* what) {
    if (!on) return;  // values without any face using them are dropped with the index
    size_t missing = 0;
    const uint32_t fill = uint32_t(values.size());
    for (Tri& t : a.index) {
      for (uint32_t& i : t) {
        if (i == kMissing) { i = fill; ++missing; }
      }
    }
    if (missing) {
      values.push_back(fallback);
      report_.warnings.push_back(src_.name + ": " + std::to_string(missing) + " face corners have no " + what +
                                 "; they use a shared zero value");
    }
    a.values = std::move(values);
  }

  void finish() {
    for (uint32_t n = 0; n < arity_.size(); ++n) {
      if (arity_[n]) report_.faces_by_arity[n] += arity_[n];
    }
    if (m_.positions.empty()) throw Error(src_.name, "no vertices found: not an obj file?");
    close_corner_attribute(m_.uv, uvs_, uv_index_on_, Vec2f{0.f, 0.f}, "texture coordinate");
    close_corner_attribute(m_.normal, normals_, normal_index_on_, Vec3f{0.f, 0.f, 0.f}, "normal");
    if (!uv_index_on_ && !uvs_.empty()) report_.warnings.push_back(src_.name + ": texture coordinates are not used by any face; dropped");
    if (!normal_index_on_ && !normals_.empty()) report_.warnings.push_back(src_.name + ": normals are not used by any face; dropped");
    if (uncoloured_) report_.warnings.push_back(src_.name + ": " + std::to_string(uncoloured_) + " vertices have no colour; they are white");
    if (short_faces_) report_.warnings.push_back(src_.name + ": " + std::to_string(short_faces_) + " faces with fewer than 3 vertices were skipped");
    if (fanned_) report_.warnings.push_back(src_.name + ": " + std::to_string(fanned_) + " polygons with more than " + std::to_string(kMaxEarClipCorners) + " corners were fan-triangulated");
    if (lines_and_points_) report_.warnings.push_back(src_.name + ": " + std::to_string(lines_and_points_) + " line/point elements ignored");
    if (unknown_count_) {
      report_.warnings.push_back(src_.name + ": " + std::to_string(unknown_count_) + " lines with unsupported keywords ignored (first: '" +
                                 printable(first_unknown_) + "' on line " + std::to_string(first_unknown_line_) + ")");
    }
    if (m_.triangles.empty()) report_.warnings.push_back(src_.name + ": no faces (point cloud)");
  }

  std::string_view bytes_;
  const Source& src_;
  ReadReport& report_;
  Mesh m_;
  MaterialTable materials_;
  uint64_t line_ = 0;               // lines consumed in the (joined) text
  const char* text_begin_ = nullptr;
  const char* line_start_ = nullptr;
  std::vector<size_t> joined_at_;   // offsets of the newlines a backslash removed

  std::vector<Vec2f> uvs_;
  std::vector<Vec3f> normals_;
  bool uv_index_on_ = false, normal_index_on_ = false;

  // Segments: current group/object name and material; segment_ -1 = look up at the next face.
  bool segments_used_ = false;
  std::string group_ = "default";
  int32_t material_ = -1;
  int32_t segment_ = -1;
  std::map<std::pair<std::string, int32_t>, int32_t> segment_ids_;

  // Scratch reused by every face: corner indices, polygon positions, triangulation.
  std::vector<uint32_t> cv_, ct_, cn_, scratch_;
  std::vector<Vec3f> corners_;
  std::vector<Tri> local_;

  std::array<uint64_t, 16> arity_{};
  size_t uncoloured_ = 0, short_faces_ = 0, fanned_ = 0, lines_and_points_ = 0;
  size_t unknown_count_ = 0;
  std::string first_unknown_;
  uint64_t first_unknown_line_ = 0;
};

}  // namespace

Mesh read_obj(std::string_view bytes, const Source& src, ReadReport& report) {
  return ObjReader(bytes, src, report).read();
}

// ---------------------------------------------------------------------------------------------
// Writer.

namespace {

// Output through a large buffer; numbers by std::to_chars (shortest text that reads back to the
// same float).
class Out {
 public:
  explicit Out(std::ostream& os) : os_(os) { buf_.reserve(kSize + 512); }
  ~Out() = default;
  void flush() {
    os_.write(buf_.data(), std::streamsize(buf_.size()));
    buf_.clear();
  }
  Out& s(std::string_view t) {
    buf_.append(t);
    if (buf_.size() > kSize) flush();
    return *this;
  }
  Out& f(float x) {
    char tmp[32];
    tmp[0] = ' ';
    const auto r = std::to_chars(tmp + 1, tmp + sizeof tmp, x);
    buf_.append(tmp, size_t(r.ptr - tmp));
    return *this;
  }
  Out& u(uint64_t x) {
    char tmp[24];
    const auto r = std::to_chars(tmp, tmp + sizeof tmp, x);
    buf_.append(tmp, size_t(r.ptr - tmp));
    return *this;
  }
  Out& c(char ch) {
    buf_ += ch;
    return *this;
  }
  void end_line() {
    buf_ += '\n';
    if (buf_.size() > kSize) flush();
  }

 private:
  static constexpr size_t kSize = 1 << 16;
  std::ostream& os_;
  std::string buf_;
};

// A name on one line: control characters (a newline would end the statement) become '_'.
std::string one_line(std::string_view name, const char* fallback) {
  std::string out(name.empty() ? std::string_view(fallback) : name);
  for (char& c : out) {
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) c = '_';
  }
  return out;
}

std::string extension_for(const Texture& t) {
  if (t.mime_type == "image/png") return "png";
  if (t.mime_type == "image/jpeg") return "jpg";
  if (t.mime_type == "image/webp") return "webp";
  if (t.mime_type == "image/ktx2") return "ktx2";
  std::string ext = extension_of(t.uri);
  if (!ext.empty() && ext.size() <= 5 && is_keyword(ext)) return ext;
  if (t.data.size() >= 3 && t.data[0] == 0xff && t.data[1] == 0xd8) return "jpg";
  return "png";
}

// Where the MTL points for each texture: a file beside the OBJ. Embedded images are written as
// <stem>_texN.ext; a file on disk already in the output folder (or below it) is referred to as it
// is; any other file is copied beside the OBJ under its own name, or <stem>_texN.ext when a
// different file of that name is already there. Textures holding the same image share a file.
class TextureRefs {
 public:
  TextureRefs(const Mesh& m, const fs::path& out_dir, const std::string& stem, const std::string& path, WriteReport& r)
      : m_(m), out_dir_(out_dir), stem_(stem), path_(path), r_(r), refs_(m.textures.size()) {}

  const std::string& get(int32_t t) {
    std::string& ref = refs_[size_t(t)];
    if (!ref.empty()) return ref;
    const Texture& tex = m_.textures[size_t(t)];
    if (!tex.transform.is_identity() && !warned_transform_) {
      r_.warnings.push_back(path_ + ": MTL cannot store texture transforms (KHR_texture_transform); dropped");
      warned_transform_ = true;
    }
    std::error_code ec;
    if (!tex.data.empty()) {
      for (size_t i = 0; i < size_t(t); ++i)
        if (!refs_[i].empty() && m_.textures[i].data == tex.data) return ref = refs_[i];
      ref = stem_ + "_tex" + std::to_string(t) + "." + extension_for(tex);
      write_companion(ref, tex.data.data(), tex.data.size());
    } else if (!tex.path.empty() && fs::is_regular_file(tex.path, ec)) {
      if (auto it = by_path_.find(tex.path); it != by_path_.end()) return ref = it->second;
      const fs::path abs_out = fs::absolute(out_dir_, ec).lexically_normal();
      const fs::path rel = fs::absolute(tex.path, ec).lexically_normal().lexically_relative(abs_out);
      if (!rel.empty() && *rel.begin() != "..") {
        ref = rel.generic_string();
      } else {
        const std::vector<char> bytes = read_file(tex.path);
        ref = fs::path(tex.path).filename().string();
        const fs::path there = out_dir_ / ref;
        bool same = false;
        if (fs::exists(there, ec)) {
          std::vector<char> old;
          try { old = read_file(there.string()); } catch (const Error&) {}
          same = old == bytes;
          if (!same) ref = stem_ + "_tex" + std::to_string(t) + "." + extension_for(tex);
        }
        if (!same) write_companion(ref, bytes.data(), bytes.size());
      }
      by_path_[tex.path] = ref;
    } else {
      ref = !tex.uri.empty() ? tex.uri : tex.path;
      if (ref.empty()) ref = stem_ + "_tex" + std::to_string(t) + ".png";
      r_.warnings.push_back(path_ + ": texture '" + ref + "' not found; the MTL refers to it as written");
    }
    return ref;
  }

 private:
  void write_companion(const std::string& name, const void* data, size_t size) {
    const std::string file = (out_dir_ / name).string();
    write_file_atomic(file, data, size);
    r_.files_written.push_back(file);
  }
  const Mesh& m_;
  fs::path out_dir_;
  std::string stem_, path_;
  WriteReport& r_;
  std::vector<std::string> refs_;
  std::map<std::string, std::string> by_path_;
  bool warned_transform_ = false;
};

std::string mtl_float(float v) {
  char buf[40];
  return std::string(buf, std::to_chars(buf, buf + sizeof buf, v).ptr);
}

void write_mtl(const Mesh& m, const std::string& mtl_path, TextureRefs& refs, WriteReport& r) {
  std::string text = "# texforge material library\n";
  auto map = [&](const char* key, int32_t t, const char* options = "") {
    if (t < 0 || size_t(t) >= m.textures.size()) return;
    text += key;
    text += ' ';
    text += options;
    const Sampler& s = m.textures[size_t(t)].sampler;
    if (s.wrap_s == 33071 && s.wrap_t == 33071) text += "-clamp on ";
    text += one_line(refs.get(t), "texture.png");
    text += '\n';
  };
  bool dropped_unlit = false, dropped_sided = false, dropped_mask = false;
  for (const Material& mat : m.materials) {
    text += "\nnewmtl " + one_line(mat.name, "material") + "\n";
    const Vec4f c = mat.base_color;
    text += "Kd " + mtl_float(c.x) + " " + mtl_float(c.y) + " " + mtl_float(c.z) + "\n";
    if (c.w != 1.f || mat.alpha_mode == AlphaMode::blend) text += "d " + mtl_float(c.w) + "\n";
    if (mat.metallic != 0.f || mat.roughness != 1.f || mat.metallic_roughness_texture >= 0) {
      text += "Pr " + mtl_float(mat.roughness) + "\nPm " + mtl_float(mat.metallic) + "\n";
    }
    const Vec3f e = mat.emissive;
    if (e.x != 0.f || e.y != 0.f || e.z != 0.f) {
      const float k = mat.emissive_strength;
      text += "Ke " + mtl_float(e.x * k) + " " + mtl_float(e.y * k) + " " + mtl_float(e.z * k) + "\n";
    }
    map("map_Kd", mat.base_color_texture);
    if (mat.alpha_mode == AlphaMode::blend) map("map_d", mat.base_color_texture);
    map("norm", mat.normal_texture);
    map("map_Bump", mat.bump_texture);
    map("map_ao", mat.occlusion_texture);
    map("map_Pr", mat.metallic_roughness_texture, "-imfchan g ");
    map("map_Pm", mat.metallic_roughness_texture, "-imfchan b ");
    map("map_Ke", mat.emissive_texture);
    dropped_unlit |= mat.unlit;
    dropped_sided |= mat.double_sided;
    dropped_mask |= mat.alpha_mode == AlphaMode::mask;
  }
  if (dropped_unlit || dropped_sided || dropped_mask) {
    std::string what;
    if (dropped_unlit) what += "unlit";
    if (dropped_sided) what += std::string(what.empty() ? "" : ", ") + "doubleSided";
    if (dropped_mask) what += std::string(what.empty() ? "" : ", ") + "alphaMode MASK";
    r.warnings.push_back(mtl_path + ": MTL cannot store " + what + "; dropped");
  }
  write_file_atomic(mtl_path, text.data(), text.size());
  r.files_written.push_back(mtl_path);
}

}  // namespace

void write_obj(const Mesh& m, const std::string& path, std::ostream& os, const WriteOptions&, WriteReport& r) {
  const fs::path out_path(path);
  const fs::path out_dir = out_path.parent_path().empty() ? fs::path(".") : out_path.parent_path();
  const std::string stem = out_path.stem().string();
  const bool uv = !m.uv.empty(), nrm = !m.normal.empty(), col = !m.colors.empty();
  const bool segs = !m.face_segment.empty() && !m.segments.empty();
  if (!m.tangent.empty()) r.warnings.push_back(path + ": OBJ cannot store tangents; dropped");
  if (!m.face_chart.empty()) r.warnings.push_back(path + ": OBJ cannot store chart ids; dropped");

  Out out(os);
  out.s("# written by texforge: ").u(m.positions.size()).s(" vertices, ").u(m.triangles.size()).s(" triangles");
  out.end_line();
  if (!m.materials.empty()) {
    const std::string mtl_name = stem + ".mtl";
    TextureRefs refs(m, out_dir, stem, path, r);
    write_mtl(m, (out_dir / mtl_name).string(), refs, r);
    out.s("mtllib ").s(mtl_name);
    out.end_line();
  }

  const bool alpha = col && std::any_of(m.colors.begin(), m.colors.end(), [](const Vec4f& c) { return c.w != 1.f; });
  for (size_t v = 0; v < m.positions.size(); ++v) {
    const Vec3f p = m.positions[v];
    out.c('v').f(p.x).f(p.y).f(p.z);
    if (col) {
      const Vec4f c = m.colors[v];
      out.f(c.x).f(c.y).f(c.z);
      if (alpha) out.f(c.w);
    }
    out.end_line();
  }
  if (uv) {
    for (const Vec2f& t : m.uv.values) {
      out.s("vt").f(t.x).f(t.y);
      out.end_line();
    }
  }
  if (nrm) {
    for (const Vec3f& n : m.normal.values) {
      out.s("vn").f(n.x).f(n.y).f(n.z);
      out.end_line();
    }
  }

  int32_t current = -2;
  for (size_t f = 0; f < m.triangles.size(); ++f) {
    if (segs && m.face_segment[f] != current) {
      const int32_t previous = current;
      current = m.face_segment[f];
      const Segment& s = m.segments[size_t(current)];
      out.s("g ").s(one_line(s.name, "default"));
      out.end_line();
      if (s.material >= 0) {
        out.s("usemtl ").s(one_line(m.materials[size_t(s.material)].name, "material"));
        out.end_line();
      } else if (previous >= 0 && m.segments[size_t(previous)].material >= 0) {
        out.s("usemtl");  // back to no material
        out.end_line();
      }
    }
    out.c('f');
    for (int k = 0; k < 3; ++k) {
      out.c(' ').u(uint64_t(m.triangles[f][k]) + 1);
      if (uv || nrm) {
        out.c('/');
        if (uv) out.u(uint64_t(m.uv.index[f][k]) + 1);
        if (nrm) out.c('/').u(uint64_t(m.normal.index[f][k]) + 1);
      }
    }
    out.end_line();
  }
  out.flush();
}

}  // namespace texforge::io::detail
