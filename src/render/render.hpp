// texforge render: a CPU rasterizer for headless snapshots, turntable contact sheets and tests.
//
// render(mesh, camera, textures, options) draws a Mesh through a core Camera into an RGBA8 sRGB
// Image. It is a classic z-buffer rasterizer, built to be exact where tests look:
//  - Projection is the camera's pinhole (fx fy cx cy, R t; the centre of the top-left pixel at
//    (0.5, 0.5)). Lens distortion (k1 k2 p1 p2 k3) is IGNORED: the image is the undistorted pinhole
//    image of the same camera. Undistort a photo before comparing it with a rendering of a
//    camera that has distortion.
//  - Vertices are snapped to 1/256 pixel and edge functions are evaluated in exact integer
//    arithmetic with the top-left fill rule: a sample on an edge shared by two triangles belongs
//    to exactly one of them, so a closed tessellation has no cracks and no double hits.
//  - Triangles are clipped (Sutherland-Hodgman, in camera space) against a near plane and a guard
//    band around the image, so geometry behind or beside the camera is handled exactly.
//  - Attributes (uv, normal, colour) and depth are interpolated perspective-correctly (screen-space
//    barycentrics weighted by 1/z). The nearest surface wins; exact depth ties keep the triangle
//    with the lower index.
//  - Samples per pixel 1 (the pixel centre), 4 (rotated grid) or 16 (4x4 grid); every sample is
//    shaded and the pixel is their mean in linear light. Alpha = the fraction of samples covered.
//  - Deterministic: the image is a function of the inputs only (the image is cut into tiles that
//    are drawn in parallel, each tile drawing every triangle in index order).
//
// Colour conventions: textures and vertex colours are sRGB-encoded (unless an Image says
// ColorSpace::linear); filtering and averaging happen in linear light; the output is sRGB.
// Texture lookups are bilinear with repeat wrapping, v OBJ-style (row 0 = v 1); minified
// textures are filtered trilinearly through a mip chain (2x2 box filter in linear light; the
// level from the sample footprint, one sample spacing = 1/sqrt(samples) pixel), isotropic: a
// surface seen at a grazing angle blurs along its short axis too.
//
// World convention of the orbit helpers: y is up. Azimuth 0 puts the camera on the +z side of
// the object looking towards -z; azimuth grows counter-clockwise seen from above (+90 = on +x).
// Elevation > 0 lifts the camera above the object, looking down (clamped to +-89.9 degrees).
#pragma once

#include <cstdint>
#include <vector>

#include "core/camera.hpp"
#include "core/image.hpp"
#include "core/mesh.hpp"

namespace texforge {

enum class Shading : uint8_t {
  textured,  // unlit base colour: texture x material factor, else vertex colours, else `shaded`
  shaded,    // Lambert + ambient on a grey (or material factor) albedo, two-sided
  normals,   // world-space unit normal n as colour (n + 1) / 2 (sRGB-encoded values)
  mask,      // white object (coverage in alpha; over the background when opaque)
  lit,       // the textured base colour lit like `shaded` (Lambert + ambient), with the material's
             // tangent-space normal map (glTF convention) perturbing the normal where it has one:
             // tangents are the mesh's when present, else compute_tangents (MikkTSpace, the frame
             // texforge bake writes its normal maps in); and its occlusion map (red channel,
             // x strength) multiplying the ambient term. Previews a bake.
};

struct RenderOptions {
  Shading shading = Shading::textured;
  int samples = 1;                      // per pixel: 1, 4 or 16 (anything else throws)
  bool mipmaps = true;                  // trilinear texture filtering of minified textures
  Vec3f background{1.f, 1.f, 1.f};      // sRGB-encoded RGB in [0,1]
  bool transparent = false;             // background alpha 0 and RGB = the object colour alone
  // Shaded: a directional light. Headlight: from the camera, a little above and to the left of
  // its view direction (so shapes read); otherwise `light_direction` (world, pointing from the
  // surface towards the light).
  bool headlight = true;
  Vec3f light_direction{0.3f, 1.f, 0.5f};
  float ambient = 0.2f;                 // fraction of albedo lit regardless of the light
  bool cull_backfaces = false;          // skip triangles facing away from the camera
  // Near clipping plane (camera z, world units); 0 = 1e-5 x the farthest vertex depth.
  double near = 0;
};

struct RenderReport {
  uint64_t pixels_covered = 0;          // pixels with any sample on the object (alpha > 0)
  double coverage = 0;                  // sum of alpha over pixels, in pixels
  uint64_t triangles_drawn = 0;         // screen triangles after clipping and culling
  uint64_t triangles_clipped = 0;       // source triangles that needed clipping
  bool textured = false;                // Shading::textured drew a texture or vertex colours
  double seconds = 0;
};

// Renders `mesh` through `camera` at camera.width x camera.height, returning an RGBA8 sRGB image
// (ColorSpace::srgb, 4 channels, row 0 = top). RGB is the shaded object composited over the
// background in linear light (or, when transparent, the object's mean colour over its covered
// samples); alpha is the sample coverage. `textures` are the decoded images of mesh.textures, in
// the same order (entries may be empty: that material is then untextured; u8, u16 or f32 with
// 1-4 channels). Material per face: segments[face_segment[f]].material; its base_color factor is
// a linear multiplier (glTF's meaning). Normals: the mesh's per-corner normals when present,
// otherwise compute_normals (angle-weighted, smooth).
// Throws texforge::Error for an invalid camera size, samples not in {1,4,16}, or a mesh that
// fails validate().
Image render(const Mesh& mesh, const Camera& camera, const std::vector<Image>& textures = {},
             const RenderOptions& options = {}, RenderReport* report = nullptr);

// Several views of one mesh: textures are converted and normals computed once. reports (when
// given) gets one entry per camera; the first includes the shared setup time.
std::vector<Image> render_views(const Mesh& mesh, const std::vector<Camera>& cameras,
                                const std::vector<Image>& textures = {}, const RenderOptions& options = {},
                                std::vector<RenderReport>* reports = nullptr);

// What each pixel centre sees (one sample per pixel, no shading): the nearest face (kNoFace for
// none), its camera depth z (0 for none) and the perspective-correct barycentrics b1, b2 of the
// hit point on that face (b0 = 1 - b1 - b2). Row-major, row 0 = top. For visibility and tests.
struct FaceBuffer {
  static constexpr uint32_t kNoFace = 0xffffffffu;
  int width = 0, height = 0;
  std::vector<uint32_t> face;
  std::vector<float> depth, b1, b2;
};
FaceBuffer render_faces(const Mesh& mesh, const Camera& camera, const RenderOptions& options = {});

// For every sample (options.samples per pixel, row-major pixels, samples in pattern order) the
// number of screen triangles covering it, ignoring depth: on a closed, non-overlapping
// tessellation every sample inside its outline counts exactly 1 (the fill rule's contract).
std::vector<uint32_t> coverage_counts(const Mesh& mesh, const Camera& camera, const RenderOptions& options = {});

// A pinhole camera looking at the centre of `bounds` from (azimuth, elevation) (see the world
// convention above), image width x height, vertical field of view fov_deg (fx = fy, principal
// point at the image centre), no distortion; camera x is horizontal (image up = world up
// projected). Its distance from the centre is distance_factor x the fitting distance: the
// distance at which the bounds' 8 corners just fit in the image seen from this direction (one
// of them on the border). Throws for a non-positive size or factor, or fov outside (0, 180).
Camera orbit_camera(const Bounds& bounds, double azimuth_deg, double elevation_deg, double distance_factor,
                    int width, int height, double fov_deg);

// `count` orbit cameras at azimuths 0, 360/count, 2*360/count, ... and one elevation, all at the
// same distance (distance_factor x the largest fitting distance over the views), so the object
// keeps its size from frame to frame as on a real turntable.
std::vector<Camera> turntable_cameras(const Bounds& bounds, int count, double elevation_deg, double distance_factor,
                                      int width, int height, double fov_deg);
// Several rings (a camera rig at several heights): `count` azimuths per elevation, ring after
// ring, all at one distance (the largest fitting distance over every view).
std::vector<Camera> turntable_cameras(const Bounds& bounds, int count, const std::vector<double>& elevations_deg,
                                      double distance_factor, int width, int height, double fov_deg);

// Tiles `images` (all the same size) into a grid of `columns` columns, row-major, on `background`
// (sRGB; alpha of the cells is kept when every image has 4 channels). 0 columns = ceil(sqrt(n)).
Image contact_sheet(const std::vector<Image>& images, int columns = 0, Vec3f background = {1.f, 1.f, 1.f});

}  // namespace texforge
