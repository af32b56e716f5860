// Linearized ABF (Zayer, Levy, Seidel 2007). With e = a - b the correction of the 3D angles b,
// the triangle and vertex constraints are linear in e and the wheel constraint is linearized at
// b (log sin(b + e) ~ log sin b + e cot b), giving C e = r. The minimum weighted-norm solution,
// min sum e^2 / b^2 subject to C e = r, is e = W^-1 C' (C W^-1 C')^-1 r: exactly one Newton step
// of the ABF Lagrangian from a = b with the Hessian 2W, so it is solved through the same ABF++
// reduced system (solve_angle_system with one step, no second-order term).
#include <algorithm>
#include <numbers>

#include "unwrap/abf.hpp"
#include "unwrap/flatten.hpp"

namespace texforge::unwrap_impl {

AngleSolution linear_abf_angles(const DiskChart& chart) {
  constexpr double kMinTarget = 1e-3;  // as abf_angles: slivers keep finite weights and cotangents
  std::vector<double> beta = corner_angles(chart);
  for (double& b : beta) b = std::clamp(b, kMinTarget, std::numbers::pi - kMinTarget);
  std::vector<double> start = beta;
  AngleSolution s = solve_angle_system(chart, std::move(beta), std::move(start), 1, 0.0, false);
  s.converged = !s.angles.empty();
  return s;
}

// Falls back, like abf(), to the reconstruction from the 3D angles (LSCM's energy) when the
// linear solve fails.
UV linear_abf(const DiskChart& chart) {
  const AngleSolution s = linear_abf_angles(chart);
  if (!s.angles.empty()) {
    UV uv = uv_from_angles(chart, s.angles);
    if (!uv.empty()) return uv;
  }
  return uv_from_angles(chart, corner_angles(chart));
}

}  // namespace texforge::unwrap_impl
