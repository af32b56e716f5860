// texforge optimize: quantization error bounds, meshopt round trips, the texture resize rule,
// what a GLB keeps, bad input.
#include <gtest/gtest.h>
#include <meshoptimizer.h>

#include <cmath>
#include <cstring>

#include "core/tangents.hpp"
#include "io/io.hpp"
#include "optimize/document.hpp"
#include "optimize/optimize.hpp"
#include "test_util.hpp"

using namespace texforge;
using optimize::detail::json;

namespace texforge::optimize::detail {
// A GLB's document with the meshopt-decoded streams left in place (test helper).
Document load_document_any(const std::vector<uint8_t>& glb) {
  // load_document refuses compressed input (that is the command's rule); the test reads the
  // container itself.
  Document d;
  uint32_t jlen;
  std::memcpy(&jlen, glb.data() + 12, 4);
  d.j = json::parse(std::string(reinterpret_cast<const char*>(glb.data() + 20), jlen));
  const size_t at = 20 + jlen;
  if (at + 8 <= glb.size()) {
    uint32_t blen;
    std::memcpy(&blen, glb.data() + at, 4);
    d.buffers.emplace_back(glb.begin() + long(at + 8), glb.begin() + long(at + 8 + blen));
  }
  for (size_t b = 1; b < d.j["buffers"].size(); ++b) d.buffers.emplace_back(d.j["buffers"][b]["byteLength"].get<size_t>(), 0);
  d.name = "test.glb";
  return d;
}
}  // namespace texforge::optimize::detail

namespace {


optimize::detail::Document parse(const std::vector<uint8_t>& glb) {
  return optimize::detail::load_document_any(glb);
}

// The raw stream of a (possibly meshopt-compressed) bufferView.
std::vector<uint8_t> decode_view(const optimize::detail::Document& d, size_t v) {
  const json& bv = d.j["bufferViews"][v];
  if (!bv.contains("extensions")) {
    const auto b = optimize::detail::view_bytes(d, v);
    return {b.begin(), b.end()};
  }
  const json& e = bv["extensions"]["EXT_meshopt_compression"];
  const std::vector<uint8_t>& buf = d.buffers[e["buffer"].get<size_t>()];
  const uint8_t* src = buf.data() + e.value("byteOffset", size_t(0));
  const size_t n = e["byteLength"], count = e["count"], stride = e["byteStride"];
  std::vector<uint8_t> out(count * stride);
  int rc = -1;
  if (e["mode"] == "ATTRIBUTES") rc = meshopt_decodeVertexBuffer(out.data(), count, stride, src, n);
  else if (e["mode"] == "TRIANGLES") rc = meshopt_decodeIndexBuffer(out.data(), count, stride, src, n);
  EXPECT_EQ(rc, 0) << "meshopt decode of bufferView " << v;
  return out;
}

template <typename T>
T get(const std::vector<uint8_t>& s, size_t at) {
  T v;
  std::memcpy(&v, s.data() + at, sizeof(T));
  return v;
}

}  // namespace


TEST(Optimize, TextureHalvingsNeverUpscaleAndHonourTheDensity) {
  EXPECT_EQ(optimize::texture_halvings(4096, 4096, 1000, 0), 2);  // 1024 >= 1000 > 512
  EXPECT_EQ(optimize::texture_halvings(4096, 4096, 1024, 0), 2);
  EXPECT_EQ(optimize::texture_halvings(4096, 4096, 1025, 0), 1);
  EXPECT_EQ(optimize::texture_halvings(1024, 1024, 5000, 0), 0);  // needs more than it has: kept
  EXPECT_EQ(optimize::texture_halvings(1024, 1024, 0, 0), 0);     // no rule: kept
  EXPECT_EQ(optimize::texture_halvings(4096, 2048, 0, 1000), 3);  // 512 x 256
  EXPECT_EQ(optimize::texture_halvings(4096, 4096, 100, 2048), 5);
  EXPECT_EQ(optimize::texture_halvings(2, 1, 0.1, 0), 0);  // a 1-texel side stops it
  EXPECT_NEAR(optimize::needed_texture_side(4.0, 1.0, 2.0, 1000), 1000.0, 1e-9);  // 500 px/unit x 2 units/side
  EXPECT_EQ(optimize::needed_texture_side(0.0, 1.0, 2.0, 1000), 0.0);
}

TEST(Optimize, DownsizeAveragesInLinearLight) {
  Image img = make_image(4, 4, 1, PixelType::u8, ColorSpace::srgb);
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 4; ++x) img.row<uint8_t>(y)[x] = ((x + y) % 2) ? 255 : 0;
  const Image lin = optimize::downsize(img, 2, 2, true), raw = optimize::downsize(img, 2, 2, false);
  ASSERT_EQ(lin.width, 2);
  ASSERT_EQ(lin.height, 2);
  EXPECT_EQ(lin.row<uint8_t>(0)[0], uint8_t(std::lround(linear_to_srgb(0.5f) * 255)));  // 188
  EXPECT_EQ(raw.row<uint8_t>(1)[1], 128);
}

TEST(Optimize, GeometryRoundTripsWithinTheQuantizationBound) {
  const Mesh m = test::textured_sphere(64);
  const std::vector<uint8_t> glb = io::glb_bytes(m);
  optimize::OptimizeOptions o = optimize::preset_options(optimize::Preset::web);
  optimize::OptimizeReport r;
  const std::vector<uint8_t> out = optimize::optimize_gltf(glb, true, "sphere.glb", "", o, &r);
  EXPECT_LT(out.size(), glb.size());
  EXPECT_EQ(r.primitives_optimized, 1u);
  const auto d = parse(out);
  const json& j = d.j;
  ASSERT_EQ(j["meshes"].size(), 1u);
  const json& prim = j["meshes"][0]["primitives"][0];
  // The mesh hangs under a child node that dequantizes it.
  const json* qnode = nullptr;
  for (const json& n : j["nodes"])
    if (n.contains("mesh")) qnode = &n;
  ASSERT_NE(qnode, nullptr);
  const float step = (*qnode)["scale"][0], ox = (*qnode)["translation"][0], oy = (*qnode)["translation"][1], oz = (*qnode)["translation"][2];
  EXPECT_NEAR(step, 4.0 / 16383.0, 1e-4);  // the sphere's 4-unit side on 14 bits

  const json& pa = j["accessors"][prim["attributes"]["POSITION"].get<size_t>()];
  EXPECT_EQ(pa["componentType"], 5123);
  const size_t nv = pa["count"];
  ASSERT_EQ(nv, m.positions.size());
  const std::vector<uint8_t> ps = decode_view(d, pa["bufferView"]);
  const size_t pstride = j["bufferViews"][pa["bufferView"].get<size_t>()]["byteStride"];
  std::vector<Vec3f> pos(nv);
  std::vector<uint32_t> original(nv);
  float worst = 0;
  for (size_t v = 0; v < nv; ++v) {
    pos[v] = {ox + step * get<uint16_t>(ps, v * pstride), oy + step * get<uint16_t>(ps, v * pstride + 2),
              oz + step * get<uint16_t>(ps, v * pstride + 4)};
    float best = INFINITY;
    for (size_t k = 0; k < nv; ++k) {
      const Vec3f q = m.positions[k];
      const float e = std::max({std::abs(q.x - pos[v].x), std::abs(q.y - pos[v].y), std::abs(q.z - pos[v].z)});
      if (e < best) { best = e; original[v] = uint32_t(k); }
    }
    worst = std::max(worst, best);
  }
  EXPECT_LE(worst, step * 0.5f + 1e-5f) << "per-axis position error beyond half a grid step";
  // Triangles: the same set (up to rotation), through the meshopt index codec.
  const json& ia = j["accessors"][prim["indices"].get<size_t>()];
  const std::vector<uint8_t> is = decode_view(d, ia["bufferView"]);
  const size_t isize = ia["componentType"] == 5123 ? 2 : 4;
  ASSERT_EQ(ia["count"].get<size_t>(), m.triangles.size() * 3);
  auto canon = [](uint32_t a, uint32_t b, uint32_t c) {
    while (a > b || a > c) { const uint32_t t = a; a = b; b = c; c = t; }
    return std::array<uint32_t, 3>{a, b, c};
  };
  std::vector<std::array<uint32_t, 3>> want, got;
  for (const Tri& t : m.triangles) want.push_back(canon(t[0], t[1], t[2]));
  for (size_t f = 0; f < m.triangles.size(); ++f) {
    uint32_t c[3];
    for (int k = 0; k < 3; ++k) c[k] = isize == 2 ? get<uint16_t>(is, (f * 3 + k) * 2) : get<uint32_t>(is, (f * 3 + k) * 4);
    got.push_back(canon(original[c[0]], original[c[1]], original[c[2]]));
  }
  std::sort(want.begin(), want.end());
  std::sort(got.begin(), got.end());
  EXPECT_EQ(want, got);
  // Normals: int8 normalized, within the 8-bit bound of the originals.
  const json& na = j["accessors"][prim["attributes"]["NORMAL"].get<size_t>()];
  EXPECT_EQ(na["componentType"], 5120);
  EXPECT_TRUE(na["normalized"].get<bool>());
  const std::vector<uint8_t> ns = decode_view(d, na["bufferView"]);
  // UVs: uint16 normalized within 1/65535.
  const json& ua = j["accessors"][prim["attributes"]["TEXCOORD_0"].get<size_t>()];
  EXPECT_EQ(ua["componentType"], 5123);
  const std::vector<uint8_t> us = decode_view(d, ua["bufferView"]);
  float nworst = 0, uworst = 0;
  for (size_t v = 0; v < nv; ++v) {
    const size_t k = original[v];
    // compute_normals gives one normal per position here (icosphere: smooth).
    Vec3f want_n{};
    for (size_t f = 0; f < m.triangles.size(); ++f)
      for (int c = 0; c < 3; ++c)
        if (m.triangles[f][c] == k) want_n = m.normal.values[m.normal.index[f][c]];
    const float l = std::sqrt(dot(want_n, want_n));
    for (int c = 0; c < 3; ++c) {
      const float dec = std::max(float(get<int8_t>(ns, v * 4 + size_t(c))) / 127.f, -1.f);
      nworst = std::max(nworst, std::abs(dec - want_n[c] / l));
    }
    for (size_t f = 0; f < m.triangles.size(); ++f)
      for (int c = 0; c < 3; ++c)
        if (m.triangles[f][c] == k) {
          const Vec2f t = m.uv.values[m.uv.index[f][c]];
          uworst = std::max(uworst, std::abs(get<uint16_t>(us, v * 4) / 65535.f - t.x));
          uworst = std::max(uworst, std::abs(get<uint16_t>(us, v * 4 + 2) / 65535.f - (1.f - t.y)));
        }
  }
  EXPECT_LE(nworst, 0.5f / 127.f + 1e-6f);
  EXPECT_LE(uworst, 0.5f / 65535.f + 1e-6f);
  // Required extensions are declared.
  const json& req = j["extensionsRequired"];
  for (const char* e : {"KHR_mesh_quantization", "EXT_meshopt_compression", "EXT_texture_webp"})
    EXPECT_NE(std::find(req.begin(), req.end(), e), req.end()) << e;
}

TEST(Optimize, TexturesShrinkToTheDensityTheMeshNeedsAndNeverGrow) {
  const Mesh m = test::textured_sphere(1024);
  const std::vector<uint8_t> glb = io::glb_bytes(m);
  optimize::OptimizeOptions o = optimize::preset_options(optimize::Preset::web);
  o.screen_pixels = 256;  // diagonal ~6.9 units over 256 px; sphere area / UV area ~ 50 / 1
  optimize::OptimizeReport r;
  optimize::optimize_gltf(glb, true, "s.glb", "", o, &r);
  const optimize::PartSize* img = nullptr;
  for (const auto& p : r.parts)
    if (p.kind == "image") img = &p;
  ASSERT_NE(img, nullptr);
  EXPECT_EQ(img->width_before, 1024);
  EXPECT_LT(img->width_after, 1024);
  EXPECT_GE(img->width_after, 128);
  EXPECT_EQ(img->mime_after, "image/webp");
  o.screen_pixels = 1 << 20;  // needs more than it has: the size is kept
  optimize::optimize_gltf(glb, true, "s.glb", "", o, &r);
  for (const auto& p : r.parts)
    if (p.kind == "image") EXPECT_EQ(p.width_after, 1024);
  o.screen_pixels = 0;
  o.max_texture_size = 300;
  optimize::optimize_gltf(glb, true, "s.glb", "", o, &r);
  for (const auto& p : r.parts)
    if (p.kind == "image") EXPECT_EQ(p.width_after, 256);
}

TEST(Optimize, KeepsWhatTheGlbHolds) {
  const Mesh m = test::textured_sphere(32);
  const std::vector<uint8_t> glb = io::glb_bytes(m);
  auto d = optimize::detail::load_document(glb, true, "in.glb", "");
  d.j["nodes"][0]["name"] = "product";
  d.j["materials"][0]["emissiveFactor"] = {0.1, 0.2, 0.3};
  d.j["materials"][0]["doubleSided"] = true;
  d.j["samplers"] = {{{"wrapS", 33071}, {"magFilter", 9728}}};
  d.j["textures"][0]["sampler"] = 0;
  d.j["cameras"] = {{{"type", "perspective"}, {"perspective", {{"yfov", 0.7}, {"znear", 0.1}}}}};
  d.j["nodes"].push_back({{"camera", 0}, {"name", "cam"}});
  d.j["scenes"][0]["nodes"].push_back(1);
  d.j["extras"] = {{"shop", "sku-1"}};
  const std::vector<uint8_t> in = optimize::detail::glb_container(d.j.dump(), d.buffers[0]);
  const std::vector<uint8_t> out = optimize::optimize_gltf(in, true, "in.glb", "", optimize::preset_options(optimize::Preset::web));
  const auto o = parse(out);
  EXPECT_EQ(o.j["nodes"][0]["name"], "product");
  EXPECT_EQ(o.j["nodes"][1]["camera"], 0);
  EXPECT_EQ(o.j["materials"][0]["emissiveFactor"][2], 0.3);
  EXPECT_TRUE(o.j["materials"][0]["doubleSided"].get<bool>());
  EXPECT_EQ(o.j["samplers"][0]["wrapS"], 33071);
  EXPECT_EQ(o.j["textures"][0]["sampler"], 0);
  EXPECT_EQ(o.j["extras"]["shop"], "sku-1");
  EXPECT_EQ(o.j["cameras"][0]["perspective"]["yfov"], 0.7);
}

TEST(Optimize, UvsOutsideTheUnitSquareGetATextureTransform) {
  Mesh m = test::textured_sphere(16);
  float lo = INFINITY, hi = -INFINITY;
  for (Vec2f& t : m.uv.values) {
    t = {t.x * 3.f - 1.f, t.y * 2.f};
    lo = std::min(lo, t.x);
    hi = std::max(hi, t.x);
  }
  const std::vector<uint8_t> out = optimize::optimize_gltf(io::glb_bytes(m), true, "t.glb", "", optimize::preset_options(optimize::Preset::web));
  const auto d = parse(out);
  const json& info = d.j["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"];
  ASSERT_TRUE(info.contains("extensions"));
  const json& tt = info["extensions"]["KHR_texture_transform"];
  EXPECT_LT(lo, 0.f);  // the UVs do leave [0,1]
  EXPECT_NEAR(tt["offset"][0].get<double>(), lo, 1e-6);
  EXPECT_NEAR(tt["scale"][0].get<double>(), hi - lo, 1e-6);
  const json& ua = d.j["accessors"][d.j["meshes"][0]["primitives"][0]["attributes"]["TEXCOORD_0"].get<size_t>()];
  EXPECT_EQ(ua["componentType"], 5123);
}

TEST(Optimize, BadInputIsOneClearError) {
  const std::vector<uint8_t> junk = {'g', 'l', 'T', 'F', 2, 0, 0, 0, 9, 0, 0, 0};
  EXPECT_NE(test::error_of([&] { optimize::optimize_gltf(junk, true, "bad.glb", "", {}); }).find("bad.glb"), std::string::npos);
  const std::vector<uint8_t> once = optimize::optimize_gltf(io::glb_bytes(test::textured_sphere(16)), true, "a.glb", "", {});
  EXPECT_NE(test::error_of([&] { optimize::optimize_gltf(once, true, "a.glb", "", {}); }).find("EXT_meshopt_compression"), std::string::npos);
  optimize::OptimizeOptions o;
  o.position_bits = 17;
  EXPECT_NE(test::error_of([&] { optimize::optimize_gltf(once, true, "a.glb", "", o); }).find("--position-bits"), std::string::npos);
  EXPECT_NE(test::error_of([] { optimize::parse_preset("fast"); }).find("--preset"), std::string::npos);
}
