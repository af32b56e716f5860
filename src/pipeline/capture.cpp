// capture_asset: photos -> silhouettes -> hull -> prepared mesh -> atlas -> texture (pipeline.hpp).
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>

#include "capture/checks.hpp"
#include "core/error.hpp"
#include "io/io.hpp"
#include "pipeline/pipeline.hpp"
#include "pipeline/timer.hpp"

namespace texforge {

namespace {

using pipeline_impl::Timer;

}  // namespace

Mesh capture_asset(const std::vector<PhotoView>& given, const CaptureOptions& o, CaptureReport* out,
                   const ProgressCallback& progress) {
  if (given.empty()) throw Error("capture: no photos");
  // Every silhouette is needed at once: views that decode on demand are decoded now.
  std::vector<PhotoView> decoded;
  if (std::any_of(given.begin(), given.end(), [](const PhotoView& v) { return v.image.empty() && v.load; })) {
    decoded = given;
    for (PhotoView& v : decoded)
      if (v.image.empty() && v.load) v.load(v.image, v.mask), v.load = nullptr;
  }
  const std::vector<PhotoView>& views = decoded.empty() ? given : decoded;
  CaptureReport r;
  Timer timer{r.times};

  // Silhouettes: the given masks, or segmentation of the photo.
  const size_t n = views.size();
  r.silhouettes.resize(n);
  r.segmented.resize(n);
  std::vector<SilhouetteView> sil(n);
  if (o.background_plates.size() > 1 && o.background_plates.size() != n)
    throw Error("capture: " + std::to_string(o.background_plates.size()) + " background plates for " + std::to_string(n) + " photos");
  // Labels of segmented views: kept for the report (keep_silhouette_labels) and used by the
  // multi-view consistency (kept holes).
  std::vector<Image> labels(n);
  const bool want_labels = o.keep_silhouette_labels || o.view_consistency;
  for (size_t i = 0; i < n; ++i) {
    const PhotoView& v = views[i];
    if (v.image.width != v.camera.width || v.image.height != v.camera.height)
      throw Error(v.name, "photo is " + std::to_string(v.image.width) + "x" + std::to_string(v.image.height) + " but its camera is " +
                              std::to_string(v.camera.width) + "x" + std::to_string(v.camera.height));
    if (!v.mask.empty() && (v.mask.width != v.image.width || v.mask.height != v.image.height || v.mask.channels != 1))
      throw Error(v.name, "mask must be 1 channel of the photo's size");
    sil[i].camera = v.camera;
    r.segmented[i] = v.mask.empty();
  }
  std::vector<Image> strong(n);  // strongly object pixels of segmented views (multi-view consistency)
  tbb::parallel_for(size_t(0), n, [&](size_t i) {
    if (views[i].mask.empty()) {
      const Image* plate = o.background_plates.empty() ? nullptr : &o.background_plates[o.background_plates.size() == 1 ? 0 : i];
      sil[i].mask = segment_silhouette(views[i].image, o.silhouette, &r.silhouettes[i], plate,
                                       want_labels ? &labels[i] : nullptr,
                                       o.view_consistency ? &strong[i] : nullptr);
    } else {
      sil[i].mask = views[i].mask;
      size_t on = 0;
      for (uint8_t m : sil[i].mask.data) on += m >= 128;
      r.silhouettes[i].foreground_fraction = double(on) / double(sil[i].mask.data.size());
    }
  });
  report(progress, "silhouettes", 1);
  timer.lap("silhouettes");

  // Multi-view consistency, before the hull: a hole a view kept as a through-hole where the other
  // views' (coarse) hull has something is a part of the object that view lost: filled.
  const int min_views_rule = o.hull.min_views > 0 ? o.hull.min_views : std::max(1, (3 * int(n) + 3) / 4);
  if (o.view_consistency) {
    std::vector<size_t> which;
    for (size_t i = 0; i < n; ++i)
      if (r.segmented[i] && r.silhouettes[i].holes_kept > 0) which.push_back(i);
    if (!which.empty() && n >= 3) {
      HullOptions coarse;
      coarse.resolution = 32;
      coarse.min_views = min_views_rule;
      HullReport hr;
      bool ok = true;
      try {
        visual_hull(sil, coarse, &hr);
      } catch (const Error&) {
        ok = false;  // nothing survives: the checks and the hull below say so
      }
      if (ok) {
        const std::vector<Image> others = others_hull_masks(sil, which, hr.box_min, hr.box_max, 64, min_views_rule);
        tbb::parallel_for(size_t(0), which.size(), [&](size_t w) {
          const size_t i = which[w];
          fill_holes_seen_by_others(sil[i].mask, labels[i], others[i], 0.9, r.silhouettes[i]);
        });
      }
    }
    timer.lap("holes by views");
  }

  // Input checks: clear errors before carving instead of a silent wrong model.
  {
    std::vector<std::string> names(n);
    for (size_t i = 0; i < n; ++i) names[i] = std::filesystem::path(views[i].name).filename().string();  // short: one line
    r.findings = check_capture_views(sil, names, o.checks);
    for (const CaptureFinding& f : r.findings) {
      if (f.level == FindingLevel::error && o.checks_fatal) throw Error("capture: " + f.message);
      r.warnings.push_back(f.message);
    }
  }
  // The hull keeps only points inside >= min_views images (default three quarters): with the
  // object leaving more frames than that allows, a part outside all of them may be cut; say so
  // (lowering min_views automatically grew spurious volume where the frames cut it: bench notes).
  HullOptions ho = o.hull;
  if (ho.min_views <= 0) ho.min_views = min_views_rule;
  r.min_views = std::min(ho.min_views, int(n));
  if (const int leaving = int(views_leaving_frame(r.findings).size()); 2 * leaving > int(n))
    r.warnings.push_back("the silhouette touches the frame in " + std::to_string(leaving) + " of " + std::to_string(n) +
                         " views: the frames bound the hull more than the silhouettes do (move the cameras back, or "
                         "check that the backdrop was not taken for object)");
  else if (int(n) - leaving < r.min_views)
    r.warnings.push_back("the object leaves " + std::to_string(leaving) + " of " + std::to_string(n) +
                         " frames: a part outside more than " + std::to_string(int(n) - r.min_views) +
                         " of them is cut by the hull's min-views rule (" + std::to_string(r.min_views) +
                         " views; --min-views " + std::to_string(std::max(1, int(n) - leaving)) + " keeps it)");
  timer.lap("checks");

  // Visual hull, then the mesh a web viewer wants: one clean closed surface, a few thousand faces.
  Mesh mesh;
  std::vector<SilhouetteView> grown;
  if (o.carve_dilation > 0) {
    grown = sil;
    tbb::parallel_for(size_t(0), n, [&](size_t i) { grown[i].mask = dilate_mask(sil[i].mask, o.carve_dilation); });
  }
  const std::vector<SilhouetteView>& hull_views = o.carve_dilation > 0 ? grown : sil;
  if (o.carve.max_iterations > 0) {  // the hull refined by photo-consistency (carve.cpp)
    std::vector<const Image*> photos(n);
    for (size_t i = 0; i < n; ++i) photos[i] = &views[i].image;
    mesh = refine_hull(hull_views, photos, ho, o.carve, &r.hull, &r.carve, progress);
  } else {
    mesh = visual_hull(hull_views, ho, &r.hull, progress);
  }
  std::vector<SilhouetteView>().swap(grown);
  timer.lap("hull");
  r.components_removed = remove_small_components(mesh, o.min_component_fraction);
  // Multi-view consistency of the segmented views: the hull's projection (before smoothing and
  // simplification: the hull the silhouettes made) into each.
  std::vector<Image> projection;
  std::vector<int> margins;
  if (o.view_consistency && std::any_of(r.segmented.begin(), r.segmented.end(), [](bool b) { return b; })) {
    projection.resize(n);
    tbb::parallel_for(size_t(0), n, [&](size_t i) {
      if (r.segmented[i]) projection[i] = mesh_mask(mesh, sil[i].camera);
    });
    // The margin: at least the hull's voxel as this view sees it at the hull's centre (the grid
    // surface may cut a silhouette's corner by up to a voxel).
    const Vec3d centre = (r.hull.box_min + r.hull.box_max) * 0.5;
    margins.assign(n, o.consistency_margin);
    for (size_t i = 0; i < n; ++i) {
      const double z = world_to_camera(sil[i].camera, centre).z;
      if (z > 0) margins[i] = std::max(o.consistency_margin, int(std::ceil(r.hull.voxel * std::max(sil[i].camera.fx, sil[i].camera.fy) / z)));
    }
  }
  r.faces_hull = uint32_t(mesh.triangles.size());
  r.volume_hull = enclosed_volume(mesh);
  taubin_smooth(mesh, o.smooth);
  report(progress, "smooth", 1);
  timer.lap("smooth");
  mesh = simplify(mesh, o.simplify, &r.simplify);
  report(progress, "simplify", 1);
  timer.lap("simplify");
  // Silhouettes that disagree (a view the others carved away) make a remnant, not the object:
  // each silhouette against the simplified hull's projection (a few thousand faces: cheap).
  {
    std::vector<std::string> names(n);
    for (size_t i = 0; i < n; ++i) names[i] = std::filesystem::path(views[i].name).filename().string();
    r.hull_coverage = hull_coverage(mesh, sil);
    for (CaptureFinding& f : check_hull_coverage(r.hull_coverage, names, o.consistency)) {
      if (f.level == FindingLevel::error && o.checks_fatal) throw Error("capture: " + f.message);
      r.warnings.push_back(f.message);
      r.findings.push_back(std::move(f));
    }
  }
  // Then the segmented silhouettes lose what the other views' hull leaves empty (after the check
  // above, which must see the silhouettes as segmented).
  if (!projection.empty()) {
    std::vector<size_t> flagged;
    std::vector<double> share(n, 0);
    tbb::parallel_for(size_t(0), n, [&](size_t i) {
      if (!r.segmented[i]) return;
      apply_view_consistency(sil[i].mask, labels[i].empty() ? nullptr : &labels[i], projection[i], strong[i],
                             margins[i], r.silhouettes[i]);
      const double on = r.silhouettes[i].foreground_fraction * double(r.silhouettes[i].pixels);
      share[i] = on > 0 ? double(r.silhouettes[i].inconsistent_kept) / on : 0;
    });
    std::string names, pct;
    for (size_t i = 0; i < n; ++i)
      if (share[i] > o.consistency_kept_warning) {
        if (flagged.size() < 8) {
          char b[32];
          std::snprintf(b, sizeof b, "%.0f", 100 * share[i]);
          names += (flagged.empty() ? "" : ", ") + std::filesystem::path(views[i].name).filename().string();
          pct += (flagged.empty() ? "" : ", ") + std::string(b);
        }
        flagged.push_back(i);
      }
    if (!flagged.empty())
      r.warnings.push_back(names + (flagged.size() > 8 ? " and " + std::to_string(flagged.size() - 8) + " more" : "") + ": " + pct +
                           "% of the silhouette is clearly object (colour or brightness unlike the backdrop) but the other views' "
                           "silhouettes carve it away (another view lost part of the object: see --save-masks, or give masks)");
    std::vector<Image>().swap(projection);
  }
  timer.lap("consistency");
  r.faces_final = uint32_t(mesh.triangles.size());
  r.volume_final = enclosed_volume(mesh);
  r.closed_manifold = is_closed_manifold(mesh);

  // Atlas and photo texture.
  UnwrapOptions uo = o.unwrap;
  uo.pack.resolution = uint32_t(o.texture.resolution);
  r.charts = unwrap(mesh, uo, progress).charts;
  timer.lap("unwrap");
  std::vector<PhotoView> tv;
  tv = views;
  for (size_t i = 0; i < n; ++i) tv[i].mask = o.texture_mask_dilation >= 0 ? dilate_mask(sil[i].mask, o.texture_mask_dilation) : Image{};
  const Image tex = texture_from_photos(mesh, tv, o.texture, &r.texture, progress);
  tv.clear();
  r.coverage = r.texture.texels ? 1.0 - double(r.texture.texels_unseen) / double(r.texture.texels) : 0.0;
  timer.lap("texture");

  // What no photo sees, and where (bottom / top / sides against the ring's up axis).
  {
    std::vector<Camera> cams(n);
    for (size_t i = 0; i < n; ++i) cams[i] = views[i].camera;
    r.unseen = unseen_coverage(mesh, r.texture.face_view, cams);
    const std::string fill = o.texture.unseen_fill == UnseenFill::surface ? "with the nearest seen colour along the surface"
                             : o.texture.unseen_fill == UnseenFill::color ? "with the fill colour"
                                                                          : "from their neighbours in the atlas";
    std::string w = coverage_warning(r.unseen, o.unseen_warning);
    if (!w.empty()) r.warnings.push_back(w + "; filled " + fill);
    // The texture stage's own count of unseen faces is folded into the line above when it fires.
    for (const std::string& t : r.texture.warnings)
      if (w.empty() || t.find("seen by no photo") == std::string::npos) r.warnings.push_back(t);
  }

  // One material, the texture embedded as PNG.
  Texture t;
  t.uri = "texture.png";
  t.mime_type = "image/png";
  t.data = io::encode_image(tex, ".png");
  mesh.textures = {std::move(t)};
  Material mat;
  mat.name = "photo_texture";
  mat.base_color_texture = 0;
  mesh.materials = {mat};
  mesh.segments = {{"capture", 0}};
  mesh.face_segment.assign(mesh.triangles.size(), 0);
  mesh.face_chart.clear();
  timer.lap("encode");
  for (size_t i = 0; i < n; ++i) r.masks.push_back(std::move(sil[i].mask));
  if (o.keep_silhouette_labels) r.silhouette_labels = std::move(labels);
  if (out) *out = std::move(r);
  return mesh;
}

}  // namespace texforge
