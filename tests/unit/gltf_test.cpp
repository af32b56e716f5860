#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "core/error.hpp"
#include "core/file.hpp"
#include "io/io.hpp"
#include "test_util.hpp"

namespace texforge {
namespace {
namespace fs = std::filesystem;

// Cube with a uv seam layout, per-corner normals (one per face side), tangents, colours, two
// segments with two materials and an embedded "texture". UV values are dyadic so 1 - (1 - v) is
// exact in float.
Mesh rich_cube() {
  Mesh m = test::cube();
  const size_t nf = m.triangles.size();
  m.uv.values = {{0.f, 0.f}, {0.25f, 0.f}, {0.25f, 0.5f}, {0.f, 0.5f}, {0.75f, 0.125f}};
  m.normal.values = {{0, 0, -1}, {0, 0, 1}, {0, -1, 0}, {1, 0, 0}, {0, 1, 0}, {-1, 0, 0}};
  m.tangent.values = {{1, 0, 0, 1}, {0, 1, 0, -1}};
  for (size_t f = 0; f < nf; ++f) {
    m.uv.index.push_back(f % 2 ? Tri{0, 2, 3} : Tri{0, 1, 2});
    if (f == 5) m.uv.index.back() = {4, 1, 2};
    const uint32_t side = uint32_t(f / 2);
    m.normal.index.push_back({side, side, side});
    m.tangent.index.push_back({uint32_t(f % 2), uint32_t(f % 2), 0});
  }
  for (size_t v = 0; v < m.positions.size(); ++v) m.colors.push_back({float(v) / 8.f, 0.5f, 1.f, v % 2 ? 1.f : 0.25f});
  m.segments = {{"front", 0}, {"back", 1}};
  for (size_t f = 0; f < nf; ++f) m.face_segment.push_back(f < 4 ? 0 : 1);
  Texture t;
  t.mime_type = "image/png";
  // Smallest valid-looking PNG prefix is enough: the writer only sniffs the signature.
  t.data = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n', 1, 2, 3, 4, 5};
  m.textures.push_back(t);
  Material a;
  a.name = "red";
  a.base_color = {1.f, 0.f, 0.f, 1.f};
  a.base_color_texture = 0;
  Material b;
  b.name = "blue";
  b.base_color = {0.f, 0.f, 1.f, 0.5f};
  b.normal_texture = 0;
  m.materials = {a, b};
  return m;
}

// Corner-by-corner comparison: the reader re-indexes, so compare values, not indices.
void expect_same_corners(const Mesh& a, const Mesh& b) {
  ASSERT_EQ(a.triangles.size(), b.triangles.size());
  for (size_t f = 0; f < a.triangles.size(); ++f)
    for (int c = 0; c < 3; ++c) {
      EXPECT_EQ(a.positions[a.triangles[f][c]], b.positions[b.triangles[f][c]]) << f << "/" << c;
      if (!a.uv.empty()) {
        EXPECT_EQ(a.uv.at(f, c), b.uv.at(f, c)) << f << "/" << c;
      }
      if (!a.normal.empty()) {
        EXPECT_EQ(a.normal.at(f, c), b.normal.at(f, c)) << f << "/" << c;
      }
      if (!a.tangent.empty()) {
        EXPECT_EQ(a.tangent.at(f, c), b.tangent.at(f, c)) << f << "/" << c;
      }
      if (!a.colors.empty()) {  // linear in the file: sRGB conversions both ways
        ASSERT_FALSE(b.colors.empty());
        for (int k = 0; k < 4; ++k) EXPECT_NEAR(a.colors[a.triangles[f][c]][k], b.colors[b.triangles[f][c]][k], 2e-6f) << f << "/" << c;
      }
    }
}

class GltfRoundTrip : public ::testing::TestWithParam<const char*> {};

TEST_P(GltfRoundTrip, ExactForEveryAttribute) {
  const Mesh in = rich_cube();
  const fs::path dir = test::temp_dir("gltf-rt");
  const std::string path = (dir / (std::string("cube.") + GetParam())).string();
  io::WriteReport wr;
  io::write_mesh(in, path, {}, &wr);
  EXPECT_TRUE(wr.warnings.empty()) << wr.warnings.front();
  io::ReadReport rr;
  const Mesh out = io::read_mesh(path, &rr);
  EXPECT_EQ(out.positions.size(), 8u);  // welded back (the colours are per position)
  EXPECT_EQ(out.colors.size(), 8u);
  expect_same_corners(in, out);
  ASSERT_EQ(out.segments.size(), 2u);
  EXPECT_EQ(out.segments[0].material, 0);
  EXPECT_EQ(out.segments[1].material, 1);
  EXPECT_EQ(out.face_segment, in.face_segment);
  ASSERT_EQ(out.materials.size(), 2u);
  EXPECT_EQ(out.materials[0].name, "red");
  EXPECT_EQ(out.materials[1].base_color, (Vec4f{0.f, 0.f, 1.f, 0.5f}));
  EXPECT_EQ(out.materials[0].base_color_texture, 0);
  EXPECT_EQ(out.materials[1].normal_texture, 0);
  ASSERT_EQ(out.textures.size(), 1u);
  EXPECT_EQ(out.textures[0].data, in.textures[0].data);
  EXPECT_EQ(out.textures[0].mime_type, "image/png");
  EXPECT_EQ(rr.faces_by_arity.at(3), 12u);
}

INSTANTIATE_TEST_SUITE_P(Formats, GltfRoundTrip, ::testing::Values("glb", "gltf"));

TEST(Gltf, ExternalBufferAndTextureWhenNotEmbedded) {
  const Mesh in = rich_cube();
  const fs::path dir = test::temp_dir("gltf-ext");
  const std::string path = (dir / "cube.gltf").string();
  io::WriteOptions o;
  o.embed_textures = false;
  io::WriteReport wr;
  io::write_mesh(in, path, o, &wr);
  EXPECT_EQ(wr.files_written.size(), 3u);  // .gltf, texture, .bin
  EXPECT_TRUE(fs::exists(dir / "cube.bin"));
  const Mesh out = io::read_mesh(path);
  expect_same_corners(in, out);
  ASSERT_EQ(out.textures.size(), 1u);
  EXPECT_EQ(out.textures[0].uri, "cube_tex0.png");
  EXPECT_EQ(fs::path(out.textures[0].path), (dir / "cube_tex0.png").lexically_normal());

  // Without its .bin the file is unreadable; without its texture it reads with a warning.
  fs::remove(dir / "cube_tex0.png");
  io::ReadReport rr;
  io::read_mesh(path, &rr);
  ASSERT_EQ(rr.warnings.size(), 1u);
  EXPECT_NE(rr.warnings[0].find("cube_tex0.png not found"), std::string::npos) << rr.warnings[0];
  fs::remove(dir / "cube.bin");
  EXPECT_THROW(io::read_mesh(path), Error);
}

TEST(Gltf, CoincidentVerticesSurviveARoundTrip) {
  // Two triangles touching along an edge through duplicated (coincident) vertices: distinct in
  // the source mesh, so they must stay distinct after writing and reading our own glTF.
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}};
  m.triangles = {{0, 1, 2}, {3, 5, 4}};
  const fs::path dir = test::temp_dir("gltf-coincident");
  for (const char* name : {"a.glb", "a.gltf"}) {
    const std::string path = (dir / name).string();
    io::write_mesh(m, path);
    const Mesh back = io::read_mesh(path);
    EXPECT_EQ(back.positions.size(), 6u) << name;  // vertex order may change, count may not
    ASSERT_EQ(back.triangles.size(), 2u) << name;
    for (size_t f = 0; f < 2; ++f)
      for (int c = 0; c < 3; ++c) EXPECT_EQ(back.positions[back.triangles[f][c]], m.positions[m.triangles[f][c]]) << name;
  }
  // A foreign file without the id attribute is welded by position (the shared edge closes up).
  Mesh welded = m;
  welded.triangles = {{0, 1, 2}, {1, 5, 2}};
  welded.positions = {m.positions[0], m.positions[1], m.positions[2], {}, {}, m.positions[5]};
  const std::string path = (dir / "foreign.glb").string();
  io::write_mesh(m, path);
  std::vector<char> bytes = read_file(path);
  std::string text(bytes.begin(), bytes.end());
  const size_t at = text.find("_TEXFORGE_VERTEX");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 16, "_SOMETHING_ELSE_");  // same length: the GLB chunk sizes stay valid
  write_file_atomic(path, text.data(), text.size());
  const Mesh foreign = io::read_mesh(path);
  EXPECT_EQ(foreign.positions.size(), 4u);
  EXPECT_EQ(foreign.triangles.size(), 2u);
}

TEST(Gltf, UvVIsFlipped) {
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  m.triangles = {{0, 1, 2}};
  m.uv.values = {{0.f, 0.f}, {1.f, 0.f}, {0.f, 0.75f}};
  m.uv.index = {{0, 1, 2}};
  const std::string path = (test::temp_dir("gltf-flip") / "t.gltf").string();
  io::write_mesh(m, path);
  // The glTF file holds v' = 1 - v: look at the embedded buffer through a texforge-free path:
  // re-reading gives back v, and the raw JSON min/max is not written for uvs, so decode here.
  const Mesh back = io::read_mesh(path);
  EXPECT_EQ(back.uv.at(0, 2), (Vec2f{0.f, 0.75f}));
  // A hand-written glTF whose uv is (0, 0) at the top-left reads as v = 1.
  const std::string gltf = R"({"asset":{"version":"2.0"},"buffers":[{"byteLength":60,
    "uri":"data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAAAACAPwAAAAAAAAAAAACAPwAAAAAAAAAA"}],
    "bufferViews":[{"buffer":0,"byteLength":36},{"buffer":0,"byteOffset":36,"byteLength":24}],
    "accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3"},
                 {"bufferView":1,"componentType":5126,"count":3,"type":"VEC2"}],
    "meshes":[{"primitives":[{"attributes":{"POSITION":0,"TEXCOORD_0":1}}]}],
    "nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}]})";
  const Mesh h = io::read_mesh(gltf, io::MeshFormat::gltf, {"h.gltf", ""});
  ASSERT_EQ(h.triangles.size(), 1u);
  EXPECT_EQ(h.uv.at(0, 0), (Vec2f{1.f, 1.f}));  // stored (1, 0)
  EXPECT_EQ(h.uv.at(0, 1), (Vec2f{0.f, 0.f}));  // stored (0, 1)
}

// A minimal glTF with a node hierarchy: the parent translates by (10, 0, 0) and the child
// rotates 90 degrees about z and scales by 2; a second instance mirrors x (winding must flip).
TEST(Gltf, NodeTransformsApplied) {
  const std::string gltf = R"({"asset":{"version":"2.0"},"buffers":[{"byteLength":72,
    "uri":"data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAAAAAAAAAAAAAAAIA/AAAAAAAAAAAAAIA/AAAAAAAAAAAAAIA/"}],
    "bufferViews":[{"buffer":0,"byteLength":36},{"buffer":0,"byteOffset":36,"byteLength":36}],
    "accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3"},
                 {"bufferView":1,"componentType":5126,"count":3,"type":"VEC3"}],
    "meshes":[{"primitives":[{"attributes":{"POSITION":0,"NORMAL":1}}]}],
    "nodes":[{"translation":[10,0,0],"children":[1,2]},
             {"mesh":0,"rotation":[0,0,0.7071067811865476,0.7071067811865476],"scale":[2,2,2]},
             {"mesh":0,"matrix":[-1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]}],
    "scenes":[{"nodes":[0]}],"scene":0})";
  // The normal data decodes as (0,0,1), (0,0,1)... only the first is used below.
  const Mesh m = io::read_mesh(gltf, io::MeshFormat::gltf, {"n.gltf", ""});
  ASSERT_EQ(m.triangles.size(), 2u);
  auto p = [&](size_t f, int c) { return m.positions[m.triangles[f][c]]; };
  // Instance 1: (1,0,0) -> rotate -> (0,1,0) -> scale -> (0,2,0) -> translate -> (10,2,0).
  EXPECT_NEAR(p(0, 1).x, 10.f, 1e-5f);
  EXPECT_NEAR(p(0, 1).y, 2.f, 1e-5f);
  EXPECT_NEAR(p(0, 2).x, 8.f, 1e-5f);  // (0,1,0) -> (-2, 0, 0) + 10
  EXPECT_NEAR(m.normal.at(0, 0).z, 1.f, 1e-6f);
  // Instance 2 mirrors x: (1,0,0) -> (9,0,0); the corners are swapped to keep the facing.
  EXPECT_NEAR(p(1, 0).x, 10.f, 1e-6f);
  EXPECT_NEAR(p(1, 1).x, 10.f, 1e-6f);  // was corner 2, (0,1,0) -> (10,1,0)
  EXPECT_NEAR(p(1, 1).y, 1.f, 1e-6f);
  EXPECT_NEAR(p(1, 2).x, 9.f, 1e-6f);
  EXPECT_EQ(m.segments.size(), 2u);
}

// A 50000-deep chain of translations must neither overflow the stack nor lose precision badly.
TEST(Gltf, DeepNodeChainIsIterative) {
  std::string nodes;
  const int n = 50000;
  for (int i = 0; i < n; ++i) {
    nodes += i + 1 < n ? "{\"translation\":[1,0,0],\"children\":[" + std::to_string(i + 1) + "]}," : "{\"mesh\":0}";
  }
  const std::string gltf = R"({"asset":{"version":"2.0"},"buffers":[{"byteLength":36,
    "uri":"data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA"}],
    "bufferViews":[{"buffer":0,"byteLength":36}],
    "accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3"}],
    "meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],
    "nodes":[)" + nodes + R"(],"scenes":[{"nodes":[0]}]})";
  const Mesh m = io::read_mesh(gltf, io::MeshFormat::gltf, {"deep.gltf", ""});
  ASSERT_EQ(m.triangles.size(), 1u);
  EXPECT_FLOAT_EQ(m.positions[m.triangles[0][0]].x, float(n - 1));
}

TEST(Gltf, SparseAccessors) {
  // POSITION with vertex 2 replaced by (5,5,5); NORMAL sparse-only (zeros but vertex 2).
  const std::string gltf = R"({"asset":{"version":"2.0"},"buffers":[{"byteLength":68,
    "uri":"data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAAAACAPwAAgD8AAAAAAAECAwIAAAAAAKBAAACgQAAAoEA="}],
    "bufferViews":[{"buffer":0,"byteLength":48},{"buffer":0,"byteOffset":48,"byteLength":4},
                   {"buffer":0,"byteOffset":52,"byteLength":4},{"buffer":0,"byteOffset":56,"byteLength":12}],
    "accessors":[{"bufferView":0,"componentType":5126,"count":4,"type":"VEC3",
                  "sparse":{"count":1,"indices":{"bufferView":2,"componentType":5123},"values":{"bufferView":3}}},
                 {"bufferView":1,"componentType":5121,"count":4,"type":"SCALAR"},
                 {"componentType":5126,"count":4,"type":"VEC3",
                  "sparse":{"count":1,"indices":{"bufferView":2,"componentType":5123},"values":{"bufferView":3}}}],
    "meshes":[{"primitives":[{"attributes":{"POSITION":0,"NORMAL":2},"indices":1,"mode":5}]}],
    "nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}]})";
  const Mesh m = io::read_mesh(gltf, io::MeshFormat::gltf, {"sp.gltf", ""});
  ASSERT_EQ(m.triangles.size(), 2u);
  EXPECT_EQ(m.positions[m.triangles[0][2]], (Vec3f{5, 5, 5}));
  EXPECT_EQ(m.positions[m.triangles[0][1]], (Vec3f{1, 0, 0}));
  EXPECT_EQ(m.normal.at(0, 2), (Vec3f{5, 5, 5}));
  EXPECT_EQ(m.normal.at(0, 0), (Vec3f{0, 0, 0}));
}

TEST(Gltf, NormalizedByteColoursAreLinear) {
  // COLOR_0 as normalized unsigned bytes, vec3, tightly packed (3 bytes a vertex).
  const std::string gltf = R"({"asset":{"version":"2.0"},"buffers":[{"byteLength":48,
    "uri":"data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA/wCAAP8AAAD/AAAA"}],
    "bufferViews":[{"buffer":0,"byteLength":36},{"buffer":0,"byteOffset":36,"byteLength":9}],
    "accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3"},
                 {"bufferView":1,"componentType":5121,"normalized":true,"count":3,"type":"VEC3"}],
    "meshes":[{"primitives":[{"attributes":{"POSITION":0,"COLOR_0":1}}]}],
    "nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}]})";
  const Mesh m = io::read_mesh(gltf, io::MeshFormat::gltf, {"c.gltf", ""});
  ASSERT_EQ(m.colors.size(), 3u);
  const Vec4f c = m.colors[m.triangles[0][0]];
  EXPECT_NEAR(c.x, 1.f, 1e-6f);
  EXPECT_EQ(c.y, 0.f);
  EXPECT_NEAR(c.z, linear_to_srgb(128.f / 255.f), 1e-6f);  // about 0.736: sRGB-encoded in texforge
  EXPECT_EQ(c.w, 1.f);
}

TEST(Gltf, StripsFansAndLines) {
  // 4 positions, indices 0 1 2 3 as ubyte; the same buffer drawn as strip, fan and lines.
  const std::string gltf = R"({"asset":{"version":"2.0"},"buffers":[{"byteLength":52,
    "uri":"data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAAAACAPwAAgD8AAAAAAAECAw=="}],
    "bufferViews":[{"buffer":0,"byteLength":48},{"buffer":0,"byteOffset":48,"byteLength":4}],
    "accessors":[{"bufferView":0,"componentType":5126,"count":4,"type":"VEC3"},
                 {"bufferView":1,"componentType":5121,"count":4,"type":"SCALAR"}],
    "meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1,"mode":5},
                             {"attributes":{"POSITION":0},"indices":1,"mode":6},
                             {"attributes":{"POSITION":0},"indices":1,"mode":1}]}],
    "nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}]})";
  io::ReadReport r;
  const Mesh m = io::read_mesh(gltf, io::MeshFormat::gltf, {"s.gltf", ""}, &r);
  ASSERT_EQ(m.triangles.size(), 4u);
  EXPECT_EQ(m.triangles[0], (Tri{0, 1, 2}));
  EXPECT_EQ(m.triangles[1], (Tri{2, 1, 3}));  // odd strip triangle: (b, a, c)
  EXPECT_EQ(m.triangles[2], (Tri{1, 2, 0}));  // fan
  EXPECT_EQ(m.triangles[3], (Tri{2, 3, 0}));
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_EQ(r.warnings[0], "s.gltf: points and lines primitives skipped");
}

TEST(Gltf, ErrorsNameTheFile) {
  auto message = [](const std::string& text, bool binary) {
    return test::error_of([&] { io::read_mesh(text, binary ? io::MeshFormat::glb : io::MeshFormat::gltf, {"e.gltf", ""}); });
  };
  EXPECT_EQ(message("", false), "e.gltf: empty file: expected glTF JSON");
  EXPECT_EQ(message(R"({"asset":{"version":"1.0"}})", false), "e.gltf: unsupported glTF version '1.0' (expected 2.0)");
  EXPECT_EQ(message(std::string("glTX\2\0\0\0\14\0\0\0", 12), true), "e.gltf: byte 0: not a GLB file: bad magic 'glTX'");
  EXPECT_NE(message(R"({"asset":{"version":"2.0"}, "meshes": [)", false).find("e.gltf: "), std::string::npos);
  // External files are never touched without a folder.
  EXPECT_NE(message(R"({"asset":{"version":"2.0"},"buffers":[{"byteLength":4,"uri":"x.bin"}]})", false), "no error");
}

TEST(Gltf, BoxTexturedVariantsAgree) {
  TEXFORGE_REQUIRE_SHARED(base, "gltf/BoxTextured");
  io::ReadReport r;
  const Mesh a = io::read_mesh(base + "/glTF/BoxTextured.gltf", &r);
  EXPECT_TRUE(r.warnings.empty());
  const Mesh b = io::read_mesh(base + "/glTF-Binary/BoxTextured.glb");
  const Mesh c = io::read_mesh(base + "/glTF-Embedded/BoxTextured.gltf");
  for (const Mesh* m : {&a, &b, &c}) {
    EXPECT_EQ(m->triangles.size(), 12u);
    EXPECT_EQ(m->positions.size(), 8u);    // 24 glTF vertices welded to the cube's 8 corners
    EXPECT_EQ(m->uv.values.size(), 21u);   // 24 glTF vertices; corners with equal position and uv share one
    EXPECT_EQ(m->normal.values.size(), 24u);
    ASSERT_EQ(m->materials.size(), 1u);
    EXPECT_EQ(m->materials[0].base_color_texture, 0);
    ASSERT_EQ(m->textures.size(), 1u);
  }
  EXPECT_EQ(a.positions, b.positions);
  EXPECT_EQ(a.positions, c.positions);
  EXPECT_EQ(a.triangles, b.triangles);
  EXPECT_EQ(a.triangles, c.triangles);
  expect_same_corners(a, b);
  expect_same_corners(a, c);
  // The external variant points at the PNG; the others embed the same bytes.
  EXPECT_EQ(fs::path(a.textures[0].path).filename(), "CesiumLogoFlat.png");
  const std::vector<char> png = read_file(a.textures[0].path);
  EXPECT_EQ(b.textures[0].data, std::vector<uint8_t>(png.begin(), png.end()));
  EXPECT_EQ(c.textures[0].data, std::vector<uint8_t>(png.begin(), png.end()));
  EXPECT_EQ(b.textures[0].mime_type, "image/png");

  // Converting the external variant to GLB embeds the texture.
  const std::string out = (test::temp_dir("box") / "box.glb").string();
  io::write_mesh(a, out);
  const Mesh d = io::read_mesh(out);
  expect_same_corners(a, d);
  EXPECT_EQ(d.textures.at(0).data, b.textures[0].data);
}

TEST(Gltf, MissingTextureFileOnWriteIsAWarning) {
  Mesh m = test::cube();
  Texture t;
  t.path = "/nonexistent/texforge/tex.png";
  m.textures.push_back(t);
  Material mat;
  mat.base_color_texture = 0;
  m.materials.push_back(mat);
  io::WriteReport wr;
  const std::string path = (test::temp_dir("gltf-miss") / "c.glb").string();
  io::write_mesh(m, path, {}, &wr);
  ASSERT_EQ(wr.warnings.size(), 1u);
  EXPECT_NE(wr.warnings[0].find("not found"), std::string::npos);
  const Mesh back = io::read_mesh(path);
  EXPECT_EQ(back.materials.at(0).base_color_texture, -1);
}

// Everything the writer can emit (two primitives, tangents, colours, a PNG embedded from memory
// and a TGA from disk re-encoded as PNG) passes the Khronos validator in all three layouts.
TEST(Gltf, WrittenFilesPassTheKhronosValidator) {
  const std::string src = TEXFORGE_SOURCE_DIR;
  if (!fs::exists(src + "/node_modules/gltf-validator")) {
    if (std::getenv("CI")) FAIL() << "gltf-validator not installed (npm ci)";
    GTEST_SKIP() << "gltf-validator not installed (npm ci)";
  }
  const fs::path dir = test::temp_dir("gltf-valid");
  Mesh m = rich_cube();
  Image img = make_image(4, 4, 3, PixelType::u8, ColorSpace::srgb);
  for (size_t i = 0; i < img.data.size(); ++i) img.data[i] = uint8_t(i * 7);
  const std::vector<uint8_t> png = io::encode_image(img, "png");
  m.textures[0].data = png;
  io::write_image(img, (dir / "n.tga").string());
  Texture tga;
  tga.path = (dir / "n.tga").string();
  m.textures.push_back(tga);
  m.materials[1].normal_texture = 1;
  for (const char* name : {"v.glb", "v.gltf", "ext/v.gltf"}) {
    fs::create_directories(dir / "ext");
    io::WriteOptions o;
    o.embed_textures = std::string(name).rfind("ext/", 0) != 0;
    io::WriteReport wr;
    const std::string path = (dir / name).string();
    io::write_mesh(m, path, o, &wr);
    EXPECT_TRUE(wr.warnings.empty()) << wr.warnings.front();
    const std::string cmd = "node '" + src + "/tests/e2e/gltf_validate.mjs' '" + path + "' > '" + path + ".log' 2>&1";
    EXPECT_EQ(std::system(cmd.c_str()), 0) << [&] { const auto l = read_file(path + ".log"); return std::string(l.begin(), l.end()); }();
    const Mesh back = io::read_mesh(path);
    expect_same_corners(m, back);
    ASSERT_EQ(back.textures.size(), 2u);
    if (o.embed_textures) {
      EXPECT_EQ(back.textures[0].data, png);
      EXPECT_EQ(io::decode_image(back.textures[1].data, "t1.png").data, img.data);  // TGA -> PNG, lossless
    } else {
      EXPECT_EQ(io::read_image(back.textures[1].path).data, img.data);
    }
  }
}

}  // namespace
}  // namespace texforge
