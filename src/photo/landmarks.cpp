// Camera from landmark correspondences: scaled orthographic (Procrustes on the affine fit) and
// perspective (Hartley-normalized DLT, RQ decomposition).
#include <Eigen/Dense>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "core/error.hpp"
#include "photo/photo.hpp"

namespace texforge {
namespace {

double rms_error(const Camera& cam, const std::vector<Landmark>& lm) {
  double se = 0;
  for (const Landmark& l : lm) {
    const auto q = project(cam, l.point);
    if (!q) return std::numeric_limits<double>::infinity();
    se += (q->x - l.pixel.x) * (q->x - l.pixel.x) + (q->y - l.pixel.y) * (q->y - l.pixel.y);
  }
  return std::sqrt(se / double(lm.size()));
}

void set_rotation(Camera& cam, const Eigen::Matrix3d& R) {
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) cam.R[size_t(3 * r + c)] = R(r, c);
}

// `sign` picks one of the two exact 3-point solutions (the view tilted one way or the other).
LandmarkFit fit_orthographic(const std::vector<Landmark>& lm, int width, int height, double sign = 1) {
  const size_t n = lm.size();
  Eigen::Vector3d X0 = Eigen::Vector3d::Zero();
  Eigen::Vector2d x0 = Eigen::Vector2d::Zero();
  double extent = 0;
  for (const Landmark& l : lm) X0 += Eigen::Vector3d(l.point.x, l.point.y, l.point.z), x0 += Eigen::Vector2d(l.pixel.x, l.pixel.y);
  X0 /= double(n), x0 /= double(n);
  Eigen::MatrixXd X(3, n), x(2, n);
  for (size_t i = 0; i < n; ++i) {
    X.col(Eigen::Index(i)) = Eigen::Vector3d(lm[i].point.x, lm[i].point.y, lm[i].point.z) - X0;
    x.col(Eigen::Index(i)) = Eigen::Vector2d(lm[i].pixel.x, lm[i].pixel.y) - x0;
    extent = std::max(extent, X.col(Eigen::Index(i)).norm());
  }
  // Affine block A (2x3) by least squares from >= 4 points. With 3 the scaled orthographic map is
  // exact: in a basis (e1, e2) of the triangle's plane and its normal n, A = [M c] with
  // M = [u v][a b]^-1 and A A^T = s^2 I, so c c^T = s^2 I - M M^T: s^2 = the larger eigenvalue of
  // M M^T and c along the other eigenvector (the sign of c is the classic two-fold ambiguity).
  Eigen::Matrix<double, 2, 3> A;
  if (n == 3) {
    const Eigen::Vector3d a = X.col(1) - X.col(0), b = X.col(2) - X.col(0);
    const Eigen::Vector3d nrm = a.cross(b);
    if (!(nrm.norm() > 1e-12 * std::max(1.0, a.norm() * b.norm()))) throw Error("landmarks: degenerate (collinear points)");
    const Eigen::Vector3d e1 = a.normalized(), e3 = nrm.normalized(), e2 = e3.cross(e1);
    Eigen::Matrix2d P3, P2;
    P3 << a.dot(e1), b.dot(e1), a.dot(e2), b.dot(e2);
    P2 << x(0, 1) - x(0, 0), x(0, 2) - x(0, 0), x(1, 1) - x(1, 0), x(1, 2) - x(1, 0);
    const Eigen::Matrix2d M = P2 * P3.inverse();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(M * M.transpose());
    const double l_small = std::max(es.eigenvalues()[0], 0.0), l_big = std::max(es.eigenvalues()[1], 0.0);
    const Eigen::Vector2d c = sign * std::sqrt(std::max(l_big - l_small, 0.0)) * es.eigenvectors().col(0);
    Eigen::Matrix<double, 2, 3> Ab;  // in the (e1, e2, e3) basis
    Ab << M, c;
    Eigen::Matrix3d E;
    E << e1.transpose(), e2.transpose(), e3.transpose();
    A = Ab * E;
  } else {
    A = x * X.completeOrthogonalDecomposition().pseudoInverse();
  }
  // Nearest scaled rotation: A = U S V^T -> s * U [I 0] V^T.
  Eigen::JacobiSVD<Eigen::Matrix<double, 2, 3>> svd(A, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector2d sv = svd.singularValues();
  if (!(sv[1] > 1e-12 * std::max(1.0, sv[0]))) throw Error("landmarks: degenerate (collinear points or pixels)");
  double s = 0.5 * (sv[0] + sv[1]);
  const Eigen::Matrix<double, 2, 3> R2 = svd.matrixU() * Eigen::Matrix<double, 2, 3>::Identity() * svd.matrixV().transpose();
  Eigen::Matrix3d R;
  R.row(0) = R2.row(0);
  R.row(1) = R2.row(1);
  R.row(2) = R.row(0).cross(R.row(1));
  // Refine (rotation, scale, translation) on the reprojection error by Levenberg-Marquardt: with
  // 3 points the model has as many unknowns as equations and the SVD start is only approximate.
  {
    Eigen::Matrix<double, 6, 1> q = Eigen::Matrix<double, 6, 1>::Zero();  // omega (3), log s, t (2)
    auto rot = [&](const Eigen::Vector3d& w) {
      const double a = w.norm();
      return a < 1e-15 ? Eigen::Matrix3d(Eigen::Matrix3d::Identity())
                       : Eigen::Matrix3d(Eigen::AngleAxisd(a, w / a).toRotationMatrix());
    };
    const Eigen::Matrix3d R0 = R;
    auto residual = [&](const Eigen::Matrix<double, 6, 1>& v) {
      const Eigen::Matrix3d Rv = rot(v.head<3>()) * R0;
      const double sv = s * std::exp(v[3]);
      Eigen::VectorXd r(2 * n);
      for (size_t i = 0; i < n; ++i) {
        const Eigen::Vector2d p = sv * (Rv.topRows<2>() * X.col(Eigen::Index(i))) + Eigen::Vector2d(v[4], v[5]);
        r.segment<2>(Eigen::Index(2 * i)) = p - x.col(Eigen::Index(i));
      }
      return r;
    };
    double lambda = 1e-3;
    Eigen::VectorXd r = residual(q);
    for (int it = 0; it < 100 && r.norm() > 1e-10; ++it) {
      Eigen::MatrixXd Jm(2 * n, 6);
      for (int k = 0; k < 6; ++k) {
        Eigen::Matrix<double, 6, 1> d = q;
        const double h = k < 4 ? 1e-7 : 1e-7 * std::max(1.0, x.norm());
        d[k] += h;
        Jm.col(k) = (residual(d) - r) / h;
      }
      const Eigen::MatrixXd H = Jm.transpose() * Jm;
      const Eigen::VectorXd g = Jm.transpose() * r;
      const Eigen::Matrix<double, 6, 1> step =
          -(H + lambda * Eigen::MatrixXd(H.diagonal().asDiagonal()) + 1e-12 * Eigen::MatrixXd::Identity(6, 6)).ldlt().solve(g);
      const Eigen::VectorXd r2 = residual(q + step);
      if (r2.norm() < r.norm()) q += step, r = r2, lambda = std::max(lambda * 0.3, 1e-12);
      else lambda *= 10;
      if (lambda > 1e12) break;
    }
    R = rot(q.head<3>()) * R0;
    s *= std::exp(q[3]);
    x0 += Eigen::Vector2d(q[4], q[5]);
  }
  // A pinhole far away along the view axis: x = f x_c / z + c with f = s * D, z ~ D.
  const double D = 1e5 * std::max(extent, 1e-9);
  const Eigen::Vector3d C = X0 - D * R.row(2).transpose();
  LandmarkFit fit;
  fit.orthographic = true;
  Camera& cam = fit.camera;
  cam.width = width, cam.height = height;
  cam.fx = cam.fy = s * D;
  cam.cx = x0.x(), cam.cy = x0.y();
  set_rotation(cam, R);
  const Eigen::Vector3d t = -R * C;
  cam.t = {t.x(), t.y(), t.z()};
  fit.rms_px = rms_error(cam, lm);
  return fit;
}

LandmarkFit fit_perspective(const std::vector<Landmark>& lm, int width, int height) {
  const size_t n = lm.size();
  // Hartley normalization of both point sets.
  auto normalize2 = [&](Eigen::Matrix3d& T) {
    Eigen::Vector2d c = Eigen::Vector2d::Zero();
    for (const Landmark& l : lm) c += Eigen::Vector2d(l.pixel.x, l.pixel.y);
    c /= double(n);
    double d = 0;
    for (const Landmark& l : lm) d += (Eigen::Vector2d(l.pixel.x, l.pixel.y) - c).norm();
    const double sc = std::sqrt(2.0) / std::max(d / double(n), 1e-12);
    T << sc, 0, -sc * c.x(), 0, sc, -sc * c.y(), 0, 0, 1;
  };
  auto normalize3 = [&](Eigen::Matrix4d& U) {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (const Landmark& l : lm) c += Eigen::Vector3d(l.point.x, l.point.y, l.point.z);
    c /= double(n);
    double d = 0;
    for (const Landmark& l : lm) d += (Eigen::Vector3d(l.point.x, l.point.y, l.point.z) - c).norm();
    const double sc = std::sqrt(3.0) / std::max(d / double(n), 1e-12);
    U.setIdentity();
    U.block<3, 3>(0, 0) *= sc;
    U.block<3, 1>(0, 3) = -sc * c;
  };
  Eigen::Matrix3d T;
  Eigen::Matrix4d U;
  normalize2(T);
  normalize3(U);
  Eigen::MatrixXd M(2 * n, 12);
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector4d X = U * Eigen::Vector4d(lm[i].point.x, lm[i].point.y, lm[i].point.z, 1);
    const Eigen::Vector3d x = T * Eigen::Vector3d(lm[i].pixel.x, lm[i].pixel.y, 1);
    const Eigen::Index r = Eigen::Index(2 * i);
    M.row(r) << X.transpose(), Eigen::RowVector4d::Zero(), -x.x() * X.transpose();
    M.row(r + 1) << Eigen::RowVector4d::Zero(), X.transpose(), -x.y() * X.transpose();
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(M, Eigen::ComputeFullV);
  const Eigen::VectorXd sv = svd.singularValues();
  if (!(sv[10] > 1e-9 * sv[0])) throw Error("landmarks: degenerate for a perspective camera (coplanar or too few distinct points)");
  const Eigen::VectorXd p = svd.matrixV().col(11);
  Eigen::Matrix<double, 3, 4> Pn;
  Pn << p.segment<4>(0).transpose(), p.segment<4>(4).transpose(), p.segment<4>(8).transpose();
  Eigen::Matrix<double, 3, 4> P = T.inverse() * Pn * U;
  // Points in front: the depth row must be positive at the landmarks.
  if ((P.row(2) * Eigen::Vector4d(lm[0].point.x, lm[0].point.y, lm[0].point.z, 1))(0) < 0) P = -P;
  for (const Landmark& l : lm)
    if ((P.row(2) * Eigen::Vector4d(l.point.x, l.point.y, l.point.z, 1))(0) <= 0)
      throw Error("landmarks: the perspective fit puts the camera among the points (some behind it): check the correspondences");
  // RQ decomposition of the left 3x3 block: B = K R with K upper triangular, R a rotation.
  const Eigen::Matrix3d B = P.block<3, 3>(0, 0);
  Eigen::Matrix3d J;
  J << 0, 0, 1, 0, 1, 0, 1, 0, 0;
  Eigen::HouseholderQR<Eigen::Matrix3d> qr((J * B).transpose());
  Eigen::Matrix3d Q = qr.householderQ();
  Eigen::Matrix3d Rr = qr.matrixQR().triangularView<Eigen::Upper>();
  Eigen::Matrix3d K = J * Rr.transpose() * J;
  Eigen::Matrix3d R = J * Q.transpose();
  for (int i = 0; i < 3; ++i)
    if (K(i, i) < 0) K.col(i) *= -1, R.row(i) *= -1;
  if (R.determinant() < 0) throw Error("landmarks: the fitted camera is mirrored (check the correspondences)");
  const double scale = K(2, 2);
  K /= scale;
  const Eigen::Vector3d t = K.inverse() * P.col(3) / scale;
  LandmarkFit fit;
  Camera& cam = fit.camera;
  cam.width = width, cam.height = height;
  cam.fx = K(0, 0), cam.fy = K(1, 1), cam.cx = K(0, 2), cam.cy = K(1, 2);
  set_rotation(cam, R);
  cam.t = {t.x(), t.y(), t.z()};
  fit.rms_px = rms_error(cam, lm);
  return fit;
}

// Mean cosine between the landmarks' normals and their directions to the camera centre (0 when
// none has a normal).
double facing_of(const Camera& cam, const std::vector<Landmark>& lm) {
  const Vec3d c = camera_center(cam);
  double sum = 0;
  int n = 0;
  for (const Landmark& l : lm) {
    const double nn = length(l.normal);
    if (!(nn > 0)) continue;
    const Vec3d d = c - l.point;
    const double dl = length(d);
    if (!(dl > 0)) continue;
    sum += dot(l.normal, d) / (nn * dl), ++n;
  }
  return n ? sum / n : 0.0;
}

LandmarkFit fit_model(const std::vector<Landmark>& lm, int width, int height, LandmarkModel model) {
  auto ortho = [&]() {
    LandmarkFit a = fit_orthographic(lm, width, height, 1);
    if (lm.size() == 3) {
      // Two exact solutions; with normals the one that sees the surface more head on.
      LandmarkFit b = fit_orthographic(lm, width, height, -1);
      if (facing_of(b.camera, lm) > facing_of(a.camera, lm) + 1e-9) return b;
    }
    return a;
  };
  if (model == LandmarkModel::orthographic) return ortho();
  if (model == LandmarkModel::perspective) return fit_perspective(lm, width, height);
  LandmarkFit o = ortho();
  if (lm.size() < 6) return o;
  try {
    LandmarkFit persp = fit_perspective(lm, width, height);
    if (persp.rms_px <= o.rms_px) return persp;
  } catch (const Error&) {
    // Coplanar landmarks: the orthographic fit stands.
  }
  return o;
}

std::string pixel_text(Vec2d p) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "(%.6g, %.6g)", p.x, p.y);
  return buf;
}

}  // namespace

LandmarkFit fit_landmark_camera(const std::vector<Landmark>& lm, int width, int height, LandmarkModel model) {
  if (width <= 0 || height <= 0) throw Error("landmarks: the image size must be positive");
  for (size_t i = 0; i < lm.size(); ++i) {
    const Landmark& l = lm[i];
    if (!std::isfinite(l.point.x) || !std::isfinite(l.point.y) || !std::isfinite(l.point.z) ||
        !std::isfinite(l.pixel.x) || !std::isfinite(l.pixel.y))
      throw Error("landmarks: a point or pixel is not finite");
    if (l.pixel.x < 0 || l.pixel.y < 0 || l.pixel.x > width || l.pixel.y > height)
      throw Error("landmarks[" + std::to_string(i) + "]: pixel " + pixel_text(l.pixel) + " is outside the " +
                  std::to_string(width) + "x" + std::to_string(height) + " photo");
  }
  if (lm.size() < 3) throw Error("landmarks: at least 3 are needed (" + std::to_string(lm.size()) + " given)");
  if (model == LandmarkModel::perspective && lm.size() < 6)
    throw Error("landmarks: a perspective camera needs at least 6 (" + std::to_string(lm.size()) + " given)");
  // Two landmarks on one 3D point or on one pixel (the same vertex listed twice, a copy-paste slip).
  {
    std::vector<size_t> order(lm.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = i;
    auto same = [&](auto key, const char* what) {
      std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return key(lm[a]) < key(lm[b]); });
      for (size_t k = 1; k < order.size(); ++k)
        if (key(lm[order[k - 1]]) == key(lm[order[k]]))
          throw Error("landmarks[" + std::to_string(std::min(order[k - 1], order[k])) + "] and [" +
                      std::to_string(std::max(order[k - 1], order[k])) + "] are on the same " + what);
    };
    same([](const Landmark& l) { return std::array<double, 3>{l.point.x, l.point.y, l.point.z}; }, "3D point");
    same([](const Landmark& l) { return std::array<double, 2>{l.pixel.x, l.pixel.y}; }, "pixel");
  }
  LandmarkFit fit = fit_model(lm, width, height, model);
  fit.facing = facing_of(fit.camera, lm);
  if (fit.facing < 0) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.2f", fit.facing);
    throw Error(std::string("landmarks: the fitted camera sees the surface from behind (mean facing ") + buf +
                "): the correspondences look mirrored (left and right swapped?)");
  }
  for (const Landmark& l : lm) {
    const auto q = project(fit.camera, l.point);
    fit.residual_px.push_back(q ? std::hypot(q->x - l.pixel.x, q->y - l.pixel.y) : std::numeric_limits<double>::infinity());
  }
  // Leave-one-out, where the others still over-determine the model.
  const LandmarkModel used = fit.orthographic ? LandmarkModel::orthographic : LandmarkModel::perspective;
  const size_t need = fit.orthographic ? 3 : 6;
  if (lm.size() > need) {
    double se = 0;
    size_t n = 0;
    for (size_t i = 0; i < lm.size(); ++i) {
      std::vector<Landmark> rest;
      for (size_t k = 0; k < lm.size(); ++k)
        if (k != i) rest.push_back(lm[k]);
      try {
        const LandmarkFit f = fit_model(rest, width, height, used);
        const auto q = project(f.camera, lm[i].point);
        if (!q) continue;
        se += (q->x - lm[i].pixel.x) * (q->x - lm[i].pixel.x) + (q->y - lm[i].pixel.y) * (q->y - lm[i].pixel.y), ++n;
      } catch (const Error&) {
        // That subset is degenerate: no prediction for landmark i.
      }
    }
    if (n) fit.loo_rms_px = std::sqrt(se / double(n));
  }
  return fit;
}

}  // namespace texforge
