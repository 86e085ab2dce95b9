// LIP push-recovery simulator closed around the planner.
#include "gaitsynth/sim/simulator.h"

#include "gaitsynth/sim/recovery.h"
#include "gaitsynth/sim/sim_io.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <sstream>

#include "gaitsynth/core/error.h"
#include "gaitsynth/core/format.h"
#include "gaitsynth/lip/lip_model.h"

namespace gaitsynth::sim {
namespace {

using planner::PlannerInput;
using planner::PlannerOutput;
using qcqp::SupportLeg;

// Standard normal deviates from a 64-bit Mersenne Twister by Box-Muller: the same on every platform
// (std::normal_distribution is implementation-defined).
class Gaussian {
 public:
  explicit Gaussian(std::uint64_t seed) : gen_(seed) {}
  double operator()() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const double u1 = (static_cast<double>(gen_() >> 11) + 1.0) * 0x1.0p-53;  // (0, 1]
    const double u2 = static_cast<double>(gen_() >> 11) * 0x1.0p-53;
    const double r = std::sqrt(-2.0 * std::log(u1));
    spare_ = r * std::sin(2.0 * M_PI * u2);
    has_spare_ = true;
    return r * std::cos(2.0 * M_PI * u2);
  }

 private:
  std::mt19937_64 gen_;
  bool has_spare_ = false;
  double spare_ = 0.0;
};

// What a sensor reports at one tick.
struct Measurement {
  Eigen::Vector2d c, cdot, p;
};

// Net external force at time t.
Eigen::Vector2d ForceAt(const Scenario& s, double t) {
  Eigen::Vector2d f = Eigen::Vector2d::Zero();
  for (const Push& p : s.pushes) {
    if (t >= p.onset && t < p.onset + p.duration) f += Eigen::Vector2d(p.force_x, p.force_y);
  }
  return f;
}

// Position block standard deviation of the KMP reference at `phase` (linear interpolation, phase units = m).
Eigen::Vector3d ReferenceStd(const Kmp& kmp, double phase) {
  const auto& ph = kmp.phases();
  const auto& cov = kmp.reference_covariance();
  if (ph.empty()) return Eigen::Vector3d::Zero();
  phase = std::clamp(phase, ph.front(), ph.back());
  std::size_t i = std::upper_bound(ph.begin(), ph.end(), phase) - ph.begin();
  i = std::clamp<std::size_t>(i, 1, ph.size() - 1);
  const double a = (ph[i] > ph[i - 1]) ? (phase - ph[i - 1]) / (ph[i] - ph[i - 1]) : 0.0;
  Eigen::Vector3d out;
  for (int k = 0; k < 3; ++k) out[k] = std::sqrt(std::max(0.0, (1 - a) * cov[i - 1](k, k) + a * cov[i](k, k)));
  return out;
}

planner::PlannerOptions WithSwingConvention(planner::PlannerOptions o, const std::string& convention) {
  if (convention.rfind("left", 0) == 0) o.swing.model_swings_left_foot = true;
  if (convention.rfind("right", 0) == 0) o.swing.model_swings_left_foot = false;
  return o;
}

std::string Num(double v) { return FormatNumber(v, 10); }

// The LIP's recovery rules: a fall leaves no verdict; with pushes the touchdown DCM offsets are compared too.
const RecoveryRules<SimResult> kRecoveryRules{
    [](const SimResult& r) { return r.fell; },
    [](const SimResult& r) { return "fell (" + r.fall_reason + ") at t = " + Num(r.fall_time) + " s"; },
    [](const SimResult&) -> std::string { return "the un-pushed run of the same scenario falls: no reference"; },
    "the reference footsteps",
    [](const RecoveryCriteria& rc, const SimStep& a, const SimStep& b) {
      return std::max(std::abs(a.dcm_x - b.dcm_x), std::abs(a.dcm_w - b.dcm_w)) < rc.dcm_tolerance;
    }};

}  // namespace

planner::PlannerOptions OptionsForScenario(const planner::PlannerOptions& base, const Scenario& scenario) {
  planner::PlannerOptions o = base;
  if (!qcqp::QcqpWeights::FromPresetName(scenario.weights, &o.qcqp.weights)) {
    throw Error(scenario.name + ": weights = \"" + scenario.weights + "\" violates one of {lip, whole_body}");
  }
  o.gait.first_support_leg =
      scenario.first_support == FirstSupport::kRight ? SupportLeg::kRight : SupportLeg::kLeft;
  auto convert = [](const StepSpec& s) {
    planner::StepSpec p;
    p.s_x = s.s_x;
    p.s_y_abs = s.s_y;
    p.T = s.T;
    return p;
  };
  o.gait.nominal = convert(scenario.default_step);
  // the plan covers the whole run plus margin (steps shortened by the optimizer come sooner than planned)
  const int n = scenario.ReferenceStepAt(scenario.duration) + static_cast<int>(scenario.duration / 0.5) + 4;
  o.gait.steps.clear();
  for (int k = 0; k < n; ++k) o.gait.steps.push_back(convert(scenario.Step(k)));
  o.gait.num_steps = n;
  std::string error;
  if (!o.Validate(&error)) throw Error(scenario.name + ": planner options: " + error);
  return o;
}

Simulator::Simulator(const planner::PlannerOptions& options, const planner::PlannerOptions& physical,
                     const Kmp& kmp, const std::string& swing_convention, const SimulatorOptions& sim_options)
    : options_(WithSwingConvention(options, swing_convention)),
      sim_options_(sim_options),
      capturability_(CapturabilityBounds::FromQcqp(physical.qcqp)),
      physical_qcqp_(physical.qcqp),
      kmp_(kmp),
      recovery_(kRecoveryRules) {
  if (!(sim_options_.tick > 0.0 && sim_options_.tick <= 0.05)) {
    throw Error("sim.tick = " + Num(sim_options_.tick) + " violates in (0, 0.05]");
  }
  sim_options_.faults.Validate();
  planner_ = std::make_unique<planner::Planner>(options_, kmp_, sim_options_.swing_safety,
                                                sim_options_.planner_faults);
  omega_ = lip::Omega(options_.robot.g, options_.robot.z_c);  // Eq. (1)
}

Simulator::~Simulator() = default;

SimResult Simulator::Run(const Scenario& scenario, double push_scale) {
  return recovery_.Run(*this, scenario, push_scale, sim_options_.record);
}

double Simulator::MaxPushScale(const Scenario& scenario, double tolerance, double max_scale) {
  return recovery_.MaxPushScale(*this, scenario, tolerance, max_scale);
}

SimResult Simulator::RunOnce(const Scenario& scenario_in, double push_scale, bool record) {
  const Scenario sc = ScalePushes(scenario_in, push_scale);
  const double dt = sim_options_.tick;
  const double mass = options_.robot.mass;
  const qcqp::QcqpOptions& phys = physical_qcqp_;
  SimResult r;
  r.scenario = sc.name;
  r.push_scale = push_scale;
  r.tick = dt;

  // start on the reference trajectory (a fixed point of the planner)
  planner_->Reset(0.0);
  const planner::ReferenceState ref = planner_->ReferenceStateAt(0.0);
  lip::LipState x;
  x.x = {ref.com_position.x(), ref.com_velocity.x()};
  x.y = {ref.com_position.y(), ref.com_velocity.y()};
  Eigen::Vector2d stance = ref.support_foot;
  bool right = ref.support_leg == SupportLeg::kRight;
  Eigen::Vector2d applied = ref.cop;
  double step_start = 0.0;
  int step_index = 0;
  const double last_push_end = sc.LastPushEnd();

  // sensor: delay by whole ticks, seeded noise
  const int delay_ticks = static_cast<int>(std::lround(sc.sensors.delay / dt));
  std::vector<Measurement> history(delay_ticks + 1);
  Gaussian noise(sc.sensors.seed);

  const long n_ticks = static_cast<long>(std::floor(sc.duration / dt + 1e-9));
  if (record) r.samples.reserve(n_ticks);
  PlannerOutput out, prev;
  bool have_prev = false;
  // sensor faults (off by default): with jitter the ticks have drawn periods h and run to the same end time
  SensorFaultInjector injector(sim_options_.faults);
  const bool inject = sim_options_.faults.enabled(), jitter = sim_options_.faults.jitter();
  const double t_end = (n_ticks - 1) * dt + 1e-9;
  double t_next = 0.0;
  for (long k = 0; jitter ? t_next <= t_end : k < n_ticks; ++k) {
    const double t = jitter ? t_next : k * dt;
    const double h = injector.NextPeriod(dt);
    t_next = t + h;
    // measurement (the CoP measured is the one applied over the previous tick)
    const Measurement truth{{x.x.c, x.y.c}, {x.x.cdot, x.y.cdot}, applied};
    history[k % (delay_ticks + 1)] = truth;
    Measurement m = history[(k >= delay_ticks ? k - delay_ticks : 0) % (delay_ticks + 1)];
    if (sc.sensors.com_position_std > 0) m.c += sc.sensors.com_position_std * Eigen::Vector2d(noise(), noise());
    if (sc.sensors.com_velocity_std > 0) m.cdot += sc.sensors.com_velocity_std * Eigen::Vector2d(noise(), noise());
    if (sc.sensors.cop_std > 0) m.p += sc.sensors.cop_std * Eigen::Vector2d(noise(), noise());
    PlannerInput in;
    in.t = t;
    if (inject) injector.Apply(t, h, &m.c, &m.cdot, &m.p, &in.t);
    in.com_position = m.c;
    in.com_velocity = m.cdot;
    in.cop = m.p;
    planner_->Tick(in, &out);
    if (out.input_rejected) ++r.rejected_ticks;
    if (out.faults != 0) ++r.fault_ticks;
    if (out.status == planner::PlannerStatus::kDegraded) ++r.degraded_ticks;
    r.faults_seen |= out.faults;

    // touchdown: the swing foot lands where the planner planned it on the previous tick
    if (out.step_switched && have_prev) {
      const Eigen::Vector2d landing = prev.next_footstep;
      SimStep st;
      st.index = step_index;
      st.right_support = right;
      st.start = step_start;
      st.T = t - step_start;
      st.s_x = landing.x() - stance.x();
      st.s_y = landing.y() - stance.y();
      st.foot_x = stance.x();
      st.foot_y = stance.y();
      st.landing_x = landing.x();
      st.landing_y = landing.y();
      st.ref_landing_x = prev.next_footstep_reference.x();
      st.ref_landing_y = prev.next_footstep_reference.y();
      const double xi_x = x.x.c + x.x.cdot / omega_, xi_y = x.y.c + x.y.cdot / omega_;
      st.dcm_x = xi_x - landing.x();
      st.dcm_w = (right ? -1.0 : 1.0) * (xi_y - landing.y());  // new stance is the other foot
      r.steps.push_back(st);
      stance = landing;
      right = !right;
      step_start = t;
      ++step_index;
    }
    if (r.last_push_step < 0 && !sc.pushes.empty() && t >= last_push_end) r.last_push_step = step_index;

    // CoP: the planner's reference, clamped to the actual support foot's box (Table V, mirrored for the right foot)
    Eigen::Vector2d p_local = out.cop_reference - stance;
    const double py_lo = right && phys.mirror_p_y_for_right_support ? -phys.p_y_max : phys.p_y_min;
    const double py_hi = right && phys.mirror_p_y_for_right_support ? -phys.p_y_min : phys.p_y_max;
    const Eigen::Vector2d clamped(std::clamp(p_local.x(), phys.p_x_min, phys.p_x_max),
                                  std::clamp(p_local.y(), py_lo, py_hi));
    if ((clamped - p_local).cwiseAbs().maxCoeff() > 1e-9) ++r.cop_clamped_ticks;
    applied = stance + clamped;

    // fall: DCM outside the recoverable region of the physical bounds, or CoM too far from the CoP
    const double t_e = t - step_start;
    const double xi_x = x.x.c + x.x.cdot / omega_, xi_y = x.y.c + x.y.cdot / omega_;
    const double d_x = xi_x - stance.x();
    const double d_w = (right ? 1.0 : -1.0) * (xi_y - stance.y());
    const Interval lim_x = capturability_.RecoverableAt(DcmAxis::kSagittal, t_e);
    const Interval lim_w = capturability_.RecoverableAt(DcmAxis::kLateral, t_e);
    std::string fall;
    if (!lim_x.Contains(d_x, sc.fall.dcm_margin) || !lim_w.Contains(d_w, sc.fall.dcm_margin)) {
      fall = "dcm";
    } else if ((Eigen::Vector2d(x.x.c, x.y.c) - applied).norm() > sc.fall.max_com_cop_distance) {
      fall = "com_cop";
    }

    if (record) {
      SimSample s;
      s.t = t;
      s.c_x = x.x.c;
      s.c_y = x.y.c;
      s.cdot_x = x.x.cdot;
      s.cdot_y = x.y.cdot;
      s.xi_x = xi_x;
      s.xi_y = xi_y;
      s.p_x = applied.x();
      s.p_y = applied.y();
      s.p_ref_x = out.cop_reference.x();
      s.p_ref_y = out.cop_reference.y();
      const Eigen::Vector2d f = ForceAt(sc, t);
      s.force_x = f.x();
      s.force_y = f.y();
      s.step = step_index;
      s.support_right = right ? 1 : 0;
      s.t_e = t_e;
      s.support_x = stance.x();
      s.support_y = stance.y();
      s.next_x = out.next_footstep.x();
      s.next_y = out.next_footstep.y();
      s.s_x = out.step.s_x;
      s.s_y = out.step.s_y;
      s.T = out.step.T;
      s.sp_x = out.step.p_x;
      s.sp_y = out.step.p_y;
      s.swing_x = out.swing_foot_position.x();
      s.swing_y = out.swing_foot_position.y();
      s.swing_z = out.swing_foot_position.z();
      s.swing_vx = out.swing_foot_velocity.x();
      s.swing_vy = out.swing_foot_velocity.y();
      s.swing_vz = out.swing_foot_velocity.z();
      s.swing_phase = out.swing_phase;
      const Eigen::Vector3d sd = ReferenceStd(kmp_, out.swing_phase);
      s.swing_std_x = sd.x();
      s.swing_std_y = sd.y();
      s.swing_std_z = sd.z();
      s.d_x = d_x;
      s.d_w = d_w;
      s.limit_x_lo = lim_x.lo;
      s.limit_x_hi = lim_x.hi;
      s.limit_w_lo = lim_w.lo;
      s.limit_w_hi = lim_w.hi;
      r.samples.push_back(s);
    }
    r.end_time = t;
    if (!fall.empty()) {
      r.fell = true;
      r.fall_time = t;
      r.fall_reason = fall;
      break;
    }

    // exact propagation over [t, t + h): CoP held, force piecewise constant, split at push onsets and ends
    double cuts[2 + 16];
    int n_cuts = 0;
    cuts[n_cuts++] = t;
    for (const Push& p : sc.pushes) {
      for (double e : {p.onset, p.onset + p.duration}) {
        if (e > t && e < t + h && n_cuts < 17) cuts[n_cuts++] = e;
      }
    }
    cuts[n_cuts++] = t + h;
    std::sort(cuts, cuts + n_cuts);
    lip::LipSegment segs[17];
    int n_segs = 0;
    for (int i = 0; i + 1 < n_cuts; ++i) {
      const double a = cuts[i], b = cuts[i + 1];
      if (b <= a) continue;
      const Eigen::Vector2d f = ForceAt(sc, 0.5 * (a + b));
      segs[n_segs++] = lip::LipSegment{b - a, applied.x(), applied.y(), f.x(), f.y()};
    }
    x = lip::PropagatePiecewise(x, segs, n_segs, omega_, mass);
    prev = out;
    have_prev = true;
  }
  r.injected = injector.injected();
  return r;
}

std::string StepTable(const SimResult& r) {
  std::ostringstream os;
  char line[160];
  os << "step  support   s_x (m)   s_y (m)  |s_y| (m)   T (s)\n";
  for (const SimStep& s : r.steps) {
    std::snprintf(line, sizeof(line), "%4d  %-7s  %+8.4f  %+8.4f   %7.4f  %7.4f\n", s.index + 1,
                  s.right_support ? "right" : "left", s.s_x, s.s_y, std::abs(s.s_y), s.T);
    os << line;
  }
  return os.str();
}

std::string FaultNamesJson(std::uint32_t bits) {
  std::string s = "[";
  for (int i = 0; i < planner::kNumSensorFaults; ++i) {
    if (bits & (1u << i)) s += std::string(s.size() > 1 ? ", " : "") + "\"" + planner::SensorFaultName(1u << i) + "\"";
  }
  return s + "]";
}

std::string SummaryJson(const SimResult& r) {
  std::ostringstream os;
  os << "{\"scenario\": " << JsonQuote(r.scenario) << ", \"push_scale\": " << Num(r.push_scale)
     << ", \"recovered\": " << (r.recovered ? "true" : "false") << ", \"fall_time\": "
     << (r.fell ? Num(r.fall_time) : std::string("null")) << ", \"fall_reason\": "
     << (r.fell ? "\"" + r.fall_reason + "\"" : std::string("null"))
     << ", \"recovered_from_step\": " << (r.recovered_from_step >= 0 ? std::to_string(r.recovered_from_step + 1) : "null")
     << ", \"last_push_step\": " << (r.last_push_step >= 0 ? std::to_string(r.last_push_step + 1) : "null")
     << ", \"recovery_note\": " << JsonQuote(r.recovery_note) << ", \"max_footstep_error\": " << Num(r.max_footstep_error)
     << ", \"cop_clamped_ticks\": " << r.cop_clamped_ticks << ", \"rejected_ticks\": " << r.rejected_ticks
     << ", \"fault_ticks\": " << r.fault_ticks << ", \"degraded_ticks\": " << r.degraded_ticks
     << ", \"faults_seen\": " << FaultNamesJson(r.faults_seen) << ", \"end_time\": " << Num(r.end_time)
     << ", \"steps\": [";
  for (std::size_t i = 0; i < r.steps.size(); ++i) {
    const SimStep& s = r.steps[i];
    os << (i ? ", " : "") << "{\"index\": " << s.index + 1 << ", \"support\": \""
       << (s.right_support ? "right" : "left") << "\", \"s_x\": " << Num(s.s_x) << ", \"s_y\": " << Num(s.s_y)
       << ", \"T\": " << Num(s.T) << "}";
  }
  os << "]}";
  return os.str();
}

std::string SamplesCsv(const SimResult& r) {
  std::ostringstream os;
  os << "t,c_x,c_y,cdot_x,cdot_y,xi_x,xi_y,p_x,p_y,p_ref_x,p_ref_y,force_x,force_y,step,support_right,t_e,"
        "support_x,support_y,next_x,next_y,s_x,s_y,T,sp_x,sp_y,swing_x,swing_y,swing_z,swing_vx,swing_vy,swing_vz,"
        "swing_phase,swing_std_x,swing_std_y,swing_std_z,d_x,d_w,limit_x_lo,limit_x_hi,limit_w_lo,limit_w_hi\n";
  char line[1024];
  for (const SimSample& s : r.samples) {
    std::snprintf(line, sizeof(line),
                  "%.4f,%.7g,%.7g,%.7g,%.7g,%.7g,%.7g,%.7g,%.7g,%.7g,%.7g,%.6g,%.6g,%d,%d,%.4f,%.7g,%.7g,%.7g,%.7g,"
                  "%.7g,%.7g,%.7g,%.7g,%.7g,%.7g,%.7g,%.7g,%.7g,%.7g,%.7g,%.6g,%.6g,%.6g,%.6g,%.7g,%.7g,%.6g,%.6g,"
                  "%.6g,%.6g\n",
                  s.t, s.c_x, s.c_y, s.cdot_x, s.cdot_y, s.xi_x, s.xi_y, s.p_x, s.p_y, s.p_ref_x, s.p_ref_y,
                  s.force_x, s.force_y, s.step, s.support_right, s.t_e, s.support_x, s.support_y, s.next_x, s.next_y,
                  s.s_x, s.s_y, s.T, s.sp_x, s.sp_y, s.swing_x, s.swing_y, s.swing_z, s.swing_vx, s.swing_vy,
                  s.swing_vz, s.swing_phase, s.swing_std_x, s.swing_std_y, s.swing_std_z, s.d_x, s.d_w, s.limit_x_lo,
                  s.limit_x_hi, s.limit_w_lo, s.limit_w_hi);
    os << line;
  }
  return os.str();
}

std::string StepsCsv(const SimResult& r) {
  std::ostringstream os;
  os << "index,support,start,T,s_x,s_y,foot_x,foot_y,landing_x,landing_y,ref_landing_x,ref_landing_y,dcm_x,dcm_w\n";
  char line[512];
  for (const SimStep& s : r.steps) {
    std::snprintf(line, sizeof(line), "%d,%s,%.4f,%.4f,%.7g,%.7g,%.7g,%.7g,%.7g,%.7g,%.7g,%.7g,%.7g,%.7g\n",
                  s.index + 1, s.right_support ? "right" : "left", s.start, s.T, s.s_x, s.s_y, s.foot_x, s.foot_y,
                  s.landing_x, s.landing_y, s.ref_landing_x, s.ref_landing_y, s.dcm_x, s.dcm_w);
    os << line;
  }
  return os.str();
}

std::vector<SimSwing> Swings(const SimResult& r) {
  std::vector<SimSwing> swings;
  const std::vector<SimSample>& x = r.samples;
  std::size_t i = 0;
  while (i < x.size()) {
    // a swing: consecutive ticks of one step with the phase strictly inside (0, 1), framed by the tick before
    // (at rest) and the tick after (landed)
    if (!(x[i].swing_phase > 0.0 && x[i].swing_phase < 1.0)) {
      ++i;
      continue;
    }
    std::size_t j = i;
    while (j + 1 < x.size() && x[j + 1].step == x[i].step && x[j + 1].swing_phase > 0.0 && x[j + 1].swing_phase < 1.0) ++j;
    // landed: the next tick of the step has phase 1, or the step switched on the touchdown tick
    const bool complete = i > 0 && j + 1 < x.size() && (x[j + 1].step != x[i].step || x[j + 1].swing_phase >= 1.0);
    if (complete && j - i + 3 >= 5) {
      std::vector<double> t;
      std::vector<Eigen::Vector3d> p, v;
      for (std::size_t k = i - 1; k <= j + 1; ++k) {
        t.push_back(x[k].t);
        p.emplace_back(x[k].swing_x, x[k].swing_y, x[k].swing_z);
        v.emplace_back(x[k].swing_vx, x[k].swing_vy, x[k].swing_vz);
      }
      swings.push_back({x[i].step, x[i - 1].t, x[j + 1].t, AnalyzeSwing(t, p, v)});
    }
    i = j + 1;
  }
  return swings;
}

std::string SwingsCsv(const std::vector<SimSwing>& swings) {
  std::ostringstream os;
  os << "step,lift_off,touchdown,duration,height_maxima,raw_height_maxima,apex,apex_fraction,window_clearance,"
        "lowest_before_touchdown,"
        "acc_x,acc_y,acc_z,jerk_x,jerk_y,jerk_z\n";
  char line[512];
  for (const SimSwing& w : swings) {
    const SwingQuality& q = w.quality;
    std::snprintf(line, sizeof(line), "%d,%.4f,%.4f,%.4f,%d,%d,%.9g,%.4f,%.9g,%.9g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g\n",
                  w.step + 1, w.lift_off, w.touchdown, q.duration, q.height_maxima, q.raw_height_maxima, q.apex,
                  q.apex_fraction,
                  q.window_clearance, q.lowest_before_touchdown, q.peak_acceleration.x(), q.peak_acceleration.y(),
                  q.peak_acceleration.z(), q.peak_jerk.x(), q.peak_jerk.y(), q.peak_jerk.z());
    os << line;
  }
  return os.str();
}

std::string SwingsJson(const std::vector<SimSwing>& swings) {
  int max_maxima = 0, min_maxima = swings.empty() ? 0 : 1 << 30, max_raw = 0;
  double clearance = swings.empty() ? 0.0 : 1e300, lowest = swings.empty() ? 0.0 : 1e300;
  Eigen::Vector3d acc = Eigen::Vector3d::Zero(), jerk = Eigen::Vector3d::Zero();
  for (const SimSwing& w : swings) {
    max_maxima = std::max(max_maxima, w.quality.height_maxima);
    max_raw = std::max(max_raw, w.quality.raw_height_maxima);
    min_maxima = std::min(min_maxima, w.quality.height_maxima);
    clearance = std::min(clearance, w.quality.window_clearance);
    lowest = std::min(lowest, w.quality.lowest_before_touchdown);
    acc = acc.cwiseMax(w.quality.peak_acceleration);
    jerk = jerk.cwiseMax(w.quality.peak_jerk);
  }
  std::ostringstream os;
  os.precision(9);
  os << "{\"swings\": " << swings.size() << ", \"max_height_maxima\": " << max_maxima
     << ", \"min_height_maxima\": " << min_maxima << ", \"max_raw_height_maxima\": " << max_raw
     << ", \"min_window_clearance\": " << clearance
     << ", \"min_lowest_before_touchdown\": " << lowest << ", \"max_peak_acceleration\": [" << acc.x() << ", "
     << acc.y() << ", " << acc.z() << "], \"max_peak_jerk\": [" << jerk.x() << ", " << jerk.y() << ", " << jerk.z()
     << "], \"per_swing\": [";
  for (std::size_t i = 0; i < swings.size(); ++i) {
    os << (i ? ", " : "") << "{\"step\": " << swings[i].step + 1 << ", \"lift_off\": " << swings[i].lift_off
       << ", \"touchdown\": " << swings[i].touchdown << ", \"quality\": " << SwingQualityJson(swings[i].quality) << "}";
  }
  os << "]}";
  return os.str();
}

}  // namespace gaitsynth::sim
