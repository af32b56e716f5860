// texforge optimize: geometry (reorder, quantize, meshopt) and textures (resize, re-encode) of a
// glTF document, written back as one GLB. See optimize.hpp for what each step does.
#include "optimize/optimize.hpp"

#include <meshoptimizer.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <map>
#include <numeric>
#include <optional>
#include <set>

#include "core/error.hpp"
#include "io/io.hpp"
#include "optimize/document.hpp"
#include "optimize/draco.hpp"

namespace texforge::optimize {

using detail::json;

OptimizeOptions preset_options(Preset p) {
  OptimizeOptions o;
  if (p == Preset::archive) {
    o.position_bits = 16;
    o.normal_bits = 8;
    o.texture_format = TextureFormat::keep;
    o.texture_quality = 95;
    o.normal_quality = 0;
    o.screen_pixels = 0;
    o.max_texture_size = 0;
  }
  return o;
}

Preset parse_preset(const std::string& s) {
  if (s == "web") return Preset::web;
  if (s == "archive") return Preset::archive;
  throw Error("--preset: unknown preset '" + s + "' (expected web or archive)");
}

TextureFormat parse_texture_format(const std::string& s) {
  if (s == "keep") return TextureFormat::keep;
  if (s == "webp") return TextureFormat::webp;
  if (s == "jpeg" || s == "jpg") return TextureFormat::jpeg;
  if (s == "png") return TextureFormat::png;
  throw Error("--texture-format: unknown format '" + s + "' (expected webp, jpeg, png or keep)");
}

const char* texture_format_name(TextureFormat f) {
  switch (f) {
    case TextureFormat::keep: return "keep";
    case TextureFormat::webp: return "webp";
    case TextureFormat::jpeg: return "jpeg";
    case TextureFormat::png: return "png";
  }
  return "?";
}

int texture_halvings(int w, int h, double needed_side, int max_size) {
  int k = 0;
  auto side = [&](int kk) { return std::sqrt(double(std::max(1, w >> kk)) * double(std::max(1, h >> kk))); };
  const int limit = [&] {
    int l = 0;
    while ((w >> (l + 1)) >= 1 && (h >> (l + 1)) >= 1) ++l;
    return l;
  }();
  if (needed_side > 0)
    while (k < limit && side(k + 1) >= needed_side) ++k;
  if (max_size > 0)
    while (k < limit && std::max(w >> k, h >> k) > max_size) ++k;
  return k;
}

double needed_texture_side(double surface_area, double uv_area, double diagonal, int screen_pixels) {
  if (screen_pixels <= 0 || !(surface_area > 0) || !(uv_area > 0) || !(diagonal > 0)) return 0;
  return double(screen_pixels) / diagonal * std::sqrt(surface_area / uv_area);
}

Image downsize(const Image& img, int w, int h, bool srgb) {
  if (img.type != PixelType::u8) throw Error("downsize needs an 8-bit image");
  if (w == img.width && h == img.height) return img;
  Image out = make_image(w, h, img.channels, PixelType::u8, img.color_space);
  const int ch = img.channels;
  float lut[256];
  for (int i = 0; i < 256; ++i) lut[i] = srgb ? srgb_to_linear(float(i) / 255.f) : float(i) / 255.f;
  const bool alpha = ch == 2 || ch == 4;
  std::vector<double> acc(static_cast<size_t>(ch));
  for (int y = 0; y < h; ++y) {
    const int y0 = int(int64_t(y) * img.height / h), y1 = std::max(y0 + 1, int(int64_t(y + 1) * img.height / h));
    uint8_t* d = out.row<uint8_t>(y);
    for (int x = 0; x < w; ++x) {
      const int x0 = int(int64_t(x) * img.width / w), x1 = std::max(x0 + 1, int(int64_t(x + 1) * img.width / w));
      std::fill(acc.begin(), acc.end(), 0.0);
      for (int yy = y0; yy < y1; ++yy) {
        const uint8_t* s = img.row<uint8_t>(yy) + size_t(x0) * size_t(ch);
        for (int xx = x0; xx < x1; ++xx, s += ch)
          for (int c = 0; c < ch; ++c) acc[size_t(c)] += (alpha && c == ch - 1) ? s[c] / 255.0 : lut[s[c]];
      }
      const double n = double(x1 - x0) * double(y1 - y0);
      for (int c = 0; c < ch; ++c) {
        double v = acc[size_t(c)] / n;
        if (srgb && !(alpha && c == ch - 1)) v = linear_to_srgb(float(std::clamp(v, 0.0, 1.0)));
        d[size_t(x) * size_t(ch) + size_t(c)] = uint8_t(std::lround(std::clamp(v, 0.0, 1.0) * 255.0));
      }
    }
  }
  return out;
}

PositionGrid position_grid(const float lo[3], const float hi[3], int bits) {
  PositionGrid g;
  float extent = 0;
  for (int k = 0; k < 3; ++k) {
    g.origin[k] = lo[k];
    extent = std::max(extent, hi[k] - lo[k]);
  }
  g.step = extent > 0 ? extent / float((1 << bits) - 1) : 1.f;
  // A step that rounds the far corner past the grid's last value would overflow 16 bits.
  while (extent / g.step > float((1 << bits) - 1) + 0.49f) g.step = std::nextafter(g.step, INFINITY);
  return g;
}

namespace {

struct UnionFind {
  std::vector<size_t> p;
  explicit UnionFind(size_t n) : p(n) { std::iota(p.begin(), p.end(), 0); }
  size_t find(size_t x) { return p[x] == x ? x : p[x] = find(p[x]); }
  void unite(size_t a, size_t b) { p[find(a)] = find(b); }
};

// A new bufferView: raw bytes, or meshopt-encoded bytes with the layout they decode to.
struct NewView {
  std::vector<uint8_t> data;
  int target = 0;        // 34962 / 34963 / 0
  size_t stride = 0;     // vertex attributes
  bool meshopt = false;  // data is encoded
  size_t count = 0, raw_length = 0;
  const char* mode = "";
};

struct Prim {
  size_t mesh, index;
};

void add_unique(json& doc, const char* key, const std::string& ext) {
  if (!doc.contains(key) || !doc[key].is_array()) doc[key] = json::array();
  for (const json& e : doc[key])
    if (e == ext) return;
  doc[key].push_back(ext);
}

uint64_t geometry_bytes(const json& doc) {
  // Views referenced by primitive accessors; a meshopt view counts its encoded bytes.
  std::set<size_t> views;
  const json& acc = doc.value("accessors", json::array());
  auto add = [&](const json& a) {
    if (!a.is_number_unsigned() || a.get<size_t>() >= acc.size()) return;
    const json& x = acc[a.get<size_t>()];
    if (x.contains("bufferView") && x["bufferView"].is_number_unsigned()) views.insert(x["bufferView"].get<size_t>());
  };
  for (const json& m : doc.value("meshes", json::array()))
    for (const json& p : m.value("primitives", json::array())) {
      if (p.contains("indices")) add(p["indices"]);
      const json attributes = p.value("attributes", json::object());
      for (const auto& [k, v] : attributes.items()) add(v);
      for (const json& t : p.value("targets", json::array()))
        for (const auto& [k, v] : t.items()) add(v);
      if (p.contains("extensions") && p["extensions"].is_object() && p["extensions"].contains("KHR_draco_mesh_compression")) {
        const json& dv = p["extensions"]["KHR_draco_mesh_compression"];
        if (dv.is_object() && dv.contains("bufferView") && dv["bufferView"].is_number_unsigned()) views.insert(dv["bufferView"].get<size_t>());
      }
    }
  uint64_t n = 0;
  const json& bv = doc.value("bufferViews", json::array());
  for (size_t v : views) {
    if (v >= bv.size()) continue;
    const json& x = bv[v];
    if (x.contains("extensions") && x["extensions"].contains("EXT_meshopt_compression"))
      n += x["extensions"]["EXT_meshopt_compression"].value("byteLength", uint64_t(0));
    else
      n += x.value("byteLength", uint64_t(0));
  }
  return n;
}

std::string sniff_mime(std::span<const uint8_t> d) {
  if (d.size() >= 8 && std::memcmp(d.data(), "\x89PNG\r\n\x1a\n", 8) == 0) return "image/png";
  if (d.size() >= 3 && d[0] == 0xFF && d[1] == 0xD8 && d[2] == 0xFF) return "image/jpeg";
  if (d.size() >= 12 && std::memcmp(d.data(), "RIFF", 4) == 0 && std::memcmp(d.data() + 8, "WEBP", 4) == 0) return "image/webp";
  return "";
}

enum class Role { unused, data, color, color_alpha, normal };
const char* role_name(Role r) {
  switch (r) {
    case Role::unused: return "unused";
    case Role::data: return "data";
    case Role::color: return "color";
    case Role::color_alpha: return "color+alpha";
    case Role::normal: return "normal";
  }
  return "?";
}

std::vector<uint8_t> uri_or_view_image(const detail::Document& d, const json& image, size_t i, const std::string& dir);

}  // namespace

namespace detail {
std::vector<uint8_t> uri_bytes(const std::string& uri, const std::string& name, const std::string& dir, const char* what);
}

namespace {

std::vector<uint8_t> uri_or_view_image(const detail::Document& d, const json& image, size_t i, const std::string& dir) {
  if (image.contains("bufferView")) {
    const std::span<const uint8_t> b = detail::view_bytes(d, image["bufferView"].get<size_t>());
    return std::vector<uint8_t>(b.begin(), b.end());
  }
  if (image.contains("uri") && image["uri"].is_string())
    return detail::uri_bytes(image["uri"].get<std::string>(), d.name, dir, ("images[" + std::to_string(i) + "]").c_str());
  throw Error(d.name, "images[" + std::to_string(i) + "] has neither bufferView nor uri");
}

class Optimizer {
 public:
  Optimizer(detail::Document& d, const OptimizeOptions& o, OptimizeReport& r, const std::string& dir)
      : d_(d), j_(d.j), o_(o), r_(r), dir_(dir) {}

  std::vector<uint8_t> run() {
    r_.bytes_before = 0;
    const uint64_t geometry_before = geometry_bytes(j_);
    collect_texel_needs();  // from the original geometry
    geometry();
    textures();
    std::vector<uint8_t> out = assemble();
    r_.bytes_after = out.size();
    // Report parts: geometry, each image, the JSON.
    PartSize g;
    g.part = "geometry";
    g.kind = "geometry";
    g.bytes_before = geometry_before;
    g.bytes_after = geometry_bytes(j_);
    r_.parts.insert(r_.parts.begin(), g);
    PartSize js;
    js.part = "json";
    js.kind = "json";
    js.bytes_before = d_.json_bytes;
    js.bytes_after = json_after_;
    r_.parts.push_back(js);
    for (const json& e : j_.value("extensionsUsed", json::array())) r_.extensions_used.push_back(e.get<std::string>());
    return out;
  }

 private:
  detail::Document& d_;
  json& j_;
  const OptimizeOptions& o_;
  OptimizeReport& r_;
  std::string dir_;
  std::vector<NewView> new_views_;
  std::map<size_t, json> new_accessors_;  // accessor index -> replacement (bufferView = new view id)
  std::vector<std::vector<uint8_t>> image_bytes_;
  std::vector<std::pair<size_t, json>> extra_images_;  // fallback images appended
  std::map<size_t, double> image_need_;                 // image -> needed texels per side
  uint64_t json_after_ = 0;
  bool quantized_ = false, meshopt_used_ = false, transform_used_ = false, draco_used_ = false;
  std::vector<Prim> draco_prims_;  // primitives whose KHR_draco_mesh_compression bufferView is a new view

  json& accessors() { return j_["accessors"]; }

  size_t add_view(NewView v) {
    new_views_.push_back(std::move(v));
    return new_views_.size() - 1;
  }

  // Encodes a packed stream as a (meshopt) view.
  size_t stream_view(std::vector<uint8_t> raw, size_t count, size_t stride, bool indices) {
    NewView v;
    v.target = indices ? 34963 : 34962;
    v.stride = indices ? 0 : stride;
    v.count = count;
    v.raw_length = raw.size();
    if (o_.meshopt) {
      if (indices) {
        std::vector<uint32_t> idx(count);
        for (size_t i = 0; i < count; ++i) {
          if (stride == 2) { uint16_t s; std::memcpy(&s, raw.data() + 2 * i, 2); idx[i] = s; }
          else std::memcpy(&idx[i], raw.data() + 4 * i, 4);
        }
        const uint32_t maxv = idx.empty() ? 0 : *std::max_element(idx.begin(), idx.end());
        v.data.resize(meshopt_encodeIndexBufferBound(count, size_t(maxv) + 1));
        v.data.resize(meshopt_encodeIndexBuffer(v.data.data(), v.data.size(), idx.data(), count));
        v.mode = "TRIANGLES";
        v.stride = stride;  // the extension's byteStride (the view itself has none)
      } else {
        v.data.resize(meshopt_encodeVertexBufferBound(count, stride));
        v.data.resize(meshopt_encodeVertexBuffer(v.data.data(), v.data.size(), raw.data(), count, stride));
        v.mode = "ATTRIBUTES";
      }
      if (v.data.empty()) throw Error(d_.name, "meshoptimizer could not encode a stream");
      v.meshopt = true;
      meshopt_used_ = true;
    } else {
      v.data = std::move(raw);
      if (indices) v.stride = 0;
    }
    return add_view(std::move(v));
  }

  // --- texel density needs, per image, from the input's triangles ---
  void collect_texel_needs() {
    if (o_.screen_pixels <= 0) return;
    json& meshes = j_["meshes"];
    if (!meshes.is_array()) return;
    const json& textures = j_.value("textures", json::array());
    for (size_t mi = 0; mi < meshes.size(); ++mi) {
      float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
      std::map<size_t, std::pair<double, double>> sums;  // image -> (surface area, uv area)
      for (json& p : meshes[mi]["primitives"]) {
        try {
          if (p.value("mode", 4) != 4 || !p.contains("attributes") || !p["attributes"].contains("POSITION")) continue;
          const std::vector<float> pos = detail::read_floats(d_, p["attributes"]["POSITION"].get<size_t>());
          const size_t nv = pos.size() / 3;
          for (size_t v = 0; v < nv; ++v)
            for (int k = 0; k < 3; ++k) {
              lo[k] = std::min(lo[k], pos[v * 3 + size_t(k)]);
              hi[k] = std::max(hi[k], pos[v * 3 + size_t(k)]);
            }
          if (!p.contains("material")) continue;
          std::vector<uint32_t> idx;
          if (p.contains("indices")) idx = detail::read_indices(d_, p["indices"].get<size_t>());
          else { idx.resize(nv - nv % 3); std::iota(idx.begin(), idx.end(), 0u); }
          json& mat = j_["materials"][p["material"].get<size_t>()];
          std::map<int, std::vector<float>> uvs;
          detail::for_each_texture_info(mat, [&](const std::string&, json& info) {
            const size_t t = info["index"].get<size_t>();
            if (t >= textures.size()) return;
            std::optional<size_t> img;
            if (textures[t].contains("source")) img = textures[t]["source"].get<size_t>();
            if (!img) return;
            const int tc = info.value("texCoord", 0);
            const std::string key = "TEXCOORD_" + std::to_string(tc);
            if (!p["attributes"].contains(key)) return;
            if (!uvs.count(tc)) uvs[tc] = detail::read_floats(d_, p["attributes"][key].get<size_t>());
            const std::vector<float>& uv = uvs[tc];
            double sx = 1, sy = 1;
            if (info.contains("extensions") && info["extensions"].contains("KHR_texture_transform")) {
              const json& s = info["extensions"]["KHR_texture_transform"].value("scale", json::array({1.0, 1.0}));
              if (s.is_array() && s.size() == 2) { sx = s[0].get<double>(); sy = s[1].get<double>(); }
            }
            double a3 = 0, auv = 0;
            for (size_t f = 0; f + 2 < idx.size(); f += 3) {
              const uint32_t a = idx[f], b = idx[f + 1], c = idx[f + 2];
              if (a >= nv || b >= nv || c >= nv || a * 2 + 1 >= uv.size() || b * 2 + 1 >= uv.size() || c * 2 + 1 >= uv.size()) continue;
              double e1[3], e2[3];
              for (int k = 0; k < 3; ++k) {
                e1[k] = pos[b * 3 + k] - pos[a * 3 + k];
                e2[k] = pos[c * 3 + k] - pos[a * 3 + k];
              }
              const double cx = e1[1] * e2[2] - e1[2] * e2[1], cy = e1[2] * e2[0] - e1[0] * e2[2], cz = e1[0] * e2[1] - e1[1] * e2[0];
              a3 += 0.5 * std::sqrt(cx * cx + cy * cy + cz * cz);
              const double u1 = uv[b * 2] - uv[a * 2], v1 = uv[b * 2 + 1] - uv[a * 2 + 1];
              const double u2 = uv[c * 2] - uv[a * 2], v2 = uv[c * 2 + 1] - uv[a * 2 + 1];
              auv += 0.5 * std::abs(u1 * v2 - u2 * v1);
            }
            sums[*img].first += a3;
            sums[*img].second += auv * std::abs(sx * sy);
          });
        } catch (const Error&) {
          continue;  // a primitive we cannot read gives no density limit
        }
      }
      const double diag = std::sqrt(double(hi[0] - lo[0]) * (hi[0] - lo[0]) + double(hi[1] - lo[1]) * (hi[1] - lo[1]) +
                                    double(hi[2] - lo[2]) * (hi[2] - lo[2]));
      for (const auto& [img, s] : sums) {
        const double need = needed_texture_side(s.first, s.second, diag, o_.screen_pixels);
        // An image whose density we cannot measure here (need 0) is not resized for density.
        auto it = image_need_.find(img);
        if (need <= 0) image_need_[img] = INFINITY;
        else if (it == image_need_.end()) image_need_[img] = need;
        else it->second = std::max(it->second, need);
      }
    }
  }

  // --- geometry ---
  void geometry() {
    if (!j_.contains("meshes") || !j_["meshes"].is_array()) return;
    json& meshes = j_["meshes"];
    const size_t na = j_.value("accessors", json::array()).size();
    if (na == 0) return;
    UnionFind uf(na);
    std::vector<bool> blocked(na, false);
    std::vector<Prim> prims;
    auto valid = [&](const json& a) { return a.is_number_unsigned() && a.get<size_t>() < na; };
    for (size_t mi = 0; mi < meshes.size(); ++mi) {
      json& ps = meshes[mi]["primitives"];
      if (!ps.is_array()) continue;
      for (size_t pi = 0; pi < ps.size(); ++pi) {
        json& p = ps[pi];
        std::vector<size_t> used;
        bool ok = p.value("mode", 4) == 4 && p.contains("indices") && valid(p["indices"]) && !p.contains("targets") &&
                  !p.contains("extensions") && p.contains("attributes") && p["attributes"].is_object();
        if (p.contains("indices") && valid(p["indices"])) used.push_back(p["indices"].get<size_t>());
        const json attributes = p.value("attributes", json::object());
        for (const auto& [k, v] : attributes.items()) {
          if (valid(v)) used.push_back(v.get<size_t>());
          else ok = false;
        }
        for (const json& t : p.value("targets", json::array()))
          for (const auto& [k, v] : t.items())
            if (valid(v)) used.push_back(v.get<size_t>());
        for (size_t a : used) {
          if (a != used.front()) uf.unite(a, used.front());
          try {
            (void)detail::accessor_layout(d_, a);
          } catch (const Error&) {
            ok = false;
          }
        }
        if (!ok) {
          for (size_t a : used) blocked[a] = true;
          ++r_.primitives_kept;
        } else {
          prims.push_back({mi, pi});
        }
      }
    }
    // Accessors used anywhere else (animations, skins, extensions) block their group.
    for (const json& an : j_.value("animations", json::array()))
      for (const json& s : an.value("samplers", json::array()))
        for (const char* k : {"input", "output"})
          if (s.contains(k) && valid(s[k])) blocked[s[k].get<size_t>()] = true;
    for (const json& s : j_.value("skins", json::array()))
      if (s.contains("inverseBindMatrices") && valid(s["inverseBindMatrices"])) blocked[s["inverseBindMatrices"].get<size_t>()] = true;
    std::vector<bool> group_blocked(na, false);
    for (size_t a = 0; a < na; ++a)
      if (blocked[a]) group_blocked[uf.find(a)] = true;

    // Groups of primitives sharing accessors.
    std::map<size_t, std::vector<Prim>> groups;
    for (const Prim& p : prims) {
      const json& pj = meshes[p.mesh]["primitives"][p.index];
      const size_t root = uf.find(pj["indices"].get<size_t>());
      if (group_blocked[root]) { ++r_.primitives_kept; continue; }
      groups[root].push_back(p);
    }

    // Meshes whose positions may be quantized: all primitives in clean groups of this mesh only,
    // not skinned, every node using it free of extensions.
    // Draco quantizes positions itself: no grid (the meshopt fallbacks keep float positions).
    std::vector<bool> mesh_quant(meshes.size(), o_.quantize && !o_.draco);
    {
      std::vector<size_t> clean(meshes.size(), 0);
      std::map<size_t, std::set<size_t>> group_meshes;
      for (const auto& [root, ps] : groups)
        for (const Prim& p : ps) group_meshes[root].insert(p.mesh);
      for (const auto& [root, ms] : group_meshes)
        for (size_t m : ms) {
          if (ms.size() > 1) mesh_quant[m] = false;
          clean[m] += groups[root].size();
        }
      for (size_t m = 0; m < meshes.size(); ++m)
        if (clean[m] != meshes[m]["primitives"].size()) mesh_quant[m] = false;
      for (const json& n : j_.value("nodes", json::array()))
        if (n.contains("mesh") && n["mesh"].is_number_unsigned() && n["mesh"].get<size_t>() < meshes.size() &&
            (n.contains("skin") || n.contains("extensions") || n.contains("weights")))
          mesh_quant[n["mesh"].get<size_t>()] = false;
    }
    // Per-mesh position grids.
    std::map<size_t, PositionGrid> grids;
    for (const auto& [root, ps] : groups) {
      const size_t m = ps.front().mesh;
      if (!mesh_quant[m]) continue;
      for (const Prim& p : ps) {
        const size_t a = meshes[m]["primitives"][p.index]["attributes"].value("POSITION", size_t(-1));
        if (a == size_t(-1)) continue;
        const detail::Accessor L = detail::accessor_layout(d_, a);
        if (L.component_type != 5126 || L.components != 3) { mesh_quant[m] = false; continue; }
        const std::vector<float> pos = detail::read_floats(d_, a);
        PositionGrid& g = grids.try_emplace(m, PositionGrid{{INFINITY, INFINITY, INFINITY}, -INFINITY}).first->second;
        for (size_t i = 0; i < pos.size(); ++i) {
          const int k = int(i % 3);
          if (!std::isfinite(pos[i])) { mesh_quant[m] = false; break; }
          g.origin[k] = std::min(g.origin[k], pos[i]);
          auto& h = hi_.try_emplace(m, std::array<float, 3>{-INFINITY, -INFINITY, -INFINITY}).first->second;
          h[size_t(k)] = std::max(h[size_t(k)], pos[i]);
        }
      }
    }
    for (auto& [m, g] : grids) {
      if (!mesh_quant[m] || !hi_.count(m)) continue;
      float lo[3] = {g.origin[0], g.origin[1], g.origin[2]};
      g = position_grid(lo, hi_[m].data(), o_.position_bits);
    }

    for (const auto& [root, ps] : groups) process_group(ps, mesh_quant[ps.front().mesh] && grids.count(ps.front().mesh) ? &grids[ps.front().mesh] : nullptr);

    // Dequantization transforms: the mesh moves to a child node carrying the grid.
    if (j_.contains("nodes")) {
      json& nodes = j_["nodes"];
      const size_t n0 = nodes.size();
      for (size_t ni = 0; ni < n0; ++ni) {
        if (!nodes[ni].contains("mesh")) continue;
        const size_t m = nodes[ni]["mesh"].get<size_t>();
        if (!quantized_meshes_.count(m)) continue;
        const PositionGrid& g = grids[m];
        json child = {{"mesh", m}, {"translation", {g.origin[0], g.origin[1], g.origin[2]}}, {"scale", {g.step, g.step, g.step}}};
        nodes[ni].erase("mesh");
        nodes.push_back(child);
        if (!nodes[ni].contains("children")) nodes[ni]["children"] = json::array();
        nodes[ni]["children"].push_back(nodes.size() - 1);
      }
    }
  }

  std::map<size_t, std::array<float, 3>> hi_;
  std::set<size_t> quantized_meshes_;

  void process_group(const std::vector<Prim>& ps, const PositionGrid* grid) {
    json& meshes = j_["meshes"];
    std::set<size_t> attrs, index_accessors;
    std::map<size_t, std::string> semantic;
    for (const Prim& p : ps) {
      const json& pj = meshes[p.mesh]["primitives"][p.index];
      index_accessors.insert(pj["indices"].get<size_t>());
      for (const auto& [k, v] : pj["attributes"].items()) {
        attrs.insert(v.get<size_t>());
        semantic.try_emplace(v.get<size_t>(), k);
      }
    }
    for (size_t a : index_accessors)
      if (attrs.count(a)) { r_.primitives_kept += ps.size(); return; }
    size_t nv = size_t(-1);
    for (size_t a : attrs) {
      const size_t c = detail::accessor_layout(d_, a).count;
      if (nv == size_t(-1)) nv = c;
      else if (nv != c) { r_.primitives_kept += ps.size(); return; }
    }
    if (nv == size_t(-1) || nv == 0) { r_.primitives_kept += ps.size(); return; }
    std::map<size_t, std::vector<uint32_t>> idx;
    for (size_t a : index_accessors) {
      std::vector<uint32_t> v = detail::read_indices(d_, a);
      if (v.size() % 3 != 0) { r_.primitives_kept += ps.size(); return; }
      for (uint32_t i : v)
        if (i >= nv) throw Error(d_.name, "accessors[" + std::to_string(a) + "] holds index " + std::to_string(i) + " >= vertex count " + std::to_string(nv));
      idx[a] = std::move(v);
    }
    if (o_.lod_ratio < 1.0) simplify(idx, attrs, semantic, nv);
    // Vertex cache order per index list, then one fetch order for the group.
    std::vector<uint32_t> all;
    for (auto& [a, v] : idx) {
      if (o_.reorder && !v.empty()) {
        std::vector<uint32_t> t(v.size());
        meshopt_optimizeVertexCache(t.data(), v.data(), v.size(), nv);
        v = std::move(t);
      }
      all.insert(all.end(), v.begin(), v.end());
    }
    // Draco reorders itself: it takes the vertices as they are.
    if (o_.draco && ps.size() == 1 && idx.size() == 1 && draco_primitive(ps.front(), attrs, semantic, idx.begin()->first, idx.begin()->second, nv)) {
      r_.primitives_optimized += 1;
      return;
    }
    std::vector<uint32_t> remap(nv);
    size_t new_nv = nv;
    if (o_.reorder) {
      new_nv = meshopt_optimizeVertexFetchRemap(remap.data(), all.data(), all.size(), nv);
    } else {
      std::iota(remap.begin(), remap.end(), 0u);
    }
    if (new_nv == 0) { r_.primitives_kept += ps.size(); return; }
    for (auto& [a, v] : idx) meshopt_remapIndexBuffer(v.data(), v.data(), v.size(), remap.data());

    for (size_t a : attrs) encode_attribute(a, semantic[a], ps, nv, new_nv, remap, grid);
    const bool small = new_nv <= 65535;
    for (auto& [a, v] : idx) {
      const size_t is = small ? 2 : 4;
      std::vector<uint8_t> raw(v.size() * is);
      for (size_t i = 0; i < v.size(); ++i) {
        if (small) { const uint16_t s = uint16_t(v[i]); std::memcpy(raw.data() + 2 * i, &s, 2); }
        else std::memcpy(raw.data() + 4 * i, &v[i], 4);
      }
      json acc = accessors()[a];
      acc.erase("byteOffset");
      acc.erase("min");
      acc.erase("max");
      acc["componentType"] = small ? 5123 : 5125;
      acc["count"] = v.size();  // fewer after simplification (a LOD)
      acc["bufferView"] = stream_view(std::move(raw), v.size(), is, true);
      new_accessors_[a] = acc;
    }
    if (grid) quantized_meshes_.insert(ps.front().mesh);
    r_.primitives_optimized += ps.size();
  }

  // A level of detail: each index list simplified (meshopt_simplify on the group's float
  // positions) to about lod_ratio of its triangles within lod_error of the mesh's extent; the
  // vertices no list uses any more are dropped by the fetch remap. Lists it cannot simplify stay.
  void simplify(std::map<size_t, std::vector<uint32_t>>& idx, const std::set<size_t>& attrs, std::map<size_t, std::string>& semantic,
                size_t nv) {
    std::optional<size_t> pa;
    for (size_t a : attrs)
      if (semantic[a] == "POSITION") pa = a;
    if (!pa) return;
    const detail::Accessor L = detail::accessor_layout(d_, *pa);
    if (L.components != 3) return;
    const std::vector<float> pos = detail::read_floats(d_, *pa);
    if (pos.size() != nv * 3) return;
    for (float f : pos)
      if (!std::isfinite(f)) return;
    for (auto& [a, v] : idx) {
      if (v.size() < 6) continue;
      const size_t target = std::max<size_t>(3, size_t(double(v.size()) * o_.lod_ratio) / 3 * 3);
      std::vector<uint32_t> out(v.size());
      const size_t n = meshopt_simplify(out.data(), v.data(), v.size(), pos.data(), nv, 12, target, o_.lod_error, 0, nullptr);
      if (n == 0 || n % 3) continue;
      out.resize(n);
      v = std::move(out);
    }
  }

  // KHR_draco_mesh_compression for one primitive that owns its accessors; false (nothing
  // changed) when an attribute has no float form Draco can carry (JOINTS/WEIGHTS, "_" names).
  bool draco_primitive(const Prim& p, const std::set<size_t>& attrs, std::map<size_t, std::string>& semantic, size_t index_accessor,
                       const std::vector<uint32_t>& indices, size_t nv) {
    std::vector<detail::DracoAttribute> da;
    std::vector<size_t> order;  // accessor per Draco attribute, POSITION first
    for (size_t a : attrs)
      if (semantic[a] == "POSITION") order.insert(order.begin(), a);
      else order.push_back(a);
    if (order.empty() || semantic[order.front()] != "POSITION") return false;
    for (size_t a : order) {
      const std::string& sem = semantic[a];
      if (sem.rfind("JOINTS_", 0) == 0 || sem.rfind("WEIGHTS_", 0) == 0 || sem.rfind("_", 0) == 0) return false;
      const detail::Accessor L = detail::accessor_layout(d_, a);
      detail::DracoAttribute x;
      x.semantic = sem;
      x.components = L.components;
      x.values = detail::read_floats(d_, a);
      if (x.values.size() != nv * size_t(L.components)) return false;
      for (float f : x.values)
        if (!std::isfinite(f)) return false;
      x.bits = sem == "POSITION" ? o_.position_bits
             : sem == "NORMAL" ? o_.draco_normal_bits
             : sem.rfind("TEXCOORD_", 0) == 0 ? o_.draco_texcoord_bits
             : sem.rfind("COLOR_", 0) == 0 ? o_.draco_color_bits : o_.draco_generic_bits;
      da.push_back(std::move(x));
    }
    const detail::DracoEncoded enc = detail::encode_draco(indices, nv, da, o_.draco_speed, d_.name);
    NewView v;
    v.data = enc.bytes;
    const size_t view = add_view(std::move(v));
    json ids = json::object();
    for (size_t i = 0; i < order.size(); ++i) {
      json acc = accessors()[order[i]];
      for (const char* k : {"bufferView", "byteOffset", "sparse", "normalized", "min", "max"}) acc.erase(k);
      acc["componentType"] = 5126;
      acc["count"] = enc.points;
      if (i == 0) {
        acc["min"] = enc.lo;
        acc["max"] = enc.hi;
      }
      new_accessors_[order[i]] = acc;
      ids[semantic[order[i]]] = enc.ids[i];
    }
    json acc = accessors()[index_accessor];
    for (const char* k : {"bufferView", "byteOffset", "sparse", "min", "max"}) acc.erase(k);
    acc["componentType"] = enc.points <= 65535 ? 5123 : 5125;
    acc["count"] = enc.faces * 3;
    new_accessors_[index_accessor] = acc;
    j_["meshes"][p.mesh]["primitives"][p.index]["extensions"]["KHR_draco_mesh_compression"] = {{"bufferView", view}, {"attributes", ids}};
    draco_prims_.push_back(p);
    draco_used_ = true;
    return true;
  }

  // Can TEXCOORD_n of accessor `a` take a texture transform? Only when every material of the
  // group's primitives is used by these primitives alone, through this accessor, untransformed.
  bool uv_transform_allowed(size_t a, const std::string& sem, const std::vector<Prim>& ps) {
    json& meshes = j_["meshes"];
    std::set<size_t> mats;
    for (const Prim& p : ps) {
      const json& pj = meshes[p.mesh]["primitives"][p.index];
      if (pj["attributes"].value(sem, size_t(-1)) != a) continue;
      if (!pj.contains("material")) continue;
      mats.insert(pj["material"].get<size_t>());
    }
    std::set<std::pair<size_t, size_t>> ours;
    for (const Prim& p : ps) ours.insert({p.mesh, p.index});
    for (size_t mi = 0; mi < meshes.size(); ++mi)
      for (size_t pi = 0; pi < meshes[mi]["primitives"].size(); ++pi) {
        const json& pj = meshes[mi]["primitives"][pi];
        if (!pj.contains("material") || !mats.count(pj["material"].get<size_t>())) continue;
        if (!ours.count({mi, pi}) || pj["attributes"].value(sem, size_t(-1)) != a) return false;
      }
    const int tc = std::stoi(sem.substr(9));
    bool ok = true;
    for (size_t m : mats) {
      if (m >= j_["materials"].size()) return false;
      detail::for_each_texture_info(j_["materials"][m], [&](const std::string&, json& info) {
        if (info.value("texCoord", 0) == tc && info.contains("extensions") && info["extensions"].contains("KHR_texture_transform")) ok = false;
      });
    }
    if (ok) uv_materials_ = mats;
    return ok;
  }
  std::set<size_t> uv_materials_;

  void encode_attribute(size_t a, const std::string& sem, const std::vector<Prim>& ps, size_t nv, size_t new_nv,
                        const std::vector<uint32_t>& remap, const PositionGrid* grid) {
    const detail::Accessor L = detail::accessor_layout(d_, a);
    json acc = accessors()[a];
    acc.erase("byteOffset");
    acc.erase("min");
    acc.erase("max");
    acc.erase("sparse");
    std::vector<uint8_t> raw;
    size_t stride = 0;
    const bool is_float = L.component_type == 5126;
    const bool q = o_.quantize && is_float;
    auto put = [&](size_t st) { stride = st; raw.assign(nv * st, 0); };
    if (sem == "POSITION" && grid && is_float && L.components == 3) {
      const std::vector<float> f = detail::read_floats(d_, a);
      put(8);
      uint16_t lo[3] = {65535, 65535, 65535}, hi[3] = {0, 0, 0};
      for (size_t v = 0; v < nv; ++v)
        for (int k = 0; k < 3; ++k) {
          const long qv = std::lround((f[v * 3 + size_t(k)] - grid->origin[k]) / grid->step);
          const uint16_t s = uint16_t(std::clamp(qv, 0L, long((1 << o_.position_bits) - 1)));
          std::memcpy(raw.data() + v * 8 + size_t(k) * 2, &s, 2);
          if (remap[v] != ~0u) { lo[k] = std::min(lo[k], s); hi[k] = std::max(hi[k], s); }
        }
      acc["componentType"] = 5123;
      acc.erase("normalized");
      acc["min"] = {lo[0], lo[1], lo[2]};
      acc["max"] = {hi[0], hi[1], hi[2]};
      quantized_ = true;
    } else if (q && (sem == "NORMAL" || sem == "TANGENT") && L.components == (sem == "NORMAL" ? 3 : 4)) {
      const std::vector<float> f = detail::read_floats(d_, a);
      put(4);
      const int nc = L.components;
      const float scale = float((1 << (o_.normal_bits - 1)) - 1);
      for (size_t v = 0; v < nv; ++v) {
        float x = f[v * size_t(nc)], y = f[v * size_t(nc) + 1], z = f[v * size_t(nc) + 2];
        const float len = std::sqrt(x * x + y * y + z * z);
        if (len > 0) { x /= len; y /= len; z /= len; }
        const float c[4] = {x, y, z, nc == 4 ? (f[v * 4 + 3] < 0 ? -1.f : 1.f) : 0.f};
        for (int k = 0; k < nc; ++k) {
          // normal_bits of precision, stored on the int8 scale
          const float qv = std::round(c[k] * scale) / scale * 127.f;
          raw[v * 4 + size_t(k)] = uint8_t(int8_t(std::clamp(std::lround(qv), -127L, 127L)));
        }
      }
      acc["componentType"] = 5120;
      acc["normalized"] = true;
      quantized_ = true;
    } else if (q && sem.rfind("TEXCOORD_", 0) == 0 && L.components == 2) {
      const std::vector<float> f = detail::read_floats(d_, a);
      float lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
      bool finite = true;
      for (size_t i = 0; i < f.size(); ++i) {
        if (!std::isfinite(f[i])) finite = false;
        lo[i % 2] = std::min(lo[i % 2], f[i]);
        hi[i % 2] = std::max(hi[i % 2], f[i]);
      }
      const bool unit = finite && lo[0] >= 0 && lo[1] >= 0 && hi[0] <= 1 && hi[1] <= 1;
      const bool transform = finite && !unit && uv_transform_allowed(a, sem, ps);
      if (unit || transform) {
        float off[2] = {0, 0}, sc[2] = {1, 1};
        if (transform)
          for (int k = 0; k < 2; ++k) {
            off[k] = lo[k];
            sc[k] = hi[k] > lo[k] ? hi[k] - lo[k] : 1.f;
          }
        put(4);
        for (size_t v = 0; v < nv; ++v)
          for (int k = 0; k < 2; ++k) {
            const float t = (f[v * 2 + size_t(k)] - off[k]) / sc[k];
            const uint16_t s = uint16_t(std::lround(std::clamp(t, 0.f, 1.f) * 65535.f));
            std::memcpy(raw.data() + v * 4 + size_t(k) * 2, &s, 2);
          }
        acc["componentType"] = 5123;
        acc["normalized"] = true;
        quantized_ = true;
        if (transform) {
          const int tc = std::stoi(sem.substr(9));
          for (size_t m : uv_materials_)
            detail::for_each_texture_info(j_["materials"][m], [&](const std::string&, json& info) {
              if (info.value("texCoord", 0) != tc) return;
              info["extensions"]["KHR_texture_transform"] = {{"offset", {off[0], off[1]}}, {"scale", {sc[0], sc[1]}}};
            });
          transform_used_ = true;
        }
      }
    } else if (q && sem.rfind("COLOR_", 0) == 0 && (L.components == 3 || L.components == 4)) {
      const std::vector<float> f = detail::read_floats(d_, a);
      put(8);
      for (size_t v = 0; v < nv; ++v)
        for (int k = 0; k < L.components; ++k) {
          const uint16_t s = uint16_t(std::lround(std::clamp(f[v * size_t(L.components) + size_t(k)], 0.f, 1.f) * 65535.f));
          std::memcpy(raw.data() + v * 8 + size_t(k) * 2, &s, 2);
        }
      acc["componentType"] = 5123;
      acc["normalized"] = true;
      quantized_ = true;
    }
    if (raw.empty()) {  // copied as it is, at a stride rounded up to 4
      stride = (L.element_size + 3) / 4 * 4;
      raw = detail::read_elements(d_, a, stride);
      if (sem == "POSITION") {  // POSITION needs exact min/max
        const std::vector<float> f = detail::read_floats(d_, a);
        std::vector<float> lo(size_t(L.components), INFINITY), hi(size_t(L.components), -INFINITY);
        for (size_t v = 0; v < nv; ++v)
          if (remap[v] != ~0u)
            for (size_t k = 0; k < size_t(L.components); ++k) {
              lo[k] = std::min(lo[k], f[v * size_t(L.components) + k]);
              hi[k] = std::max(hi[k], f[v * size_t(L.components) + k]);
            }
        acc["min"] = lo;
        acc["max"] = hi;
      }
    }
    std::vector<uint8_t> out(new_nv * stride);
    meshopt_remapVertexBuffer(out.data(), raw.data(), nv, stride, remap.data());
    acc["count"] = new_nv;
    acc["bufferView"] = stream_view(std::move(out), new_nv, stride, false);
    new_accessors_[a] = acc;
  }

  // --- textures ---
  void textures() {
    json& images = j_["images"];
    if (!images.is_array()) { j_.erase("images"); return; }
    std::vector<Role> role(images.size(), Role::unused);
    json& textures = j_["textures"];
    std::vector<std::vector<size_t>> texture_images(textures.is_array() ? textures.size() : 0);
    for (size_t t = 0; t < texture_images.size(); ++t) {
      if (textures[t].contains("source") && textures[t]["source"].is_number_unsigned()) texture_images[t].push_back(textures[t]["source"].get<size_t>());
      if (textures[t].contains("extensions") && textures[t]["extensions"].contains("EXT_texture_webp"))
        texture_images[t].push_back(textures[t]["extensions"]["EXT_texture_webp"].value("source", size_t(-1)));
    }
    for (json& mat : j_["materials"].is_array() ? j_["materials"] : (j_["materials"] = json::array())) {
      const bool alpha = mat.value("alphaMode", std::string("OPAQUE")) != "OPAQUE";
      detail::for_each_texture_info(mat, [&](const std::string& key, json& info) {
        const size_t t = info["index"].get<size_t>();
        if (t >= texture_images.size()) return;
        Role r = Role::data;
        if (key == "normalTexture" || key.find("ormal") != std::string::npos) r = Role::normal;
        else if (key == "baseColorTexture" || key == "diffuseTexture") r = alpha ? Role::color_alpha : Role::color;
        else if (key.find("olor") != std::string::npos || key == "emissiveTexture" || key == "specularGlossinessTexture") r = Role::color;
        for (size_t i : texture_images[t])
          if (i < role.size()) role[i] = std::max(role[i], r);
      });
    }
    if (j_["materials"].empty()) j_.erase("materials");
    image_bytes_.resize(images.size());
    std::vector<bool> now_webp(images.size(), false);
    std::vector<std::optional<size_t>> fallback(images.size());
    for (size_t i = 0; i < images.size(); ++i) {
      std::vector<uint8_t> bytes = uri_or_view_image(d_, images[i], i, dir_);
      const std::string name = images[i].value("name", images[i].value("uri", std::string("image ") + std::to_string(i)));
      PartSize part;
      part.part = "image " + std::to_string(i) + (images[i].contains("name") ? " (" + name + ")" : std::string());
      part.kind = "image";
      part.role = role_name(role[i]);
      part.bytes_before = bytes.size();
      part.mime_before = sniff_mime(bytes);
      std::string mime = part.mime_before.empty() ? images[i].value("mimeType", std::string()) : part.mime_before;
      part.mime_after = mime;
      std::optional<Image> img;
      try {
        if (mime == "image/webp" || mime == "image/png" || mime == "image/jpeg") img = io::decode_image(bytes, name);
      } catch (const Error& e) {
        r_.warnings.push_back(d_.name + ": " + name + " cannot be decoded (" + e.message() + "); kept as it is");
      }
      if (img) { part.width_before = part.width_after = img->width; part.height_before = part.height_after = img->height; }
      const bool convertible = img && role[i] != Role::unused &&
                               (img->type == PixelType::u8 || (img->type == PixelType::u16 && role[i] != Role::normal));
      if (convertible) {
        if (img->type == PixelType::u16) img = to_u8(*img);
        if (role[i] == Role::color && (img->channels == 4 || img->channels == 2)) img = drop_alpha(*img);
        const auto need = image_need_.find(i);
        const int k = texture_halvings(img->width, img->height, need == image_need_.end() ? 0.0 : need->second, o_.max_texture_size);
        const bool resized = k > 0;
        if (resized) img = downsize(*img, std::max(1, img->width >> k), std::max(1, img->height >> k), role[i] == Role::color || role[i] == Role::color_alpha);
        TextureFormat fmt = o_.texture_format;
        if (fmt == TextureFormat::keep) fmt = mime == "image/jpeg" ? TextureFormat::jpeg : mime == "image/webp" ? TextureFormat::webp : TextureFormat::png;
        const bool lossless_role = role[i] == Role::normal;
        std::vector<uint8_t> enc;
        std::string enc_mime;
        if (fmt == TextureFormat::webp) {
          const bool lossless = lossless_role && o_.normal_quality == 0;
          enc = io::encode_webp(*img, lossless_role && !lossless ? o_.normal_quality : o_.texture_quality, lossless);
          enc_mime = "image/webp";
        } else if (fmt == TextureFormat::jpeg && !lossless_role && role[i] != Role::color_alpha) {
          enc = io::encode_jpeg(*img, o_.texture_quality);
          enc_mime = "image/jpeg";
        } else {
          enc = io::encode_image(*img, "png");
          enc_mime = "image/png";
        }
        if (resized || enc.size() < bytes.size()) {
          if (enc_mime == "image/webp" && o_.webp_fallback) {
            std::vector<uint8_t> fb = (lossless_role || role[i] == Role::color_alpha) ? io::encode_image(*img, "png") : io::encode_jpeg(*img, o_.texture_quality);
            json fj = {{"mimeType", lossless_role || role[i] == Role::color_alpha ? "image/png" : "image/jpeg"}};
            if (images[i].contains("name")) fj["name"] = images[i]["name"].get<std::string>() + " (fallback)";
            fallback[i] = images.size() + extra_images_.size();
            extra_images_.push_back({fallback[i].value(), fj});
            image_bytes_.push_back(std::move(fb));
            PartSize fp;
            fp.part = "image " + std::to_string(*fallback[i]) + " (fallback of image " + std::to_string(i) + ")";
            fp.kind = "image";
            fp.role = part.role;
            fp.bytes_after = image_bytes_.back().size();
            fp.mime_after = fj["mimeType"];
            fp.width_after = img->width;
            fp.height_after = img->height;
            fallback_parts_.push_back(fp);
          }
          bytes = std::move(enc);
          mime = enc_mime;
          part.width_after = img->width;
          part.height_after = img->height;
        }
      }
      part.bytes_after = bytes.size();
      part.mime_after = mime;
      now_webp[i] = mime == "image/webp";
      images[i].erase("uri");
      images[i].erase("bufferView");
      if (!mime.empty()) images[i]["mimeType"] = mime;
      image_bytes_[i] = std::move(bytes);
      r_.parts.push_back(part);
    }
    for (PartSize& p : fallback_parts_) r_.parts.push_back(p);
    for (auto& [idx, fj] : extra_images_) images.push_back(fj);
    // Textures whose image is WebP now: EXT_texture_webp source (+ the fallback as core source).
    bool webp_required = false, webp_used = false;
    for (size_t t = 0; t < texture_images.size(); ++t) {
      json& tex = textures[t];
      if (!tex.contains("source") || !tex["source"].is_number_unsigned()) continue;
      const size_t i = tex["source"].get<size_t>();
      if (i >= now_webp.size() || !now_webp[i]) continue;
      tex["extensions"]["EXT_texture_webp"] = {{"source", i}};
      webp_used = true;
      if (fallback[i]) tex["source"] = *fallback[i];
      else { tex.erase("source"); webp_required = true; }
    }
    if (webp_used) add_unique(j_, "extensionsUsed", "EXT_texture_webp");
    if (webp_required) add_unique(j_, "extensionsRequired", "EXT_texture_webp");
  }
  std::vector<PartSize> fallback_parts_;

  static Image to_u8(const Image& s) {
    Image o = make_image(s.width, s.height, s.channels, PixelType::u8, s.color_space);
    const size_t n = size_t(s.width) * size_t(s.height) * size_t(s.channels);
    const uint16_t* p = reinterpret_cast<const uint16_t*>(s.data.data());
    for (size_t i = 0; i < n; ++i) o.data[i] = uint8_t((uint32_t(p[i]) * 255u + 32767u) / 65535u);
    return o;
  }
  static Image drop_alpha(const Image& s) {
    const int ch = s.channels == 4 ? 3 : 1;
    Image o = make_image(s.width, s.height, ch, PixelType::u8, s.color_space);
    for (size_t p = 0; p < size_t(s.width) * size_t(s.height); ++p)
      for (int c = 0; c < ch; ++c) o.data[p * size_t(ch) + size_t(c)] = s.data[p * size_t(s.channels) + size_t(c)];
    return o;
  }

  // --- the output: old views still referenced, new views, images; one BIN buffer ---
  std::vector<uint8_t> assemble() {
    json old_views = j_.value("bufferViews", json::array());
    std::vector<bool> known_before(old_views.size(), false), needed(old_views.size(), false);
    const json& acc = j_.value("accessors", json::array());
    auto mark = [&](std::vector<bool>& m, const json& v) {
      if (v.is_number_unsigned() && v.get<size_t>() < m.size()) m[v.get<size_t>()] = true;
    };
    auto mark_accessor = [&](std::vector<bool>& m, const json& a) {
      if (a.contains("bufferView")) mark(m, a["bufferView"]);
      if (a.contains("sparse")) {
        mark(m, a["sparse"]["indices"].value("bufferView", json()));
        mark(m, a["sparse"]["values"].value("bufferView", json()));
      }
    };
    for (size_t a = 0; a < acc.size(); ++a) {
      mark_accessor(known_before, acc[a]);
      if (!new_accessors_.count(a)) mark_accessor(needed, acc[a]);
    }
    const json& images = j_.value("images", json::array());
    (void)images;
    // Image views were known references (all images are rewritten as new views).
    for (size_t v = 0; v < old_views.size(); ++v)
      if (old_image_views_.count(v)) known_before[v] = true;
    std::vector<uint8_t> bin;
    size_t fallback_size = 0;
    json views = json::array();
    std::vector<long> old_to_new(old_views.size(), -1);
    auto align = [&](size_t a) { while (bin.size() % a) bin.push_back(0); };
    for (size_t v = 0; v < old_views.size(); ++v) {
      if (known_before[v] && !needed[v]) continue;  // superseded
      const std::span<const uint8_t> b = detail::view_bytes(d_, v);
      align(4);
      json x = old_views[v];
      x["buffer"] = 0;
      x["byteOffset"] = bin.size();
      bin.insert(bin.end(), b.begin(), b.end());
      old_to_new[v] = long(views.size());
      views.push_back(x);
    }
    const size_t first_new = views.size();
    for (const NewView& nv : new_views_) {
      align(4);
      json x;
      if (nv.meshopt) {
        while (fallback_size % 4) ++fallback_size;
        x = {{"buffer", 1}, {"byteOffset", fallback_size}, {"byteLength", nv.raw_length}};
        json ext = {{"buffer", 0}, {"byteOffset", bin.size()}, {"byteLength", nv.data.size()}, {"byteStride", nv.stride},
                    {"count", nv.count}, {"mode", nv.mode}};
        x["extensions"]["EXT_meshopt_compression"] = ext;
        fallback_size += nv.raw_length;
      } else {
        x = {{"buffer", 0}, {"byteOffset", bin.size()}, {"byteLength", nv.data.size()}};
      }
      if (nv.target == 34962) x["byteStride"] = nv.stride;
      if (nv.target) x["target"] = nv.target;
      bin.insert(bin.end(), nv.data.begin(), nv.data.end());
      views.push_back(x);
    }
    // Accessors: replacements point at new views, the rest at their old views' new index.
    json& accs = j_["accessors"];
    auto remap_view = [&](json& holder) {
      if (!holder.contains("bufferView")) return;
      const size_t v = holder["bufferView"].get<size_t>();
      if (v < old_to_new.size() && old_to_new[v] >= 0) holder["bufferView"] = old_to_new[v];
    };
    for (size_t a = 0; a < accs.size(); ++a) {
      if (auto it = new_accessors_.find(a); it != new_accessors_.end()) {
        accs[a] = it->second;
        if (it->second.contains("bufferView")) accs[a]["bufferView"] = first_new + it->second["bufferView"].get<size_t>();
        continue;
      }
      remap_view(accs[a]);
      if (accs[a].contains("sparse")) {
        remap_view(accs[a]["sparse"]["indices"]);
        remap_view(accs[a]["sparse"]["values"]);
      }
    }
    if (accs.empty()) j_.erase("accessors");
    for (const Prim& p : draco_prims_) {
      json& ext = j_["meshes"][p.mesh]["primitives"][p.index]["extensions"]["KHR_draco_mesh_compression"];
      ext["bufferView"] = first_new + ext["bufferView"].get<size_t>();
    }
    // Images: one view each.
    if (j_.contains("images"))
      for (size_t i = 0; i < j_["images"].size(); ++i) {
        align(4);
        j_["images"][i]["bufferView"] = views.size();
        views.push_back({{"buffer", 0}, {"byteOffset", bin.size()}, {"byteLength", image_bytes_[i].size()}});
        bin.insert(bin.end(), image_bytes_[i].begin(), image_bytes_[i].end());
      }
    align(4);
    if (views.empty()) j_.erase("bufferViews");
    else j_["bufferViews"] = views;
    json buffers = json::array();
    if (!bin.empty()) buffers.push_back({{"byteLength", bin.size()}});
    if (fallback_size > 0) {
      if (bin.empty()) buffers.push_back({{"byteLength", 0}});
      buffers.push_back({{"byteLength", fallback_size}, {"extensions", {{"EXT_meshopt_compression", {{"fallback", true}}}}}});
    }
    if (buffers.empty()) j_.erase("buffers");
    else j_["buffers"] = buffers;
    if (quantized_) {
      add_unique(j_, "extensionsUsed", "KHR_mesh_quantization");
      add_unique(j_, "extensionsRequired", "KHR_mesh_quantization");
    }
    if (meshopt_used_) {
      add_unique(j_, "extensionsUsed", "EXT_meshopt_compression");
      add_unique(j_, "extensionsRequired", "EXT_meshopt_compression");
    }
    if (draco_used_) {
      add_unique(j_, "extensionsUsed", "KHR_draco_mesh_compression");
      add_unique(j_, "extensionsRequired", "KHR_draco_mesh_compression");
    }
    if (transform_used_) {
      add_unique(j_, "extensionsUsed", "KHR_texture_transform");
      add_unique(j_, "extensionsRequired", "KHR_texture_transform");
    }
    std::string text;
    try {
      text = j_.dump(-1, ' ', false, json::error_handler_t::replace);
    } catch (const json::exception& e) {
      throw Error(d_.name, std::string("cannot write the optimized JSON: ") + e.what());
    }
    json_after_ = (text.size() + 3) / 4 * 4;
    return detail::glb_container(text, bin);
  }

 public:
  std::set<size_t> old_image_views_;
};

}  // namespace

static std::vector<uint8_t> optimize_gltf_impl(std::span<const uint8_t> bytes, bool binary, const std::string& name, const std::string& dir,
                                               const OptimizeOptions& o, OptimizeReport* report) {
  if (o.position_bits < 1 || o.position_bits > 16) throw Error("--position-bits must be in 1..16");
  if (o.normal_bits < 2 || o.normal_bits > 8) throw Error("--normal-bits must be in 2..8");
  if (o.texture_quality < 1 || o.texture_quality > 100) throw Error("--texture-quality must be in 1..100");
  if (o.normal_quality < 0 || o.normal_quality > 100) throw Error("--normal-quality must be in 0..100 (0 = lossless)");
  if (o.max_texture_size < 0) throw Error("--max-texture-size must be >= 0");
  if (!(o.lod_ratio > 0 && o.lod_ratio <= 1)) throw Error("a LOD's triangle ratio must be in (0, 1]");
  detail::Document d = detail::load_document(bytes, binary, name, dir);
  OptimizeReport local;
  OptimizeReport& r = report ? *report : local;
  r = OptimizeReport{};
  Optimizer opt(d, o, r, dir);
  for (const json& im : d.j.value("images", json::array()))
    if (im.is_object() && im.contains("bufferView") && im["bufferView"].is_number_unsigned()) opt.old_image_views_.insert(im["bufferView"].get<size_t>());
  std::vector<uint8_t> out = opt.run();
  r.bytes_before = bytes.size();
  return out;
}

// A glTF whose JSON has the wrong types where the transform reads it (a string for a number, an
// object for an array) is malformed input: one line naming the file, never a library exception.
std::vector<uint8_t> optimize_gltf(std::span<const uint8_t> bytes, bool binary, const std::string& name, const std::string& dir,
                                   const OptimizeOptions& o, OptimizeReport* report) {
  try {
    return optimize_gltf_impl(bytes, binary, name, dir, o, report);
  } catch (const json::exception& e) {
    throw Error(name, std::string("malformed glTF JSON: ") + e.what());
  }
}

}  // namespace texforge::optimize
