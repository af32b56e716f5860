// unwrap: cut a mesh into charts, flatten each chart, pack the charts into an atlas, and measure
// the distortion of any UV layout.
//
//   Mesh m = io::read_mesh("in.obj");
//   UnwrapReport r = unwrap(m, UnwrapOptions{});   // fills m.uv and m.face_chart
//   DistortionReport d = measure_distortion(m);    // the same numbers for any mesh with UVs
//
// Contract of unwrap(): every triangle gets UVs inside [0,1]^2 (inside UDIM tile k for atlas k
// when PackOptions::max_atlases > 1 is needed); every chart keeps the surface's
// winding (counter-clockwise triangles stay counter-clockwise in UV: no mirrored charts); no
// triangle is flipped and no two triangles overlap in UV. Charts that a method cannot flatten that
// way are flattened again with a robust method or split until they can.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/mesh.hpp"
#include "core/image.hpp"
#include "core/progress.hpp"

namespace texforge {

// Flattening methods (texforge unwrap --method NAME). All take a disk-topology chart.
enum class FlattenMethod {
  abf,          // ABF++ angle-based flattening, UVs rebuilt from the angles
  linear_abf,   // linearized ABF (Zayer et al. 2007)
  lscm,         // least-squares conformal maps, two pinned vertices
  dcp,          // discrete conformal (cotangent Dirichlet - area), natural boundary
  authalic,     // discrete authalic (area-preserving) map, free boundary
  harmonic,     // cotangent weights, boundary fixed on a circle by arc length
  tutte,        // uniform weights, boundary on a circle
  floater,      // shape-preserving weights, boundary on a circle
  mean_value,   // mean-value weights, boundary on a circle
  stretch,      // stretch-minimizing iterations (Sander et al.) from a Floater start
  arap,         // as-rigid-as-possible, local/global from LSCM
  slim,         // symmetric Dirichlet, locally injective (SLIM) from Tutte
  planar,       // orthographic projection onto an axis or the best-fit plane
  perspective,  // projection from an eye point
};

// Name <-> method ("abf", "linear-abf", "mean-value", ...). parse returns nullopt on unknown names.
std::optional<FlattenMethod> parse_flatten_method(std::string_view name);
std::string_view flatten_method_name(FlattenMethod m);
std::vector<std::string_view> flatten_method_names();

struct ChartOptions {
  enum class Source {
    automatic,  // region growing on normal deviation, planarity and compactness
    segments,   // one block per Mesh segment (OBJ group/material, PLY label); charts cut inside
    seams,      // keep the mesh's existing UV charts (seams), recompute the UVs
  };
  Source source = Source::automatic;
  double max_normal_deviation_deg = 60.0;  // a chart's faces stay within this cone of its mean normal
  double max_stretch = 1.005;              // a chart whose L2 stretch exceeds this is split
  double max_angle_rms_deg = 1.5;          // split charts whose corner angle RMS exceeds this (0 = no limit)
  uint32_t merge_rounds = 5;               // rounds of merging neighbour charts whose union flattens well
  uint32_t min_chart_faces = 8;            // smaller charts are merged into a neighbour when possible
  // Source::segments: a segment part stays one chart when it is a disk (or a cylinder-like part
  // opened by shortest cuts between its boundary loops) whose flattening is injective and within
  // this corner angle RMS; otherwise it is split in two along a straightened border, recursively.
  // 0 = no angle limit. max_stretch and max_angle_rms_deg do not apply there.
  double segment_max_angle_rms_deg = 4.0;
  // --charts segments: and within this L2 stretch (after area normalization), so that texel
  // density stays even across a chart (a conformal map of a body with legs shrinks the legs
  // many times over); 0 = no stretch limit.
  double segment_max_stretch = 1.25;
  // Source::automatic: when the packed charts cover less than half of the atlas, charts longer
  // than this (long side / short side of their minimum-area rectangle) are cut across their long
  // axis and packed again; the fuller packing is kept. 0 = never cut.
  double max_chart_aspect = 4.0;
};

struct FlattenOptions {
  FlattenMethod method = FlattenMethod::lscm;
  // planar: projection axis (0,0,0 = best-fit plane of each chart); perspective: eye point.
  Vec3d axis{0, 0, 0};
  Vec3d eye{0, 0, 0};
  uint32_t iterations = 0;  // iterative methods (abf, stretch, arap, slim); 0 = method default
};

struct PackOptions {
  uint32_t resolution = 1024;  // atlas width and height in texels
  double texel_density = 0;    // texels per mesh unit; 0 = as large as fits in max_atlases atlases
  uint32_t padding = 2;        // free texels between charts
  uint32_t max_atlases = 1;
  bool rotate = true;          // try the chart's principal orientation and 90 degree steps
};

struct UnwrapOptions {
  ChartOptions charts;
  FlattenOptions flatten;
  PackOptions pack;
};

// Distortion and packing numbers of a UV layout; definitions follow ../shared/tools/uvmetrics.py
// (angles over all non-degenerate corners; Sander et al. 2001 stretch after scaling the total UV
// area to the 3D area; overlaps by rasterizing at `raster_resolution`).
struct DistortionStats {
  uint32_t faces = 0;
  double angle_rms_deg = 0, angle_max_deg = 0;
  double l2_stretch = 1, linf_stretch = 1;
  double area_distortion = 0;  // area-weighted mean |log(A_uv / A_3d)|
  uint32_t flipped = 0;        // triangles whose UV orientation is the minority in their chart
  uint32_t mirrored_faces = 0; // faces of charts whose majority orientation is clockwise
  uint32_t degenerate_uv = 0;
};

// One chart's numbers: stretch and area are normalized over the chart alone (its UV area scaled to
// its 3D area); flips are the chart's minority orientation.
struct ChartReport {
  uint32_t id = 0;      // the Mesh::face_chart value, or the UV component's index
  uint32_t atlas = 0;   // 0: a Mesh does not record atlases
  int32_t segment = -1; // the Mesh::face_segment most of the chart's faces carry; -1 without segments
  DistortionStats stats;
};

struct DistortionReport {
  DistortionStats mesh;
  // Per chart, ascending id: grouped by Mesh::face_chart when it is set, by UV-connected
  // components otherwise. chart_count, mesh.flipped, mesh.mirrored_faces and the overlap rule
  // always use the UV-connected components (uvmetrics' "charts"), so they match the tool.
  std::vector<ChartReport> charts;
  uint32_t chart_count = 0;         // UV-connected components: faces sharing a pair of uv indices
  uint32_t raster_resolution = 2048;
  uint64_t overlap_texels = 0;
  double overlap_fraction = 0;
  double utilization = 0;           // covered texels / resolution^2
  double seam_ratio = 0;            // 3D length of UV seams / total 3D edge length
  bool uv_in_unit_square = true;
};

// Measures a mesh's UVs. Throws texforge::Error when the mesh has no UVs or raster_resolution is 0.
// Triangles with a non-finite UV count as UV-degenerate. Memory beyond the mesh: O(triangles) plus
// 5 bytes per texel. The report does not depend on the TBB thread count.
DistortionReport measure_distortion(const Mesh& mesh, uint32_t raster_resolution = 2048);

struct StageTime {
  std::string stage;
  double seconds = 0;
};

struct UnwrapReport {
  uint32_t charts = 0;
  uint32_t atlases = 0;
  double texel_density = 0;           // texels per mesh unit used by the packer
  uint32_t split_charts = 0;          // charts split because flattening was invalid or stretched
  uint32_t repaired_charts = 0;       // charts re-flattened by the fallback method
  uint32_t cut_charts = 0;            // segments mode: charts opened into a disk by cut paths
  uint32_t aspect_cuts = 0;           // charts added by cutting long charts (ChartOptions::max_chart_aspect)
  double max_chart_aspect = 1;        // the longest chart's long side / short side, after cuts
  double fill = 0;                    // chart area at the texel density / atlas area
  std::vector<uint32_t> chart_atlas;  // per chart: which atlas it is in
  std::vector<StageTime> times;
};

// Replaces mesh.uv and mesh.face_chart with a new atlas. With several atlases, atlas k is the UDIM
// tile k: its UVs are u in [k, k+1], v in [0, 1]. Throws texforge::Error for a mesh with no
// triangles. Non-manifold edges and vertices are cut; degenerate triangles get tiny charts of
// their own.
UnwrapReport unwrap(Mesh& mesh, const UnwrapOptions& options = {}, const ProgressCallback& progress = {});

}  // namespace texforge

namespace texforge {

struct LayoutOptions {
  bool transparent = true;  // RGBA on a transparent background, charts filled lightly; false: RGB on white, filled opaque
  bool wireframe = true;    // every triangle edge (as Blender's "export UV layout")
};

// The picture a texture artist edits on: every chart filled in a colour of its segment (or of its
// own when the mesh has no segments), the triangle wireframe, chart outlines in black, segment
// names at their centres. `size` x `size`, sRGB; RGBA (straight alpha) when options.transparent,
// RGB otherwise. Throws texforge::Error when the mesh has no UVs.
Image draw_uv_layout(const Mesh& mesh, int size, const LayoutOptions& options = {});

// A checkerboard with `squares` x `squares` cells and a colour ramp across it, so stretch,
// rotation and mirroring show on the model. RGB, sRGB.
Image checker_texture(int size, int squares);

}  // namespace texforge
