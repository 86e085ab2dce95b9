// Kernelized Movement Primitives (Sec. IV, eq. 17-20; Huang et al., IJRR 2019) with analytic kernel derivatives
// for position + velocity outputs and a Schur-complement adaptation to desired points.
#include "gaitsynth/kmp/kmp.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include "gaitsynth/artifact/kmp_artifact.h"
#include "gaitsynth/core/error.h"
#include "gaitsynth/kmp/gaussian_kernel.h"

namespace gaitsynth {
namespace {

// The powers E^m of the uniform-grid query are re-anchored by a direct exp every this many steps, bounding the
// accumulated rounding to ~32 ulp per kernel value (measured in kmp_prediction_test).
constexpr int kReanchorSteps = 32;
// Absolute deviation from s_0 + n h below which the phases count as a uniform grid.
constexpr double kUniformTolerance = 1e-15;
// Relative symmetry tolerance of a desired covariance.
constexpr double kSymmetryTolerance = 1e-9;

using SmallMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor, 6 * kKmpMaxDesiredPoints,
                                  6 * kKmpMaxDesiredPoints>;
using SmallVector = Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, 6 * kKmpMaxDesiredPoints, 1>;

// The D x D kernel block k(a, b) = [[k, dk/db], [dk/da, d2k/dadb]] (x) I3 (orders = 2) or k I3 (orders = 1).
Matrix6d KernelBlock(double a, double b, double l, int orders) noexcept {
  const GaussianKernelDerivatives g = GaussianKernel(a, b, l);
  Matrix6d k = Matrix6d::Zero();
  for (int r = 0; r < orders; ++r) {
    for (int q = 0; q < orders; ++q) {
      for (int c = 0; c < 3; ++c) k(3 * r + c, 3 * q + c) = g(r, q);
    }
  }
  return k;
}

// K of eq. (20) with the derivative blocks, for the phases s (D N x D N).
Eigen::MatrixXd BuildKernelMatrix(const std::vector<double>& s, double l, int orders) {
  const int d = 3 * orders;
  const int n = static_cast<int>(s.size());
  Eigen::MatrixXd k = Eigen::MatrixXd::Zero(d * n, d * n);
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      k.block(d * i, d * j, d, d) = KernelBlock(s[i], s[j], l, orders).topLeftCorner(d, d);
    }
  }
  return k;
}

// K + lambda Sigma, Sigma = blockdiag(Sigma_1 ... Sigma_N) of eq. (17).
Eigen::MatrixXd AddBlockDiagonal(const Eigen::MatrixXd& k, const std::vector<Eigen::MatrixXd>& sigma, double lambda) {
  Eigen::MatrixXd a = k;
  const int d = static_cast<int>(sigma.front().rows());
  for (std::size_t i = 0; i < sigma.size(); ++i) a.block(d * i, d * i, d, d) += lambda * sigma[i];
  return a;
}

// Lower Cholesky factor of the leading n x n block of a, in place; false if not positive definite.
bool CholeskyInPlace(SmallMatrix* a, int n) noexcept {
  SmallMatrix& m = *a;
  for (int j = 0; j < n; ++j) {
    double diag = m(j, j);
    for (int k = 0; k < j; ++k) diag -= m(j, k) * m(j, k);
    if (!(diag > 0.0) || !std::isfinite(diag)) return false;
    const double ljj = std::sqrt(diag);
    m(j, j) = ljj;
    for (int i = j + 1; i < n; ++i) {
      double v = m(i, j);
      for (int k = 0; k < j; ++k) v -= m(i, k) * m(j, k);
      m(i, j) = v / ljj;
    }
    for (int i = 0; i < j; ++i) m(i, j) = 0.0;
  }
  return true;
}

void ValidateReference(const KmpReference& r, const KmpHyperparameters& h) {
  const int d = r.output_dim;
  if (d != 3 && d != 6) throw Error("Kmp: reference.output_dim must be 3 or 6, got " + std::to_string(d));
  const std::size_t n = r.phase.size();
  if (n < 2) throw Error("Kmp: reference.phase has " + std::to_string(n) + " values, expected at least 2");
  if (r.mean.size() != n || r.covariance.size() != n) {
    throw Error("Kmp: reference has " + std::to_string(n) + " phases but " + std::to_string(r.mean.size()) +
                " means and " + std::to_string(r.covariance.size()) + " covariances");
  }
  for (std::size_t i = 0; i < n; ++i) {
    const std::string at = "[" + std::to_string(i) + "]";
    if (!std::isfinite(r.phase[i]) || r.phase[i] < 0.0 || r.phase[i] > 1.0) {
      throw Error("Kmp: reference.phase" + at + " must be finite within [0, 1]");
    }
    if (i > 0 && !(r.phase[i] > r.phase[i - 1])) throw Error("Kmp: reference.phase" + at + " not strictly increasing");
    if (r.mean[i].size() != d || !r.mean[i].allFinite()) {
      throw Error("Kmp: reference.mean" + at + " must have output_dim finite values");
    }
    if (r.covariance[i].rows() != d || r.covariance[i].cols() != d || !r.covariance[i].allFinite()) {
      throw Error("Kmp: reference.covariance" + at + " must be a finite output_dim x output_dim matrix");
    }
  }
  if (!(h.length_scale > 0.0) || !std::isfinite(h.length_scale)) throw Error("Kmp: kmp.length_scale must be > 0");
  if (!(h.lambda_mean > 0.0) || !std::isfinite(h.lambda_mean)) throw Error("Kmp: kmp.lambda_mean must be > 0");
  if (!(h.lambda_covariance > 0.0) || !std::isfinite(h.lambda_covariance)) {
    throw Error("Kmp: kmp.lambda_covariance must be > 0");
  }
}

}  // namespace

const char* KmpStatusName(KmpStatus status) noexcept {
  switch (status) {
    case KmpStatus::kOk: return "ok";
    case KmpStatus::kPhaseClamped: return "phase_clamped";
    case KmpStatus::kNonFiniteInput: return "non_finite_input";
    case KmpStatus::kPhaseOutOfRange: return "phase_out_of_range";
    case KmpStatus::kTooManyPoints: return "too_many_points";
    case KmpStatus::kNotPositiveDefinite: return "not_positive_definite";
    case KmpStatus::kInvalidDuration: return "invalid_duration";
  }
  return "unknown";
}

KmpDesiredPoint MakeKmpDesiredPoint(double phase, const Eigen::Vector3d& position, const Eigen::Vector3d& dp_ds,
                                    const Eigen::Vector3d& position_variance,
                                    const Eigen::Vector3d& velocity_variance) {
  KmpDesiredPoint p;
  p.phase = phase;
  p.mean << position, dp_ds;
  p.covariance.setZero();
  p.covariance.diagonal() << position_variance, velocity_variance;
  return p;
}

// ---------------------------------------------------------------------------------------------------------------
// Kmp: the immutable model.

Kmp::Kmp(const KmpReference& reference, const KmpHyperparameters& hyperparameters) : hyper_(hyperparameters) {
  ValidateReference(reference, hyperparameters);
  output_dim_ = reference.output_dim;
  orders_ = output_dim_ / 3;
  num_points_ = static_cast<int>(reference.phase.size());
  n_ = output_dim_ * num_points_;
  phases_ = reference.phase;
  mean_ = reference.mean;
  sigma_ = reference.covariance;
  l_ = hyper_.length_scale;
  support_radius_ = std::sqrt(-std::log(kTruncation) / l_);

  // uniform grid: the query replaces N exps by a recurrence
  s0_ = phases_.front();
  h_ = (phases_.back() - s0_) / (num_points_ - 1);
  uniform_ = true;
  for (int i = 0; i < num_points_; ++i) {
    if (std::abs(phases_[i] - (s0_ + i * h_)) > kUniformTolerance) uniform_ = false;
  }
  gauss_table_.resize(num_points_);
  for (int m = 0; m < num_points_; ++m) gauss_table_[m] = std::exp(-l_ * h_ * h_ * m * m);

  // pivoted Cholesky of K_2 (candidates i = orders n + o: point n, derivative order o), greedy on the residual
  // variance relative to the prior variance (1 for k, 2 l for d2k/dadb), until all are below kPivotTolerance
  const int dim = output_dim_;
  const int orders = orders_;
  const int m = orders * num_points_;
  auto k2 = [&](int i, int j) {
    return GaussianKernel(phases_[i / orders], phases_[j / orders], l_)(i % orders, j % orders);
  };
  Eigen::VectorXd residual(m), prior(m);
  for (int i = 0; i < m; ++i) prior[i] = residual[i] = k2(i, i);
  Eigen::MatrixXd f = Eigen::MatrixXd::Zero(m, m);  // columns: Nystroem features of the candidates (temporary)
  int r = 0;
  while (r < m) {
    int best = 0;
    for (int i = 1; i < m; ++i) {
      if (residual[i] / prior[i] > residual[best] / prior[best]) best = i;
    }
    if (!(residual[best] / prior[best] > kPivotTolerance)) break;
    const double pivot = std::sqrt(residual[best]);
    for (int i = 0; i < m; ++i) {
      double v = k2(i, best);
      for (int q = 0; q < r; ++q) v -= f(i, q) * f(best, q);
      f(i, r) = v / pivot;
    }
    for (int i = 0; i < m; ++i) residual[i] -= f(i, r) * f(i, r);
    residual[best] = 0.0;
    pivot_point_.push_back(best / orders);
    pivot_order_.push_back(best % orders);
    ++r;
  }
  rank_ = r;
  l_pivot_ = Eigen::MatrixXd::Zero(r, r);
  for (int p = 0; p < r; ++p) {
    const int i = orders * pivot_point_[p] + pivot_order_[p];
    for (int q = 0; q <= p; ++q) l_pivot_(p, q) = f(i, q);
  }

  // feature-space normal equations: G' = sum_n Psi_n^T Sigma_n^-1 Psi_n, b' = sum_n Psi_n^T Sigma_n^-1 mu_n;
  // P = I + G' / lambda (eq. 18 by the push-through identity), P_c = I + G' / lambda_c (covariance)
  const int r3 = 3 * r;
  Eigen::MatrixXd gram = Eigen::MatrixXd::Zero(r3, r3);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(r3);
  std::vector<Eigen::MatrixXd> psi_t(num_points_, Eigen::MatrixXd::Zero(r3, dim));
  std::vector<Eigen::MatrixXd> precision(num_points_);
  for (int n = 0; n < num_points_; ++n) {
    Eigen::LLT<Eigen::MatrixXd> llt(sigma_[n]);
    if (llt.info() != Eigen::Success) {
      throw Error("Kmp: reference.covariance[" + std::to_string(n) + "] is not positive definite");
    }
    precision[n] = llt.solve(Eigen::MatrixXd::Identity(dim, dim));
    for (int p = 0; p < r; ++p) {
      for (int o = 0; o < orders; ++o) {
        for (int c = 0; c < 3; ++c) psi_t[n](r * c + p, 3 * o + c) = f(orders * n + o, p);
      }
    }
    const Eigen::MatrixXd sp = precision[n] * psi_t[n].transpose();  // D x 3r
    gram.noalias() += psi_t[n] * sp;
    b.noalias() += psi_t[n] * (precision[n] * mean_[n]);
  }
  const Eigen::MatrixXd identity = Eigen::MatrixXd::Identity(r3, r3);
  Eigen::LLT<Eigen::MatrixXd> llt_mean(identity + gram / hyper_.lambda_mean);
  if (llt_mean.info() != Eigen::Success) throw Error("Kmp: K + lambda_mean Sigma is not positive definite");
  p_inv_ = llt_mean.solve(identity);
  w0_ = llt_mean.solve(b / hyper_.lambda_mean);
  Eigen::LLT<Eigen::MatrixXd> llt_cov(identity + gram / hyper_.lambda_covariance);
  if (llt_cov.info() != Eigen::Success) throw Error("Kmp: K + lambda_covariance Sigma is not positive definite");
  // packed by rows (only the covariance query reads it): (3r)(3r + 1)/2 values
  l_cov_.resize(r3 * (r3 + 1) / 2);
  for (int i = 0, k = 0; i < r3; ++i) {
    for (int q = 0; q <= i; ++q) l_cov_[k++] = llt_cov.matrixLLT()(i, q);
  }
  c0_ = w0_;
  ToPivotDual(c0_.data());
  x0_ = Eigen::VectorXd::Zero(n_);
  for (int p = 0; p < r; ++p) {
    for (int c = 0; c < 3; ++c) x0_[dim * pivot_point_[p] + 3 * pivot_order_[p] + c] = c0_[r * c + p];
  }
  // eq. (18) at the reference points: (K + lambda Sigma) alpha = U, so alpha_n = (lambda Sigma_n)^-1 (mu_n - xi(s_n))
  alpha_.resize(n_);
  for (int n = 0; n < num_points_; ++n) {
    alpha_.segment(dim * n, dim) = precision[n] * (mean_[n] - psi_t[n].transpose() * w0_) / hyper_.lambda_mean;
  }
}

Kmp::Kmp(const KmpModel& model) : Kmp(model.reference, model.kmp) {}

Kmp Kmp::Load(const std::string& path) { return Kmp(LoadKmpModel(path)); }

void Kmp::Features(double s, Eigen::Ref<Eigen::MatrixXd> phi) const noexcept {
  const int r = rank_;
  // kappa_o(s)_p = d^o/ds^o d^{o_p}/dz^{o_p} k(s, z_p)
  for (int p = 0; p < r; ++p) {
    const GaussianKernelDerivatives g = GaussianKernel(s, phases_[pivot_point_[p]], l_);
    for (int o = 0; o < orders_; ++o) phi(p, o) = g(o, pivot_order_[p]);
  }
  // phi_o = L_P^-1 kappa_o (forward substitution)
  for (int o = 0; o < orders_; ++o) {
    auto col = phi.col(o);
    l_pivot_.triangularView<Eigen::Lower>().solveInPlace(col);
  }
}

void Kmp::FeatureBlock(const Eigen::Ref<const Eigen::MatrixXd>& phi, Eigen::Ref<Eigen::MatrixXd> psi_t) const noexcept {
  psi_t.setZero();
  for (int p = 0; p < rank_; ++p) {
    for (int o = 0; o < orders_; ++o) {
      for (int c = 0; c < 3; ++c) psi_t(rank_ * c + p, 3 * o + c) = phi(p, o);
    }
  }
}

void Kmp::CovarianceForwardSolve(double* v) const noexcept {
  // row i of the packed factor starts at i (i + 1) / 2: contiguous dot products
  const int r3 = 3 * rank_;
  for (int i = 0; i < r3; ++i) {
    const double* row = l_cov_.data() + static_cast<std::ptrdiff_t>(i) * (i + 1) / 2;
    const double dot = Eigen::Map<const Eigen::VectorXd>(row, i).dot(Eigen::Map<const Eigen::VectorXd>(v, i));
    v[i] = (v[i] - dot) / row[i];
  }
}

void Kmp::ToPivotDual(double* v) const noexcept {
  // per axis c: u = L_P^-T u on the block of entries r c .. r c + r - 1
  for (int c = 0; c < 3; ++c) {
    Eigen::Map<Eigen::VectorXd> u(v + rank_ * c, rank_);
    l_pivot_.triangularView<Eigen::Lower>().transpose().solveInPlace(u);
  }
}

template <class F>
void Kmp::VisitSupport(double s, F&& f) const noexcept {
  const int n_pts = num_points_;
  const double* sp = phases_.data();
  const double l = l_;
  if (uniform_) {
    // nearest grid point n0, then outward (|d| grows, k decreases monotonically):
    // k(s, s_{n0 +- m}) = exp(-l (d0 -+ m h)^2) = k0 E^(+-m) g_m, E = exp(2 l d0 h), g_m = exp(-l h^2 m^2) tabulated
    int n0 = static_cast<int>(std::lround((s - s0_) / h_));
    n0 = std::clamp(n0, 0, n_pts - 1);
    const double d0 = s - sp[n0];
    const double k0 = std::exp(-l * d0 * d0);
    const double c = 2.0 * l * d0 * h_;
    const double* g = gauss_table_.data();
    f(n0, d0, k0);
    const double e_up = std::exp(c);
    double em = 1.0;
    for (int n = n0 + 1, m = 1; n < n_pts; ++n, ++m) {
      // E^m by products, re-anchored by a direct exp every kReanchorSteps: relative error <= kReanchorSteps ulp
      em = (m % kReanchorSteps == 0) ? std::exp(c * m) : em * e_up;
      const double k = k0 * em * g[m];
      if (k < kTruncation) break;
      f(n, s - sp[n], k);
    }
    const double e_down = 1.0 / e_up;
    em = 1.0;
    for (int n = n0 - 1, m = 1; n >= 0; --n, ++m) {
      em = (m % kReanchorSteps == 0) ? std::exp(-c * m) : em * e_down;
      const double k = k0 * em * g[m];
      if (k < kTruncation) break;
      f(n, s - sp[n], k);
    }
    return;
  }
  // general phases: the window |s - s_n| <= radius where k >= kTruncation
  const double* lo = std::lower_bound(sp, sp + n_pts, s - support_radius_);
  const double* hi = std::upper_bound(sp, sp + n_pts, s + support_radius_);
  for (const double* p = lo; p < hi; ++p) {
    const double d = s - *p;
    const double k = std::exp(-l * d * d);
    if (k >= kTruncation) f(static_cast<int>(p - sp), d, k);
  }
}


// ---------------------------------------------------------------------------------------------------------------
// KmpAdaptation: the per-swing workspace.
//
// The reference posterior (features) conditioned on the desired points by block elimination, the same algebra as
// the (N + L) factorization: the small Schur complement S = C_0(D-bar, D-bar) + lambda Sigma-bar is formed from the
// posterior covariance itself, Psi_i P^-1 Psi_j^T (P^-1 explicit: its eigenvalues lie in (0, 1], no difference of
// O(1) terms as in C - B^T A^-1 B), plus the exact Nystroem residual.

KmpAdaptation::KmpAdaptation(const Kmp& kmp) : kmp_(&kmp) {
  const int r3 = 3 * kmp.rank_;
  const int dim = kmp.output_dim_;
  const int dl = dim * kKmpMaxDesiredPoints;
  phi_ = Eigen::MatrixXd::Zero(kmp.rank_, kmp.orders_ * kKmpMaxDesiredPoints);
  z_mean_ = Eigen::MatrixXd::Zero(r3, dl);
  g_mean_ = Eigen::MatrixXd::Zero(r3, dl);
  z_cov_ = Eigen::MatrixXd::Zero(r3, dl);
  s0_mean_ = SmallMatrix::Zero(dl, dl);
  chol_cov_ = SmallMatrix::Zero(dl, dl);
  base_at_points_ = SmallVector::Zero(dl);
  y_ = SmallVector::Zero(dl);
  c_ = kmp.c0_;
  x_ = kmp.x0_;
  x_scratch_ = kmp.x0_;
  phi_s_ = Eigen::MatrixXd::Zero(kmp.rank_, kmp.orders_);
  z_s_ = Eigen::MatrixXd::Zero(r3, dim);
  for (auto& c : covariances_) c.setIdentity();
}

Matrix6d KmpAdaptation::Residual(double a, const Eigen::Ref<const Eigen::MatrixXd>& phi_a, double b,
                                 const Eigen::Ref<const Eigen::MatrixXd>& phi_b) const noexcept {
  const Kmp& m = *kmp_;
  const GaussianKernelDerivatives g = GaussianKernel(a, b, m.l_);
  Matrix6d out = Matrix6d::Zero();
  for (int o = 0; o < m.orders_; ++o) {
    for (int q = 0; q < m.orders_; ++q) {
      const double v = g(o, q) - phi_a.col(o).dot(phi_b.col(q));
      for (int c = 0; c < 3; ++c) out(3 * o + c, 3 * q + c) = v;
    }
  }
  return out;
}

void KmpAdaptation::Scatter(const Eigen::VectorXd& c, Eigen::VectorXd* x) const noexcept {
  const Kmp& m = *kmp_;
  const int dim = m.output_dim_;
  for (int p = 0; p < m.rank_; ++p) {
    double* slot = x->data() + dim * m.pivot_point_[p] + 3 * m.pivot_order_[p];
    slot[0] = c[p], slot[1] = c[m.rank_ + p], slot[2] = c[2 * m.rank_ + p];
  }
}

KmpStatus KmpAdaptation::SetDesiredPhases(const double* phases, int count) noexcept {
  if (count < 0 || count > kKmpMaxDesiredPoints) return KmpStatus::kTooManyPoints;
  for (int j = 0; j < count; ++j) {
    if (!std::isfinite(phases[j])) return KmpStatus::kNonFiniteInput;
    if (phases[j] < 0.0 || phases[j] > 1.0) return KmpStatus::kPhaseOutOfRange;
  }
  const Kmp& m = *kmp_;
  const int dim = m.output_dim_;
  const int orders = m.orders_;
  const int dl = dim * count;
  const int r = m.rank_;
  const auto lpt = m.l_pivot_.triangularView<Eigen::Lower>().transpose();
  // Psi_j, X_j = P^-1 Psi_j^T and G_j = (L_P^-T (x) I3)(Psi_j^T - X_j), only for the blocks whose phase changed.
  // Psi_j^T is block sparse (axis c: rows r c .. r c + r - 1 only), so X_j is 3 products (3r x r)(r x orders).
  for (int j = 0; j < count; ++j) {
    if (v_valid_[j] && phases_[j] == phases[j]) continue;
    auto phi = phi_.middleCols(orders * j, orders);
    m.Features(phases[j], phi);
    m.FeatureBlock(phi, z_s_);  // Psi_j^T
    // (matrix-vector products and vector solves: the matrix forms would allocate Eigen's blocking workspace)
    // one pass over each column of P^-1 for both derivative orders (the product is memory-bound)
    for (int c = 0; c < 3; ++c) {
      for (int o = 0; o < orders; ++o) z_mean_.col(dim * j + 3 * o + c).setZero();
      for (int k = 0; k < r; ++k) {
        const auto a = m.p_inv_.col(r * c + k);
        for (int o = 0; o < orders; ++o) z_mean_.col(dim * j + 3 * o + c).noalias() += phi(k, o) * a;
      }
    }
    auto g = g_mean_.middleCols(dim * j, dim);
    g = z_s_ - z_mean_.middleCols(dim * j, dim);
    for (int col = 0; col < dim; ++col) {
      for (int c = 0; c < 3; ++c) {
        auto block = g.col(col).segment(r * c, r);
        lpt.solveInPlace(block);
      }
    }
    phases_[j] = phases[j];
    v_valid_[j] = true;
    v_cov_valid_[j] = false;
  }
  count_ = count;
  // S0 = C_0(D-bar, D-bar) = Z^T Z + residual, and xi_0(D-bar) = Psi_j w_0
  s0_mean_.setZero(dl, dl);
  base_at_points_.setZero(dl);
  for (int i = 0; i < count; ++i) {
    for (int j = 0; j <= i; ++j) {
      const Matrix6d res = Residual(phases_[i], phi_.middleCols(orders * i, orders), phases_[j],
                                    phi_.middleCols(orders * j, orders));
      // Psi_i X_j: row (o, c) of Psi_i is phi_{i,o} on the block of axis c
      for (int a = 0; a < dim; ++a) {
        const auto phi_ia = phi_.col(orders * i + a / 3);
        for (int b = 0; b < dim; ++b) {
          const double v = phi_ia.dot(z_mean_.col(dim * j + b).segment(r * (a % 3), r)) + res(a, b);
          s0_mean_(dim * i + a, dim * j + b) = v;
          s0_mean_(dim * j + b, dim * i + a) = v;
        }
      }
    }
    for (int a = 0; a < dim; ++a) {
      base_at_points_[dim * i + a] = phi_.col(orders * i + a / 3).dot(m.w0_.segment(r * (a % 3), r));
    }
  }
  // un-adapted until the values arrive
  values_set_ = false;
  covariance_ready_ = false;
  x_ = m.x0_;
  c_ = m.c0_;
  y_.setZero(dl);
  return KmpStatus::kOk;
}

KmpStatus KmpAdaptation::SetDesiredValues(const Vector6d* means, const Matrix6d* covariances) noexcept {
  const Kmp& m = *kmp_;
  const int dim = m.output_dim_;
  const int dl = dim * count_;
  // check the inputs before touching the state
  for (int j = 0; j < count_; ++j) {
    const auto mu = means[j].head(dim);
    const auto cov = covariances[j].topLeftCorner(dim, dim);
    if (!mu.allFinite() || !cov.allFinite()) return KmpStatus::kNonFiniteInput;
    const double scale = std::max(1.0, cov.cwiseAbs().maxCoeff());
    if ((cov - cov.transpose()).cwiseAbs().maxCoeff() > kSymmetryTolerance * scale) {
      return KmpStatus::kNotPositiveDefinite;
    }
    const bool spd = dim == 6 ? Eigen::LLT<Matrix6d>(covariances[j]).info() == Eigen::Success
                              : Eigen::LLT<Eigen::Matrix3d>(covariances[j].topLeftCorner<3, 3>()).info() == Eigen::Success;
    if (!spd) return KmpStatus::kNotPositiveDefinite;
  }
  // S = S0 + lambda Sigma-bar, factorized (Eigen's unblocked LLT in fixed-capacity storage: no allocation)
  SmallMatrix sm = s0_mean_;
  for (int j = 0; j < count_; ++j) {
    sm.block(dim * j, dim * j, dim, dim) += m.hyper_.lambda_mean * covariances[j].topLeftCorner(dim, dim);
  }
  const Eigen::LLT<SmallMatrix> llt(sm);
  if (llt.info() != Eigen::Success || (dl > 0 && !std::isfinite(llt.matrixLLT()(dl - 1, dl - 1)))) {
    return KmpStatus::kNotPositiveDefinite;
  }
  // y = S^-1 (mu-bar - xi_0(D-bar)), c = c_0 - G y
  SmallVector y(dl);
  for (int j = 0; j < count_; ++j) {
    y.segment(dim * j, dim) = means[j].head(dim) - base_at_points_.segment(dim * j, dim);
  }
  llt.solveInPlace(y);
  c_ = m.c0_;
  c_.noalias() -= g_mean_.leftCols(dl) * y;
  Scatter(c_, &x_scratch_);
  // commit
  x_.swap(x_scratch_);
  y_ = y;
  for (int j = 0; j < count_; ++j) covariances_[j] = covariances[j];
  values_set_ = true;
  covariance_ready_ = false;
  return KmpStatus::kOk;
}
KmpStatus KmpAdaptation::Adapt(const KmpDesiredPoint* points, int count) noexcept {
  if (count < 0 || count > kKmpMaxDesiredPoints) return KmpStatus::kTooManyPoints;
  double phases[kKmpMaxDesiredPoints];
  Vector6d means[kKmpMaxDesiredPoints];
  Matrix6d covs[kKmpMaxDesiredPoints];
  for (int j = 0; j < count; ++j) {
    phases[j] = points[j].phase;
    means[j] = points[j].mean;
    covs[j] = points[j].covariance;
  }
  const KmpStatus st = SetDesiredPhases(phases, count);
  if (st != KmpStatus::kOk) return st;
  return SetDesiredValues(means, covs);
}

void KmpAdaptation::Clear() noexcept {
  count_ = 0;
  values_set_ = false;
  covariance_ready_ = false;
  x_ = kmp_->x0_;
  c_ = kmp_->c0_;
}

KmpStatus KmpAdaptation::QueryMean(double s, Vector6d* mean) const noexcept {
  if (!std::isfinite(s)) return KmpStatus::kNonFiniteInput;
  KmpStatus status = KmpStatus::kOk;
  if (s < 0.0 || s > 1.0) {
    s = std::clamp(s, 0.0, 1.0);
    status = KmpStatus::kPhaseClamped;
  }
  const Kmp& m = *kmp_;
  const double two_l = 2.0 * m.l_;
  const double* x = x_.data();
  double p0 = 0.0, p1 = 0.0, p2 = 0.0, v0 = 0.0, v1 = 0.0, v2 = 0.0;
  // eq. (18): xi(s) = sum_n k(s, s_n) x_n (+ desired points), with the analytic derivative blocks
  if (m.orders_ == 2) {
    m.VisitSupport(s, [&](int n, double d, double k) {
      const double* a = x + 6 * n;
      const double t = two_l * d * k;        // dk/db
      const double u = two_l * (k - d * t);  // d2k/dadb
      p0 += k * a[0] + t * a[3];
      p1 += k * a[1] + t * a[4];
      p2 += k * a[2] + t * a[5];
      v0 += u * a[3] - t * a[0];
      v1 += u * a[4] - t * a[1];
      v2 += u * a[5] - t * a[2];
    });
  } else {
    m.VisitSupport(s, [&](int n, double d, double k) {
      const double* a = x + 3 * n;
      const double t = two_l * d * k;
      p0 += k * a[0];
      p1 += k * a[1];
      p2 += k * a[2];
      v0 -= t * a[0];
      v1 -= t * a[1];
      v2 -= t * a[2];
    });
  }
  (*mean) << p0, p1, p2, v0, v1, v2;
  if (values_set_) {
    const int dim = m.output_dim_;
    for (int j = 0; j < count_; ++j) {
      const Matrix6d kb = KernelBlock(s, phases_[j], m.l_, 2);
      const Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 6, 1>> yj(y_.data() + dim * j, dim);
      *mean += kb.leftCols(dim) * yj;
    }
  }
  return status;
}

KmpStatus KmpAdaptation::Query(double s, Eigen::Vector3d* position, Eigen::Vector3d* dp_ds) const noexcept {
  Vector6d xi;
  const KmpStatus st = QueryMean(s, &xi);
  if (st != KmpStatus::kOk && st != KmpStatus::kPhaseClamped) return st;
  *position = xi.head<3>();
  *dp_ds = xi.tail<3>();
  return st;
}

Vector6d KmpAdaptation::QueryMeanDirect(double s) const noexcept {
  const Kmp& m = *kmp_;
  const int dim = m.output_dim_;
  Vector6d xi = Vector6d::Zero();
  for (int n = 0; n < m.num_points_; ++n) {
    xi += KernelBlock(s, m.phases_[n], m.l_, 2).leftCols(dim) * x_.segment(dim * n, dim);
  }
  if (values_set_) {
    for (int j = 0; j < count_; ++j) xi += KernelBlock(s, phases_[j], m.l_, 2).leftCols(dim) * y_.segment(dim * j, dim);
  }
  return xi;
}

KmpStatus KmpAdaptation::PrepareCovariance() noexcept {
  const Kmp& m = *kmp_;
  const int dim = m.output_dim_;
  const int orders = m.orders_;
  const int count = values_set_ ? count_ : 0;
  const int dl = dim * count;
  // Z_c = R_c^-1 Psi_j^T for the covariance system, then the factor of S_c = C_0c(D-bar, D-bar) + lambda_c Sigma-bar
  for (int j = 0; j < count; ++j) {
    if (v_cov_valid_[j]) continue;
    m.FeatureBlock(phi_.middleCols(orders * j, orders), z_cov_.middleCols(dim * j, dim));
    for (int c = dim * j; c < dim * (j + 1); ++c) m.CovarianceForwardSolve(z_cov_.col(c).data());
    v_cov_valid_[j] = true;
  }
  SmallMatrix sc(dl, dl);
  for (int i = 0; i < count; ++i) {
    for (int j = 0; j <= i; ++j) {
      const Matrix6d res = Residual(phases_[i], phi_.middleCols(orders * i, orders), phases_[j],
                                    phi_.middleCols(orders * j, orders));
      for (int a = 0; a < dim; ++a) {
        for (int b = 0; b < dim; ++b) {
          const double v = z_cov_.col(dim * i + a).dot(z_cov_.col(dim * j + b)) + res(a, b);
          sc(dim * i + a, dim * j + b) = v;
          sc(dim * j + b, dim * i + a) = v;
        }
      }
    }
    sc.block(dim * i, dim * i, dim, dim) += m.hyper_.lambda_covariance * covariances_[i].topLeftCorner(dim, dim);
  }
  if (!CholeskyInPlace(&sc, dl)) return KmpStatus::kNotPositiveDefinite;
  chol_cov_ = sc;
  covariance_ready_ = true;
  return KmpStatus::kOk;
}

KmpStatus KmpAdaptation::QueryCovariance(double s, Matrix6d* covariance) noexcept {
  if (!std::isfinite(s)) return KmpStatus::kNonFiniteInput;
  KmpStatus status = KmpStatus::kOk;
  if (s < 0.0 || s > 1.0) {
    s = std::clamp(s, 0.0, 1.0);
    status = KmpStatus::kPhaseClamped;
  }
  if (!covariance_ready_) {
    const KmpStatus st = PrepareCovariance();
    if (st != KmpStatus::kOk) return st;
  }
  const Kmp& m = *kmp_;
  const int dim = m.output_dim_;
  const int orders = m.orders_;
  const int count = values_set_ ? count_ : 0;
  const int dl = dim * count;
  // z = R_c^-1 Psi(s)^T: C_0c(s, s) = z^T z + residual (the posterior covariance given the reference points)
  m.Features(s, phi_s_);
  m.FeatureBlock(phi_s_, z_s_);
  for (int c = 0; c < dim; ++c) m.CovarianceForwardSolve(z_s_.col(c).data());
  Matrix6d c_ss = Residual(s, phi_s_, s, phi_s_);
  for (int a = 0; a < dim; ++a) {
    for (int b = 0; b <= a; ++b) {
      c_ss(a, b) += z_s_.col(a).dot(z_s_.col(b));
      c_ss(b, a) = c_ss(a, b);
    }
  }
  // desired points: t = L_Sc^-1 C_0c(D-bar, s), quad = t^T t
  Matrix6d quad = Matrix6d::Zero();
  if (count > 0) {
    SmallMatrix t(dl, dim);
    for (int j = 0; j < count; ++j) {
      const Matrix6d res = Residual(phases_[j], phi_.middleCols(orders * j, orders), s, phi_s_);
      for (int a = 0; a < dim; ++a) {
        for (int b = 0; b < dim; ++b) t(dim * j + a, b) = z_cov_.col(dim * j + a).dot(z_s_.col(b)) + res(a, b);
      }
    }
    for (int c = 0; c < dim; ++c) {
      for (int i = 0; i < dl; ++i) {
        double v = t(i, c);
        for (int k = 0; k < i; ++k) v -= chol_cov_(i, k) * t(k, c);
        t(i, c) = v / chol_cov_(i, i);
      }
    }
    for (int r = 0; r < dim; ++r) {
      for (int c = 0; c < dim; ++c) quad(r, c) = t.col(r).dot(t.col(c));
    }
  }
  // (M / lambda_c)(C_0c(s, s) - C_0c(s, D-bar) S_c^-1 C_0c(D-bar, s)), M = N + L (KMP paper, covariance prediction)
  const double scale = static_cast<double>(m.num_points_ + count) / m.hyper_.lambda_covariance;
  Matrix6d cov = c_ss - quad;
  cov = 0.5 * (cov + cov.transpose()).eval();
  covariance->setZero();
  covariance->topLeftCorner(dim, dim) = scale * cov.topLeftCorner(dim, dim);
  return status;
}
// ---------------------------------------------------------------------------------------------------------------
// KmpNaive: the (N + L)-point system from scratch.

KmpNaive::KmpNaive(const Kmp& kmp, const std::vector<KmpDesiredPoint>& points, bool with_covariance)
    : kmp_(&kmp), with_covariance_(with_covariance) {
  const int dim = kmp.output_dim();
  phases_ = kmp.phases();
  std::vector<Eigen::MatrixXd> sigma = kmp.reference_covariance();
  std::vector<Eigen::VectorXd> mean = kmp.reference_mean();
  for (const auto& p : points) {
    phases_.push_back(p.phase);
    sigma.push_back(p.covariance.topLeftCorner(dim, dim));
    mean.push_back(p.mean.head(dim));
  }
  const Eigen::MatrixXd k = BuildKernelMatrix(phases_, kmp.hyperparameters().length_scale, dim / 3);
  Eigen::VectorXd u(dim * phases_.size());
  for (std::size_t i = 0; i < phases_.size(); ++i) u.segment(dim * i, dim) = mean[i];
  Eigen::LLT<Eigen::MatrixXd> llt(AddBlockDiagonal(k, sigma, kmp.hyperparameters().lambda_mean));
  if (llt.info() != Eigen::Success) throw Error("KmpNaive: extended K + lambda Sigma is not positive definite");
  alpha_ = llt.solve(u);
  if (with_covariance) {
    llt_cov_.compute(AddBlockDiagonal(k, sigma, kmp.hyperparameters().lambda_covariance));
    if (llt_cov_.info() != Eigen::Success) throw Error("KmpNaive: extended K + lambda_c Sigma is not positive definite");
  }
}

Vector6d KmpNaive::Mean(double s) const {
  const int dim = kmp_->output_dim();
  const double l = kmp_->hyperparameters().length_scale;
  Vector6d xi = Vector6d::Zero();
  for (std::size_t i = 0; i < phases_.size(); ++i) {
    xi += KernelBlock(s, phases_[i], l, 2).leftCols(dim) * alpha_.segment(dim * i, dim);
  }
  return xi;
}

Matrix6d KmpNaive::Covariance(double s) const {
  if (!with_covariance_) throw Error("KmpNaive: built without covariance");
  const int dim = kmp_->output_dim();
  const int orders = dim / 3;
  const double l = kmp_->hyperparameters().length_scale;
  Eigen::MatrixXd kt(dim * phases_.size(), dim);  // k~(s)^T
  for (std::size_t i = 0; i < phases_.size(); ++i) {
    kt.block(dim * i, 0, dim, dim) = KernelBlock(phases_[i], s, l, orders).topLeftCorner(dim, dim);
  }
  Eigen::MatrixXd quad = kt.transpose() * llt_cov_.solve(kt);
  quad = 0.5 * (quad + quad.transpose()).eval();
  const double scale = static_cast<double>(phases_.size()) / kmp_->hyperparameters().lambda_covariance;
  Matrix6d cov = Matrix6d::Zero();
  cov.topLeftCorner(dim, dim) = scale * (KernelBlock(s, s, l, orders).topLeftCorner(dim, dim) - quad);
  return cov;
}

}  // namespace gaitsynth
