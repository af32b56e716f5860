#include "unwrap/sparse.hpp"

#include <Eigen/CholmodSupport>
#include <Eigen/SparseCholesky>
#include <cstdlib>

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

// Small systems: Eigen's simplicial LDLT; large ones: CHOLMOD supernodal LLT (same threshold as
// solve_spd).
struct SpdFactorization::Impl {
  Eigen::Index rows = -1;
  bool factored = false;
  int kind = 0;
  Eigen::SimplicialLDLT<SparseMatrix> small;
  Eigen::CholmodSimplicialLDLT<SparseMatrix> mid;
  Eigen::CholmodSupernodalLLT<SparseMatrix> large;
};

SpdFactorization::SpdFactorization() : impl_(std::make_unique<Impl>()) {}
SpdFactorization::~SpdFactorization() = default;

bool SpdFactorization::analyze(const SparseMatrix& A) {
  impl_->rows = A.rows();
  impl_->factored = false;
  impl_->kind = A.rows() >= 4000 ? 2 : 0;
  if (getenv("SPD_KIND")) impl_->kind = atoi(getenv("SPD_KIND"));
  if (A.rows() == 0) return true;
  switch (impl_->kind) {
    case 0: impl_->small.analyzePattern(A); return impl_->small.info() == Eigen::Success;
    case 1: impl_->mid.analyzePattern(A); return impl_->mid.info() == Eigen::Success;
    default: impl_->large.analyzePattern(A); return impl_->large.info() == Eigen::Success;
  }
}

bool SpdFactorization::factorize(const SparseMatrix& A) {
  impl_->factored = false;
  if (impl_->rows < 0 || A.rows() != impl_->rows) return false;
  if (A.rows() == 0) return impl_->factored = true;
  switch (impl_->kind) {
    case 0: impl_->small.factorize(A); impl_->factored = impl_->small.info() == Eigen::Success; break;
    case 1: impl_->mid.factorize(A); impl_->factored = impl_->mid.info() == Eigen::Success; break;
    default: impl_->large.factorize(A); impl_->factored = impl_->large.info() == Eigen::Success; break;
  }
  return impl_->factored;
}

bool SpdFactorization::solve(const Eigen::VectorXd& b, Eigen::VectorXd& x) const {
  if (!impl_->factored || b.size() != impl_->rows) return false;
  if (impl_->rows == 0) {
    x.resize(0);
    return true;
  }
  switch (impl_->kind) {
    case 0: x = impl_->small.solve(b); break;
    case 1: x = impl_->mid.solve(b); break;
    default: x = impl_->large.solve(b); break;
  }
  return x.allFinite();
}
}  // namespace texforge::unwrap_impl
