// The angle systems behind abf() and linear_abf(), exposed so tests can check the angles
// themselves (constraints, iterations) and not only the UVs. Internal to unwrap/.
//
// Angles are per corner, 3 per face, corner c of face f at index 3f + c (as corner_angles()).
// The constraints of a flat triangulated disk (Sheffer & de Sturler 2001):
//   triangle:  the three angles of every face sum to pi;
//   vertex:    the angles around every interior vertex sum to 2 pi;
//   wheel:     around every interior vertex, sum log sin(angle after the vertex) equals
//              sum log sin(angle before it) (the sine law closes the fan of edge lengths).
#pragma once

#include <cstdint>
#include <vector>

#include "unwrap/chart.hpp"

namespace texforge::unwrap_impl {

struct AngleSolution {
  std::vector<double> angles;  // 3 per face; empty when the solve failed
  uint32_t iterations = 0;     // Newton steps taken (linear ABF: 1)
  uint32_t factorizations = 0; // of the reduced system (steps after the first fast ones reuse one)
  double residual = 0;         // 2-norm of the KKT residual (ABF) or of the constraint
                               // violation (linear ABF) at `angles`
  bool converged = false;
};

// Newton's method on the Lagrangian of sum w (a - t)^2, w = 1 / t^2, subject to the three
// constraint families, from a = start with zero multipliers; each step solved through the ABF++
// reduced system (2 unknowns per interior vertex, SPD, one CHOLMOD/LDLT factorization per step
// over a pattern analysed once; once steps converge fast, further steps reuse the last
// factorization). At most max_steps steps, each shortened by backtracking on the residual norm
// when max_steps > 1; stops early once the residual is below tolerance. With second_order the
// Hessian keeps the wheel constraints' curvature (exact Newton, safeguarded to stay positive);
// without it the Hessian is 2w (the linearized problem).
// `target` and `start` have 3 angles per face in (0, pi).
AngleSolution solve_angle_system(const DiskChart& chart, std::vector<double> target, std::vector<double> start,
                                 uint32_t max_steps, double tolerance, bool second_order);

// ABF++ (Sheffer, Levy, Mogilnitsky, Bogomyakov 2005): minimizes sum (a - b)^2 / b^2 over all
// corners subject to the three constraint families, b being the 3D angles (clamped to
// [1e-3, pi - 1e-3] so slivers keep finite weights) scaled to sum 2 pi at interior vertices.
// Newton's method on the Lagrangian from the (clamped) 3D angles, each step through the ABF++
// reduced system (2 unknowns per interior vertex, SPD). Stops when the residual is
// below 1e-8 or after max_iterations (0 = 20) steps; converged says which.
AngleSolution abf_angles(const DiskChart& chart, uint32_t max_iterations);

// Linearized ABF (Zayer, Levy, Seidel 2007): the minimum-norm correction e (weights 1/b^2, b the
// 3D angles) satisfying the triangle, vertex and linearized wheel constraints, one linear solve.
// Equal to one ABF++ Newton step from the 3D angles. converged is true when the solve succeeded.
AngleSolution linear_abf_angles(const DiskChart& chart);

}  // namespace texforge::unwrap_impl
