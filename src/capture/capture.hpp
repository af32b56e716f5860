// capture: shape from silhouette. Silhouettes from photos (given masks, or an automatic
// foreground/background split for a plain dark background), the visual hull carved from them,
// and its watertight surface.
//
//   Image m = segment_silhouette(photo);                       // 1 channel, 255 = object
//   Mesh hull = visual_hull({{camera, m}, ...}, HullOptions{});  // closed two-manifold
//
// Visual hull (Laurentini 1994): the largest shape whose projection into every calibrated view
// lies inside that view's silhouette. Method:
//  1. bounding box: the point nearest to every camera's optical axis, a box the cameras' fields
//     of view can hold around it, carved coarsely; the box of what survives (+ 2 voxels) is the
//     grid's box;
//  2. a regular grid of sample points (the `voxel` spacing) labelled inside/outside by an
//     adaptive octree: each cell is projected conservatively (the projected centre and the
//     largest distance to a projected corner, + 1 pixel) and decided in every view at once by the
//     silhouette's two distance transforms (distance to the nearest outside / inside pixel);
//     cells that are neither all inside nor all outside in some view split into 8 down to
//     2-voxel cells, whose points are tested exactly (one pixel lookup per view); TBB parallel
//     over blocks, deterministic;
//  3. surface: marching tetrahedra over the Kuhn (6-tetrahedra) split of every grid cell. The
//     zero set of a piecewise-linear field on a simplicial complex is a closed two-manifold, so
//     the mesh is watertight and manifold by construction, with no case table. Each vertex sits
//     on a grid edge whose ends disagree, moved onto the silhouette boundary by bisection with the
//     exact point test (`refine_steps` halvings).
// The cell test is exact for pinhole cameras (a box's image lies in its corners' convex hull);
// with lens distortion it is approximate, the 1.5 pixel margin covering mild distortion (the
// point tests, and so the surface, always use the exact camera model).
// A point that projects outside a view's image is not carved by that view (objects may leave
// the frame in some photos), but a point must lie inside at least `min_views` images to stay.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/camera.hpp"
#include "core/image.hpp"
#include "core/math.hpp"
#include "core/mesh.hpp"
#include "core/progress.hpp"

namespace texforge {

// Foreground segmentation for a product on a plain background.
//  1. background model per view: the border's colours clustered by k-means
//     (`background_clusters` centres, so a gradient sweep or cloth with folds is modelled), or a
//     clean background plate (a photo of the empty scene, same size) when given;
//  2. a feature that is low on the background: for a dark background (the border's median
//     colour has Y <= 128, no plate), luminance Y = 0.2126 R + 0.7152 G + 0.0722 B (on the
//     stored sRGB values, 0..255); else the largest per-channel difference from the nearest
//     background centre (or from the plate's pixel);
//  3. threshold: `threshold` if >= 0; else, dark background: Otsu's (the split of Y's histogram
//     that maximizes the between-class variance) times `threshold_scale` (< 1: conservative,
//     keeps dark shadows on the object, as a visual hull must never cut the object); light
//     background or plate: max(10, 2 x the 99th percentile of the border's feature), just above
//     the background's own noise (white products with dark details make Otsu split the wrong modes);
//  4. shadows (`shadows`, backgrounds with Y >= 40 only): a foreground pixel darker than its
//     background colour (Y ratio in [shadow_min_ratio, shadow_max_ratio]) with the same
//     chromaticity (normalized rgb within `shadow_chroma`) and a weak luminance gradient (Sobel
//     magnitude / 8 below `shadow_gradient`, on a 5x5 box-filtered copy), grown 3 pixels along
//     the object's rim; a connected region of such pixels is background only when it fades into
//     the background (mean relative luminance step to the background pixels next to it at most
//     `shadow_edge`: a grey part of the object ends at a step);
//  5. morphology: closing by a disk of `close_radius` pixels (bridges dark creases and shadow
//     cracks), then opening by `open_radius` (removes specks);
//  6. components: the largest 8-connected foreground component and every other one of at least
//     `min_component_fraction` of its area are kept;
//  7. holes (background regions that do not reach the border): `fill_holes` all: filled; none:
//     kept; automatic: kept when the region looks like the background (its median feature at
//     most the border's 95th percentile x 1.5 + 4, or its pixels are mostly shadow) and is at least
//     `hole_min_fraction` of the object's area, filled otherwise (a dark crease in the object);
//  8. `segmenter` grabcut: cv::grabCut initialised from the mask at a reduced resolution (longest
//     side `grabcut_size`): definite background = a border band, definite foreground = the mask
//     eroded, probable foreground / background the rest as the mask says; then upsampled,
//     the boundary band snapped to the full-resolution mask of step 5, and steps 6-7 redone.
enum class HoleFill : uint8_t { automatic, all, none };
enum class Segmenter : uint8_t { basic, grabcut };

struct SilhouetteOptions {
  int threshold = -1;                  // 0..255 on the feature; -1 = Otsu
  double threshold_scale = 0.75;
  int close_radius = 4;
  int open_radius = 1;
  double min_component_fraction = 0.05;
  HoleFill fill_holes = HoleFill::automatic;
  double hole_min_fraction = 0.005;    // automatic: smaller enclosed regions (share of the object's area) are filled
  int background_clusters = 3;         // k-means centres of the border colours (1..8)
  bool shadows = true;
  double shadow_min_ratio = 0.3, shadow_max_ratio = 0.9, shadow_chroma = 0.012, shadow_gradient = 12;
  double shadow_edge = 0.15;           // a shadow region's largest mean relative step to the background next to it
  bool chroma = true;                  // light background, no plate: also object where the colour (not the brightness) differs
  int chroma_threshold_min = 4;        // on 64 x the colour difference / luminance
  Segmenter segmenter = Segmenter::basic;
  int grabcut_iterations = 3;
  int grabcut_size = 320;
};

// What each pixel of a silhouette is and why (segment_silhouette's `labels`, 1 channel 8-bit).
enum SilhouetteLabel : uint8_t {
  kLabelBackground = 0,
  kLabelObject = 1,
  kLabelHoleKept = 2,         // enclosed background kept as background (a through-hole)
  kLabelShadow = 3,           // removed as a shadow
  kLabelGrabcutRemoved = 4,   // in the automatic mask, removed by GrabCut
  kLabelInconsistent = 5,     // removed by the multi-view consistency: the other views' hull is empty there
  kLabelGrabcutAdded = 6,     // added by GrabCut (object)
};

struct SilhouetteReport {
  int threshold = 0;                   // the threshold used (after threshold_scale)
  int otsu_threshold = -1;             // Otsu's threshold before scaling (-1 when not computed)
  uint32_t components = 0, components_kept = 0;
  double foreground_fraction = 0;
  bool light_background = false;       // the feature was the distance from the background model
  bool plate = false;                  // a background plate was used
  uint32_t background_clusters = 0;
  // Pixels removed / kept and why (counts of the photo's pixels; fractions = count / pixels).
  uint64_t pixels = 0;
  uint32_t holes_kept = 0, holes_filled = 0;  // enclosed background regions
  uint64_t hole_pixels_kept = 0, hole_pixels_filled = 0;
  uint64_t shadow_pixels = 0;          // removed as shadow (and not object in the end)
  uint64_t grabcut_removed = 0, grabcut_added = 0;
  // Multi-view consistency (apply_view_consistency): silhouette pixels the other views' hull
  // leaves empty, removed / kept because strongly object.
  uint64_t inconsistent_pixels = 0, inconsistent_kept = 0;
  uint32_t holes_filled_by_views = 0;  // kept holes the other views' hull fills (fill_holes_seen_by_others)
  uint64_t hole_pixels_filled_by_views = 0;
  int chroma_threshold = -1;           // the chromaticity feature's threshold (-1 when not used)
  uint64_t chroma_pixels = 0;          // object by chromaticity only (before shadows and morphology)
  double seconds = 0;
};

// A 1-channel 8-bit mask (255 = object, 0 = background) of the photo's size. `plate`: an optional
// clean background photo of the same size (8-bit, 1-4 channels). `labels`: optional, receives a
// SilhouetteLabel per pixel. Throws texforge::Error for an empty or non-8-bit photo, or a plate of
// another size.
// `strong`: optional, receives 255 where the pixel is strongly object (light background: its
// colour differs from the backdrop's by 2 x the chromaticity threshold, or it is brighter than the
// nearest backdrop colour by 2 x the threshold; dark background: luminance above 2 x the
// threshold; plate: 3 x), 0 elsewhere.
Image segment_silhouette(const Image& photo, const SilhouetteOptions& options = {}, SilhouetteReport* report = nullptr,
                         const Image* plate = nullptr, Image* labels = nullptr, Image* strong = nullptr);

// Multi-view consistency of one segmented view (issue 13). `projection`: the visual hull of all
// views rasterized into this view (mesh_mask, capture/checks.hpp); inside this view's silhouette
// it is the hull of the other views' silhouettes seen from here, since this view's own cone
// contains everything it covers. A silhouette pixel farther than `margin` pixels from the
// projection is one the other views say is empty: background (labels: kLabelInconsistent),
// unless `strong` (may be empty) marks it strongly object: then kept, and counted as
// inconsistent_kept (a view that sees clearly object where others carve: a sign that another
// view lost part of the object). The hull itself does not change (it is already inside the
// projection); the mask does, and so the texture's masks and what --save-masks shows.
void apply_view_consistency(Image& mask, Image* labels, const Image& projection, const Image& strong, int margin,
                            SilhouetteReport& report);

// A colour-coded picture of the labels over the dimmed photo: object its own colour, kept holes
// blue, shadow yellow, removed by GrabCut magenta, removed by the multi-view consistency red,
// added by GrabCut green, background dark grey.
Image silhouette_debug_image(const Image& photo, const Image& labels);

// The mask grown by a disk of `radius` pixels (a conservative silhouette); radius <= 0 copies it.
Image dilate_mask(const Image& mask, int radius);

struct SilhouetteView {
  Camera camera;
  Image mask;  // 1 channel 8-bit of the camera's size; >= 128 = object
};

// Multi-view consistency, the other way (issue 13): per view, the coarse hull of the other views'
// silhouettes seen from it. A grid of `resolution` cells along the longest side of the box
// [box_min, box_max]; each grid point counts the views it projects into and the views whose
// silhouette it falls outside of (those carve it); for view i the points in >= min_views images
// (counting i) that no view carves, or only view i, splatted into view i as disks of the cell's
// projected size x 0.6. Views listed in `which` only (others get an empty image). 1 channel
// 8-bit images of each camera's size, 255 = the other views leave something there.
std::vector<Image> others_hull_masks(const std::vector<SilhouetteView>& views, const std::vector<size_t>& which, Vec3d box_min,
                                     Vec3d box_max, int resolution, int min_views);

// A segmented view's kept holes (labels kLabelHoleKept, 8-connected regions) of which at least
// `share` lies inside `others` (others_hull_masks): the other views see something there, so it is
// not a through-hole but a part of the object this view lost: filled (mask 255, label
// kLabelObject), counted in holes_filled_by_views / hole_pixels_filled_by_views. Returns the
// regions filled.
uint32_t fill_holes_seen_by_others(Image& mask, Image& labels, const Image& others, double share, SilhouetteReport& report);

struct HullOptions {
  double voxel = 0;      // grid spacing in world units; 0 = from `accuracy`, else from `resolution`
  double accuracy = 0;   // target surface accuracy in world units: the grid spacing (voxel = accuracy); 0 = unused
  int resolution = 160;  // grid cells along the box's longest side when voxel and accuracy are 0
  int refine_steps = 6;  // bisection halvings of each surface vertex along its grid edge
  int min_views = 0;     // images a kept point must project into; 0 = three quarters of the views (at least 1)
};

struct HullReport {
  double voxel = 0;
  Vec3d box_min{}, box_max{};
  int cells[3] = {0, 0, 0};
  uint64_t octree_cells = 0;    // cells classified by the conservative test
  uint64_t exact_points = 0;    // grid points tested exactly
  uint64_t inside_points = 0;
  double volume = 0;            // enclosed volume of the surface mesh
  uint32_t vertices = 0, faces = 0;
  double seconds_carve = 0, seconds_surface = 0;
};

// The visual hull's surface: a closed, two-manifold, outward-oriented triangle mesh (several
// components when the silhouettes make several). Throws texforge::Error when there are no views,
// a mask's size differs from its camera's, or nothing survives carving.
Mesh visual_hull(const std::vector<SilhouetteView>& views, const HullOptions& options = {}, HullReport* report = nullptr,
                 const ProgressCallback& progress = {});

// Photo-consistency refinement of the visual hull (space carving with visibility: Kutulakos &
// Seitz 2000, "A theory of shape by space carving"; Seitz & Dyer 1999, voxel colouring). The
// silhouettes cannot see concavities (a bowl's inside, the notch of a box): the hull fills them.
// Starting from the hull's inside grid points (hull_grid, the same grid as visual_hull), repeat:
//  1. the surface voxels (inside points with an outside 6-neighbour) and their outward normals
//     (the mean direction to the outside points within 2 voxels);
//  2. per view a z-buffer of the surface voxels, each splatted as a disk of 0.75 x its projected
//     spacing: a voxel is seen by a view when it is within one voxel of that view's nearest
//     depth, faces the camera (cos > min_cos) and its colour window (2w+1 pixels square, w the
//     voxel's projected half spacing, clamped to [window, max_window]) lies inside the image and
//     the view's silhouette;
//  3. per voxel the window mean colours of the views that see it, each divided by its view's
//     exposure gain (per channel: the median, over the first pass's voxels, of the view's colour
//     over the voxel's median colour); each view's distance to their per-channel median colour is
//     divided by the difference that view tolerates: noise_factor x its image noise (Immerkaer's
//     Laplacian-difference estimator, from the median inside the silhouette; at least 1) +
//     texture_factor x the window's colour gradient x the projected voxel x (0.5 + tan of the
//     view angle) (a grid point up to half a voxel off the true surface sees a point slid along
//     it by that much); the voxel's inconsistency is the rank-`robust_fraction` ratio (so a
//     minority of views, a specular highlight, cannot carve);
//     a voxel that a view sees within max(1.5 pixels, its projected spacing) of the silhouette's
//     border, where the solid along the ray is under 3 voxels thick (the farthest splat's depth
//     minus the nearest), is a rim voxel: it makes that silhouette and is never carved;
//  4. voxels seen by >= min_views views whose spread exceeds the threshold are carved, the most
//     inconsistent first, each only if it is a simple point of the Kuhn (Freudenthal)
//     triangulation the surface is meshed on: its inside and its outside neighbours (14) are
//     each non-empty and connected in its link. So carving never changes the topology (no
//     tunnel through a thin wall, no piece cut off; a hole the silhouettes did not show stays
//     closed);
// until no voxel is carved or after max_iterations. The surface is then meshed by the hull's
// marching tetrahedra (closed two-manifold by construction), vertices bisected onto the
// silhouette boundary where it is the hull's and placed at the grid edge's middle where carved.
// Colours only tell surfaces apart where they are textured: a uniform concavity stays filled.
struct CarveOptions {
  int max_iterations = 48;      // 0 = no refinement (the visual hull)
  int window = 1;               // smallest half size of the colour window, pixels
  int max_window = 3;           // largest
  double noise_factor = 3;      // tolerance, in units of the image noise (sRGB 0..255) ...
  double texture_factor = 0.4;  // ... plus this x gradient x projected voxel x (0.5 + tan angle)
  double robust_fraction = 0.75;
  int min_views = 2;            // voxels seen by fewer views are never carved
  double min_cos = 0.2;         // a view sees a voxel only when cos(normal, direction to it) > this
};

struct CarveReport {
  int iterations = 0;           // passes that carved something (+ the last one that did not)
  bool converged = false;       // stopped because nothing was inconsistent any more
  uint64_t inside_before = 0, inside_after = 0;  // inside grid points
  uint64_t carved = 0;          // grid points carved (net of those filled back)
  uint64_t filled = 0;          // carved points filled back (one-voxel pits and cracks)
  uint64_t kept_topology = 0;   // inconsistent voxels left because carving them would change the topology (last pass)
  uint64_t unseen = 0;          // surface voxels seen by < min_views views (last pass)
  uint64_t rim = 0;             // surface voxels kept as a silhouette's rim (last pass)
  uint64_t surface_voxels = 0;  // of the last pass
  double volume_before = 0, volume_after = 0;  // inside points x voxel^3 (world units cubed)
  double noise = 0;             // mean image noise (sRGB 0..255)
  double seconds = 0;
};

// The photo-consistent refinement of the visual hull: a closed, two-manifold, outward-oriented
// mesh (hull_report as visual_hull's, for the refined surface). photos[i] is the 8-bit sRGB RGB
// or RGBA photo of views[i] (its camera's size). Throws texforge::Error as visual_hull does, and
// when the photos do not match the views.
Mesh refine_hull(const std::vector<SilhouetteView>& views, const std::vector<const Image*>& photos, const HullOptions& hull = {},
                 const CarveOptions& carve = {}, HullReport* hull_report = nullptr, CarveReport* carve_report = nullptr,
                 const ProgressCallback& progress = {});

// Presets of capture `--carve`: "none" (max_iterations 0), "fast", "quality". Throws texforge::Error
// naming the option for any other name.
CarveOptions carve_preset(const std::string& name);

// Enclosed volume of a closed, consistently oriented mesh (divergence theorem; positive when the
// triangles are counter-clockwise seen from outside).
double enclosed_volume(const Mesh& mesh);

}  // namespace texforge
