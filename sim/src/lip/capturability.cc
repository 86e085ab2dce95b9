// Capturability of the LIP under the Table V bounds: viability kernel, N-step capture regions, push analysis.
#include "gaitsynth/sim/capturability.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "gaitsynth/core/error.h"
#include "gaitsynth/lip/lip_model.h"
#include "gaitsynth/lip/periodic_gait.h"

namespace gaitsynth::sim {
namespace {

constexpr double kEmpty = 1e300;

std::string Fmt(const char* fmt, double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), fmt, v);
  return buf;
}

Interval Hull(const Interval& a, const Interval& b) { return {std::min(a.lo, b.lo), std::max(a.hi, b.hi)}; }
Interval Intersect(const Interval& a, const Interval& b) { return {std::max(a.lo, b.lo), std::min(a.hi, b.hi)}; }
bool Empty(const Interval& a) { return a.lo > a.hi; }

}  // namespace

CapturabilityBounds CapturabilityBounds::FromQcqp(const qcqp::QcqpOptions& o) {
  if (!o.mirror_p_y_for_right_support) {
    throw Error("qcqp.mirror_p_y_for_right_support = false violates true (the capturability analysis assumes "
                "mirror-image feet)");
  }
  CapturabilityBounds b;
  b.g = o.g;
  b.z_c = o.z_c;
  b.s_x_min = o.s_x_min;
  b.s_x_max = o.s_x_max;
  b.s_y_abs_min = o.s_y_abs_min;
  b.s_y_abs_max = o.s_y_abs_max;
  b.T_min = o.T_min;
  b.T_max = o.T_max;
  b.p_x_min = o.p_x_min;
  b.p_x_max = o.p_x_max;
  b.p_y_min = o.p_y_min;
  b.p_y_max = o.p_y_max;
  return b;
}

bool CapturabilityBounds::Validate(std::string* error) const {
  auto fail = [&](const char* field, double v, const char* rule) {
    if (error != nullptr) *error = std::string(field) + " = " + Fmt("%g", v) + " violates " + rule;
    return false;
  };
  if (!(g > 0) || !std::isfinite(g)) return fail("g", g, "> 0");
  if (!(z_c > 0) || !std::isfinite(z_c)) return fail("z_c", z_c, "> 0");
  if (!(s_x_max > s_x_min)) return fail("s_x_max", s_x_max, "> s_x_min");
  if (!(s_y_abs_min > 0)) return fail("s_y_abs_min", s_y_abs_min, "> 0");
  if (!(s_y_abs_max >= s_y_abs_min)) return fail("s_y_abs_max", s_y_abs_max, ">= s_y_abs_min");
  if (!(T_min > 0)) return fail("T_min", T_min, "> 0");
  if (!(T_max >= T_min)) return fail("T_max", T_max, ">= T_min");
  if (!(p_x_max >= p_x_min)) return fail("p_x_max", p_x_max, ">= p_x_min");
  if (!(p_y_max >= p_y_min)) return fail("p_y_max", p_y_max, ">= p_y_min");
  return true;
}

CapturabilityAnalysis::CapturabilityAnalysis(const CapturabilityBounds& bounds) : bounds_(bounds) {
  std::string error;
  if (!bounds_.Validate(&error)) throw Error("capturability bounds: " + error);
  omega_ = lip::Omega(bounds_.g, bounds_.z_c);  // Eq. (1)
  for (DcmAxis axis : {DcmAxis::kSagittal, DcmAxis::kLateral}) {
    const int i = Index(axis);
    // viability kernel: interval iteration V <- V n Pre(V) from a large box down to the fixed point
    Interval v{-10.0, 10.0};
    for (int it = 0; it < 10000; ++it) {
      Interval next = Intersect(v, Preimage(axis, v, bounds_.T_min, bounds_.T_max));
      if (Empty(next)) {
        v = {kEmpty, -kEmpty};
        break;
      }
      const bool done = std::abs(next.lo - v.lo) < 1e-16 && std::abs(next.hi - v.hi) < 1e-16;
      v = next;
      if (done) break;
    }
    kernel_[i] = v;
    // N-step capture regions: C_0 = CoP box, C_N = C_{N-1} u Pre(C_{N-1})
    capture_[i].clear();
    capture_[i].push_back(CopBox(axis));
    for (int n = 1; n <= kMaxSteps; ++n) {
      const Interval& prev = capture_[i].back();
      capture_[i].push_back(Hull(prev, Preimage(axis, prev, bounds_.T_min, bounds_.T_max)));
    }
    basin_[i] = capture_[i].back();
  }
}

Interval CapturabilityAnalysis::CopBox(DcmAxis axis) const noexcept {
  if (axis == DcmAxis::kSagittal) return {bounds_.p_x_min, bounds_.p_x_max};
  return {-bounds_.p_y_max, -bounds_.p_y_min};  // w = -y on the left foot; mirrored for the right foot
}

Interval CapturabilityAnalysis::StepBox(DcmAxis axis) const noexcept {
  if (axis == DcmAxis::kSagittal) return {bounds_.s_x_min, bounds_.s_x_max};
  return {bounds_.s_y_abs_min, bounds_.s_y_abs_max};
}

Interval CapturabilityAnalysis::Preimage(DcmAxis axis, const Interval& target, double dT_lo,
                                         double dT_hi) const noexcept {
  if (Empty(target)) return target;
  const Interval p = CopBox(axis), s = StepBox(axis);
  const double e_lo = std::exp(omega_ * std::max(dT_lo, 0.0));
  const double e_hi = std::exp(omega_ * std::max(dT_hi, dT_lo));
  Interval out{kEmpty, -kEmpty};
  // corners of the (p, s, E) box: each preimage bound is bilinear in (p, s, 1/E)
  for (double pc : {p.lo, p.hi}) {
    for (double sc : {s.lo, s.hi}) {
      for (double E : {e_lo, e_hi}) {
        double lo = 0, hi = 0;
        if (axis == DcmAxis::kSagittal) {
          // d' = p + (d - p) E - s in [a, b]  <=>  d in [p + (a + s - p)/E, p + (b + s - p)/E]
          lo = pc + (target.lo + sc - pc) / E;
          hi = pc + (target.hi + sc - pc) / E;
        } else {
          // d' = S - p - (d - p) E in [a, b]  <=>  d in [p + (S - b - p)/E, p + (S - a - p)/E]
          lo = pc + (sc - target.hi - pc) / E;
          hi = pc + (sc - target.lo - pc) / E;
        }
        out.lo = std::min(out.lo, lo);
        out.hi = std::max(out.hi, hi);
      }
    }
  }
  return out;
}

Interval CapturabilityAnalysis::CaptureRegion(DcmAxis axis, int n) const noexcept {
  const auto& c = capture_[Index(axis)];
  if (n < 0 || n >= static_cast<int>(c.size())) return c.back();
  return c[n];
}

Interval CapturabilityAnalysis::ViableAt(DcmAxis axis, double t_e) const noexcept {
  const double lo = std::max(bounds_.T_min - t_e, 0.0), hi = std::max(bounds_.T_max - t_e, 0.0);
  return Preimage(axis, kernel_[Index(axis)], lo, hi);
}

Interval CapturabilityAnalysis::CapturableAt(DcmAxis axis, double t_e, int n) const noexcept {
  const double lo = std::max(bounds_.T_min - t_e, 0.0), hi = std::max(bounds_.T_max - t_e, 0.0);
  if (n == 0) return CopBox(axis);
  const Interval target = CaptureRegion(axis, n < 0 ? kMaxSteps : n - 1);
  return Hull(CopBox(axis), Preimage(axis, target, lo, hi));
}

Interval CapturabilityAnalysis::RecoverableAt(DcmAxis axis, double t_e) const noexcept {
  return Hull(ViableAt(axis, t_e), CapturableAt(axis, t_e, -1));
}

bool CapturabilityAnalysis::JointlyRecoverableAt(double d_x, double d_w, double t_e, int samples) const noexcept {
  return JointlyCapturableAt(d_x, d_w, t_e, -1, 0.0, samples);
}

bool CapturabilityAnalysis::JointlyCapturableAt(double d_x, double d_w, double t_e, int n_steps, double T_lo,
                                                int samples) const noexcept {
  return JointlyCapturableAt(Interval{d_x, d_x}, Interval{d_w, d_w}, t_e, n_steps, T_lo, samples);
}

bool CapturabilityAnalysis::JointlyCapturableAt(const Interval& d_x, const Interval& d_w, double t_e, int n_steps,
                                                double T_lo, int samples) const noexcept {
  // already capturable in both axes: stop over the stance foot
  if (CopBox(DcmAxis::kSagittal).Intersects(d_x) && CopBox(DcmAxis::kLateral).Intersects(d_w)) return true;
  if (n_steps == 0) return false;
  // the next stance must start in the recoverable region (n < 0) or in C_{n-1}, per axis
  const Interval target_x = n_steps < 0 ? Hull(kernel_[0], basin_[0]) : CaptureRegion(DcmAxis::kSagittal, n_steps - 1);
  const Interval target_w = n_steps < 0 ? Hull(kernel_[1], basin_[1]) : CaptureRegion(DcmAxis::kLateral, n_steps - 1);
  const double T_floor = std::min(std::max(bounds_.T_min, T_lo), bounds_.T_max);
  const double lo = std::max(T_floor - t_e, 0.0), hi = std::max(bounds_.T_max - t_e, 0.0);
  const int n = std::max(samples, 2);
  for (int k = 0; k < n; ++k) {
    const double dT = lo + (hi - lo) * k / (n - 1);
    if (Preimage(DcmAxis::kSagittal, target_x, dT, dT).Intersects(d_x) &&
        Preimage(DcmAxis::kLateral, target_w, dT, dT).Intersects(d_w)) {
      return true;
    }
  }
  return false;
}

double CapturabilityAnalysis::SagittalKernelForwardClosedForm() const noexcept {
  const double e_min = std::exp(omega_ * bounds_.T_min);
  return bounds_.p_x_max + bounds_.s_x_max / (e_min - 1.0);
}

double CapturabilityAnalysis::SagittalKernelBackwardClosedForm() const noexcept {
  const double e_min = std::exp(omega_ * bounds_.T_min);
  return bounds_.p_x_min + bounds_.s_x_min / (e_min - 1.0);
}

Interval CapturabilityAnalysis::LateralKernelClosedForm() const noexcept {
  // w_hi E_min + w_lo = A,  w_lo E_max + w_hi = B  (the two fixed-point equations of the corners)
  const double e_min = std::exp(omega_ * bounds_.T_min), e_max = std::exp(omega_ * bounds_.T_max);
  const Interval p = CopBox(DcmAxis::kLateral);
  const double A = bounds_.s_y_abs_max + p.hi * (e_min - 1.0);
  const double B = bounds_.s_y_abs_min + p.lo * (e_max - 1.0);
  const double det = e_min * e_max - 1.0;
  return {(e_min * B - A) / det, (A * e_max - B) / det};
}

namespace {

// Where a push meets the reference gait: its step, the elapsed time at its end, the DCM change it causes and the
// DCM offset the reference reaches meanwhile with the best CoP (after `cop_frozen_s` at the foot centre).
struct PushGeometry {
  int step_index = 0;
  bool right_support = true;
  double t_e_end = 0.0;
  double delta_x = 0.0, delta_w = 0.0;
  double ref_d_x = 0.0, ref_d_w = 0.0;  // with the CoP at the edge opposing the push
  // every offset the reference reaches with some CoP in the box (the edges give the ends: xi(end) is monotone in a
  // constant CoP, and a varying one stays between them); the opposing edge is the best answer to a large push, but
  // for a long push it may overshoot the other way, where a CoP nearer the centre does better
  Interval ref_x, ref_w;
};

PushGeometry Geometry(const Scenario& scenario, const Push& push, const CapturabilityAnalysis& analysis, double mass,
                      double cop_frozen_s) {
  const double omega = analysis.omega();
  PushGeometry g;
  const double end = push.onset + push.duration;
  // the step during which the push acts (a push ending exactly at a switch belongs to the earlier step, whose
  // landing point is still free)
  g.step_index = scenario.ReferenceStepAt(end - 1e-9);
  const bool first_right = scenario.first_support == FirstSupport::kRight;
  g.right_support = (g.step_index % 2 == 0) == first_right;
  g.t_e_end = end - scenario.ReferenceStepStart(g.step_index);
  const StepSpec& step = scenario.Step(g.step_index);
  // reference DCM at the push onset on the periodic gait of this step (support frame; y signed, s_y > 0 on
  // right support); a push that started in the previous step is taken from this step's start
  const double s_y_signed = g.right_support ? step.s_y : -step.s_y;
  const double tau = std::min(push.duration, g.t_e_end);
  const lip::LipState ref = lip::PeriodicGaitStateAt(step.s_x, s_y_signed, step.T, omega, g.t_e_end - tau);
  const double w_sign = g.right_support ? 1.0 : -1.0;  // w = +y on right support, -y on left support
  // the DCM perturbation obeys dxi' = omega dxi + a / omega whatever the CoP: closed form over the push
  const double growth = std::exp(omega * push.duration) - 1.0;
  g.delta_x = push.force_x / mass / (omega * omega) * growth;
  g.delta_w = w_sign * push.force_y / mass / (omega * omega) * growth;
  // the best any controller can do meanwhile: the CoP at the edge of the box that opposes the push for the
  // whole push (after the frozen part at the foot centre, the reference's CoP), xi(end) = p + (xi(onset) - p)
  // e^{omega tau} per CoP segment; this makes the scales below upper bounds for every controller (with the
  // reference CoP at the centre they were not: a controller that moves the CoP at once recovers from more)
  const CapturabilityBounds& b = analysis.bounds();
  const double p_x = g.delta_x > 0 ? b.p_x_max : (g.delta_x < 0 ? b.p_x_min : 0.0);
  const double p_w = g.delta_w > 0 ? -b.p_y_min : (g.delta_w < 0 ? -b.p_y_max : 0.0);
  const double t_frozen = std::min(std::max(cop_frozen_s, 0.0), tau);
  const double E_frozen = std::exp(omega * t_frozen), E = std::exp(omega * (tau - t_frozen));
  g.ref_d_x = p_x + (lip::Dcm(ref.x, omega) * E_frozen - p_x) * E;
  g.ref_d_w = p_w + (w_sign * lip::Dcm(ref.y, omega) * E_frozen - p_w) * E;
  const double xi_x = lip::Dcm(ref.x, omega) * E_frozen, xi_w = w_sign * lip::Dcm(ref.y, omega) * E_frozen;
  g.ref_x = {b.p_x_max + (xi_x - b.p_x_max) * E, b.p_x_min + (xi_x - b.p_x_min) * E};
  g.ref_w = {-b.p_y_min + (xi_w + b.p_y_min) * E, -b.p_y_max + (xi_w + b.p_y_max) * E};
  return g;
}

Interval Shifted(const Interval& i, double d) { return {i.lo + d, i.hi + d}; }

// The largest k >= 0 with some point of ref + k delta jointly capturable (bisection; 0 when the reference itself
// is not).
double JointScale(const CapturabilityAnalysis& analysis, const PushGeometry& g, double k_max, int n_steps,
                  double T_lo) {
  auto ok = [&](double k) {
    return analysis.JointlyCapturableAt(Shifted(g.ref_x, k * g.delta_x), Shifted(g.ref_w, k * g.delta_w), g.t_e_end,
                                        n_steps, T_lo);
  };
  if (!ok(0.0)) return 0.0;
  if (ok(k_max)) return k_max;
  double k_lo = 0.0, k_hi = k_max;
  for (int it = 0; it < 60; ++it) {
    const double k = 0.5 * (k_lo + k_hi);
    (ok(k) ? k_lo : k_hi) = k;
  }
  return k_lo;
}

// Per axis: the largest k with some point of ref + k delta inside `lim` (the end the opposing CoP reaches meets the
// limit on the side the push points to).
double AxisScale(const Interval& ref, double delta, const Interval& lim) {
  if (!lim.Intersects(ref)) return 0.0;
  if (delta > 0) return (lim.hi - ref.lo) / delta;
  if (delta < 0) return (lim.lo - ref.hi) / delta;
  return 1e9;
}

}  // namespace

double PushScaleBound(const Scenario& scenario, const Push& push, const CapturabilityAnalysis& analysis, double mass,
                      const PushBoundOptions& options) {
  const PushGeometry g = Geometry(scenario, push, analysis, mass, options.cop_frozen_s);
  // the per-axis recoverable limits bound the joint scale from above
  const double k_max = std::min(AxisScale(g.ref_x, g.delta_x, analysis.RecoverableAt(DcmAxis::kSagittal, g.t_e_end)),
                                AxisScale(g.ref_w, g.delta_w, analysis.RecoverableAt(DcmAxis::kLateral, g.t_e_end)));
  return JointScale(analysis, g, k_max, options.max_steps, options.T_lo);
}

std::vector<PushAnalysis> AnalyzePushes(const Scenario& scenario, const CapturabilityAnalysis& analysis,
                                        double mass) {
  std::vector<PushAnalysis> out;
  for (const Push& push : scenario.pushes) {
    PushAnalysis r;
    r.label = push.label;
    r.onset = push.onset;
    r.end = push.onset + push.duration;
    const PushGeometry g = Geometry(scenario, push, analysis, mass, 0.0);
    r.step_index = g.step_index;
    r.right_support = g.right_support;
    r.t_e_end = g.t_e_end;
    r.delta_x = g.delta_x;
    r.delta_w = g.delta_w;
    r.ref_d_x = g.ref_d_x;
    r.ref_d_w = g.ref_d_w;
    r.d_x = r.ref_d_x + r.delta_x;
    r.d_w = r.ref_d_w + r.delta_w;
    r.limit_x = analysis.RecoverableAt(DcmAxis::kSagittal, r.t_e_end);
    r.limit_w = analysis.RecoverableAt(DcmAxis::kLateral, r.t_e_end);
    // with the best CoP during the push: some offset it reaches within the limits
    const Interval end_x = Shifted(g.ref_x, r.delta_x), end_w = Shifted(g.ref_w, r.delta_w);
    r.within_x = r.limit_x.Intersects(end_x);
    r.within_w = r.limit_w.Intersects(end_w);
    r.within_joint = analysis.JointlyCapturableAt(end_x, end_w, r.t_e_end, -1);
    // largest scale per axis: ref + k delta reaches the limit on the side the push points to
    r.max_scale_x = AxisScale(g.ref_x, r.delta_x, r.limit_x);
    r.max_scale_w = AxisScale(g.ref_w, r.delta_w, r.limit_w);
    // joint: bisection on k (the jointly recoverable set is an interval in k along this ray)
    r.max_scale_joint = JointScale(analysis, g, std::min(r.max_scale_x, r.max_scale_w), -1, 0.0);
    // the diagnostic: N-step capture and the CoP frozen during the first 0.05 s
    PushBoundOptions o;
    o.cop_frozen_s = PushAnalysis::kDiagnosticCopFrozen;
    r.max_scale_cop_frozen = PushScaleBound(scenario, push, analysis, mass, o);
    for (int n = 1; n <= 3; ++n) {
      o.max_steps = n;
      r.max_scale_cop_frozen_steps[n - 1] = PushScaleBound(scenario, push, analysis, mass, o);
      o.cop_frozen_s = 0.0;
      r.max_scale_steps[n - 1] = PushScaleBound(scenario, push, analysis, mass, o);
      o.cop_frozen_s = PushAnalysis::kDiagnosticCopFrozen;
    }
    out.push_back(r);
  }
  return out;
}

std::string CapturabilityReport(const CapturabilityAnalysis& a, const std::vector<PushAnalysis>& pushes) {
  std::ostringstream os;
  char line[256];
  auto iv = [](const Interval& v) {
    char b[64];
    std::snprintf(b, sizeof(b), "[%+.4f, %+.4f]", v.lo, v.hi);
    return std::string(b);
  };
  os << "capturability of the LIP under the Table V bounds (DCM offset from the stance foot, m; "
        "x forward, w inward)\n";
  std::snprintf(line, sizeof(line), "  omega = %.4f 1/s, e^{omega T_min} = %.4f\n", a.omega(),
                std::exp(a.omega() * a.bounds().T_min));
  os << line;
  os << "  viability kernel (walk on forever):  x " << iv(a.ViabilityKernel(DcmAxis::kSagittal)) << "  w "
     << iv(a.ViabilityKernel(DcmAxis::kLateral)) << "\n";
  std::snprintf(line, sizeof(line), "  closed form: forward %.4f, backward %.4f, lateral ", a.SagittalKernelForwardClosedForm(),
                a.SagittalKernelBackwardClosedForm());
  os << line << iv(a.LateralKernelClosedForm()) << "\n";
  for (int n = 0; n <= 5; ++n) {
    os << "  " << n << "-step capture region:            x " << iv(a.CaptureRegion(DcmAxis::kSagittal, n)) << "  w "
       << iv(a.CaptureRegion(DcmAxis::kLateral, n)) << "\n";
  }
  os << "  capture basin (N -> inf):           x " << iv(a.CaptureBasin(DcmAxis::kSagittal)) << "  w "
     << iv(a.CaptureBasin(DcmAxis::kLateral)) << "\n";
  os << "  recoverable region vs elapsed time t_e in the step:\n";
  for (double t_e = 0.0; t_e <= 1.2001; t_e += 0.1) {
    std::snprintf(line, sizeof(line), "    t_e = %.1f s: ", t_e);
    os << line << "x " << iv(a.RecoverableAt(DcmAxis::kSagittal, t_e)) << "  w "
       << iv(a.RecoverableAt(DcmAxis::kLateral, t_e)) << "\n";
  }
  for (const PushAnalysis& p : pushes) {
    std::snprintf(line, sizeof(line),
                  "  push '%s' [%.2f, %.2f] s, step %d (%s support), t_e = %.3f s:\n"
                  "    DCM change x %+.4f w %+.4f; offset x %+.4f w %+.4f (reference x %+.4f w %+.4f)\n",
                  p.label.c_str(), p.onset, p.end, p.step_index + 1, p.right_support ? "right" : "left", p.t_e_end,
                  p.delta_x, p.delta_w, p.d_x, p.d_w, p.ref_d_x, p.ref_d_w);
    os << line;
    os << "    limit x " << iv(p.limit_x) << " w " << iv(p.limit_w) << ": " << (p.within_x ? "x within" : "x EXCEEDS")
       << ", " << (p.within_w ? "w within" : "w EXCEEDS") << ", jointly "
       << (p.within_joint ? "recoverable" : "NOT recoverable") << "\n";
    auto scale = [](double k) { return k >= 1e8 ? std::string("unbounded") : Fmt("%.3f", k); };
    os << "    largest recoverable force scale: x " << scale(p.max_scale_x) << ", w " << scale(p.max_scale_w)
       << ", joint " << scale(p.max_scale_joint) << "\n";
    os << "    joint, captured within N = 1 / 2 / 3 steps: " << scale(p.max_scale_steps[0]) << " / "
       << scale(p.max_scale_steps[1]) << " / " << scale(p.max_scale_steps[2]) << "\n";
    os << "    joint, CoP at the foot centre for the first " << Fmt("%.2f", PushAnalysis::kDiagnosticCopFrozen)
       << " s: " << scale(p.max_scale_cop_frozen) << "; within N = 1 / 2 / 3 steps: "
       << scale(p.max_scale_cop_frozen_steps[0]) << " / " << scale(p.max_scale_cop_frozen_steps[1]) << " / "
       << scale(p.max_scale_cop_frozen_steps[2]) << "\n";
  }
  return os.str();
}

std::string CapturabilityJson(const CapturabilityAnalysis& a, const std::vector<PushAnalysis>& pushes) {
  std::ostringstream os;
  os.precision(6);
  auto iv = [](const Interval& v) {
    char b[96];
    std::snprintf(b, sizeof(b), "[%.6f, %.6f]", v.lo, v.hi);
    return std::string(b);
  };
  os << "{\"omega\": " << a.omega() << ", \"kernel\": {\"x\": " << iv(a.ViabilityKernel(DcmAxis::kSagittal))
     << ", \"w\": " << iv(a.ViabilityKernel(DcmAxis::kLateral)) << "}, \"capture_regions\": [";
  for (int n = 0; n <= 5; ++n) {
    os << (n ? ", " : "") << "{\"n\": " << n << ", \"x\": " << iv(a.CaptureRegion(DcmAxis::kSagittal, n))
       << ", \"w\": " << iv(a.CaptureRegion(DcmAxis::kLateral, n)) << "}";
  }
  os << "], \"basin\": {\"x\": " << iv(a.CaptureBasin(DcmAxis::kSagittal)) << ", \"w\": "
     << iv(a.CaptureBasin(DcmAxis::kLateral)) << "}, \"pushes\": [";
  for (std::size_t i = 0; i < pushes.size(); ++i) {
    const PushAnalysis& p = pushes[i];
    os << (i ? ", " : "") << "{\"label\": \"" << p.label << "\", \"step\": " << p.step_index + 1
       << ", \"t_e_end\": " << p.t_e_end << ", \"d_x\": " << p.d_x << ", \"d_w\": " << p.d_w
       << ", \"delta_x\": " << p.delta_x << ", \"delta_w\": " << p.delta_w << ", \"limit_x\": " << iv(p.limit_x)
       << ", \"limit_w\": " << iv(p.limit_w) << ", \"within_x\": " << (p.within_x ? "true" : "false")
       << ", \"within_w\": " << (p.within_w ? "true" : "false")
       << ", \"within_joint\": " << (p.within_joint ? "true" : "false") << ", \"max_scale_x\": " << p.max_scale_x
       << ", \"max_scale_w\": " << p.max_scale_w << ", \"max_scale_joint\": " << p.max_scale_joint
       << ", \"max_scale_steps\": [" << p.max_scale_steps[0] << ", " << p.max_scale_steps[1] << ", "
       << p.max_scale_steps[2] << "], \"cop_frozen_s\": " << PushAnalysis::kDiagnosticCopFrozen
       << ", \"max_scale_cop_frozen\": " << p.max_scale_cop_frozen << ", \"max_scale_cop_frozen_steps\": ["
       << p.max_scale_cop_frozen_steps[0] << ", " << p.max_scale_cop_frozen_steps[1] << ", "
       << p.max_scale_cop_frozen_steps[2] << "]}";
  }
  os << "]}";
  return os.str();
}

}  // namespace gaitsynth::sim
