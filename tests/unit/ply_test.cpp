#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "core/error.hpp"
#include "io/io.hpp"
#include "test_util.hpp"

namespace texforge {
namespace {

// One PLY value with its declared type; lists are written as a count value then item values.
struct V {
  const char* type;
  double value;
};
using Row = std::vector<V>;

// The same header body and rows in one of the three encodings.
std::string make_ply(const std::string& format, const std::string& body, const std::vector<Row>& rows,
                     const std::string& comments = "") {
  std::string s = "ply\nformat " + format + " 1.0\n" + comments + body + "end_header\n";
  const bool ascii = format == "ascii", big = format == "binary_big_endian";
  for (const Row& row : rows) {
    std::string line;
    for (const V& v : row) {
      const std::string t = v.type;
      if (ascii) {
        char b[64];
        if (t == "float" || t == "double" || t == "float32" || t == "float64") std::snprintf(b, sizeof b, "%.17g", v.value);
        else std::snprintf(b, sizeof b, "%lld", (long long)v.value);
        line += (line.empty() ? "" : " ") + std::string(b);
        continue;
      }
      unsigned char b[8];
      size_t n = 0;
      auto put = [&](const void* p, size_t size) { std::memcpy(b, p, size), n = size; };
      if (t == "char" || t == "int8") { int8_t x = int8_t(v.value); put(&x, 1); }
      else if (t == "uchar" || t == "uint8") { uint8_t x = uint8_t(v.value); put(&x, 1); }
      else if (t == "short" || t == "int16") { int16_t x = int16_t(v.value); put(&x, 2); }
      else if (t == "ushort" || t == "uint16") { uint16_t x = uint16_t(v.value); put(&x, 2); }
      else if (t == "int" || t == "int32") { int32_t x = int32_t(v.value); put(&x, 4); }
      else if (t == "uint" || t == "uint32") { uint32_t x = uint32_t(v.value); put(&x, 4); }
      else if (t == "float" || t == "float32") { float x = float(v.value); put(&x, 4); }
      else { double x = v.value; put(&x, 8); }
      if (big) std::reverse(b, b + n);
      s.append(reinterpret_cast<const char*>(b), n);
    }
    if (ascii) s += line + "\n";
  }
  return s;
}

Mesh read_ply_bytes(const std::string& bytes, io::ReadReport* r = nullptr, const std::string& dir = "") {
  return io::read_mesh(bytes, io::MeshFormat::ply, {"t.ply", dir}, r);
}

std::string message(const std::string& bytes) {
  return test::error_of([&] { read_ply_bytes(bytes); });
}

// Odd property order and types, an unknown element with a list between vertex and face, a quad,
// colours, a label and MeshLab texcoords: every encoding must give the same mesh.
const std::string kBody =
    "element vertex 4\n"
    "property uchar red\nproperty double z\nproperty float y\nproperty uchar green\nproperty int8 junk\n"
    "property float x\nproperty uchar blue\nproperty ushort quality\n"
    "element edge 2\nproperty list uint8 int16 ids\nproperty float w\n"
    "element face 2\nproperty uchar flags\nproperty list uchar uint vertex_indices\n"
    "property list ushort float texcoord\nproperty short label\n";

std::vector<Row> kRows = {
    {{"uchar", 255}, {"double", 0}, {"float", 0}, {"uchar", 0}, {"int8", -3}, {"float", 0}, {"uchar", 0}, {"ushort", 7}},
    {{"uchar", 0}, {"double", 0}, {"float", 0}, {"uchar", 255}, {"int8", 1}, {"float", 1}, {"uchar", 0}, {"ushort", 7}},
    {{"uchar", 0}, {"double", 0.5}, {"float", 1}, {"uchar", 0}, {"int8", 1}, {"float", 1}, {"uchar", 51}, {"ushort", 7}},
    {{"uchar", 10}, {"double", 0.25}, {"float", 1}, {"uchar", 20}, {"int8", 1}, {"float", 0}, {"uchar", 30}, {"ushort", 7}},
    {{"uint8", 3}, {"int16", 0}, {"int16", 1}, {"int16", -2}, {"float", 1.5}},
    {{"uint8", 0}, {"float", 2.5}},
    {{"uchar", 9}, {"uchar", 4}, {"uint", 0}, {"uint", 1}, {"uint", 2}, {"uint", 3},
     {"ushort", 8}, {"float", 0}, {"float", 0}, {"float", 1}, {"float", 0}, {"float", 1}, {"float", 1}, {"float", 0}, {"float", 1},
     {"short", 2}},
    {{"uchar", 0}, {"uchar", 3}, {"uint", 0}, {"uint", 2}, {"uint", 1},
     {"ushort", 6}, {"float", 0}, {"float", 0}, {"float", 0.5}, {"float", 0.5}, {"float", 1}, {"float", 0},
     {"short", 0}},
};

TEST(Ply, AllThreeEncodingsGiveTheSameMesh) {
  io::ReadReport ra;
  const Mesh a = read_ply_bytes(make_ply("ascii", kBody, kRows), &ra);
  const Mesh le = read_ply_bytes(make_ply("binary_little_endian", kBody, kRows));
  const Mesh be = read_ply_bytes(make_ply("binary_big_endian", kBody, kRows));
  ASSERT_EQ(a.positions.size(), 4u);
  EXPECT_EQ(a.positions[2], (Vec3f{1, 1, 0.5f}));
  EXPECT_EQ(a.positions[3], (Vec3f{0, 1, 0.25f}));
  ASSERT_EQ(a.triangles.size(), 3u);
  EXPECT_EQ(ra.faces_by_arity.at(4), 1u);
  EXPECT_EQ(ra.faces_by_arity.at(3), 1u);
  ASSERT_EQ(a.colors.size(), 4u);
  EXPECT_EQ(a.colors[0], (Vec4f{1, 0, 0, 1}));
  EXPECT_EQ(a.colors[2], (Vec4f{0, 0, 51 / 255.f, 1}));
  ASSERT_FALSE(a.uv.empty());
  // Corner uv follows its vertex through triangulation: vertex 2 of the quad has uv (1, 1).
  for (size_t f = 0; f < 2; ++f)
    for (int c = 0; c < 3; ++c)
      if (a.triangles[f][c] == 2) {
        EXPECT_EQ(a.uv.at(f, c), (Vec2f{1, 1}));
      }
  EXPECT_EQ(a.uv.at(2, 1), (Vec2f{0.5f, 0.5f}));  // the triangle face's corner 1 is vertex 2
  ASSERT_EQ(a.face_segment.size(), 3u);
  EXPECT_EQ(a.face_segment[0], 2);
  EXPECT_EQ(a.face_segment[2], 0);
  ASSERT_EQ(a.segments.size(), 3u);
  EXPECT_EQ(a.segments[2].name, "label 2");
  for (const Mesh* m : {&le, &be}) {
    EXPECT_EQ(m->positions, a.positions);
    EXPECT_EQ(m->triangles, a.triangles);
    EXPECT_EQ(m->colors, a.colors);
    EXPECT_EQ(m->uv.values, a.uv.values);
    EXPECT_EQ(m->uv.index, a.uv.index);
    EXPECT_EQ(m->face_segment, a.face_segment);
  }
}

TEST(Ply, IncompleteColourGroupsAreDroppedWithTheirAlpha) {
  // red, alpha, blue without green (a fuzz finding: alpha was kept with no colour array behind
  // it). Every partial group is dropped with a warning, in every encoding.
  for (const char* format : {"ascii", "binary_little_endian"}) {
    const std::string ply = make_ply(format,
                                     "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                                     "property uchar red\nproperty uchar alpha\nproperty uchar blue\nproperty float ny\n"
                                     "property float s\n"
                                     "element face 1\nproperty list uchar int vertex_indices\n",
                                     {{{"float", 0}, {"float", 0}, {"float", 0}, {"uchar", 9}, {"uchar", 9}, {"uchar", 9}, {"float", 1}, {"float", 0.5}},
                                      {{"float", 1}, {"float", 0}, {"float", 0}, {"uchar", 9}, {"uchar", 9}, {"uchar", 9}, {"float", 1}, {"float", 0.5}},
                                      {{"float", 0}, {"float", 1}, {"float", 0}, {"uchar", 9}, {"uchar", 9}, {"uchar", 9}, {"float", 1}, {"float", 0.5}},
                                      {{"uchar", 3}, {"int", 0}, {"int", 1}, {"int", 2}}});
    io::ReadReport r;
    const Mesh m = read_ply_bytes(ply, &r);
    EXPECT_EQ(m.triangles.size(), 1u) << format;
    EXPECT_TRUE(m.colors.empty()) << format;
    EXPECT_TRUE(m.normal.empty()) << format;
    EXPECT_TRUE(m.uv.empty()) << format;
    EXPECT_GE(r.warnings.size(), 3u) << format;
  }
}

TEST(Ply, FacesBeforeVerticesAndSkippedElementsLast) {
  const std::string body =
      "element face 1\nproperty list uchar int vertex_index\n"
      "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "element material 1\nproperty list int double junk\n";
  const std::vector<Row> rows = {{{"uchar", 3}, {"int", 2}, {"int", 1}, {"int", 0}},
                                 {{"float", 0}, {"float", 0}, {"float", 0}},
                                 {{"float", 1}, {"float", 0}, {"float", 0}},
                                 {{"float", 0}, {"float", 1}, {"float", 0}},
                                 {{"int", 2}, {"double", 1}, {"double", 2}}};
  for (const char* f : {"ascii", "binary_little_endian", "binary_big_endian"}) {
    io::ReadReport r;
    const Mesh m = read_ply_bytes(make_ply(f, body, rows), &r);
    ASSERT_EQ(m.triangles.size(), 1u) << f;
    EXPECT_EQ(m.triangles[0], (Tri{2, 1, 0})) << f;
    EXPECT_EQ(m.positions[2], (Vec3f{0, 1, 0})) << f;
    EXPECT_TRUE(r.warnings.empty() || r.warnings[0].find("'material' ignored") != std::string::npos) << f;
  }
}

TEST(Ply, WideListCountsAndBigPolygons) {
  // `list int uint vertex_indices` (fast path with a 4-byte count) with a 300-gon in the middle
  // (handed to the general loop) and triangles around it.
  const uint32_t n = 300;
  const std::string body = "element vertex " + std::to_string(n) +
                           "\nproperty float x\nproperty float y\nproperty float z\n"
                           "element face 3\nproperty list int uint vertex_indices\n";
  for (const char* format : {"binary_little_endian", "binary_big_endian", "ascii"}) {
    std::vector<Row> rows;
    for (uint32_t i = 0; i < n; ++i)
      rows.push_back({{"float", std::cos(2 * M_PI * i / n)}, {"float", std::sin(2 * M_PI * i / n)}, {"float", 0}});
    rows.push_back({{"int", 3}, {"uint", 0}, {"uint", 1}, {"uint", 2}});
    Row big = {{"int", double(n)}};
    for (uint32_t i = 0; i < n; ++i) big.push_back({"uint", double(i)});
    rows.push_back(big);
    rows.push_back({{"int", 3}, {"uint", 2}, {"uint", 3}, {"uint", 4}});
    io::ReadReport r;
    const Mesh m = read_ply_bytes(make_ply(format, body, rows), &r);
    ASSERT_EQ(m.triangles.size(), 2 + size_t(n - 2)) << format;
    EXPECT_EQ(r.faces_by_arity.at(n), 1u) << format;
    EXPECT_EQ(r.faces_by_arity.at(3), 2u) << format;
    EXPECT_EQ(m.triangles.back(), (Tri{2, 3, 4})) << format;
    double area = 0;
    for (size_t f = 1; f + 1 < m.triangles.size(); ++f) area += triangle_area(m, f);
    EXPECT_NEAR(area, 0.5 * n * std::sin(2 * M_PI / n), 1e-4) << format;
  }
}

TEST(Ply, PerVertexUvUnderEveryName) {
  for (const auto& [u, v] : {std::pair{"s", "t"}, {"u", "v"}, {"texture_u", "texture_v"}, {"texture_s", "texture_t"}}) {
    const std::string body = std::string("element vertex 3\nproperty float x\nproperty float y\nproperty float z\n") +
                             "property float " + v + "\nproperty float " + u + "\n" +
                             "element face 1\nproperty list uchar int vertex_indices\n";
    const std::vector<Row> rows = {{{"float", 0}, {"float", 0}, {"float", 0}, {"float", 0.25}, {"float", 0.5}},
                                   {{"float", 1}, {"float", 0}, {"float", 0}, {"float", 0}, {"float", 1}},
                                   {{"float", 0}, {"float", 1}, {"float", 0}, {"float", 1}, {"float", 0}},
                                   {{"uchar", 3}, {"int", 0}, {"int", 1}, {"int", 2}}};
    const Mesh m = read_ply_bytes(make_ply("binary_little_endian", body, rows));
    ASSERT_FALSE(m.uv.empty()) << u;
    EXPECT_EQ(m.uv.at(0, 0), (Vec2f{0.5f, 0.25f})) << u;
    EXPECT_EQ(m.uv.at(0, 2), (Vec2f{0, 1})) << u;
  }
}

TEST(Ply, NormalsAndFloatColours) {
  const std::string body =
      "element vertex 3\nproperty float x\nproperty float y\nproperty float z\nproperty float nx\nproperty float ny\n"
      "property float nz\nproperty float red\nproperty float green\nproperty float blue\nproperty float alpha\n"
      "element face 1\nproperty list uchar int vertex_indices\n";
  const std::vector<Row> rows = {
      {{"float", 0}, {"float", 0}, {"float", 0}, {"float", 0}, {"float", 0}, {"float", 1}, {"float", 0.5}, {"float", 0.25}, {"float", 1}, {"float", 0.75}},
      {{"float", 1}, {"float", 0}, {"float", 0}, {"float", 0}, {"float", 0}, {"float", 1}, {"float", 0}, {"float", 0}, {"float", 0}, {"float", 1}},
      {{"float", 0}, {"float", 1}, {"float", 0}, {"float", 0}, {"float", 0}, {"float", 1}, {"float", 0}, {"float", 0}, {"float", 0}, {"float", 1}},
      {{"uchar", 3}, {"int", 0}, {"int", 1}, {"int", 2}}};
  const Mesh m = read_ply_bytes(make_ply("binary_big_endian", body, rows));
  ASSERT_FALSE(m.normal.empty());
  EXPECT_EQ(m.normal.at(0, 1), (Vec3f{0, 0, 1}));
  EXPECT_EQ(m.colors[0], (Vec4f{0.5f, 0.25f, 1, 0.75f}));
}

TEST(Ply, TextureFileComment) {
  const std::string body =
      "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 1\nproperty list uchar int vertex_indices\nproperty list uchar float texcoord\n";
  const std::vector<Row> rows = {{{"float", 0}, {"float", 0}, {"float", 0}},
                                 {{"float", 1}, {"float", 0}, {"float", 0}},
                                 {{"float", 0}, {"float", 1}, {"float", 0}},
                                 {{"uchar", 3}, {"int", 0}, {"int", 1}, {"int", 2}, {"uchar", 6}, {"float", 0},
                                  {"float", 0}, {"float", 1}, {"float", 0}, {"float", 0}, {"float", 1}}};
  const std::string bytes = make_ply("ascii", body, rows, "comment TextureFile tex/skin.png\n");
  io::ReadReport r;
  const Mesh m = read_ply_bytes(bytes, &r, "/nonexistent-dir");
  ASSERT_EQ(m.materials.size(), 1u);
  ASSERT_EQ(m.textures.size(), 1u);
  EXPECT_EQ(m.materials[0].base_color_texture, 0);
  EXPECT_EQ(m.textures[0].uri, "tex/skin.png");
  EXPECT_EQ(m.textures[0].path, "/nonexistent-dir/tex/skin.png");
  ASSERT_EQ(m.face_segment.size(), 1u);
  EXPECT_EQ(m.segments[0].material, 0);
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_EQ(r.warnings[0], "t.ply: texture file 'tex/skin.png' not found");
  // Without a folder the filesystem is not touched: no warning.
  io::ReadReport r2;
  read_ply_bytes(bytes, &r2);
  EXPECT_TRUE(r2.warnings.empty());
}

Mesh rich_mesh() {
  Mesh m = test::cube();
  for (size_t v = 0; v < 8; ++v) m.colors.push_back({v / 255.f, (v * 30) / 255.f, 1.f, (255 - v) / 255.f});
  // Per-corner uv with a seam: one uv per (triangle, corner) pattern, shared where equal.
  m.uv.values = {{0, 0}, {1, 0}, {1, 1}, {0, 1}, {0.5f, 0.125f}};
  for (size_t f = 0; f < m.triangles.size(); ++f) m.uv.index.push_back({uint32_t(f % 5), uint32_t((f + 1) % 5), uint32_t((f + 3) % 5)});
  m.segments = {{"top", -1}, {"rest", -1}};
  for (size_t f = 0; f < m.triangles.size(); ++f) m.face_segment.push_back(f < 4 ? 0 : 1);
  return m;
}

void expect_same_mesh(const Mesh& a, const Mesh& b) {
  EXPECT_EQ(a.positions, b.positions);
  EXPECT_EQ(a.triangles, b.triangles);
  EXPECT_EQ(a.colors, b.colors);
  ASSERT_EQ(a.uv.empty(), b.uv.empty());
  if (!a.uv.empty()) {
    for (size_t f = 0; f < a.triangles.size(); ++f)
      for (int c = 0; c < 3; ++c) EXPECT_EQ(a.uv.at(f, c), b.uv.at(f, c)) << f << " " << c;
  }
  EXPECT_EQ(a.face_segment, b.face_segment);
  ASSERT_EQ(a.segments.size(), b.segments.size());
  for (size_t s = 0; s < a.segments.size(); ++s) EXPECT_EQ(a.segments[s].name, b.segments[s].name);
}

TEST(Ply, WriteReadRoundTripBinaryAndAscii) {
  const Mesh m = rich_mesh();
  const auto dir = test::temp_dir("ply");
  for (bool binary : {true, false}) {
    const std::string path = (dir / (binary ? "b.ply" : "a.ply")).string();
    io::WriteOptions o;
    o.binary = binary;
    io::write_mesh(m, path, o);
    const Mesh back = io::read_mesh(path);
    expect_same_mesh(m, back);
    EXPECT_EQ(back.uv.values.size(), 5u) << "texcoords are welded exactly";
  }
}

TEST(Ply, RoundTripPerVertexUvNormalsAndTexture) {
  Mesh m = test::cube();
  m.uv.values.resize(8);
  m.normal.values.resize(8);
  for (size_t v = 0; v < 8; ++v) {
    m.uv.values[v] = {m.positions[v].x * 0.5f, m.positions[v].y * 0.25f + m.positions[v].z};
    m.normal.values[v] = normalized(m.positions[v] - Vec3f{0.5f, 0.5f, 0.5f});
  }
  m.uv.index = m.triangles;
  m.normal.index = m.triangles;
  const auto dir = test::temp_dir("ply-tex");
  m.textures.push_back({"", "skin.png", "image/png", {0x89, 'P', 'N', 'G'}});
  m.materials.push_back({"skin", {1, 1, 1, 1}, 0});
  const std::string path = (dir / "m.ply").string();
  io::WriteReport wr;
  io::write_mesh(m, path, {}, &wr);
  ASSERT_EQ(wr.files_written.size(), 2u);
  EXPECT_TRUE(std::filesystem::exists(dir / "skin.png"));
  io::ReadReport rr;
  const Mesh back = io::read_mesh(path, &rr);
  EXPECT_TRUE(rr.warnings.empty());
  EXPECT_EQ(back.uv.values, m.uv.values);
  EXPECT_EQ(back.uv.index, m.triangles);
  EXPECT_EQ(back.normal.values, m.normal.values);
  ASSERT_EQ(back.textures.size(), 1u);
  EXPECT_EQ(back.textures[0].uri, "skin.png");
  EXPECT_EQ(back.textures[0].path, (dir / "skin.png").string());
  EXPECT_EQ(back.segments.size(), 1u);
}

TEST(Ply, Errors) {
  const std::string tri_body = "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                               "element face 1\nproperty list uchar int vertex_indices\n";
  const std::vector<Row> verts = {{{"float", 0}, {"float", 0}, {"float", 0}},
                                  {{"float", 1}, {"float", 0}, {"float", 0}},
                                  {{"float", 0}, {"float", 1}, {"float", 0}}};
  auto with_face = [&](Row face) {
    std::vector<Row> rows = verts;
    rows.push_back(face);
    return rows;
  };
  EXPECT_EQ(message(""), "t.ply: empty file: expected a PLY header");
  EXPECT_EQ(message("OFF\n"), "t.ply:1: not a PLY file: expected 'ply', found 'OFF'");
  EXPECT_EQ(message("ply\nformat binary_middle_endian 1.0\nend_header\n"), "t.ply:2: unsupported PLY format 'binary_middle_endian'");
  EXPECT_EQ(message("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"), "t.ply:4: header has no end_header line");
  EXPECT_EQ(message("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n0 0\n"),
            "t.ply:3: vertex element has no 'z' property");
  EXPECT_EQ(message("ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\n"
                    "property float y\nproperty float z\nend_header\n" + std::string(150, '\0')),
            "t.ply:3: element 'vertex' count 4000000000 needs at least 4000000000 x 12 bytes, only 150 follow the header");
  // Binary: byte offsets. The header is 169 bytes (166 big-endian); the face starts 36 later.
  const std::string le = make_ply("binary_little_endian", tri_body, with_face({{"uchar", 3}, {"int", 0}, {"int", 7}, {"int", 2}}));
  EXPECT_EQ(message(le), "t.ply: byte 210: vertex index 7 out of range (0..2)");
  const std::string neg = make_ply("binary_big_endian", tri_body, with_face({{"uchar", 3}, {"int", 0}, {"int", 1}, {"int", -1}}));
  EXPECT_EQ(message(neg), "t.ply: byte 211: vertex index -1 out of range (0..2)");
  const std::string good = make_ply("binary_little_endian", tri_body, with_face({{"uchar", 3}, {"int", 0}, {"int", 1}, {"int", 2}}));
  EXPECT_EQ(message(good.substr(0, good.size() - 2)), "t.ply: byte 205: list count 3 for 'vertex_indices' exceeds the rest of the file");
  EXPECT_EQ(message(good.substr(0, good.size() - 13)),
            "t.ply:7: element 'face' count 1 needs at least 1 x 1 bytes, only 0 remain after the elements before it");
  const std::string absurd = make_ply("binary_little_endian", tri_body, with_face({{"uchar", 200}, {"int", 0}, {"int", 1}, {"int", 2}}));
  EXPECT_EQ(message(absurd), "t.ply: byte 205: list count 200 for 'vertex_indices' exceeds the rest of the file");
  // Ascii: line numbers.
  const std::string asc = make_ply("ascii", tri_body, with_face({{"uchar", 3}, {"int", 0}, {"int", -1}, {"int", 2}}));
  EXPECT_EQ(message(asc), "t.ply:13: vertex index -1 out of range (0..2)");
  EXPECT_EQ(message("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
                    "end_header\n0 zero 0\n"),
            "t.ply:8: bad number 'zero' in 'vertex' element 0");
  EXPECT_EQ(message("ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\n"
                    "end_header\n0.000 0 0\n1 1\n"),
            "t.ply:9: file ends after 1 of 2 'vertex' elements");
  EXPECT_EQ(message("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
                    "end_header\n0 nan 0\n"),
            "t.ply: vertex 0 has a non-finite coordinate");
}

// Issue 17: an ascii element is one line. A short or long row is an error naming its line, never
// read on into the next row (which shifted every later value and read a wrong mesh, exit 0).
TEST(Ply, AsciiRowIsOneLine) {
  const std::string head = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                           "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
  EXPECT_EQ(message(head + "0 0 0\n1 0\n0 1 0\n3 0 1 2\n"),
            "t.ply:11: 'vertex' element 1 has too few values on its line (2, expected 3)");
  EXPECT_EQ(message(head + "0 0 0\n1 0 0 0\n1 0\n3 0 1 2\n"),
            "t.ply:11: 'vertex' element 1 has too many values on its line (expected 3, then found '0')");
  EXPECT_EQ(message(head + "0 0 0\n1 0 0\n0 1 0\n3 0 1\n\n"), "t.ply:13: file ends after 0 of 1 'face' elements");
  EXPECT_EQ(message(head + "0 0 0\n1 0 0\n0 1 0\n3 0 1 2 2\n"),
            "t.ply:13: 'face' element 0 has too many values on its line (expected 4, then found '2')");
  // Blank lines between rows, trailing blanks and CRLF are fine; text after the last element
  // is a warning.
  io::ReadReport r;
  const Mesh m = read_ply_bytes(head + "0 0 0 \r\n\n1 0 0\r\n  0 1 0\n3 0 1 2\n\nextra\n", &r);
  EXPECT_EQ(m.triangles.size(), 1u);
  EXPECT_EQ(m.positions[2], (Vec3f{0, 1, 0}));
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_EQ(r.warnings[0], "t.ply:16: text after the last element ignored");
}

// Stanford-era scans store triangle strips: -1 restarts a strip, every other triangle is flipped
// to keep the winding, degenerate ones (repeated indices) are dropped; all encodings.
TEST(Ply, TriangleStrips) {
  const std::string body = "element vertex 5\nproperty float x\nproperty float y\nproperty float z\n"
                           "element tristrips 1\nproperty list int int vertex_indices\n";
  std::vector<Row> rows;
  for (const Vec2f p : {Vec2f{0, 0}, Vec2f{1, 0}, Vec2f{0, 1}, Vec2f{1, 1}, Vec2f{2, 1}})
    rows.push_back({{"float", p.x}, {"float", p.y}, {"float", 0}});
  Row strip = {{"int", 10}};
  for (int v : {0, 1, 2, 3, -1, 1, 1, 4, 2, -1}) strip.push_back({"int", double(v)});
  rows.push_back(strip);
  for (const char* format : {"ascii", "binary_little_endian", "binary_big_endian"}) {
    io::ReadReport r;
    const Mesh m = read_ply_bytes(make_ply(format, body, rows), &r);
    ASSERT_EQ(m.triangles.size(), 3u) << format;
    EXPECT_EQ(m.triangles[0], (Tri{0, 1, 2})) << format;
    EXPECT_EQ(m.triangles[1], (Tri{2, 1, 3})) << format;  // odd: flipped, same winding as the first
    EXPECT_EQ(m.triangles[2], (Tri{4, 1, 2})) << format;  // (1 1 4) dropped; (1 4 2) flipped
    for (const std::string& w : r.warnings) EXPECT_EQ(w.find("tristrips"), std::string::npos) << w;
  }
  // Strips that give no triangle at all: an error, not an empty mesh.
  Row degenerate = {{"int", 4}, {"int", 0}, {"int", 1}, {"int", 1}, {"int", -1}};
  std::vector<Row> bad(rows.begin(), rows.begin() + 5);
  bad.push_back(degenerate);
  EXPECT_EQ(message(make_ply("ascii", body, bad)),
            "t.ply: none of its 1 face/strip records gives a triangle (fewer than 3 distinct vertices each)");
  bad.back() = {{"int", 3}, {"int", 0}, {"int", 1}, {"int", 5}};
  EXPECT_EQ(message(make_ply("ascii", body, bad)), "t.ply:15: vertex index 5 out of range (0..4)");
}

TEST(Ply, HorseFromSharedData) {
  TEXFORGE_REQUIRE_SHARED(path, "meshes/horse/horse.ply");
  io::ReadReport r;
  const Mesh m = io::read_mesh(path, &r);
  EXPECT_EQ(m.positions.size(), 48485u);
  EXPECT_EQ(m.triangles.size(), 96966u);
  EXPECT_EQ(r.faces_by_arity.at(3), 96966u);
  EXPECT_FALSE(m.normal.empty());
  // Binary -> ascii -> binary keeps every bit.
  const auto dir = test::temp_dir("horse");
  io::WriteOptions o;
  o.binary = false;
  io::write_mesh(m, (dir / "h.ply").string(), o);
  const Mesh back = io::read_mesh((dir / "h.ply").string());
  EXPECT_EQ(back.positions, m.positions);
  EXPECT_EQ(back.triangles, m.triangles);
  EXPECT_EQ(back.normal.values, m.normal.values);
}

}  // namespace
}  // namespace texforge
