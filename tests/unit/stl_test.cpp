#include <gtest/gtest.h>

#include <cstring>

#include "core/error.hpp"
#include "io/io.hpp"
#include "test_util.hpp"

namespace texforge {
namespace {

Mesh read_stl_bytes(const std::string& bytes, io::ReadReport* r = nullptr) {
  return io::read_mesh(bytes, io::MeshFormat::stl, {"t.stl", ""}, r);
}

std::string message(const std::string& bytes) {
  return test::error_of([&] { read_stl_bytes(bytes); });
}

std::string ascii_stl(const Mesh& m) {
  std::string s = "solid cube test\n";
  char b[128];
  for (const Tri& t : m.triangles) {
    s += "  facet normal 0 0 0\n    outer loop\n";
    for (uint32_t v : t) {
      std::snprintf(b, sizeof b, "      vertex %.9g %.9g %.9g\n", m.positions[v].x, m.positions[v].y, m.positions[v].z);
      s += b;
    }
    s += "    endloop\n  endfacet\n";
  }
  return s + "endsolid cube test\n";
}

std::string binary_stl(const Mesh& m, const std::string& header_text) {
  std::string s(80, ' ');
  std::memcpy(s.data(), header_text.data(), std::min<size_t>(80, header_text.size()));
  const uint32_t n = uint32_t(m.triangles.size());
  s.append(reinterpret_cast<const char*>(&n), 4);
  for (const Tri& t : m.triangles) {
    float v[12] = {};
    for (int c = 0; c < 3; ++c) std::memcpy(v + 3 + 3 * c, &m.positions[t[c]], 12);
    s.append(reinterpret_cast<const char*>(v), 48);
    s.append(2, '\0');
  }
  return s;
}

// Same geometry, corner by corner (welding renumbers vertices in first-seen order).
void expect_same_corners(const Mesh& a, const Mesh& b) {
  ASSERT_EQ(a.triangles.size(), b.triangles.size());
  for (size_t f = 0; f < a.triangles.size(); ++f)
    for (int c = 0; c < 3; ++c) EXPECT_EQ(a.positions[a.triangles[f][c]], b.positions[b.triangles[f][c]]);
}

TEST(Stl, AsciiCubeIsWelded) {
  const Mesh cube = test::cube();
  io::ReadReport r;
  const Mesh m = read_stl_bytes(ascii_stl(cube), &r);
  EXPECT_EQ(m.positions.size(), 8u);
  EXPECT_EQ(m.triangles.size(), 12u);
  EXPECT_EQ(r.faces_by_arity.at(3), 12u);
  EXPECT_TRUE(m.normal.empty());
  expect_same_corners(cube, m);
}

TEST(Stl, BinaryCubeEvenWithSolidHeader) {
  const Mesh cube = test::cube();
  for (const char* header : {"binary", "solid looks like ascii but is binary"}) {
    const Mesh m = read_stl_bytes(binary_stl(cube, header));
    EXPECT_EQ(m.positions.size(), 8u) << header;
    expect_same_corners(cube, m);
  }
}

TEST(Stl, NegativeZeroWeldsWithZero) {
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {-0.f, 0, -0.f}, {0, -1, 0}};
  m.triangles = {{0, 1, 2}, {3, 4, 1}};
  const Mesh back = read_stl_bytes(binary_stl(m, "x"));
  EXPECT_EQ(back.positions.size(), 4u);
  EXPECT_EQ(back.triangles[1][0], 0u);
}

TEST(Stl, UppercaseKeywordsAndSeveralSolids) {
  const std::string s =
      "SOLID a\nFACET NORMAL 0 0 1\nOUTER LOOP\nVERTEX 0 0 0\nVERTEX 1 0 0\nVERTEX 0 1 0\nENDLOOP\nENDFACET\nENDSOLID a\n"
      "solid b\nfacet normal 0 0 1\nouter loop\nvertex 1 0 0\nvertex 1 1 0\nvertex +0 1 0\nendloop\nendfacet\nendsolid\n";
  const Mesh m = read_stl_bytes(s);
  EXPECT_EQ(m.triangles.size(), 2u);
  EXPECT_EQ(m.positions.size(), 4u);
}

TEST(Stl, Errors) {
  EXPECT_EQ(message(""), "t.stl: empty file: expected an STL header");
  EXPECT_EQ(message("hello"), "t.stl:1: expected 'solid', found 'hello'");
  EXPECT_EQ(message(std::string("\0\1", 2)), "t.stl: not an STL file: 2 bytes of binary data, a binary STL needs 84 or more");
  std::string bin = binary_stl(test::cube(), "binary");
  EXPECT_EQ(message(bin.substr(0, bin.size() - 10)),
            "t.stl: byte 80: binary STL header says 12 triangles (684 bytes), but the file has 674 bytes");
  EXPECT_EQ(message("solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n"), "t.stl:6: file ends inside a facet");
  EXPECT_EQ(message("solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 zero 0\n"),
            "t.stl:5: bad number 'zero' in vertex");
  EXPECT_EQ(message("solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nvertex 1 1 1\n"),
            "t.stl:7: facet with more than 3 vertices");
  EXPECT_EQ(message("solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex inf 1 0\nendloop\nendfacet\n"),
            "t.stl: vertex 2 has a non-finite coordinate");
  EXPECT_EQ(message("solid x\nfacets\n"), "t.stl:2: expected 'facet' or 'endsolid', found 'facets'");
}

TEST(Stl, WriteReadRoundTrip) {
  Mesh m = test::cube();
  m.uv.values = {{0, 0}};
  m.uv.index.assign(12, Tri{0, 0, 0});
  const auto dir = test::temp_dir("stl");
  for (bool binary : {true, false}) {
    const std::string path = (dir / (binary ? "b.stl" : "a.stl")).string();
    io::WriteOptions o;
    o.binary = binary;
    io::WriteReport wr;
    io::write_mesh(m, path, o, &wr);
    ASSERT_EQ(wr.warnings.size(), 1u);
    EXPECT_EQ(wr.warnings[0], path + ": STL stores only triangles; dropped uv");
    const Mesh back = io::read_mesh(path);
    EXPECT_EQ(back.positions.size(), 8u);
    expect_same_corners(m, back);
  }
}

TEST(Stl, HorseRoundTrip) {
  TEXFORGE_REQUIRE_SHARED(path, "meshes/horse/horse.ply");
  const Mesh m = io::read_mesh(path);
  const auto dir = test::temp_dir("stl-horse");
  io::write_mesh(m, (dir / "h.stl").string());
  const Mesh back = io::read_mesh((dir / "h.stl").string());
  EXPECT_EQ(back.positions.size(), m.positions.size());
  expect_same_corners(m, back);
}

}  // namespace
}  // namespace texforge
