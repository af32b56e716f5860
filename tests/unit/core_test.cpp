#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "core/core.hpp"
#include "test_util.hpp"

namespace texforge {
namespace {

TEST(Error, FormatsFileAndLine) {
  EXPECT_STREQ(Error::at_line("a.obj", 12, "bad index").what(), "a.obj:12: bad index");
  EXPECT_STREQ(Error::at_byte("a.ply", 99, "truncated").what(), "a.ply: byte 99: truncated");
  EXPECT_STREQ(Error("a.stl", "empty").what(), "a.stl: empty");
  EXPECT_EQ(Error::at_line("f", 3, "m").position(), 3u);
}

TEST(Mesh, ValidateCatchesBadIndicesAndNonFinite) {
  Mesh m = test::cube();
  EXPECT_NO_THROW(validate(m, "cube"));
  Mesh bad = m;
  bad.triangles[3][1] = 8;
  EXPECT_THROW(validate(bad, "cube"), Error);
  bad = m;
  bad.positions[2].y = std::nanf("");
  EXPECT_THROW(validate(bad, "cube"), Error);
  bad = m;
  bad.uv.values = {{0, 0}};
  bad.uv.index.assign(11, Tri{0, 0, 0});  // one triple short
  EXPECT_THROW(validate(bad, "cube"), Error);
  bad.uv.index.assign(12, Tri{0, 0, 1});  // index 1 past the single value
  EXPECT_THROW(validate(bad, "cube"), Error);
}

// Issue 17: NaN/Inf in uvs, normals and colours are errors too, named by what and which value.
TEST(Mesh, ValidateRejectsNonFiniteAttributes) {
  const Mesh m = test::cube();
  Mesh bad = m;
  bad.uv.values = {{0, 0}, {std::nanf(""), 0}};
  bad.uv.index.assign(m.triangles.size(), Tri{0, 0, 0});
  EXPECT_EQ(test::error_of([&] { validate(bad, "c"); }), "c: texture coordinate 1 has a non-finite value");
  bad = m;
  bad.normal.values = {{0, 0, 1}, {0, INFINITY, 1}};
  bad.normal.index.assign(m.triangles.size(), Tri{0, 1, 0});
  EXPECT_EQ(test::error_of([&] { validate(bad, "c"); }), "c: normal 1 has a non-finite value");
  bad = m;
  bad.colors.assign(m.positions.size(), Vec4f{1, 1, 1, 1});
  bad.colors[5].w = -INFINITY;
  EXPECT_EQ(test::error_of([&] { validate(bad, "c"); }), "c: vertex colour 5 has a non-finite value");
  bad.colors[5].w = 1;
  EXPECT_NO_THROW(validate(bad, "c"));
}

TEST(Mesh, BoundsAndArea) {
  const Mesh m = test::cube();
  const Bounds b = bounds(m);
  EXPECT_EQ(b.min, (Vec3f{0, 0, 0}));
  EXPECT_EQ(b.max, (Vec3f{1, 1, 1}));
  double total = 0;
  for (size_t f = 0; f < m.triangles.size(); ++f) total += triangle_area(m, f);
  EXPECT_NEAR(total, 6.0, 1e-12);
}

TEST(Image, MakeAndRows) {
  Image img = make_image(3, 2, 4, PixelType::u16, ColorSpace::linear);
  EXPECT_EQ(img.data.size(), 3u * 2 * 4 * 2);
  img.row<uint16_t>(1)[2] = 65535;
  EXPECT_EQ(img.data[img.row_bytes() + 4], 0xff);
  EXPECT_THROW(make_image(0, 2, 3, PixelType::u8, ColorSpace::srgb), Error);
  EXPECT_THROW(make_image(2, 2, 5, PixelType::u8, ColorSpace::srgb), Error);
  EXPECT_THROW(make_image(1 << 20, 1 << 20, 4, PixelType::f32, ColorSpace::linear), Error);
}

TEST(Image, SrgbRoundTrip) {
  for (float c = 0.f; c <= 1.f; c += 0.01f) EXPECT_NEAR(linear_to_srgb(srgb_to_linear(c)), c, 1e-5f);
  EXPECT_NEAR(srgb_to_linear(0.5f), 0.21404f, 1e-4f);
}

TEST(Camera, ProjectMatchesPinholeAndInvertsDistortion) {
  Camera c;
  c.width = 640, c.height = 480;
  c.fx = 500, c.fy = 510, c.cx = 320.5, c.cy = 240.5;
  // Camera at (0,0,-5) looking down +z.
  c.t = {0, 0, 5};
  const auto px = project(c, {1, 0.5, 0});
  ASSERT_TRUE(px);
  EXPECT_NEAR(px->x, 320.5 + 500 * 0.2, 1e-9);
  EXPECT_NEAR(px->y, 240.5 + 510 * 0.1, 1e-9);
  EXPECT_FALSE(project(c, {0, 0, -6}));  // behind the camera
  const Vec3d centre = camera_center(c);
  EXPECT_NEAR(centre.z, -5, 1e-12);

  c.k1 = -0.2, c.k2 = 0.05, c.p1 = 0.001, c.p2 = -0.002, c.k3 = 0.01;
  for (double x = -0.5; x <= 0.5; x += 0.1)
    for (double y = -0.4; y <= 0.4; y += 0.1) {
      const Vec2d d = distort(c, {x, y});
      const auto u = undistort(c, d);
      ASSERT_TRUE(u);
      EXPECT_NEAR(u->x, x, 1e-9);
      EXPECT_NEAR(u->y, y, 1e-9);
    }
  // pixel_ray goes back through the projected point.
  const auto p2 = project(c, {0.7, -0.3, 1});
  ASSERT_TRUE(p2);
  const auto ray = pixel_ray(c, *p2);
  ASSERT_TRUE(ray);
  const Vec3d dir = normalized(Vec3d{0.7, -0.3, 1} - centre);
  EXPECT_NEAR(dot(*ray, dir), 1.0, 1e-12);
}

TEST(File, AtomicWriteLeavesNothingOnFailure) {
  const auto dir = test::temp_dir("atomic");
  const std::string path = (dir / "out.txt").string();
  EXPECT_THROW(write_file_atomic(path, [](std::ostream& o) {
                 o << "partial";
                 throw Error("boom");
               }),
               Error);
  EXPECT_TRUE(std::filesystem::is_empty(dir));
  write_file_atomic(path, [](std::ostream& o) { o << "whole"; });
  const auto bytes = read_file(path);
  EXPECT_EQ(std::string(bytes.begin(), bytes.end()), "whole");
  EXPECT_THROW(read_file((dir / "missing").string()), Error);
  EXPECT_THROW(read_file(dir.string()), Error);
  {
    const MappedFile mapped(path);
    EXPECT_EQ(mapped.view(), "whole");
    mapped.release_pages();  // pages dropped, the view still reads the file
    EXPECT_EQ(mapped.view(), "whole");
    write_file_atomic((dir / "empty").string(), "", 0);
    EXPECT_TRUE(MappedFile((dir / "empty").string()).view().empty());
    EXPECT_THROW(MappedFile((dir / "missing").string()), Error);
    EXPECT_THROW(MappedFile(dir.string()), Error);
  }
  EXPECT_EQ(extension_of("a/b/C.OBJ"), "obj");
  EXPECT_EQ(extension_of("noext"), "");
}

}  // namespace
}  // namespace texforge
