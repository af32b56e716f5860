#include "io/landmarks.hpp"

#include <cmath>
#include <nlohmann/json.hpp>

#include "core/error.hpp"
#include "core/file.hpp"

namespace texforge::io {

std::vector<LandmarkEntry> parse_landmarks(std::string_view text, const std::string& name) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text.begin(), text.end());
  } catch (const nlohmann::json::exception& e) {
    throw Error(name, std::string("not valid JSON: ") + e.what());
  }
  if (!j.is_object() || !j.contains("landmarks") || !j["landmarks"].is_array())
    throw Error(name, "expected an object with a \"landmarks\" array");
  double shift = 0;
  if (j.contains("pixel_centers")) {
    const auto& pc = j["pixel_centers"];
    if (pc == "integer") shift = 0.5;
    else if (pc != "half") throw Error(name, "pixel_centers must be \"half\" or \"integer\"");
  }
  std::vector<LandmarkEntry> out;
  size_t i = 0;
  for (const auto& l : j["landmarks"]) {
    const std::string where = "landmarks[" + std::to_string(i++) + "]";
    auto number = [&](const nlohmann::json& v, const char* what) {
      if (!v.is_number()) throw Error(name, where + ": " + what + " must be numbers");
      const double d = v.get<double>();
      if (!std::isfinite(d)) throw Error(name, where + ": " + what + " must be finite");
      return d;
    };
    if (!l.is_object() || !l.contains("pixel") || !l["pixel"].is_array() || l["pixel"].size() != 2)
      throw Error(name, where + ": needs \"pixel\": [x, y]");
    LandmarkEntry e;
    e.pixel = {number(l["pixel"][0], "pixel") + shift, number(l["pixel"][1], "pixel") + shift};
    if (l.contains("vertex")) {
      if (!l["vertex"].is_number_integer() || l["vertex"].get<int64_t>() < 0)
        throw Error(name, where + ": vertex must be a non-negative integer");
      e.vertex = l["vertex"].get<int64_t>();
    } else if (l.contains("point") && l["point"].is_array() && l["point"].size() == 3) {
      e.point = {number(l["point"][0], "point"), number(l["point"][1], "point"), number(l["point"][2], "point")};
    } else {
      throw Error(name, where + ": needs \"vertex\": N or \"point\": [x, y, z]");
    }
    out.push_back(e);
  }
  return out;
}

std::vector<LandmarkEntry> read_landmarks(const std::string& path) {
  const std::vector<char> bytes = read_file(path);
  return parse_landmarks(std::string_view(bytes.data(), bytes.size()), path);
}

}  // namespace texforge::io
