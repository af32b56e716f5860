#include "unwrap/sparse.hpp"

#include <Eigen/CholmodSupport>
#include <Eigen/SparseCholesky>

#include <mutex>

namespace texforge::unwrap_impl {

namespace {

// CHOLMOD's supernodal code calls the system BLAS, which need not be thread-safe (Debian's serial
// OpenBLAS is built without locking: concurrent calls corrupt its buffers). Charts are flattened
// on TBB threads, so every CHOLMOD call holds this lock; Eigen's own solvers run in parallel.
std::mutex& blas_mutex() {
  static std::mutex m;
  return m;
}

// CHOLMOD reports failures through our return values; keep it from printing to stderr.
void quiet(cholmod_common& c) { c.print = 0; c.error_handler = nullptr; }

// Fill-reducing ordering for systems whose unknowns come in pairs (2k, 2k+1: the u and v of one
// vertex): AMD on the graph of pairs, expanded. Half the nodes and a quarter of the edges of the
// plain AMD, with the same fill on such systems.
struct PairAMDOrdering {
  template <typename MatrixType>
  void operator()(const MatrixType& mat, Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int>& perm) {
    const Eigen::Index n = mat.rows() / 2;
    std::vector<Eigen::Triplet<double>> t;
    t.reserve(size_t(mat.nonZeros()) / 4 + 16);
    for (Eigen::Index c = 0; c < mat.outerSize(); ++c)
      for (typename MatrixType::InnerIterator it(mat, c); it; ++it)
        if ((it.row() & 1) == 0 && (c & 1) == 0) t.emplace_back(int(it.row() / 2), int(c / 2), 1.0);
    SparseMatrix pairs(n, n);
    pairs.setFromTriplets(t.begin(), t.end());
    Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> p;
    Eigen::AMDOrdering<int>()(pairs, p);
    perm.resize(2 * n);
    for (Eigen::Index i = 0; i < n; ++i) {
      perm.indices()[2 * i] = 2 * p.indices()[i];
      perm.indices()[2 * i + 1] = 2 * p.indices()[i] + 1;
    }
  }
};

}  // namespace

bool solve_spd(const SparseMatrix& A, const Eigen::MatrixXd& b, Eigen::MatrixXd& x, bool pairs) {
  if (A.rows() == 0) {
    x.resize(0, b.cols());
    return true;
  }
  if (pairs && A.rows() % 2 == 0 && A.rows() < 4000) {
    Eigen::SimplicialLDLT<SparseMatrix, Eigen::Lower, PairAMDOrdering> solver(A);
    if (solver.info() != Eigen::Success) return false;
    x = solver.solve(b);
  } else if (A.rows() < 4000) {
    Eigen::SimplicialLDLT<SparseMatrix> solver(A);
    if (solver.info() != Eigen::Success) return false;
    x = solver.solve(b);
  } else {
    Eigen::CholmodSupernodalLLT<SparseMatrix> solver;
    quiet(solver.cholmod());
    bool ok;
    {
      std::lock_guard<std::mutex> lock(blas_mutex());
      solver.compute(A);
      ok = solver.info() == Eigen::Success;
      if (ok) x = solver.solve(b);
    }
    if (!ok) {
      // Nearly singular systems (slivers) can lose positive pivots to rounding in an optimized
      // BLAS; the simplicial LDLT still solves them.
      Eigen::SimplicialLDLT<SparseMatrix> fallback(A);
      if (fallback.info() != Eigen::Success) return false;
      x = fallback.solve(b);
    }
  }
  return x.allFinite();
}

bool solve_spd_ordered(const SparseMatrix& A, const Eigen::MatrixXd& b, Eigen::MatrixXd& x) {
  if (A.rows() == 0) {
    x.resize(0, b.cols());
    return true;
  }
  Eigen::SimplicialLDLT<SparseMatrix, Eigen::Lower, Eigen::NaturalOrdering<int>> solver(A);
  if (solver.info() != Eigen::Success) return false;
  x = solver.solve(b);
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
    quiet(impl_->large.cholmod());
    std::lock_guard<std::mutex> lock(blas_mutex());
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
    std::lock_guard<std::mutex> lock(blas_mutex());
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
  if (impl_->use_large()) {
    std::lock_guard<std::mutex> lock(blas_mutex());
    x = impl_->large.solve(b);
  } else {
    x = impl_->small.solve(b);
  }
  return x.allFinite();
}

bool SpdFactorization::solve(const Eigen::MatrixXd& b, Eigen::MatrixXd& x) const {
  if (!impl_->factored || b.rows() != impl_->rows) return false;
  if (impl_->rows == 0) {
    x.resize(0, b.cols());
    return true;
  }
  if (impl_->use_large()) {
    std::lock_guard<std::mutex> lock(blas_mutex());
    x = impl_->large.solve(b);
  } else {
    x = impl_->small.solve(b);
  }
  return x.allFinite();
}

}  // namespace texforge::unwrap_impl
