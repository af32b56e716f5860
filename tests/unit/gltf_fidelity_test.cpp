// glTF fidelity (issue 14 part 0): the metallic-roughness material model through glTF and
// OBJ/MTL, images embedded once, smooth crease-split normals in every written GLB, warnings
// about what reading drops, Latin-1 names, required extensions, malformed accessors, and PLY
// header lines that are not keywords.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "core/error.hpp"
#include "core/file.hpp"
#include "core/tangents.hpp"
#include "io/io.hpp"
#include "test_util.hpp"

namespace texforge {
namespace {
namespace fs = std::filesystem;

std::vector<uint8_t> tiny_png(uint8_t seed) {
  Image img = make_image(2, 2, 4, PixelType::u8, ColorSpace::srgb);
  for (size_t i = 0; i < img.data.size(); ++i) img.data[i] = uint8_t(seed + i * 13);
  return io::encode_image(img, "png");
}

// A cube with two materials using every slot, three textures on one image (different samplers
// and transforms) and one on another.
Mesh pbr_cube() {
  Mesh m = test::cube();
  m.uv.values = {{0.f, 0.f}, {1.f, 0.f}, {1.f, 1.f}};
  for (size_t f = 0; f < m.triangles.size(); ++f) m.uv.index.push_back({0, 1, 2});
  m.segments = {{"a", 0}, {"b", 1}};
  for (size_t f = 0; f < m.triangles.size(); ++f) m.face_segment.push_back(f < 6 ? 0 : 1);
  Texture base;
  base.data = tiny_png(1);
  base.mime_type = "image/png";
  Texture clamped = base;
  clamped.sampler = {9728, 9987, 33071, 33648};
  Texture moved = base;
  moved.transform.offset = {0.25f, 0.5f};
  moved.transform.rotation = 0.5f;
  moved.transform.scale = {2.f, 3.f};
  Texture other;
  other.data = tiny_png(9);
  other.mime_type = "image/png";
  m.textures = {base, clamped, moved, other};
  Material a;
  a.name = "metal";
  a.base_color = {0.5f, 0.25f, 1.f, 0.5f};
  a.base_color_texture = 0;
  a.metallic = 0.75f;
  a.roughness = 0.25f;
  a.metallic_roughness_texture = 3;
  a.emissive = {1.f, 0.5f, 0.f};
  a.emissive_strength = 4.f;
  a.emissive_texture = 2;
  a.normal_texture = 1;
  a.normal_scale = 0.5f;
  a.occlusion_texture = 3;
  a.occlusion_strength = 0.75f;
  a.alpha_mode = AlphaMode::blend;
  a.double_sided = true;
  Material b;
  b.name = "cutout";
  b.base_color_texture = 1;
  b.alpha_mode = AlphaMode::mask;
  b.alpha_cutoff = 0.25f;
  b.unlit = true;
  m.materials = {a, b};
  return m;
}

void expect_same_material(const Mesh& in, const Material& x, const Mesh& out, const Material& y) {
  EXPECT_EQ(x.name, y.name);
  EXPECT_EQ(x.base_color, y.base_color);
  EXPECT_EQ(x.metallic, y.metallic);
  EXPECT_EQ(x.roughness, y.roughness);
  EXPECT_EQ(x.emissive, y.emissive);
  EXPECT_EQ(x.emissive_strength, y.emissive_strength);
  EXPECT_EQ(x.normal_scale, y.normal_scale);
  EXPECT_EQ(x.occlusion_strength, y.occlusion_strength);
  EXPECT_EQ(x.alpha_mode, y.alpha_mode);
  EXPECT_EQ(x.alpha_cutoff, y.alpha_cutoff);
  EXPECT_EQ(x.double_sided, y.double_sided);
  EXPECT_EQ(x.unlit, y.unlit);
  auto same_texture = [&](int32_t a, int32_t b, const char* slot) {
    ASSERT_EQ(a < 0, b < 0) << slot;
    if (a < 0) return;
    const Texture& s = in.textures[size_t(a)];
    const Texture& t = out.textures[size_t(b)];
    EXPECT_EQ(s.data, t.data) << slot;
    EXPECT_EQ(s.sampler, t.sampler) << slot;
    EXPECT_EQ(s.transform, t.transform) << slot;
  };
  same_texture(x.base_color_texture, y.base_color_texture, "base");
  same_texture(x.metallic_roughness_texture, y.metallic_roughness_texture, "mr");
  same_texture(x.normal_texture, y.normal_texture, "normal");
  same_texture(x.occlusion_texture, y.occlusion_texture, "occlusion");
  same_texture(x.emissive_texture, y.emissive_texture, "emissive");
}

// The JSON chunk of a GLB.
nlohmann::json glb_json(const std::string& path) {
  const std::vector<char> b = read_file(path);
  uint32_t n;
  std::memcpy(&n, b.data() + 12, 4);
  return nlohmann::json::parse(std::string(b.data() + 20, n));
}

class GltfMaterials : public ::testing::TestWithParam<const char*> {};

TEST_P(GltfMaterials, EveryFieldSurvivesARoundTrip) {
  const Mesh in = pbr_cube();
  const std::string path = (test::temp_dir("gltf-pbr") / (std::string("c.") + GetParam())).string();
  io::WriteReport wr;
  io::write_mesh(in, path, {}, &wr);
  EXPECT_TRUE(wr.warnings.empty()) << wr.warnings.front();
  io::ReadReport rr;
  const Mesh out = io::read_mesh(path, &rr);
  EXPECT_TRUE(rr.warnings.empty()) << rr.warnings.front();
  ASSERT_EQ(out.materials.size(), 2u);
  for (size_t i = 0; i < 2; ++i) expect_same_material(in, in.materials[i], out, out.materials[i]);
}

INSTANTIATE_TEST_SUITE_P(Formats, GltfMaterials, ::testing::Values("glb", "gltf"));

TEST(GltfFidelity, SharedImagesAreEmbeddedOnce) {
  const Mesh in = pbr_cube();
  const std::string path = (test::temp_dir("gltf-dedupe") / "c.glb").string();
  io::write_mesh(in, path);
  const nlohmann::json doc = glb_json(path);
  EXPECT_EQ(doc["images"].size(), 2u);    // four textures, two distinct images
  EXPECT_EQ(doc["textures"].size(), 3u);  // (image, sampler) pairs: base, clamped, other
  EXPECT_EQ(doc["samplers"].size(), 1u);
  // The same file on disk used by two textures: one image.
  const fs::path dir = test::temp_dir("gltf-dedupe-disk");
  const std::vector<uint8_t> png = tiny_png(3);
  write_file_atomic((dir / "t.png").string(), png.data(), png.size());
  Mesh m = test::cube();
  Texture t;
  t.path = (dir / "t.png").string();
  m.textures = {t, t};
  Material a, b;
  a.base_color_texture = 0;
  b.emissive_texture = 1;
  b.emissive = {1.f, 1.f, 1.f};
  m.materials = {a, b};
  m.segments = {{"a", 0}, {"b", 1}};
  for (size_t f = 0; f < m.triangles.size(); ++f) m.face_segment.push_back(int32_t(f % 2));
  io::write_mesh(m, (dir / "d.glb").string());
  EXPECT_EQ(glb_json((dir / "d.glb").string())["images"].size(), 1u);
}

TEST(GltfFidelity, WrittenMaterialsPassTheKhronosValidator) {
  const std::string src = TEXFORGE_SOURCE_DIR;
  if (!fs::exists(src + "/node_modules/gltf-validator")) {
    if (std::getenv("CI")) FAIL() << "gltf-validator not installed (npm ci)";
    GTEST_SKIP() << "gltf-validator not installed (npm ci)";
  }
  const std::string path = (test::temp_dir("gltf-pbr-valid") / "c.glb").string();
  io::write_mesh(pbr_cube(), path);
  const std::string cmd = "node '" + src + "/tests/e2e/gltf_validate.mjs' '" + path + "' > '" + path + ".log' 2>&1";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << [&] { const auto l = read_file(path + ".log"); return std::string(l.begin(), l.end()); }();
}

TEST(GltfFidelity, NormalsAreWrittenSmoothAndSplitAtCreases) {
  // A cube has 90 degree creases: every corner gets its face's normal.
  const Mesh cube = test::cube();
  const std::string path = (test::temp_dir("gltf-normals") / "c.glb").string();
  io::write_mesh(cube, path);
  const Mesh back = io::read_mesh(path);
  ASSERT_FALSE(back.normal.empty());
  for (size_t f = 0; f < back.triangles.size(); ++f) {
    const Vec3f p0 = back.positions[back.triangles[f][0]], p1 = back.positions[back.triangles[f][1]],
                p2 = back.positions[back.triangles[f][2]];
    const Vec3f n = normalized(cross(p1 - p0, p2 - p0));
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(dot(back.normal.at(f, c), n), 1.f, 1e-5f) << f;
  }
  // A sphere is smooth: one normal per vertex, along the radius.
  const Mesh sphere = test::icosphere(2);
  const CornerAttribute<Vec3f> n = crease_normals(sphere, 60.0);
  std::vector<int> values_at(sphere.positions.size(), -1);
  for (size_t f = 0; f < sphere.triangles.size(); ++f)
    for (int c = 0; c < 3; ++c) {
      const uint32_t v = sphere.triangles[f][c];
      if (values_at[v] < 0) values_at[v] = int(n.index[f][c]);
      EXPECT_EQ(values_at[v], int(n.index[f][c])) << "vertex " << v << " has two normals";
      EXPECT_GT(dot(n.at(f, c), normalized(sphere.positions[v])), 0.99f);
    }
  // Existing normals are written as they are (not recomputed).
  Mesh with = test::cube();
  with.normal.values = {{0.f, 1.f, 0.f}};
  with.normal.index.assign(with.triangles.size(), Tri{0, 0, 0});
  io::write_mesh(with, path);
  const Mesh kept = io::read_mesh(path);
  ASSERT_FALSE(kept.normal.empty());
  for (const Vec3f& v : kept.normal.values) EXPECT_EQ(v, (Vec3f{0.f, 1.f, 0.f}));
}

// glTF text around one triangle (3 float positions in a data URI) with `extra` top-level members
// and `accessor` as the POSITION accessor.
std::string triangle_gltf(const std::string& extra, const std::string& accessor = R"({"bufferView":0,"componentType":5126,"count":3,"type":"VEC3"})") {
  return R"({"asset":{"version":"2.0"},"buffers":[{"byteLength":36,"uri":"data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA"}],)"
         R"("bufferViews":[{"buffer":0,"byteLength":36}],"accessors":[)" + accessor +
         R"(],"meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],"nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}])" + extra + "}";
}

TEST(GltfFidelity, DroppedContentIsReportedOnceWithCounts) {
  const std::string text = triangle_gltf(
      R"(,"animations":[{"channels":[],"samplers":[]},{"channels":[],"samplers":[]}],"cameras":[{"type":"perspective","perspective":{"yfov":1,"znear":0.1}}],)"
      R"("extensionsUsed":["KHR_materials_clearcoat","KHR_texture_transform"])");
  io::ReadReport rr;
  io::read_mesh(text, io::MeshFormat::gltf, {"a.gltf", ""}, &rr);
  ASSERT_EQ(rr.warnings.size(), 2u);
  EXPECT_EQ(rr.warnings[0], "a.gltf: dropped on read (texforge keeps static geometry and materials): 2 animations, 1 camera");
  EXPECT_EQ(rr.warnings[1], "a.gltf: 1 unsupported extension ignored: KHR_materials_clearcoat");
}

TEST(GltfFidelity, RequiredExtensionsAreNamed) {
  auto message = [](const std::string& text) {
    return test::error_of([&] { io::read_mesh(text, io::MeshFormat::gltf, {"e.gltf", ""}); });
  };
  // Draco, meshopt and WebP are read (gltf_compressed_test.cpp); KTX2/Basis textures are not.
  const std::string basisu = triangle_gltf(R"(,"extensionsUsed":["KHR_texture_basisu"],"extensionsRequired":["KHR_texture_basisu"])");
  EXPECT_EQ(message(basisu), "e.gltf: required extension KHR_texture_basisu is not supported (KTX2/Basis Universal textures cannot be decoded by this build)");
  EXPECT_EQ(message(triangle_gltf(R"(,"extensionsRequired":["EXT_foo"])")), "e.gltf: required extension EXT_foo is not supported");
  EXPECT_EQ(message(triangle_gltf(R"(,"extensionsRequired":["KHR_texture_transform"])")), "no error");
}

TEST(GltfFidelity, MalformedAccessorsAreErrors) {
  auto message = [](const std::string& accessor) {
    return test::error_of([&] { io::read_mesh(triangle_gltf("", accessor), io::MeshFormat::gltf, {"e.gltf", ""}); });
  };
  EXPECT_EQ(message(R"({"bufferView":0,"componentType":5126,"count":0,"type":"VEC3"})"), "e.gltf: accessor 0: count is 0 (glTF requires at least 1)");
  EXPECT_EQ(message(R"({"bufferView":0,"componentType":5130,"count":3,"type":"VEC3"})"),
            "e.gltf: accessor 0: componentType 5130 is not a glTF component type (5120-5123, 5125, 5126)");
  EXPECT_EQ(message(R"({"bufferView":"0","componentType":5126,"count":3,"type":"VEC3"})"),
            "e.gltf: accessor 0: POSITION has no buffer view (nor sparse values): every vertex would be at the origin");
  EXPECT_EQ(message(R"({"bufferView":3,"componentType":5126,"count":3,"type":"VEC3"})"), "e.gltf: accessor 0: buffer view 3 does not exist");
}

TEST(ObjFidelity, PbrMtlStatementsSurviveARoundTrip) {
  const fs::path dir = test::temp_dir("obj-pbr");
  const std::vector<uint8_t> png = tiny_png(5), mr = tiny_png(7);
  write_file_atomic((dir / "c.png").string(), png.data(), png.size());
  write_file_atomic((dir / "mr.png").string(), mr.data(), mr.size());
  write_file_atomic((dir / "e.png").string(), mr.data(), mr.size());
  const std::string mtl =
      "newmtl glass\nKd 1 1 1\nd 0.5\nPr 0.25\nPm 0.75\nKe 2 1 0\nmap_Kd c.png\nmap_d c.png\n"
      "map_Pr -imfchan g mr.png\nmap_Pm -imfchan b mr.png\nmap_Ke -clamp on e.png\n"
      "newmtl plain\nKd 0.5 0.5 0.5\n";
  write_file_atomic((dir / "c.mtl").string(), mtl.data(), mtl.size());
  const std::string obj = "mtllib c.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n"
                          "usemtl glass\nf 1/1 2/2 3/3\nusemtl plain\nf 2/2 4/1 3/3\n";
  write_file_atomic((dir / "c.obj").string(), obj.data(), obj.size());
  io::ReadReport rr;
  const Mesh m = io::read_mesh((dir / "c.obj").string(), &rr);
  EXPECT_TRUE(rr.warnings.empty()) << rr.warnings.front();
  ASSERT_EQ(m.materials.size(), 2u);
  const Material& g = m.materials[0];
  EXPECT_EQ(g.alpha_mode, AlphaMode::blend);
  EXPECT_EQ(g.base_color.w, 0.5f);
  EXPECT_EQ(g.roughness, 0.25f);
  EXPECT_EQ(g.metallic, 0.75f);
  EXPECT_EQ(g.emissive, (Vec3f{1.f, 0.5f, 0.f}));
  EXPECT_EQ(g.emissive_strength, 2.f);
  ASSERT_GE(g.metallic_roughness_texture, 0);
  EXPECT_EQ(fs::path(m.textures[size_t(g.metallic_roughness_texture)].path).filename(), "mr.png");
  ASSERT_GE(g.emissive_texture, 0);
  EXPECT_EQ(m.textures[size_t(g.emissive_texture)].sampler.wrap_s, 33071);
  EXPECT_EQ(m.materials[1].alpha_mode, AlphaMode::opaque);

  // OBJ -> GLB -> OBJ in another folder: everything the MTL can say comes back, and the images
  // are written beside the new OBJ.
  const fs::path out = test::temp_dir("obj-pbr-out");
  io::write_mesh(m, (out / "m.glb").string());
  const Mesh glb = io::read_mesh((out / "m.glb").string());
  io::WriteReport wr;
  fs::create_directories(out / "sub");
  io::write_mesh(glb, (out / "sub" / "back.obj").string(), {}, &wr);
  io::ReadReport rr2;
  const Mesh back = io::read_mesh((out / "sub" / "back.obj").string(), &rr2);
  EXPECT_TRUE(rr2.warnings.empty()) << rr2.warnings.front();
  const Material& h = back.materials[0];
  EXPECT_EQ(h.alpha_mode, AlphaMode::blend);
  EXPECT_EQ(h.roughness, 0.25f);
  EXPECT_EQ(h.metallic, 0.75f);
  EXPECT_EQ(h.emissive, g.emissive);
  EXPECT_EQ(h.emissive_strength, 2.f);
  ASSERT_GE(h.metallic_roughness_texture, 0);
  ASSERT_GE(h.base_color_texture, 0);
  for (int32_t t : {h.base_color_texture, h.metallic_roughness_texture, h.emissive_texture}) {
    EXPECT_EQ(fs::path(back.textures[size_t(t)].path).parent_path(), (out / "sub").lexically_normal()) << back.textures[size_t(t)].path;
  }
  EXPECT_EQ(back.textures[size_t(h.emissive_texture)].sampler.wrap_s, 33071);
}

TEST(ObjFidelity, TexturesFromAnotherFolderAreCopiedBesideTheObj) {
  const fs::path src = test::temp_dir("obj-copy-src"), out = test::temp_dir("obj-copy-out");
  const std::vector<uint8_t> a = tiny_png(1), b = tiny_png(2);
  write_file_atomic((src / "t.png").string(), a.data(), a.size());
  write_file_atomic((out / "t.png").string(), b.data(), b.size());  // a different file of that name: not clobbered
  Mesh m = test::cube();
  Texture t;
  t.path = (src / "t.png").string();
  m.textures = {t};
  Material mat;
  mat.base_color_texture = 0;
  m.materials = {mat};
  io::write_mesh(m, (out / "y.obj").string());
  EXPECT_EQ(read_file((out / "t.png").string()), std::vector<char>(b.begin(), b.end()));
  const Mesh back = io::read_mesh((out / "y.obj").string());
  const std::string p = back.textures.at(0).path;
  EXPECT_EQ(fs::path(p).parent_path(), out.lexically_normal());
  EXPECT_EQ(read_file(p), std::vector<char>(a.begin(), a.end()));
}

TEST(IoFidelity, Latin1NamesBecomeUtf8) {
  const fs::path dir = test::temp_dir("latin1");
  const std::string mtl = "newmtl caf\xe9\nKd 1 0 0\n";
  write_file_atomic((dir / "l.mtl").string(), mtl.data(), mtl.size());
  const std::string obj = "mtllib l.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\ng gr\xfcn\nusemtl caf\xe9\nf 1 2 3\n";
  write_file_atomic((dir / "l.obj").string(), obj.data(), obj.size());
  io::ReadReport rr;
  const Mesh m = io::read_mesh((dir / "l.obj").string(), &rr);
  EXPECT_EQ(m.materials.at(0).name, "caf\xc3\xa9");
  EXPECT_EQ(m.segments.at(0).name.find("gr\xc3\xbcn"), 0u) << m.segments.at(0).name;
  EXPECT_EQ(nlohmann::json(m.materials[0].name).dump(), "\"caf\xc3\xa9\"");
  // Already UTF-8 names are left alone.
  EXPECT_EQ(io::read_mesh(std::string("v 0 0 0\nv 1 0 0\nv 0 1 0\ng \xc3\xa9t\xc3\xa9\nf 1 2 3\n"), io::MeshFormat::obj, {"u.obj", ""})
                .segments.at(0).name.find("\xc3\xa9t\xc3\xa9"), 0u);
  io::write_mesh(m, (dir / "l.glb").string());
  EXPECT_EQ(io::read_mesh((dir / "l.glb").string()).materials.at(0).name, "caf\xc3\xa9");
}

TEST(PlyFidelity, UnknownHeaderLinesAreSkippedWithAWarning) {
  const std::string ply = "ply\nformat ascii 1.0\nCreated by Blender 2.49 - www.blender.org\nelement vertex 3\n"
                          "property float x\nproperty float y\nproperty float z\nelement face 1\n"
                          "property list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  io::ReadReport rr;
  const Mesh m = io::read_mesh(ply, io::MeshFormat::ply, {"b.ply", ""}, &rr);
  EXPECT_EQ(m.triangles.size(), 1u);
  ASSERT_EQ(rr.warnings.size(), 1u);
  EXPECT_EQ(rr.warnings[0], "b.ply:3: header line 'Created by Blender 2.49 - www.blender.org' is not a PLY keyword; skipped");
}

}  // namespace
}  // namespace texforge
