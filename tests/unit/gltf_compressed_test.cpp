// The glTF reader on texforge optimize's own output: KHR_mesh_quantization, EXT_meshopt_compression,
// KHR_draco_mesh_compression and EXT_texture_webp read back within the quantization error, and
// corrupt compressed streams are one-line errors naming the file.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>

#include "core/error.hpp"
#include "core/tangents.hpp"
#include "io/io.hpp"
#include "optimize/optimize.hpp"
#include "test_util.hpp"

using namespace texforge;
using json = nlohmann::json;

namespace {


Mesh read_glb(const std::vector<uint8_t>& glb, io::ReadReport* rr = nullptr) {
  return io::read_mesh(std::string_view(reinterpret_cast<const char*>(glb.data()), glb.size()), io::MeshFormat::glb,
                       io::Source{"t.glb", "", {}}, rr);
}

std::vector<uint8_t> optimized(const Mesh& m, bool draco) {
  optimize::OptimizeOptions o = optimize::preset_options(optimize::Preset::web);
  o.draco = draco;
  return optimize::optimize_gltf(io::glb_bytes(m), true, "t.glb", "", o);
}

// Every triangle of `back` is a triangle of `orig` (corners matched to the nearest original
// vertex, within pos_tol), with each corner's uv within uv_tol; the counts agree.
void expect_same_mesh(const Mesh& orig, const Mesh& back, float pos_tol, float uv_tol) {
  ASSERT_EQ(back.triangles.size(), orig.triangles.size());
  std::vector<uint32_t> to_orig(back.positions.size());
  float worst = 0;
  for (size_t i = 0; i < back.positions.size(); ++i) {
    float best = INFINITY;
    for (size_t j = 0; j < orig.positions.size(); ++j) {
      const Vec3f d = back.positions[i] - orig.positions[j];
      const float e = std::max({std::abs(d.x), std::abs(d.y), std::abs(d.z)});
      if (e < best) { best = e; to_orig[i] = uint32_t(j); }
    }
    worst = std::max(worst, best);
  }
  EXPECT_LE(worst, pos_tol);
  std::map<std::array<uint32_t, 3>, size_t> faces;  // rotation-normalized original triangles
  auto key = [](uint32_t a, uint32_t b, uint32_t c) {
    while (a > b || a > c) { const uint32_t t = a; a = b; b = c; c = t; }
    return std::array<uint32_t, 3>{a, b, c};
  };
  for (size_t f = 0; f < orig.triangles.size(); ++f) faces[key(orig.triangles[f][0], orig.triangles[f][1], orig.triangles[f][2])] = f;
  ASSERT_FALSE(back.uv.empty());
  float uv_worst = 0;
  size_t missing = 0;
  for (size_t f = 0; f < back.triangles.size(); ++f) {
    const uint32_t a = to_orig[back.triangles[f][0]], b = to_orig[back.triangles[f][1]], c = to_orig[back.triangles[f][2]];
    const auto it = faces.find(key(a, b, c));
    if (it == faces.end()) { ++missing; continue; }
    for (int k = 0; k < 3; ++k) {
      const uint32_t ov = to_orig[back.triangles[f][k]];
      int ok = 0;
      while (orig.triangles[it->second][ok] != ov) ++ok;
      const Vec2f d = back.uv.values[back.uv.index[f][k]] - orig.uv.values[orig.uv.index[it->second][ok]];
      uv_worst = std::max({uv_worst, std::abs(d.x), std::abs(d.y)});
    }
  }
  EXPECT_EQ(missing, 0u);
  EXPECT_LE(uv_worst, uv_tol);
}

float longest_side(const Mesh& m) {
  Vec3f lo{INFINITY, INFINITY, INFINITY}, hi{-INFINITY, -INFINITY, -INFINITY};
  for (const Vec3f& p : m.positions) {
    lo = {std::min(lo.x, p.x), std::min(lo.y, p.y), std::min(lo.z, p.z)};
    hi = {std::max(hi.x, p.x), std::max(hi.y, p.y), std::max(hi.z, p.z)};
  }
  return std::max({hi.x - lo.x, hi.y - lo.y, hi.z - lo.z});
}

// The GLB's JSON and BIN chunk, and the GLB rebuilt from them.
struct Glb {
  json j;
  std::vector<uint8_t> bin;
};
Glb split(const std::vector<uint8_t>& glb) {
  uint32_t jl, bl;
  std::memcpy(&jl, glb.data() + 12, 4);
  Glb g;
  g.j = json::parse(std::string(reinterpret_cast<const char*>(glb.data() + 20), jl));
  std::memcpy(&bl, glb.data() + 20 + jl, 4);
  g.bin.assign(glb.begin() + long(28 + jl), glb.begin() + long(28 + jl + bl));
  return g;
}
std::vector<uint8_t> join(const Glb& g) {
  std::string text = g.j.dump();
  while (text.size() % 4) text += ' ';
  std::vector<uint8_t> out;
  auto put = [&](uint32_t v) { for (int k = 0; k < 4; ++k) out.push_back(uint8_t(v >> (8 * k))); };
  out.insert(out.end(), {'g', 'l', 'T', 'F'});
  put(2);
  put(uint32_t(12 + 8 + text.size() + 8 + g.bin.size()));
  put(uint32_t(text.size()));
  put(0x4E4F534Au);
  out.insert(out.end(), text.begin(), text.end());
  put(uint32_t(g.bin.size()));
  put(0x004E4942u);
  out.insert(out.end(), g.bin.begin(), g.bin.end());
  return out;
}

TEST(GltfCompressed, MeshoptWebpRoundTripWithinQuantization) {
  const Mesh m = test::textured_sphere(64);
  const std::vector<uint8_t> glb = optimized(m, false);
  const json j = split(glb).j;
  ASSERT_TRUE(j.contains("extensionsRequired"));
  for (const char* e : {"KHR_mesh_quantization", "EXT_meshopt_compression", "EXT_texture_webp"})
    EXPECT_NE(std::find(j["extensionsRequired"].begin(), j["extensionsRequired"].end(), e), j["extensionsRequired"].end()) << e;
  io::ReadReport rr;
  const Mesh back = read_glb(glb, &rr);
  for (const std::string& w : rr.warnings) EXPECT_EQ(w.find("unsupported extension"), std::string::npos) << w;
  // 14-bit positions on the longest side: half a step; 16-bit normalized UVs: half of 1/65535.
  expect_same_mesh(m, back, longest_side(m) / float((1 << 14) - 1) * 0.5f * 1.001f + 1e-6f, 0.5f / 65535.f + 1e-6f);
  ASSERT_EQ(back.materials.size(), 1u);
  ASSERT_EQ(back.textures.size(), 1u);
  EXPECT_EQ(back.materials[0].base_color_texture, 0);
  EXPECT_EQ(back.textures[0].mime_type, "image/webp");
  const Image img = io::decode_image(back.textures[0].data, "texture");
  EXPECT_GT(img.width, 0);
  ASSERT_FALSE(back.normal.empty());
}

TEST(GltfCompressed, DracoRoundTripWithinQuantization) {
  const Mesh m = test::textured_sphere(64);
  const std::vector<uint8_t> glb = optimized(m, true);
  const json j = split(glb).j;
  EXPECT_NE(std::find(j["extensionsRequired"].begin(), j["extensionsRequired"].end(), "KHR_draco_mesh_compression"), j["extensionsRequired"].end());
  EXPECT_TRUE(j["meshes"][0]["primitives"][0]["extensions"].contains("KHR_draco_mesh_compression"));
  const Mesh back = read_glb(glb);
  // Draco quantizes over each attribute's own range: positions at 14 bits, UVs at 12.
  expect_same_mesh(m, back, longest_side(m) / float((1 << 14) - 1) * 0.5f * 1.001f + 1e-6f, 0.5f / 4095.f * 1.001f + 1e-6f);
  ASSERT_EQ(back.textures.size(), 1u);
  EXPECT_EQ(back.materials[0].base_color_texture, 0);
}

TEST(GltfCompressed, TruncatedMeshoptStreamIsAnError) {
  Glb g = split(optimized(test::textured_sphere(64), false));
  bool cut = false;
  for (json& bv : g.j["bufferViews"])
    if (!cut && bv.contains("extensions") && bv["extensions"]["EXT_meshopt_compression"]["mode"] == "ATTRIBUTES") {
      bv["extensions"]["EXT_meshopt_compression"]["byteLength"] = bv["extensions"]["EXT_meshopt_compression"]["byteLength"].get<size_t>() / 2;
      cut = true;
    }
  ASSERT_TRUE(cut);
  const std::string e = test::error_of([&] { read_glb(join(g)); });
  EXPECT_NE(e.find("t.glb"), std::string::npos) << e;
  EXPECT_NE(e.find("corrupt or truncated"), std::string::npos) << e;
}

TEST(GltfCompressed, BadMeshoptParametersAreErrors) {
  const Glb g0 = split(optimized(test::textured_sphere(64), false));
  for (const auto& [key, value] : std::vector<std::pair<std::string, json>>{
           {"byteStride", 3}, {"mode", "QUADS"}, {"count", uint64_t(1) << 40}, {"byteOffset", uint64_t(1) << 30}, {"filter", "WAVELET"}}) {
    Glb g = g0;
    for (json& bv : g.j["bufferViews"])
      if (bv.contains("extensions")) bv["extensions"]["EXT_meshopt_compression"][key] = value;
    const std::string e = test::error_of([&] { read_glb(join(g)); });
    EXPECT_NE(e.find("t.glb: buffer view"), std::string::npos) << key << ": " << e;
  }
}

TEST(GltfCompressed, DracoGarbageIsAnError) {
  Glb g = split(optimized(test::textured_sphere(64), true));
  const json& ext = g.j["meshes"][0]["primitives"][0]["extensions"]["KHR_draco_mesh_compression"];
  const json& bv = g.j["bufferViews"][ext["bufferView"].get<size_t>()];
  const size_t at = bv.value("byteOffset", size_t(0)), n = bv["byteLength"];
  for (size_t i = 0; i < n; ++i) g.bin[at + i] = uint8_t(i * 37 + 11);
  const std::string e = test::error_of([&] { read_glb(join(g)); });
  EXPECT_NE(e.find("t.glb: mesh 0 primitive 0 (KHR_draco_mesh_compression)"), std::string::npos) << e;
}

TEST(GltfCompressed, WebpGarbageIsAnErrorWhenDecoded) {
  std::vector<uint8_t> bytes = io::encode_webp(make_image(8, 8, 3, PixelType::u8, ColorSpace::srgb), 80, false);
  for (size_t i = 30; i < bytes.size(); ++i) bytes[i] = uint8_t(i * 91);
  const std::string e = test::error_of([&] { io::decode_image(bytes, "x.webp"); });
  EXPECT_EQ(e.rfind("x.webp: cannot decode image", 0), 0u) << e;
}

TEST(GltfCompressed, WebpRoundTrip) {
  Image img = make_image(16, 8, 3, PixelType::u8, ColorSpace::srgb);
  for (size_t i = 0; i < img.data.size(); ++i) img.data[i] = uint8_t(i * 7);
  const Image back = io::decode_image(io::encode_webp(img, 80, true), "x.webp");
  ASSERT_EQ(back.width, 16);
  ASSERT_EQ(back.height, 8);
  EXPECT_EQ(back.data, img.data);  // lossless
}

TEST(GltfCompressed, UnsupportedRequiredExtensionStillRefused) {
  Glb g = split(optimized(test::textured_sphere(64), false));
  g.j["extensionsUsed"].push_back("KHR_texture_basisu");
  g.j["extensionsRequired"].push_back("KHR_texture_basisu");
  const std::string e = test::error_of([&] { read_glb(join(g)); });
  EXPECT_NE(e.find("required extension KHR_texture_basisu is not supported"), std::string::npos) << e;
}

}  // namespace

namespace {

// Draco compresses one primitive at a time: primitives sharing vertex accessors (texforge's own
// multi-material GLBs) fall back to meshopt, and the file still reads back whole.
TEST(GltfCompressed, DracoFallsBackToMeshoptForSharedVertexAccessors) {
  Mesh m = test::textured_sphere(64);
  m.materials.push_back(m.materials[0]);
  m.segments = {Segment{"a", 0}, Segment{"b", 1}};
  m.face_segment.assign(m.triangles.size(), 0);
  for (size_t f = m.triangles.size() / 2; f < m.triangles.size(); ++f) m.face_segment[f] = 1;
  const std::vector<uint8_t> glb = optimized(m, true);
  const json j = split(glb).j;
  ASSERT_EQ(j["meshes"][0]["primitives"].size(), 2u);
  const auto& used = j["extensionsUsed"];
  EXPECT_EQ(std::find(used.begin(), used.end(), "KHR_draco_mesh_compression"), used.end());
  EXPECT_NE(std::find(used.begin(), used.end(), "EXT_meshopt_compression"), used.end());
  const Mesh back = read_glb(glb);
  EXPECT_EQ(back.triangles.size(), m.triangles.size());
  EXPECT_EQ(back.materials.size(), 2u);
}

}  // namespace

namespace {

// A level of detail has about lod_ratio of the triangles, stays near the surface, and reads back.
TEST(GltfCompressed, LevelOfDetailHasFewerTriangles) {
  const Mesh m = test::textured_sphere(64);
  for (bool draco : {false, true}) {
    optimize::OptimizeOptions o = optimize::preset_options(optimize::Preset::web);
    o.draco = draco;
    o.lod_ratio = 0.25;
    const Mesh back = read_glb(optimize::optimize_gltf(io::glb_bytes(m), true, "t.glb", "", o));
    EXPECT_GT(back.triangles.size(), m.triangles.size() / 10) << draco;
    EXPECT_LE(back.triangles.size(), m.triangles.size() / 2) << draco;
    for (const Vec3f& p : back.positions) {  // on the radius-2 sphere around (10, -3, 0.5), within 5% of its size
      const float r = std::sqrt((p.x - 10.f) * (p.x - 10.f) + (p.y + 3.f) * (p.y + 3.f) + (p.z - 0.5f) * (p.z - 0.5f));
      EXPECT_NEAR(r, 2.f, 0.2f);
    }
    EXPECT_EQ(back.textures.size(), 1u);
  }
}

}  // namespace
