// glTF documents in memory: the GLB container, buffers (GLB chunk, data URI or file), accessors.
#include "optimize/document.hpp"

#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>

#include "core/base64.hpp"
#include "core/error.hpp"
#include "core/file.hpp"

namespace texforge::optimize::detail {

namespace {

uint32_t le32(const uint8_t* p) { return uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24; }

std::string percent_decode(const std::string& s) {
  std::string o;
  for (size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '%' && i + 2 < s.size() && std::isxdigit(uint8_t(s[i + 1])) && std::isxdigit(uint8_t(s[i + 2]))) {
      o += char(std::stoi(s.substr(i + 1, 2), nullptr, 16));
      i += 2;
    } else {
      o += s[i];
    }
  }
  return o;
}

}  // namespace

// A URI's bytes: data URI, or a file beside the document.
std::vector<uint8_t> uri_bytes(const std::string& uri, const std::string& name, const std::string& dir, const char* what) {
  if (uri.rfind("data:", 0) == 0) {
    const size_t comma = uri.find(',');
    if (comma == std::string::npos || uri.substr(0, comma).find(";base64") == std::string::npos)
      throw Error(name, std::string(what) + " data URI is not base64");
    std::vector<uint8_t> out;
    if (!decode_base64(std::string_view(uri).substr(comma + 1), out)) throw Error(name, std::string(what) + " data URI has invalid base64");
    return out;
  }
  if (dir.empty()) throw Error(name, std::string(what) + " refers to a file (" + uri + ") and no folder was given");
  const std::string path = (std::filesystem::path(dir) / percent_decode(uri)).string();
  const std::vector<char> f = read_file(path);
  return std::vector<uint8_t>(f.begin(), f.end());
}

Document load_document(std::span<const uint8_t> b, bool binary, const std::string& name, const std::string& dir) {
  Document d;
  d.name = name;
  std::string_view text;
  std::vector<uint8_t> bin;
  bool has_bin = false;
  if (binary) {
    if (b.size() < 20) throw Error(name, "file too short for a GLB");
    if (std::memcmp(b.data(), "glTF", 4) != 0) throw Error(name, "not a GLB file (bad magic)");
    if (le32(b.data() + 4) != 2) throw Error(name, "unsupported GLB version " + std::to_string(le32(b.data() + 4)));
    if (le32(b.data() + 8) != b.size()) throw Error(name, "GLB header length does not match the file size");
    size_t at = 12;
    int chunk = 0;
    while (at < b.size()) {
      if (b.size() - at < 8) throw Error(name, "truncated GLB chunk header at byte " + std::to_string(at));
      const uint32_t n = le32(b.data() + at), type = le32(b.data() + at + 4);
      if (n > b.size() - at - 8) throw Error(name, "GLB chunk at byte " + std::to_string(at) + " runs past the end of the file");
      if (chunk == 0) {
        if (type != 0x4E4F534Au) throw Error(name, "first GLB chunk is not JSON");
        text = std::string_view(reinterpret_cast<const char*>(b.data() + at + 8), n);
      } else if (chunk == 1 && type == 0x004E4942u) {
        bin.assign(b.data() + at + 8, b.data() + at + 8 + n);
        has_bin = true;
      }
      at += 8 + size_t(n);
      ++chunk;
    }
    if (chunk == 0) throw Error(name, "GLB file has no JSON chunk");
  } else {
    text = std::string_view(reinterpret_cast<const char*>(b.data()), b.size());
  }
  d.json_bytes = text.size();
  try {
    d.j = json::parse(text);
  } catch (const json::exception& e) {
    throw Error(name, std::string("invalid glTF JSON: ") + e.what());
  }
  if (!d.j.is_object()) throw Error(name, "glTF JSON is not an object");
  const json& asset = d.j.value("asset", json::object());
  if (!asset.is_object() || asset.value("version", std::string()) .rfind("2.", 0) != 0)
    throw Error(name, "not a glTF 2.0 document (asset.version)");
  for (const char* key : {"extensionsUsed", "extensionsRequired"}) {
    if (!d.j.contains(key) || !d.j[key].is_array()) continue;
    for (const json& e : d.j[key]) {
      if (!e.is_string()) continue;
      const std::string x = e.get<std::string>();
      if (x == "EXT_meshopt_compression" || x == "KHR_draco_mesh_compression" || x == "KHR_meshopt_compression")
        throw Error(name, "input is already compressed with " + x + "; give texforge optimize an uncompressed glTF");
    }
  }
  const json buffers = d.j.value("buffers", json::array());
  if (!buffers.is_array()) throw Error(name, "buffers is not an array");
  for (size_t i = 0; i < buffers.size(); ++i) {
    const json& buf = buffers[i];
    if (!buf.is_object()) throw Error(name, "buffers[" + std::to_string(i) + "] is not an object");
    const uint64_t length = buf.value("byteLength", uint64_t(0));
    std::vector<uint8_t> data;
    if (buf.contains("uri") && buf["uri"].is_string()) {
      data = uri_bytes(buf["uri"].get<std::string>(), name, dir, ("buffers[" + std::to_string(i) + "]").c_str());
    } else if (binary && i == 0 && has_bin) {
      data = bin;
    } else {
      throw Error(name, "buffers[" + std::to_string(i) + "] has no data");
    }
    if (data.size() < length)
      throw Error(name, "buffers[" + std::to_string(i) + "] holds " + std::to_string(data.size()) + " bytes, byteLength says " + std::to_string(length));
    d.buffers.push_back(std::move(data));
  }
  return d;
}

std::vector<uint8_t> glb_container(const std::string& json_text, const std::vector<uint8_t>& bin) {
  std::string text = json_text;
  while (text.size() % 4) text += ' ';
  std::vector<uint8_t> b = bin;
  while (b.size() % 4) b.push_back(0);
  const uint64_t total = 12 + 8 + text.size() + (b.empty() ? 0 : 8 + b.size());
  if (total > std::numeric_limits<uint32_t>::max()) throw Error("optimized GLB would exceed 4 GiB");
  std::vector<uint8_t> out;
  out.reserve(size_t(total));
  auto put32 = [&](uint32_t v) {
    for (int k = 0; k < 4; ++k) out.push_back(uint8_t(v >> (8 * k)));
  };
  out.insert(out.end(), {'g', 'l', 'T', 'F'});
  put32(2);
  put32(uint32_t(total));
  put32(uint32_t(text.size()));
  put32(0x4E4F534Au);
  out.insert(out.end(), text.begin(), text.end());
  if (!b.empty()) {
    put32(uint32_t(b.size()));
    put32(0x004E4942u);
    out.insert(out.end(), b.begin(), b.end());
  }
  return out;
}

std::span<const uint8_t> view_bytes(const Document& d, size_t v) {
  const json& views = d.j.value("bufferViews", json::array());
  if (v >= views.size() || !views[v].is_object()) throw Error(d.name, "bufferView " + std::to_string(v) + " does not exist");
  const json& bv = views[v];
  const size_t buf = bv.value("buffer", size_t(0)), off = bv.value("byteOffset", size_t(0)), len = bv.value("byteLength", size_t(0));
  if (buf >= d.buffers.size()) throw Error(d.name, "bufferViews[" + std::to_string(v) + "] names a missing buffer");
  if (off > d.buffers[buf].size() || len > d.buffers[buf].size() - off)
    throw Error(d.name, "bufferViews[" + std::to_string(v) + "] runs past the end of its buffer");
  return std::span<const uint8_t>(d.buffers[buf].data() + off, len);
}

size_t component_count(const std::string& t) {
  if (t == "SCALAR") return 1;
  if (t == "VEC2") return 2;
  if (t == "VEC3") return 3;
  if (t == "VEC4" || t == "MAT2") return 4;
  if (t == "MAT3") return 9;
  if (t == "MAT4") return 16;
  return 0;
}

size_t component_size(int c) {
  switch (c) {
    case 5120: case 5121: return 1;
    case 5122: case 5123: return 2;
    case 5125: case 5126: return 4;
    default: return 0;
  }
}

Accessor accessor_layout(const Document& d, size_t a) {
  const json& acc = d.j.value("accessors", json::array());
  const std::string where = "accessors[" + std::to_string(a) + "]";
  if (a >= acc.size() || !acc[a].is_object()) throw Error(d.name, where + " does not exist");
  const json& x = acc[a];
  if (x.contains("sparse")) throw Error(d.name, where + " is sparse");
  if (!x.contains("bufferView")) throw Error(d.name, where + " has no bufferView");
  Accessor r;
  r.view = x.value("bufferView", size_t(0));
  r.offset = x.value("byteOffset", size_t(0));
  r.count = x.value("count", size_t(0));
  r.component_type = x.value("componentType", 0);
  r.components = int(component_count(x.value("type", std::string())));
  r.normalized = x.value("normalized", false);
  const size_t cs = component_size(r.component_type);
  if (cs == 0 || r.components == 0) throw Error(d.name, where + " has an invalid componentType or type");
  if (r.components > 4) throw Error(d.name, where + " is a matrix");
  r.element_size = cs * size_t(r.components);
  const std::span<const uint8_t> bytes = view_bytes(d, r.view);  // checks that the view exists
  r.stride = d.j.at("bufferViews").at(r.view).value("byteStride", size_t(0));
  if (r.stride == 0) r.stride = r.element_size;
  if (r.count > 0 && (r.offset > bytes.size() || (r.count - 1) > (bytes.size() - r.offset) / r.stride ||
                      (r.count - 1) * r.stride + r.element_size > bytes.size() - r.offset))
    throw Error(d.name, where + " runs past the end of its bufferView");
  return r;
}

std::vector<float> read_floats(const Document& d, size_t a) {
  const Accessor L = accessor_layout(d, a);
  const std::span<const uint8_t> b = view_bytes(d, L.view);
  std::vector<float> out(L.count * size_t(L.components));
  for (size_t i = 0; i < L.count; ++i) {
    const uint8_t* e = b.data() + L.offset + i * L.stride;
    for (int k = 0; k < L.components; ++k) {
      float v = 0;
      switch (L.component_type) {
        case 5126: std::memcpy(&v, e + 4 * k, 4); break;
        case 5120: { int8_t s; std::memcpy(&s, e + k, 1); v = L.normalized ? std::max(float(s) / 127.f, -1.f) : float(s); break; }
        case 5121: { uint8_t s = e[k]; v = L.normalized ? float(s) / 255.f : float(s); break; }
        case 5122: { int16_t s; std::memcpy(&s, e + 2 * k, 2); v = L.normalized ? std::max(float(s) / 32767.f, -1.f) : float(s); break; }
        case 5123: { uint16_t s; std::memcpy(&s, e + 2 * k, 2); v = L.normalized ? float(s) / 65535.f : float(s); break; }
        case 5125: { uint32_t s; std::memcpy(&s, e + 4 * k, 4); v = float(s); break; }
      }
      out[i * size_t(L.components) + size_t(k)] = v;
    }
  }
  return out;
}

std::vector<uint8_t> read_elements(const Document& d, size_t a, size_t padded) {
  const Accessor L = accessor_layout(d, a);
  const std::span<const uint8_t> b = view_bytes(d, L.view);
  std::vector<uint8_t> out(L.count * padded, 0);
  for (size_t i = 0; i < L.count; ++i) std::memcpy(out.data() + i * padded, b.data() + L.offset + i * L.stride, L.element_size);
  return out;
}

std::vector<uint32_t> read_indices(const Document& d, size_t a) {
  const Accessor L = accessor_layout(d, a);
  if (L.components != 1 || (L.component_type != 5121 && L.component_type != 5123 && L.component_type != 5125))
    throw Error(d.name, "accessors[" + std::to_string(a) + "] is not an index accessor");
  const std::span<const uint8_t> b = view_bytes(d, L.view);
  std::vector<uint32_t> out(L.count);
  for (size_t i = 0; i < L.count; ++i) {
    const uint8_t* e = b.data() + L.offset + i * L.stride;
    if (L.component_type == 5121) out[i] = e[0];
    else if (L.component_type == 5123) out[i] = uint32_t(e[0]) | uint32_t(e[1]) << 8;
    else out[i] = le32(e);
  }
  return out;
}

void for_each_texture_info(json& m, const std::function<void(const std::string&, json&)>& f) {
  if (!m.is_object()) return;
  for (auto it = m.begin(); it != m.end(); ++it) {
    json& v = it.value();
    if (!v.is_object()) continue;
    const std::string& key = it.key();
    if (key.size() >= 7 && key.compare(key.size() - 7, 7, "Texture") == 0 && v.contains("index") && v["index"].is_number_unsigned())
      f(key, v);
    else
      for_each_texture_info(v, f);
  }
}

}  // namespace texforge::optimize::detail
