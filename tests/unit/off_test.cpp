#include <gtest/gtest.h>

#include "core/error.hpp"
#include "io/io.hpp"
#include "test_util.hpp"

namespace texforge {
namespace {

Mesh read_off_text(const std::string& text, io::ReadReport* r = nullptr) {
  return io::read_mesh(text, io::MeshFormat::off, {"t.off", ""}, r);
}

TEST(Off, ReadsPolygonsCommentsAndColours) {
  io::ReadReport r;
  const Mesh m = read_off_text(
      "COFF # colours\n4 2 0\n0 0 0 255 0 0 255\n1 0 0 0 255 0 255\n1 1 0 0 0 255 255\n0 1 0 10 10 10 255\n"
      "# faces\n4 0 1 2 3\n3 0 2 3\n",
      &r);
  EXPECT_EQ(m.positions.size(), 4u);
  EXPECT_EQ(m.triangles.size(), 3u);
  EXPECT_EQ(r.faces_by_arity.at(4), 1u);
  EXPECT_EQ(r.faces_by_arity.at(3), 1u);
  ASSERT_EQ(m.colors.size(), 4u);
  EXPECT_FLOAT_EQ(m.colors[1].y, 1.f);
}

TEST(Off, CountsOnHeaderLineAndNormals) {
  const Mesh m = read_off_text("NOFF 3 1 0\n0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 0 1\n3 0 1 2\n");
  EXPECT_EQ(m.triangles.size(), 1u);
  ASSERT_FALSE(m.normal.empty());
  EXPECT_EQ(m.normal.at(0, 2).z, 1.f);
}

TEST(Off, ErrorsNameTheLine) {
  auto message = [](const std::string& text) {
    return test::error_of([&] { read_off_text(text); });
  };
  EXPECT_EQ(message(""), "t.off: empty file: expected an OFF header");
  EXPECT_EQ(message("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n"), "t.off:6: vertex index 7 out of range (0..2)");
  EXPECT_EQ(message("OFF\n3 1 0\n0 0 0\n1 0 0\n"), "t.off:4: file ends after 2 of 3 vertices");
  EXPECT_EQ(message("OFF\n99999999999 1 0\n"),
            "t.off:2: header counts (99999999999 vertices, 1 faces) exceed what the file size allows");
  EXPECT_EQ(message("OFF\n3 1 0\n0 0 x\n"), "t.off:3: bad number in vertex line");
  EXPECT_EQ(message("PLY\n"), "t.off:1: not an OFF file: expected 'OFF' header, found 'PLY'");
  EXPECT_EQ(message("OFF\n3 1 0\n0 0 nan\n1 0 0\n0 1 0\n3 0 1 2\n"), "t.off: vertex 0 has a non-finite coordinate");
}

TEST(Off, NonConvexPolygonIsTriangulatedInside) {
  // An L-shaped hexagon: a fan from vertex 0 would put a triangle outside the polygon.
  const Mesh m = read_off_text("OFF\n6 1 0\n0 0 0\n2 0 0\n2 1 0\n1 1 0\n1 2 0\n0 2 0\n6 0 1 2 3 4 5\n");
  ASSERT_EQ(m.triangles.size(), 4u);
  double area = 0;
  for (size_t f = 0; f < m.triangles.size(); ++f) {
    const auto& t = m.triangles[f];
    const Vec3f a = m.positions[t[0]], b = m.positions[t[1]], c = m.positions[t[2]];
    const double signed_area = 0.5 * ((b.x - a.x) * (c.y - a.y) - (c.x - a.x) * (b.y - a.y));
    EXPECT_GT(signed_area, 0) << "triangle " << f << " is flipped (outside the polygon)";
    area += signed_area;
  }
  EXPECT_NEAR(area, 3.0, 1e-9);
}

TEST(Off, WriteReadRoundTrip) {
  Mesh m = test::cube();
  m.colors.assign(8, Vec4f{0.25f, 0.5f, 0.75f, 1.f});
  const auto dir = test::temp_dir("off");
  const std::string path = (dir / "cube.off").string();
  io::write_mesh(m, path);
  const Mesh back = io::read_mesh(path);
  EXPECT_EQ(back.positions, m.positions);
  EXPECT_EQ(back.triangles, m.triangles);
  ASSERT_EQ(back.colors.size(), 8u);
  EXPECT_FLOAT_EQ(back.colors[3].z, 0.75f);
}

}  // namespace
}  // namespace texforge
