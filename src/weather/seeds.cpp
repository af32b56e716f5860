// read_degree_seeds: the user's marks of the most and least weathered pixels (X'1, X'0), from a
// JSON file {"weathered": [[x, y], ...], "clean": [[x, y], ...]} (strict: exactly those two keys,
// each an array of [integer x, integer y] pairs) or from a scribble image drawn over the photo
// (red = weathered, green = clean, anything else ignored). Both readers reject a file without
// seeds of each class; whether a seed lies inside the photo is checked by weathering_degree_map,
// which knows the photo's size.
#include <nlohmann/json.hpp>

#include <cstdint>
#include <limits>
#include <string>

#include "core/error.hpp"
#include "core/file.hpp"
#include "io/io.hpp"
#include "weather/weather.hpp"

namespace texforge {
namespace {

std::vector<Pixel> json_pixels(const nlohmann::json& doc, const char* key, const std::string& path) {
  const auto it = doc.find(key);
  if (it == doc.end()) throw Error(path, std::string("missing key \"") + key + "\"");
  if (!it->is_array()) throw Error(path, std::string("\"") + key + "\" must be an array of [x, y] pairs");
  std::vector<Pixel> out;
  out.reserve(it->size());
  for (size_t i = 0; i < it->size(); ++i) {
    const nlohmann::json& p = (*it)[i];
    const std::string where = std::string(key) + "[" + std::to_string(i) + "]";
    if (!p.is_array() || p.size() != 2) throw Error(path, where + " must be an [x, y] pair");
    for (const nlohmann::json& c : p)
      if (!c.is_number_integer() || c.get<int64_t>() < 0 || c.get<int64_t>() > std::numeric_limits<int>::max())
        throw Error(path, where + " must hold two non-negative integers");
    out.push_back({int(p[0].get<int64_t>()), int(p[1].get<int64_t>())});
  }
  return out;
}

DegreeSeeds seeds_from_json(const std::string& path) {
  const std::vector<char> bytes = read_file(path);
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(bytes.begin(), bytes.end());
  } catch (const nlohmann::json::parse_error& e) {
    throw Error::at_byte(path, e.byte, "not valid JSON");
  }
  if (!doc.is_object()) throw Error(path, "expected an object {\"weathered\": [...], \"clean\": [...]}");
  for (const auto& [key, value] : doc.items())
    if (key != "weathered" && key != "clean") throw Error(path, "unknown key \"" + key + "\" (expected \"weathered\" and \"clean\")");
  DegreeSeeds seeds;
  seeds.weathered = json_pixels(doc, "weathered", path);
  seeds.clean = json_pixels(doc, "clean", path);
  return seeds;
}

// Red: r high, g and b low; green: g high, r and b low (8-bit scale; u16 and f32 are scaled down).
// Transparent pixels (alpha < 128) are ignored.
DegreeSeeds seeds_from_scribble(const std::string& path) {
  const Image image = io::read_image(path);
  if (image.channels < 3) throw Error(path, "a seed scribble must be an RGB(A) image (red = weathered, green = clean)");
  DegreeSeeds seeds;
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) {
      float v[4] = {0, 0, 0, 255};
      for (int c = 0; c < image.channels; ++c) {
        const size_t i = size_t(x) * image.channels + c;
        if (image.type == PixelType::u8) v[c] = image.row<uint8_t>(y)[i];
        else if (image.type == PixelType::u16) v[c] = image.row<uint16_t>(y)[i] / 257.f;
        else v[c] = image.row<float>(y)[i] * 255.f;
      }
      if (v[3] < 128) continue;
      if (v[0] >= 128 && v[1] < 64 && v[2] < 64) seeds.weathered.push_back({x, y});
      else if (v[1] >= 128 && v[0] < 64 && v[2] < 64) seeds.clean.push_back({x, y});
    }
  return seeds;
}

}  // namespace

DegreeSeeds read_degree_seeds(const std::string& path) {
  DegreeSeeds seeds = extension_of(path) == "json" ? seeds_from_json(path) : seeds_from_scribble(path);
  if (seeds.weathered.empty()) throw Error(path, "no weathered seeds (JSON \"weathered\" / red scribble pixels)");
  if (seeds.clean.empty()) throw Error(path, "no clean seeds (JSON \"clean\" / green scribble pixels)");
  return seeds;
}

}  // namespace texforge
