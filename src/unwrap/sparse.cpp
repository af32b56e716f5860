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

// Small systems: Eigen's simplicial LDLT; large ones: CHOLMOD supernodal LLT (the threshold of
// solve_spd). CHOLMOD's simplicial LDLT was measured no faster than Eigen's on ~1000 rows.
struct SpdFactorization::Impl {
  Eigen::Index rows = -1;
  bool factored = false;
  Eigen::SimplicialLDLT<SparseMatrix> small;
  Eigen::CholmodSupernodalLLT<SparseMatrix> large;
  bool use_large() const { return rows >= 4000; }
};

SpdFactorization::SpdFactorization() : impl_(std::make_unique<Impl>()) {}
SpdFactorization::~SpdFactorization() = default;

bool SpdFactorization::analyze(const SparseMatrix& A) {
  impl_->rows = A.rows();
  impl_->factored = false;
  if (A.rows() == 0) return true;
  if (impl_->use_large()) {
    impl_->large.analyzePattern(A);
    return impl_->large.info() == Eigen::Success;
  }
  impl_->small.analyzePattern(A);
  return impl_->small.info() == Eigen::Success;
}

bool SpdFactorization::factorize(const SparseMatrix& A) {
  impl_->factored = false;
  if (impl_->rows < 0 || A.rows() != impl_->rows) return false;
  if (A.rows() == 0) return impl_->factored = true;
  if (impl_->use_large()) {
    impl_->large.factorize(A);
    impl_->factored = impl_->large.info() == Eigen::Success;
  } else {
    impl_->small.factorize(A);
    impl_->factored = impl_->small.info() == Eigen::Success;
  }
  return impl_->factored;
}

bool SpdFactorization::solve(const Eigen::VectorXd& b, Eigen::VectorXd& x) const {
  if (!impl_->factored || b.size() != impl_->rows) return false;
  if (impl_->rows == 0) {
    x.resize(0);
    return true;
  }
  if (impl_->use_large())
    x = impl_->large.solve(b);
  else
    x = impl_->small.solve(b);
  return x.allFinite();
}

bool SpdFactorization::solve(const Eigen::MatrixXd& b, Eigen::MatrixXd& x) const {
  if (!impl_->factored || b.rows() != impl_->rows) return false;
  if (impl_->rows == 0) {
    x.resize(0, b.cols());
    return true;
  }
  if (impl_->use_large())
    x = impl_->large.solve(b);
  else
    x = impl_->small.solve(b);
  return x.allFinite();
}

}  // namespace texforge::unwrap_impl
