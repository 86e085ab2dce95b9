#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "gaitsynth/core/error.h"
#include "gaitsynth/lip/lip_model.h"
#include "gaitsynth/lip/periodic_gait.h"
#include "gaitsynth/qcqp/capture_region.h"
#include "gaitsynth/sim/capturability.h"
#include "gaitsynth/sim/scenario.h"

namespace gaitsynth::sim {
namespace {

const std::string kDir = GAITSYNTH_SOURCE_DIR "/artifacts/scenarios/";

// The step map of one axis at the start of a step, written independently of the library (see capturability.h).
double StepMap(DcmAxis axis, double d, double p, double s, double E) {
  return axis == DcmAxis::kSagittal ? p + (d - p) * E - s : s - p - (d - p) * E;
}

// Dense search over step sequences on a grid of offsets: which grid offsets can reach `target` (a boolean mask
// over the grid) in one step with a control from a dense grid of (p, s, T)? Membership of the image is decided by
// the nearest grid point, so no interval or corner argument is used.
struct Grid {
  double lo, h;
  int n;
  double At(int i) const { return lo + h * i; }
  int Nearest(double d) const { return static_cast<int>(std::lround((d - lo) / h)); }
};

std::vector<char> DensePreimage(const CapturabilityAnalysis& a, DcmAxis axis, const Grid& g,
                                const std::vector<char>& target, int np, int ns, int nt) {
  const Interval pb = a.CopBox(axis), sb = a.StepBox(axis);
  const CapturabilityBounds& b = a.bounds();
  std::vector<double> Es;
  for (int k = 0; k < nt; ++k) Es.push_back(std::exp(a.omega() * (b.T_min + (b.T_max - b.T_min) * k / (nt - 1))));
  std::vector<char> out(g.n, 0);
  for (int i = 0; i < g.n; ++i) {
    const double d = g.At(i);
    for (int ip = 0; ip < np && !out[i]; ++ip) {
      const double p = pb.lo + (pb.hi - pb.lo) * ip / (np - 1);
      for (int is = 0; is < ns && !out[i]; ++is) {
        const double s = sb.lo + (sb.hi - sb.lo) * is / (ns - 1);
        for (double E : Es) {
          const int j = g.Nearest(StepMap(axis, d, p, s, E));
          if (j >= 0 && j < g.n && target[j]) {
            out[i] = 1;
            break;
          }
        }
      }
    }
  }
  return out;
}

Interval MaskHull(const Grid& g, const std::vector<char>& m) {
  Interval v{1e9, -1e9};
  for (int i = 0; i < g.n; ++i) {
    if (m[i]) {
      v.lo = std::min(v.lo, g.At(i));
      v.hi = std::max(v.hi, g.At(i));
    }
  }
  return v;
}

TEST(Capturability, ForwardLimitIsTheClosedFormFixedPoint) {
  const CapturabilityAnalysis a{CapturabilityBounds{}};
  const double e_min = std::exp(std::sqrt(9.81 / 0.89) * 0.5);
  // d* = p_max + s_max / (e^{omega T_min} - 1), the brief's ~0.12 m
  EXPECT_NEAR(a.SagittalKernelForwardClosedForm(), 0.07 + 0.2 / (e_min - 1.0), 1e-15);
  EXPECT_NEAR(a.SagittalKernelForwardClosedForm(), 0.1170, 5e-5);
  // the interval iteration converges to it (residual measured 0; 1e-12 allowed for rounding)
  EXPECT_NEAR(a.ViabilityKernel(DcmAxis::kSagittal).hi, a.SagittalKernelForwardClosedForm(), 1e-12);
  EXPECT_NEAR(a.ViabilityKernel(DcmAxis::kSagittal).lo, a.SagittalKernelBackwardClosedForm(), 1e-12);
  EXPECT_NEAR(a.SagittalKernelBackwardClosedForm(), -0.03 - 0.05 / (e_min - 1.0), 1e-15);
  const Interval lat = a.LateralKernelClosedForm();
  EXPECT_NEAR(a.ViabilityKernel(DcmAxis::kLateral).lo, lat.lo, 1e-12);
  EXPECT_NEAR(a.ViabilityKernel(DcmAxis::kLateral).hi, lat.hi, 1e-12);
  // the outward limit sits just inside the CoP edge: with |s_y| >= 0.11 m no crossover step can catch the DCM
  EXPECT_GT(lat.lo, -0.05);
  EXPECT_LT(lat.lo, -0.045);
}

TEST(Capturability, ForwardLimitMatchesBestCaseControllerOnTheCoMDynamics) {
  // Independent of the DCM step map: propagate the CoM state (eq. 3) with the best forward controller
  // (CoP at the front edge, longest and quickest steps) and bisect the initial DCM offset between "runs away
  // forward within 40 steps" and "does not": the boundary is the unstable fixed point d*.
  const CapturabilityAnalysis a{CapturabilityBounds{}};
  const double omega = a.omega();
  auto runs_away = [&](double d0) {
    lip::LipAxisState x{-0.05, 0.0};
    x.cdot = omega * (d0 - x.c);
    for (int k = 0; k < 40; ++k) {
      x = lip::PropagateAxis(x, 0.07, omega, 0.5);
      x.c -= 0.2;  // touchdown: into the new stance frame
      if (lip::Dcm(x, omega) > 1.0) return true;
    }
    return false;
  };
  double lo = 0.0, hi = 0.5;
  ASSERT_FALSE(runs_away(lo));
  ASSERT_TRUE(runs_away(hi));
  for (int it = 0; it < 60; ++it) {
    const double mid = 0.5 * (lo + hi);
    (runs_away(mid) ? hi : lo) = mid;
  }
  // measured agreement ~1e-16 (40 steps amplify the offset by 5.26^40, so the bisection resolves it fully)
  EXPECT_NEAR(lo, a.SagittalKernelForwardClosedForm(), 1e-12);
}

TEST(Capturability, CaptureRegionsMatchDenseSearchOverStepSequences) {
  const CapturabilityAnalysis a{CapturabilityBounds{}};
  const Grid g{-0.3, 0.6 / 2400, 2401};  // 0.25 mm spacing
  for (DcmAxis axis : {DcmAxis::kSagittal, DcmAxis::kLateral}) {
    std::vector<char> c(g.n, 0);
    const Interval box = a.CopBox(axis);
    for (int i = 0; i < g.n; ++i) c[i] = box.Contains(g.At(i));
    for (int n = 1; n <= 5; ++n) {
      const std::vector<char> pre = DensePreimage(a, axis, g, c, 11, 11, 29);
      for (int i = 0; i < g.n; ++i) c[i] = c[i] || pre[i];
      const Interval dense = MaskHull(g, c), exact = a.CaptureRegion(axis, n);
      // nearest-grid membership and the finite control grid: measured <= 0.24 mm (about one grid spacing);
      // 2.5 mm allowed (10x)
      EXPECT_NEAR(dense.lo, exact.lo, 2.5e-3) << "axis " << static_cast<int>(axis) << " N = " << n;
      EXPECT_NEAR(dense.hi, exact.hi, 2.5e-3) << "axis " << static_cast<int>(axis) << " N = " << n;
    }
  }
}

TEST(Capturability, ViabilityKernelMatchesDenseSearch) {
  const CapturabilityAnalysis a{CapturabilityBounds{}};
  const Grid g{-0.2, 0.4 / 1600, 1601};
  for (DcmAxis axis : {DcmAxis::kSagittal, DcmAxis::kLateral}) {
    std::vector<char> v(g.n, 1);
    for (int it = 0; it < 200; ++it) {
      const std::vector<char> pre = DensePreimage(a, axis, g, v, 6, 6, 29);
      bool changed = false;
      for (int i = 0; i < g.n; ++i) {
        const char nv = v[i] && pre[i];
        changed |= nv != v[i];
        v[i] = nv;
      }
      if (!changed) break;
    }
    const Interval dense = MaskHull(g, v), exact = a.ViabilityKernel(axis);
    // measured <= 0.23 mm (grid 0.25 mm); 2.5 mm allowed (10x)
    EXPECT_NEAR(dense.lo, exact.lo, 2.5e-3) << static_cast<int>(axis);
    EXPECT_NEAR(dense.hi, exact.hi, 2.5e-3) << static_cast<int>(axis);
  }
}

TEST(Capturability, GreedyControllerHoldsJustInsideTheKernel) {
  // a controller that picks, from a dense control grid, the step sending d closest to the kernel's centre keeps
  // d bounded for 100 steps from 1 mm inside either end; from 1 mm outside every control sends it further out
  const CapturabilityAnalysis a{CapturabilityBounds{}};
  const CapturabilityBounds& b = a.bounds();
  for (DcmAxis axis : {DcmAxis::kSagittal, DcmAxis::kLateral}) {
    const Interval k = a.ViabilityKernel(axis), pb = a.CopBox(axis), sb = a.StepBox(axis);
    const double centre = 0.5 * (k.lo + k.hi);
    auto step = [&](double d, double* best) {
      double best_err = 1e9;
      for (int ip = 0; ip <= 10; ++ip) {
        for (int is = 0; is <= 10; ++is) {
          for (int it = 0; it <= 28; ++it) {
            const double E = std::exp(a.omega() * (b.T_min + (b.T_max - b.T_min) * it / 28.0));
            const double dn = StepMap(axis, d, pb.lo + pb.width() * ip / 10, sb.lo + sb.width() * is / 10, E);
            if (std::abs(dn - centre) < best_err) {
              best_err = std::abs(dn - centre);
              *best = dn;
            }
          }
        }
      }
    };
    for (double d0 : {k.lo + 1e-3, k.hi - 1e-3}) {
      double d = d0;
      for (int n = 0; n < 100; ++n) step(d, &d);
      EXPECT_TRUE(k.Contains(d)) << "axis " << static_cast<int>(axis) << " from " << d0;
    }
    for (double d0 : {k.lo - 1e-3, k.hi + 1e-3}) {
      double d = d0, worst_inside = 0;
      step(d, &d);
      worst_inside = d;
      EXPECT_FALSE(k.Contains(worst_inside)) << "axis " << static_cast<int>(axis) << " from " << d0;
    }
  }
}

TEST(Capturability, RecoverableRegionGrowsAsTheStepCanEndSooner) {
  const CapturabilityAnalysis a{CapturabilityBounds{}};
  double prev_hi = 0;
  for (double t_e = 0.0; t_e <= 0.5 + 1e-9; t_e += 0.05) {
    const Interval r = a.RecoverableAt(DcmAxis::kSagittal, t_e);
    EXPECT_GT(r.hi, prev_hi - 1e-12) << t_e;
    prev_hi = r.hi;
  }
  // past T_min the step may end now: the region is the kernel widened by a whole step, d* + s_max
  const Interval late = a.RecoverableAt(DcmAxis::kSagittal, 0.6);
  EXPECT_NEAR(late.hi, a.SagittalKernelForwardClosedForm() + 0.2, 1e-12);
  EXPECT_NEAR(late.hi, a.RecoverableAt(DcmAxis::kSagittal, 1.0).hi, 1e-15);
  // at t_e = 0 it is kernel u basin
  EXPECT_NEAR(a.RecoverableAt(DcmAxis::kLateral, 0.0).lo,
              std::min(a.ViabilityKernel(DcmAxis::kLateral).lo, a.CaptureBasin(DcmAxis::kLateral).lo), 1e-15);
}

TEST(Capturability, CaptureRegionsGrowToTheBasin) {
  const CapturabilityAnalysis a{CapturabilityBounds{}};
  for (DcmAxis axis : {DcmAxis::kSagittal, DcmAxis::kLateral}) {
    for (int n = 1; n <= 5; ++n) {
      EXPECT_LE(a.CaptureRegion(axis, n).lo, a.CaptureRegion(axis, n - 1).lo);
      EXPECT_GE(a.CaptureRegion(axis, n).hi, a.CaptureRegion(axis, n - 1).hi);
    }
  }
  // sagittal: the basin is the kernel (same fixed point d*)
  EXPECT_NEAR(a.CaptureBasin(DcmAxis::kSagittal).hi, a.SagittalKernelForwardClosedForm(), 1e-12);
}

TEST(Capturability, Sec5aPushesExceedTheLimitAtFullStrength) {
  const CapturabilityAnalysis a{CapturabilityBounds{}};
  const Scenario s = LoadScenario(kDir + "sec5a_push_recovery.pbtxt");
  const auto p = AnalyzePushes(s, a, 69.0);
  ASSERT_EQ(p.size(), 2u);
  // 300 N for 0.1 s on 69 kg: the DCM moves (a/omega^2)(e^{0.1 omega} - 1) = 0.155 m forward
  const double omega = a.omega();
  EXPECT_NEAR(p[0].delta_x, 300.0 / 69.0 / (omega * omega) * (std::exp(0.1 * omega) - 1.0), 1e-12);
  EXPECT_NEAR(p[0].delta_x, 0.1553, 1e-4);
  EXPECT_EQ(p[0].step_index, 3);
  EXPECT_FALSE(p[0].right_support);
  EXPECT_LT(p[0].delta_w, 0.0);  // leftward on the left foot: outward
  EXPECT_FALSE(p[0].within_x);
  EXPECT_FALSE(p[0].within_w);
  EXPECT_FALSE(p[0].within_joint);
  EXPECT_EQ(p[1].step_index, 6);
  EXPECT_TRUE(p[1].right_support);
  EXPECT_FALSE(p[1].within_x);
  EXPECT_FALSE(p[1].within_joint);
  // measured scales with the best CoP during the push (tolerance 2e-3: the joint bisection runs on a
  // 2001-point duration grid); with the CoP left at the centre they would be 0.569 and 0.685
  EXPECT_NEAR(p[0].max_scale_joint, 0.740, 2e-3);
  EXPECT_NEAR(p[1].max_scale_joint, 0.799, 2e-3);
  EXPECT_LE(p[0].max_scale_joint, std::min(p[0].max_scale_x, p[0].max_scale_w) + 1e-12);
}

TEST(Capturability, SteppingInPlacePushesAreWithinTheLimit) {
  const CapturabilityAnalysis a{CapturabilityBounds{}};
  const auto p = AnalyzePushes(LoadScenario(kDir + "sec5b2_stepping_in_place.pbtxt"), a, 69.0);
  ASSERT_EQ(p.size(), 2u);
  for (const PushAnalysis& q : p) {
    EXPECT_TRUE(q.within_joint) << q.label;
    EXPECT_GT(q.max_scale_joint, 1.0) << q.label;
  }
}

TEST(Capturability, BoundsFromQcqpOptionsAndValidation) {
  qcqp::QcqpOptions o;
  const CapturabilityBounds b = CapturabilityBounds::FromQcqp(o);
  EXPECT_DOUBLE_EQ(b.s_x_max, 0.2);
  EXPECT_DOUBLE_EQ(b.p_y_max, 0.05);
  o.mirror_p_y_for_right_support = false;
  EXPECT_THROW(CapturabilityBounds::FromQcqp(o), Error);
  CapturabilityBounds bad;
  bad.T_max = 0.1;
  std::string err;
  EXPECT_FALSE(bad.Validate(&err));
  EXPECT_NE(err.find("T_max = 0.1 violates >= T_min"), std::string::npos) << err;
  EXPECT_THROW(CapturabilityAnalysis{bad}, Error);
}

// The runtime's copy of the region (qcqp/capture_region.h, which the capture-aware QCQP uses and which cannot
// include sim/) against this analysis: kernel u basin per axis, for Table V and for other bounds.
TEST(Capturability, RuntimeCaptureRegionIsTheKernelAndBasinOfThisAnalysis) {
  double worst = 0.0;
  for (double s_x_max : {0.2, 0.3}) {
    for (double T_min : {0.5, 0.35}) {
      qcqp::QcqpOptions o;
      o.s_x_max = s_x_max;
      o.T_min = T_min;
      const CapturabilityAnalysis a{CapturabilityBounds::FromQcqp(o)};
      const qcqp::CaptureRegion g = qcqp::ComputeCaptureRegion(o);
      const Interval x = a.RecoverableAt(DcmAxis::kSagittal, 0.0), w = a.RecoverableAt(DcmAxis::kLateral, 0.0);
      for (double d : {g.x_lo - x.lo, g.x_hi - x.hi, g.w_lo - w.lo, g.w_hi - w.hi}) worst = std::max(worst, std::fabs(d));
    }
  }
  std::printf("runtime capture region vs the analysis: largest difference %.3g m\n", worst);
  // measured 0 to rounding of the iterations (1e-16 stop); 1e-12 allowed
  EXPECT_LT(worst, 1e-12);
}

// The diagnostic of issue 15: each restriction bounds a more limited controller, so the scales are ordered
// (N = 1 <= 2 <= 3 <= unlimited, CoP frozen <= free), and for Sec. V.A they attribute the gap.
TEST(Capturability, PushBoundsRestrictedToNStepsAndAFrozenCopAreOrdered) {
  const CapturabilityAnalysis a{CapturabilityBounds{}};
  const Scenario s = LoadScenario(kDir + "sec5a_push_recovery.pbtxt");
  const auto p = AnalyzePushes(s, a, 69.0);
  ASSERT_EQ(p.size(), 2u);
  for (const PushAnalysis& q : p) {
    EXPECT_LE(q.max_scale_steps[0], q.max_scale_steps[1]) << q.label;
    EXPECT_LE(q.max_scale_steps[1], q.max_scale_steps[2]) << q.label;
    EXPECT_LE(q.max_scale_steps[2], q.max_scale_joint + 1e-12) << q.label;
    EXPECT_LE(q.max_scale_cop_frozen, q.max_scale_joint) << q.label;
    for (int n = 0; n < 3; ++n) {
      EXPECT_LE(q.max_scale_cop_frozen_steps[n], q.max_scale_steps[n]) << q.label;
      EXPECT_LE(q.max_scale_cop_frozen_steps[n], q.max_scale_cop_frozen + 1e-12) << q.label;
    }
  }
  // measured (the bisection is on the 2001-point duration grid, as max_scale_joint): forward-left 0.690 / 0.738 /
  // 0.740 within N = 1 / 2 / 3, 0.648 with the CoP frozen for 0.05 s; backward-right 0.690 / 0.793 / 0.798, 0.737
  EXPECT_NEAR(p[0].max_scale_steps[0], 0.690, 2e-3);
  EXPECT_NEAR(p[0].max_scale_steps[1], 0.738, 2e-3);
  EXPECT_NEAR(p[0].max_scale_steps[2], 0.740, 2e-3);
  EXPECT_NEAR(p[0].max_scale_cop_frozen, 0.648, 2e-3);
  EXPECT_NEAR(p[1].max_scale_steps[0], 0.690, 2e-3);
  EXPECT_NEAR(p[1].max_scale_cop_frozen, 0.737, 2e-3);
  // one step takes 1 - e^{-omega T_min} = 0.81 of the forward stepping margin: N = 1 is clearly below the limit
  EXPECT_LT(p[0].max_scale_steps[0], p[0].max_scale_joint - 0.03);
  // the frozen CoP alone costs more than the one-step restriction on the forward push
  EXPECT_LT(p[0].max_scale_cop_frozen, p[0].max_scale_steps[0]);
  // a later T_lo bounds the backward-right push (t_e = 0.4 s: a step that must last 0.7 s, the planner's kept
  // touchdown) below the free one; 0 frozen and no step limit give max_scale_joint
  PushBoundOptions o;
  EXPECT_NEAR(PushScaleBound(s, s.pushes[1], a, 69.0, o), p[1].max_scale_joint, 1e-9);
  o.T_lo = 0.7;
  EXPECT_LT(PushScaleBound(s, s.pushes[1], a, 69.0, o), p[1].max_scale_joint - 0.05);
  // the report carries the diagnostic
  const std::string report = CapturabilityReport(a, p);
  EXPECT_NE(report.find("captured within N = 1 / 2 / 3 steps"), std::string::npos);
  EXPECT_NE(report.find("CoP at the foot centre for the first 0.05 s"), std::string::npos);
  EXPECT_NE(CapturabilityJson(a, p).find("\"max_scale_cop_frozen\""), std::string::npos);
}

// A long push (Sec. V.A's impulses spread over 0.3 s): with the CoP at the edge opposing the push for the whole push
// the un-pushed reference itself leaves the region backwards, which made the bound 0 at scale 0 (and the frozen-CoP
// variant, a restriction, larger than the free bound). The bound takes the best CoP: checked against a brute force
// over constant CoPs on a grid of the box, independent of the interval argument, at scales around the bound.
TEST(Capturability, LongPushBoundTakesTheBestCopNotTheOpposingEdge) {
  const CapturabilityAnalysis a{CapturabilityBounds{}};
  Scenario s = LoadScenario(kDir + "sec5a_push_recovery.pbtxt");
  for (Push& q : s.pushes) {
    q.force_x /= 3.0;
    q.force_y /= 3.0;
    q.duration = 0.3;
  }
  const auto p = AnalyzePushes(s, a, 69.0);
  ASSERT_EQ(p.size(), 2u);
  const double omega = a.omega();
  const CapturabilityBounds& b = a.bounds();
  for (std::size_t i = 0; i < p.size(); ++i) {
    const PushAnalysis& q = p[i];
    EXPECT_GT(q.max_scale_joint, 0.5) << q.label;
    EXPECT_LE(q.max_scale_cop_frozen, q.max_scale_joint + 1e-12) << q.label;
    // brute force: some constant CoP of a 41 x 41 grid brings the reference + k delta into the region
    const Push& push = s.pushes[i];
    const StepSpec& step = s.Step(q.step_index);
    const double w_sign = q.right_support ? 1.0 : -1.0;
    const double tau = push.duration;
    const lip::LipState ref =
        lip::PeriodicGaitStateAt(step.s_x, q.right_support ? step.s_y : -step.s_y, step.T, omega, q.t_e_end - tau);
    const double E = std::exp(omega * tau);
    auto brute = [&](double k) {
      for (int ix = 0; ix <= 40; ++ix) {
        for (int iw = 0; iw <= 40; ++iw) {
          const double px = b.p_x_min + (b.p_x_max - b.p_x_min) * ix / 40.0;
          const double pw = -b.p_y_max + (b.p_y_max - b.p_y_min) * iw / 40.0;
          const double dx = px + (lip::Dcm(ref.x, omega) - px) * E + k * q.delta_x;
          const double dw = pw + (w_sign * lip::Dcm(ref.y, omega) - pw) * E + k * q.delta_w;
          if (a.JointlyCapturableAt(dx, dw, q.t_e_end, -1)) return true;
        }
      }
      return false;
    };
    EXPECT_TRUE(brute(0.0)) << q.label;
    EXPECT_TRUE(brute(q.max_scale_joint - 0.01)) << q.label;
    EXPECT_FALSE(brute(q.max_scale_joint + 0.01)) << q.label;
  }
  // measured: 0.995 (forward-left; 0 before) and 0.991 (backward-right)
  std::printf("0.3 s pushes: bounds %.3f / %.3f\n", p[0].max_scale_joint, p[1].max_scale_joint);
}

}  // namespace
}  // namespace gaitsynth::sim
