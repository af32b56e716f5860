// pipeline: named recipes composing the stages into one call.
//
// capture_asset: calibrated photos of an object (turntable or ring) -> a light textured model:
//   silhouettes (given masks, or capture/'s automatic segmentation) -> visual hull (capture/)
//   -> small components dropped, Taubin smoothing, simplification to a face budget (prepare/)
//   -> UV atlas (unwrap/) -> colour texture from the photos (photo/) -> Mesh with one material
//   whose base colour is the embedded PNG texture, ready for io::write_mesh (.glb).
//
// morph_asset: a scan (a dense mesh, optionally coloured) -> a light model whose colour texture
//   shows both the colour and the relief (../shared/papers/texture-baking-morphology-fusion.txt):
//   repair to two-manifold (prepare/) -> optionally isotropic remeshing (prepare/) -> quadric
//   decimation to a face budget + repair (prepare/),
//   two-sided Hausdorff distance to the scan -> UV atlas (unwrap/) -> tangent-space normal map and
//   AO baked from the scan (bake/) -> diffuse texture from calibrated photos (photo/) or from the
//   scan's own texture / vertex colours (bake/ colour) -> normal map decolourised into a relief
//   image + contrast (fuse/) -> relief fused into the diffuse (fuse/) -> the fused texture moved
//   onto the scan too (scan unwrapped, colour baked low -> high). Both meshes get one material.
//
// weather_sample: one photo of a weathered material -> a sample (../shared/papers/
//   weathered-surface-rendering.txt): intrinsic decomposition (weather/) -> shape from shading on
//   the shading image (weather/) -> weathering degree map from the albedo and user seeds (weather/).
// weather_asset: a mesh + per-vertex degrees + a sample -> a weathered asset: UV atlas (unwrap/,
//   unless the mesh's own is kept) -> tangents -> degree-guided synthesis of base colour, normal
//   and height maps (weather/) -> Mesh with one material (base colour + normal map).
//
// texture_from_landmarks: a mesh + one uncalibrated photo + >= 3 landmarks (the VRML face
//   visualizer's single-photo mapping): camera fit (photo/ fit_landmark_camera) -> UV atlas
//   (unwrap/, unless the mesh's own is kept) -> texture (photo/) -> Mesh with one material.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "bake/bake.hpp"
#include "capture/capture.hpp"
#include "capture/checks.hpp"
#include "core/mesh.hpp"
#include "core/progress.hpp"
#include "io/landmarks.hpp"
#include "fuse/fuse.hpp"
#include "photo/photo.hpp"
#include "prepare/prepare.hpp"
#include "unwrap/unwrap.hpp"
#include "weather/weather.hpp"

namespace texforge {

struct CaptureOptions {
  SilhouetteOptions silhouette;        // used for views without a mask
  HullOptions hull;
  // Photo-consistency refinement of the hull (refine_hull, capture.hpp); max_iterations 0 = the
  // plain visual hull (the default: see bench/RESULTS.md, "Capture refinement"). --carve
  // none|fast|quality: carve_preset.
  CarveOptions carve = carve_preset("none");
  int carve_dilation = 0;              // silhouettes grown by this many pixels before carving (calibration slack)
  double min_component_fraction = 0.01;  // hull components smaller than this share of the largest are dropped
  SmoothOptions smooth;
  SimplifyOptions simplify;            // target_faces = 4500 by default
  UnwrapOptions unwrap;
  PhotoTextureOptions texture;         // resolution is set to 4096 by default here
  // Texture only from pixels inside each silhouette grown by this many pixels (the simplified,
  // smoothed surface strays a little outside the hull at the rims); < 0: photos unmasked.
  int texture_mask_dilation = 2;
  // Robust defaults: input checks (capture/checks.hpp) before carving; their errors throw unless
  // `checks_fatal` is false (then they are warnings); a warning when more than `unseen_warning` of
  // the surface area is seen by no photo. Faces no photo sees get the nearest seen colour along the
  // surface (texture.unseen_fill = surface, set below).
  CaptureCheckOptions checks;
  ConsistencyOptions consistency;      // after carving: each silhouette against the hull's projection
  bool checks_fatal = true;
  double unseen_warning = 0.10;
  CaptureOptions() { texture.resolution = 4096, texture.unseen_fill = UnseenFill::surface; }
  // Silhouettes (issue 13): clean background plates for segmentation (empty: none; one: every
  // view; else one per view), and whether CaptureReport::silhouette_labels is filled.
  std::vector<Image> background_plates;
  bool keep_silhouette_labels = false;
  // Multi-view consistency of segmented silhouettes (apply_view_consistency): pixels farther than
  // `consistency_margin` pixels (at least the hull's voxel seen from the view) from the hull's
  // projection are background unless strongly object;
  // a warning names views with more than `consistency_kept_warning` of their silhouette strongly
  // object yet carved by the others.
  bool view_consistency = true;
  int consistency_margin = 2;
  double consistency_kept_warning = 0.05;
};

struct CaptureStage {
  std::string stage;
  double seconds = 0;
};

struct CaptureReport {
  std::vector<SilhouetteReport> silhouettes;  // per view (thresholds of segmented views; given masks: foreground only)
  std::vector<bool> segmented;                // per view: mask computed (true) or given
  std::vector<Image> silhouette_labels;       // per segmented view with keep_silhouette_labels: SilhouetteLabel per pixel
  HullReport hull;
  CarveReport carve;                          // all zero when the refinement is off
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
  // Robust defaults: the input checks' findings (errors among them only when checks_fatal is
  // false), the min_views the hull used, what no photo sees, and every warning (checks, coverage,
  // texture) in the order they arose.
  std::vector<CaptureFinding> findings;
  std::vector<double> hull_coverage;          // per view: share of its silhouette the hull's projection covers
  int min_views = 0;
  CoverageReport unseen;
  std::vector<std::string> warnings;
};

// Throws texforge::Error when there are no views, a photo or mask does not match its camera's
// size, an input check finds an error (with checks_fatal: the first, one line naming the views),
// or a stage fails (nothing survives carving, no face is seen by a photo).
Mesh capture_asset(const std::vector<PhotoView>& views, const CaptureOptions& options = {}, CaptureReport* report = nullptr,
                   const ProgressCallback& progress = {});

struct MorphOptions {
  RepairOptions repair;              // of the scan (and again of the decimated mesh)
  SimplifyOptions simplify;          // target_faces = 40,000 here (the paper's poly-count)
  // 0 = off. Otherwise the repaired scan is first remeshed isotropically (prepare's
  // isotropic_remesh, `remesh` options, target_faces = this) to about this many faces, and the
  // quadric decimation to simplify.target_faces starts from that: remeshing a 1M-face scan to
  // e.g. 200k first gives the decimation a uniform mesh (no slivers, even density), which it
  // keeps. Normals, AO and colour are still baked from the repaired scan itself.
  uint32_t remesh_faces = 0;
  RemeshOptions remesh;              // iterations, protect_border (target_faces is remesh_faces)
  UnwrapOptions unwrap;
  int resolution = 2048;             // every map of the light model, width = height
  int samples = 4;                   // bake: sub-texel rays per texel
  int ao_rays = 32;                  // bake: occlusion rays per texel (0 = no AO map)
  float ray_fraction = 0.01f;        // bake: ray distance as a share of the light model's bbox diagonal,
                                     // raised to 2x the Hausdorff distance when that is larger
  DecolorMethod decolor = DecolorMethod::raking;
  Vec3f light{0.f, 1.f, 0.5f};       // raking: the world direction the relief is lit from (y up)
  // raking with photos: "above" and "in front" come from the cameras instead (the mean of their
  // image-up directions + half the mean direction towards them), as a scan's frame may be any.
  bool light_from_cameras = true;
  ContrastOptions contrast;
  FuseOptions fuse;
  PhotoTextureOptions texture;       // with photos: the diffuse texture (resolution = `resolution`)
  // A scan left with more components than this after repair is refused (each becomes at least one
  // chart of the light model: a cloud of specks, not an object); drop them with the repair options.
  uint32_t max_components = 10000;
  bool transfer_to_high = true;      // also texture the scan (unwrap it, bake low -> high)
  // The scan's atlas only carries a colour texture (no normal map, whose seams show), so it is
  // cut for speed: looser distortion limits, one merge round (see the constructor).
  UnwrapOptions high_unwrap;
  int high_resolution = 0;           // the scan's texture size; 0 = `resolution`
  // Specks (components under 0.1% of the largest's faces) are dropped from the scan by default.
  MorphOptions() {
    simplify.target_faces = 40000;
    simplify.max_error = 1.0f;
    repair.min_component_fraction = 0.001;
    high_unwrap.charts.max_stretch = 1.02;
    high_unwrap.charts.max_angle_rms_deg = 4.0;
    high_unwrap.charts.merge_rounds = 1;
  }
};

struct MorphReport {
  RepairReport repair, repair_low;
  bool remeshed = false;            // remesh_faces was set
  RemeshReport remesh;              // when remeshed
  SimplifyReport simplify;
  HausdorffResult hausdorff;        // light model vs repaired scan, absolute and relative to the scan's bbox diagonal
  double bbox_diagonal = 0;
  uint32_t charts = 0, high_charts = 0;
  std::string diffuse_source;       // "photos", "texture", "vertex colours", "material colour", "none"
  PhotoTextureReport texture;       // when from photos
  double bake_miss_fraction = 0, transfer_miss_fraction = 0;
  double colour_delta_e = 0;        // mean CIEDE2000 between the fused and the plain diffuse texture (chart texels)
  double relief_stddev = 0;         // of the relief image over chart texels (0.5 = flat)
  Vec3f light{0.f, 0.f, 0.f};       // raking: the light direction used (world, unit)
  std::vector<CaptureStage> times;  // per stage, seconds
  std::vector<std::string> warnings;
};

struct MorphResult {
  Mesh low, high;                   // each with one material: fused base colour (+ normal, occlusion on low)
  Image normal, ao;                 // u8 RGB tangent-space normal map (glTF +Y), u8 grey AO (empty without)
  Image height;                     // u16 grey: signed scan height over the light model, [height_min, height_max] -> [0, 65535]
  float height_min = 0, height_max = 0;  // world units
  Image relief;                     // f32 grey, 0.5 = flat, after contrast enhancement
  Image diffuse, fused, high_fused; // u8 sRGB RGB
  std::vector<int32_t> charts;      // per texel chart id of the light model's atlas (-1 = gutter)
  MorphReport report;
};

// `scan`: the dense mesh; `scan_textures`: decoded images of scan.textures (for its colour, may be
// empty); `views`: calibrated photos (may be empty: the colour then comes from the scan itself).
// Throws texforge::Error for an empty mesh or point cloud, no faces left after repair, or a stage
// failure (photos that see no face, ...).
MorphResult morph_asset(const Mesh& scan, const std::vector<Image>& scan_textures, const std::vector<PhotoView>& views,
                        const MorphOptions& options = {}, const ProgressCallback& progress = {});

struct WeatherSampleOptions {
  IntrinsicOptions intrinsic;
  SfsOptions sfs;
  DegreeOptions degree;
};

struct WeatherSampleResult {
  IntrinsicResult intrinsic;        // albedo (RGB f32 linear), shading (f32)
  SfsResult shape;                  // height (f32), normal (RGB8), light
  DegreeResult degree;              // empty images without seeds
  std::vector<CaptureStage> times;
};

// `seeds` may be null: no degree map (every texel of the sample then has degree 0).
WeatherSampleResult weather_sample(const Image& photo, const DegreeSeeds* seeds, const WeatherSampleOptions& options = {},
                                   const ProgressCallback& progress = {});

struct WeatherAssetOptions {
  bool keep_uv = false;             // synthesize on the mesh's own atlas (it must not overlap itself)
  UnwrapOptions unwrap;             // otherwise: a new atlas (pack resolution = texture size)
  SynthesisOptions synthesis;
};

struct WeatherAssetResult {
  Mesh mesh;                        // with the atlas, tangents and one material: base colour + normal map
  SynthesisResult maps;
  uint32_t charts = 0;              // of a new atlas (0 when kept)
  std::vector<CaptureStage> times;
};

// `degrees`: one per vertex of `mesh`, in [0,1] (vertex_degrees). Throws texforge::Error for a
// mesh without faces, bad degrees or a bad sample.
WeatherAssetResult weather_asset(const Mesh& mesh, const std::vector<float>& degrees, const WeatherSample& sample,
                                 const WeatherAssetOptions& options = {}, const ProgressCallback& progress = {});

// Landmark entries (io/landmarks.hpp) resolved against `mesh`: a vertex id becomes its position, a
// 3D point stays as given; each gets the mesh's normal there (a point takes its nearest vertex's),
// so the fit can reject mirrored views. Throws texforge::Error naming `name` for a vertex id out
// of range.
std::vector<Landmark> mesh_landmarks(const Mesh& mesh, const std::vector<io::LandmarkEntry>& entries,
                                     const std::string& name);

struct SinglePhotoOptions {
  LandmarkModel model = LandmarkModel::automatic;
  bool keep_uvs = false;            // texture the mesh's own atlas (unwrap when it has none)
  UnwrapOptions unwrap;             // otherwise: a new atlas (pack resolution = photo.resolution)
  // Single-photo defaults (bench/RESULTS.md, "Single-photo accuracy"): faces seen more obliquely
  // than cos 0.2 (78.5 degrees) count as unseen, and unseen faces take the nearest seen colour
  // along the surface.
  PhotoTextureOptions photo{.min_cos = 0.2f, .unseen_fill = UnseenFill::surface};
  // Refinement (a coarse mesh under a dense photo): before unwrapping, faces the fitted camera
  // sees (facing it, at least one corner inside the photo; occlusion is not tested) that cover
  // more than `refine_pixels` photo pixels are subdivided (prepare's subdivide_adaptive: crack-free
  // longest-edge bisection, Phong-rounded midpoints, original vertices kept).
  bool refine = false;
  double refine_pixels = 64;
  SubdivideOptions subdivide;
  // Per-vertex colours (sRGB, sampled from the finished texture at each vertex's UVs, so unseen
  // vertices get the fill) in result.mesh.colors; the texture stays in the result too.
  bool vertex_colors = false;
};

struct SinglePhotoResult {
  Mesh mesh;                        // with its atlas and one material: the embedded PNG texture
  Image texture;                    // 8-bit sRGB
  LandmarkFit fit;
  PhotoTextureReport report;
  bool unwrapped = false;
  bool refined = false;
  SubdivideReport refine;
  // Landmarks the fitted camera sees through the surface (a swapped pair that still fits): an error
  // with fewer than 6 landmarks, a warning with more. An RMS over 2% of the photo's diagonal is a
  // warning naming the worst landmark.
  std::vector<size_t> hidden_landmarks;
  std::vector<std::string> warnings;  // whole lines, naming the input: exact fit, no UVs to keep, the photo stage's
};

// One material for a photo-textured mesh, used by every segment: base colour = `texture` embedded
// as PNG ("photo_texture.png"), or the vertex colours when `texture` is null. Clears face_chart.
void set_photo_material(Mesh& mesh, const Image* texture);

// What errors name: the mesh (no faces), the photo (under 8x8), the landmarks (every
// fit_landmark_camera error, and hidden landmarks).
struct SinglePhotoNames {
  std::string mesh, photo, landmarks;
};

// `mask` may be empty. Throws texforge::Error (one line, naming the input at fault).
SinglePhotoResult texture_from_landmarks(Mesh mesh, const Image& photo, const Image& mask,
                                         const std::vector<Landmark>& landmarks, const SinglePhotoOptions& options,
                                         const SinglePhotoNames& names, const ProgressCallback& progress = {});

}  // namespace texforge
