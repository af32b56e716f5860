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

// Single-photo mode's default grazing limit (faces seen more obliquely are filled instead of
// stretched): chosen by the held-out-view PSNR sweep in bench/RESULTS.md ("Single-photo accuracy").
constexpr float kSinglePhotoMinCos = 0.2f;

Run add_texture(CLI::App& app, const GlobalOptions& g) {
  struct Opts {
    bool web = false;  // --web (apps/optimize.cpp)
    std::string mesh, cameras, images, masks, output, report, selection = "mrf";
    std::string image, landmarks, landmark_model = "auto", save_camera;
    PhotoTextureOptions p;
    bool keep_uvs = false, no_outliers = false, no_leveling = false, no_exposure = false, json = false, half_pixel = false;
    bool refine = false, vertex_colors = false;
    double refine_pixels = 64;
    int refine_levels = 6;
    std::string fill = "auto", fill_color;
    float min_cos = -1.f;
  };
  auto o = std::make_shared<Opts>();
  add_web_flag(app, o->web);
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
  app.add_option("--fill", o->fill,
                 "Faces no photo sees: nearest (nearest seen colour along the surface), color (--fill-color), "
                 "atlas (nearest seen texel in the atlas); auto: nearest with --image, atlas with --cameras")
      ->check(CLI::IsMember({"auto", "nearest", "color", "atlas"}))
      ->capture_default_str();
  app.add_option("--fill-color", o->fill_color, "Base colour R,G,B (0-255, sRGB) for unseen faces (implies --fill color)");
  app.add_option("--min-cos", o->min_cos,
                 "Faces a photo sees more obliquely than this cosine are unseen in it (-1: auto, 0.1 for --cameras, "
                 "0.2 for --image)")
      ->check(CLI::Range(-1.0, 0.99))
      ->capture_default_str();
  auto* refine = app.add_flag("--refine", o->refine,
                              "Single-photo mode: subdivide the faces the photo sees until each covers at most "
                              "--refine-pixels photo pixels (before unwrapping)");
  app.add_option("--refine-pixels", o->refine_pixels, "Largest photo area of a refined face, pixels")
      ->check(CLI::Range(1.0, 1e9))
      ->capture_default_str();
  app.add_option("--refine-levels", o->refine_levels, "Most subdivision passes of --refine (each halves long edges)")
      ->check(CLI::Range(1, 12))
      ->capture_default_str();
  auto* vcol = app.add_flag("--vertex-colors", o->vertex_colors,
                            "Single-photo mode: write per-vertex colours sampled from the photo's texture instead of a texture");
  refine->needs(image);
  vcol->needs(image);
  app.add_flag("--middlebury-half-pixel", o->half_pixel, "Middlebury par.txt written with pixel centres at +0.5 (mvtex scenes)");
  app.add_option("--report", o->report, "Write a JSON report to this file");
  app.add_flag("--json", o->json, "Print the JSON report on stdout");
  return [o, &g]() {
    const auto fmt = io::mesh_format_from_path(o->output);
    if (!fmt || (*fmt != io::MeshFormat::obj && *fmt != io::MeshFormat::glb && *fmt != io::MeshFormat::gltf))
      throw UsageError(o->output, "a textured mesh is written as .obj, .glb or .gltf");
    const ProgressCallback progress = progress_bar(g);
    if (o->cameras.empty() && o->image.empty()) throw UsageError("give --cameras (calibrated photos) or --image with --landmarks");
    o->p.selection = o->selection == "angle" ? ViewSelection::angle : ViewSelection::mrf;
    o->p.outlier_rejection = !o->no_outliers;
    o->p.level_seams = !o->no_leveling;
    o->p.normalize_exposure = !o->no_exposure;
    const bool single = !o->image.empty();
    if (!o->fill_color.empty()) {
      int rgb[3];
      char end = 0;
      if (std::sscanf(o->fill_color.c_str(), "%d,%d,%d%c", &rgb[0], &rgb[1], &rgb[2], &end) != 3 || rgb[0] < 0 ||
          rgb[0] > 255 || rgb[1] < 0 || rgb[1] > 255 || rgb[2] < 0 || rgb[2] > 255)
        throw UsageError("--fill-color", "expected R,G,B with each 0-255, got '" + o->fill_color + "'");
      o->p.fill_color = {rgb[0] / 255.f, rgb[1] / 255.f, rgb[2] / 255.f};
      if (o->fill == "auto") o->fill = "color";
      else if (o->fill != "color") throw UsageError("--fill-color", "needs --fill color (or no --fill), not --fill " + o->fill);
    }
    if (o->fill == "color" && o->fill_color.empty()) throw UsageError("--fill", "color needs --fill-color R,G,B");
    if (o->fill == "auto") o->fill = single ? "nearest" : "atlas";
    o->p.unseen_fill = o->fill == "nearest" ? UnseenFill::surface : o->fill == "color" ? UnseenFill::color : UnseenFill::atlas;
    o->p.min_cos = o->min_cos >= 0 ? o->min_cos : single ? kSinglePhotoMinCos : 0.1f;
    // Options are all checked: now the input.
    io::ReadReport rr;
    Mesh mesh = io::read_mesh(o->mesh, &rr);
    for (const std::string& w : rr.warnings) print_warning(w);
    if (mesh.triangles.empty()) throw Error(o->mesh, "mesh has no triangles");
    std::vector<PhotoView> views;
    LandmarkFit landmark_fit;
    std::vector<size_t> hidden;  // landmarks the fitted camera sees through the surface
    std::vector<std::string> warnings;
    PhotoTextureReport r;
    Image tex;
    bool unwrapped = false;
    SubdivideReport refine_report;
    if (!o->image.empty()) {
      SinglePhotoOptions so;
      so.model = o->landmark_model == "orthographic"  ? LandmarkModel::orthographic
                 : o->landmark_model == "perspective" ? LandmarkModel::perspective
                                                      : LandmarkModel::automatic;
      so.keep_uvs = o->keep_uvs;
      so.photo = o->p;
      so.refine = o->refine;
      so.refine_pixels = o->refine_pixels;
      so.subdivide.max_levels = o->refine_levels;
      so.vertex_colors = o->vertex_colors;
      const Image photo = load_photo(o->image);
      const Image mask = o->masks.empty() ? Image{} : load_mask(o->masks, fs::path(o->image).filename().string(), photo);
      const std::vector<Landmark> lm = mesh_landmarks(mesh, io::read_landmarks(o->landmarks), o->landmarks);
      SinglePhotoResult sp = texture_from_landmarks(std::move(mesh), photo, mask, lm, so, {o->mesh, o->image, o->landmarks}, progress);
      for (const std::string& w : sp.warnings) print_warning(w);
      warnings = sp.warnings;
      mesh = std::move(sp.mesh);
      tex = std::move(sp.texture);
      landmark_fit = sp.fit;
      hidden = sp.hidden_landmarks;
      r = sp.report;
      unwrapped = sp.unwrapped;
      refine_report = sp.refine;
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

    // One material with the texture; the PNG is embedded (glTF) or written beside the OBJ. With
    // --vertex-colors: the colours only (glTF multiplies COLOR_0 by the texture: not both).
    const fs::path out(o->output);
    if (o->image.empty()) set_photo_material(mesh, o->vertex_colors ? nullptr : &tex);
    if (*fmt == io::MeshFormat::obj && !mesh.textures.empty()) {
      // The PNG beside the OBJ under the output's name (the OBJ writer would call it <stem>_tex0).
      Texture& t = mesh.textures[0];
      t.uri = out.stem().string() + "_texture.png";
      const fs::path png_path = (out.parent_path().empty() ? fs::path(".") : out.parent_path()) / t.uri;
      if (!out.parent_path().empty()) fs::create_directories(out.parent_path());
      write_file_atomic(png_path.string(), t.data.data(), t.data.size());
      t.path = png_path.string();
      t.data.clear();
    }
    io::WriteReport wr;
    write_output_mesh(mesh, o->output, {}, &wr, o->web);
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
      j["landmarks_hidden"] = hidden;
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
    j["texels_unseen_fraction"] = r.texels ? double(r.texels_unseen) / double(r.texels) : 0.0;
    j["area_unseen_fraction"] = r.area > 0 ? r.area_unseen / r.area : 0.0;
    j["fill"] = o->fill;
    j["min_cos"] = o->p.min_cos;
    if (single) {
      j["refine"] = o->refine ? nlohmann::ordered_json{{"faces_before", refine_report.faces_before},
                                                       {"faces_after", refine_report.faces_after},
                                                       {"vertices_after", refine_report.vertices_after},
                                                       {"passes", refine_report.passes},
                                                       {"still_large", refine_report.still_large},
                                                       {"max_pixels", o->refine_pixels}}
                              : nlohmann::ordered_json();
      j["vertex_colors"] = o->vertex_colors;
    }
    j["texels_blended"] = r.texels_blended;
    j["resolution"] = o->p.resolution;
    j["selection"] = o->selection;
    j["unwrapped"] = unwrapped;
    j["energy"] = {{"initial", r.energy_initial}, {"final", r.energy_final}};
    j["seconds"] = {{"visibility", r.seconds_visibility}, {"selection", r.seconds_selection},
                    {"leveling", r.seconds_leveling}, {"texture", r.seconds_texture},
                    {"blending", r.seconds_blending}};
    j["warnings"] = o->image.empty() ? r.warnings : warnings;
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
