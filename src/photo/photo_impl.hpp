// Photo texturing internals (namespace texforge::photo_impl), tested directly.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "core/math.hpp"
#include "photo/photo.hpp"

namespace texforge::photo_impl {

// A view that sees a face: its quality (projected area in pixels) and the face's mean colour in
// it (linear RGB).
struct Candidate {
  uint32_t view;
  float quality;
  Vec3f color;
};

// Per face, its candidates: list[start[f] .. start[f + 1]).
struct Candidates {
  std::vector<uint32_t> start;
  std::vector<Candidate> list;
};

// Face adjacency over manifold, consistently oriented edges (topology's opposite half-edges):
// neighbours of f are adj[3f .. 3f+2] (kNoFace when none).
constexpr uint32_t kNoFace = 0xFFFFFFFFu;
std::vector<uint32_t> face_adjacency(const Mesh& mesh);

// Removes, per face with >= 3 candidates, those whose colour is far from the mode of the
// candidates' colours (mean shift with a Gaussian kernel). Returns how many were removed.
uint32_t reject_outliers(Candidates& c);

// Labels: 0 = unseen, v + 1 = view v. The MRF (alpha-expansion, Potts) and the angle rule.
// Per vertex, a linear RGB colour for filling faces without a label (label 0): vertices of
// labelled faces take the mean of those faces' candidate colours (their own view's); the others
// the colour of the nearest such vertex along the mesh's edges (Dijkstra, Euclidean edge lengths),
// then `smoothing` Jacobi iterations of the umbrella average over the unseen vertices (the seen
// ones fixed) blur the borders between nearest-seed regions. Vertices that no seen vertex reaches
// get the mean seed colour.
std::vector<Vec3f> unseen_vertex_colors(const Mesh& mesh, const std::vector<uint32_t>& label, const Candidates& cand,
                                        int smoothing = 20);

struct Labeling {
  std::vector<uint32_t> label;
  double energy_initial = 0, energy_final = 0;
};
Labeling select_views_mrf(const Candidates& c, const std::vector<uint32_t>& adjacency, float smoothness);
Labeling select_views_angle(const Mesh& mesh, const std::vector<PhotoView>& views, const Candidates& c,
                            const std::vector<uint32_t>& adjacency, float border_threshold);

// Colour of image `view` at pixel p (bilinear, linear light), or false outside. `lut` maps each
// 8-bit channel value to linear light (3 x 256 floats: one table per channel); none = sRGB decode.
bool sample_linear(const Image& image, Vec2d p, Vec3f& out, const float* lut = nullptr);

// A photo's exposure correction (exposure.cpp): per channel s' = gain s + bias on sRGB values.
struct ColorCorrection {
  std::array<float, 3> gain{1.f, 1.f, 1.f}, bias{0.f, 0.f, 0.f};
  float apply(float s, int channel) const { return gain[size_t(channel)] * s + bias[size_t(channel)]; }
};
// Corrections that make every photo agree with the per-face consensus of all photos' colours.
std::vector<ColorCorrection> estimate_exposure(const Candidates& c, size_t views);
// Re-maps the candidates' mean colours through their photos' corrections.
void apply_exposure(Candidates& c, const std::vector<ColorCorrection>& corrections);

// The pixels of one view that texturing reads: the caller's photo, or a crop of it (owned) whose
// top-left pixel is pixel `offset` of the photo. Crops cover every pixel a sample of the view's
// faces can touch, so sampling through a crop gives exactly what the full photo gives.
struct ViewPixels {
  const Image* external = nullptr;
  Image owned;
  int offset_x = 0, offset_y = 0;
  std::vector<float> lut;  // 3 x 256: 8-bit value -> corrected linear colour (empty: sRGB decode)
  const Image& image() const { return external ? *external : owned; }
};
inline bool sample_view(const ViewPixels& v, Vec2d p, Vec3f& out) {
  return sample_linear(v.image(), {p.x - v.offset_x, p.y - v.offset_y}, out, v.lut.empty() ? nullptr : v.lut.data());
}

// Per-vertex-per-label colour offsets (linear RGB) making both sides of every seam agree; indexed
// by offset_index[3f + k] for corner k of face f (-1: none).
struct Leveling {
  std::vector<int32_t> offset_index;
  std::vector<Vec3f> offsets;
};
Leveling level_seams(const Mesh& mesh, const std::vector<PhotoView>& views, const std::vector<ViewPixels>& pixels,
                     const std::vector<uint32_t>& label, const std::vector<uint32_t>& adjacency);

// Local seam blending (blend.cpp): `patch` per texel is the label (view + 1, < 2^15) of the
// texel's face, 0 where no photo colours it. Adds to `tex` (8-bit sRGB RGB) a linear-light
// correction equal to `delta` at each seam texel, 0 at `width` texels from the seam texels inside
// their patch, harmonic in between (Poisson editing). Returns how many texels it changed.
struct SeamTexel {
  uint32_t texel;
  Vec3f delta;
};
size_t blend_seams(Image& tex, std::vector<uint16_t>& patch, std::vector<SeamTexel> seams, int width);

}  // namespace texforge::photo_impl
