#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>

#include "core/error.hpp"
#include "core/file.hpp"
#include "io/io.hpp"
#include "test_util.hpp"

namespace texforge {
namespace {
namespace fs = std::filesystem;

Mesh read_obj_text(const std::string& text, io::ReadReport* r = nullptr, const std::string& dir = "") {
  return io::read_mesh(text, io::MeshFormat::obj, {"t.obj", dir}, r);
}

std::string message(const std::string& text) {
  return test::error_of([&] { read_obj_text(text); });
}

bool has_warning(const io::ReadReport& r, const std::string& part) {
  for (const auto& w : r.warnings) {
    if (w.find(part) != std::string::npos) return true;
  }
  return false;
}

void write_text(const fs::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary) << text;
}

const char* kSquare = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\n";

TEST(Obj, EveryIndexForm) {
  {
    const Mesh m = read_obj_text(std::string(kSquare) + "f 1 2 3\n");
    EXPECT_EQ(m.triangles.size(), 1u);
    EXPECT_TRUE(m.uv.empty());
    EXPECT_TRUE(m.normal.empty());
  }
  {
    const Mesh m = read_obj_text(std::string(kSquare) + "f 1/4 2/3 3/2\n");
    ASSERT_FALSE(m.uv.empty());
    EXPECT_TRUE(m.normal.empty());
    EXPECT_EQ(m.uv.index[0], (Tri{3, 2, 1}));
    EXPECT_EQ(m.uv.at(0, 0), (Vec2f{0, 1}));
  }
  {
    const Mesh m = read_obj_text(std::string(kSquare) + "f 1//1 2//1 3//1\n");
    EXPECT_TRUE(m.uv.empty());
    ASSERT_FALSE(m.normal.empty());
    EXPECT_EQ(m.normal.at(0, 2), (Vec3f{0, 0, 1}));
  }
  {
    const Mesh m = read_obj_text(std::string(kSquare) + "f 1/1/1 2/2/1 3/3/1 4/4/1\n");
    ASSERT_EQ(m.triangles.size(), 2u);
    ASSERT_EQ(m.uv.index.size(), 2u);
    ASSERT_EQ(m.normal.index.size(), 2u);
    // uv index follows the position index corner by corner
    for (size_t f = 0; f < 2; ++f) {
      for (int c = 0; c < 3; ++c) EXPECT_EQ(m.uv.index[f][c], m.triangles[f][c]);
    }
  }
}

TEST(Obj, NegativeIndicesAreRelative) {
  const Mesh m = read_obj_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf -3/-3 -2/-2 -1/-1\n"
                               "v 5 5 5\nf -4 -3 -1\n");
  ASSERT_EQ(m.triangles.size(), 2u);
  EXPECT_EQ(m.triangles[0], (Tri{0, 1, 2}));
  EXPECT_EQ(m.triangles[1], (Tri{0, 1, 3}));
  EXPECT_EQ(m.uv.index[0], (Tri{0, 1, 2}));
}

TEST(Obj, MixedFormsKeepUvWithSharedZero) {
  io::ReadReport r;
  const Mesh m = read_obj_text(std::string(kSquare) + "f 1 2 3\nf 1/1 3/3 4/4\n", &r);
  ASSERT_EQ(m.triangles.size(), 2u);
  ASSERT_EQ(m.uv.index.size(), 2u);
  EXPECT_EQ(m.uv.values.size(), 5u);  // 4 + the shared (0,0)
  EXPECT_EQ(m.uv.index[0], (Tri{4, 4, 4}));
  EXPECT_EQ(m.uv.at(0, 1), (Vec2f{0, 0}));
  EXPECT_EQ(m.uv.index[1], (Tri{0, 2, 3}));
  EXPECT_TRUE(has_warning(r, "3 face corners have no texture coordinate"));
}

TEST(Obj, NonConvexPolygonIsTriangulatedInside) {
  io::ReadReport r;
  const Mesh m = read_obj_text("v 0 0 0\nv 2 0 0\nv 2 1 0\nv 1 1 0\nv 1 2 0\nv 0 2 0\nf 1 2 3 4 5 6\n", &r);
  ASSERT_EQ(m.triangles.size(), 4u);
  EXPECT_EQ(r.faces_by_arity.at(6), 1u);
  double area = 0;
  for (const Tri& t : m.triangles) {
    const Vec3f a = m.positions[t[0]], b = m.positions[t[1]], c = m.positions[t[2]];
    const double s = 0.5 * ((b.x - a.x) * (c.y - a.y) - (c.x - a.x) * (b.y - a.y));
    EXPECT_GT(s, 0);
    area += s;
  }
  EXPECT_NEAR(area, 3.0, 1e-9);
}

TEST(Obj, GroupsAndMaterialsBecomeSegments) {
  const Mesh m = read_obj_text(
      "v 0 0 0\nv 1 0 0\nv 0 1 0\n"
      "f 1 2 3\n"                       // before any g: "default"
      "g body\nusemtl red\nf 1 2 3\n"   // body/red
      "usemtl blue\nf 1 2 3\n"          // body/blue
      "o head\nf 1 2 3\n"               // head/blue
      "g body\nusemtl red\nf 1 2 3\n"   // body/red again: same segment
      "usemtl\nf 1 2 3\n");             // body, no material
  ASSERT_EQ(m.face_segment.size(), 6u);
  ASSERT_EQ(m.segments.size(), 5u);
  EXPECT_EQ(m.face_segment, (std::vector<int32_t>{0, 1, 2, 3, 1, 4}));
  EXPECT_EQ(m.segments[0].name, "default");
  EXPECT_EQ(m.segments[0].material, -1);
  EXPECT_EQ(m.segments[1].name, "body");
  EXPECT_EQ(m.segments[3].name, "head");
  EXPECT_EQ(m.segments[4].material, -1);
  ASSERT_EQ(m.materials.size(), 2u);
  EXPECT_EQ(m.materials[size_t(m.segments[1].material)].name, "red");
  EXPECT_EQ(m.materials[size_t(m.segments[2].material)].name, "blue");
}

TEST(Obj, NoGroupsMeansNoSegments) {
  const Mesh m = read_obj_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  EXPECT_TRUE(m.segments.empty());
  EXPECT_TRUE(m.face_segment.empty());
}

TEST(Obj, ContinuationsCommentsCrlfAndIgnoredStatements) {
  io::ReadReport r;
  const Mesh m = read_obj_text(
      "# comment\r\n  v 0 0 0 # trailing\r\nv 1 \\\r\n 0 0\r\nv 0 1 0\r\nv 1 1 0\r\n"
      "s 1\r\nl 1 2\r\np 1\r\nvp 0.5\r\ncstype bezier\r\nf 1 2 \\\n 3\r\nf 2 4 3\r\n\r\n",
      &r);
  ASSERT_EQ(m.positions.size(), 4u);
  EXPECT_EQ(m.positions[1], (Vec3f{1, 0, 0}));
  ASSERT_EQ(m.triangles.size(), 2u);
  EXPECT_EQ(m.triangles[0], (Tri{0, 1, 2}));
  EXPECT_TRUE(has_warning(r, "2 lines with unsupported keywords ignored (first: 'vp' on line 10)"));
  EXPECT_TRUE(has_warning(r, "2 line/point elements ignored"));
  // Line numbers count the joined lines: the error is on line 4 of the file.
  EXPECT_EQ(message("v 0 0 0\nv 1 \\\n 0 0\nf 1 2 7\n"), "t.obj:4: vertex index 7 out of range (1..2)");
}

TEST(Obj, VertexColoursAndW) {
  io::ReadReport r;
  const Mesh m = read_obj_text("v 0 0 0 1 0 0\nv 1 0 0 0 1 0 0.5\nv 0 1 0\nv 0 0 1 2\nf 1 2 3\n", &r);
  ASSERT_EQ(m.colors.size(), 4u);
  EXPECT_EQ(m.colors[0], (Vec4f{1, 0, 0, 1}));
  EXPECT_EQ(m.colors[1], (Vec4f{0, 1, 0, 0.5f}));
  EXPECT_EQ(m.colors[2], (Vec4f{1, 1, 1, 1}));
  EXPECT_EQ(m.positions[3], (Vec3f{0, 0, 1}));  // w is a weight, not a divisor
  EXPECT_TRUE(has_warning(r, "2 vertices have no colour"));
}

TEST(Obj, FloatsAreCorrectlyRounded) {
  // Fast-path and fallback forms must give exactly what strtof gives.
  std::mt19937 rng(7);
  std::string text;
  std::vector<float> want;
  char buf[64];
  const char* forms[] = {"%.6f", "%.9g", "%.3e", "%.17g", "%.1f", "%.12f"};
  for (int i = 0; i < 3000; ++i) {
    uint32_t bits = rng();
    float f;
    std::memcpy(&f, &bits, 4);
    if (!std::isfinite(f) || std::fabs(f) > 1e30f) f = float(rng()) * 1e-5f;
    if (i % 3 == 0) f = float(int(rng() % 2000000) - 1000000) / 1000.f;
    text += "v";
    for (int k = 0; k < 3; ++k) {
      const char* form = forms[(i + k) % 6];
      std::snprintf(buf, sizeof buf, form, double(f));
      text += ' ';
      text += buf;
      want.push_back(std::strtof(buf, nullptr));
    }
    text += '\n';
  }
  text += "v +1.5 -0 1e-50\nv 1E+2 .5 5.\n";
  want.insert(want.end(), {1.5f, -0.f, 0.f, 100.f, 0.5f, 5.f});
  const Mesh m = read_obj_text(text);
  ASSERT_EQ(m.positions.size() * 3, want.size());
  for (size_t i = 0; i < want.size(); ++i) {
    const float got = m.positions[i / 3][int(i % 3)];
    ASSERT_EQ(std::memcmp(&got, &want[i], 4), 0) << "value " << i << ": " << got << " vs " << want[i];
  }
}

TEST(Obj, ErrorsNameTheLine) {
  EXPECT_EQ(message(""), "t.obj: empty file");
  EXPECT_EQ(message("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n"), "t.obj:4: vertex index 9 out of range (1..3)");
  EXPECT_EQ(message("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -4\n"), "t.obj:4: vertex index -4 out of range (-3..-1)");
  EXPECT_EQ(message("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n"), "t.obj:4: vertex index 0 is invalid (obj indices start at 1)");
  EXPECT_EQ(message("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/1 2/1 3/1\n"),
            "t.obj:4: texture coordinate index 1 out of range (no texture coordinates defined before this line)");
  EXPECT_EQ(message("v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//2 3//1\n"), "t.obj:5: normal index 2 out of range (1..1)");
  EXPECT_EQ(message("v 0 0 x\n"), "t.obj:1: bad number in 'v' line");
  EXPECT_EQ(message("v 0 0\n"), "t.obj:1: 'v' line has 2 numbers, expected 3, 4 (x y z w), 6 or 7 (x y z r g b [a])");
  EXPECT_EQ(message("v 0 0 0\nvt 0 q\n"), "t.obj:2: bad number in 'vt' line");
  EXPECT_EQ(message("v 0 0 0\nvn 0 0\n"), "t.obj:2: 'vn' line has 2 numbers, expected 3");
  EXPECT_EQ(message("v 0 0 0\nf 1 a 1\n"), "t.obj:2: bad vertex index 'a' in 'f' line");
  EXPECT_EQ(message("v 0 0 0\nf 1 1x 1\n"), "t.obj:2: bad face corner '1x'");
  EXPECT_EQ(message("v 0 0 0\nf 1 99999999999999999999999 1\n"),
            "t.obj:2: vertex index 99999999999999999999999 out of range (1..1)");
  EXPECT_EQ(message("\x01\x02garbage\n"), "t.obj:1: not an obj file: unexpected '\\x01\\x02garbage'");
  EXPECT_EQ(message("# only a comment\n"), "t.obj: no vertices found: not an obj file?");
  EXPECT_EQ(message("v 0 0 nan\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"), "t.obj: vertex 0 has a non-finite coordinate");
}

TEST(Obj, ShortFacesAndHugePolygonsAreSafe) {
  io::ReadReport r;
  std::string text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\nf\n";
  text += "f";
  for (int i = 0; i < 2000; ++i) {
    text += ' ';
    text += std::to_string(i % 3 + 1);
  }
  text += "\n";
  const Mesh m = read_obj_text(text, &r);
  EXPECT_EQ(m.triangles.size(), 1998u);
  EXPECT_EQ(r.faces_by_arity.at(2), 1u);
  EXPECT_EQ(r.faces_by_arity.at(0), 1u);
  EXPECT_EQ(r.faces_by_arity.at(2000), 1u);
  EXPECT_TRUE(has_warning(r, "2 faces with fewer than 3 vertices were skipped"));
  EXPECT_TRUE(has_warning(r, "fan-triangulated"));
}

TEST(Obj, MtlMaterialsTexturesAndMissingFiles) {
  const fs::path dir = test::temp_dir("obj-mtl");
  fs::create_directories(dir / "maps");
  write_text(dir / "maps" / "albedo.png", "png");
  write_text(dir / "maps" / "normal map.png", "png");
  write_text(dir / "my materials.mtl",
             "# mtl\nnewmtl skin\nKd 0.5 0.25 1\nd 0.75\nmap_Kd -o 0.1 0.2 -clamp on maps/albedo.png\n"
             "map_Bump -bm 1.0 maps/normal map.png\nmap_ao maps/missing_ao.png\n"
             "newmtl metal\r\nKd 1 1 1\r\nbump maps/height.png\r\nnorm maps/albedo.png\r\n");
  write_text(dir / "b.mtl", "newmtl extra\nKd 0 1 0\n");
  write_text(dir / "m.obj",
             "mtllib my materials.mtl\nmtllib b.mtl nope.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\n"
             "usemtl skin\nf 1 2 3\nusemtl metal\nf 1 2 3\nusemtl extra\nf 1 2 3\nusemtl undefined\nf 1 2 3\n");
  io::ReadReport r;
  const Mesh m = io::read_mesh((dir / "m.obj").string(), &r);
  ASSERT_EQ(m.materials.size(), 4u);
  const Material& skin = m.materials[0];
  EXPECT_EQ(skin.name, "skin");
  EXPECT_EQ(skin.base_color, (Vec4f{0.5f, 0.25f, 1.f, 0.75f}));
  ASSERT_GE(skin.base_color_texture, 0);
  const Texture& albedo = m.textures[size_t(skin.base_color_texture)];
  EXPECT_EQ(albedo.uri, "maps/albedo.png");
  EXPECT_EQ(albedo.path, (dir / "maps" / "albedo.png").string());
  EXPECT_EQ(albedo.mime_type, "image/png");
  ASSERT_GE(skin.normal_texture, 0);  // map_Bump naming a normal map
  EXPECT_EQ(m.textures[size_t(skin.normal_texture)].uri, "maps/normal map.png");
  ASSERT_GE(skin.occlusion_texture, 0);
  const Material& metal = m.materials[1];
  EXPECT_GE(metal.bump_texture, 0);
  EXPECT_EQ(metal.normal_texture, skin.base_color_texture);  // same file, one texture
  EXPECT_EQ(m.materials[2].name, "extra");
  EXPECT_EQ(m.materials[3].name, "undefined");
  EXPECT_EQ(m.textures.size(), 4u);
  EXPECT_TRUE(has_warning(r, "texture file 'maps/missing_ao.png' not found"));
  EXPECT_TRUE(has_warning(r, "texture file 'maps/height.png' not found"));
  EXPECT_TRUE(has_warning(r, "material library 'nope.mtl' not found"));
  ASSERT_EQ(m.segments.size(), 4u);
}

TEST(Obj, MissingMtlIsAWarningAndNoDirMeansNoFilesystem) {
  const fs::path dir = test::temp_dir("obj-nomtl");
  write_text(dir / "m.obj", "mtllib gone.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl a\nf 1 2 3\n");
  io::ReadReport r;
  const Mesh m = io::read_mesh((dir / "m.obj").string(), &r);
  EXPECT_EQ(m.triangles.size(), 1u);
  EXPECT_EQ(m.materials.size(), 1u);
  EXPECT_TRUE(has_warning(r, "material library 'gone.mtl' not found"));

  io::ReadReport r2;
  read_obj_text("mtllib gone.mtl\nv 0 0 0\n", &r2);
  EXPECT_TRUE(has_warning(r2, "t.obj: mtllib 'gone.mtl' not loaded (no folder to resolve it against)"));
}

Mesh rich_mesh() {
  Mesh m = test::cube();
  m.colors.resize(8);
  for (size_t v = 0; v < 8; ++v) m.colors[v] = {float(v) / 7.f, 0.1f * float(v), 1.f / 3.f, 1.f};
  for (size_t v = 0; v < 8; ++v) m.positions[v] = m.positions[v] * 0.1234567f + Vec3f{1e-7f, -3.3f, 12345.678f};
  m.uv.values = {{0.1f, 0.2f}, {0.3f, 1.f / 3.f}, {0.9f, 0.7f}, {1e-9f, 0.5f}};
  m.normal.values = {{0, 0, 1}, {0.6f, 0.8f, 0}};
  for (size_t f = 0; f < m.triangles.size(); ++f) {
    m.uv.index.push_back({uint32_t(f % 4), uint32_t((f + 1) % 4), uint32_t((f + 2) % 4)});
    m.normal.index.push_back({uint32_t(f % 2), uint32_t(f % 2), uint32_t((f + 1) % 2)});
  }
  m.materials.push_back({});
  m.materials[0].name = "paint";
  m.materials[0].base_color = {0.2f, 0.4f, 0.6f, 0.5f};
  m.segments = {{"left", 0}, {"right side", -1}};
  for (size_t f = 0; f < m.triangles.size(); ++f) m.face_segment.push_back(f < 6 ? 0 : 1);
  return m;
}

TEST(Obj, WriteReadRoundTripIsExact) {
  const Mesh m = rich_mesh();
  const fs::path dir = test::temp_dir("obj-rt");
  const std::string path = (dir / "cube.obj").string();
  io::WriteReport wr;
  io::write_mesh(m, path, {}, &wr);
  ASSERT_EQ(wr.files_written.size(), 2u);
  EXPECT_EQ(wr.files_written[1], (dir / "cube.mtl").string());
  io::ReadReport rr;
  const Mesh back = io::read_mesh(path, &rr);
  EXPECT_TRUE(rr.warnings.empty()) << rr.warnings[0];
  EXPECT_EQ(back.positions, m.positions);
  EXPECT_EQ(back.triangles, m.triangles);
  EXPECT_EQ(back.colors, m.colors);
  EXPECT_EQ(back.uv.values, m.uv.values);
  EXPECT_EQ(back.uv.index, m.uv.index);
  EXPECT_EQ(back.normal.values, m.normal.values);
  EXPECT_EQ(back.normal.index, m.normal.index);
  ASSERT_EQ(back.segments.size(), 2u);
  EXPECT_EQ(back.segments[0].name, "left");
  EXPECT_EQ(back.segments[1].name, "right side");
  EXPECT_EQ(back.segments[1].material, -1);
  EXPECT_EQ(back.face_segment, m.face_segment);
  ASSERT_EQ(back.materials.size(), 1u);
  EXPECT_EQ(back.materials[0].name, "paint");
  EXPECT_EQ(back.materials[0].base_color, m.materials[0].base_color);
}

TEST(Obj, WriterHandlesTexturesOnDiskEmbeddedAndMissing) {
  const fs::path src_dir = test::temp_dir("obj-tex-src");
  const fs::path out_dir = test::temp_dir("obj-tex-out");
  write_text(src_dir / "albedo.png", "albedo-bytes");
  Mesh m = test::cube();
  m.textures.resize(3);
  m.textures[0].path = (src_dir / "albedo.png").string();
  m.textures[0].uri = "albedo.png";
  m.textures[1].data = {0x89, 'P', 'N', 'G'};
  m.textures[1].mime_type = "image/png";
  m.textures[2].path = (src_dir / "gone.png").string();
  m.textures[2].uri = "gone.png";
  m.materials.resize(1);
  m.materials[0].name = "mat";
  m.materials[0].base_color_texture = 0;
  m.materials[0].normal_texture = 1;
  m.materials[0].occlusion_texture = 2;
  m.segments = {{"all", 0}};
  m.face_segment.assign(m.triangles.size(), 0);
  const std::string path = (out_dir / "out.obj").string();
  io::WriteReport wr;
  io::write_mesh(m, path, {}, &wr);
  EXPECT_TRUE(fs::exists(out_dir / "out_tex1.png"));
  ASSERT_EQ(wr.warnings.size(), 1u);
  EXPECT_NE(wr.warnings[0].find("gone.png"), std::string::npos);

  io::ReadReport rr;
  const Mesh back = io::read_mesh(path, &rr);
  ASSERT_EQ(back.materials.size(), 1u);
  const Material& mat = back.materials[0];
  ASSERT_GE(mat.base_color_texture, 0);
  ASSERT_GE(mat.normal_texture, 0);
  // A texture from another folder is copied beside the OBJ (the output stands on its own).
  EXPECT_TRUE(fs::equivalent(back.textures[size_t(mat.base_color_texture)].path, out_dir / "albedo.png"));
  EXPECT_EQ(back.textures[size_t(mat.normal_texture)].uri, "out_tex1.png");
  const std::vector<char> bytes = read_file((out_dir / "out_tex1.png").string());
  EXPECT_EQ(bytes.size(), 4u);
}

TEST(Obj, RealFiles) {
  struct Case {
    const char* file;
    size_t vertices, triangles, uvs;
    uint32_t arity;
    uint64_t faces;
  };
  const Case cases[] = {
      {"meshes/spot/spot_triangulated.obj", 2930, 5856, 3225, 3, 5856},
      {"meshes/spot/spot_quadrangulated.obj", 2930, 5856, 3225, 4, 2928},
      {"meshes/bunny/stanford-bunny.obj", 35947, 69451, 0, 3, 69451},
      {"meshes/ogre/ogre.obj", 62194, 124008, 0, 3, 124008},
      {"meshes/teapot/teapot.obj", 3644, 6320, 0, 3, 6320},
      {"meshes/fandisk/fandisk.obj", 6475, 12946, 0, 3, 12946},
      {"meshes/camel/camel_b.obj", 2032, 3576, 2032, 3, 3576},
  };
  TEXFORGE_REQUIRE_SHARED(root, "meshes");
  for (const Case& c : cases) {
    SCOPED_TRACE(c.file);
    TEXFORGE_REQUIRE_SHARED(path, c.file);
    io::ReadReport r;
    const Mesh m = io::read_mesh(path, &r);
    EXPECT_EQ(m.positions.size(), c.vertices);
    EXPECT_EQ(m.triangles.size(), c.triangles);
    EXPECT_EQ(m.uv.values.size(), c.uvs);
    EXPECT_EQ(m.uv.index.size(), c.uvs ? c.triangles : 0u);
    EXPECT_EQ(r.faces_by_arity.at(c.arity), c.faces);
  }
}

}  // namespace
}  // namespace texforge

namespace texforge {
namespace {

TEST(Obj, ContinuedNameStatements) {
  const Mesh m = read_obj_text("v 0 0 0\nv 1 0 0\nv 0 1 0\ng left \\\n  arm\nusemtl skin\\\r\n_tone\nf 1 2 3\n");
  ASSERT_EQ(m.segments.size(), 1u);
  EXPECT_EQ(m.segments[0].name, "left arm");
  ASSERT_EQ(m.materials.size(), 1u);
  EXPECT_EQ(m.materials[0].name, "skin   _tone");  // backslash-CR-LF becomes three blanks
}

TEST(Obj, ByteOrderMarkIsSkipped) {
  const Mesh m = read_obj_text("\xEF\xBB\xBFv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  EXPECT_EQ(m.triangles.size(), 1u);
}

TEST(Obj, WriterKeepsNamesOnOneLine) {
  Mesh m = test::cube();
  m.materials.resize(1);
  m.materials[0].name = "two\nlines";
  m.segments = {{"a\rb", 0}};
  m.face_segment.assign(m.triangles.size(), 0);
  const fs::path dir = test::temp_dir("obj-names");
  const std::string path = (dir / "n.obj").string();
  io::write_mesh(m, path);
  const Mesh back = io::read_mesh(path);
  ASSERT_EQ(back.segments.size(), 1u);
  EXPECT_EQ(back.segments[0].name, "a_b");
  ASSERT_EQ(back.materials.size(), 1u);
  EXPECT_EQ(back.materials[0].name, "two_lines");
}

TEST(Obj, MutatedInputNeverCrashes) {
  // A deterministic mini-fuzz: every mutation either loads or throws texforge::Error.
  const std::string base = std::string("mtllib a.mtl\n") + kSquare +
                           "g a\nusemtl m\nf 1/1/1 2/2/1 3/3/1 4/4/1\nf -1 -2 -3\nl 1 2\nf 1//1 2//1 \\\n 3//1\n";
  std::mt19937 rng(12345);
  const char alphabet[] = "0123456789-+./\\ \n\r#vtnfgoe\x00\xff";
  int loaded = 0;
  for (int i = 0; i < 4000; ++i) {
    std::string text = base;
    const int edits = 1 + int(rng() % 4);
    for (int k = 0; k < edits; ++k) {
      const size_t at = rng() % text.size();
      switch (rng() % 4) {
        case 0: text[at] = alphabet[rng() % (sizeof alphabet - 1)]; break;
        case 1: text.erase(at, 1 + rng() % 4); break;
        case 2: text = text.substr(0, at) + alphabet[rng() % (sizeof alphabet - 1)] + text.substr(at); break;
        case 3: text.resize(at); break;
      }
      if (text.empty()) text.push_back('v');
    }
    try {
      io::ReadReport r;
      read_obj_text(text, &r);
      ++loaded;
    } catch (const Error&) {
    }
  }
  EXPECT_GT(loaded, 100);
}

TEST(Obj, RealFileRoundTrip) {
  TEXFORGE_REQUIRE_SHARED(path, "meshes/spot/spot_quadrangulated.obj");
  const Mesh m = io::read_mesh(path);
  const fs::path dir = test::temp_dir("obj-spot");
  const std::string out = (dir / "spot.obj").string();
  io::write_mesh(m, out);
  const Mesh back = io::read_mesh(out);
  EXPECT_EQ(back.positions, m.positions);
  EXPECT_EQ(back.triangles, m.triangles);
  EXPECT_EQ(back.uv.values, m.uv.values);
  EXPECT_EQ(back.uv.index, m.uv.index);
}

}  // namespace
}  // namespace texforge
