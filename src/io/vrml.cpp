// VRML 2.0 / VRML97 (.wrl), the static-geometry subset:
//   #VRML V2.0 utf8                                      header (VRML 1.0 is rejected)
//   Transform { translation rotation scale scaleOrientation center children [...] }
//   Group / Anchor / Collision / Billboard { children }, Switch { whichChoice choice }, LOD { level }
//   Shape { appearance Appearance { material Material { diffuseColor transparency }
//                                   texture ImageTexture { url } }
//           geometry IndexedFaceSet { coord texCoord normal color, *Index, ccw, *PerVertex } | Box }
//   DEF name node / USE name; unknown nodes, PROTO, EXTERNPROTO and ROUTE are skipped.
// The reader parses into a small node table (so DEF/USE can share subtrees), then walks the scene
// graph with the Transform matrices, appending one Mesh segment per Shape instance.
#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>
#include <ostream>
#include <set>
#include <unordered_map>

#include "core/error.hpp"
#include "core/file.hpp"
#include "io/formats.hpp"
#include "io/polygon.hpp"
#include "io/text.hpp"

namespace texforge::io::detail {
namespace {

namespace fs = std::filesystem;

constexpr int kMaxDepth = 256;                  // node nesting while parsing
constexpr int kMaxWalkDepth = 1024;             // nesting while walking (USE can stack DEFs)
constexpr uint64_t kMaxVisits = 1'000'000;      // node instances visited (DEF/USE doubling bombs)
constexpr uint64_t kMaxOutput = 100'000'000;    // emitted vertices + triangles

// ---------------------------------------------------------------------------------------------
// Tokens

enum class Tok { end, lbrace, rbrace, lbracket, rbracket, string, number, word };

struct Token {
  Tok kind = Tok::end;
  std::string_view text;  // for strings: the raw content between the quotes (escapes not undone)
  uint64_t line = 0;
};

const char* tok_name(Tok k) {
  switch (k) {
    case Tok::end: return "end of file";
    case Tok::lbrace: return "'{'";
    case Tok::rbrace: return "'}'";
    case Tok::lbracket: return "'['";
    case Tok::rbracket: return "']'";
    case Tok::string: return "a string";
    case Tok::number: return "a number";
    case Tok::word: return "a name";
  }
  return "?";
}

inline bool is_delim(char c) {
  return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == ',' || c == '#' || c == '"' || c == '{' ||
         c == '}' || c == '[' || c == ']';
}

inline bool starts_number(char c) { return (c >= '0' && c <= '9') || c == '-' || c == '+' || c == '.'; }

// A cursor over the buffer that counts lines. Whitespace includes commas and '#' comments.
struct Lexer {
  const char* p;
  const char* end;
  uint64_t line = 1;
  const std::string* file;

  Error fail(const std::string& what) const { return Error::at_line(*file, line, what); }
  Error fail_at(uint64_t l, const std::string& what) const { return Error::at_line(*file, l, what); }

  void skip_ws() {
    while (p < end) {
      const char c = *p;
      if (c == ' ' || c == '\t' || c == '\r' || c == ',') {
        ++p;
      } else if (c == '\n') {
        ++p;
        ++line;
      } else if (c == '#') {
        const void* nl = std::memchr(p, '\n', size_t(end - p));
        p = nl ? static_cast<const char*>(nl) : end;
      } else {
        return;
      }
    }
  }

  Token next() {
    skip_ws();
    Token t;
    t.line = line;
    if (p >= end) return t;
    const char c = *p;
    switch (c) {
      case '{': t.kind = Tok::lbrace; t.text = {p++, 1}; return t;
      case '}': t.kind = Tok::rbrace; t.text = {p++, 1}; return t;
      case '[': t.kind = Tok::lbracket; t.text = {p++, 1}; return t;
      case ']': t.kind = Tok::rbracket; t.text = {p++, 1}; return t;
      case '"': {
        const char* b = ++p;
        while (p < end && *p != '"') {
          if (*p == '\\' && p + 1 < end) ++p;
          if (*p == '\n') ++line;
          ++p;
        }
        if (p >= end) throw fail_at(t.line, "unterminated string");
        t.kind = Tok::string;
        t.text = {b, size_t(p - b)};
        ++p;
        return t;
      }
      default: break;
    }
    const char* b = p;
    while (p < end && !is_delim(*p)) ++p;
    t.kind = starts_number(c) ? Tok::number : Tok::word;
    t.text = {b, size_t(p - b)};
    return t;
  }

  Token peek() {
    const char* sp = p;
    const uint64_t sl = line;
    Token t = next();
    p = sp;
    line = sl;
    return t;
  }

  // Next non-blank byte without consuming it (0 at end of file).
  char peek_char() {
    skip_ws();
    return p < end ? *p : 0;
  }
};

std::string describe(const Token& t) {
  if (t.kind == Tok::word || t.kind == Tok::number) return "'" + printable(t.text) + "'";
  if (t.kind == Tok::string) return "\"" + printable(t.text) + "\"";
  return tok_name(t.kind);
}

std::string unescape(std::string_view s) {
  std::string out;
  out.reserve(s.size());
  for (size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '\\' && i + 1 < s.size()) ++i;
    out += s[i];
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// Affine transforms (3x4, double)

struct Affine {
  double m[3][4] = {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}};

  Affine operator*(const Affine& b) const {
    Affine r;
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 4; ++j) {
        double s = j == 3 ? m[i][3] : 0.0;
        for (int k = 0; k < 3; ++k) s += m[i][k] * b.m[k][j];
        r.m[i][j] = s;
      }
    }
    return r;
  }
  Vec3d apply(Vec3d p) const {
    return {m[0][0] * p.x + m[0][1] * p.y + m[0][2] * p.z + m[0][3],
            m[1][0] * p.x + m[1][1] * p.y + m[1][2] * p.z + m[1][3],
            m[2][0] * p.x + m[2][1] * p.y + m[2][2] * p.z + m[2][3]};
  }
  double det() const {
    return m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
           m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
  }
  // Inverse transpose of the linear part (cofactor matrix; the scale is removed by renormalizing).
  Affine normal_matrix() const {
    Affine r;
    const auto& a = m;
    r.m[0][0] = a[1][1] * a[2][2] - a[1][2] * a[2][1];
    r.m[0][1] = a[1][2] * a[2][0] - a[1][0] * a[2][2];
    r.m[0][2] = a[1][0] * a[2][1] - a[1][1] * a[2][0];
    r.m[1][0] = a[0][2] * a[2][1] - a[0][1] * a[2][2];
    r.m[1][1] = a[0][0] * a[2][2] - a[0][2] * a[2][0];
    r.m[1][2] = a[0][1] * a[2][0] - a[0][0] * a[2][1];
    r.m[2][0] = a[0][1] * a[1][2] - a[0][2] * a[1][1];
    r.m[2][1] = a[0][2] * a[1][0] - a[0][0] * a[1][2];
    r.m[2][2] = a[0][0] * a[1][1] - a[0][1] * a[1][0];
    const double d = det();
    if (d < 0) {  // the cofactor matrix is det * inverse transpose: keep the direction right
      for (auto& row : r.m) for (int k = 0; k < 3; ++k) row[k] = -row[k];
    }
    return r;
  }
  bool identity() const {
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 4; ++j)
        if (m[i][j] != (i == j ? 1.0 : 0.0)) return false;
    return true;
  }
};

Affine translation(double x, double y, double z) {
  Affine a;
  a.m[0][3] = x; a.m[1][3] = y; a.m[2][3] = z;
  return a;
}

Affine scaling(double x, double y, double z) {
  Affine a;
  a.m[0][0] = x; a.m[1][1] = y; a.m[2][2] = z;
  return a;
}

// Right-handed rotation by `angle` radians about (x, y, z); a zero axis means no rotation.
Affine rotation(double x, double y, double z, double angle) {
  Affine a;
  const double n = std::sqrt(x * x + y * y + z * z);
  if (n == 0 || angle == 0) return a;
  x /= n; y /= n; z /= n;
  const double c = std::cos(angle), s = std::sin(angle), t = 1 - c;
  a.m[0][0] = t * x * x + c;     a.m[0][1] = t * x * y - s * z; a.m[0][2] = t * x * z + s * y;
  a.m[1][0] = t * x * y + s * z; a.m[1][1] = t * y * y + c;     a.m[1][2] = t * y * z - s * x;
  a.m[2][0] = t * x * z - s * y; a.m[2][1] = t * y * z + s * x; a.m[2][2] = t * z * z + c;
  return a;
}

// ---------------------------------------------------------------------------------------------
// Scene graph as parsed

enum class Kind { group, transform, switch_, lod, shape, appearance, material, texture, geometry, coordinate,
                  tex_coord, normal, color };

const char* kind_name(Kind k) {
  switch (k) {
    case Kind::group: return "Group";
    case Kind::transform: return "Transform";
    case Kind::switch_: return "Switch";
    case Kind::lod: return "LOD";
    case Kind::shape: return "Shape";
    case Kind::appearance: return "Appearance";
    case Kind::material: return "Material";
    case Kind::texture: return "ImageTexture";
    case Kind::geometry: return "geometry";
    case Kind::coordinate: return "Coordinate";
    case Kind::tex_coord: return "TextureCoordinate";
    case Kind::normal: return "Normal";
    case Kind::color: return "Color";
  }
  return "?";
}

// Geometry in the Shape's local frame, ready to be instanced.
struct Geom {
  std::vector<Vec3f> pos;
  std::vector<Tri> tris;
  std::map<uint32_t, uint64_t> arity;
  std::vector<Vec2f> uv;
  std::vector<Tri> uv_index;
  std::vector<Vec3f> nrm;
  std::vector<Tri> nrm_index;
  std::vector<Vec4f> col;  // per position, or empty
  int32_t coord_node = -1; // the Coordinate node the positions came from (-1: generated)
};

struct Node {
  Kind kind;
  uint64_t line = 0;
  std::string_view def;
  std::vector<int32_t> children;  // group kinds; shape: {appearance, geometry}; appearance: {material, texture}
  int32_t aux = -1;               // index into the kind's table (transforms, materials, urls, geoms, arrays)
};

struct MaterialData {
  Vec4f color{0.8f, 0.8f, 0.8f, 1.f};  // VRML's default diffuseColor
};

struct IndexArray {
  std::vector<int32_t> v;
  const char* pos = nullptr;  // where the field's value starts, to find an element's line on error
  uint64_t line = 0;
  bool present() const { return pos != nullptr; }
};

class Parser {
 public:
  Parser(std::string_view bytes, const Source& src, ReadReport& report)
      : lx_{bytes.data(), bytes.data() + bytes.size(), 1, &src.name}, src_(src), report_(report) {}

  Mesh run();

 private:
  // --- parsing
  void parse_statements_top();
  bool try_statement(const Token& t);  // PROTO / EXTERNPROTO / ROUTE: skipped; true if consumed
  int32_t parse_node(int depth);       // after peeking a node start; -1 for NULL / skipped nodes
  int32_t parse_node_body(std::string_view type, uint64_t line, std::string_view def, int depth);
  void parse_children(std::vector<int32_t>& out, int depth);
  int32_t parse_sfnode(int depth);
  void skip_block(const Token& open);  // after consuming '{' or '[': to the matching close
  void skip_value(int depth);

  void read_floats(float* out, int n, std::string_view field);
  double read_double(std::string_view field);
  bool read_bool(std::string_view field);
  int32_t read_int(std::string_view field);
  void read_float_array(std::vector<float>& out, int arity, std::string_view field);
  void read_index_array(IndexArray& out, std::string_view field, size_t stop_at = SIZE_MAX);
  std::vector<std::string> read_strings(std::string_view field);
  float parse_float(std::string_view s, std::string_view field);

  void build_ifs(Node& node, const uint64_t attr_line[4], int32_t coord, int32_t tex, int32_t nrm, int32_t col, const IndexArray& ci,
                 const IndexArray& ti, const IndexArray& ni, const IndexArray& ki, bool ccw, bool npv, bool cpv,
                 const std::vector<float>* grid_points, const std::vector<float>* grid_uv);
  Geom build_box(const float size[3]);
  uint64_t line_of(const IndexArray& a, size_t k);
  const std::vector<float>* array_of(int32_t node, Kind kind, const char* field, uint64_t line);

  // --- walking
  void walk(int32_t node, const Affine& xf, int depth);
  void emit_shape(const Node& shape, const Affine& xf);
  int32_t material_for(int32_t appearance);
  int32_t texture_for(const std::vector<std::string>& urls, uint64_t line);
  void warn_once(const std::string& key, const std::string& message);

  Lexer lx_;
  const Source& src_;
  ReadReport& report_;

  std::vector<Node> nodes_;
  std::vector<int32_t> roots_;
  std::unordered_map<std::string_view, int32_t> defs_;
  std::vector<Affine> transforms_;
  std::vector<MaterialData> materials_;
  std::vector<std::vector<std::string>> urls_;
  std::vector<Geom> geoms_;
  std::vector<std::vector<float>> arrays_;
  std::set<std::string> warned_;

  Mesh mesh_;
  std::unordered_map<int32_t, int32_t> material_of_appearance_;
  std::map<std::string, int32_t> texture_of_path_;
  using BlockKey = std::pair<int32_t, std::array<double, 12>>;  // Coordinate node, world matrix
  std::map<BlockKey, uint32_t> vertex_blocks_;                  // -> first vertex in the mesh
  std::vector<bool> has_uv_, has_nrm_;  // per emitted triangle block, for back-filling
  bool any_uv_ = false, any_nrm_ = false, any_col_ = false;
  uint64_t visits_ = 0;
  uint32_t shape_count_ = 0;
  bool color_conflict_ = false;
  bool counting_ = false;          // first walk: count instances per geometry
  std::vector<uint32_t> uses_;     // per geometry, instances still to emit
};

void Parser::warn_once(const std::string& key, const std::string& message) {
  if (warned_.insert(key).second) report_.warnings.push_back(src_.name + ": " + message);
}

float Parser::parse_float(std::string_view s, std::string_view field) {
  const char* b = s.data();
  const char* e = b + s.size();
  if (b < e && *b == '+') ++b;
  float v = 0;
  const auto res = std::from_chars(b, e, v);
  if (res.ec == std::errc::result_out_of_range) {
    throw lx_.fail("number '" + printable(s) + "' in " + std::string(field) + " is out of range");
  }
  if (res.ec != std::errc() || res.ptr != e || !std::isfinite(v)) {
    throw lx_.fail("expected a number in " + std::string(field) + ", found '" + printable(s) + "'");
  }
  return v;
}

void Parser::read_floats(float* out, int n, std::string_view field) {
  for (int i = 0; i < n; ++i) {
    const Token t = lx_.next();
    if (t.kind != Tok::number) {
      throw lx_.fail_at(t.line, "expected a number in " + std::string(field) + ", found " + describe(t));
    }
    out[i] = parse_float(t.text, field);
  }
}

double Parser::read_double(std::string_view field) {
  float v;
  read_floats(&v, 1, field);
  return v;
}

bool Parser::read_bool(std::string_view field) {
  const Token t = lx_.next();
  if (t.kind == Tok::word && t.text == "TRUE") return true;
  if (t.kind == Tok::word && t.text == "FALSE") return false;
  throw lx_.fail_at(t.line, "expected TRUE or FALSE for " + std::string(field) + ", found " + describe(t));
}

int32_t Parser::read_int(std::string_view field) {
  const Token t = lx_.next();
  int32_t v = 0;
  if (t.kind == Tok::number) {
    const char* b = t.text.data();
    const char* e = b + t.text.size();
    if (b < e && *b == '+') ++b;
    const auto res = std::from_chars(b, e, v);
    if (res.ec == std::errc() && res.ptr == e) return v;
  }
  throw lx_.fail_at(t.line, "expected an integer for " + std::string(field) + ", found " + describe(t));
}

// MFFloat / MFVec2f / MFVec3f / MFColor: "[ n n n, n n n ]" or a single value without brackets.
// The hot path: numbers are scanned straight from the buffer, the array grows with the data.
void Parser::read_float_array(std::vector<float>& out, int arity, std::string_view field) {
  out.clear();
  if (lx_.peek_char() != '[') {
    out.resize(size_t(arity));
    read_floats(out.data(), arity, field);
    return;
  }
  const uint64_t open_line = lx_.line;
  ++lx_.p;
  for (;;) {
    lx_.skip_ws();
    if (lx_.p >= lx_.end) throw lx_.fail("unexpected end of file in " + std::string(field) + " ('[' at line " + std::to_string(open_line) + ")");
    if (*lx_.p == ']') { ++lx_.p; break; }
    // Fast path: from_chars straight on the buffer, then the number must end at a delimiter.
    const char* b = lx_.p;
    const char* q = *b == '+' ? b + 1 : b;
    float v = 0;
    const auto res = starts_number(*b) ? std::from_chars(q, lx_.end, v) : std::from_chars_result{b, std::errc::invalid_argument};
    if (res.ec == std::errc() && (res.ptr == lx_.end || is_delim(*res.ptr)) && std::isfinite(v)) {
      out.push_back(v);
      lx_.p = res.ptr;
      continue;
    }
    const char* e = b;
    while (e < lx_.end && !is_delim(*e)) ++e;
    if (b == e || !starts_number(*b)) {
      Token t = lx_.peek();
      throw lx_.fail("expected a number or ']' in " + std::string(field) + ", found " + describe(t));
    }
    out.push_back(parse_float({b, size_t(e - b)}, field));  // throws with the right message
    lx_.p = e;
  }
  if (out.size() % size_t(arity) != 0) {
    throw lx_.fail(std::string(field) + " has " + std::to_string(out.size()) + " numbers, not a multiple of " +
                   std::to_string(arity));
  }
}

// MFInt32 index lists. -1 separates faces; any other negative value is an error.
// With stop_at, stops before element stop_at (used to find the line of a bad element).
void Parser::read_index_array(IndexArray& out, std::string_view field, size_t stop_at) {
  out.v.clear();
  lx_.skip_ws();
  out.pos = lx_.p;
  out.line = lx_.line;
  const bool bracket = lx_.p < lx_.end && *lx_.p == '[';
  if (bracket) ++lx_.p;
  const uint64_t open_line = lx_.line;
  for (;;) {
    lx_.skip_ws();
    if (out.v.size() == stop_at) return;
    if (bracket) {
      if (lx_.p >= lx_.end) throw lx_.fail("unexpected end of file in " + std::string(field) + " ('[' at line " + std::to_string(open_line) + ")");
      if (*lx_.p == ']') { ++lx_.p; break; }
    } else if (!out.v.empty()) {
      break;
    }
    // Fast path: decimal digits by hand (indices are the bulk of a file); anything unusual
    // (hex, overflow, junk) goes through from_chars for the exact diagnosis.
    const char* b = lx_.p;
    const char* q = b;
    const bool neg = q < lx_.end && *q == '-';
    if (q < lx_.end && (*q == '-' || *q == '+')) ++q;
    int64_t acc = 0;
    const char* d = q;
    while (d < lx_.end && unsigned(*d - '0') < 10 && d - q < 11) acc = acc * 10 + (*d++ - '0');
    int32_t v = 0;
    if (d > q && (d == lx_.end || is_delim(*d)) && acc <= INT32_MAX) {
      v = int32_t(neg ? -acc : acc);
    } else {
      const char* e = b;
      while (e < lx_.end && !is_delim(*e)) ++e;
      q = b < e && *b == '+' ? b + 1 : b;
      int base = 10;
      if (e - q > 2 && q[0] == '0' && (q[1] == 'x' || q[1] == 'X')) { q += 2; base = 16; }
      const auto res = std::from_chars(q, e, v, base);
      if (b == e || res.ec != std::errc() || res.ptr != e) {
        if (res.ec == std::errc::result_out_of_range) throw lx_.fail(std::string(field) + " value '" + printable({b, size_t(e - b)}) + "' is out of range");
        Token t = lx_.peek();
        throw lx_.fail("expected an integer " + std::string(bracket ? "or ']' " : "") + "in " + std::string(field) + ", found " + describe(t));
      }
      d = e;
    }
    if (v < -1) throw lx_.fail(std::string(field) + " " + std::to_string(v) + " is negative (only -1 separates faces)");
    out.v.push_back(v);
    lx_.p = d;
  }
}

std::vector<std::string> Parser::read_strings(std::string_view field) {
  std::vector<std::string> out;
  Token t = lx_.next();
  if (t.kind == Tok::string) {
    out.push_back(unescape(t.text));
    return out;
  }
  if (t.kind != Tok::lbracket) throw lx_.fail_at(t.line, "expected a string or '[' for " + std::string(field) + ", found " + describe(t));
  const uint64_t open_line = t.line;
  for (;;) {
    t = lx_.next();
    if (t.kind == Tok::rbracket) return out;
    if (t.kind == Tok::end) throw lx_.fail("unexpected end of file in " + std::string(field) + " ('[' at line " + std::to_string(open_line) + ")");
    if (t.kind != Tok::string) throw lx_.fail_at(t.line, "expected a string or ']' in " + std::string(field) + ", found " + describe(t));
    out.push_back(unescape(t.text));
  }
}

// After the opening '{' or '[' was consumed: skips to the matching close, across nested blocks,
// strings and comments. Iterative, so a deeply nested unknown node cannot overflow the stack.
void Parser::skip_block(const Token& open) {
  std::vector<std::pair<char, uint64_t>> stack{{open.text[0], open.line}};
  while (!stack.empty()) {
    const Token t = lx_.next();
    switch (t.kind) {
      case Tok::end:
        throw lx_.fail("unexpected end of file: '" + std::string(1, stack.back().first) + "' opened at line " +
                       std::to_string(stack.back().second) + " is not closed");
      case Tok::lbrace:
      case Tok::lbracket: stack.push_back({t.text[0], t.line}); break;
      case Tok::rbrace:
      case Tok::rbracket: {
        const char want = stack.back().first == '{' ? '}' : ']';
        if (t.text[0] != want) {
          throw lx_.fail_at(t.line, "unbalanced brackets: '" + std::string(1, t.text[0]) + "' closes '" +
                                        std::string(1, stack.back().first) + "' opened at line " +
                                        std::to_string(stack.back().second));
        }
        stack.pop_back();
        break;
      }
      default: break;
    }
  }
}

// PROTO name [ interface ] { body }, EXTERNPROTO name [ interface ] url, ROUTE a.b TO c.d.
bool Parser::try_statement(const Token& t) {
  if (t.kind != Tok::word) return false;
  if (t.text == "PROTO" || t.text == "EXTERNPROTO") {
    lx_.next();
    const Token name = lx_.next();
    if (name.kind != Tok::word) throw lx_.fail_at(name.line, "expected a name after " + std::string(t.text) + ", found " + describe(name));
    const Token open = lx_.next();
    if (open.kind != Tok::lbracket) throw lx_.fail_at(open.line, "expected '[' after " + std::string(t.text) + " " + printable(name.text) + ", found " + describe(open));
    skip_block(open);
    if (t.text == "PROTO") {
      const Token body = lx_.next();
      if (body.kind != Tok::lbrace) throw lx_.fail_at(body.line, "expected '{' for the body of PROTO " + printable(name.text) + ", found " + describe(body));
      skip_block(body);
    } else {
      read_strings("EXTERNPROTO url");
    }
    warn_once(std::string(t.text), std::string(t.text) + " definitions are not supported; their instances are skipped");
    return true;
  }
  if (t.text == "ROUTE") {
    lx_.next();
    const Token from = lx_.next();
    const Token to = lx_.next();
    const Token dest = lx_.next();
    if (from.kind != Tok::word || to.kind != Tok::word || to.text != "TO" || dest.kind != Tok::word) {
      throw lx_.fail_at(t.line, "malformed ROUTE (expected 'ROUTE node.field TO node.field')");
    }
    warn_once("ROUTE", "ROUTE statements (animation) are ignored");
    return true;
  }
  return false;
}

void Parser::parse_statements_top() {
  for (;;) {
    const Token t = lx_.peek();
    if (t.kind == Tok::end) return;
    if (try_statement(t)) continue;
    if (t.kind == Tok::rbrace || t.kind == Tok::rbracket) throw lx_.fail_at(t.line, "unmatched " + describe(t));
    const int32_t n = parse_node(0);
    if (n >= 0) roots_.push_back(n);
  }
}

// nodeStatement: "DEF name node" | "USE name" | "NULL" | "Type { body }".
int32_t Parser::parse_node(int depth) {
  if (depth >= kMaxDepth) throw lx_.fail("nodes nested deeper than " + std::to_string(kMaxDepth));
  Token t = lx_.next();
  if (t.kind != Tok::word) throw lx_.fail_at(t.line, "expected a node, found " + describe(t));
  if (t.text == "NULL") return -1;
  if (t.text == "USE") {
    const Token name = lx_.next();
    if (name.kind != Tok::word) throw lx_.fail_at(name.line, "expected a name after USE, found " + describe(name));
    const auto it = defs_.find(name.text);
    if (it == defs_.end()) {
      warn_once("USE " + std::string(name.text), "line " + std::to_string(name.line) + ": USE of undefined name '" +
                                                    printable(name.text) + "' ignored");
      return -1;
    }
    return it->second;
  }
  std::string_view def;
  if (t.text == "DEF") {
    const Token name = lx_.next();
    if (name.kind != Tok::word) throw lx_.fail_at(name.line, "expected a name after DEF, found " + describe(name));
    def = name.text;
    t = lx_.next();
    if (t.kind != Tok::word || t.text == "DEF" || t.text == "USE" || t.text == "NULL") {
      throw lx_.fail_at(t.line, "expected a node type after DEF " + printable(def) + ", found " + describe(t));
    }
  }
  const int32_t id = parse_node_body(t.text, t.line, def, depth);
  // Registered only once complete: a node cannot USE itself, so the graph is acyclic.
  if (!def.empty()) defs_[def] = id;
  return id;
}

// SFNode field value.
int32_t Parser::parse_sfnode(int depth) { return parse_node(depth + 1); }

// MFNode field value: a node or "[ nodes ]" (PROTO/ROUTE accepted inside, as browsers do).
void Parser::parse_children(std::vector<int32_t>& out, int depth) {
  // Skipped nodes stay as -1 so Switch.whichChoice and LOD levels keep their positions.
  if (lx_.peek_char() != '[') {
    out.push_back(parse_node(depth + 1));
    return;
  }
  const Token open = lx_.next();
  for (;;) {
    const Token t = lx_.peek();
    if (t.kind == Tok::rbracket) { lx_.next(); return; }
    if (t.kind == Tok::end) throw lx_.fail("unexpected end of file: '[' opened at line " + std::to_string(open.line) + " is not closed");
    if (try_statement(t)) continue;
    out.push_back(parse_node(depth + 1));
  }
}

// A field value of a type this reader does not use: numbers, strings, TRUE/FALSE, a node, or a
// bracketed list. Nodes are parsed (not brace-skipped) so DEFs inside stay usable.
void Parser::skip_value(int depth) {
  const Token t = lx_.peek();
  switch (t.kind) {
    case Tok::lbracket: {
      lx_.next();
      // A list of nodes or of plain values; nodes inside are parsed for their DEFs.
      for (;;) {
        const Token u = lx_.peek();
        if (u.kind == Tok::rbracket) { lx_.next(); return; }
        if (u.kind == Tok::end) throw lx_.fail("unexpected end of file: '[' opened at line " + std::to_string(t.line) + " is not closed");
        if (u.kind == Tok::word && u.text != "TRUE" && u.text != "FALSE") {
          parse_node(depth + 1);
        } else if (u.kind == Tok::lbrace || u.kind == Tok::rbrace || u.kind == Tok::lbracket) {
          throw lx_.fail_at(u.line, "unexpected " + describe(u) + " in a list");
        } else {
          lx_.next();
        }
      }
    }
    case Tok::number:
      while (lx_.peek().kind == Tok::number) lx_.next();
      return;
    case Tok::string: lx_.next(); return;
    case Tok::word:
      if (t.text == "TRUE" || t.text == "FALSE") { lx_.next(); return; }
      parse_node(depth + 1);
      return;
    default: throw lx_.fail_at(t.line, "expected a field value, found " + describe(t));
  }
}

const std::vector<float>* Parser::array_of(int32_t node, Kind kind, const char* field, uint64_t line) {
  if (node < 0) return nullptr;
  if (nodes_[size_t(node)].kind != kind) {
    throw lx_.fail_at(line, std::string(field) + " must be a " + kind_name(kind) + " node, not " +
                                kind_name(nodes_[size_t(node)].kind));
  }
  return &arrays_[size_t(nodes_[size_t(node)].aux)];
}

uint64_t Parser::line_of(const IndexArray& a, size_t k) {
  if (!a.pos) return a.line;  // generated (ElevationGrid)
  Lexer saved = lx_;
  lx_.p = a.pos;
  lx_.line = a.line;
  IndexArray scratch;
  read_index_array(scratch, "index", k);
  const uint64_t l = lx_.line;
  lx_ = saved;
  return l;
}

int32_t Parser::parse_node_body(std::string_view type, uint64_t line, std::string_view def, int depth) {
  static const std::set<std::string_view> group_types = {"Group", "Anchor", "Collision", "Billboard"};
  static const std::set<std::string_view> unsupported_geometry = {
      "Sphere", "Cylinder", "Cone", "IndexedLineSet", "PointSet", "Extrusion", "Text"};
  static const std::set<std::string_view> silent = {
      "WorldInfo", "Viewpoint", "NavigationInfo", "Background", "Fog", "DirectionalLight", "PointLight",
      "SpotLight", "Sound", "AudioClip", "TimeSensor", "TouchSensor", "ProximitySensor", "VisibilitySensor",
      "CylinderSensor", "PlaneSensor", "SphereSensor", "PositionInterpolator", "OrientationInterpolator",
      "ColorInterpolator", "ScalarInterpolator", "CoordinateInterpolator", "NormalInterpolator", "Script",
      "FontStyle"};

  Kind kind;
  if (group_types.count(type)) kind = Kind::group;
  else if (type == "Transform") kind = Kind::transform;
  else if (type == "Switch") kind = Kind::switch_;
  else if (type == "LOD") kind = Kind::lod;
  else if (type == "Shape") kind = Kind::shape;
  else if (type == "Appearance") kind = Kind::appearance;
  else if (type == "Material") kind = Kind::material;
  else if (type == "ImageTexture") kind = Kind::texture;
  else if (type == "IndexedFaceSet" || type == "Box" || type == "ElevationGrid") kind = Kind::geometry;
  else if (type == "Coordinate") kind = Kind::coordinate;
  else if (type == "TextureCoordinate") kind = Kind::tex_coord;
  else if (type == "Normal") kind = Kind::normal;
  else if (type == "Color") kind = Kind::color;
  else {
    const Token open = lx_.next();
    if (open.kind != Tok::lbrace) throw lx_.fail_at(open.line, "expected '{' after '" + printable(type) + "', found " + describe(open));
    skip_block(open);
    const std::string name(printable(type));
    if (type == "Inline") warn_once("Inline", "Inline nodes (external files) are not loaded; skipped");
    else if (unsupported_geometry.count(type)) warn_once(name, name + " geometry is not supported; skipped");
    else if (type == "TextureTransform") warn_once(name, "TextureTransform is not applied; texture coordinates kept as written");
    else if (type == "PixelTexture" || type == "MovieTexture") warn_once(name, name + " is not supported; texture skipped");
    else if (!silent.count(type)) warn_once(name, "unknown node '" + name + "' skipped");
    return -1;
  }
  const Token open = lx_.next();
  if (open.kind != Tok::lbrace) throw lx_.fail_at(open.line, "expected '{' after '" + std::string(type) + "', found " + describe(open));

  Node node{kind, line, def, {}, -1};
  if (kind == Kind::shape) node.children = {-1, -1};
  if (kind == Kind::appearance) node.children = {-1, -1};
  // Field values collected for the kinds that need them after the body.
  float trans[3] = {0, 0, 0}, rot[4] = {0, 0, 1, 0}, scale[3] = {1, 1, 1}, scale_or[4] = {0, 0, 1, 0},
        center[3] = {0, 0, 0};
  float diffuse[3] = {0.8f, 0.8f, 0.8f}, transparency = 0, box_size[3] = {2, 2, 2};
  int32_t which = -1;
  std::vector<std::string> urls;
  std::vector<float> values;
  int32_t coord = -1, tex = -1, nrm = -1, col = -1;
  IndexArray ci, ti, ni, ki;
  uint64_t attr_line[4] = {line, line, line, line};
  bool ccw = true, npv = true, cpv = true;
  const bool is_box = type == "Box", is_grid = type == "ElevationGrid";
  int32_t xdim = 0, zdim = 0;
  float xspacing = 1, zspacing = 1;

  for (;;) {
    const Token f = lx_.next();
    if (f.kind == Tok::rbrace) break;
    if (f.kind == Tok::end) throw lx_.fail("unexpected end of file inside " + std::string(type) + " (opened at line " + std::to_string(open.line) + ")");
    if (f.kind != Tok::word) throw lx_.fail_at(f.line, "expected a field name in " + std::string(type) + ", found " + describe(f));
    const std::string_view name = f.text;
    if (name == "ROUTE" || name == "PROTO" || name == "EXTERNPROTO") {
      lx_.p = name.data();  // re-read as a statement
      lx_.line = f.line;
      try_statement(lx_.peek());
      continue;
    }
    const std::string field = std::string(type) + "." + std::string(printable(name));
    switch (kind) {
      case Kind::group:
      case Kind::transform:
      case Kind::switch_:
      case Kind::lod:
        if (name == "children" || (kind == Kind::switch_ && name == "choice") || (kind == Kind::lod && name == "level")) {
          parse_children(node.children, depth);
        } else if (kind == Kind::transform && name == "translation") read_floats(trans, 3, field);
        else if (kind == Kind::transform && name == "rotation") read_floats(rot, 4, field);
        else if (kind == Kind::transform && name == "scale") read_floats(scale, 3, field);
        else if (kind == Kind::transform && name == "scaleOrientation") read_floats(scale_or, 4, field);
        else if (kind == Kind::transform && name == "center") read_floats(center, 3, field);
        else if (kind == Kind::switch_ && name == "whichChoice") which = read_int(field);
        else skip_value(depth);
        break;
      case Kind::shape:
        if (name == "appearance") node.children[0] = parse_sfnode(depth);
        else if (name == "geometry") node.children[1] = parse_sfnode(depth);
        else skip_value(depth);
        break;
      case Kind::appearance:
        if (name == "material") node.children[0] = parse_sfnode(depth);
        else if (name == "texture") node.children[1] = parse_sfnode(depth);
        else skip_value(depth);
        break;
      case Kind::material:
        if (name == "diffuseColor") read_floats(diffuse, 3, field);
        else if (name == "transparency") transparency = float(read_double(field));
        else skip_value(depth);
        break;
      case Kind::texture:
        if (name == "url") urls = read_strings(field);
        else skip_value(depth);
        break;
      case Kind::coordinate:
      case Kind::normal:
        if (name == (kind == Kind::coordinate ? "point" : "vector")) read_float_array(values, 3, field);
        else skip_value(depth);
        break;
      case Kind::tex_coord:
        if (name == "point") read_float_array(values, 2, field);
        else skip_value(depth);
        break;
      case Kind::color:
        if (name == "color") read_float_array(values, 3, field);
        else skip_value(depth);
        break;
      case Kind::geometry:
        if (is_box) {
          if (name == "size") read_floats(box_size, 3, field);
          else skip_value(depth);
        } else if (is_grid && name == "xDimension") xdim = read_int(field);
        else if (is_grid && name == "zDimension") zdim = read_int(field);
        else if (is_grid && name == "xSpacing") xspacing = float(read_double(field));
        else if (is_grid && name == "zSpacing") zspacing = float(read_double(field));
        else if (is_grid && name == "height") read_float_array(values, 1, field);
        else if (is_grid && (name == "coord" || (name.size() > 5 && name.substr(name.size() - 5) == "Index"))) skip_value(depth);
        else if (name == "coord") { coord = parse_sfnode(depth); attr_line[0] = f.line; }
        else if (name == "texCoord") { tex = parse_sfnode(depth); attr_line[1] = f.line; }
        else if (name == "normal") { nrm = parse_sfnode(depth); attr_line[2] = f.line; }
        else if (name == "color") { col = parse_sfnode(depth); attr_line[3] = f.line; }
        else if (name == "coordIndex") read_index_array(ci, field);
        else if (name == "texCoordIndex") read_index_array(ti, field);
        else if (name == "normalIndex") read_index_array(ni, field);
        else if (name == "colorIndex") read_index_array(ki, field);
        else if (name == "ccw") ccw = read_bool(field);
        else if (name == "normalPerVertex") npv = read_bool(field);
        else if (name == "colorPerVertex") cpv = read_bool(field);
        else skip_value(depth);  // solid, convex, creaseAngle: accepted, not needed
        break;
    }
  }

  switch (kind) {
    case Kind::transform: {
      const Affine sr = rotation(scale_or[0], scale_or[1], scale_or[2], scale_or[3]);
      const Affine sr_inv = rotation(scale_or[0], scale_or[1], scale_or[2], -scale_or[3]);
      const Affine m = translation(trans[0], trans[1], trans[2]) *
                       translation(center[0], center[1], center[2]) * rotation(rot[0], rot[1], rot[2], rot[3]) * sr *
                       scaling(scale[0], scale[1], scale[2]) * sr_inv *
                       translation(-center[0], -center[1], -center[2]);
      node.aux = int32_t(transforms_.size());
      transforms_.push_back(m);
      break;
    }
    case Kind::switch_: {
      // Keep only the chosen child.
      std::vector<int32_t> chosen;
      if (which >= 0 && size_t(which) < node.children.size()) chosen.push_back(node.children[size_t(which)]);
      node.children = std::move(chosen);
      break;
    }
    case Kind::lod:
      if (node.children.size() > 1) node.children.erase(node.children.begin() + 1, node.children.end());  // most detailed
      break;
    case Kind::material:
      node.aux = int32_t(materials_.size());
      materials_.push_back({{diffuse[0], diffuse[1], diffuse[2], 1.f - transparency}});
      break;
    case Kind::texture:
      node.aux = int32_t(urls_.size());
      urls_.push_back(std::move(urls));
      break;
    case Kind::coordinate:
    case Kind::normal:
    case Kind::tex_coord:
    case Kind::color:
      node.aux = int32_t(arrays_.size());
      arrays_.push_back(std::move(values));
      break;
    case Kind::geometry:
      node.aux = int32_t(geoms_.size());
      if (is_box) {
        geoms_.push_back(build_box(box_size));
      } else {
        geoms_.emplace_back();
        std::vector<float> grid_points, grid_uv;
        if (is_grid) {
          // An ElevationGrid is an IndexedFaceSet of quads over a regular x-z grid.
          if (xdim < 0 || zdim < 0) throw lx_.fail_at(line, "ElevationGrid with a negative dimension");
          const uint64_t n = uint64_t(xdim) * uint64_t(zdim);
          if (values.size() != n) {
            throw lx_.fail_at(line, "ElevationGrid.height has " + std::to_string(values.size()) + " values, expected xDimension * zDimension = " + std::to_string(n));
          }
          grid_points.reserve(3 * n);
          if (tex < 0) grid_uv.reserve(2 * n);
          for (int32_t j = 0; j < zdim; ++j) {
            for (int32_t i = 0; i < xdim; ++i) {
              grid_points.insert(grid_points.end(), {float(i) * xspacing, values[size_t(j) * size_t(xdim) + size_t(i)], float(j) * zspacing});
              if (tex < 0) grid_uv.insert(grid_uv.end(), {xdim > 1 ? float(i) / float(xdim - 1) : 0.f, zdim > 1 ? float(j) / float(zdim - 1) : 0.f});
            }
          }
          ci = {};
          ci.line = line;
          for (int32_t j = 0; j + 1 < zdim; ++j) {
            for (int32_t i = 0; i + 1 < xdim; ++i) {
              const int32_t a = j * xdim + i;
              ci.v.insert(ci.v.end(), {a, a + xdim, a + xdim + 1, a + 1, -1});
            }
          }
          ti = ni = ki = {};
        }
        build_ifs(node, attr_line, coord, tex, nrm, col, ci, ti, ni, ki, ccw, npv, cpv, is_grid ? &grid_points : nullptr,
                  is_grid && tex < 0 ? &grid_uv : nullptr);
      }
      break;
    default: break;
  }
  nodes_.push_back(std::move(node));
  return int32_t(nodes_.size() - 1);
}

// Box: 8 corners, 12 triangles, the whole texture on each face, one normal per face.
Geom Parser::build_box(const float size[3]) {
  Geom g;
  const float x = size[0] / 2, y = size[1] / 2, z = size[2] / 2;
  for (int i = 0; i < 8; ++i) g.pos.push_back({i & 1 ? x : -x, i & 2 ? y : -y, i & 4 ? z : -z});
  g.uv = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  g.nrm = {{0, 0, 1}, {0, 0, -1}, {1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}};
  // Each face's corners counter-clockwise seen from outside, starting bottom-left of the texture.
  const uint32_t faces[6][4] = {{4, 5, 7, 6}, {1, 0, 2, 3}, {5, 1, 3, 7}, {0, 4, 6, 2}, {6, 7, 3, 2}, {0, 1, 5, 4}};
  for (uint32_t f = 0; f < 6; ++f) {
    const uint32_t* c = faces[f];
    g.tris.push_back({c[0], c[1], c[2]});
    g.tris.push_back({c[0], c[2], c[3]});
    g.uv_index.push_back({0, 1, 2});
    g.uv_index.push_back({0, 2, 3});
    g.nrm_index.push_back({f, f, f});
    g.nrm_index.push_back({f, f, f});
  }
  g.arity[4] = 6;
  return g;
}

void Parser::build_ifs(Node& node, const uint64_t attr_line[4], int32_t coord_node, int32_t tex_node, int32_t nrm_node, int32_t col_node,
                       const IndexArray& ci, const IndexArray& ti, const IndexArray& ni, const IndexArray& ki,
                       bool ccw, bool npv, bool cpv, const std::vector<float>* grid_points,
                       const std::vector<float>* grid_uv) {
  Geom& g = geoms_.back();
  const auto* coords = grid_points ? grid_points : array_of(coord_node, Kind::coordinate, "IndexedFaceSet.coord", attr_line[0]);
  const auto* texs = grid_uv ? grid_uv : array_of(tex_node, Kind::tex_coord, "IndexedFaceSet.texCoord", attr_line[1]);
  const auto* nrms = array_of(nrm_node, Kind::normal, "IndexedFaceSet.normal", attr_line[2]);
  const auto* cols = array_of(col_node, Kind::color, "IndexedFaceSet.color", attr_line[3]);
  const size_t np = coords ? coords->size() / 3 : 0;
  if (!ci.v.empty() && !coords) throw lx_.fail_at(node.line, "IndexedFaceSet has coordIndex but no coord");
  if (!grid_points) g.coord_node = coord_node;
  if (coords) {
    g.pos.resize(np);
    for (size_t i = 0; i < np; ++i) g.pos[i] = {(*coords)[3 * i], (*coords)[3 * i + 1], (*coords)[3 * i + 2]};
  }
  auto range_error = [&](const IndexArray& a, size_t k, const char* field, size_t count) {
    return lx_.fail_at(line_of(a, k), std::string(field) + " " + std::to_string(a.v[k]) + " out of range (" +
                                         (count ? "0.." + std::to_string(count - 1) : std::string("no values")) + ")");
  };
  for (size_t k = 0; k < ci.v.size(); ++k) {
    if (ci.v[k] >= 0 && size_t(ci.v[k]) >= np) throw range_error(ci, k, "coordIndex", np);
  }

  // Faces: runs of coordIndex between -1s (the last may lack its -1).
  std::vector<uint32_t> face_start;  // corner offset of each face
  std::vector<uint32_t> face_of_tri;
  std::vector<Tri> corner_tris;      // triangles of corner offsets into coordIndex
  std::vector<Vec3f> corners;
  std::vector<Tri> local;
  std::vector<uint32_t> scratch;
  bool short_faces = false;
  uint64_t small_arity[16] = {};  // a map lookup per face is measurable on big files
  for (size_t k = 0; k < ci.v.size();) {
    if (ci.v[k] == -1) { ++k; continue; }
    size_t e = k;
    while (e < ci.v.size() && ci.v[e] != -1) ++e;
    const uint32_t n = uint32_t(e - k);
    const uint32_t face = uint32_t(face_start.size());
    face_start.push_back(uint32_t(k));
    if (n < 16) ++small_arity[n]; else ++g.arity[n];
    if (n < 3) {
      short_faces = true;
    } else if (n == 3) {
      corner_tris.push_back(ccw ? Tri{uint32_t(k), uint32_t(k) + 1, uint32_t(k) + 2} : Tri{uint32_t(k), uint32_t(k) + 2, uint32_t(k) + 1});
      face_of_tri.push_back(face);
    } else {
      corners.clear();
      for (size_t c = k; c < e; ++c) corners.push_back(g.pos[size_t(ci.v[c])]);
      local.clear();
      triangulate_polygon(corners.data(), n, local, scratch);
      for (const Tri& t : local) {
        Tri c{uint32_t(k) + t[0], uint32_t(k) + t[1], uint32_t(k) + t[2]};
        if (!ccw) std::swap(c[1], c[2]);
        corner_tris.push_back(c);
        face_of_tri.push_back(face);
      }
    }
    k = e;
  }
  for (uint32_t n = 0; n < 16; ++n) if (small_arity[n]) g.arity[n] += small_arity[n];
  if (short_faces) warn_once("short faces", "faces with fewer than 3 vertices were skipped");
  g.tris.reserve(corner_tris.size());
  for (const Tri& c : corner_tris) g.tris.push_back({uint32_t(ci.v[c[0]]), uint32_t(ci.v[c[1]]), uint32_t(ci.v[c[2]])});
  const size_t nfaces = face_start.size();

  // Per-corner attribute indices: from the attribute's own index list, or coordIndex; per face
  // when *PerVertex is FALSE. A list that does not line up with coordIndex drops the attribute.
  auto corner_index = [&](const IndexArray& own, bool per_vertex, size_t count, const char* field,
                          const char* attr, std::vector<Tri>& out) -> bool {
    const bool use_own = own.present() && !own.v.empty();
    // An own per-vertex index list must have coordIndex's faces (the same -1 positions): one
    // that runs on across a face boundary would shift every later corner.
    if (use_own && per_vertex) {
      auto length = [](const std::vector<int32_t>& v) { return v.empty() || v.back() >= 0 ? v.size() : v.size() - 1; };
      bool same = length(own.v) == length(ci.v);
      for (size_t k = 0; same && k < length(ci.v); ++k) same = (own.v[k] < 0) == (ci.v[k] < 0);
      if (!same) {
        warn_once(std::string(field) + " mismatch", std::string(field) + " does not match the faces of coordIndex; " + attr + " dropped");
        return false;
      }
    }
    out.reserve(corner_tris.size());
    for (size_t t = 0; t < corner_tris.size(); ++t) {
      Tri r;
      for (int j = 0; j < 3; ++j) {
        const size_t c = corner_tris[t][j];
        size_t k = per_vertex ? c : face_of_tri[t];
        const IndexArray& src = use_own ? own : ci;
        if (!use_own && !per_vertex) {
          if (k >= count) {
            throw lx_.fail_at(node.line, std::string(attr) + " has " + std::to_string(count) + " values for " +
                                             std::to_string(nfaces) + " faces");
          }
          r[j] = uint32_t(k);
          continue;
        }
        if (k >= src.v.size() || src.v[k] < 0) {
          warn_once(std::string(field) + " mismatch", std::string(field) + " does not match the faces of coordIndex; " + attr + " dropped");
          out.clear();
          return false;
        }
        if (size_t(src.v[k]) >= count) {
          if (use_own) throw range_error(own, k, field, count);
          throw lx_.fail_at(line_of(ci, k), std::string("coordIndex ") + std::to_string(ci.v[k]) + " used as " + attr +
                                                " index is out of range (" + std::to_string(count) + " values)");
        }
        r[j] = uint32_t(src.v[k]);
      }
      out.push_back(r);
    }
    return true;
  };

  if (texs) {
    const size_t n = texs->size() / 2;
    if (corner_index(ti, true, n, "texCoordIndex", "texture coordinates", g.uv_index)) {
      g.uv.resize(n);
      for (size_t i = 0; i < n; ++i) g.uv[i] = {(*texs)[2 * i], (*texs)[2 * i + 1]};
    }
  }
  if (nrms) {
    const size_t n = nrms->size() / 3;
    if (corner_index(ni, npv, n, "normalIndex", "normals", g.nrm_index)) {
      g.nrm.resize(n);
      for (size_t i = 0; i < n; ++i) g.nrm[i] = {(*nrms)[3 * i], (*nrms)[3 * i + 1], (*nrms)[3 * i + 2]};
    }
  }
  if (cols) {
    // Colours go per vertex; per-face colours (or per-corner ones that differ at a shared vertex)
    // keep the first colour seen at each vertex, with a warning.
    const size_t n = cols->size() / 3;
    std::vector<Tri> cidx;
    if (corner_index(ki, cpv, n, "colorIndex", "colours", cidx)) {
      g.col.assign(np, Vec4f{1, 1, 1, 1});
      std::vector<int32_t> first(np, -1);
      for (size_t t = 0; t < g.tris.size(); ++t) {
        for (int j = 0; j < 3; ++j) {
          const uint32_t v = g.tris[t][j], c = cidx[t][j];
          if (first[v] < 0) {
            first[v] = int32_t(c);
            const float* rgb = cols->data() + 3 * size_t(c);
            g.col[v] = {rgb[0], rgb[1], rgb[2], 1.f};
          } else if (uint32_t(first[v]) != c) {
            const float* a = cols->data() + 3 * size_t(first[v]);
            const float* b = cols->data() + 3 * size_t(c);
            if (a[0] != b[0] || a[1] != b[1] || a[2] != b[2]) color_conflict_ = true;
          }
        }
      }
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Walking the scene graph

void Parser::walk(int32_t root, const Affine& root_xf, int root_depth) {
  // Iterative depth-first walk (an explicit stack, children pushed in reverse so Shapes are
  // emitted in file order): USE chains may nest kMaxWalkDepth deep, which as recursion would
  // overflow the stack under sanitizers.
  struct Item {
    int32_t id;
    Affine xf;
    int depth;
  };
  std::vector<Item> stack{{root, root_xf, root_depth}};
  while (!stack.empty()) {
    const Item it = std::move(stack.back());
    stack.pop_back();
    if (it.id < 0) continue;
    if (it.depth >= kMaxWalkDepth) throw Error(src_.name, "scene graph nested deeper than " + std::to_string(kMaxWalkDepth) + " through USE");
    if (++visits_ > kMaxVisits) throw Error(src_.name, "scene graph expands to more than " + std::to_string(kMaxVisits) + " node instances (DEF/USE)");
    const Node& n = nodes_[size_t(it.id)];
    switch (n.kind) {
      case Kind::group:
      case Kind::switch_:
      case Kind::lod:
      case Kind::transform: {
        const Affine child = n.kind == Kind::transform ? it.xf * transforms_[size_t(n.aux)] : it.xf;
        for (auto c = n.children.rbegin(); c != n.children.rend(); ++c) stack.push_back({*c, child, it.depth + 1});
        break;
      }
      case Kind::shape: emit_shape(n, it.xf); break;
      default:
        warn_once(std::string("stray ") + kind_name(n.kind),
                  std::string(kind_name(n.kind)) + " node outside a Shape ignored");
        break;
    }
  }
}

int32_t Parser::texture_for(const std::vector<std::string>& urls, uint64_t line) {
  // The first URL that names a local file wins; remote URLs are not fetched.
  std::string uri, path;
  bool found = false;
  for (const std::string& u0 : urls) {
    std::string u = u0;
    if (u.rfind("file://", 0) == 0) u = u.substr(7);
    if (u.empty() || u.find("://") != std::string::npos) continue;
    if (uri.empty()) uri = u;
    if (src_.dir.empty()) { path = u; found = true; uri = u; break; }
    const fs::path p = fs::path(u).is_absolute() ? fs::path(u) : (fs::path(src_.dir) / u).lexically_normal();
    std::error_code ec;
    if (fs::is_regular_file(p, ec)) { uri = u; path = p.string(); found = true; break; }
    if (path.empty()) path = p.string();
  }
  if (uri.empty()) {
    if (!urls.empty() && !urls[0].empty()) warn_once("remote " + urls[0], "line " + std::to_string(line) + ": texture url '" + printable(urls[0], 80) + "' is not a local file; texture skipped");
    return -1;
  }
  if (!found) warn_once("missing " + path, "texture file '" + printable(path, 200) + "' not found");
  const auto it = texture_of_path_.find(path);
  if (it != texture_of_path_.end()) return it->second;
  Texture t;
  t.path = path;
  t.uri = uri;
  t.mime_type = image_mime_type(uri);
  mesh_.textures.push_back(std::move(t));
  const int32_t id = int32_t(mesh_.textures.size() - 1);
  texture_of_path_[path] = id;
  return id;
}

int32_t Parser::material_for(int32_t app) {
  if (app < 0) return -1;
  const auto it = material_of_appearance_.find(app);
  if (it != material_of_appearance_.end()) return it->second;
  const Node& a = nodes_[size_t(app)];
  if (a.kind != Kind::appearance) {
    warn_once("bad appearance", "line " + std::to_string(a.line) + ": Shape.appearance is a " + kind_name(a.kind) + ", ignored");
    return material_of_appearance_[app] = -1;
  }
  Material m;
  const int32_t mat = a.children[0], tex = a.children[1];
  if (!a.def.empty()) m.name = std::string(a.def);
  if (mat >= 0 && nodes_[size_t(mat)].kind == Kind::material) {
    m.base_color = materials_[size_t(nodes_[size_t(mat)].aux)].color;
    if (m.base_color.w < 1.f) m.alpha_mode = AlphaMode::blend;  // transparency > 0
    if (m.name.empty()) m.name = std::string(nodes_[size_t(mat)].def);
  }
  if (tex >= 0 && nodes_[size_t(tex)].kind == Kind::texture) {
    m.base_color_texture = texture_for(urls_[size_t(nodes_[size_t(tex)].aux)], nodes_[size_t(tex)].line);
  }
  if (m.name.empty()) m.name = "material " + std::to_string(mesh_.materials.size() + 1);
  mesh_.materials.push_back(std::move(m));
  return material_of_appearance_[app] = int32_t(mesh_.materials.size() - 1);
}

// Appends `src` to `dst`, stealing the buffer when this is its last use and `dst` is empty (the
// common single-Shape file then costs no copy).
template <typename T>
void append(std::vector<T>& dst, std::vector<T>& src, bool last) {
  if (last && dst.empty()) dst = std::move(src);
  else dst.insert(dst.end(), src.begin(), src.end());
}

void Parser::emit_shape(const Node& shape, const Affine& xf) {
  const int32_t gid = shape.children[1];
  if (counting_) {
    if (gid >= 0 && nodes_[size_t(gid)].kind == Kind::geometry) ++uses_[size_t(nodes_[size_t(gid)].aux)];
    return;
  }
  ++shape_count_;
  if (gid < 0) return;
  if (nodes_[size_t(gid)].kind != Kind::geometry) {
    warn_once("bad geometry", "line " + std::to_string(nodes_[size_t(gid)].line) + ": Shape.geometry is a " +
                                  kind_name(nodes_[size_t(gid)].kind) + ", ignored");
    return;
  }
  Geom& g = geoms_[size_t(nodes_[size_t(gid)].aux)];
  const bool last = --uses_[size_t(nodes_[size_t(gid)].aux)] == 0;
  const int32_t material = material_for(shape.children[0]);
  if (g.tris.empty()) {  // its faces still count: a scene whose faces are all short is an error
    for (const auto& [n, c] : g.arity) report_.faces_by_arity[n] += c;
    return;
  }
  if (mesh_.positions.size() + mesh_.triangles.size() + g.pos.size() + g.tris.size() > kMaxOutput) {
    throw Error(src_.name, "scene expands to more than " + std::to_string(kMaxOutput) + " vertices and triangles (DEF/USE)");
  }
  // A textured IndexedFaceSet without texCoord gets VRML's default mapping: s along the longest
  // extent of the bounding box, t along the second, both scaled by the longest.
  if (g.uv.empty() && material >= 0 && mesh_.materials[size_t(material)].base_color_texture >= 0) {
    Vec3f lo = g.pos[0], hi = g.pos[0];
    for (const Vec3f& p : g.pos) for (int k = 0; k < 3; ++k) { lo[k] = std::min(lo[k], p[k]); hi[k] = std::max(hi[k], p[k]); }
    int ax[3] = {0, 1, 2};
    std::stable_sort(ax, ax + 3, [&](int a, int b) { return hi[a] - lo[a] > hi[b] - lo[b]; });
    const float size = hi[ax[0]] - lo[ax[0]];
    const float inv = size > 0 ? 1.f / size : 0.f;
    g.uv.reserve(g.pos.size());
    for (const Vec3f& p : g.pos) g.uv.push_back({(p[ax[0]] - lo[ax[0]]) * inv, (p[ax[1]] - lo[ax[1]]) * inv});
    g.uv_index = g.tris;
  }

  // Shapes that share a Coordinate node under the same transform share their vertices (the
  // writer emits multi-Shape meshes that way), so segment borders stay connected.
  uint32_t vbase = uint32_t(mesh_.positions.size());
  const size_t vcount_before = mesh_.positions.size();
  bool reused = false;
  if (g.coord_node >= 0) {
    BlockKey key{g.coord_node, {}};
    std::memcpy(key.second.data(), &xf.m[0][0], sizeof xf.m);
    const auto [it, inserted] = vertex_blocks_.try_emplace(key, vbase);
    if (!inserted) { vbase = it->second; reused = true; }
  }
  const size_t tbase = mesh_.triangles.size();
  const bool flip = xf.det() < 0;  // a mirroring transform turns the faces inside out
  const bool ident = xf.identity();
  if (reused) {
    // The vertices are already there.
  } else if (ident) {
    append(mesh_.positions, g.pos, last);
  } else {
    for (const Vec3f& p : g.pos) {
      const Vec3d q = xf.apply(to_double(p));
      mesh_.positions.push_back({float(q.x), float(q.y), float(q.z)});
    }
  }
  if (vbase == 0 && !flip) {
    append(mesh_.triangles, g.tris, last);
  } else {
    for (Tri t : g.tris) {
      if (flip) std::swap(t[1], t[2]);
      mesh_.triangles.push_back({t[0] + vbase, t[1] + vbase, t[2] + vbase});
    }
  }
  for (const auto& [n, c] : g.arity) report_.faces_by_arity[n] += c;

  // Attributes: back-fill earlier shapes the first time an attribute appears, and fill this shape
  // when it lacks one the mesh already has (uv (0,0), flat face normals, white).
  auto add_uv = [&](bool fill) {
    if (fill) {
      const uint32_t zero = uint32_t(mesh_.uv.values.size());
      mesh_.uv.values.push_back({0, 0});
      mesh_.uv.index.resize(mesh_.triangles.size(), Tri{zero, zero, zero});
      return;
    }
    const uint32_t b = uint32_t(mesh_.uv.values.size());
    append(mesh_.uv.values, g.uv, last);
    if (b == 0 && !flip) return append(mesh_.uv.index, g.uv_index, last);
    for (Tri t : g.uv_index) {
      if (flip) std::swap(t[1], t[2]);
      mesh_.uv.index.push_back({t[0] + b, t[1] + b, t[2] + b});
    }
  };
  const bool has_uv = !g.uv.empty();
  if (has_uv && !any_uv_) {
    any_uv_ = true;
    if (tbase > 0) {
      mesh_.uv.values.push_back({0, 0});
      mesh_.uv.index.assign(tbase, Tri{0, 0, 0});
    }
  }
  if (any_uv_) add_uv(!has_uv);

  auto face_normals = [&](size_t from, size_t to) {
    for (size_t f = from; f < to; ++f) {
      const Tri& t = mesh_.triangles[f];
      const Vec3f a = mesh_.positions[t[0]], b = mesh_.positions[t[1]], c = mesh_.positions[t[2]];
      const uint32_t i = uint32_t(mesh_.normal.values.size());
      mesh_.normal.values.push_back(normalized(cross(b - a, c - a)));
      mesh_.normal.index.push_back({i, i, i});
    }
  };
  const bool has_nrm = !g.nrm.empty();
  if (has_nrm && !any_nrm_) {
    any_nrm_ = true;
    face_normals(0, tbase);
  }
  if (any_nrm_) {
    if (!has_nrm) {
      face_normals(tbase, mesh_.triangles.size());
    } else {
      const Affine nm = xf.normal_matrix();
      const uint32_t b = uint32_t(mesh_.normal.values.size());
      if (ident) {
        append(mesh_.normal.values, g.nrm, last);
      } else {
        for (const Vec3f& n : g.nrm) {
          const Vec3d q = normalized(nm.apply(to_double(n)));
          mesh_.normal.values.push_back({float(q.x), float(q.y), float(q.z)});
        }
      }
      if (b == 0 && !flip) append(mesh_.normal.index, g.nrm_index, last);
      else for (Tri t : g.nrm_index) {
        if (flip) std::swap(t[1], t[2]);
        mesh_.normal.index.push_back({t[0] + b, t[1] + b, t[2] + b});
      }
    }
  }

  if (!g.col.empty() && !any_col_) {
    any_col_ = true;
    mesh_.colors.assign(vcount_before, Vec4f{1, 1, 1, 1});
  }
  if (any_col_) {
    if (reused) {
      if (!g.col.empty())
        for (const Tri& t : g.tris) for (uint32_t v : t) mesh_.colors[vbase + v] = g.col[v];
    } else if (g.col.empty()) {
      mesh_.colors.resize(mesh_.positions.size(), Vec4f{1, 1, 1, 1});
    } else {
      append(mesh_.colors, g.col, last);
    }
  }

  Segment seg;
  seg.name = shape.def.empty() ? "shape " + std::to_string(shape_count_) : std::string(shape.def);
  seg.material = material;
  mesh_.segments.push_back(std::move(seg));
  mesh_.face_segment.resize(mesh_.triangles.size(), int32_t(mesh_.segments.size() - 1));
}

Mesh Parser::run() {
  // Header: the first line, exactly "#VRML V2.0 utf8" (an optional UTF-8 BOM is tolerated).
  std::string_view all(lx_.p, size_t(lx_.end - lx_.p));
  if (all.substr(0, 3) == "\xEF\xBB\xBF") { all.remove_prefix(3); lx_.p += 3; }
  if (all.empty()) throw Error(src_.name, "empty file: not a VRML 2.0 file");
  const std::string_view first = all.substr(0, all.find('\n'));
  if (first.rfind("#VRML V1.0", 0) == 0) throw Error::at_line(src_.name, 1, "VRML 1.0 is not supported (only VRML 2.0 / VRML97)");
  if (first.rfind("#VRML V2.0 utf8", 0) != 0) {
    std::string_view shown = first;
    if (!shown.empty() && shown.back() == '\r') shown.remove_suffix(1);
    throw Error::at_line(src_.name, 1, "not a VRML 2.0 file: expected '#VRML V2.0 utf8', found '" + printable(shown) + "'");
  }
  parse_statements_top();
  // Two walks: the first counts each geometry's instances (so the last can hand over its buffers),
  // the second builds the mesh. The instance caps apply to both.
  uses_.assign(geoms_.size(), 0);
  counting_ = true;
  for (int32_t r : roots_) walk(r, Affine{}, 0);
  counting_ = false;
  visits_ = 0;
  for (int32_t r : roots_) walk(r, Affine{}, 0);
  if (color_conflict_) warn_once("color conflict", "per-face or per-corner colours differ at shared vertices; each vertex keeps its first colour");
  return std::move(mesh_);
}

}  // namespace

Mesh read_vrml(std::string_view bytes, const Source& src, ReadReport& report) {
  Parser p(bytes, src, report);
  return p.run();
}

// ---------------------------------------------------------------------------------------------
// Writer

namespace {

// DEF names: letters, digits, '_'; not starting with a digit.
std::string vrml_identifier(const std::string& s) {
  std::string out;
  for (char c : s) out += (std::isalnum(static_cast<unsigned char>(c)) || c == '_') ? c : '_';
  static const std::set<std::string> reserved = {"DEF", "USE", "NULL", "TRUE", "FALSE", "PROTO", "EXTERNPROTO",
                                                 "ROUTE", "TO", "IS", "eventIn", "eventOut", "field", "exposedField"};
  if (out.empty() || std::isdigit(static_cast<unsigned char>(out[0])) || reserved.count(out)) out.insert(0, "_");
  return out;
}

std::string vrml_string(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

// The values one Shape uses, renumbered from 0 in their original order (so a one-Shape mesh is
// written with its own numbering).
struct Remap {
  std::vector<uint32_t> of;    // old index -> new index (UINT32_MAX = unused)
  std::vector<uint32_t> used;  // new index -> old index
  Remap(size_t n, const std::vector<uint32_t>& faces, const std::vector<Tri>& index) : of(n, UINT32_MAX) {
    std::vector<bool> mark(n, false);
    for (uint32_t f : faces) for (uint32_t i : index[f]) mark[i] = true;
    for (size_t i = 0; i < n; ++i) {
      if (mark[i]) { of[i] = uint32_t(used.size()); used.push_back(uint32_t(i)); }
    }
  }
  Tri operator()(const Tri& t) const { return {of[t[0]], of[t[1]], of[t[2]]}; }
};

// Buffered text output; floats as the shortest text that reads back to the same float
// (std::to_chars), which is exact like %.9g but shorter and several times faster.
class Writer {
 public:
  explicit Writer(std::ostream& out) : out_(out) { buf_.reserve(kChunk + 256); }
  void text(std::string_view s) { buf_.append(s); flush_if_big(); }
  void floats(std::string_view indent, const float* v, int n) {
    char tmp[160];
    char* p = tmp;
    std::memcpy(p, indent.data(), indent.size());
    p += indent.size();
    for (int i = 0; i < n; ++i) {
      if (i) *p++ = ' ';
      p = std::to_chars(p, tmp + sizeof tmp, v[i]).ptr;
    }
    *p++ = '\n';
    buf_.append(tmp, size_t(p - tmp));
    flush_if_big();
  }
  void face(const Tri& t) {
    char tmp[64] = "      ";
    char* p = tmp + 6;
    for (uint32_t i : t) {
      p = std::to_chars(p, tmp + sizeof tmp, i).ptr;
      *p++ = ' ';
    }
    std::memcpy(p, "-1\n", 3);
    buf_.append(tmp, size_t(p + 3 - tmp));
    flush_if_big();
  }
  void flush() { out_.write(buf_.data(), std::streamsize(buf_.size())); buf_.clear(); }

 private:
  static constexpr size_t kChunk = 1 << 16;
  void flush_if_big() { if (buf_.size() > kChunk) flush(); }
  std::ostream& out_;
  std::string buf_;
};

}  // namespace

void write_vrml(const Mesh& m, const std::string& path, std::ostream& out, const WriteOptions&, WriteReport& r) {
  const fs::path out_path(path);
  const fs::path out_dir = out_path.parent_path().empty() ? fs::path(".") : out_path.parent_path();
  if (!m.tangent.empty()) r.warnings.push_back(path + ": VRML cannot store tangents; dropped");
  if (!m.face_chart.empty()) r.warnings.push_back(path + ": VRML cannot store chart ids; dropped");
  bool alpha = false;
  for (const Vec4f& c : m.colors) alpha |= c.w != 1.f;
  if (alpha) r.warnings.push_back(path + ": VRML colours have no alpha; vertex alpha dropped");
  for (const Material& mat : m.materials) {
    if (mat.normal_texture >= 0 || mat.bump_texture >= 0 || mat.occlusion_texture >= 0) {
      r.warnings.push_back(path + ": VRML holds only a base colour texture; normal/bump/occlusion maps dropped");
      break;
    }
  }

  // Texture URLs relative to the output folder; embedded images are written out beside it.
  std::vector<std::string> url(m.textures.size());
  for (size_t t = 0; t < m.textures.size(); ++t) {
    const Texture& tex = m.textures[t];
    if (!tex.data.empty()) {
      std::string ext = tex.mime_type == "image/jpeg" ? "jpg" : tex.mime_type == "image/png" ? "png" : extension_of(tex.uri);
      if (ext.empty()) ext = "png";
      const std::string name = out_path.stem().string() + "_texture" + std::to_string(t) + "." + ext;
      const std::string file = (out_dir / name).string();
      write_file_atomic(file, tex.data.data(), tex.data.size());
      r.files_written.push_back(file);
      url[t] = name;
    } else if (!tex.path.empty()) {
      std::error_code ec;
      const fs::path abs = fs::absolute(tex.path, ec);
      const fs::path rel = fs::relative(abs, fs::absolute(out_dir, ec), ec);
      url[t] = (ec || rel.empty() ? fs::path(tex.path) : rel).generic_string();
      if (!fs::exists(tex.path, ec)) r.warnings.push_back(path + ": texture file '" + tex.path + "' not found; url written anyway");
    } else {
      url[t] = tex.uri;
    }
  }

  // Faces grouped by segment, in segment order (one Shape each); a mesh without segments is one Shape.
  const size_t nseg = m.face_segment.empty() ? 1 : std::max<size_t>(m.segments.size(), 1);
  std::vector<std::vector<uint32_t>> faces(nseg);
  for (size_t f = 0; f < m.triangles.size(); ++f) faces[m.face_segment.empty() ? 0 : size_t(m.face_segment[f])].push_back(uint32_t(f));

  Writer w(out);
  w.text("#VRML V2.0 utf8\n# written by texforge\n");
  std::set<std::string> names;
  std::vector<std::string> appearance_def(m.materials.size());
  const std::string coord_id = "texforge_points", uv_id = "texforge_uv", normal_id = "texforge_normals",
                    color_id = "texforge_colors";
  names.insert({coord_id, uv_id, normal_id, color_id});
  bool coord_written = false, uv_written = false, normal_written = false, color_written = false;
  const bool uv_like_positions = !m.uv.empty() && m.uv.index == m.triangles;
  const bool normal_like_positions = !m.normal.empty() && m.normal.index == m.triangles;
  for (size_t s = 0; s < nseg; ++s) {
    if (faces[s].empty()) continue;
    const Segment* seg = s < m.segments.size() ? &m.segments[s] : nullptr;
    w.text("\n");
    if (seg && !seg->name.empty()) {
      std::string id = vrml_identifier(seg->name);
      while (!names.insert(id).second) id += "_";
      w.text("DEF " + id + " ");
    }
    w.text("Shape {\n");
    const int32_t mi = seg ? seg->material : -1;
    if (mi >= 0 && !appearance_def[size_t(mi)].empty()) {
      // Shared materials stay shared (and keep their name) through DEF/USE.
      w.text("  appearance USE " + appearance_def[size_t(mi)] + "\n");
    } else if (mi >= 0) {
      const Material& mat = m.materials[size_t(mi)];
      std::string id = vrml_identifier(mat.name.empty() ? "material_" + std::to_string(mi) : mat.name);
      while (!names.insert(id).second) id += "_";
      appearance_def[size_t(mi)] = id;
      const float rgb[3] = {mat.base_color.x, mat.base_color.y, mat.base_color.z};
      const float transparency = 1.f - mat.base_color.w;
      w.text("  appearance DEF " + id + " Appearance {\n");
      w.text("    material Material {\n      diffuseColor ");
      w.floats("", rgb, 3);
      if (mat.base_color.w != 1.f) {
        w.text("      transparency ");
        w.floats("", &transparency, 1);
      }
      w.text("    }\n");
      if (mat.base_color_texture >= 0) w.text("    texture ImageTexture { url " + vrml_string(url[size_t(mat.base_color_texture)]) + " }\n");
      w.text("  }\n");
    }
    w.text("  geometry IndexedFaceSet {\n    solid FALSE\n    ccw TRUE\n");

    // All Shapes share one Coordinate (DEF in the first, USE after), indexed as in the mesh, so
    // segment borders stay connected and vertex order and count survive a round trip; the
    // reader shares vertices between Shapes that use the same Coordinate under the same transform.
    // Per-vertex colours (and uv / normals indexed like the positions) are shared the same way.
    auto shared = [&](const char* field, const char* type, const char* list, const std::string& id, bool& written,
                      auto&& write_values) {
      if (written) {
        w.text(std::string("    ") + field + " USE " + id + "\n");
        return;
      }
      written = true;
      w.text(std::string("    ") + field + " DEF " + id + " " + type + " { " + list + " [\n");
      write_values();
      w.text("    ] }\n");
    };
    shared("coord", "Coordinate", "point", coord_id, coord_written, [&] {
      for (const Vec3f& v : m.positions) { const float p[3] = {v.x, v.y, v.z}; w.floats("      ", p, 3); }
    });
    w.text("    coordIndex [\n");
    for (uint32_t f : faces[s]) w.face(m.triangles[f]);
    w.text("    ]\n");

    if (uv_like_positions) {  // texCoordIndex defaults to coordIndex
      shared("texCoord", "TextureCoordinate", "point", uv_id, uv_written, [&] {
        for (const Vec2f& v : m.uv.values) { const float t[2] = {v.x, v.y}; w.floats("      ", t, 2); }
      });
    } else if (!m.uv.empty()) {
      const Remap uv(m.uv.values.size(), faces[s], m.uv.index);
      w.text("    texCoord TextureCoordinate { point [\n");
      for (uint32_t i : uv.used) { const float t[2] = {m.uv.values[i].x, m.uv.values[i].y}; w.floats("      ", t, 2); }
      w.text("    ] }\n    texCoordIndex [\n");
      for (uint32_t f : faces[s]) w.face(uv(m.uv.index[f]));
      w.text("    ]\n");
    }
    if (normal_like_positions) {
      shared("normal", "Normal", "vector", normal_id, normal_written, [&] {
        for (const Vec3f& v : m.normal.values) { const float n[3] = {v.x, v.y, v.z}; w.floats("      ", n, 3); }
      });
    } else if (!m.normal.empty()) {
      const Remap nr(m.normal.values.size(), faces[s], m.normal.index);
      w.text("    normal Normal { vector [\n");
      for (uint32_t i : nr.used) { const Vec3f& v = m.normal.values[i]; const float n[3] = {v.x, v.y, v.z}; w.floats("      ", n, 3); }
      w.text("    ] }\n    normalIndex [\n");
      for (uint32_t f : faces[s]) w.face(nr(m.normal.index[f]));
      w.text("    ]\n");
    }
    if (!m.colors.empty()) {
      shared("color", "Color", "color", color_id, color_written, [&] {
        for (const Vec4f& v : m.colors) { const float c[3] = {v.x, v.y, v.z}; w.floats("      ", c, 3); }
      });
    }
    w.text("  }\n}\n");
  }
  w.flush();
}

}  // namespace texforge::io::detail
