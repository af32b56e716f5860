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
    std::string cameras, images, masks, output, report, masks_out;
    std::string refine = "none";
    CaptureOptions c;
    int faces = 4500;
    bool json = false, half_pixel = false;
  };
  auto o = std::make_shared<Opts>();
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
  app.add_option("--min-views", o->c.hull.min_views, "Images a hull point must project into (0 = half the views)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--carve-dilation", o->c.carve_dilation,
                 "Grow the silhouettes by N pixels before carving (slack for calibration / segmentation errors)")
      ->check(CLI::Range(0, 100))
      ->capture_default_str();
  app.add_option("--texture-mask-dilation", o->c.texture_mask_dilation,
                 "Texture from photo pixels inside the silhouette grown by N pixels (-1: photos unmasked)")
      ->capture_default_str();
  // Photo-consistency refinement of the hull (carve.cpp).
  app.add_option("--refine", o->refine,
                 "Carve concavities the silhouettes cannot see by photo-consistency: none (the visual hull), fast, quality")
      ->check(CLI::IsMember({"none", "fast", "quality"}))
      ->capture_default_str();
  app.add_flag("--middlebury-half-pixel", o->half_pixel, "Middlebury par.txt written with pixel centres at +0.5 (mvtex scenes)");
  app.add_option("--save-masks", o->masks_out, "Write the silhouettes used to this folder (<image stem>.png)");
  app.add_option("--report", o->report, "Write a JSON report to this file");
  app.add_flag("--json", o->json, "Print the JSON report on stdout");
  return [o, &g]() {
    const auto fmt = io::mesh_format_from_path(o->output);
    if (!fmt || (*fmt != io::MeshFormat::glb && *fmt != io::MeshFormat::gltf))
      throw Error(o->output, "capture writes a textured .glb or .gltf");
    const ProgressCallback progress = progress_bar(g);
    std::vector<PhotoView> views = load_photo_views(o->cameras, o->images, o->masks, o->half_pixel);
    o->c.simplify.target_faces = uint32_t(o->faces);
    o->c.carve = carve_preset(o->refine);
    CaptureReport r;
    Mesh mesh = capture_asset(views, o->c, &r, progress);
    if (!r.simplify.simplified && r.faces_hull > uint32_t(o->faces))
      print_warning("simplification to " + std::to_string(o->faces) + " faces kept no closed mesh: the model has " +
                    std::to_string(r.faces_final) + " faces");
    if (!r.closed_manifold) print_warning("the model is not a closed two-manifold mesh");
    for (const std::string& w : r.texture.warnings) print_warning(w);

    io::WriteReport wr;
    if (const fs::path parent = fs::path(o->output).parent_path(); !parent.empty()) fs::create_directories(parent);
    io::write_mesh(mesh, o->output, {}, &wr);
    for (const std::string& w : wr.warnings) print_warning(w);
    if (!o->masks_out.empty()) {
      fs::create_directories(o->masks_out);
      for (size_t i = 0; i < views.size(); ++i) {
        const std::vector<uint8_t> png = io::encode_image(r.masks[i], ".png");
        const fs::path p = fs::path(o->masks_out) / (fs::path(views[i].name).stem().string() + ".png");
        write_file_atomic(p.string(), png.data(), png.size());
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
      if (r.segmented[i]) e["threshold"] = s.threshold, e["otsu_threshold"] = s.otsu_threshold, e["components_kept"] = s.components_kept,
                            e["background"] = s.light_background ? "light" : "dark";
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
    nlohmann::ordered_json secs = nlohmann::ordered_json::object();
    double total = 0;
    for (const CaptureStage& s : r.times) secs[s.stage] = s.seconds, total += s.seconds;
    secs["total"] = total;
    j["seconds"] = secs;
    j["warnings"] = r.texture.warnings;
    if (!o->report.empty()) {
      const std::string text = j.dump(1) + "\n";
      write_file_atomic(o->report, text.data(), text.size());
    }
    if (o->json) std::printf("%s\n", j.dump(1).c_str());
    else if (!g.quiet)
      std::fprintf(stderr, "wrote %s: %zu photos, hull %u faces -> %u faces, %u charts, %dx%d texture, coverage %.3f, %.1f s\n",
                   o->output.c_str(), views.size(), r.faces_hull, r.faces_final, r.charts, o->c.texture.resolution,
                   o->c.texture.resolution, r.coverage, total);
    return 0;
  };
}

}  // namespace texforge::cli
