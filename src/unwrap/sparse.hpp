// Sparse symmetric positive definite solves for the flattening methods. Internal to unwrap/.
// CHOLMOD (SuiteSparse) for large systems, Eigen's simplicial LDLT for small ones, where
// CHOLMOD's setup costs more than the solve.
#pragma once

#include <Eigen/Core>
#include <Eigen/SparseCore>

namespace texforge::unwrap_impl {

using SparseMatrix = Eigen::SparseMatrix<double>;

// Solves A x = b (every column of b) for symmetric positive definite A, given in full (both
// triangles). Returns false when the factorization fails or the solution is not finite.
bool solve_spd(const SparseMatrix& A, const Eigen::MatrixXd& b, Eigen::MatrixXd& x);

}  // namespace texforge::unwrap_impl
