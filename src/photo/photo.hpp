// Photo texturing: a colour texture on a mesh's UV atlas from calibrated photos.
//
// Pipeline (after Waechter et al. 2014, "Let there be color!"): per face and photo, visibility
// (in front, inside the image and the photo's mask, not occluded: Embree rays to the camera) and
// a quality (the face's projected area in pixels); photo-consistency outlier rejection (views
// whose colour for a face disagrees with the consensus: occluders, highlights); one view per
// face, chosen by an MRF (data term: 1 - quality / the face's best quality; Potts seam term)
// solved by alpha-expansion with Boykov-Kolmogorov max-flow, or by the editable-texture rule
// (most frontal view, border faces with a colour jump re-assigned to an in-between view); global
// seam levelling (per vertex and view colour offsets, sparse least squares, so both sides of
// every seam agree); then every texel is sampled from its face's photo through the exact camera
// model (bilinear, linear light) plus the interpolated offset. Unseen texels get the fill that
// PhotoTextureOptions::unseen_fill says; gutters take the nearest seen texel's colour.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "core/camera.hpp"
#include "core/image.hpp"
#include "core/mesh.hpp"
#include "core/progress.hpp"

namespace texforge {

struct PhotoView {
  std::string name;
  Camera camera;
  Image image;  // 8-bit sRGB, RGB or RGBA, the camera's size
  Image mask;   // optional, 1 channel 8-bit, the image's size: pixels < 128 are ignored
  // Optional, instead of `image` and `mask`: decodes them on demand (the same contract; mask may
  // stay empty). texture_from_photos then calls it twice per view (visibility, then to keep only
  // the crop that the view's selected faces use) and holds at most two full photos at a time, so
  // memory does not grow with the number of photos. Errors it throws propagate.
  std::function<void(Image& image, Image& mask)> load;
};

enum class ViewSelection : uint8_t { mrf, angle };

// What texels of faces no photo sees get. atlas: the nearest seen texel in the atlas (the
// gutter dilation: stretched pixels, possibly from an unrelated chart next in UV space);
// surface: the nearest seen colour along the surface (multi-source Dijkstra over the mesh's edges
// from the vertices of seen faces, seeded with those faces' mean colours, then harmonic smoothing
// of the unseen vertices' colours; per texel the barycentric blend of its face's vertices);
// color: `fill_color`.
enum class UnseenFill : uint8_t { atlas, surface, color };

struct PhotoTextureOptions {
  int resolution = 2048;                     // texture width and height
  int samples = 4;                           // sub-texel samples per texel (a square)
  ViewSelection selection = ViewSelection::mrf;
  float smoothness = 1.0f;                   // Potts weight per seam edge (data costs are in [0,1])
  float min_cos = 0.1f;                      // views seeing a face more obliquely are not used
  bool normalize_exposure = true;            // per-photo gain + bias per channel towards the consensus
  bool outlier_rejection = true;
  bool level_seams = true;
  int seam_blend = -1;                       // local seam blending strip, texels (-1: resolution / 512, min 2; 0: off)
  float border_threshold = 0.08f;            // angle rule: colour jump (linear RGB) that moves a border face
  int padding = -1;                          // gutter texels (-1: fill the whole background)
  UnseenFill unseen_fill = UnseenFill::atlas;
  Vec3f fill_color{0.5f, 0.5f, 0.5f};        // sRGB in [0, 1], for UnseenFill::color
};

struct PhotoTextureReport {
  uint32_t faces = 0, faces_unseen = 0;
  uint32_t seam_edges = 0;                   // edges between faces of different views
  uint32_t rejected_candidates = 0;          // (face, view) pairs removed as outliers
  std::vector<uint32_t> faces_per_view;
  uint64_t texels = 0, texels_unseen = 0;    // covered texels, and those on unseen faces
  double area = 0, area_unseen = 0;          // surface area, and that of the unseen faces (mesh units^2)
  std::vector<uint32_t> face_view;           // per face: 1 + the view its texels come from; 0 = seen by no photo
  double energy_initial = 0, energy_final = 0;
  uint64_t texels_blended = 0;               // texels changed by local seam blending
  double seconds_visibility = 0, seconds_selection = 0, seconds_leveling = 0, seconds_texture = 0, seconds_blending = 0;
  std::vector<std::string> warnings;
};

// The texture (8-bit sRGB RGB, resolution^2) for `mesh`'s UVs. Throws texforge::Error when the
// mesh has no UVs or triangles, there are no views, an image is empty or its size differs from
// its camera's, a camera is not finite, or no face is seen by any view.
Image texture_from_photos(const Mesh& mesh, const std::vector<PhotoView>& views, const PhotoTextureOptions& options,
                          PhotoTextureReport* report = nullptr, const ProgressCallback& progress = {});

// Single-photo mode (a face or a frontal object photographed once, no calibration): a camera
// from >= 3 correspondences between 3D points (e.g. mesh vertices) and pixels (texforge's pixel
// convention: the centre of the top-left pixel is (0.5, 0.5)).
//  orthographic: scaled orthographic projection x = s * R_2x3 * X + t (>= 3 points; with 3 the
//                nearest similarity to the affine fit), held as a pinhole camera 10^5 bounding
//                diagonals away (projection within ~1e-5 of the model's);
//  perspective:  normalized DLT (>= 6 points in general position), K R [I | -C] by RQ
//                decomposition; skew is dropped (reported in the fit's error);
//  automatic:    perspective with >= 6 points when its error is below the orthographic fit's,
//                orthographic otherwise.
struct Landmark {
  Vec3d point;
  Vec2d pixel;
  // The surface's outward unit normal at `point`, or (0, 0, 0) when unknown. With normals the fit
  // tells a view of the surface's front from its mirror image (3 points fit a scaled orthographic
  // camera exactly both ways) and rejects a fit that sees the surface from behind.
  Vec3d normal{0, 0, 0};
};
enum class LandmarkModel : uint8_t { automatic, orthographic, perspective };
struct LandmarkFit {
  Camera camera;
  bool orthographic = false;
  double rms_px = 0;                  // reprojection error of the landmarks through `camera`
  std::vector<double> residual_px;    // per landmark
  // Leave-one-out: each landmark predicted by the same model fitted to the others, RMS over them;
  // -1 when the others are too few (a 3-point orthographic or 6-point perspective fit is exact, so
  // rms_px says nothing there: the facing check is what remains).
  double loo_rms_px = -1;
  // Mean cosine between the landmarks' normals and their directions to the camera: 1 = seen head
  // on, < 0 = from behind; 0 when no landmark has a normal.
  double facing = 0;
};
// Throws texforge::Error (one line) for fewer than 3 landmarks (6 for perspective), non-finite
// values, a pixel outside the width x height photo, two landmarks on one point or one pixel,
// degenerate (collinear / coplanar-for-DLT) configurations, a mirrored camera (a reflection: the
// correspondences' handedness disagrees, e.g. left and right swapped), points behind the camera,
// or, with normals, a camera that sees the surface from behind.
LandmarkFit fit_landmark_camera(const std::vector<Landmark>& landmarks, int width, int height,
                                LandmarkModel model = LandmarkModel::automatic);

}  // namespace texforge
