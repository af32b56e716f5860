// Sparse symmetric positive definite solves for the flattening methods. Internal to unwrap/.
// CHOLMOD (SuiteSparse) for large systems, Eigen's simplicial LDLT for small ones, where
// CHOLMOD's setup costs more than the solve.
#pragma once

#include <memory>

#include <Eigen/Core>
#include <Eigen/SparseCore>

namespace texforge::unwrap_impl {

using SparseMatrix = Eigen::SparseMatrix<double>;

// Solves A x = b (every column of b) for symmetric positive definite A, given in full (both
// triangles). Returns false when the factorization fails or the solution is not finite.
bool solve_spd(const SparseMatrix& A, const Eigen::MatrixXd& b, Eigen::MatrixXd& x);

// A factorization of one SPD matrix (given in full), reused for many right-hand sides: the same
// solver choice as solve_spd. solve() returns false before a successful compute() or when the
// solution is not finite.
class SpdFactorization {
 public:
  SpdFactorization();
  ~SpdFactorization();
  SpdFactorization(const SpdFactorization&) = delete;
  SpdFactorization& operator=(const SpdFactorization&) = delete;
  bool compute(const SparseMatrix& A);
  bool solve(const Eigen::MatrixXd& b, Eigen::MatrixXd& x) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace texforge::unwrap_impl
