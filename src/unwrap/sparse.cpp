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

struct SpdFactorization::Impl {
  Eigen::Index rows = -1;
  std::unique_ptr<Eigen::SimplicialLDLT<SparseMatrix>> small;
  std::unique_ptr<Eigen::CholmodSupernodalLLT<SparseMatrix>> large;
};

SpdFactorization::SpdFactorization() : impl_(std::make_unique<Impl>()) {}
SpdFactorization::~SpdFactorization() = default;

bool SpdFactorization::compute(const SparseMatrix& A) {
  *impl_ = Impl{};
  if (A.rows() == 0) {
    impl_->rows = 0;
    return true;
  }
  if (A.rows() < 4000) {
    impl_->small = std::make_unique<Eigen::SimplicialLDLT<SparseMatrix>>(A);
    if (impl_->small->info() != Eigen::Success) return false;
  } else {
    impl_->large = std::make_unique<Eigen::CholmodSupernodalLLT<SparseMatrix>>(A);
    if (impl_->large->info() != Eigen::Success) return false;
  }
  impl_->rows = A.rows();
  return true;
}

bool SpdFactorization::solve(const Eigen::MatrixXd& b, Eigen::MatrixXd& x) const {
  if (impl_->rows < 0 || b.rows() != impl_->rows) return false;
  if (impl_->rows == 0) {
    x.resize(0, b.cols());
    return true;
  }
  x = impl_->small ? Eigen::MatrixXd(impl_->small->solve(b)) : Eigen::MatrixXd(impl_->large->solve(b));
  return x.allFinite();
}

}  // namespace texforge::unwrap_impl
