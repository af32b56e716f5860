// weather: weathered surfaces from one photo (../shared/papers/weathered-surface-rendering.txt).
//
//   photo --decompose_intrinsic--> albedo (RGB) + shading (grey)
//   shading --shape_from_shading--> height + tangent-space normal map
//   albedo + user seeds --weathering_degree_map--> a degree in [0,1] per pixel (0 clean, 1 weathered)
//   mesh + per-vertex degrees + that sample --synthesize_weathered--> baseColor / normal / height
//   textures on the mesh's UV atlas (degree-guided, seamless across chart borders)
//
// Conventions: images are texforge::Image (core/image.hpp), row 0 = top. Inputs in sRGB are
// linearized before any arithmetic; float outputs (albedo, shading, height, degree) are f32 in
// linear light. Normal maps are RGB8 tangent-space, glTF convention (+x right, +y up = towards
// row 0, +z out of the surface), encoded n * 0.5 + 0.5, the same as bake/.
// Every function throws texforge::Error with a one-line message on bad input (an empty image, a
// constant grey or black photo, seeds outside the image or all of one class, ...).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/image.hpp"
#include "core/math.hpp"
#include "core/mesh.hpp"
#include "core/progress.hpp"

namespace texforge {

// ---- 1. Intrinsic decomposition: photo = albedo x shading -------------------------------------
//   appgen   AppGen (Dong et al. 2011) as the paper implements it: intensity I = (r+g+b)/3 and
//            chroma rgb / I; in every W x W window the pixels of one chroma share one albedo
//            intensity and every chroma group shares the window's mean shading; alternation
//            (EM-like) between albedo intensity and shading. User strokes (optional) mark pixels
//            that break the local-albedo assumption.
//   retinex  Color Retinex (Grosse et al. 2009, "Ground truth dataset and baseline evaluations
//            for intrinsic image algorithms"): log-gradients classified as reflectance where the
//            chromaticity changes (or the gradient is large), integrated by least squares.
enum class IntrinsicMethod : uint8_t { appgen, retinex };
std::optional<IntrinsicMethod> parse_intrinsic_method(std::string_view name);
std::string_view intrinsic_method_name(IntrinsicMethod method);

struct IntrinsicOptions {
  IntrinsicMethod method = IntrinsicMethod::appgen;
  int window = 20;                 // appgen: W
  int iterations = 0;              // appgen: alternations; 0 = the method's default
  bool clean_highlights = true;    // clip specular highlights and lift deep shadows in the albedo
  // Optional 1-channel u8 mask of the photo's size: non-zero = a stroke on a region that breaks
  // the local-albedo assumption (appgen treats those pixels as their own material).
  const Image* strokes = nullptr;
};

struct IntrinsicResult {
  Image albedo;    // RGB f32 linear, the photo's size
  Image shading;   // 1-channel f32 linear; photo ~= albedo * shading (per channel)
  double seconds = 0;
};

IntrinsicResult decompose_intrinsic(const Image& photo, const IntrinsicOptions& options = {});

// ---- 2. Shape from shading: a grey shading image -> height and normal map ----------------------
//   tsai_shah   Tsai & Shah 1994: the Lambertian reflectance map linearized in the height per
//               pixel, solved by Jacobi iterations (the paper's baseline: coarse)
//   multiscale  texforge's default, detail-preserving: per pixel the exact Lambertian slope along the
//               light's tilt, integrated by a per-octave Wiener filter in the Fourier domain (see
//               shading.cpp)
enum class SfsMethod : uint8_t { tsai_shah, multiscale };
std::optional<SfsMethod> parse_sfs_method(std::string_view name);
std::string_view sfs_method_name(SfsMethod method);

struct SfsOptions {
  SfsMethod method = SfsMethod::multiscale;
  std::optional<Vec3f> light;      // direction towards the light in image space (x right, y up,
                                   // z towards the viewer); empty = estimate_light_direction
  int iterations = 0;              // 0 = the method's default
  float strength = 1.0f;           // scales the recovered slopes in the normal map
};

struct SfsResult {
  Image height;    // 1-channel f32, zero mean, in pixel units
  Image normal;    // RGB8 tangent-space normal map (glTF convention)
  Vec3f light;     // the light direction used (given or estimated)
  double seconds = 0;
};

// Light direction from a shading image: the tilt axis from the shading's gradient structure tensor
// (Pentland's linear shading), its sign from cast-shadow edges (shading alone cannot tell a light
// from its mirror image: without shadows the sign may come out reversed), the slant from the
// shading's median against its bright end; image space as in SfsOptions::light.
Vec3f estimate_light_direction(const Image& shading);
SfsResult shape_from_shading(const Image& shading, const SfsOptions& options = {});

// ---- 3. Weathering degree map (appearance manifold, Wang et al. 2006) --------------------------
struct Pixel {
  int x = 0, y = 0;                // column, row (row 0 = top)
};
struct DegreeSeeds {
  std::vector<Pixel> weathered;    // most weathered (X'1)
  std::vector<Pixel> clean;        // least weathered (X'0)
};
// Seeds from JSON {"weathered": [[x, y], ...], "clean": [[x, y], ...]} or from a scribble image
// (PNG: red = weathered, green = clean, anything else ignored). `path` names the file in errors.
DegreeSeeds read_degree_seeds(const std::string& path);

struct DegreeOptions {
  int k = 10;                      // k-rule: neighbours per node
  float epsilon_factor = 1.5f;     // epsilon-rule: edges longer than this x the mean edge are cut
  float lambda = 0.95f;            // seed expansion
  int max_nodes = 65536;           // the appearance space is quantised to at most this many nodes
  // Gaussian sigma in pixels applied to the degree map: 0 = per pixel (the paper's); < 0 = auto,
  // the photo's short side / 64. Real corrosion is spotty: a pixel's colour says whether it is
  // rust, not how far the process has gone there; smoothing over a few spots gives that local
  // degree (bench/RESULTS.md: Spearman with a known field and AUC on a real photo both improve at
  // auto on 512^2 photos; much larger sigmas blur the real photo's patches).
  float smooth = 0;
};

struct DegreeResult {
  Image degree;                    // 1-channel f32 in [0,1], the albedo's size
  Image seed_class;                // 1-channel u8: 0 none, 1 clean (X0), 2 weathered (X1)
  int nodes = 0, edges = 0;
  int unreachable_nodes = 0;       // nodes with no path to a seed set (degree from the nearest node)
  double seconds = 0;
};
DegreeResult weathering_degree_map(const Image& albedo, const DegreeSeeds& seeds, const DegreeOptions& options = {});
// The paper's colour-coded view: X1 red, X0 green, others (d, d, 1 - d). RGB8 sRGB.
Image degree_color_view(const DegreeResult& result);

// ---- 4. Synthesis on a mesh --------------------------------------------------------------------
// A weathered material sample: its albedo (RGB), normal map (RGB8, optional height) and degree
// map, all one size; texel_size = world units one sample pixel covers on the mesh.
struct WeatherSample {
  Image albedo;
  Image normal;
  Image height;                    // optional
  Image degree;
  double texel_size = 0;           // 0 = sample width spans 1/4 of the mesh's bounding diagonal
};

struct SynthesisOptions {
  int texture_size = 1024;
  int padding = 4;
  uint32_t seed = 1;
};

struct SynthesisResult {
  Image base_color;                // RGB8 sRGB
  Image normal;                    // RGB8 tangent-space (glTF)
  Image height;                    // 1-channel u16 when the sample has one
  double degree_mean = 0, degree_min = 0, degree_max = 0;  // over the texels under a chart
  uint64_t texels = 0;             // texels under a chart
  double texel_size = 0;           // the sample's texel size used (world units per sample pixel)
  int bins_borrowed = 0;           // degree bins with no patch of their own in the sample
  // Mean |shown - wanted| over the texels: the sample degree under the texels drawn (the degree
  // map through the same patches) against the mesh's degree there. 0 = every texel shows sample
  // texels of exactly its degree.
  double degree_error = 0;
  double seconds = 0;
};

// `mesh` must carry a UV atlas (mesh.uv) and tangents; degrees: one per vertex in [0,1].
SynthesisResult synthesize_weathered(const Mesh& mesh, const std::vector<float>& vertex_degrees,
                                     const WeatherSample& sample, const SynthesisOptions& options = {},
                                     const ProgressCallback& progress = {});

// ---- 4b. Where the mesh's degrees come from --------------------------------------------------
//   radial[:CX,CY,CZ[,R]]   0 at the centre (default: the bounding box's) growing linearly to 1
//                           at distance R (default: the farthest vertex): the paper's plate
//   axis:[+-]x|y|z          0 at the lowest vertex along the axis, 1 at the highest ('-': reversed)
//   vertex-colors           the grey (mean of R, G, B) of the mesh's vertex colours
//   texture:PATH            a greyscale image sampled at the mesh's own UVs (mean over a vertex's corners)
//   values:PATH             a text file, one number in [0,1] per vertex, one per line
struct DegreeRule {
  enum class Kind : uint8_t { radial, axis, vertex_colors, texture, values } kind = Kind::radial;
  std::optional<Vec3f> centre;     // radial
  float radius = 0;                // radial; 0 = the farthest vertex
  int axis = 1;                    // axis: 0 x, 1 y, 2 z
  bool reversed = false;           // axis
  std::string path;                // texture, values
};
// Throws texforge::Error naming `option` for text that is not one of the forms above.
DegreeRule parse_degree_rule(std::string_view text, const std::string& option = "--degree");
// One degree in [0,1] per vertex; throws for a mesh without faces, a missing attribute (no vertex
// colours, no UVs), a file that cannot be read, a value that is not a number or is outside [0,1]
// (naming the file and line), a wrong number of values.
std::vector<float> vertex_degrees(const Mesh& mesh, const DegreeRule& rule);

// ---- 4c. A sample on disk (what `texforge weather sample` writes, `weather apply` reads) ------
// DIR/albedo.png (RGB8 sRGB), normal.png (RGB8), height.png (16-bit grey, optional),
// degree.png (16-bit grey, optional: without it every sample texel has degree 0).
WeatherSample read_weather_sample(const std::string& dir);

}  // namespace texforge
