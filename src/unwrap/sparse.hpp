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
// `pairs`: the unknowns come in pairs 2k, 2k+1 coupled alike (u and v of a vertex), which makes
// the fill-reducing ordering cheaper.
bool solve_spd(const SparseMatrix& A, const Eigen::MatrixXd& b, Eigen::MatrixXd& x, bool pairs = false);

// The same for a matrix whose unknowns are already in a fill-reducing order (no permutation):
// Eigen's simplicial LDLT, which calls no BLAS, so it needs no lock and runs on any thread.
bool solve_spd_ordered(const SparseMatrix& A, const Eigen::MatrixXd& b, Eigen::MatrixXd& x);

// The same solvers for a sequence of SPD matrices with one sparsity pattern (Newton iterations):
// the fill-reducing ordering and symbolic analysis are done once by analyze(), each factorize()
// only recomputes the numbers. Only the lower triangle of A is read (A may hold just that).
// Every call returns false on failure (not analyzed, factorization failed, non-finite result).
class SpdFactorization {
 public:
  SpdFactorization();
  ~SpdFactorization();
  SpdFactorization(const SpdFactorization&) = delete;
  SpdFactorization& operator=(const SpdFactorization&) = delete;

  bool analyze(const SparseMatrix& A);
  bool compute(const SparseMatrix& A) { return analyze(A) && factorize(A); }  // both at once
  bool factorize(const SparseMatrix& A);  // A has the analyzed pattern
  bool solve(const Eigen::VectorXd& b, Eigen::VectorXd& x) const;
  bool solve(const Eigen::MatrixXd& b, Eigen::MatrixXd& x) const;  // every column

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace texforge::unwrap_impl
