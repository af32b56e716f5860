// texforge texture MESH --cameras CAMS -o OUT: a colour texture from calibrated photos.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "apps/commands.hpp"
#include "apps/photo_views.hpp"
#include "core/error.hpp"
#include "core/file.hpp"
#include "io/cameras.hpp"
#include "io/io.hpp"
#include "io/landmarks.hpp"
#include "photo/photo.hpp"
#include "pipeline/pipeline.hpp"
#include "unwrap/unwrap.hpp"

namespace texforge::cli {

namespace {

namespace fs = std::filesystem;

nlohmann::ordered_json camera_json(const Camera& c) {
  const Vec3d centre = camera_center(c);
  return {{"width", c.width}, {"height", c.height}, {"fx", c.fx}, {"fy", c.fy}, {"cx", c.cx}, {"cy", c.cy},
          {"R", c.R}, {"t", {c.t.x, c.t.y, c.t.z}}, {"centre", {centre.x, centre.y, centre.z}}};
}

}  // namespace

Run add_texture(CLI::App& app, const GlobalOptions& g) {
  struct Opts {
    std::string mesh, cameras, images, masks, output, report, selection = "mrf";
    std::string image, landmarks, landmark_model = "auto", save_camera;
    PhotoTextureOptions p;
    bool keep_uvs = false, no_outliers = false, no_leveling = false, no_exposure = false, json = false, half_pixel = false;
  };
  auto o = std::make_shared<Opts>();
  app.add_option("MESH", o->mesh, "Mesh to texture (.obj .ply .off .stl .wrl .gltf .glb)")->required();
  auto* cams = app.add_option("--cameras", o->cameras,
                              "Cameras: COLMAP model folder, Middlebury par.txt, Bundler .out, folder of MVE .cam, OpenMVS .mvs or JSON");
  auto* image = app.add_option("--image", o->image, "Single-photo mode: one uncalibrated photo (needs --landmarks)");
  auto* landmarks = app.add_option("--landmarks", o->landmarks,
                                   "Single-photo mode: JSON of >= 3 vertex/point <-> pixel correspondences");
  app.add_option("--landmark-model", o->landmark_model,
                 "Single-photo camera: auto, orthographic (>= 3 points) or perspective (>= 6 points)")
      ->check(CLI::IsMember({"auto", "orthographic", "perspective"}));
  auto* save_camera = app.add_option("--save-camera", o->save_camera,
                                     "Single-photo mode: write the fitted camera to this file (JSON cameras, as --cameras reads)");
  save_camera->needs(image);
  cams->excludes(image);
  image->needs(landmarks);
  landmarks->needs(image);
  app.add_option("--images", o->images, "Folder the photos are looked up in (default: as the camera file says)");
  app.add_option("--masks", o->masks, "Folder of masks (<image stem>.png; pixels < 128 are not used)");
  app.add_option("-o,--output", o->output, "Textured mesh (.obj + .mtl + .png, .glb or .gltf)")->required();
  app.add_option("--resolution", o->p.resolution, "Texture width and height")->check(CLI::Range(16, 32768))->capture_default_str();
  app.add_option("--samples", o->p.samples, "Sub-texel samples per texel (1, 4, 9, ...)")->capture_default_str();
  app.add_option("--selection", o->selection, "View selection: mrf (seam-aware, default) or angle (most frontal view, editable-texture rule)")
      ->check(CLI::IsMember({"mrf", "angle"}));
  app.add_option("--smoothness", o->p.smoothness, "MRF seam penalty per edge (data costs are in [0,1])")->capture_default_str();
  app.add_flag("--keep-uvs", o->keep_uvs, "Use the mesh's own UVs (segments stay editable) instead of a new atlas");
  app.add_flag("--no-outlier-rejection", o->no_outliers, "Keep views whose colour disagrees with the others");
  app.add_flag("--no-seam-leveling", o->no_leveling, "Skip the global colour adjustment at seams");
  app.add_flag("--no-exposure-normalization", o->no_exposure, "Keep each photo's exposure and white balance as they are");
  app.add_option("--seam-blend", o->p.seam_blend,
                 "Local seam blending (Poisson) strip width in texels (-1: resolution/512; 0: off)")
      ->check(CLI::Range(-1, 1024));
  app.add_flag("--middlebury-half-pixel", o->half_pixel, "Middlebury par.txt written with pixel centres at +0.5 (mvtex scenes)");
  app.add_option("--report", o->report, "Write a JSON report to this file");
  app.add_flag("--json", o->json, "Print the JSON report on stdout");
  return [o, &g]() {
    const auto fmt = io::mesh_format_from_path(o->output);
    if (!fmt || (*fmt != io::MeshFormat::obj && *fmt != io::MeshFormat::glb && *fmt != io::MeshFormat::gltf))
      throw Error(o->output, "a textured mesh is written as .obj, .glb or .gltf");
    const ProgressCallback progress = progress_bar(g);
    io::ReadReport rr;
    Mesh mesh = io::read_mesh(o->mesh, &rr);
    for (const std::string& w : rr.warnings) print_warning(w);
    if (mesh.triangles.empty()) throw Error(o->mesh, "mesh has no triangles");
    if (o->cameras.empty() && o->image.empty()) throw Error("give --cameras (calibrated photos) or --image with --landmarks");
    o->p.selection = o->selection == "angle" ? ViewSelection::angle : ViewSelection::mrf;
    o->p.outlier_rejection = !o->no_outliers;
    o->p.level_seams = !o->no_leveling;
    o->p.normalize_exposure = !o->no_exposure;
    std::vector<PhotoView> views;
    LandmarkFit landmark_fit;
    PhotoTextureReport r;
    Image tex;
    bool unwrapped = false;
    if (!o->image.empty()) {
      SinglePhotoOptions so;
      so.model = o->landmark_model == "orthographic"  ? LandmarkModel::orthographic
                 : o->landmark_model == "perspective" ? LandmarkModel::perspective
                                                      : LandmarkModel::automatic;
      so.keep_uvs = o->keep_uvs;
      so.photo = o->p;
      const Image photo = load_photo(o->image);
      const Image mask = o->masks.empty() ? Image{} : load_mask(o->masks, fs::path(o->image).filename().string(), photo);
      const std::vector<Landmark> lm = mesh_landmarks(mesh, io::read_landmarks(o->landmarks), o->landmarks);
      SinglePhotoResult sp = texture_from_landmarks(std::move(mesh), photo, mask, lm, so, {o->mesh, o->image, o->landmarks}, progress);
      for (const std::string& w : sp.warnings) print_warning(w);
      mesh = std::move(sp.mesh);
      tex = std::move(sp.texture);
      landmark_fit = sp.fit;
      r = sp.report;
      unwrapped = sp.unwrapped;
      views.resize(1);
    } else {
      // Decoded on demand by the photo module (memory stays flat in the number of photos).
      views = load_photo_views(o->cameras, o->images, o->masks, o->half_pixel, /*lazy=*/true);
      if (!o->keep_uvs || mesh.uv.empty()) {
        if (o->keep_uvs) print_warning(o->mesh + ": --keep-uvs but the mesh has no UVs: unwrapping");
        UnwrapOptions uo;
        uo.pack.resolution = uint32_t(o->p.resolution);
        unwrap(mesh, uo, progress);
        unwrapped = true;
      }
      tex = texture_from_photos(mesh, views, o->p, &r, progress);
      for (const std::string& w : r.warnings) print_warning(o->mesh + ": " + w);
    }

    // One material with the texture; the PNG is embedded (glTF) or written beside the OBJ.
    const fs::path out(o->output);
    std::vector<uint8_t> png = !o->image.empty() ? std::move(mesh.textures[0].data) : io::encode_image(tex, ".png");
    Texture t;
    t.uri = out.stem().string() + "_texture.png";
    t.mime_type = "image/png";
    if (*fmt == io::MeshFormat::obj) {
      const fs::path png_path = (out.parent_path().empty() ? fs::path(".") : out.parent_path()) / t.uri;
      if (!out.parent_path().empty()) fs::create_directories(out.parent_path());
      write_file_atomic(png_path.string(), png.data(), png.size());
      t.path = png_path.string();
    } else {
      t.data = std::move(png);
    }
    mesh.textures = {t};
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
    io::WriteReport wr;
    io::write_mesh(mesh, o->output, {}, &wr);
    for (const std::string& w : wr.warnings) print_warning(w);
    if (!o->save_camera.empty()) {
      io::CameraSet set;
      set.views.push_back({fs::path(o->image).filename().string(), o->image, landmark_fit.camera});
      io::write_cameras(set, o->save_camera, io::CameraFormat::json);
    }

    nlohmann::ordered_json j;
    j["mesh"] = o->mesh;
    if (!o->image.empty()) {
      j["image"] = o->image;
      j["landmarks"] = o->landmarks;
      const LandmarkFit& f = landmark_fit;
      j["landmark_camera"] = f.orthographic ? "orthographic" : "perspective";
      j["landmark_rms_px"] = f.rms_px;
      j["landmark_loo_rms_px"] = f.loo_rms_px >= 0 ? nlohmann::ordered_json(f.loo_rms_px) : nlohmann::ordered_json();
      j["landmark_residuals_px"] = f.residual_px;
      j["landmark_facing"] = f.facing;
      j["camera"] = camera_json(f.camera);
      if (!o->save_camera.empty()) j["camera_file"] = o->save_camera;
    } else {
      j["cameras"] = o->cameras;
    }
    j["output"] = o->output;
    j["views"] = views.size();
    j["faces"] = r.faces;
    j["faces_unseen"] = r.faces_unseen;
    j["seam_edges"] = r.seam_edges;
    j["rejected_candidates"] = r.rejected_candidates;
    j["faces_per_view"] = r.faces_per_view;
    j["texels"] = r.texels;
    j["texels_unseen"] = r.texels_unseen;
    j["texels_blended"] = r.texels_blended;
    j["resolution"] = o->p.resolution;
    j["selection"] = o->selection;
    j["unwrapped"] = unwrapped;
    j["energy"] = {{"initial", r.energy_initial}, {"final", r.energy_final}};
    j["seconds"] = {{"visibility", r.seconds_visibility}, {"selection", r.seconds_selection},
                    {"leveling", r.seconds_leveling}, {"texture", r.seconds_texture},
                    {"blending", r.seconds_blending}};
    j["warnings"] = r.warnings;
    if (!o->report.empty()) {
      const std::string text = j.dump(1) + "\n";
      write_file_atomic(o->report, text.data(), text.size());
    }
    if (o->json) std::printf("%s\n", j.dump(1).c_str());
    else if (!g.quiet)
      std::fprintf(stderr, "wrote %s: %zu photos, %u faces (%u unseen), %u seam edges, %dx%d texture\n", o->output.c_str(),
                   views.size(), r.faces, r.faces_unseen, r.seam_edges, o->p.resolution, o->p.resolution);
    return 0;
  };
}

}  // namespace texforge::cli
