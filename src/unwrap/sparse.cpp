#include "unwrap/sparse.hpp"

#include <Eigen/CholmodSupport>
#include <Eigen/SparseCholesky>

namespace texforge::unwrap_impl {

bool solve_spd(const SparseMatrix& A, const Eigen::MatrixXd& b, Eigen::MatrixXd& x) {
  if (A.rows() == 0) {
    x.resize(0, b.cols());
    return true;
  }
  if (A.rows() < 4000) {
    Eigen::SimplicialLDLT<SparseMatrix> solver(A);
    if (solver.info() != Eigen::Success) return false;
    x = solver.solve(b);
  } else {
    Eigen::CholmodSupernodalLLT<SparseMatrix> solver(A);
    if (solver.info() != Eigen::Success) return false;
    x = solver.solve(b);
  }
  return x.allFinite();
}

}  // namespace texforge::unwrap_impl
