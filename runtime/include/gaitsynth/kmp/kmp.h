#pragma once

#include <string>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "gaitsynth/artifact/kmp_model.h"

namespace gaitsynth {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

// Capacity of the adaptation workspace: start point, mid-swing via-point, end-point, one spare.
inline constexpr int kKmpMaxDesiredPoints = 4;

// Outcome of a per-tick call. Anything but kOk / kPhaseClamped leaves the previous state (and outputs) untouched.
enum class KmpStatus {
  kOk,
  kPhaseClamped,         // query phase outside [0, 1]: clamped to it, the output is valid
  kNonFiniteInput,       // NaN/inf phase, mean or covariance: rejected
  kPhaseOutOfRange,      // desired-point phase outside [0, 1]: rejected (not clamped)
  kTooManyPoints,        // count < 0 or > kKmpMaxDesiredPoints
  kNotPositiveDefinite,  // a desired covariance is not symmetric positive definite: rejected
  kInvalidDuration,      // swing duration not > 0, or not after the current time
};

const char* KmpStatusName(KmpStatus status) noexcept;

// A desired point of D-bar = {s_l, mu_l, Sigma_l} (Sec. IV): phase, mean [p; dp/ds] (m, m per unit phase) and
// covariance in the same units. Small variances make a hard requirement, large ones (kKmpFreeVariance) leave a
// component free (position-only, velocity-only, a single axis). With output_dim 3 only the first 3 entries count.
struct KmpDesiredPoint {
  double phase = 0.0;
  Vector6d mean = Vector6d::Zero();
  Matrix6d covariance = Matrix6d::Identity();
};

inline constexpr double kKmpFreeVariance = 1e6;

// Builds a desired point with diagonal covariance from per-axis variances of position and velocity.
KmpDesiredPoint MakeKmpDesiredPoint(double phase, const Eigen::Vector3d& position, const Eigen::Vector3d& dp_ds,
                                    const Eigen::Vector3d& position_variance,
                                    const Eigen::Vector3d& velocity_variance);

// The immutable KMP model (Pinocchio-style Model): built once from the GMR reference D_r and the hyperparameters.
// Construction validates and allocates and may throw Error; everything per tick lives in KmpAdaptation.
//
// Structure (issue 5: speed and memory). The kernel is a scalar Gaussian times a fixed output pattern,
// K = K_2 (x) I3 with K_2 the (orders N)^2 matrix of k and its derivatives, and its numerical rank is small
// (the Gaussian's spectrum decays like exp(-w^2 / 4 l)): a pivoted Cholesky of K_2 to the relative residual
// kPivotTolerance keeps r pivots (point, derivative order), measured on the synthetic swing (kmp_test_models.h):
// r = 48 / 49 / 48 (l = 100) and 98 / 97 / 98 (l = 500) at N = 100 / 200 / 400 (48 and 99 at N = 1000): set by
// l, not by N, once the grid resolves the kernel. Worst case (a kernel the grid does not resolve, l -> inf):
// r <= orders N, and then the memory below is that of the dense method, (3 orders N)^2 (3/2) doubles. With Nystroem features
// phi(s) = L_P^-1 kappa(s) (kappa = kernel against the pivots), K ~ Psi Psi^T, Psi = phi^T (x) I3, and eq. (18)
// becomes ridge regression in R^{3r}: P = I + sum_n Psi_n^T (lambda Sigma_n)^-1 Psi_n, w_0 = P^-1 b_0. The query keeps
// the dual form over the pivots, xi(s) = sum_p k(s, z_p) c_p with c = (L_P^-T (x) I3) w (exact in exact arithmetic
// for kappa's span). The query (issue 5) sums over the M <= r distinct pivot points and the L desired points only,
// M + L kernel blocks independent of N (M = 42 / 43 at l = 100, 81 / 85 at l = 500 for N = 100 / 200): on a uniform
// grid by a recurrence outward from the nearest grid point (E^gap tabulated, a direct exp every kReanchorCenters
// centers), otherwise by vectorized exps. Memory: P^-1 (3r)^2 and the packed factor of P_c (covariance, lambda_c), (3r)^2 / 2, instead
// of two (D N)^2 factors.
// Deviation: the kernel is replaced by its rank-r Nystroem approximation; the residual (< kPivotTolerance
// relative on the reference points) is added back exactly in the desired-point blocks; the results agree with the
// naive full rebuild to the tolerances measured in kmp_adaptation_test / kmp_prediction_test.
class Kmp {
 public:
  Kmp(const KmpReference& reference, const KmpHyperparameters& hyperparameters);
  explicit Kmp(const KmpModel& model);
  static Kmp Load(const std::string& path);  // through the validating loader

  int num_points() const noexcept { return num_points_; }
  int output_dim() const noexcept { return output_dim_; }
  const std::vector<double>& phases() const noexcept { return phases_; }
  const KmpHyperparameters& hyperparameters() const noexcept { return hyper_; }
  // True when the phases are a uniform grid (informational: the query sums over the pivot points, any grid).
  bool uniform_grid() const noexcept { return uniform_; }
  // Kernel values below this are dropped from sums (relative error contribution measured in tests).
  static constexpr double kTruncation = 1e-18;
  // Pivoted Cholesky of K_2 stops when every candidate's residual variance is below this fraction of its prior
  // variance. The update residual_i -= f_i^2 cancels down from the prior, so a residual carries an absolute rounding
  // error of a few eps prior_i: at 1e-16 (below eps) the last 10-45 pivots were rounding noise (relative pivot^2
  // ~1e-16, rank growing with N: 58 -> 77 at l = 100, 114 -> 144 at l = 500 for N = 100 -> 1000, cond(L_P) 5e9-2e10).
  // 1e-14 (45 eps) is the smallest measured value with every accepted pivot above the floor (smallest relative
  // pivot^2 1.0e-14 .. 4.8e-14) and the rank independent of N (+-1); cond(L_P) 5e8 (l = 100) / 2.5e9 (l = 500).
  // Larger tolerances trade accuracy for rank: 2.2e-14 (100 eps) cut l = 500 to 96 pivots but raised the Schur vs
  // naive mismatch 10x (2e-9 -> 1.5e-8), 1e-13 and 1e-12 another 3-30x (kmp_adaptation_test).
  static constexpr double kPivotTolerance = 1e-14;
  // Number r of pivots (the feature dimension per axis).
  int rank() const noexcept { return rank_; }
  // Number M <= r of distinct pivot points: the query sums M + L kernel blocks, independent of N.
  int num_query_centers() const noexcept { return num_centers_; }

  // (K + lambda Sigma)^-1 U of eq. (18) on the reference points, for tests and tools (alpha_n = (lambda
  // Sigma_n)^-1 (mu_n - xi(s_n)), from the feature-space solution).
  const Eigen::VectorXd& alpha() const noexcept { return alpha_; }
  const std::vector<Eigen::MatrixXd>& reference_covariance() const noexcept { return sigma_; }
  const std::vector<Eigen::VectorXd>& reference_mean() const noexcept { return mean_; }

 private:
  friend class KmpAdaptation;
  friend class KmpNaive;

  // Features phi_o(s) = L_P^-1 kappa_o(s) for the derivative orders o < orders_ into the columns of phi (r x orders).
  void Features(double s, Eigen::Ref<Eigen::MatrixXd> phi) const noexcept;
  // Psi(s)^T (3r x D) from the features, axis-major: entry (r c + p, 3o + c) = phi_o(s)_p.
  void FeatureBlock(const Eigen::Ref<const Eigen::MatrixXd>& phi, Eigen::Ref<Eigen::MatrixXd> psi_t) const noexcept;
  // In place: v (3r) <- R_c^-1 v with the packed covariance factor.
  void CovarianceForwardSolve(double* v) const noexcept;
  // In place: v (3r) <- (L_P^-T (x) I3) v, feature weights to pivot-dual weights.
  void ToPivotDual(double* v) const noexcept;

  int num_points_ = 0;
  int output_dim_ = 6;
  int orders_ = 2;  // derivative orders per axis: 2 for [p; dp/ds], 1 for p
  int n_ = 0;       // output_dim * num_points
  std::vector<double> phases_;
  std::vector<Eigen::VectorXd> mean_;
  std::vector<Eigen::MatrixXd> sigma_;
  KmpHyperparameters hyper_;
  double l_ = 0.0;
  bool uniform_ = false;
  int rank_ = 0;                      // r
  std::vector<int> pivot_point_;      // reference index n_p of pivot p
  std::vector<int> pivot_order_;      // derivative order o_p of pivot p
  Eigen::MatrixXd l_pivot_;           // r x r lower factor L_P of K_2 on the pivots
  Eigen::MatrixXd p_inv_;             // 3r x 3r P^-1 (lambda_mean)
  Eigen::VectorXd l_cov_;             // lower Cholesky factor of P_c (lambda_covariance), packed by rows
  Eigen::VectorXd w0_;                // P^-1 b_0: un-adapted feature weights
  Eigen::VectorXd c0_;                // (L_P^-T (x) I3) w_0: un-adapted pivot-dual weights (3r)
  Eigen::VectorXd x0_;                // pivot-dual weights of w_0 scattered onto the D N reference slots
  Eigen::VectorXd alpha_;             // (K + lambda Sigma)^-1 U
  // Query centers (issue 5): the M distinct pivot points, then kKmpMaxDesiredPoints slots for the desired points,
  // padded to a multiple of kQueryChunk. Weights structure-of-arrays, 6 rows of center_capacity_: [a_0; a_1], the
  // order-0 and order-1 dual weights per axis (zero where a point is not a pivot of that order).
  static constexpr int kQueryChunk = 8;
  int num_centers_ = 0;                // M
  int center_capacity_ = 0;
  std::vector<int> pivot_center_;      // center index m of pivot p
  std::vector<int> center_point_;      // reference index of center m, ascending
  // Uniform grid: the query walks outward from the nearest grid point over the centers with the recurrence
  // k(s, s_{n0 +- m}) = k0 E^(+-m) g_m (E = exp(2 l d0 h), g_m = exp(-l h^2 m^2) tabulated), E^gap from a table.
  static constexpr int kMaxRecurrenceGap = 32;  // larger gaps between centers: exps per center instead
  static constexpr int kReanchorCenters = 16;   // a direct exp every this many centers bounds the rounding
  std::vector<int> first_center_;      // first center at or above grid point n (N + 1 entries)
  std::vector<double> gauss_table_;    // g_m, m = 0 .. N-1
  int max_gap_ = 0;                    // largest index gap between centers (and to the grid's ends)
  bool recurrence_ = false;            // uniform grid and max_gap_ <= kMaxRecurrenceGap, else exps per center
  double s0_ = 0.0, h_ = 0.0;
  Eigen::VectorXd center_phase0_;      // center phases (desired slots 0)
  Eigen::VectorXd center_weight0_;     // 6 x capacity: the un-adapted weights c_0
};

// The workspace (Pinocchio-style Data) of one swing: the desired points, the Schur complement over them and the
// adapted weights. Built once per Kmp (allocates); every method below is noexcept, allocation-free, log-free.
//
// Adaptation (Sec. IV, D~ = D-bar u D) by conditioning the reference posterior on the L desired points: with
// C_0(a, b) = k(a, b) - k(a, D) A^-1 k(D, b) the posterior covariance given D (A = K + lambda Sigma), in features
// C_0(a, b) = Psi(a) P^-1 Psi(b)^T + [k(a, b) - Psi(a) Psi(b)^T] (the bracket: the Nystroem residual, exact),
//   S = C_0(D-bar, D-bar) + lambda Sigma-bar,  y = S^-1 (mu-bar - xi_0(D-bar)),  xi(s) = xi_0(s) + C_0(s, D-bar) y,
// which equals the (N + L)-point solution of eq. (18) (block elimination). In the query's pivot-dual form
// xi(s) = kappa(s) (c_0 - G y) + k(s, D-bar) y with G_j = (L_P^-T (x) I3)(I - P^-1) Psi_j^T.
class KmpAdaptation {
 public:
  explicit KmpAdaptation(const Kmp& kmp);

  // Sets the phases of L <= kKmpMaxDesiredPoints desired points (a): for the column blocks whose phase changed,
  // the features Psi_j, X_j = P^-1 Psi_j^T (18 r^2) and G_j (an L_P^-T solve with 3 D right-hand sides, 9 r^2):
  // independent of N; then the blocks of S0 = C_0(D-bar, D-bar) that involve a changed phase. Values are reset:
  // until SetDesiredValues the model is un-adapted.
  // Phases outside [0, 1] are rejected (kPhaseOutOfRange), not clamped.
  KmpStatus SetDesiredPhases(const double* phases, int count) noexcept;
  // New means and covariances at the phases set (b): a 6L solve and c = c_0 - G y (3r x 6L). The factor of the
  // 6L Schur system is re-used while phases and covariances repeat (bitwise), and a covariance equal to the
  // accepted one is not re-validated; a changed one costs its check and the 6L refactorization.
  KmpStatus SetDesiredValues(const Vector6d* means, const Matrix6d* covariances) noexcept;
  // (a) then (b).
  KmpStatus Adapt(const KmpDesiredPoint* points, int count) noexcept;
  void Clear() noexcept;

  // Mean position and dp/ds at phase s (c), eq. (18). s outside [0, 1] is clamped (kPhaseClamped).
  KmpStatus Query(double s, Eigen::Vector3d* position, Eigen::Vector3d* dp_ds) const noexcept;
  // Same as [p; dp/ds].
  KmpStatus QueryMean(double s, Vector6d* mean) const noexcept;
  // Covariance of [p; dp/ds] (KMP paper): (M / lambda_c) (k(s,s) - k~ (K~ + lambda_c Sigma~)^-1 k~^T), M = N + L,
  // as (M / lambda_c)(C_0c(s, s) - C_0c(s, D-bar) S_c^-1 C_0c(D-bar, s)). O(D (3r)^2); not meant for every tick.
  // output_dim 3: top-left block only.
  KmpStatus QueryCovariance(double s, Matrix6d* covariance) noexcept;

  // Slow reference for tests: no truncation, no recurrence, a std::exp per point.
  Vector6d QueryMeanDirect(double s) const noexcept;
  // The query's weights on the D N reference slots (pivot-dual: zero off the pivots), for tests.
  const Eigen::VectorXd& weights() const noexcept { return x_; }
  // The desired points' weights y (D L; zero until the values are set), for tests.
  Eigen::Ref<const Eigen::VectorXd> desired_weights() const noexcept {
    return y_.head(values_set_ ? kmp_->output_dim() * count_ : 0);
  }

  int num_desired_points() const noexcept { return count_; }
  bool values_set() const noexcept { return values_set_; }
  const Kmp& kmp() const noexcept { return *kmp_; }

 private:
  using SmallMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor, 6 * kKmpMaxDesiredPoints,
                                    6 * kKmpMaxDesiredPoints>;
  using SmallVector = Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, 6 * kKmpMaxDesiredPoints, 1>;

  KmpStatus PrepareCovariance() noexcept;
  // Nystroem residual block k(a, b) - Psi(a) Psi(b)^T (D x D) from the feature columns of a and b.
  Matrix6d Residual(double a, const Eigen::Ref<const Eigen::MatrixXd>& phi_a, double b,
                    const Eigen::Ref<const Eigen::MatrixXd>& phi_b) const noexcept;
  // Scatters pivot-dual weights c (3r) into x (D N, zero off the pivots stays zero).
  void Scatter(const Eigen::VectorXd& c, Eigen::VectorXd* x) const noexcept;

  const Kmp* kmp_;
  int count_ = 0;
  bool values_set_ = false;
  bool covariance_ready_ = false;
  double phases_[kKmpMaxDesiredPoints] = {};
  bool v_valid_[kKmpMaxDesiredPoints] = {};
  bool v_cov_valid_[kKmpMaxDesiredPoints] = {};
  Matrix6d covariances_[kKmpMaxDesiredPoints];
  // In place: the rows (r x W, row-major) of the feature blocks of one desired point, B <- L_P^-T B.
  template <int W>
  void BackSubstitutePivots(double* rows) const noexcept;
  // Query weights of the centers from c_ and y_.
  void FillCenterWeights() noexcept;

  Eigen::MatrixXd phi_;      // r x orders L_max: features of the desired phases
  Eigen::MatrixXd z_mean_;   // 3r x 6 L_max: X_j = P^-1 Psi_j^T
  Eigen::MatrixXd g_mean_;   // 3r x 6 L_max: G_j
  Eigen::MatrixXd z_cov_;    // 3r x 6 L_max: R_c^-1 Psi_j^T (covariance, computed on the first covariance query)
  SmallMatrix s0_mean_;      // C_0(D-bar, D-bar), fixed 6 L_max x 6 L_max layout (blocks recomputed when a phase moves)
  bool s0_block_valid_[kKmpMaxDesiredPoints][kKmpMaxDesiredPoints] = {};
  SmallMatrix chol_mean_;    // lower Cholesky factor of S = S0 + lambda Sigma-bar (fixed layout as s0_mean_)
  bool chol_mean_valid_ = false;  // for the phases set and covariances_ (re-used while the covariances repeat)
  SmallMatrix chol_cov_;     // lower Cholesky factor of S_c
  SmallVector base_at_points_;  // xi_0(D-bar): un-adapted mean at the desired phases
  SmallVector y_;
  Eigen::VectorXd c_;        // pivot-dual weights (3r)
  Eigen::VectorXd x_;        // query weights on the reference slots (D N), for tests
  Eigen::VectorXd center_phase_;   // query centers: pivot points, then the desired phases
  Eigen::VectorXd center_weight_;  // 6 x capacity
  Eigen::VectorXd rows_scratch_;   // r x 3 D, row-major: one desired point's blocks for the L_P^-T solve
  Eigen::MatrixXd phi_s_;    // r x orders: features of a covariance query phase
  Eigen::MatrixXd z_s_;      // 3r x D: Psi(s)^T scratch; R_c^-1 Psi(s)^T in the covariance query
};

// Naive reference path (for cross-checks and the benchmark): concatenate D-bar with D and solve the whole
// (N + L)-point system of eq. (18) and the covariance from scratch. Allocates; O((D (N + L))^3).
class KmpNaive {
 public:
  KmpNaive(const Kmp& kmp, const std::vector<KmpDesiredPoint>& points, bool with_covariance = true);
  Vector6d Mean(double s) const;
  Matrix6d Covariance(double s) const;

 private:
  const Kmp* kmp_;
  std::vector<double> phases_;
  Eigen::VectorXd alpha_;
  Eigen::LLT<Eigen::MatrixXd> llt_cov_;
  bool with_covariance_;
};

}  // namespace gaitsynth
