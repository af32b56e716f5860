// prepare: mesh clean-up before unwrapping: smoothing that keeps the volume, simplification to a
// face budget that keeps a closed mesh closed, small-component removal.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/mesh.hpp"

namespace texforge {

// Taubin's lambda|mu smoothing (Taubin 1995, "A signal processing approach to fair surface
// design"): each iteration is a shrinking Laplacian step (lambda > 0) followed by an inflating one
// (mu < -lambda), a low-pass filter that removes the staircase of a voxel surface without the
// shrinkage of plain Laplacian smoothing. Uniform (umbrella) weights over the one-ring.
// Only positions move; connectivity is unchanged.
struct SmoothOptions {
  int iterations = 10;
  double lambda = 0.5;
  double mu = -0.53;
};
void taubin_smooth(Mesh& mesh, const SmoothOptions& options = {});

// Removes the vertex-connected components with fewer than `min_fraction` of the largest one's
// faces (specks left by noisy silhouettes). Keeps positions and triangles only (plus colours).
// Returns the number of components removed.
uint32_t remove_small_components(Mesh& mesh, double min_fraction);

// Simplification to a face budget with meshoptimizer's edge-collapse simplifier (quadric error,
// positions only), then unused vertices dropped. meshoptimizer does not check the link condition,
// so on thin parts it can leave fins (a face and its twin), pinched vertices and small holes;
// these are repaired (fins removed, pinched fans given their own vertex copy, holes of <= 8 edges
// closed). A mesh that was closed and two-manifold must stay so: when a repaired result is not,
// simplification is retried from the input with budgets 4% smaller (`attempts` times: the face
// count stays within the target), then 15% larger; if none succeeds the input is returned
// unchanged and the report says so. Keeps positions and triangles only.
struct SimplifyOptions {
  uint32_t target_faces = 4500;
  float max_error = 1.0f;   // meshopt target error, relative to the mesh's extent (1 = unbounded)
  int attempts = 6;
};
struct SimplifyReport {
  uint32_t faces_before = 0, faces_after = 0;
  float error = 0;           // meshopt's result error (relative)
  int attempts = 0;
  bool closed_manifold_before = false, closed_manifold_after = false;
  bool simplified = false;   // false: the input was returned (already small, or no valid result)
};
Mesh simplify(const Mesh& mesh, const SimplifyOptions& options = {}, SimplifyReport* report = nullptr);

// True when every edge has exactly two faces with opposite orientation, every vertex is one fan
// and no triangle repeats a vertex (topology/ checks).
bool is_closed_manifold(const Mesh& mesh);

}  // namespace texforge
