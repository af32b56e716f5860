// pipeline: named recipes composing the stages into one call.
//
// capture_asset: calibrated photos of an object (turntable or ring) -> a light textured model:
//   silhouettes (given masks, or capture/'s automatic segmentation) -> visual hull (capture/)
//   -> small components dropped, Taubin smoothing, simplification to a face budget (prepare/)
//   -> UV atlas (unwrap/) -> colour texture from the photos (photo/) -> Mesh with one material
//   whose base colour is the embedded PNG texture, ready for io::write_mesh (.glb).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "capture/capture.hpp"
#include "core/mesh.hpp"
#include "core/progress.hpp"
#include "photo/photo.hpp"
#include "prepare/prepare.hpp"
#include "unwrap/unwrap.hpp"

namespace texforge {

struct CaptureOptions {
  SilhouetteOptions silhouette;        // used for views without a mask
  HullOptions hull;
  int carve_dilation = 0;              // silhouettes grown by this many pixels before carving (calibration slack)
  double min_component_fraction = 0.01;  // hull components smaller than this share of the largest are dropped
  SmoothOptions smooth;
  SimplifyOptions simplify;            // target_faces = 4500 by default
  UnwrapOptions unwrap;
  PhotoTextureOptions texture;         // resolution is set to 4096 by default here
  // Texture only from pixels inside each silhouette grown by this many pixels (the simplified,
  // smoothed surface strays a little outside the hull at the rims); < 0: photos unmasked.
  int texture_mask_dilation = 2;
  CaptureOptions() { texture.resolution = 4096; }
};

struct CaptureStage {
  std::string stage;
  double seconds = 0;
};

struct CaptureReport {
  std::vector<SilhouetteReport> silhouettes;  // per view (thresholds of segmented views; given masks: foreground only)
  std::vector<bool> segmented;                // per view: mask computed (true) or given
  HullReport hull;
  uint32_t components_removed = 0;
  uint32_t faces_hull = 0, faces_final = 0;
  double volume_hull = 0, volume_final = 0;  // enclosed volumes (world units cubed)
  SimplifyReport simplify;
  bool closed_manifold = false;               // of the final mesh
  uint32_t charts = 0;
  PhotoTextureReport texture;
  double coverage = 0;                        // share of the atlas' covered texels seen by some photo
  std::vector<CaptureStage> times;
  std::vector<Image> masks;                   // the silhouettes used, per view
};

// Throws texforge::Error when there are no views, a photo or mask does not match its camera's
// size, or a stage fails (nothing survives carving, no face is seen by a photo).
Mesh capture_asset(const std::vector<PhotoView>& views, const CaptureOptions& options = {}, CaptureReport* report = nullptr,
                   const ProgressCallback& progress = {});

}  // namespace texforge
