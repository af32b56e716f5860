// pipeline: single-photo texturing (landmarks -> camera -> texture), shared by `texforge texture
// --image --landmarks` and the browser mapping mode (`texforge map`).
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/error.hpp"
#include "core/tangents.hpp"
#include "io/io.hpp"
#include "raycast/raycast.hpp"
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

namespace {

Vec3f as_float(Vec3d v) { return {float(v.x), float(v.y), float(v.z)}; }

// Indices of the landmarks that something on the mesh hides from `camera` (a ray from the point,
// started a little off the surface, towards the camera centre hits a face).
std::vector<size_t> hidden_landmarks(const Mesh& mesh, const std::vector<Landmark>& landmarks, const Camera& camera) {
  const RayCaster rays(mesh);
  const Bounds b = bounds(mesh);
  const double eps = 1e-4 * length(to_double(b.max - b.min));
  const Vec3d C = camera_center(camera);
  std::vector<size_t> hidden;
  for (size_t i = 0; i < landmarks.size(); ++i) {
    const Vec3d d = C - landmarks[i].point;
    const double dist = length(d);
    if (!(dist > 2 * eps)) continue;
    const Vec3d dir = d * (1.0 / dist);
    if (rays.occluded(as_float(landmarks[i].point + dir * eps), as_float(dir), float(dist - 2 * eps))) hidden.push_back(i);
  }
  return hidden;
}

}  // namespace

void set_photo_material(Mesh& mesh, const Image* texture) {
  mesh.textures.clear();
  Material mat;
  mat.name = texture ? "photo_texture" : "photo_vertex_colors";
  if (texture) {
    Texture t;
    t.uri = "photo_texture.png";
    t.mime_type = "image/png";
    t.data = io::encode_image(*texture, ".png");
    mesh.textures = {std::move(t)};
    mat.base_color_texture = 0;
  }
  mesh.materials = {mat};
  if (mesh.segments.empty()) {
    mesh.segments.push_back({"mesh", 0});
    mesh.face_segment.assign(mesh.triangles.size(), 0);
  }
  for (Segment& s : mesh.segments) s.material = 0;
  mesh.face_chart.clear();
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
  r.hidden_landmarks = hidden_landmarks(mesh, landmarks, r.fit.camera);
  if (!r.hidden_landmarks.empty()) {
    std::string ids;
    for (size_t i : r.hidden_landmarks) ids += (ids.empty() ? "" : ", ") + std::to_string(i);
    const std::string what = "the fitted camera sees landmark" + std::string(r.hidden_landmarks.size() > 1 ? "s " : " ") +
                             ids + " through the surface: the correspondences look swapped or mirrored";
    // Under 6 landmarks the fit cannot show its error (3 fit exactly), so a hidden one is taken as
    // a swap. With more, the residuals speak (below), and points computed from a known camera may
    // well be hidden ones: a warning.
    if (landmarks.size() < 6) throw Error(names.landmarks, what);
    r.warnings.push_back(names.landmarks + ": " + what);
  }
  // Landmarks that disagree with the fit (a swapped pair among many still fits, badly).
  const double diagonal = std::hypot(double(photo.width), double(photo.height));
  if (r.fit.rms_px > 0.02 * diagonal) {
    const size_t worst = size_t(std::max_element(r.fit.residual_px.begin(), r.fit.residual_px.end()) - r.fit.residual_px.begin());
    char buf[160];
    std::snprintf(buf, sizeof buf, "the landmarks disagree with the fitted camera by %.1f px RMS (%.1f%% of the photo's diagonal); "
                  "landmark %zu is %.1f px off: check it, or a swapped pair", r.fit.rms_px, 100 * r.fit.rms_px / diagonal, worst,
                  r.fit.residual_px[worst]);
    r.warnings.push_back(names.landmarks + ": " + buf);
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
  if (o.refine) {
    const Camera cam = r.fit.camera;
    const Vec3d C = camera_center(cam);
    const double limit = o.refine_pixels, W = photo.width, H = photo.height;
    auto seen_and_large = [&](const Vec3f& a, const Vec3f& b, const Vec3f& c) {
      const Vec3d n = to_double(cross(b - a, c - a));
      if (!(dot(n, C - to_double(a)) > 0)) return false;  // facing away
      Vec2d q[3];
      bool inside = false;
      const Vec3f* p[3] = {&a, &b, &c};
      for (int k = 0; k < 3; ++k) {
        const auto x = project(cam, to_double(*p[k]));
        if (!x) return false;
        q[k] = *x;
        inside = inside || (x->x >= 0 && x->y >= 0 && x->x <= W && x->y <= H);
      }
      return inside && 0.5 * std::fabs(cross(q[1] - q[0], q[2] - q[0])) > limit;
    };
    mesh = subdivide_adaptive(mesh, seen_and_large, o.subdivide, &r.refine);
    r.refined = true;
    if (r.refine.still_large > 0)
      r.warnings.push_back(names.mesh + ": --refine: " + std::to_string(r.refine.still_large) +
                           " faces still cover more than " + std::to_string(int(limit)) +
                           " photo pixels (level or face limit reached)");
  }
  if (!o.keep_uvs || mesh.uv.empty()) {
    if (o.keep_uvs) r.warnings.push_back(names.mesh + ": the mesh has no UVs to keep: unwrapping");
    UnwrapOptions uo = o.unwrap;
    uo.pack.resolution = uint32_t(o.photo.resolution);
    unwrap(mesh, uo, progress);
    r.unwrapped = true;
  }
  r.texture = texture_from_photos(mesh, {v}, o.photo, &r.report, progress);
  for (const std::string& w : r.report.warnings) r.warnings.push_back(names.mesh + ": " + w);
  if (o.vertex_colors) {
    // Bilinear texture samples at each corner's UV, averaged over the vertex's corners.
    std::vector<Vec4f> sum(mesh.positions.size(), Vec4f{0, 0, 0, 0});
    const Image& tx = r.texture;
    for (size_t f = 0; f < mesh.triangles.size(); ++f)
      for (int k = 0; k < 3; ++k) {
        const Vec2f uv = mesh.uv.at(f, k);
        const double fx = std::clamp(double(uv.x) * tx.width - 0.5, 0.0, tx.width - 1.0);
        const double fy = std::clamp((1.0 - double(uv.y)) * tx.height - 0.5, 0.0, tx.height - 1.0);
        const int x0 = int(fx), y0 = int(fy), x1 = std::min(x0 + 1, tx.width - 1), y1 = std::min(y0 + 1, tx.height - 1);
        const double ax = fx - x0, ay = fy - y0;
        Vec4f& acc = sum[mesh.triangles[f][k]];
        for (int c = 0; c < 3; ++c) {
          auto px = [&](int x, int y) { return double(tx.row<uint8_t>(y)[size_t(x) * tx.channels + size_t(c)]) / 255.0; };
          const double v = (px(x0, y0) * (1 - ax) + px(x1, y0) * ax) * (1 - ay) + (px(x0, y1) * (1 - ax) + px(x1, y1) * ax) * ay;
          acc[c] += float(v);
        }
        acc.w += 1.f;
      }
    mesh.colors.resize(mesh.positions.size());
    for (size_t v = 0; v < sum.size(); ++v)
      mesh.colors[v] = sum[v].w > 0 ? Vec4f{sum[v].x / sum[v].w, sum[v].y / sum[v].w, sum[v].z / sum[v].w, 1.f}
                                    : Vec4f{o.photo.fill_color.x, o.photo.fill_color.y, o.photo.fill_color.z, 1.f};
  }
  set_photo_material(mesh, o.vertex_colors ? nullptr : &r.texture);
  r.mesh = std::move(mesh);
  return r;
}

}  // namespace texforge
