// The gait planner: footstep plan + QCQP at its own period + KMP swing, ticked at 500 Hz.
#include "gaitsynth/planner/planner.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "gaitsynth/core/error.h"
#include "gaitsynth/lip/lip_model.h"

namespace gaitsynth::planner {

namespace {

const PlannerOptions& Validated(const PlannerOptions& options) {
  std::string error;
  if (!options.Validate(&error)) throw Error("PlannerOptions: " + error);
  return options;
}

gaitsynth::SwingOptions ToSwingOptions(const planner::SwingOptions& s) {
  gaitsynth::SwingOptions o;
  o.start_position_variance = s.start_position_variance;
  o.start_velocity_variance = s.start_velocity_variance;
  o.target_position_variance = s.target_position_variance;
  o.target_velocity_variance = s.target_velocity_variance;
  return o;
}

bool Finite(const Eigen::Vector2d& v) { return std::isfinite(v.x()) && std::isfinite(v.y()); }
bool Within(const Eigen::Vector2d& v, double limit) { return std::abs(v.x()) <= limit && std::abs(v.y()) <= limit; }

const SensorFaultOptions& Validated(const SensorFaultOptions& faults) {
  std::string error;
  if (!faults.Validate(&error)) throw Error("SensorFaultOptions: " + error);
  return faults;
}

// A solution the swing and the outputs can use: finite, with a positive duration.
bool Usable(const qcqp::QcqpSolution& x) {
  const double v[] = {x.s_x, x.s_y, x.t_ch, x.t_sh, x.p_x, x.p_y, x.T, x.delta_T};
  for (double e : v) {
    if (!std::isfinite(e)) return false;
  }
  return x.T > 0.0;
}

// LIP propagation of a world-frame CoM state with a CoP held over t (eq. 3).
lip::LipState Propagate(const lip::LipState& x, const Eigen::Vector2d& p, double omega, double t) {
  lip::LipState out;
  out.x = lip::PropagateAxis(x.x, p.x(), omega, t);
  out.y = lip::PropagateAxis(x.y, p.y(), omega, t);
  return out;
}

// Tolerance of time comparisons against the tick clock (s).
constexpr double kTimeEpsilon = 1e-9;

// An axis-aligned CoP box (Table V, support frame offsets added): x in [lo.x, hi.x], y in [lo.y, hi.y].
struct Box {
  Eigen::Vector2d lo, hi;
};

// True if p lies in the convex hull of boxes a and b: some l in [0, 1] with p in (1 - l) a + l b, which is the box
// with bounds (1 - l) lo_a + l lo_b, (1 - l) hi_a + l hi_b; each bound is linear in l, so l is an interval.
bool InHull(const Box& a, const Box& b, const Eigen::Vector2d& p) {
  double l_lo = 0.0, l_hi = 1.0;
  // the constraint k l <= r
  auto constrain = [&l_lo, &l_hi](double k, double r) {
    if (std::abs(k) < 1e-15) {
      if (r < 0.0) l_hi = -1.0;  // infeasible
    } else if (k > 0.0) {
      l_hi = std::min(l_hi, r / k);
    } else {
      l_lo = std::max(l_lo, r / k);
    }
  };
  for (int i = 0; i < 2; ++i) {
    constrain(b.lo[i] - a.lo[i], p[i] - a.lo[i]);     // lo(l) <= p
    constrain(a.hi[i] - b.hi[i], a.hi[i] - p[i]);     // hi(l) >= p
  }
  return l_lo <= l_hi;
}

}  // namespace

const char* ToString(PlannerStatus status) noexcept {
  switch (status) {
    case PlannerStatus::kOk: return "ok";
    case PlannerStatus::kRejectedNonFinite: return "rejected_non_finite";
    case PlannerStatus::kRejectedAbsurd: return "rejected_absurd";
    case PlannerStatus::kRejectedTime: return "rejected_time";
    case PlannerStatus::kFaultCompensated: return "fault_compensated";
    case PlannerStatus::kDegraded: return "degraded";
  }
  return "unknown";
}

const char* SensorFaultName(std::uint32_t bit) noexcept {
  switch (bit) {
    case kFaultNonFiniteCom: return "non_finite_com";
    case kFaultImplausibleCom: return "implausible_com";
    case kFaultFrozenEstimate: return "frozen_estimate";
    case kFaultPredictionExpired: return "prediction_expired";
    case kFaultNonFiniteCop: return "non_finite_cop";
    case kFaultCopOutsidePolygon: return "cop_outside_polygon";
    case kFaultTickJitter: return "tick_jitter";
    case kFaultDuplicateTime: return "duplicate_time";
    case kFaultTimeBackwards: return "time_backwards";
    case kFaultTimeGap: return "time_gap";
    case kFaultNonFiniteTime: return "non_finite_time";
  }
  return "";
}

bool SensorFaultOptions::Validate(std::string* error) const {
  auto fail = [error](const char* field, double v, const char* rule) {
    if (error != nullptr) {
      char b[160];
      std::snprintf(b, sizeof(b), "faults.%s = %g violates %s", field, v, rule);
      *error = b;
    }
    return false;
  };
  if (!(max_prediction_s > 0.0 && max_prediction_s <= 10.0)) return fail("max_prediction_s", max_prediction_s, "in (0, 10]");
  if (!(nominal_tick_s > 0.0 && nominal_tick_s <= 0.1)) return fail("nominal_tick_s", nominal_tick_s, "in (0, 0.1]");
  if (!(tick_jitter_tolerance_s >= 0.0 && tick_jitter_tolerance_s <= 1.0)) {
    return fail("tick_jitter_tolerance_s", tick_jitter_tolerance_s, "in [0, 1]");
  }
  if (!(freeze_repeat_tolerance >= 0.0 && freeze_repeat_tolerance <= 1e-3)) {
    return fail("freeze_repeat_tolerance", freeze_repeat_tolerance, "in [0, 1e-3]");
  }
  if (!(freeze_position_threshold > 0.0 && freeze_position_threshold <= 1.0)) {
    return fail("freeze_position_threshold", freeze_position_threshold, "in (0, 1]");
  }
  if (!(freeze_velocity_threshold > 0.0 && freeze_velocity_threshold <= 10.0)) {
    return fail("freeze_velocity_threshold", freeze_velocity_threshold, "in (0, 10]");
  }
  if (!(cop_tolerance >= 0.0 && cop_tolerance <= 0.1)) return fail("cop_tolerance", cop_tolerance, "in [0, 0.1]");
  if (!(gap_confirm_ticks >= 1 && gap_confirm_ticks <= 1000)) {
    return fail("gap_confirm_ticks", gap_confirm_ticks, "in [1, 1000]");
  }
  return true;
}

const char* ToString(SwingState state) noexcept {
  switch (state) {
    case SwingState::kBeforeLiftOff: return "before_lift_off";
    case SwingState::kSwinging: return "swinging";
    case SwingState::kLanded: return "landed";
  }
  return "unknown";
}

Planner::Planner(const PlannerOptions& options, const Kmp& kmp, const SwingSafetyOptions& safety,
                 const SensorFaultOptions& faults)
    : options_(Validated(options)),
      safety_(safety),
      omega_(lip::Omega(options.robot.g, options.robot.z_c)),
      plan_(options.gait, omega_),
      solver_(options.qcqp),
      swing_(kmp, ToSwingOptions(options.swing)),
      faults_(Validated(faults)) {
  Reset(0.0);
}

Planner::Planner(const PlannerOptions& options, std::unique_ptr<Kmp> kmp, const SwingSafetyOptions& safety,
                 const SensorFaultOptions& faults)
    : Planner(options, *kmp, safety, faults) {
  owned_kmp_ = std::move(kmp);
}

Planner::~Planner() = default;

std::unique_ptr<Planner> Planner::Create(const PlannerOptions& options, const KmpModel& model,
                                         const SwingSafetyOptions& safety, const SensorFaultOptions& faults) {
  PlannerOptions o = options;
  const std::string& convention = model.conventions.swing_convention;
  if (convention.rfind("left", 0) == 0) {
    o.swing.model_swings_left_foot = true;
  } else if (convention.rfind("right", 0) == 0) {
    o.swing.model_swings_left_foot = false;
  } else if (!convention.empty()) {
    throw Error("KmpModel: conventions.swing_convention = \"" + convention.substr(0, 40) +
                "...\" violates starts with \"left\" or \"right\"");
  }
  return std::unique_ptr<Planner>(new Planner(o, std::make_unique<Kmp>(model), safety, faults));
}

ReferenceState Planner::ReferenceStateAt(double t) const noexcept { return plan_.StateAt(t - t0_); }

void Planner::ObservePush(const PlannerInput& in, bool sample_valid) noexcept {
  // Deviation (beyond the paper, LoopOptions::push_anticipation_s): the velocity's deviation from the LIP
  // prediction (eq. 3) over the tick with the measured CoP (the one applied over it) is what an external
  // acceleration a held over the tick adds, a sinh(omega dt)/omega. A push lasts: per axis the estimate is the
  // smaller of this tick's and the previous tick's when both have the same sign, else 0, so a one-tick spike (an
  // impact, a velocity step of the estimator) is not taken for a force held for h (a 0.2 m/s step would be
  // 100 m/s^2); then zero below the detection threshold: push_detection_threshold, or kNoiseSigmas times the
  // estimate's own noise if larger (sensor noise reads as a random force: white velocity noise of 5 mm/s is
  // 3.5 m/s^2 per tick, which anticipated made the un-pushed LIP walk fall). The noise is the RMS of the tick-to-
  // tick change of the estimate / sqrt(2) (a held push does not change it), averaged over kNoiseWindow estimates
  // after kNoiseBurnIn (no detection before). No estimate without a valid sample or across a tick of no or too
  // long duration
  constexpr double kNoiseSigmas = 4.0;
  constexpr int kNoiseWindow = 250;  // 0.5 s at 500 Hz
  constexpr int kNoiseBurnIn = 50;   // 0.1 s
  Eigen::Vector2d a = Eigen::Vector2d::Zero();
  const double dt = in.t - push_sample_t_;
  if (options_.planner.push_anticipation_s <= 0.0) {
    out_.push_acceleration = a;
    return;
  }
  Eigen::Vector2d raw = Eigen::Vector2d::Zero();
  bool raw_valid = sample_valid && have_push_sample_ && dt > kTimeEpsilon &&
                   dt <= options_.planner.max_tick_interval_s && Finite(in.cop);
  if (raw_valid) {
    const lip::LipState predicted = Propagate(push_sample_, in.cop, omega_, dt);
    const double gain = omega_ / std::sinh(omega_ * dt);
    raw = gain * (in.com_velocity - Eigen::Vector2d(predicted.x.cdot, predicted.y.cdot));
    raw_valid = raw.allFinite();
    if (!raw_valid) raw.setZero();
  }
  if (raw_valid && push_raw_prev_valid_) {
    // the noise of the estimate from its tick-to-tick change
    push_noise_count_ = std::min(push_noise_count_ + 1, kNoiseWindow);
    const double alpha = 1.0 / push_noise_count_;
    const Eigen::Vector2d change = raw - push_raw_prev_;
    push_noise_var_ += alpha * (0.5 * change.cwiseProduct(change) - push_noise_var_);
  }
  for (int i = 0; i < 2; ++i) {
    out_.push_threshold[i] =
        std::max(options_.planner.push_detection_threshold, kNoiseSigmas * std::sqrt(push_noise_var_[i]));
  }
  if (raw_valid && push_raw_prev_valid_ && push_noise_count_ >= kNoiseBurnIn) {
    for (int i = 0; i < 2; ++i) {
      const double lasting = raw[i] * push_raw_prev_[i] > 0.0
                                 ? std::copysign(std::min(std::abs(raw[i]), std::abs(push_raw_prev_[i])), raw[i])
                                 : 0.0;
      a[i] = std::abs(lasting) > out_.push_threshold[i] ? lasting : 0.0;
    }
  }
  push_raw_prev_ = raw;
  push_raw_prev_valid_ = raw_valid;
  if (sample_valid) {
    push_sample_.x = {in.com_position.x(), in.com_velocity.x()};
    push_sample_.y = {in.com_position.y(), in.com_velocity.y()};
    push_sample_t_ = in.t;
    have_push_sample_ = true;
  } else {
    have_push_sample_ = false;
  }
  out_.push_acceleration = a;
}

void Planner::Reset(double t0) noexcept {
  t0_ = t0;
  t_last_ = t0;
  started_ = false;
  step_ = 0;
  step_start_ = t0;
  t_last_solve_ = t0;
  d_prev_ = plan_.Footstep(-1);
  d_ = plan_.Footstep(0);
  solver_.ResetWarmStart();
  // until the first solve: the reference step and the reference state
  const StepSpec spec = plan_.Step(0);
  const double u_ref = omega_ * spec.T;
  solution_ = qcqp::QcqpSolution();
  solution_.s_x = spec.s_x;
  solution_.s_y = plan_.SignedWidth(0);
  solution_.T = spec.T;
  solution_.delta_T = spec.T;
  solution_.t_ch = std::cosh(u_ref);  // Eq. (4)
  solution_.t_sh = std::sinh(u_ref);
  const ReferenceState ref = plan_.StateAt(0.0);
  state_at_solve_.x = {ref.com_position.x() - d_.x(), ref.com_velocity.x()};
  state_at_solve_.y = {ref.com_position.y() - d_.y(), ref.com_velocity.y()};
  t_e_at_solve_ = 0.0;
  const double f = options_.swing.single_support_fraction;
  lift_off_ = 0.5 * (1.0 - f) * spec.T;
  touchdown_ = 0.5 * (1.0 + f) * spec.T;
  swing_started_ = false;
  swing_valid_ = false;
  planned_landing_ = d_ + Eigen::Vector2d(solution_.s_x, solution_.s_y);
  planned_T_ = spec.T;
  swing_p_W_ << d_prev_, 0.0;
  swing_v_W_.setZero();
  committed_ = false;
  descending_ = false;
  retime_tried_at_ = -INFINITY;
  out_ = PlannerOutput();
  out_.swing_status = KmpStatus::kOk;
  FillOutput(t0, 0.0);
  // sensor faults: the estimate starts on the reference state, the CoP on its reference
  estimate_.x = {ref.com_position.x(), ref.com_velocity.x()};
  estimate_.y = {ref.com_position.y(), ref.com_velocity.y()};
  cop_applied_ = out_.cop_reference;
  last_valid_t_ = t0;
  have_sample_ = false;
  frozen_ = false;
  gap_ticks_ = 0;
  gap_t_ = t0;
  have_push_sample_ = false;
  push_sample_t_ = t0;
  push_raw_prev_.setZero();
  push_raw_prev_valid_ = false;
  push_noise_var_.setZero();
  push_noise_count_ = 0;
  out_.com_position_used = ref.com_position;
  out_.com_velocity_used = ref.com_velocity;
  out_.cop_used = cop_applied_;
}

bool Planner::CheckInput(const PlannerInput& in, PlannerStatus* status) const noexcept {
  if (!std::isfinite(in.t) || !Finite(in.com_position) || !Finite(in.com_velocity) || !Finite(in.cop)) {
    *status = PlannerStatus::kRejectedNonFinite;
    return false;
  }
  if (in.t < t_last_ - kTimeEpsilon || in.t - t_last_ > options_.planner.max_tick_interval_s) {
    *status = PlannerStatus::kRejectedTime;
    return false;
  }
  const LoopOptions& l = options_.planner;
  if (!Within(in.com_position - d_, l.max_com_offset) || !Within(in.com_velocity, l.max_com_speed) ||
      !Within(in.cop - d_, l.max_cop_offset)) {
    *status = PlannerStatus::kRejectedAbsurd;
    return false;
  }
  *status = PlannerStatus::kOk;
  return true;
}

bool Planner::FilterInput(const PlannerInput& in, PlannerInput* used, PlannerStatus* status) noexcept {
  // the SensorFaultOptions policy, fault by fault (planner.h)
  std::uint32_t bits = 0;
  const LoopOptions& l = options_.planner;
  // time stamps that cannot be used: rejected, the previous output held
  bool gap = false;
  if (!std::isfinite(in.t)) {
    bits = kFaultNonFiniteTime;
  } else if (in.t < t_last_ - kTimeEpsilon) {
    bits = kFaultTimeBackwards;
  } else if (in.t - t_last_ > l.max_tick_interval_s) {
    // a gap: re-anchored on the gap_confirm_ticks-th consecutive tick beyond it (non-decreasing stamps)
    if (gap_ticks_ > 0 && in.t < gap_t_ - kTimeEpsilon) gap_ticks_ = 0;
    ++gap_ticks_;
    gap_t_ = in.t;
    gap = gap_ticks_ >= faults_.gap_confirm_ticks;
    bits = kFaultTimeGap;
  }
  out_.faults = bits;
  if (bits != 0 && !gap) {
    if (bits != kFaultTimeGap) gap_ticks_ = 0;  // consecutive: another rejection ends the run
    *status = bits == kFaultNonFiniteTime ? PlannerStatus::kRejectedNonFinite : PlannerStatus::kRejectedTime;
    return false;
  }
  gap_ticks_ = 0;
  // the actual period (reported when off nominal, unless a gap; every duration below uses it)
  const double dt = std::max(in.t - t_last_, 0.0);
  if (started_ && dt <= kTimeEpsilon) {
    bits |= kFaultDuplicateTime;
  } else if (!gap && started_ && std::abs(dt - faults_.nominal_tick_s) > faults_.tick_jitter_tolerance_s) {
    bits |= kFaultTickJitter;
  }

  // LIP prediction (eq. 3) of the estimate used at the previous tick, with the CoP reference applied since
  lip::LipState prediction = Propagate(estimate_, cop_applied_, omega_, dt);
  // the prediction from the first occurrence of the stored sample advances on every accepted tick since, with
  // the CoP applied over that interval (a run interrupted by a step switch sees each foot's CoP)
  if (have_sample_) repeat_prediction_ = Propagate(repeat_prediction_, cop_applied_, omega_, dt);
  bool predicted = false;
  if (!Finite(in.com_position) || !Finite(in.com_velocity)) {
    bits |= kFaultNonFiniteCom;
    predicted = true;
  } else if (!Within(in.com_position - d_, l.max_com_offset) || !Within(in.com_velocity, l.max_com_speed)) {
    bits |= kFaultImplausibleCom;
    predicted = true;
  } else {
    // frozen estimate: the same state again while time advances, compared with the LIP prediction from its first
    // occurrence; consistent (e.g. at rest over the CoP) until that prediction moves beyond the thresholds
    const double tol = faults_.freeze_repeat_tolerance;
    const bool repeated = have_sample_ && (in.com_position - sample_c_).cwiseAbs().maxCoeff() <= tol &&
                          (in.com_velocity - sample_cdot_).cwiseAbs().maxCoeff() <= tol;
    if (!repeated) {
      frozen_ = false;
      sample_c_ = in.com_position;
      sample_cdot_ = in.com_velocity;
      sample_t_ = in.t;
      have_sample_ = true;
      repeat_prediction_.x = {sample_c_.x(), sample_cdot_.x()};
      repeat_prediction_.y = {sample_c_.y(), sample_cdot_.y()};
    } else if (dt > kTimeEpsilon) {
      const double dc = std::max(std::abs(repeat_prediction_.x.c - sample_c_.x()),
                                 std::abs(repeat_prediction_.y.c - sample_c_.y()));
      const double dv = std::max(std::abs(repeat_prediction_.x.cdot - sample_cdot_.x()),
                                 std::abs(repeat_prediction_.y.cdot - sample_cdot_.y()));
      if (!frozen_ && (dc > faults_.freeze_position_threshold || dv > faults_.freeze_velocity_threshold)) {
        frozen_ = true;
        last_valid_t_ = sample_t_;  // nothing newer was measured
      }
    }
    if (frozen_) {
      bits |= kFaultFrozenEstimate;
      predicted = true;
      prediction = repeat_prediction_;
    }
  }
  if (!predicted) last_valid_t_ = in.t;
  // a prediction older than max_prediction_s: degraded
  const double age = predicted ? in.t - last_valid_t_ : 0.0;
  if (age > faults_.max_prediction_s + kTimeEpsilon) bits |= kFaultPredictionExpired;
  used->t = in.t;
  if (predicted) {
    used->com_position = Eigen::Vector2d(prediction.x.c, prediction.y.c);
    used->com_velocity = Eigen::Vector2d(prediction.x.cdot, prediction.y.cdot);
  } else {
    used->com_position = in.com_position;
    used->com_velocity = in.com_velocity;
  }
  estimate_.x = {used->com_position.x(), used->com_velocity.x()};
  estimate_.y = {used->com_position.y(), used->com_velocity.y()};

  // CoP: non-finite -> the reference applied; outside the support foot's box (Table V, mirrored for the right
  // foot) -> clamped onto it
  Eigen::Vector2d p = in.cop;
  if (!Finite(p)) {
    bits |= kFaultNonFiniteCop;
    p = cop_applied_;
  }
  const qcqp::QcqpOptions& q = options_.qcqp;
  const double ct = faults_.cop_tolerance;
  // the box of the support foot at d of step i, world frame, grown by g
  auto box_of = [this, &q](const Eigen::Vector2d& d, int i, double g) {
    const bool mirror = plan_.SupportLegOf(i) == SupportLeg::kRight && q.mirror_p_y_for_right_support;
    Box b;
    b.lo = d + Eigen::Vector2d(q.p_x_min - g, (mirror ? -q.p_y_max : q.p_y_min) - g);
    b.hi = d + Eigen::Vector2d(q.p_x_max + g, (mirror ? -q.p_y_min : q.p_y_max) + g);
    return b;
  };
  // Deviation (not in the paper): in double support (before this step's lift-off, after its touchdown, and on
  // the tick of a switch, which FilterInput sees before SwitchStep) both feet carry weight and a real CoP moves
  // from one to the other with a tracking lag: a reading anywhere in the convex hull of the two feet's boxes is
  // physical, only one outside it is flagged. The CoP handed on is clamped onto the box of the foot the QCQP
  // solves in: at a switch the NEW support foot (the old foot's CoP would be ~ -s there, far outside the box
  // the QCQP assumes); on the other ticks the current support foot.
  const bool switching = SwitchDue(in.t);
  const double t_e = in.t - step_start_;
  const bool landed = swing_started_ && t_e >= touchdown_ - kTimeEpsilon;
  const Eigen::Vector2d d_sup = switching ? Landing() : d_;
  const int i_sup = switching ? step_ + 1 : step_;
  bool double_support = true;
  Eigen::Vector2d d_other = d_;
  int i_other = step_;
  if (switching) {
    d_other = d_, i_other = step_;                       // the old support foot
  } else if (!swing_started_) {
    d_other = d_prev_, i_other = step_ - 1;              // the swing foot before lift-off
  } else if (landed) {
    d_other = planned_landing_, i_other = step_ + 1;     // the swing foot after touchdown
  } else {
    double_support = false;
  }
  const Box tight = box_of(d_sup, i_sup, 0.0), grown = box_of(d_sup, i_sup, ct);
  const bool inside = double_support ? InHull(grown, box_of(d_other, i_other, ct), p)
                                     : (p.array() >= grown.lo.array()).all() && (p.array() <= grown.hi.array()).all();
  if (!inside) bits |= kFaultCopOutsidePolygon;
  if (!inside || double_support) p = p.cwiseMax(tight.lo).cwiseMin(tight.hi);
  used->cop = p;

  out_.faults = bits;
  out_.com_predicted = predicted;
  out_.prediction_age_s = age;
  out_.max_prediction_age_s = std::max(out_.max_prediction_age_s, age);
  out_.com_position_used = used->com_position;
  out_.com_velocity_used = used->com_velocity;
  out_.cop_used = used->cop;
  *status = bits == 0 ? PlannerStatus::kOk
                      : (bits & kFaultPredictionExpired) ? PlannerStatus::kDegraded : PlannerStatus::kFaultCompensated;
  return true;
}

void Planner::CountFaults() noexcept {
  const std::uint32_t bits = out_.faults;
  out_.faults_seen |= bits;
  if (bits != 0) ++out_.num_faulted_ticks;
  for (int i = 0; i < kNumSensorFaults; ++i) out_.fault_ticks[i] += (bits >> i) & 1u;
  if (out_.status == PlannerStatus::kDegraded) ++out_.num_degraded_ticks;
}

void Planner::Tick(const PlannerInput& raw, PlannerOutput* output) noexcept {
  // the sensor-fault policy (SensorFaultOptions) or, without it, reject-and-hold of any bad input
  PlannerStatus status;
  PlannerInput filtered;
  const bool accepted = faults_.enabled ? FilterInput(raw, &filtered, &status) : CheckInput(raw, &status);
  if (!faults_.enabled) {
    out_.faults = 0;
    if (accepted) {
      out_.com_position_used = raw.com_position;
      out_.com_velocity_used = raw.com_velocity;
      out_.cop_used = raw.cop;
    }
  }
  const PlannerInput& in = faults_.enabled ? filtered : raw;
  // a rejected input holds every previous reference
  if (!accepted) {
    out_.status = status;
    CountFaults();
    out_.input_rejected = true;
    out_.solved = false;
    out_.step_switched = false;
    out_.swing_replanned = false;
    out_.swing_ground_clamped = false;
    out_.swing_retimed = false;
    ++out_.num_rejected;
    *output = out_;
    return;
  }
  out_.status = status;
  CountFaults();
  out_.input_rejected = false;
  out_.solved = false;
  out_.step_switched = false;
  out_.swing_replanned = false;
  out_.swing_ground_clamped = false;
  out_.swing_retimed = false;
  t_last_ = in.t;
  ObservePush(in, !faults_.enabled || !out_.com_predicted);

  // step switch when t_e reaches the optimized T (never before the swing foot's touchdown)
  double t_e = in.t - step_start_;
  if (SwitchDue(in.t)) {
    SwitchStep(in.t);
    out_.step_switched = true;
    t_e = 0.0;
  }

  // QCQP at each step switch and every qcqp_period_s, with the step fixed once the landing is committed (late
  // in the swing, SwingSafetyOptions::commit_phase); none after touchdown: the step is fixed until the switch
  // ... and at once when the estimated push changed by more than its detection threshold since the last solve
  // (its onset and end, LoopOptions::push_anticipation_s)
  const bool push_changed =
      (out_.push_acceleration - out_.push_acceleration_at_solve).cwiseAbs().maxCoeff() >
      options_.planner.push_detection_threshold;
  const bool due = !started_ || out_.step_switched || push_changed ||
                   in.t - t_last_solve_ >= options_.planner.qcqp_period_s - options_.planner.switch_time_tolerance_s;
  if (safety_.commit_landing && swing_started_ && !committed_ && t_e < touchdown_ - kTimeEpsilon) {
    // Deviation (item 1 of the swing fix): late in the swing the landing point and touchdown are committed
    const double remaining = swing_valid_ ? 1.0 - swing_.Phase(t_e - lift_off_)
                                          : (touchdown_ - t_e) / std::max(touchdown_ - lift_off_, 1e-3);
    if (remaining <= safety_.commit_phase + kTimeEpsilon) Commit(t_e);
  }
  const bool landed = swing_started_ && t_e >= touchdown_ - kTimeEpsilon;
  if (due && !landed) Solve(in, t_e);
  started_ = true;

  UpdateSwing(t_e);
  FillOutput(in.t, t_e);
  cop_applied_ = out_.cop_reference;  // what the controller applies until the next tick
  *output = out_;
}

bool Planner::SwitchDue(double t) const noexcept {
  // t_e reaches the optimized T (never before the swing foot's touchdown)
  const double T_switch = std::max(solution_.T, touchdown_);
  return started_ && t - step_start_ >= T_switch - options_.planner.switch_time_tolerance_s;
}

void Planner::SwitchStep(double t) noexcept {
  // the swing foot lands where it was sent (d_i + s) and becomes the support
  const Eigen::Vector2d landing = Landing();
  d_prev_ = d_;
  d_ = landing;
  ++step_;
  step_start_ = t;
  solver_.ResetWarmStart();
  swing_started_ = false;
  swing_valid_ = false;
  swing_p_W_ << d_prev_, 0.0;
  swing_v_W_.setZero();
  committed_ = false;
  descending_ = false;
  retime_tried_at_ = -INFINITY;
}

bool Planner::PastApex(double t_e) const noexcept {
  return swing_started_ && swing_valid_ && swing_.Phase(t_e - lift_off_) >= options_.swing.via_phase;
}

double Planner::EarliestStepEnd(double t_e) const noexcept {
  // touchdown at (1 + f)/2 T: past the apex the kept touchdown, before it the rest of the swing (1 - s) at the
  // phase rate of the fastest swing, f T_min (Table V)
  const double f = options_.swing.single_support_fraction;
  if (descending_ || PastApex(t_e)) return touchdown_;
  const double s_now = swing_valid_ ? std::clamp(swing_.Phase(t_e - lift_off_), 0.0, 1.0) : 0.0;
  const double earliest_touchdown =
      std::max(t_e + (1.0 - s_now) * f * options_.qcqp.T_min,
               lift_off_ + safety_.min_swing_duration_fraction * swing_duration_at_lift_off_);
  return earliest_touchdown / (0.5 * (1.0 + f));
}

void Planner::Commit(double t_e) noexcept {
  // the adapted swing's end may miss the landing by KMP's residual (mm, more after a late re-adaptation): the
  // miss is blended in over the committed rest of the swing with a quintic (zero rate at both ends), so the
  // foot is exactly at the landing at touchdown, at rest, and without a jump
  committed_ = true;
  blend_start_ = t_e;
  landing_correction_.setZero();
  if (!swing_valid_) return;
  Eigen::Vector3d p_K, v_K;
  const KmpStatus st = swing_.Evaluate(touchdown_ - lift_off_, &p_K, &v_K);
  if ((st == KmpStatus::kOk || st == KmpStatus::kPhaseClamped) && p_K.allFinite()) {
    landing_correction_ = Eigen::Vector3d(planned_landing_.x(), planned_landing_.y(), 0.0) - FromKmp(p_K);
  }
}

Eigen::Vector2d Planner::Landing() const noexcept {
  if (swing_started_) return planned_landing_;
  return d_ + Eigen::Vector2d(solution_.s_x, solution_.s_y);
}

void Planner::SetLandingBox(double t_rem, qcqp::QcqpState* s) const noexcept {
  // Deviation (item 1 of the swing fix): once the foot swings, the landing may move only by what the swing
  // can absorb in its REMAINING SWING time t_rem (touchdown at 0.9 T, not T): a smooth correction with
  // peak velocity (Table V) v needs |change| <= v t_rem / correction_peak_factor; none once committed.
  // This box replaces the QCQP's swing-velocity limits (which see the remaining STEP time dT and the foot,
  // not where it is sent), so the swing foot is reported at its planned landing.
  const qcqp::QcqpOptions& q = options_.qcqp;
  const double k = t_rem / safety_.correction_peak_factor;
  // minimum-jerk correction d in time t peaks at 5.77 d / t^2 (10 sqrt(3) / 3)
  const double a = safety_.max_correction_acceleration * t_rem * t_rem / 5.7735;
  const bool left = s->support_leg == SupportLeg::kLeft;
  const double vy_min = left ? q.sdot_y_min : -q.sdot_y_max, vy_max = left ? q.sdot_y_max : -q.sdot_y_min;
  const Eigen::Vector2d s_planned = planned_landing_ - d_;
  s->step_box = true;
  s->s_x_lo = s_planned.x() + std::max(q.sdot_x_min * k, -a);
  s->s_x_hi = s_planned.x() + std::min(q.sdot_x_max * k, a);
  s->s_y_lo = s_planned.y() + std::max(vy_min * k, -a);
  s->s_y_hi = s_planned.y() + std::min(vy_max * k, a);
  s->swing_x = s_planned.x();
  s->swing_y = s_planned.y();
}

void Planner::RetimeOnCaptureLoss(qcqp::QcqpState s, double t_e) noexcept {
  const double violation = out_.qcqp_summary.capture_violation;
  if (!options_.planner.retime_on_capture_loss || !options_.qcqp.capture_constraint || descending_ || committed_ ||
      !PastApex(t_e) || !(violation > safety_.retime_threshold)) {
    return;
  }
  // after an attempt that found nothing, again only once the violation has grown by the threshold (else, in a state
  // no descent helps, every solve would re-run the candidates: with a solve every tick, every tick)
  if (violation < retime_tried_at_ + safety_.retime_threshold) return;
  ++out_.num_retime_attempts;
  // the foot's state now on the KMP (the commanded one is a tick old), its acceleration by a 1 ms difference
  Eigen::Vector3d p0 = swing_p_W_, v0 = swing_v_W_, a0 = Eigen::Vector3d::Zero(), p_K, v_K, p_b, v_b;
  constexpr double kDifference = 1e-3;  // s
  if (swing_valid_ && swing_.Evaluate(t_e - lift_off_, &p_K, &v_K) == KmpStatus::kOk &&
      swing_.Evaluate(t_e - lift_off_ - kDifference, &p_b, &v_b) == KmpStatus::kOk) {
    p0 = FromKmp(p_K), v0 = VelocityFromKmp(v_K);
    a0 = (v0 - VelocityFromKmp(v_b)) / kDifference;
  }
  if (safety_.ground_clamp && p0.z() < 0.0) {
    // continue from the commanded (clamped) state, as a re-adaptation does
    p0.z() = 0.0;
    v0.z() = std::max(v0.z(), 0.0);
    a0.z() = 0.0;
  }
  // the earliest touchdown of a descent from there
  const double t_rem = touchdown_ - t_e;
  const double tau_min = EarliestDescent(p0.z(), v0.z(), a0.z(), safety_.retime_max_acceleration,
                                         options_.swing.min_swing_remaining_s, t_rem);
  if (!(tau_min < t_rem - kTimeEpsilon)) return;
  const qcqp::QcqpOptions& o = options_.qcqp;
  const bool left = s.support_leg == SupportLeg::kLeft;
  const Eigen::Vector2d v_lo(o.sdot_x_min, left ? o.sdot_y_min : -o.sdot_y_max);
  const Eigen::Vector2d v_hi(o.sdot_x_max, left ? o.sdot_y_max : -o.sdot_y_min);
  // the QCQP once per candidate: touchdown t_e + tau between the earliest and the kept one (a later one reaches
  // farther) and horizontal profile (descent.h: flatten 0 = minimum-jerk .. 1 = flattest; the vertical one is always
  // minimum-jerk): the step may end from that touchdown on, the landing within what that descent can reach. The best
  // by capture violation, then cost, among those whose descent to their landing passes the exact check
  qcqp::QcqpSolution best_x;
  qcqp::QcqpSummary best_m;
  double best_tau = NAN;
  SwingDescent best_q;
  const int n = std::max(safety_.retime_candidates, 1), n_profiles = std::max(safety_.retime_profiles, 1);
  for (int k = 0; k < n; ++k) {
    const double tau = tau_min + (t_rem - tau_min) * k / n;
    for (int j = 0; j < n_profiles; ++j) {
      const double f = n_profiles > 1 ? static_cast<double>(j) / (n_profiles - 1) : 0.0;
      const Eigen::Vector3d flatten(f, f, 0.0);
      Eigen::Vector2d reach_lo, reach_hi;
      if (!ReachableLandings(p0, v0, a0, tau, flatten.head<2>(), v_lo, v_hi, safety_.retime_max_acceleration,
                             &reach_lo, &reach_hi)) {
        continue;
      }
      qcqp::QcqpState c = s;
      c.step_box = true;
      c.s_x_lo = reach_lo.x() - d_.x(), c.s_x_hi = reach_hi.x() - d_.x();
      c.s_y_lo = reach_lo.y() - d_.y(), c.s_y_hi = reach_hi.y() - d_.y();
      c.T_lo = t_e + tau;
      qcqp::QcqpSolution x;
      qcqp::QcqpSummary m;
      solver_.Solve(c, &x, &m);
      if (!Usable(x) || !m.usable) continue;
      const bool better = std::isnan(best_tau) || m.capture_violation < best_m.capture_violation - 1e-9 ||
                          (m.capture_violation <= best_m.capture_violation + 1e-9 && m.cost < best_m.cost);
      if (!better) continue;
      // the descent to that landing at rest stays within the limits (its exact extremes)
      const SwingDescent q =
          SwingDescent::Make(p0, v0, a0, Eigen::Vector3d(d_.x() + x.s_x, d_.y() + x.s_y, 0.0), tau, flatten);
      const SwingDescent::Extremes e = q.ComputeExtremes();
      const bool within = e.min_z >= -1e-9 && e.max_abs_acceleration.maxCoeff() <= safety_.retime_max_acceleration &&
                          e.max_velocity.x() <= v_hi.x() && e.min_velocity.x() >= v_lo.x() &&
                          e.max_velocity.y() <= v_hi.y() && e.min_velocity.y() >= v_lo.y();
      if (within) best_x = x, best_m = m, best_tau = tau, best_q = q;
    }
  }
  // re-timed when that lowers the violation by more than the threshold (SwingSafetyOptions::retime_threshold)
  const bool take = !std::isnan(best_tau) && best_m.capture_violation < violation - safety_.retime_threshold;
  // the solver's warm start: the solution in use
  if (!take) {
    solver_.SetWarmStart(solution_, s.support_leg, t_e);
    retime_tried_at_ = violation;
    return;
  }
  solver_.SetWarmStart(best_x, s.support_leg, t_e);
  solution_ = best_x;
  out_.qcqp_summary = best_m;
  descending_ = true;
  descent_ = best_q;
  descent_start_ = t_e;
  touchdown_ = t_e + best_tau;
  planned_landing_ = Eigen::Vector2d(d_.x() + best_x.s_x, d_.y() + best_x.s_y);
  planned_T_ = best_x.T;
  committed_ = true;  // landing and touchdown fixed: later solves adapt the CoP and T (>= the touchdown) only
  out_.swing_retimed = true;
  ++out_.num_retimes;
}

void Planner::Solve(const PlannerInput& in, double t_e) noexcept {
  // world -> support frame of the actual support foot d_i
  qcqp::QcqpState s;
  s.support_leg = plan_.SupportLegOf(step_);
  s.t_e = t_e;
  s.c_x = in.com_position.x() - d_.x();
  s.c_y = in.com_position.y() - d_.y();
  s.cdot_x = in.com_velocity.x();
  s.cdot_y = in.com_velocity.y();
  s.p_x = in.cop.x() - d_.x();
  s.p_y = in.cop.y() - d_.y();
  s.swing_x = swing_p_W_.x() - d_.x();
  s.swing_y = swing_p_W_.y() - d_.y();
  // push anticipation (beyond the paper, LoopOptions::push_anticipation_s): the estimated external acceleration
  // held for h more moves the state at any time after h as the offset lip::HeldForceOffset now would; the QCQP
  // plans from that state, the CoM reference (FillOutput) stays on the measured one
  const double h = options_.planner.push_anticipation_s;
  const Eigen::Vector2d a_ext = out_.push_acceleration;
  if (h > 0.0 && (a_ext.x() != 0.0 || a_ext.y() != 0.0)) {
    const lip::LipAxisState ox = lip::HeldForceOffset(a_ext.x(), omega_, h);
    const lip::LipAxisState oy = lip::HeldForceOffset(a_ext.y(), omega_, h);
    s.c_x += ox.c;
    s.c_y += oy.c;
    s.cdot_x += ox.cdot;
    s.cdot_y += oy.cdot;
  }
  // Eq. (9): s_ref = d^ref_{i+1} - d_i with d_i the actual support foot
  const Eigen::Vector2d d_ref_next = plan_.Footstep(step_ + 1);
  s.s_x_ref = d_ref_next.x() - d_.x();
  s.s_y_ref = d_ref_next.y() - d_.y();
  s.T_ref = plan_.Step(step_).T;
  // the plan's own step, whose DCM the coupling term tracks (qcqp_problem.h)
  s.s_x_nom = plan_.Step(step_).s_x;
  s.s_y_nom = plan_.SignedWidth(step_);
  if (swing_started_ && safety_.commit_landing) SetLandingBox(committed_ ? 0.0 : std::max(touchdown_ - t_e, 0.0), &s);
  if (swing_started_ && safety_.bound_touchdown) s.T_lo = EarliestStepEnd(t_e);
  // any status of the solver is acceptable; an unusable solution (non-finite, T <= 0) keeps the previous one,
  // and with it the previous summary (qcqp_summary describes the solution in use) and, as the warm start, the
  // previous solution if it is of this step (else none: it is in the old support frame)
  const qcqp::QcqpSolution previous = solution_;
  const qcqp::QcqpSummary previous_summary = out_.qcqp_summary;
  const bool previous_of_this_step = !out_.step_switched && started_ && out_.num_solves > 0;
  solver_.Solve(s, &solution_, &out_.qcqp_summary);
  if (!Usable(solution_)) {
    solution_ = previous;
    out_.qcqp_summary = previous_summary;
    ++out_.num_discarded_solves;
    if (previous_of_this_step) {
      solver_.SetWarmStart(previous, s.support_leg, t_e_at_solve_);
    } else {
      solver_.ResetWarmStart();
    }
    t_last_solve_ = in.t;
    out_.solved = false;
    return;
  }
  RetimeOnCaptureLoss(s, t_e);
  state_at_solve_.x = {in.com_position.x() - d_.x(), in.com_velocity.x()};
  state_at_solve_.y = {in.com_position.y() - d_.y(), in.com_velocity.y()};
  out_.push_acceleration_at_solve = a_ext;
  t_e_at_solve_ = t_e;
  t_last_solve_ = in.t;
  out_.solved = true;
  ++out_.num_solves;
}

Eigen::Vector3d Planner::ToKmp(const Eigen::Vector3d& p_W) const noexcept {
  // world -> support frame, mirrored in y when the model's foot is the other one
  const double m = (plan_.SupportLegOf(step_) == SupportLeg::kRight) == options_.swing.model_swings_left_foot ? 1.0 : -1.0;
  return {p_W.x() - d_.x(), m * (p_W.y() - d_.y()), p_W.z()};
}

Eigen::Vector3d Planner::FromKmp(const Eigen::Vector3d& p_K) const noexcept {
  const double m = (plan_.SupportLegOf(step_) == SupportLeg::kRight) == options_.swing.model_swings_left_foot ? 1.0 : -1.0;
  return {p_K.x() + d_.x(), m * p_K.y() + d_.y(), p_K.z()};
}

Eigen::Vector3d Planner::VelocityToKmp(const Eigen::Vector3d& v_W) const noexcept {
  const double m = (plan_.SupportLegOf(step_) == SupportLeg::kRight) == options_.swing.model_swings_left_foot ? 1.0 : -1.0;
  return {v_W.x(), m * v_W.y(), v_W.z()};
}

Eigen::Vector3d Planner::VelocityFromKmp(const Eigen::Vector3d& v_K) const noexcept { return VelocityToKmp(v_K); }

void Planner::MakeTargets(SwingTargets* targets) const noexcept {
  // Sec. V desired points, world frame, then the KMP frame (support foot, mirrored for the other foot)
  const Eigen::Vector2d d_next = d_ + Eigen::Vector2d(solution_.s_x, solution_.s_y);
  const double T = solution_.T;
  // via-point at mid-swing: x = d^i_x as printed; y = (d^{i-1}_y + d^{i+1}_y)/2 on the swing foot's own line
  // (deviation: the printed d^i_y is the support foot's and would put the swing foot on it). Until issue 12 x was the
  // middle of the swing, for the pre-scaled KMP; without the pre-scaling the printed d^i_x gave 3-6 m/s^2 lower peak
  // accelerations at the same clearance (Sec. V.A at its largest scale, models of subjects 08 and 35, measured)
  const Eigen::Vector3d via_W(d_.x(), 0.5 * (d_prev_.y() + d_next.y()), options_.swing.l_h);
  const Eigen::Vector3d via_v_W((d_next.x() - d_prev_.x()) / T, (d_next.y() - d_prev_.y()) / T, 0.0);
  targets->has_via = true;
  targets->via_phase = options_.swing.via_phase;
  targets->via_position = ToKmp(via_W);
  targets->via_velocity = VelocityToKmp(via_v_W);
  targets->via_velocity_free = false;
  // end-point at the landing location with zero velocity (Sec. V)
  targets->end_position = ToKmp(Eigen::Vector3d(d_next.x(), d_next.y(), 0.0));
  targets->end_velocity.setZero();
}

void Planner::UpdateSwing(double t_e) noexcept {
  const double f = options_.swing.single_support_fraction;
  const double T = solution_.T;
  const Eigen::Vector2d landing = d_ + Eigen::Vector2d(solution_.s_x, solution_.s_y);
  if (!swing_started_) {
    // lift-off and touchdown follow the current T until the foot leaves the ground
    lift_off_ = 0.5 * (1.0 - f) * T;
    touchdown_ = 0.5 * (1.0 + f) * T;
    if (t_e >= lift_off_ - kTimeEpsilon) {
      lift_off_ = t_e;  // the actual lift-off tick
      touchdown_ = std::max(touchdown_, t_e + options_.swing.min_swing_remaining_s);
      SwingTargets targets;
      MakeTargets(&targets);
      const Eigen::Vector3d p_start(d_prev_.x(), d_prev_.y(), 0.0);
      out_.swing_status = swing_.Start(touchdown_ - lift_off_, ToKmp(p_start), Eigen::Vector3d::Zero(), targets);
      swing_started_ = true;
      swing_duration_at_lift_off_ = touchdown_ - lift_off_;
      swing_valid_ = out_.swing_status == KmpStatus::kOk;
      planned_landing_ = landing;
      planned_T_ = T;
      out_.swing_replanned = true;
      ++out_.num_replans;
    }
  } else if (!committed_ && t_e < touchdown_ - kTimeEpsilon) {
    // re-adapt from the foot's current state when the landing point or T changed
    const bool moved = (landing - planned_landing_).cwiseAbs().maxCoeff() > options_.swing.replan_position_tolerance;
    const bool retimed = std::abs(T - planned_T_) > options_.swing.replan_duration_tolerance;
    // past the apex the touchdown is kept (SwingSafetyOptions::bound_touchdown): only the landing moves
    const bool keep_touchdown = safety_.bound_touchdown && PastApex(t_e);
    if (moved || (retimed && !keep_touchdown)) {
      const double td = keep_touchdown ? touchdown_
                                       : std::max(0.5 * (1.0 + f) * T, t_e + options_.swing.min_swing_remaining_s);
      // the foot's state now on the current adaptation (the previous tick's is 1 tick old), world frame
      Eigen::Vector3d p_now_W = swing_p_W_, v_now_W = swing_v_W_, p_K, v_K;
      const KmpStatus now = swing_valid_ ? swing_.Evaluate(t_e - lift_off_, &p_K, &v_K) : KmpStatus::kInvalidDuration;
      if (now == KmpStatus::kOk) {
        p_now_W = FromKmp(p_K);
        v_now_W = VelocityFromKmp(v_K);
      }
      if (safety_.ground_clamp && p_now_W.z() < 0.0) {
        // continue from the commanded (clamped) state
        p_now_W.z() = 0.0;
        v_now_W.z() = std::max(v_now_W.z(), 0.0);
      }
      SwingTargets targets;
      MakeTargets(&targets);
      const KmpStatus st = swing_.Replan(t_e - lift_off_, td - lift_off_, ToKmp(p_now_W), VelocityToKmp(v_now_W),
                                         targets);
      out_.swing_status = st;
      if (st == KmpStatus::kOk) {
        touchdown_ = td;
        planned_landing_ = landing;
        planned_T_ = T;
        swing_valid_ = true;
        out_.swing_replanned = true;
        ++out_.num_replans;
      }
    }
  }

  // once the foot swings the step's s is where the foot is sent (the QCQP's within the re-plan tolerances;
  // the committed landing late in the swing; the last adapted one if a re-adaptation failed)
  if (swing_started_) {
    solution_.s_x = planned_landing_.x() - d_.x();
    solution_.s_y = planned_landing_.y() - d_.y();
  }

  // evaluate
  if (!swing_started_) {
    swing_p_W_ << d_prev_, 0.0;
    swing_v_W_.setZero();
    out_.swing_state = SwingState::kBeforeLiftOff;
    out_.swing_phase = 0.0;
    return;
  }
  if (t_e >= touchdown_ - kTimeEpsilon) {
    swing_p_W_ << planned_landing_, 0.0;
    swing_v_W_.setZero();
    out_.swing_state = SwingState::kLanded;
    out_.swing_phase = 1.0;
    return;
  }
  out_.swing_state = SwingState::kSwinging;
  const double t_sw = t_e - lift_off_;
  if (descending_) {
    // the re-timed descent (RetimeOnCaptureLoss)
    Eigen::Vector3d a;
    descent_.Evaluate(t_e - descent_start_, &swing_p_W_, &swing_v_W_, &a);
    out_.swing_phase = std::clamp(t_sw / std::max(touchdown_ - lift_off_, 1e-3), 0.0, 1.0);
    ClampToGround();
    return;
  }
  Eigen::Vector3d p_K, v_K;
  const KmpStatus st = swing_valid_ ? swing_.Evaluate(t_sw, &p_K, &v_K) : KmpStatus::kInvalidDuration;
  if ((st == KmpStatus::kOk || st == KmpStatus::kPhaseClamped) && p_K.allFinite() && v_K.allFinite()) {
    swing_p_W_ = FromKmp(p_K);
    swing_v_W_ = VelocityFromKmp(v_K);
    out_.swing_phase = std::clamp(swing_.Phase(t_sw), 0.0, 1.0);
    if (committed_) {
      // the landing correction of Commit()
      const double span = std::max(touchdown_ - blend_start_, 1e-3);
      const double u = std::clamp((t_e - blend_start_) / span, 0.0, 1.0);
      const double h = u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
      const double dh = 30.0 * u * u * (1.0 - u) * (1.0 - u) / span;
      swing_p_W_ += h * landing_correction_;
      swing_v_W_ += dh * landing_correction_;
    }
    ClampToGround();
    return;
  }
  // safe fallback when the KMP could not be adapted: smoothstep from the previous footstep to the
  // planned landing with a sin^2 clearance profile
  out_.swing_status = st;
  const double duration = std::max(touchdown_ - lift_off_, 1e-3);
  const double s = std::clamp(t_sw / duration, 0.0, 1.0);
  const double h = s * s * (3.0 - 2.0 * s), dh = 6.0 * s * (1.0 - s) / duration;
  const double kPi = 3.14159265358979323846;
  const Eigen::Vector2d delta = planned_landing_ - d_prev_;
  swing_p_W_ << d_prev_ + h * delta, options_.swing.l_h * std::sin(kPi * s) * std::sin(kPi * s);
  swing_v_W_ << dh * delta, options_.swing.l_h * kPi * std::sin(2.0 * kPi * s) / duration;
  out_.swing_phase = s;
  ClampToGround();
}

void Planner::ClampToGround() noexcept {
  // last resort (item 3 of the swing fix): never command the swing foot under the floor
  if (!safety_.ground_clamp || swing_p_W_.z() >= 0.0) return;
  out_.max_ground_clamp_depth = std::max(out_.max_ground_clamp_depth, -swing_p_W_.z());
  swing_p_W_.z() = 0.0;
  swing_v_W_.z() = std::max(swing_v_W_.z(), 0.0);
  out_.swing_ground_clamped = true;
  ++out_.num_ground_clamps;
}

void Planner::FillOutput(double t, double t_e) noexcept {
  out_.t = t;
  out_.step_index = step_;
  out_.support_leg = plan_.SupportLegOf(step_);
  out_.t_e = t_e;
  out_.step_start_time = step_start_;
  out_.step.s_x = solution_.s_x;
  out_.step.s_y = solution_.s_y;
  out_.step.T = solution_.T;
  out_.step.p_x = solution_.p_x;
  out_.step.p_y = solution_.p_y;
  out_.step.t_ch = solution_.t_ch;
  out_.step.t_sh = solution_.t_sh;
  out_.cop_reference = d_ + Eigen::Vector2d(solution_.p_x, solution_.p_y);
  // CoM reference: LIP prediction (eq. 3) from the state of the last solve with the optimized CoP
  const double dt = std::max(0.0, t_e - t_e_at_solve_);
  const lip::LipAxisState cx = lip::PropagateAxis(state_at_solve_.x, solution_.p_x, omega_, dt);
  const lip::LipAxisState cy = lip::PropagateAxis(state_at_solve_.y, solution_.p_y, omega_, dt);
  out_.com_position_reference = d_ + Eigen::Vector2d(cx.c, cy.c);
  out_.com_velocity_reference = Eigen::Vector2d(cx.cdot, cy.cdot);
  out_.previous_footstep = d_prev_;
  out_.support_foot = d_;
  out_.next_footstep = Landing();
  out_.swing_committed = committed_;
  out_.swing_descending = descending_;
  out_.next_footstep_reference = plan_.Footstep(step_ + 1);
  out_.swing_foot_position = swing_p_W_;
  out_.swing_foot_velocity = swing_v_W_;
}

}  // namespace gaitsynth::planner
