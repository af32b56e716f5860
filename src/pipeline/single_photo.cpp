// pipeline: single-photo texturing (landmarks -> camera -> texture), shared by `texforge texture
// --image --landmarks` and the browser mapping mode (`texforge map`).
#include <algorithm>
#include <cmath>

#include "core/error.hpp"
#include "core/tangents.hpp"
#include "io/io.hpp"
#include "pipeline/pipeline.hpp"

namespace texforge {

std::vector<Landmark> mesh_landmarks(const Mesh& mesh, const std::vector<io::LandmarkEntry>& entries,
                                     const std::string& name) {
  Mesh n;
  n.positions = mesh.positions;
  n.triangles = mesh.triangles;
  compute_normals(n);  // one normal per position
  std::vector<Landmark> out;
  out.reserve(entries.size());
  for (size_t i = 0; i < entries.size(); ++i) {
    const io::LandmarkEntry& e = entries[i];
    if (e.vertex >= 0 && uint64_t(e.vertex) >= mesh.positions.size())
      throw Error(name, "landmarks[" + std::to_string(i) + "]: vertex must be an index below " +
                            std::to_string(mesh.positions.size()));
    size_t v = size_t(std::max<int64_t>(e.vertex, 0));
    if (e.vertex < 0) {
      double best = INFINITY;
      for (size_t k = 0; k < mesh.positions.size(); ++k) {
        const Vec3d d = to_double(mesh.positions[k]) - e.point;
        if (dot(d, d) < best) best = dot(d, d), v = k;
      }
    }
    out.push_back({e.vertex >= 0 ? to_double(mesh.positions[v]) : e.point, e.pixel, to_double(n.normal.values[v])});
  }
  return out;
}

SinglePhotoResult texture_from_landmarks(Mesh mesh, const Image& photo, const Image& mask,
                                         const std::vector<Landmark>& landmarks, const SinglePhotoOptions& o,
                                         const SinglePhotoNames& names, const ProgressCallback& progress) {
  if (mesh.triangles.empty()) throw Error(names.mesh, "mesh has no triangles");
  if (photo.width < 8 || photo.height < 8)
    throw Error(names.photo, "the photo is " + std::to_string(photo.width) + "x" + std::to_string(photo.height) +
                          ": too small to texture from");
  SinglePhotoResult r;
  try {
    r.fit = fit_landmark_camera(landmarks, photo.width, photo.height, o.model);
  } catch (const Error& e) {
    throw Error(names.landmarks, e.what());
  }
  if (landmarks.size() == 3 || (!r.fit.orthographic && landmarks.size() == 6))
    r.warnings.push_back(names.landmarks + ": " + std::to_string(landmarks.size()) + " landmarks fit the " +
                         (r.fit.orthographic ? "orthographic" : "perspective") +
                         " camera exactly, so its error cannot be measured: add landmarks for a leave-one-out check");
  PhotoView v;
  v.name = names.photo;
  v.camera = r.fit.camera;
  v.image = photo;
  v.mask = mask;
  if (!o.keep_uvs || mesh.uv.empty()) {
    if (o.keep_uvs) r.warnings.push_back(names.mesh + ": the mesh has no UVs to keep: unwrapping");
    UnwrapOptions uo = o.unwrap;
    uo.pack.resolution = uint32_t(o.photo.resolution);
    unwrap(mesh, uo, progress);
    r.unwrapped = true;
  }
  r.texture = texture_from_photos(mesh, {v}, o.photo, &r.report, progress);
  for (const std::string& w : r.report.warnings) r.warnings.push_back(names.mesh + ": " + w);
  Texture t;
  t.uri = "photo_texture.png";
  t.mime_type = "image/png";
  t.data = io::encode_image(r.texture, ".png");
  mesh.textures = {std::move(t)};
  Material mat;
  mat.name = "photo_texture";
  mat.base_color_texture = 0;
  mesh.materials = {mat};
  if (mesh.segments.empty()) {
    mesh.segments.push_back({"mesh", 0});
    mesh.face_segment.assign(mesh.triangles.size(), 0);
  }
  for (Segment& s : mesh.segments) s.material = 0;
  mesh.face_chart.clear();
  r.mesh = std::move(mesh);
  return r;
}

}  // namespace texforge
