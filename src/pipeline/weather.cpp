// weather_sample and weather_asset (pipeline.hpp): one photo -> a weathered-material sample; a
// mesh + degrees + sample -> a weathered asset.
#include <string>

#include "core/error.hpp"
#include "core/tangents.hpp"
#include "io/io.hpp"
#include "pipeline/pipeline.hpp"
#include "pipeline/timer.hpp"

namespace texforge {

using pipeline_impl::Timer;

WeatherSampleResult weather_sample(const Image& photo, const DegreeSeeds* seeds, const WeatherSampleOptions& options,
                                   const ProgressCallback& progress) {
  WeatherSampleResult r;
  Timer timer{r.times};
  report(progress, "intrinsic", 0);
  r.intrinsic = decompose_intrinsic(photo, options.intrinsic);
  timer.lap("intrinsic");
  report(progress, "shape from shading", 0);
  r.shape = shape_from_shading(r.intrinsic.shading, options.sfs);
  timer.lap("shape_from_shading");
  if (seeds) {
    report(progress, "degree map", 0);
    r.degree = weathering_degree_map(r.intrinsic.albedo, *seeds, options.degree);
    timer.lap("degree");
  }
  report(progress, "degree map", 1);
  return r;
}

WeatherAssetResult weather_asset(const Mesh& mesh, const std::vector<float>& degrees, const WeatherSample& sample,
                                 const WeatherAssetOptions& options, const ProgressCallback& progress) {
  if (mesh.triangles.empty()) throw Error("weather: the mesh has no faces");
  if (degrees.size() != mesh.positions.size())
    throw Error("weather: " + std::to_string(degrees.size()) + " degrees for " + std::to_string(mesh.positions.size()) + " vertices");
  WeatherAssetResult r;
  Timer timer{r.times};
  Mesh m;
  m.positions = mesh.positions;
  m.triangles = mesh.triangles;
  m.normal = mesh.normal;
  if (options.keep_uv) {
    if (mesh.uv.empty()) throw Error("weather: the mesh has no UVs to keep (leave the atlas to texforge)");
    m.uv = mesh.uv;
  } else {
    UnwrapOptions uo = options.unwrap;
    uo.pack.resolution = uint32_t(options.synthesis.texture_size);
    r.charts = unwrap(m, uo, progress).charts;
    timer.lap("unwrap");
  }
  if (m.normal.empty()) compute_normals(m);
  compute_tangents(m);
  timer.lap("tangents");
  r.maps = synthesize_weathered(m, degrees, sample, options.synthesis, progress);
  timer.lap("synthesize");

  auto png = [](const Image& image, const std::string& uri) {
    Texture t;
    t.uri = uri;
    t.mime_type = "image/png";
    t.data = io::encode_image(image, ".png");
    return t;
  };
  m.textures = {png(r.maps.base_color, "base_color.png"), png(r.maps.normal, "normal.png")};
  Material mat;
  mat.name = "weathered";
  mat.base_color_texture = 0;
  mat.normal_texture = 1;
  m.materials = {mat};
  m.segments = {{"weathered", 0}};
  m.face_segment.assign(m.triangles.size(), 0);
  m.face_chart.clear();  // the atlas is in the UVs; formats like glTF have no place for chart ids
  timer.lap("encode");
  r.mesh = std::move(m);
  return r;
}

}  // namespace texforge
