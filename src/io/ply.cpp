// PLY (Stanford polygon file format): ascii 1.0, binary_little_endian 1.0, binary_big_endian 1.0.
//   ply / format F 1.0 / comment ... / obj_info ... / element NAME COUNT / property TYPE NAME /
//   property list COUNT_TYPE ITEM_TYPE NAME / ... / end_header, then the elements in header order.
// Read: vertex x y z [nx ny nz] [red green blue [alpha]] [s t | u v | texture_u texture_v | ...];
// face vertex_indices (or vertex_index) polygons, triangulated; MeshLab's per-face `texcoord`
// list (2 floats per corner) becomes per-corner uv (welded exactly); an integer face property
// named label / segment / material_index / texnumber / ... becomes segments.
// `comment TextureFile NAME` gives one material per texture (MeshLab). Any other element or
// property is skipped (lists included), with a warning. Counts are checked against the bytes
// present before anything is allocated. Binary faces of the common layout (one `list uchar int`)
// and fixed-size vertex records take memcpy fast paths; big-endian values are byte-swapped.
// Write: binary little-endian (ascii if WriteOptions::binary is false): vertex x y z [nx ny nz]
// [red green blue alpha as uchar] [s t], face `list uchar int vertex_indices` [`texcoord` when uvs
// have seams] [int segment]; textures as `comment TextureFile` relative to the output folder
// (embedded texture bytes are written beside it). texforge also writes `comment segment I M NAME`
// so segment names and their material (index into the TextureFile list, -1 for none) survive a
// round trip.
#include <algorithm>
#include <cstring>
#include <filesystem>
#include <map>
#include <ostream>

#include "core/error.hpp"
#include "core/file.hpp"
#include "io/formats.hpp"
#include "io/polygon.hpp"
#include "io/text.hpp"
#include "io/weld.hpp"

namespace texforge::io::detail {
namespace {

namespace fs = std::filesystem;

enum class Type : uint8_t { i8, u8, i16, u16, i32, u32, f32, f64, none };
constexpr size_t kTypeSize[] = {1, 1, 2, 2, 4, 4, 4, 8, 0};
size_t size_of(Type t) { return kTypeSize[int(t)]; }
bool is_integer(Type t) { return t != Type::f32 && t != Type::f64 && t != Type::none; }

Type parse_type(std::string_view s) {
  if (s == "char" || s == "int8") return Type::i8;
  if (s == "uchar" || s == "uint8") return Type::u8;
  if (s == "short" || s == "int16") return Type::i16;
  if (s == "ushort" || s == "uint16") return Type::u16;
  if (s == "int" || s == "int32") return Type::i32;
  if (s == "uint" || s == "uint32") return Type::u32;
  if (s == "float" || s == "float32") return Type::f32;
  if (s == "double" || s == "float64") return Type::f64;
  return Type::none;
}

enum class Encoding { ascii, little, big };

// What a property feeds. Vertex roles index float slots (see VertexRole), face roles are below.
enum Role : int { skip = -1, face_indices = 100, face_texcoord, face_label, strip_indices };

struct Property {
  std::string name;
  Type type = Type::none;
  Type count_type = Type::none;  // none: scalar
  int role = skip;
  bool list() const { return count_type != Type::none; }
};

struct Element {
  std::string name;
  uint64_t count = 0;
  uint64_t line = 0;
  std::vector<Property> props;
};

struct Header {
  Encoding encoding = Encoding::ascii;
  std::vector<Element> elements;
  std::vector<std::string> texture_files;
  std::map<int64_t, std::pair<int64_t, std::string>> segment_names;  // id -> (material, name)
  size_t data_offset = 0;
  uint64_t data_line = 0;  // line number of the last header line
};

// Vertex float slots: destination arrays in VertexData.
enum VertexRole : int { vx, vy, vz, vnx, vny, vnz, vr, vg, vb, va, vu, vv, vertex_role_count };

int vertex_role(std::string_view n) {
  static const std::pair<const char*, int> names[] = {
      {"x", vx}, {"y", vy}, {"z", vz}, {"nx", vnx}, {"ny", vny}, {"nz", vnz},
      {"red", vr}, {"green", vg}, {"blue", vb}, {"alpha", va},
      {"r", vr}, {"g", vg}, {"b", vb}, {"a", va},
      {"diffuse_red", vr}, {"diffuse_green", vg}, {"diffuse_blue", vb}, {"diffuse_alpha", va},
      {"s", vu}, {"t", vv}, {"u", vu}, {"v", vv}, {"texture_u", vu}, {"texture_v", vv},
      {"texture_s", vu}, {"texture_t", vv}};
  for (const auto& [name, role] : names)
    if (n == name) return role;
  return skip;
}

bool is_label_name(std::string_view n) {
  static const char* names[] = {"label", "segment", "segment_id", "segmentation", "material_index", "material",
                                "texnumber", "part", "part_id", "group", "region"};
  for (const char* name : names)
    if (n == name) return true;
  return false;
}

// ---------------------------------------------------------------------------------------------
// Header

Header parse_header(std::string_view bytes, const Source& src, ReadReport& report) {
  LineCursor cur(bytes);
  std::string_view line;
  auto fail = [&](const std::string& what) { return Error::at_line(src.name, cur.line_number(), what); };
  if (bytes.empty()) throw Error(src.name, "empty file: expected a PLY header");
  cur.next(line);
  if (line != "ply") throw fail("not a PLY file: expected 'ply', found '" + printable(line) + "'");

  Header h;
  bool have_format = false, ended = false;
  size_t unknown_lines = 0;
  uint64_t first_unknown_line = 0;
  std::string first_unknown;
  while (cur.next(line)) {
    std::string_view rest = line;
    const std::string_view key = take_token(rest);
    if (key.empty()) continue;
    if (key == "end_header") {
      ended = true;
      break;
    }
    if (key == "comment" || key == "obj_info") {
      if (key == "comment") {
        std::string_view r = rest;
        const std::string_view what = take_token(r);
        skip_space(r);
        while (!r.empty() && is_space(r.back())) r.remove_suffix(1);
        if ((what == "TextureFile" || what == "texturefile") && !r.empty()) h.texture_files.emplace_back(r);
        int64_t id = 0, material = -1;
        if (what == "segment" && take_number(r, id) && take_number(r, material)) {
          skip_space(r);
          h.segment_names[id] = {material, std::string(r)};
        }
      }
      continue;
    }
    if (key == "format") {
      const std::string_view f = take_token(rest);
      const std::string_view version = take_token(rest);
      if (f == "ascii") h.encoding = Encoding::ascii;
      else if (f == "binary_little_endian") h.encoding = Encoding::little;
      else if (f == "binary_big_endian") h.encoding = Encoding::big;
      else throw fail("unsupported PLY format '" + printable(f) + "'");
      if (version != "1.0" && version != "1") throw fail("unsupported PLY version '" + printable(version) + "'");
      have_format = true;
      continue;
    }
    if (key == "element") {
      Element e;
      e.name = std::string(take_token(rest));
      e.line = cur.line_number();
      if (e.name.empty() || !take_number(rest, e.count) || !at_end(rest)) throw fail("expected 'element NAME COUNT'");
      for (const Element& o : h.elements)
        if (o.name == e.name) throw fail("element '" + printable(e.name) + "' declared twice");
      h.elements.push_back(std::move(e));
      continue;
    }
    if (key == "property") {
      if (h.elements.empty()) throw fail("property before any element");
      Property p;
      std::string_view t = take_token(rest);
      if (t == "list") {
        const std::string_view ct = take_token(rest);
        p.count_type = parse_type(ct);
        if (p.count_type == Type::none) throw fail("unknown property type '" + printable(ct) + "'");
        if (!is_integer(p.count_type)) throw fail("list count type must be an integer, not '" + printable(ct) + "'");
        t = take_token(rest);
      }
      p.type = parse_type(t);
      if (p.type == Type::none) throw fail("unknown property type '" + printable(t) + "'");
      p.name = std::string(take_token(rest));
      if (p.name.empty() || !at_end(rest)) throw fail("expected 'property TYPE NAME'");
      h.elements.back().props.push_back(std::move(p));
      continue;
    }
    // Not a PLY keyword (Blender 2.4x wrote "Created by Blender ..."): skipped, as other readers do.
    if (unknown_lines >= 100) throw fail("header has no end_header line (100 lines that are not PLY header keywords)");
    if (unknown_lines++ == 0) {
      first_unknown_line = cur.line_number();
      first_unknown = printable(line, 60);
    }
  }
  if (unknown_lines) {
    report.warnings.push_back(src.name + ":" + std::to_string(first_unknown_line) + ": header line '" + first_unknown +
                              "' is not a PLY keyword; skipped" +
                              (unknown_lines > 1 ? " (and " + std::to_string(unknown_lines - 1) + " more such lines)" : std::string()));
  }
  if (!ended) throw fail("header has no end_header line");
  if (!have_format) throw fail("header has no format line");
  h.data_offset = cur.offset(bytes.data());
  h.data_line = cur.line_number();

  // Roles, and the header checks that need the whole element.
  for (Element& e : h.elements) {
    auto fail_e = [&](const std::string& what) { return Error::at_line(src.name, e.line, what); };
    std::vector<std::string> ignored;
    if (e.name == "vertex") {
      if (e.count >= 0xffffffffull) throw fail_e("too many vertices (" + std::to_string(e.count) + ")");
      bool seen[vertex_role_count] = {};
      for (Property& p : e.props) {
        const int r = vertex_role(p.name);
        if (r == skip || p.list() || seen[r]) {
          ignored.push_back(p.name);
          continue;
        }
        p.role = r;
        seen[r] = true;
      }
      for (int r : {vx, vy, vz})
        if (!seen[r]) throw fail_e(std::string("vertex element has no '") + "xyz"[r] + "' property");
      // Partial groups (nx without nz, u without v, red without blue) are dropped.
      auto drop_partial = [&](std::initializer_list<int> group, const char* what) {
        bool all = true, any = false;
        for (int r : group) all &= seen[r], any |= seen[r];
        if (all || !any) return;
        for (Property& p : e.props)
          for (int r : group)
            if (p.role == r) p.role = skip;
        report.warnings.push_back(src.name + ": incomplete vertex " + what + " properties ignored");
      };
      drop_partial({vnx, vny, vnz}, "normal");
      drop_partial({vr, vg, vb}, "colour");
      drop_partial({vu, vv}, "uv");
      // Alpha only goes with a complete colour (red without green was dropped just above).
      if (!(seen[vr] && seen[vg] && seen[vb]) && seen[va])
        for (Property& p : e.props)
          if (p.role == va) p.role = skip;
    } else if (e.name == "face") {
      if (e.count >= 0xffffffffull) throw fail_e("too many faces (" + std::to_string(e.count) + ")");
      bool idx = false, tc = false, label = false;
      for (Property& p : e.props) {
        if (!idx && p.list() && (p.name == "vertex_indices" || p.name == "vertex_index")) {
          if (!is_integer(p.type)) throw fail_e("face vertex indices must be integers");
          p.role = face_indices;
          idx = true;
        } else if (!tc && p.list() && (p.name == "texcoord" || p.name == "texcoords")) {
          p.role = face_texcoord;
          tc = true;
        } else if (!label && !p.list() && is_integer(p.type) && is_label_name(p.name)) {
          p.role = face_label;
          label = true;
        } else {
          ignored.push_back(p.name);
        }
      }
      if (!idx) throw fail_e("face element has no 'vertex_indices' list");
    } else if (e.name == "tristrips") {
      // Stanford-era scans: triangle strips, -1 restarts a strip.
      bool idx = false;
      for (Property& p : e.props) {
        if (!idx && p.list() && (p.name == "vertex_indices" || p.name == "vertex_index")) {
          if (!is_integer(p.type)) throw fail_e("tristrips vertex indices must be integers");
          p.role = strip_indices;
          idx = true;
        } else {
          ignored.push_back(p.name);
        }
      }
      if (!idx) throw fail_e("tristrips element has no 'vertex_indices' list");
    } else if (e.count > 0) {
      report.warnings.push_back(src.name + ": element '" + printable(e.name) + "' ignored");
    }
    if (!ignored.empty()) {
      std::string names;
      for (const std::string& n : ignored) {
        if (!names.empty()) names += ' ';
        names += printable(n);
      }
      report.warnings.push_back(src.name + ": " + printable(e.name) + " properties ignored: " + names);
    }
  }

  // Never trust a count: the smallest encoding of every element must fit in the bytes present.
  const uint64_t available = bytes.size() - h.data_offset;
  uint64_t need = 0;
  for (const Element& e : h.elements) {
    uint64_t item = 0;
    for (const Property& p : e.props)
      item += h.encoding == Encoding::ascii ? 2 : size_of(p.list() ? p.count_type : p.type);
    if (item == 0) continue;
    const uint64_t slack = h.encoding == Encoding::ascii ? 1 : 0;  // last value may lack a newline
    if (e.count > (available + slack - need) / item) {
      throw Error::at_line(src.name, e.line,
                           "element '" + printable(e.name) + "' count " + std::to_string(e.count) + " needs at least " +
                               std::to_string(e.count) + " x " + std::to_string(item) + " bytes, only " +
                               (need == 0 ? std::to_string(available) + " follow the header"
                                          : std::to_string(available - need) + " remain after the elements before it"));
    }
    need += e.count * item;
  }
  return h;
}

// ---------------------------------------------------------------------------------------------
// Cursors: one interface over ascii tokens and binary values, so the element loops are written
// once. Binary values are loaded with memcpy (any alignment), byte-swapped for big-endian.

inline uint16_t bswap(uint16_t v) { return __builtin_bswap16(v); }
inline uint32_t bswap(uint32_t v) { return __builtin_bswap32(v); }
inline uint64_t bswap(uint64_t v) { return __builtin_bswap64(v); }

template <bool Swap, typename T>
inline T load(const uint8_t* p) {
  T v;
  if constexpr (sizeof(T) == 1 || !Swap) {
    std::memcpy(&v, p, sizeof(T));
  } else {
    using U = std::conditional_t<sizeof(T) == 2, uint16_t, std::conditional_t<sizeof(T) == 4, uint32_t, uint64_t>>;
    U u;
    std::memcpy(&u, p, sizeof(T));
    u = bswap(u);
    std::memcpy(&v, &u, sizeof(T));
  }
  return v;
}

template <bool Swap, typename R>
inline R load_as(Type t, const uint8_t* p) {
  switch (t) {
    case Type::i8: return R(load<Swap, int8_t>(p));
    case Type::u8: return R(load<Swap, uint8_t>(p));
    case Type::i16: return R(load<Swap, int16_t>(p));
    case Type::u16: return R(load<Swap, uint16_t>(p));
    case Type::i32: return R(load<Swap, int32_t>(p));
    case Type::u32: return R(load<Swap, uint32_t>(p));
    case Type::f32: return R(load<Swap, float>(p));
    case Type::f64: return R(load<Swap, double>(p));
    case Type::none: break;
  }
  return R(0);
}

// Context for messages: which element item is being read.
struct ItemContext {
  const std::string* file;
  const Element* element = nullptr;
  uint64_t item = 0;
  std::string truncated() const {
    return "file ends after " + std::to_string(item) + " of " + std::to_string(element->count) + " '" +
           printable(element->name) + "' elements";
  }
};

template <bool Swap>
struct BinaryCursor {
  const uint8_t* base;
  const uint8_t* p;
  const uint8_t* end;
  ItemContext ctx;
  const uint8_t* item_start = nullptr;

  void begin_item(uint64_t i) {
    ctx.item = i;
    item_start = p;
  }
  void end_item() {}
  Error error(const std::string& what, const uint8_t* at) const { return Error::at_byte(*ctx.file, uint64_t(at - base), what); }
  Error error_here(const std::string& what) const { return error(what, p); }
  Error truncated() const { return error(ctx.truncated(), item_start); }
  void need(size_t n) const {
    if (size_t(end - p) < n) throw truncated();
  }
  double real(Type t) {
    need(size_of(t));
    const double v = load_as<Swap, double>(t, p);
    p += size_of(t);
    return v;
  }
  float real_f(Type t) {
    need(size_of(t));
    const float v = t == Type::f32 ? load<Swap, float>(p) : load_as<Swap, float>(t, p);
    p += size_of(t);
    return v;
  }
  int64_t integer(Type t) {
    need(size_of(t));
    const int64_t v = load_as<Swap, int64_t>(t, p);
    p += size_of(t);
    return v;
  }
  // A list count, checked against the bytes its items need.
  uint64_t list_count(const Property& prop) {
    const uint8_t* at = p;
    const int64_t n = integer(prop.count_type);
    if (n < 0) throw error("negative list count " + std::to_string(n) + " for '" + printable(prop.name) + "'", at);
    if (uint64_t(n) > uint64_t(end - p) / size_of(prop.type)) {
      throw error("list count " + std::to_string(n) + " for '" + printable(prop.name) + "' exceeds the rest of the file", at);
    }
    return uint64_t(n);
  }
  void skip(Type t, uint64_t n) {
    need(size_t(n * size_of(t)));  // list_count already bounded n
    p += n * size_of(t);
  }
  uint64_t position() const { return uint64_t(p - base); }
};

// An ascii element item is one line (blank lines between items are allowed): a row with too few
// or too many values is an error naming its line, never a token stream running on into the next
// row (which would shift every later value silently).
struct AsciiCursor {
  const char* p;
  const char* end;
  uint64_t line;
  ItemContext ctx;
  uint64_t token_line = line;  // line of the last token read: where a truncated item is
  uint64_t values = 0;         // values read in the current item

  void begin_item(uint64_t i) {
    ctx.item = i;
    values = 0;
    while (p < end && (is_space(*p) || *p == '\n')) {
      if (*p == '\n') ++line;
      ++p;
    }
  }
  // The rest of the item's line must be blank.
  void end_item() {
    while (p < end && is_space(*p)) ++p;
    if (p < end && *p != '\n') [[unlikely]] long_row();
  }
  [[noreturn]] [[gnu::noinline]] [[gnu::cold]] void long_row() {
    {
      const char* b = p;
      while (p < end && !is_space(*p) && *p != '\n') ++p;
      throw error_here("'" + printable(ctx.element->name) + "' element " + std::to_string(ctx.item) +
                       " has too many values on its line (expected " + std::to_string(values) + ", then found '" +
                       printable(std::string_view(b, size_t(p - b))) + "')");
    }
  }
  std::string expected() const {
    uint64_t n = 0;
    for (const Property& q : ctx.element->props) {
      if (q.list()) return "its lists need more";
      ++n;
    }
    return "expected " + std::to_string(n);
  }
  Error error_here(const std::string& what) const { return Error::at_line(*ctx.file, line, what); }
  Error truncated() const { return Error::at_line(*ctx.file, token_line, ctx.truncated()); }
  // A row cut short by the end of the file is a truncated file; otherwise a short row.
  [[noreturn]] [[gnu::noinline]] [[gnu::cold]] void short_row() const {
    if (p >= end) throw truncated();
    const char* q = p;
    while (q < end && (is_space(*q) || *q == '\n')) ++q;
    if (q == end) throw truncated();
    throw error_here("'" + printable(ctx.element->name) + "' element " + std::to_string(ctx.item) +
                     " has too few values on its line (" + std::to_string(values) + ", " + expected() + ")");
  }
  // Skips blanks up to the next value of this item's line.
  [[gnu::always_inline]] void to_value() {
    while (p < end && is_space(*p)) ++p;
    if (p >= end || *p == '\n') [[unlikely]] short_row();
    token_line = line;
    ++values;
  }
  std::string_view token() {
    to_value();
    const char* b = p;
    while (p < end && !is_space(*p) && *p != '\n') ++p;
    return {b, size_t(p - b)};
  }
  template <typename T>
  T number(Type t) {
    // Parse straight from the buffer (one scan), then require a separator after the number.
    to_value();
    const char* b = p < end && *p == '+' ? p + 1 : p;
    T v{};
    const auto res = std::from_chars(b, end, v);
    if (res.ec == std::errc() && (b == p || *b != '-') && (res.ptr == end || is_space(*res.ptr) || *res.ptr == '\n')) {
      p = res.ptr;
      return v;
    }
    (void)t;
    bad_number();
  }
  [[noreturn]] [[gnu::noinline]] [[gnu::cold]] void bad_number() {
    const char* s = p;
    while (p < end && !is_space(*p) && *p != '\n') ++p;
    throw error_here("bad number '" + printable(std::string_view(s, size_t(p - s))) + "' in '" +
                     printable(ctx.element->name) + "' element " + std::to_string(ctx.item));
  }
  double real(Type t) { return is_integer(t) ? double(number<int64_t>(t)) : number<double>(t); }
  float real_f(Type t) {
    if (t == Type::f32) return number<float>(t);
    return float(real(t));
  }
  int64_t integer(Type t) {
    if (!is_integer(t)) return int64_t(number<double>(t));
    return number<int64_t>(t);
  }
  uint64_t list_count(const Property& prop) {
    const int64_t n = integer(prop.count_type);
    if (n < 0) throw error_here("negative list count " + std::to_string(n) + " for '" + printable(prop.name) + "'");
    if (uint64_t(n) > uint64_t(end - p) / 2 + 1) {
      throw error_here("list count " + std::to_string(n) + " for '" + printable(prop.name) + "' exceeds the rest of the file");
    }
    return uint64_t(n);
  }
  void skip(Type, uint64_t n) {
    for (uint64_t i = 0; i < n; ++i) token();
  }
  uint64_t position() const { return line; }
  // The line of the first non-blank byte after the last element, 0 if none (binary cursors
  // report trailing bytes instead).
  uint64_t trailing_line() const {
    uint64_t l = line;
    for (const char* q = p; q < end; ++q) {
      if (*q == '\n') ++l;
      else if (!is_space(*q)) return l;
    }
    return 0;
  }
};

// ---------------------------------------------------------------------------------------------
// Destinations

struct VertexData {
  std::vector<Vec3f> positions, normals;
  std::vector<Vec4f> colors;
  std::vector<Vec2f> uvs;
  float* slot[vertex_role_count] = {};  // base pointer per role
  size_t stride[vertex_role_count] = {};
  float scale[vertex_role_count] = {};  // divisor: 255 for uchar colours, else 1
};

// Integer colours are 0..255 (0..65535 for 16-bit types); dividing (not multiplying by 1/255)
// makes uchar -> float -> uchar -> float exact.
float color_divisor(Type t) {
  switch (t) {
    case Type::u16:
    case Type::i16: return 65535.f;
    case Type::f32:
    case Type::f64: return 1.f;
    default: return 255.f;
  }
}

void prepare_vertices(const Element& e, VertexData& d) {
  const size_t n = size_t(e.count);
  bool has[vertex_role_count] = {};
  for (const Property& p : e.props)
    if (p.role != skip) has[p.role] = true;
  d.positions.resize(n);
  // An array exists when any of its properties is read, so no slot below is ever null in use.
  if (has[vnx] || has[vny] || has[vnz]) d.normals.resize(n);
  if (has[vr] || has[vg] || has[vb] || has[va]) d.colors.assign(n, Vec4f{0, 0, 0, 1});
  if (has[vu] || has[vv]) d.uvs.resize(n);
  // Slots only for arrays that exist: offsetting a null data() pointer is undefined behaviour.
  auto slot = [](auto& values, int k) {
    return values.empty() ? nullptr : reinterpret_cast<float*>(values.data()) + k;
  };
  for (int k = 0; k < 3; ++k) {
    d.slot[vx + k] = slot(d.positions, k), d.stride[vx + k] = 3, d.scale[vx + k] = 1;
    d.slot[vnx + k] = slot(d.normals, k), d.stride[vnx + k] = 3, d.scale[vnx + k] = 1;
  }
  for (int k = 0; k < 4; ++k) d.slot[vr + k] = slot(d.colors, k), d.stride[vr + k] = 4;
  for (int k = 0; k < 2; ++k) d.slot[vu + k] = slot(d.uvs, k), d.stride[vu + k] = 2, d.scale[vu + k] = 1;
  for (const Property& p : e.props)
    if (p.role >= vr && p.role <= va) d.scale[p.role] = color_divisor(p.type);
}

template <class Cur>
void read_vertices(Cur& c, const Element& e, VertexData& d) {
  for (uint64_t v = 0; v < e.count; ++v) {
    c.begin_item(v);
    for (const Property& p : e.props) {
      if (p.role == skip) {
        if (p.list()) c.skip(p.type, c.list_count(p));
        else c.skip(p.type, 1);
        continue;
      }
      const float x = c.real_f(p.type);
      d.slot[p.role][v * d.stride[p.role]] = x / d.scale[p.role];
    }
    c.end_item();
  }
}

// Fast path: a binary vertex element without lists has a fixed stride.
template <bool Swap>
void read_vertices_fixed(BinaryCursor<Swap>& c, const Element& e, VertexData& d) {
  struct Plan {
    size_t offset;
    Type type;
    float* dst;
    size_t stride;
    float scale;
  };
  std::vector<Plan> plan;
  size_t stride = 0;
  for (const Property& p : e.props) {
    if (p.role != skip) plan.push_back({stride, p.type, d.slot[p.role], d.stride[p.role], d.scale[p.role]});
    stride += size_of(p.type);
  }
  const size_t have = size_t(c.end - c.p) / stride;
  if (have < e.count) {
    c.p += have * stride;
    c.begin_item(have);
    throw c.truncated();
  }
  const uint8_t* base = c.p;
  const bool xyz_first = !Swap && plan.size() >= 3 && plan[0].offset == 0 && plan[1].offset == 4 &&
                         plan[2].offset == 8 && plan[0].dst == d.slot[vx] && plan[1].dst == d.slot[vy] &&
                         plan[2].dst == d.slot[vz] && plan[0].type == Type::f32 && plan[1].type == Type::f32 &&
                         plan[2].type == Type::f32;
  const size_t first = xyz_first ? 3 : 0;
  for (size_t v = 0; v < e.count; ++v) {
    const uint8_t* item = base + v * stride;
    if (xyz_first) std::memcpy(&d.positions[v], item, 12);
    for (size_t k = first; k < plan.size(); ++k) {
      const Plan& q = plan[k];
      const float x = q.type == Type::f32 ? load<Swap, float>(item + q.offset) : load_as<Swap, float>(q.type, item + q.offset);
      q.dst[v * q.stride] = x / q.scale;
    }
  }
  c.p = base + e.count * stride;
}

struct Deferred {
  size_t first_triangle;
  size_t corner_begin;
  uint32_t n;
};

struct FaceData {
  uint32_t nv = 0;
  std::vector<Tri> triangles;
  std::vector<Tri> uv_index;           // per triangle, when texcoord lists exist
  std::vector<int64_t> labels;         // per triangle, when a label property exists
  std::vector<uint32_t> poly_corners;  // polygons (n > 3), triangulated once positions are known
  std::vector<uint32_t> poly_uv;
  std::vector<Deferred> polygons;
  uint64_t arity_small[16] = {};
  std::map<uint32_t, uint64_t> arity_big;
  bool texcoord = false, label = false;
  bool missing_texcoord = false;
  uint64_t strip_triangles = 0;
  ExactWelder<Vec2f> uv_weld{0};
};

template <class Cur>
void read_faces_from(Cur& c, const Element& e, FaceData& f, uint64_t first);

// Fast path: binary faces whose only property is `list COUNT int|uint vertex_indices` (COUNT is
// usually uchar; any integer type works).
template <bool Swap>
bool read_faces_fast(BinaryCursor<Swap>& c, const Element& e, FaceData& f) {
  if (e.props.size() != 1 || (e.props[0].type != Type::i32 && e.props[0].type != Type::u32)) return false;
  const Type count_type = e.props[0].count_type;
  const size_t count_size = size_of(count_type);
  const bool is_signed = e.props[0].type == Type::i32;
  f.triangles.reserve(size_t(e.count));
  const uint8_t* p = c.p;
  const uint8_t* end = c.end;
  const uint32_t nv = f.nv;
  uint32_t poly[255];
  for (uint64_t i = 0; i < e.count; ++i) {
    if (size_t(end - p) < count_size) {
      c.p = p;
      c.begin_item(i);
      throw c.truncated();
    }
    const int64_t count = count_type == Type::u8 ? int64_t(*p) : load_as<Swap, int64_t>(count_type, p);
    if (count < 0) throw c.error("negative list count " + std::to_string(count) + " for 'vertex_indices'", p);
    if (uint64_t(count) > (size_t(end - p) - count_size) / 4) {
      throw c.error("list count " + std::to_string(count) + " for 'vertex_indices' exceeds the rest of the file", p);
    }
    if (count > 255) {  // rare: leave big polygons to the general loop
      c.p = p;
      read_faces_from(c, e, f, i);
      return true;
    }
    const auto n = uint32_t(count);
    p += count_size - 1;  // the loop below was written for a 1-byte count
    std::memcpy(poly, p + 1, 4 * size_t(n));
    if constexpr (Swap)
      for (uint32_t k = 0; k < n; ++k) poly[k] = bswap(poly[k]);
    for (uint32_t k = 0; k < n; ++k) {
      if (poly[k] >= nv) {
        const int64_t shown = is_signed ? int64_t(int32_t(poly[k])) : int64_t(poly[k]);
        throw c.error("vertex index " + std::to_string(shown) + " out of range" +
                          (nv ? " (0.." + std::to_string(nv - 1) + ")" : " (no vertices)"),
                      p + 1 + 4 * k);
      }
    }
    p += 1 + 4 * size_t(n);
    ++f.arity_small[n < 16 ? n : 0];
    if (n == 3) {
      f.triangles.push_back({poly[0], poly[1], poly[2]});
    } else if (n > 3) {
      if (n >= 16) ++f.arity_big[n];
      f.polygons.push_back({f.triangles.size(), f.poly_corners.size(), n});
      f.poly_corners.insert(f.poly_corners.end(), poly, poly + n);
      f.triangles.resize(f.triangles.size() + n - 2);
    }
  }
  c.p = p;
  return true;
}

// The general face loop, from item `first` on (the fast path hands over mid-element).
template <class Cur>
void read_faces_from(Cur& c, const Element& e, FaceData& f, uint64_t first) {
  std::vector<uint32_t> poly;
  std::vector<float> tc;
  std::vector<uint32_t> tc_ids;
  f.triangles.reserve(size_t(e.count));
  if (f.texcoord && first == 0 && f.uv_weld.size() == 0) f.uv_weld = ExactWelder<Vec2f>(size_t(e.count));
  for (uint64_t i = first; i < e.count; ++i) {
    c.begin_item(i);
    poly.clear();
    tc.clear();
    int64_t label = 0;
    bool have_tc = false;
    for (const Property& p : e.props) {
      switch (p.role) {
        case face_indices: {
          const uint64_t n = c.list_count(p);
          for (uint64_t k = 0; k < n; ++k) {
            const int64_t idx = c.integer(p.type);
            if (idx < 0 || uint64_t(idx) >= f.nv) {
              throw c.error_here("vertex index " + std::to_string(idx) + " out of range" +
                                 (f.nv ? " (0.." + std::to_string(f.nv - 1) + ")" : " (no vertices)"));
            }
            poly.push_back(uint32_t(idx));
          }
          break;
        }
        case face_texcoord: {
          const uint64_t n = c.list_count(p);
          for (uint64_t k = 0; k < n; ++k) tc.push_back(c.real_f(p.type));
          have_tc = true;
          break;
        }
        case face_label: label = c.integer(p.type); break;
        default:
          if (p.list()) c.skip(p.type, c.list_count(p));
          else c.skip(p.type, 1);
      }
    }
    c.end_item();
    const uint32_t n = uint32_t(poly.size());
    ++f.arity_small[n < 16 ? n : 0];
    if (n >= 16) ++f.arity_big[n];
    if (n < 3) continue;
    if (f.texcoord) {
      if (have_tc && tc.size() != 2 * size_t(n) && !tc.empty()) {
        throw c.error_here("face " + std::to_string(i) + " has " + std::to_string(tc.size()) + " texcoord values for " +
                           std::to_string(n) + " corners");
      }
      if (tc.empty()) {
        tc.assign(2 * size_t(n), 0.f);
        f.missing_texcoord = true;
      }
      tc_ids.resize(n);
      for (uint32_t k = 0; k < n; ++k) {
        tc_ids[k] = f.uv_weld.insert(Vec2f{tc[2 * k], tc[2 * k + 1]});
      }
    }
    const size_t tris = n - 2;
    if (n == 3) {
      f.triangles.push_back({poly[0], poly[1], poly[2]});
      if (f.texcoord) f.uv_index.push_back({tc_ids[0], tc_ids[1], tc_ids[2]});
    } else {
      f.polygons.push_back({f.triangles.size(), f.poly_corners.size(), n});
      f.poly_corners.insert(f.poly_corners.end(), poly.begin(), poly.end());
      f.triangles.resize(f.triangles.size() + tris);
      if (f.texcoord) {
        f.poly_uv.insert(f.poly_uv.end(), tc_ids.begin(), tc_ids.end());
        f.uv_index.resize(f.triangles.size());
      }
    }
    if (f.label) f.labels.insert(f.labels.end(), tris, label);
  }
}

// Triangle strips: within a strip, triangle k is (s[k], s[k+1], s[k+2]) with every other one
// flipped so all keep the strip's winding; -1 ends a strip; degenerate triangles (a repeated
// index, which strips use to turn corners) are dropped.
void add_strip(const uint32_t* s, size_t n, FaceData& f) {
  for (size_t k = 0; k + 2 < n; ++k) {
    const uint32_t a = s[k], b = s[k + 1], c = s[k + 2];
    if (a == b || b == c || a == c) continue;
    f.triangles.push_back(k % 2 == 0 ? Tri{a, b, c} : Tri{b, a, c});
    ++f.arity_small[3];
    ++f.strip_triangles;
  }
}

template <class Cur>
void read_strips(Cur& c, const Element& e, FaceData& f) {
  std::vector<uint32_t> strip;
  const size_t before = f.triangles.size();
  for (uint64_t i = 0; i < e.count; ++i) {
    c.begin_item(i);
    for (const Property& p : e.props) {
      if (p.role != strip_indices) {
        c.skip(p.type, p.list() ? c.list_count(p) : 1);
        continue;
      }
      const uint64_t n = c.list_count(p);
      strip.clear();
      for (uint64_t k = 0; k < n; ++k) {
        const int64_t idx = c.integer(p.type);
        if (idx == -1) {
          add_strip(strip.data(), strip.size(), f);
          strip.clear();
          continue;
        }
        if (idx < 0 || uint64_t(idx) >= f.nv) {
          throw c.error_here("vertex index " + std::to_string(idx) + " out of range" +
                             (f.nv ? " (0.." + std::to_string(f.nv - 1) + ")" : " (no vertices)"));
        }
        strip.push_back(uint32_t(idx));
      }
      add_strip(strip.data(), strip.size(), f);
    }
    c.end_item();
  }
  // Faces read from other elements may carry texcoords or labels: strips have none.
  const size_t added = f.triangles.size() - before;
  if (f.texcoord && added) {
    const uint32_t zero = f.uv_weld.insert(Vec2f{0.f, 0.f});
    f.uv_index.insert(f.uv_index.end(), added, Tri{zero, zero, zero});
    f.missing_texcoord = true;
  }
  if (f.label) f.labels.insert(f.labels.end(), added, 0);
}

template <class Cur>
void skip_element(Cur& c, const Element& e) {
  bool fixed = true;
  size_t stride = 0;
  for (const Property& p : e.props) fixed &= !p.list(), stride += size_of(p.type);
  if constexpr (!std::is_same_v<Cur, AsciiCursor>) {
    if (fixed) {
      c.begin_item(0);
      const size_t have = stride ? size_t(c.end - c.p) / stride : e.count;
      if (have < e.count) {
        c.p += have * stride;
        c.begin_item(have);
        throw c.truncated();
      }
      c.p += e.count * stride;
      return;
    }
  }
  if (e.props.empty()) return;
  for (uint64_t i = 0; i < e.count; ++i) {
    c.begin_item(i);
    for (const Property& p : e.props) c.skip(p.type, p.list() ? c.list_count(p) : 1);
    c.end_item();
  }
}

template <class Cur>
void read_body(Cur& c, const Header& h, VertexData& vd, FaceData& fd) {
  for (const Element& e : h.elements) {
    c.ctx.element = &e;
    if (e.name == "vertex") {
      prepare_vertices(e, vd);
      bool fixed = !std::is_same_v<Cur, AsciiCursor>;
      for (const Property& p : e.props) fixed &= !p.list();
      if constexpr (!std::is_same_v<Cur, AsciiCursor>) {
        if (fixed) {
          read_vertices_fixed(c, e, vd);
          continue;
        }
      }
      read_vertices(c, e, vd);
    } else if (e.name == "face") {
      if constexpr (!std::is_same_v<Cur, AsciiCursor>) {
        if (read_faces_fast(c, e, fd)) continue;
      }
      read_faces_from(c, e, fd, 0);
    } else if (e.name == "tristrips") {
      read_strips(c, e, fd);
    } else {
      skip_element(c, e);
    }
  }
}

// Labels per triangle -> Mesh::segments + face_segment.
void build_segments(Mesh& m, const Header& h, const std::vector<int64_t>& labels, const std::string& label_name) {
  const int32_t nmat = int32_t(m.materials.size());
  auto material_for = [&](int64_t value) -> int32_t {
    if (auto it = h.segment_names.find(value); it != h.segment_names.end())
      return it->second.first >= 0 && it->second.first < nmat ? int32_t(it->second.first) : -1;
    if (label_name == "texnumber" || label_name == "material_index" || label_name == "material")
      return value >= 0 && value < nmat ? int32_t(value) : -1;
    return nmat == 1 ? 0 : -1;
  };
  auto name_for = [&](int64_t value) {
    if (auto it = h.segment_names.find(value); it != h.segment_names.end()) return it->second.second;
    return label_name + " " + std::to_string(value);
  };
  if (labels.empty()) return;
  const auto [lo, hi] = std::minmax_element(labels.begin(), labels.end());
  const int64_t named = h.segment_names.empty() ? 0 : h.segment_names.rbegin()->first + 1;
  m.face_segment.resize(labels.size());
  if (*lo >= 0 && (*hi < 4096 || *hi < named)) {
    // Small non-negative labels: segment i is label i, so ids survive a round trip.
    const int64_t count = std::max(*hi + 1, std::min<int64_t>(named, 4096));
    for (int64_t v = 0; v < count; ++v) m.segments.push_back({name_for(v), material_for(v)});
    for (size_t t = 0; t < labels.size(); ++t) m.face_segment[t] = int32_t(labels[t]);
    return;
  }
  std::vector<int64_t> values(labels);
  std::sort(values.begin(), values.end());
  values.erase(std::unique(values.begin(), values.end()), values.end());
  for (int64_t v : values) m.segments.push_back({name_for(v), material_for(v)});
  for (size_t t = 0; t < labels.size(); ++t)
    m.face_segment[t] = int32_t(std::lower_bound(values.begin(), values.end(), labels[t]) - values.begin());
}

}  // namespace

Mesh read_ply(std::string_view bytes, const Source& src, ReadReport& report) {
  const Header h = parse_header(bytes, src, report);
  const Element* vertex_el = nullptr;
  const Element* face_el = nullptr;
  std::string label_name;
  for (const Element& e : h.elements) {
    if (e.name == "vertex") vertex_el = &e;
    if (e.name == "face") face_el = &e;
  }
  if (!vertex_el) throw Error::at_line(src.name, h.data_line, "PLY file has no 'vertex' element");

  VertexData vd;
  FaceData fd;
  fd.nv = uint32_t(vertex_el->count);
  if (face_el) {
    for (const Property& p : face_el->props) {
      if (p.role == face_texcoord) fd.texcoord = true;
      if (p.role == face_label) fd.label = true, label_name = p.name;
    }
  }
  const ItemContext ctx{&src.name};
  const auto* base = reinterpret_cast<const uint8_t*>(bytes.data());
  const uint8_t* end = base + bytes.size();
  size_t trailing = 0;
  switch (h.encoding) {
    case Encoding::ascii: {
      AsciiCursor c{bytes.data() + h.data_offset, bytes.data() + bytes.size(), h.data_line + 1, ctx};
      read_body(c, h, vd, fd);
      if (const uint64_t l = c.trailing_line())
        report.warnings.push_back(src.name + ":" + std::to_string(l) + ": text after the last element ignored");
      break;
    }
    case Encoding::little: {
      BinaryCursor<false> c{base, base + h.data_offset, end, ctx};
      read_body(c, h, vd, fd);
      trailing = size_t(end - c.p);
      break;
    }
    case Encoding::big: {
      BinaryCursor<true> c{base, base + h.data_offset, end, ctx};
      read_body(c, h, vd, fd);
      trailing = size_t(end - c.p);
      break;
    }
  }
  if (trailing) report.warnings.push_back(src.name + ": " + std::to_string(trailing) + " bytes after the last element ignored");
  if (src.done_reading) src.done_reading();  // the rest works on the parsed arrays only

  Mesh m;
  m.positions = std::move(vd.positions);
  m.triangles = std::move(fd.triangles);
  m.colors = std::move(vd.colors);

  // Polygons: triangulated now that every position is known.
  if (!fd.polygons.empty()) {
    std::vector<Vec3f> corners;
    std::vector<Tri> local;
    std::vector<uint32_t> scratch;
    for (const Deferred& d : fd.polygons) {
      const uint32_t* idx = fd.poly_corners.data() + d.corner_begin;
      corners.resize(d.n);
      for (uint32_t k = 0; k < d.n; ++k) corners[k] = m.positions[idx[k]];
      local.clear();
      triangulate_polygon(corners.data(), d.n, local, scratch);
      for (size_t t = 0; t < local.size() && t < d.n - 2; ++t) {
        const Tri& l = local[t];
        m.triangles[d.first_triangle + t] = {idx[l[0]], idx[l[1]], idx[l[2]]};
        if (fd.texcoord) {
          const uint32_t* uv = fd.poly_uv.data() + d.corner_begin;
          fd.uv_index[d.first_triangle + t] = {uv[l[0]], uv[l[1]], uv[l[2]]};
        }
      }
    }
  }
  for (uint32_t n = 0; n < 16; ++n)
    if (fd.arity_small[n] && n != 0) report.faces_by_arity[n] += fd.arity_small[n];
  if (fd.arity_small[0]) {
    uint64_t big = 0;
    for (const auto& [n, count] : fd.arity_big) report.faces_by_arity[n] += count, big += count;
    if (fd.arity_small[0] > big) report.faces_by_arity[0] += fd.arity_small[0] - big;
  }
  {
    uint64_t records = 0;
    for (const Element& e : h.elements)
      if (e.name == "face" || e.name == "tristrips") records += e.count;
    if (records > 0 && m.triangles.empty()) {
      throw Error(src.name, "none of its " + std::to_string(records) +
                                " face/strip records gives a triangle (fewer than 3 distinct vertices each)");
    }
  }
  if (report.faces_by_arity.count(0) || report.faces_by_arity.count(1) || report.faces_by_arity.count(2))
    report.warnings.push_back(src.name + ": faces with fewer than 3 vertices were skipped");

  // Per-vertex attributes become per-corner attributes indexed like the positions; per-face
  // texcoords win over per-vertex uv.
  if (!vd.normals.empty()) m.normal = {std::move(vd.normals), m.triangles};
  if (fd.texcoord) {
    m.uv = {fd.uv_weld.take_values(), std::move(fd.uv_index)};
    if (fd.missing_texcoord) report.warnings.push_back(src.name + ": some faces have no texcoord list; their uv is (0, 0)");
    if (!vd.uvs.empty()) report.warnings.push_back(src.name + ": per-vertex uv ignored in favour of per-face texcoord");
  } else if (!vd.uvs.empty()) {
    m.uv = {std::move(vd.uvs), m.triangles};
  }

  // Textures (MeshLab: one material per TextureFile).
  for (const std::string& name : h.texture_files) {
    Texture t;
    t.uri = name;
    t.mime_type = image_mime_type(name);
    if (src.dir.empty()) {
      t.path = name;
    } else {
      t.path = (fs::path(src.dir) / name).lexically_normal().string();
      std::error_code ec;
      if (!fs::exists(t.path, ec)) report.warnings.push_back(src.name + ": texture file '" + printable(name, 200) + "' not found");
    }
    Material mat;
    mat.name = fs::path(name).stem().string();
    mat.base_color_texture = int32_t(m.textures.size());
    m.textures.push_back(std::move(t));
    m.materials.push_back(std::move(mat));
  }
  if (fd.label) {
    build_segments(m, h, fd.labels, label_name);
  } else if (!m.materials.empty() && !m.triangles.empty()) {
    m.segments.push_back({m.materials[0].name, 0});
    m.face_segment.assign(m.triangles.size(), 0);
  }
  return m;
}

// ---------------------------------------------------------------------------------------------
// Writer

namespace {

// True if all corners at each vertex carry the same value; fills `per_vertex`.
template <typename T>
bool per_vertex_values(const CornerAttribute<T>& a, const Mesh& m, std::vector<T>& per_vertex) {
  if (a.index == m.triangles && a.values.size() == m.positions.size()) {
    per_vertex = a.values;
    return true;
  }
  per_vertex.assign(m.positions.size(), T{});
  std::vector<uint8_t> set(m.positions.size(), 0);
  for (size_t f = 0; f < m.triangles.size(); ++f) {
    for (int c = 0; c < 3; ++c) {
      const uint32_t v = m.triangles[f][c];
      const T& value = a.values[a.index[f][c]];
      if (!set[v]) {
        per_vertex[v] = value, set[v] = 1;
      } else if (!(per_vertex[v] == value)) {
        return false;
      }
    }
  }
  return true;
}

class BodyWriter {
 public:
  BodyWriter(std::ostream& out, bool binary) : out_(out), binary_(binary) { buf_.reserve(1 << 20); }
  ~BodyWriter() = default;
  template <typename T>
  void value(T v) {
    if (binary_) {
      char b[sizeof(T)];
      std::memcpy(b, &v, sizeof(T));  // little-endian host (x86/ARM)
      buf_.append(b, sizeof(T));
    } else {
      char b[32];
      int len;
      if constexpr (std::is_floating_point_v<T>) len = std::snprintf(b, sizeof b, "%.9g", double(v));
      else if constexpr (std::is_signed_v<T>) len = std::snprintf(b, sizeof b, "%lld", (long long)v);
      else len = std::snprintf(b, sizeof b, "%llu", (unsigned long long)v);
      if (!buf_.empty() && buf_.back() != '\n') buf_ += ' ';
      buf_.append(b, size_t(len));
    }
  }
  void end_item() {
    if (!binary_) buf_ += '\n';
    if (buf_.size() > (1 << 20) - 256) flush();
  }
  void flush() {
    out_.write(buf_.data(), std::streamsize(buf_.size()));
    buf_.clear();
  }

 private:
  std::ostream& out_;
  bool binary_;
  std::string buf_;
};

std::string extension_for_mime(const std::string& mime) {
  if (mime == "image/jpeg") return ".jpg";
  if (mime == "image/bmp") return ".bmp";
  return ".png";
}

}  // namespace

void write_ply(const Mesh& m, const std::string& path, std::ostream& out, const WriteOptions& o, WriteReport& r) {
  const fs::path out_dir = fs::path(path).parent_path();
  std::vector<Vec3f> vnormals;
  std::vector<Vec2f> vuvs;
  const bool nrm = !m.normal.empty() && per_vertex_values(m.normal, m, vnormals);
  const bool vuv = !m.uv.empty() && per_vertex_values(m.uv, m, vuvs);
  const bool tc = !m.uv.empty() && !vuv;
  const bool col = !m.colors.empty();
  const bool seg = !m.face_segment.empty() && !m.segments.empty();
  if (!m.normal.empty() && !nrm) r.warnings.push_back(path + ": PLY cannot store per-corner normals (creases); normals dropped");
  if (!m.tangent.empty()) r.warnings.push_back(path + ": PLY cannot store tangents; dropped");
  if (!m.face_chart.empty()) r.warnings.push_back(path + ": PLY writer does not store chart ids; dropped");

  // Materials: only base-colour textures have a PLY spelling (comment TextureFile).
  std::vector<std::string> texture_files;
  std::vector<int32_t> material_slot(m.materials.size(), -1);
  for (size_t i = 0; i < m.materials.size(); ++i) {
    const Material& mat = m.materials[i];
    if (mat.normal_texture >= 0 || mat.bump_texture >= 0 || mat.occlusion_texture >= 0 ||
        !(mat.base_color == Vec4f{1, 1, 1, 1}) || mat.base_color_texture < 0) {
      r.warnings.push_back(path + ": PLY keeps only the base-colour texture of material '" + mat.name + "'; the rest is dropped");
    }
    if (mat.base_color_texture < 0) continue;
    const Texture& t = m.textures[size_t(mat.base_color_texture)];
    std::string rel;
    if (!t.path.empty()) {
      std::error_code ec;
      if (!fs::exists(t.path, ec)) r.warnings.push_back(path + ": texture file '" + t.path + "' not found");
      const fs::path base = out_dir.empty() ? fs::path(".") : out_dir;
      fs::path rp = fs::relative(fs::absolute(t.path, ec), fs::absolute(base, ec), ec);
      rel = (ec || rp.empty()) ? t.path : rp.generic_string();
    } else if (!t.data.empty()) {
      std::string name = fs::path(t.uri).filename().string();
      if (name.empty() || name.find_first_of("\\:") != std::string::npos)
        name = fs::path(path).stem().string() + "_texture" + std::to_string(mat.base_color_texture) + extension_for_mime(t.mime_type);
      const std::string target = (out_dir / name).string();
      write_file_atomic(target, t.data.data(), t.data.size());
      r.files_written.push_back(target);
      rel = name;
    } else {
      r.warnings.push_back(path + ": texture of material '" + mat.name + "' has neither a path nor data; dropped");
      continue;
    }
    material_slot[i] = int32_t(texture_files.size());
    texture_files.push_back(rel);
  }
  if (!m.materials.empty() && m.face_segment.empty() && texture_files.size() > 1)
    r.warnings.push_back(path + ": faces carry no segment, so only the first texture applies on reading");

  const bool binary = o.binary;
  const bool big_index = m.positions.size() > 0x7fffffffu;
  std::string header = "ply\n";
  header += binary ? "format binary_little_endian 1.0\n" : "format ascii 1.0\n";
  header += "comment written by texforge\n";
  for (const std::string& t : texture_files) header += "comment TextureFile " + t + "\n";
  if (seg) {
    for (size_t i = 0; i < m.segments.size(); ++i) {
      const Segment& s = m.segments[i];
      std::string name = s.name;
      std::replace_if(name.begin(), name.end(), [](char c) { return c == '\n' || c == '\r'; }, ' ');
      const int32_t slot = s.material >= 0 ? material_slot[size_t(s.material)] : -1;
      header += "comment segment " + std::to_string(i) + " " + std::to_string(slot) + " " + name + "\n";
    }
  }
  header += "element vertex " + std::to_string(m.positions.size()) + "\n";
  header += "property float x\nproperty float y\nproperty float z\n";
  if (nrm) header += "property float nx\nproperty float ny\nproperty float nz\n";
  if (col) header += "property uchar red\nproperty uchar green\nproperty uchar blue\nproperty uchar alpha\n";
  if (vuv) header += "property float s\nproperty float t\n";
  header += "element face " + std::to_string(m.triangles.size()) + "\n";
  header += big_index ? "property list uchar uint vertex_indices\n" : "property list uchar int vertex_indices\n";
  if (tc) header += "property list uchar float texcoord\n";
  if (seg) header += "property int segment\n";
  header += "end_header\n";
  out.write(header.data(), std::streamsize(header.size()));

  BodyWriter w(out, binary);
  auto byte = [](float c) { return uint8_t(std::lround(std::clamp(c, 0.f, 1.f) * 255.f)); };
  for (size_t v = 0; v < m.positions.size(); ++v) {
    const Vec3f p = m.positions[v];
    w.value(p.x), w.value(p.y), w.value(p.z);
    if (nrm) w.value(vnormals[v].x), w.value(vnormals[v].y), w.value(vnormals[v].z);
    if (col) {
      const Vec4f c = m.colors[v];
      w.value(byte(c.x)), w.value(byte(c.y)), w.value(byte(c.z)), w.value(byte(c.w));
    }
    if (vuv) w.value(vuvs[v].x), w.value(vuvs[v].y);
    w.end_item();
  }
  for (size_t f = 0; f < m.triangles.size(); ++f) {
    const Tri& t = m.triangles[f];
    w.value(uint8_t(3));
    if (big_index) w.value(t[0]), w.value(t[1]), w.value(t[2]);
    else w.value(int32_t(t[0])), w.value(int32_t(t[1])), w.value(int32_t(t[2]));
    if (tc) {
      w.value(uint8_t(6));
      for (int c = 0; c < 3; ++c) w.value(m.uv.at(f, c).x), w.value(m.uv.at(f, c).y);
    }
    if (seg) w.value(int32_t(m.face_segment[f]));
    w.end_item();
  }
  w.flush();
}

}  // namespace texforge::io::detail
