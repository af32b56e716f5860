// texforge capture --cameras CAMS -o product.glb: calibrated photos of an object -> a light
// textured model (pipeline/capture_asset: silhouettes, visual hull, simplify, unwrap, texture).
#include <CLI/CLI.hpp>

#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "apps/commands.hpp"
#include "apps/photo_views.hpp"
#include "core/error.hpp"
#include "core/file.hpp"
#include "io/io.hpp"
#include "pipeline/pipeline.hpp"

namespace texforge::cli {

namespace fs = std::filesystem;

Run add_capture(CLI::App& app, const GlobalOptions& g) {
  struct Opts {
    bool web = false;  // --web (apps/optimize.cpp)
    std::string cameras, images, masks, output, report, masks_out;
    std::string fill_holes = "auto", segment = "basic", background_images;
    bool no_shadows = false, no_consistency = false, no_chroma = false;
    std::string refine = "none";
    CaptureOptions c;
    int faces = 4500;
    bool json = false, half_pixel = false;
    std::string fill = "auto", fill_color;  // robust defaults: unseen faces, input checks
    bool no_checks = false;
  };
  auto o = std::make_shared<Opts>();
  add_web_flag(app, o->web);
  app.add_option("--cameras", o->cameras,
                 "Cameras: COLMAP model folder, Middlebury par.txt, Bundler .out, folder of MVE .cam, OpenMVS .mvs or JSON")
      ->required();
  app.add_option("--images", o->images, "Folder the photos are looked up in (default: as the camera file says)");
  app.add_option("--masks", o->masks,
                 "Folder of silhouettes (<image stem>.png, >= 128 = object); default: segment each photo (dark, plain background)");
  app.add_option("-o,--output", o->output, "Textured model (.glb or .gltf)")->required();
  auto* voxel = app.add_option("--voxel", o->c.hull.voxel, "Visual hull grid spacing in world units (default: box / --grid)")
                    ->check(CLI::PositiveNumber);
  auto* accuracy = app.add_option("--accuracy", o->c.hull.accuracy, "Target surface accuracy in world units (sets the grid spacing)")
                       ->check(CLI::PositiveNumber);
  voxel->excludes(accuracy);
  app.add_option("--grid", o->c.hull.resolution, "Hull grid cells along the longest side (without --voxel/--accuracy)")
      ->check(CLI::Range(8, 2048))
      ->capture_default_str();
  app.add_option("--faces", o->faces, "Face budget of the simplified mesh")->check(CLI::Range(16, 10000000))->capture_default_str();
  app.add_option("--resolution", o->c.texture.resolution, "Texture width and height")->check(CLI::Range(16, 32768))->capture_default_str();
  app.add_option("--smooth", o->c.smooth.iterations, "Taubin smoothing iterations (0 = none)")->check(CLI::Range(0, 1000))->capture_default_str();
  app.add_option("--min-views", o->c.hull.min_views, "Images a hull point must project into (0 = three quarters of the views)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--carve-dilation", o->c.carve_dilation,
                 "Grow the silhouettes by N pixels before carving (slack for calibration / segmentation errors)")
      ->check(CLI::Range(0, 100))
      ->capture_default_str();
  app.add_option("--texture-mask-dilation", o->c.texture_mask_dilation,
                 "Texture from photo pixels inside the silhouette grown by N pixels (-1: photos unmasked)")
      ->capture_default_str();
  // Silhouettes (issue 13).
  app.add_option("--fill-holes", o->fill_holes,
                 "Enclosed background in a silhouette: auto (kept when background-coloured: a through-hole), all (filled), none (kept)")
      ->check(CLI::IsMember({"auto", "all", "none"}))
      ->capture_default_str();
  app.add_option("--segment", o->segment, "Segmentation: basic (background model + threshold) or grabcut (then refined by GrabCut)")
      ->check(CLI::IsMember({"basic", "grabcut"}))
      ->capture_default_str();
  app.add_option("--background-images", o->background_images,
                 "Clean background plates: a folder with a photo of the empty scene per view (same names as the photos), or one image for all");
  app.add_flag("--no-shadow-removal", o->no_shadows, "Keep pixels that look like a shadow on the background (darker, same chromaticity, smooth)");
  app.add_flag("--no-chroma", o->no_chroma,
               "Light backdrop: do not also take pixels whose colour (not brightness) differs from the backdrop's as object");
  app.add_flag("--no-view-consistency", o->no_consistency,
               "Keep segmented pixels that the other views' silhouettes carve away (default: background unless strongly object)");
  // Photo-consistency refinement of the hull (carve.cpp).
  app.add_option("--carve", o->refine,
                 "Carve concavities the silhouettes cannot see by photo-consistency: none (the visual hull), fast, quality")
      ->check(CLI::IsMember({"none", "fast", "quality"}))
      ->capture_default_str();
  app.add_flag("--middlebury-half-pixel", o->half_pixel, "Middlebury par.txt written with pixel centres at +0.5 (mvtex scenes)");
  // Robust defaults: what faces no photo sees get, the unseen-area warning, the input checks.
  app.add_option("--fill", o->fill,
                 "Faces no photo sees: nearest (nearest seen colour along the surface), color (--fill-color), "
                 "atlas (nearest seen texel in the atlas); auto = nearest")
      ->check(CLI::IsMember({"auto", "nearest", "color", "atlas"}))
      ->capture_default_str();
  app.add_option("--fill-color", o->fill_color, "Base colour R,G,B (0-255, sRGB) for unseen faces (implies --fill color)");
  app.add_option("--unseen-warning", o->c.unseen_warning, "Warn when more than this share of the surface area is seen by no photo")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  app.add_flag("--no-checks", o->no_checks,
               "Input checks (too few views, empty or full silhouettes, cameras not facing the object) warn instead of failing");
  app.add_option("--save-masks", o->masks_out,
                 "Write the silhouettes used to this folder (<image stem>.png), and for segmented views a colour-coded picture of what was "
                 "removed to DIR/debug/<image stem>.png");
  app.add_option("--report", o->report, "Write a JSON report to this file");
  app.add_flag("--json", o->json, "Print the JSON report on stdout");
  return [o, &g]() {
    const auto fmt = io::mesh_format_from_path(o->output);
    if (!fmt || (*fmt != io::MeshFormat::glb && *fmt != io::MeshFormat::gltf))
      throw UsageError(o->output, "capture writes a textured .glb or .gltf");
    if (!o->fill_color.empty()) {
      int rgb[3];
      char end = 0;
      if (std::sscanf(o->fill_color.c_str(), "%d,%d,%d%c", &rgb[0], &rgb[1], &rgb[2], &end) != 3 || rgb[0] < 0 || rgb[0] > 255 ||
          rgb[1] < 0 || rgb[1] > 255 || rgb[2] < 0 || rgb[2] > 255)
        throw UsageError("--fill-color", "expected R,G,B with each 0-255, got '" + o->fill_color + "'");
      o->c.texture.fill_color = {rgb[0] / 255.f, rgb[1] / 255.f, rgb[2] / 255.f};
      if (o->fill == "auto") o->fill = "color";
      else if (o->fill != "color") throw UsageError("--fill-color", "needs --fill color (or no --fill), not --fill " + o->fill);
    }
    if (o->fill == "color" && o->fill_color.empty()) throw UsageError("--fill", "color needs --fill-color R,G,B");
    if (o->fill == "auto") o->fill = "nearest";
    o->c.texture.unseen_fill = o->fill == "color" ? UnseenFill::color : o->fill == "atlas" ? UnseenFill::atlas : UnseenFill::surface;
    o->c.checks_fatal = !o->no_checks;
    const ProgressCallback progress = progress_bar(g);
    std::vector<PhotoView> views = load_photo_views(o->cameras, o->images, o->masks, o->half_pixel);
    o->c.simplify.target_faces = uint32_t(o->faces);
    o->c.silhouette.fill_holes = o->fill_holes == "all" ? HoleFill::all : o->fill_holes == "none" ? HoleFill::none : HoleFill::automatic;
    o->c.silhouette.segmenter = o->segment == "grabcut" ? Segmenter::grabcut : Segmenter::basic;
    o->c.silhouette.shadows = !o->no_shadows;
    o->c.silhouette.chroma = !o->no_chroma;
    o->c.view_consistency = !o->no_consistency;
    o->c.keep_silhouette_labels = !o->masks_out.empty();
    if (!o->background_images.empty()) {
      if (fs::is_directory(o->background_images)) {
        for (const PhotoView& v : views) {
          const fs::path p = fs::path(o->background_images) / fs::path(v.name).filename();
          if (!fs::exists(p)) throw Error(o->background_images, "--background-images has no plate " + p.filename().string() + " for photo " + v.name);
          o->c.background_plates.push_back(io::read_image(p.string()));
        }
      } else {
        if (!fs::exists(o->background_images)) throw Error(o->background_images, "--background-images: no such file or folder");
        o->c.background_plates.push_back(io::read_image(o->background_images));
      }
      for (size_t i = 0; i < o->c.background_plates.size(); ++i) {
        const Image& b = o->c.background_plates[i];
        const Camera& cam = views[o->c.background_plates.size() == 1 ? 0 : i].camera;
        if (b.type != PixelType::u8 || b.width != cam.width || b.height != cam.height)
          throw Error(o->background_images, "background plate " + std::to_string(i) + " is " + std::to_string(b.width) + "x" +
                                                std::to_string(b.height) + (b.type != PixelType::u8 ? " (not 8-bit)" : "") +
                                                ", the photos are " + std::to_string(cam.width) + "x" + std::to_string(cam.height) + " 8-bit");
      }
    }
    o->c.carve = carve_preset(o->refine);
    CaptureReport r;
    Mesh mesh = capture_asset(views, o->c, &r, progress);
    if (!r.simplify.simplified && r.faces_hull > uint32_t(o->faces))
      print_warning("simplification to " + std::to_string(o->faces) + " faces kept no closed mesh: the model has " +
                    std::to_string(r.faces_final) + " faces");
    if (!r.closed_manifold) print_warning("the model is not a closed two-manifold mesh");
    for (const std::string& w : r.warnings) print_warning(w);

    io::WriteReport wr;
    if (const fs::path parent = fs::path(o->output).parent_path(); !parent.empty()) fs::create_directories(parent);
    write_output_mesh(mesh, o->output, {}, &wr, o->web);
    for (const std::string& w : wr.warnings) print_warning(w);
    if (!o->masks_out.empty()) {
      fs::create_directories(o->masks_out);
      for (size_t i = 0; i < views.size(); ++i) {
        const std::vector<uint8_t> png = io::encode_image(r.masks[i], ".png");
        const fs::path p = fs::path(o->masks_out) / (fs::path(views[i].name).stem().string() + ".png");
        write_file_atomic(p.string(), png.data(), png.size());
        if (i < r.silhouette_labels.size() && !r.silhouette_labels[i].empty()) {
          fs::create_directories(fs::path(o->masks_out) / "debug");
          const std::vector<uint8_t> dbg = io::encode_image(silhouette_debug_image(views[i].image, r.silhouette_labels[i]), ".png");
          const fs::path q = fs::path(o->masks_out) / "debug" / (fs::path(views[i].name).stem().string() + ".png");
          write_file_atomic(q.string(), dbg.data(), dbg.size());
        }
      }
    }

    nlohmann::ordered_json j;
    j["cameras"] = o->cameras;
    j["output"] = o->output;
    j["views"] = views.size();
    nlohmann::ordered_json sil = nlohmann::ordered_json::array();
    for (size_t i = 0; i < views.size(); ++i) {
      const SilhouetteReport& s = r.silhouettes[i];
      nlohmann::ordered_json e{{"image", views[i].name}, {"segmented", bool(r.segmented[i])}, {"foreground", s.foreground_fraction}};
      if (i < r.hull_coverage.size()) e["hull_coverage"] = r.hull_coverage[i];
      if (r.segmented[i]) e["threshold"] = s.threshold, e["otsu_threshold"] = s.otsu_threshold, e["components_kept"] = s.components_kept,
                            e["background"] = s.plate ? "plate" : s.light_background ? "light" : "dark";
      if (r.segmented[i]) {
        const double px = double(std::max<uint64_t>(1, s.pixels));
        e["background_clusters"] = s.background_clusters;
        e["holes"] = {{"kept", s.holes_kept}, {"filled", s.holes_filled}, {"kept_pixels", s.hole_pixels_kept},
                      {"kept_fraction", double(s.hole_pixels_kept) / px}, {"filled_pixels", s.hole_pixels_filled},
                      {"filled_by_views", s.holes_filled_by_views}, {"filled_by_views_pixels", s.hole_pixels_filled_by_views}};
        e["removed"] = {{"shadow_pixels", s.shadow_pixels},
                        {"shadow_fraction", double(s.shadow_pixels) / px},
                        {"grabcut_pixels", s.grabcut_removed},
                        {"grabcut_fraction", double(s.grabcut_removed) / px},
                        {"inconsistent_pixels", s.inconsistent_pixels},
                        {"inconsistent_fraction", double(s.inconsistent_pixels) / px}};
        e["inconsistent_kept"] = {{"pixels", s.inconsistent_kept}, {"fraction", double(s.inconsistent_kept) / px}};
        e["added"] = {{"grabcut_pixels", s.grabcut_added},
                      {"grabcut_fraction", double(s.grabcut_added) / px},
                      {"chroma_pixels", s.chroma_pixels},
                      {"chroma_fraction", double(s.chroma_pixels) / px}};
        e["chroma_threshold"] = s.chroma_threshold;
        e["seconds"] = s.seconds;
      }
      sil.push_back(e);
    }
    j["silhouettes"] = sil;
    const HullReport& h = r.hull;
    j["hull"] = {{"voxel", h.voxel},
                 {"box_min", {h.box_min.x, h.box_min.y, h.box_min.z}},
                 {"box_max", {h.box_max.x, h.box_max.y, h.box_max.z}},
                 {"cells", {h.cells[0], h.cells[1], h.cells[2]}},
                 {"octree_cells", h.octree_cells},
                 {"exact_points", h.exact_points},
                 {"faces", h.faces},
                 {"volume", h.volume},
                 {"components_removed", r.components_removed}};
    const CarveReport& cv = r.carve;
    j["refine"] = {{"mode", o->refine},
                   {"iterations", cv.iterations},
                   {"converged", cv.converged},
                   {"carved", cv.carved},
                   {"inside_before", cv.inside_before},
                   {"inside_after", cv.inside_after},
                   {"volume_before", cv.volume_before},
                   {"volume_after", cv.volume_after},
                   {"filled", cv.filled},
                   {"kept_topology", cv.kept_topology},
                   {"unseen", cv.unseen},
                   {"rim", cv.rim},
                   {"surface_voxels", cv.surface_voxels},
                   {"noise", cv.noise},
                   {"seconds", cv.seconds}};
    j["faces"] = {{"hull", r.faces_hull}, {"target", o->faces}, {"final", r.faces_final}};
    j["volume"] = {{"hull", r.volume_hull}, {"final", r.volume_final}};
    j["simplify"] = {{"simplified", r.simplify.simplified}, {"attempts", r.simplify.attempts}, {"error", r.simplify.error}};
    j["closed_manifold"] = r.closed_manifold;
    j["charts"] = r.charts;
    j["resolution"] = o->c.texture.resolution;
    j["texture"] = {{"faces_unseen", r.texture.faces_unseen},
                    {"seam_edges", r.texture.seam_edges},
                    {"faces_per_view", r.texture.faces_per_view},
                    {"texels", r.texture.texels},
                    {"texels_unseen", r.texture.texels_unseen}};
    j["coverage"] = r.coverage;
    const CoverageReport& u = r.unseen;
    j["unseen"] = {{"faces", u.faces_unseen},
                   {"faces_fraction", u.faces ? double(u.faces_unseen) / double(u.faces) : 0.0},
                   {"area", u.area_unseen},
                   {"area_fraction", u.unseen_fraction()},
                   {"bottom", u.bottom},
                   {"top", u.top},
                   {"side", u.side},
                   {"up", u.has_up ? nlohmann::ordered_json{u.up.x, u.up.y, u.up.z} : nlohmann::ordered_json()},
                   {"fill", o->fill}};
    nlohmann::ordered_json checks = nlohmann::ordered_json::array();
    for (const CaptureFinding& f : r.findings) {
      nlohmann::ordered_json names = nlohmann::ordered_json::array();
      for (size_t i : f.views) names.push_back(views[i].name);
      checks.push_back({{"level", f.level == FindingLevel::error ? "error" : "warning"}, {"code", f.code}, {"views", names}, {"message", f.message}});
    }
    j["checks"] = checks;
    j["min_views"] = r.min_views;
    nlohmann::ordered_json secs = nlohmann::ordered_json::object();
    double total = 0;
    for (const CaptureStage& s : r.times) secs[s.stage] = s.seconds, total += s.seconds;
    secs["total"] = total;
    j["seconds"] = secs;
    j["warnings"] = r.warnings;
    if (!o->report.empty()) {
      const std::string text = j.dump(1) + "\n";
      write_file_atomic(o->report, text.data(), text.size());
    }
    if (o->json) std::printf("%s\n", j.dump(1).c_str());
    else if (!g.quiet)
      std::fprintf(stderr,
                   "wrote %s: %zu photos, hull %u faces -> %u faces, %u charts, %dx%d texture, coverage %.3f, "
                   "unseen %.1f%% of the area (%u faces, filled %s), %.1f s\n",
                   o->output.c_str(), views.size(), r.faces_hull, r.faces_final, r.charts, o->c.texture.resolution,
                   o->c.texture.resolution, r.coverage, 100 * r.unseen.unseen_fraction(), r.unseen.faces_unseen,
                   o->fill.c_str(), total);
    return 0;
  };
}

}  // namespace texforge::cli
