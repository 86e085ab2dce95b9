// MuJoCo simulation of COMAN+ around the whole-body controller.
#include "gaitsynth/sim/wholebody_sim.h"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "gaitsynth/core/error.h"
#include "gaitsynth/sim/recovery.h"

namespace gaitsynth::sim {
namespace {

using wholebody::Index;
using wholebody::kNumLegs;
using wholebody::Side;

std::string Num(double v) {
  char b[40];
  std::snprintf(b, sizeof(b), "%.10g", v);
  return b;
}

const char* WarningName(int i) {
  switch (i) {
    case mjWARN_INERTIA: return "inertia";
    case mjWARN_CONTACTFULL: return "contact_full";
    case mjWARN_CNSTRFULL: return "constraint_full";
    case mjWARN_VGEOMFULL: return "vgeom_full";
    case mjWARN_BADQPOS: return "bad_qpos";
    case mjWARN_BADQVEL: return "bad_qvel";
    case mjWARN_BADQACC: return "bad_qacc";
    case mjWARN_BADCTRL: return "bad_ctrl";
    default: return "other";
  }
}

// Net push at time t (N): the scenario's pushes active on [onset, onset + duration), the step times rounded.
Eigen::Vector2d PushAt(const Scenario& s, double t) {
  Eigen::Vector2d f = Eigen::Vector2d::Zero();
  constexpr double kEps = 1e-9;  // physics step times are k h, the push edges multiples of it
  for (const Push& p : s.pushes) {
    if (t >= p.onset - kEps && t < p.onset + p.duration - kEps) f += Eigen::Vector2d(p.force_x, p.force_y);
  }
  return f;
}

double Rms(double sum_sq, int n) { return n > 0 ? std::sqrt(sum_sq / n) : 0.0; }

// The whole-body recovery rules: a fall or an instability leaves no verdict; with pushes footholds only, the
// touchdown DCM of the multibody is not compared (simulator.h's rule without its DCM part).
const RecoveryRules<WholeBodySimResult> kRecoveryRules{
    [](const WholeBodySimResult& r) { return r.fell || r.unstable; },
    [](const WholeBodySimResult& r) { return r.message; },
    [](const WholeBodySimResult& r) {
      return "the un-pushed run of the same scenario failed (" + r.message + "): no reference";
    },
    "the un-pushed run's footholds",
    [](const RecoveryCriteria&, const WholeBodyStep&, const WholeBodyStep&) { return true; }};

}  // namespace

void ReadSensors(const wholebody::RobotModel& rm, const mjData_* d, double t,
                 wholebody::SensorReadings* readings) noexcept {
  const mjtNum* s = d->sensordata;
  const int nu = rm.nu();
  readings->t = t;
  for (int k = 0; k < 4; ++k) readings->imu_quaternion[k] = s[rm.imu_quat_adr() + k];
  for (int k = 0; k < 3; ++k) {
    readings->imu_gyro[k] = s[rm.imu_gyro_adr() + k];
    readings->imu_acc[k] = s[rm.imu_acc_adr() + k];
  }
  for (int u = 0; u < nu; ++u) {
    readings->joint_position[u] = s[rm.joints()[u].pos_sensor_adr];
    readings->joint_velocity[u] = s[rm.joints()[u].vel_sensor_adr];
  }
  for (int f = 0; f < kNumLegs; ++f) {
    for (int k = 0; k < 3; ++k) {
      readings->ankle_wrench[f].force[k] = s[rm.force_adr(static_cast<Side>(f)) + k];
      readings->ankle_wrench[f].torque[k] = s[rm.torque_adr(static_cast<Side>(f)) + k];
    }
  }
}

bool WholeBodySimOptions::Validate(std::string* error) const {
  auto bad = [&](const char* field, double v, const char* rule) {
    if (error) *error = std::string("wholebody_sim.") + field + " = " + Num(v) + " violates " + rule;
    return false;
  };
  if (!(physics_step > 0.0 && physics_step <= 0.005)) return bad("physics_step", physics_step, "in (0, 0.005]");
  const double ratio = control_period / physics_step;
  if (!(control_period > 0.0) || std::abs(ratio - std::round(ratio)) > 1e-9 || std::round(ratio) < 1) {
    return bad("control_period", control_period, "a positive multiple of physics_step");
  }
  if (!(settle_duration >= 0.0)) return bad("settle_duration", settle_duration, ">= 0");
  if (!(duration < 0.0 || (duration > 0.0 && duration <= 3600.0))) {
    return bad("duration", duration, "< 0 (the scenario's) or in (0, 3600] s");
  }
  if (!(fall_pelvis_height > 0.0)) return bad("fall_pelvis_height", fall_pelvis_height, "> 0");
  if (!(fall_tilt_deg > 0.0 && fall_tilt_deg < 90.0)) return bad("fall_tilt_deg", fall_tilt_deg, "in (0, 90)");
  if (!noise.Validate(error)) return false;
  if (compliance.enabled && !compliance.Validate(physics_step, error)) return false;
  return controller.Validate(error);
}

// The physics side: its own model (a copy with the simulation's step) and data.
struct WholeBodySimulator::Physics {
  std::unique_ptr<wholebody::RobotModel> robot;  // names and sensor addresses, checked
  mjModel* m = nullptr;
  mjData* d = nullptr;
  int floor_geom = -1;
  std::array<int, kNumLegs> sole_geom{};
  std::unique_ptr<SensorNoise> noise;
  std::unique_ptr<SeriesElasticJoints> sea;  // null without compliance
  Eigen::VectorXd tau_command, q_link, qdot_link, tau_link;  // actuator order
  ~Physics() {
    if (d != nullptr) mj_deleteData(d);
    if (m != nullptr) mj_deleteModel(m);
  }
};

WholeBodySimulator::WholeBodySimulator(const planner::PlannerOptions& options, const Kmp& kmp,
                                       const WholeBodySimOptions& sim)
    : options_(options), sim_(sim), recovery_(kRecoveryRules) {
  std::string error;
  if (!sim_.Validate(&error)) throw Error(error);
  // the oracle-state option reaches the controller's estimator (EstimatorOptions::oracle)
  if (sim_.oracle_state) sim_.controller.estimator.oracle = true;
  controller_ = std::make_unique<wholebody::WholeBodyController>(sim_.model_path, options_, kmp, sim_.controller,
                                                                 sim_.swing_safety, sim_.planner_faults);
  physics_ = std::make_unique<Physics>();
  physics_->robot = std::make_unique<wholebody::RobotModel>(sim_.model_path);
  physics_->m = mj_copyModel(nullptr, physics_->robot->model());
  if (physics_->m == nullptr) throw Error(sim_.model_path + ": mj_copyModel failed");
  physics_->m->opt.timestep = sim_.physics_step;
  physics_->d = mj_makeData(physics_->m);
  if (physics_->d == nullptr) throw Error(sim_.model_path + ": mj_makeData failed");
  physics_->floor_geom = mj_name2id(physics_->m, mjOBJ_GEOM, "floor");
  for (int s = 0; s < kNumLegs; ++s) {
    physics_->sole_geom[s] = mj_name2id(physics_->m, mjOBJ_GEOM, physics_->robot->names().sole_geom[s].c_str());
  }
  physics_->noise = std::make_unique<SensorNoise>(sim_.noise);
  const int nu = physics_->robot->nu();
  physics_->tau_command.setZero(nu);
  physics_->q_link.setZero(nu);
  physics_->qdot_link.setZero(nu);
  physics_->tau_link.setZero(nu);
  if (sim_.compliance.enabled) {
    Eigen::VectorXd inertia(nu), effort(nu);
    std::vector<bool> elastic(nu);
    for (int u = 0; u < nu; ++u) {
      const wholebody::ActuatedJoint& j = physics_->robot->joints()[u];
      inertia[u] = j.armature;
      effort[u] = j.effort;
      const bool leg = j.name.find("Hip") != std::string::npos || j.name.find("Knee") != std::string::npos ||
                       j.name.find("Ankle") != std::string::npos;
      elastic[u] = leg || !sim_.compliance.legs_only;
    }
    physics_->sea = std::make_unique<SeriesElasticJoints>(sim_.compliance, inertia, effort, elastic);
  }
}

WholeBodySimulator::~WholeBodySimulator() = default;

WholeBodySimResult WholeBodySimulator::RunOnce(const Scenario& scenario_in, double push_scale, bool record) {
  const Scenario sc = ScalePushes(scenario_in, push_scale);
  const wholebody::RobotModel& rm = *physics_->robot;
  mjModel* m = physics_->m;
  mjData* d = physics_->d;
  wholebody::WholeBodyController& ctl = *controller_;
  const int nu = rm.nu();
  const int base = rm.base_body();
  const double h = sim_.physics_step;
  const int decimation = static_cast<int>(std::lround(sim_.control_period / h));
  const double walk = sim_.duration >= 0.0 ? sim_.duration : sc.duration;
  // step k at t = (k - k0) h: t = 0 (the planner's start) and the push edges fall on whole steps
  const long k0 = std::lround((sim_.settle_duration + ctl.options().start.initiation_duration) / h);
  const double t0 = -k0 * h;
  const long n_steps = k0 + static_cast<long>(std::floor(walk / h + 1e-9));

  WholeBodySimResult r;
  r.scenario = sc.name;
  r.push_scale = push_scale;
  for (const wholebody::ActuatedJoint& j : rm.joints()) r.joint_names.push_back(j.name);
  r.push_impulse_x.assign(sc.pushes.size(), 0.0);
  r.push_impulse_y.assign(sc.pushes.size(), 0.0);

  // the stand, at rest
  mj_resetData(m, d);
  const Eigen::VectorXd q0 = ctl.InitialConfiguration();
  for (int i = 0; i < m->nq; ++i) d->qpos[i] = q0[i];
  mj_forward(m, d);
  for (int i = 0; i < mjNWARNING; ++i) d->warning[i].number = 0;
  SensorNoise& noise = *physics_->noise;
  noise.Reset();
  SeriesElasticJoints* sea = physics_->sea.get();
  const auto& joints = rm.joints();
  auto link_state = [&]() {
    for (int u = 0; u < nu; ++u) {
      physics_->q_link[u] = d->qpos[joints[u].qpos_adr];
      physics_->qdot_link[u] = d->qvel[joints[u].dof_adr];
    }
  };
  physics_->tau_command.setZero();
  if (sea != nullptr) {
    link_state();
    sea->Reset(physics_->q_link);
  }

  wholebody::SensorReadings readings;
  readings.Resize(nu);
  wholebody::JointCommand command;
  command.Resize(nu);
  wholebody::OracleState oracle;
  auto read_sensors = [&](double t) {
    ReadSensors(rm, d, t, &readings);
    noise.Apply(sim_.control_period, &readings);
  };
  // true CoP of the contact forces and whether every contact is sole-floor
  auto true_cop = [&](Eigen::Vector2d* cop, double* normal) {
    double n_sum = 0.0;
    Eigen::Vector2d p = Eigen::Vector2d::Zero();
    bool only_soles = true;
    for (int i = 0; i < d->ncon; ++i) {
      const mjContact& c = d->contact[i];
      const bool floor = c.geom1 == physics_->floor_geom || c.geom2 == physics_->floor_geom;
      const int other = c.geom1 == physics_->floor_geom ? c.geom2 : c.geom1;
      if (!floor || (other != physics_->sole_geom[0] && other != physics_->sole_geom[1])) only_soles = false;
      mjtNum f[6];
      mj_contactForce(m, d, i, f);
      const double fn = std::abs(f[0]);
      p += fn * Eigen::Vector2d(c.pos[0], c.pos[1]);
      n_sum += fn;
    }
    *normal = n_sum;
    if (n_sum > 1e-6) *cop = p / n_sum;
    return only_soles;
  };

  // bookkeeping of steps
  const auto sole = [&](int s) {
    const mjtNum* p = d->site_xpos + 3 * rm.sole_site(static_cast<Side>(s));
    return Eigen::Vector2d(p[0], p[1]);
  };
  const bool right_first = options_.gait.first_support_leg == planner::SupportLeg::kRight;
  int support = right_first ? Index(Side::kRight) : Index(Side::kLeft);
  Eigen::Vector2d stance = ctl.InitialSoles()[support].head<2>();
  double step_start = 0.0;
  int step_index = 0;
  planner::PlannerOutput prev;
  bool have_prev = false;
  const double last_push_end = sc.LastPushEnd();

  std::vector<float> tick_us;
  tick_us.reserve(static_cast<std::size_t>(n_steps / decimation + 2));
  if (record) r.samples.reserve(static_cast<std::size_t>(n_steps / decimation + 2));
  double e_c2 = 0, e_v2 = 0, e_p2 = 0, e_tr2 = 0, e_sw2 = 0;
  int n_e = 0, n_p = 0, n_sw = 0;
  // contact forces of the last mj_step2 (the state the F/T readings come from)
  Eigen::Vector2d cop_true = Eigen::Vector2d::Zero();
  double normal = 0.0;
  bool only_soles = true_cop(&cop_true, &normal);
  bool controller_started = false;
  const auto wall0 = std::chrono::steady_clock::now();

  for (long k = 0; k < n_steps; ++k) {
    const double t = static_cast<double>(k - k0) * h;
    mj_step1(m, d);
    const bool control_tick = (k % decimation) == 0;
    if (control_tick) {
      read_sensors(t);
      // ground truth of the current state: CoM, its velocity and the centroidal angular momentum
      mj_subtreeVel(m, d);
      oracle.com_position = Eigen::Vector3d(d->subtree_com + 3 * base);
      oracle.com_velocity = Eigen::Vector3d(d->subtree_linvel + 3 * base);
      oracle.cop = cop_true;
      if (!controller_started) {
        ctl.Reset(readings);
        controller_started = true;
      }
      const auto a = std::chrono::steady_clock::now();
      ctl.Tick(readings, sim_.oracle_state ? &oracle : nullptr, &command);
      const auto b = std::chrono::steady_clock::now();
      tick_us.push_back(static_cast<float>(std::chrono::duration<double, std::micro>(b - a).count()));
      // the torques go to the motors: directly, or as the series-elastic drives' set-points
      for (int u = 0; u < nu; ++u) {
        physics_->tau_command[u] = command.torque[u];
        d->ctrl[u] = sea != nullptr ? 0.0 : command.torque[u];
      }
      const wholebody::ControllerStatus& st = ctl.status();
      for (int u = 0; u < nu; ++u) {
        const double ratio = std::abs(command.torque[u]) / rm.joints()[u].effort;
        if (ratio > r.max_torque_ratio) {
          r.max_torque_ratio = ratio;
          r.max_torque_joint = rm.joints()[u].name;
        }
      }
      if (st.torque_saturated > 0) ++r.saturated_ticks;
      if (st.ankle_clamped > 0) ++r.ankle_clamped_ticks;

      // steps: the swing foot lands where it is at the switch
      const bool walking = st.phase == wholebody::ControllerPhase::kWalk;
      const planner::PlannerOutput& po = st.planner;
      if (walking && po.step_switched && have_prev) {
        const int new_support = po.support_leg == planner::SupportLeg::kRight ? Index(Side::kRight)
                                                                              : Index(Side::kLeft);
        const Eigen::Vector2d landing = sole(new_support);
        WholeBodyStep s;
        s.index = step_index;
        s.right_support = support == Index(Side::kRight);
        s.start = step_start;
        s.T = t - step_start;
        s.s_x = landing.x() - stance.x();
        s.s_y = landing.y() - stance.y();
        s.foot_x = stance.x();
        s.foot_y = stance.y();
        s.landing_x = landing.x();
        s.landing_y = landing.y();
        s.planned_x = prev.next_footstep.x();
        s.planned_y = prev.next_footstep.y();
        s.ref_landing_x = prev.next_footstep_reference.x();
        s.ref_landing_y = prev.next_footstep_reference.y();
        s.planner_s_x = prev.step.s_x;
        s.planner_s_y = prev.step.s_y;
        s.planner_T = prev.step.T;
        r.steps.push_back(s);
        stance = landing;
        support = new_support;
        step_start = t;
        ++step_index;
      }
      if (walking) {
        prev = po;
        have_prev = true;
      }
      if (r.last_push_step < 0 && !sc.pushes.empty() && t >= last_push_end) r.last_push_step = step_index;

      // estimator and tracking errors over the walk
      const Eigen::Vector3d& c = oracle.com_position;
      const Eigen::Vector3d& cdot = oracle.com_velocity;
      const int swing_side = 1 - support;
      const Eigen::Vector3d sw(d->site_xpos + 3 * rm.sole_site(static_cast<Side>(swing_side)));
      const bool swinging = walking && po.swing_state == planner::SwingState::kSwinging;
      if (walking) {
        const double ec = (st.estimate.com_position - c).head<2>().norm();
        const double ev = (st.estimate.com_velocity - cdot).head<2>().norm();
        const double et = (c.head<2>() - st.reference.com_position).norm();
        const double ecmd = (c - st.stabilizer.com_position).head<2>().norm();
        r.max_com_position_error = std::max(r.max_com_position_error, ec);
        r.max_com_velocity_error = std::max(r.max_com_velocity_error, ev);
        r.max_com_tracking_error = std::max(r.max_com_tracking_error, et);
        r.max_com_command_error = std::max(r.max_com_command_error, ecmd);
        e_c2 += ec * ec;
        e_v2 += ev * ev;
        e_tr2 += et * et;
        ++n_e;
        if (normal > 50.0 && st.estimate.cop_valid) {
          const double ep = (st.estimate.cop - cop_true).norm();
          r.max_cop_error = std::max(r.max_cop_error, ep);
          e_p2 += ep * ep;
          ++n_p;
        }
        if (swinging) {
          const double es = (sw - po.swing_foot_position).norm();
          r.max_swing_error = std::max(r.max_swing_error, es);
          e_sw2 += es * es;
          ++n_sw;
        }
      }

      // fall
      const Eigen::Map<const Eigen::Matrix<mjtNum, 3, 3, Eigen::RowMajor>> R(d->xmat + 9 * base);
      const double tilt = std::acos(std::clamp(R(2, 2), -1.0, 1.0)) * 180.0 / M_PI;
      const double pelvis_z = d->xpos[3 * base + 2];
      std::string fall;
      if (pelvis_z < sim_.fall_pelvis_height) {
        fall = "pelvis_height";
      } else if (tilt > sim_.fall_tilt_deg) {
        fall = "tilt";
      } else if (!only_soles) {
        fall = "contact";
      }

      if (record) {
        WholeBodySample s;
        s.t = t;
        s.phase = static_cast<int>(st.phase);
        s.step = step_index;
        s.support_right = support == Index(Side::kRight) ? 1 : 0;
        s.c_x = c.x();
        s.c_y = c.y();
        s.c_z = c.z();
        s.cdot_x = cdot.x();
        s.cdot_y = cdot.y();
        s.ce_x = st.estimate.com_position.x();
        s.ce_y = st.estimate.com_position.y();
        s.ce_z = st.estimate.com_position.z();
        s.cedot_x = st.estimate.com_velocity.x();
        s.cedot_y = st.estimate.com_velocity.y();
        s.c_ref_x = st.reference.com_position.x();
        s.c_ref_y = st.reference.com_position.y();
        s.cdot_ref_x = st.reference.com_velocity.x();
        s.cdot_ref_y = st.reference.com_velocity.y();
        s.c_cmd_x = st.stabilizer.com_position.x();
        s.c_cmd_y = st.stabilizer.com_position.y();
        s.p_x = cop_true.x();
        s.p_y = cop_true.y();
        s.pm_x = st.estimate.cop.x();
        s.pm_y = st.estimate.cop.y();
        s.p_ref_x = st.reference.cop.x();
        s.p_ref_y = st.reference.cop.y();
        s.p_d_x = st.stabilizer.cop.x();
        s.p_d_y = st.stabilizer.cop.y();
        if (walking) {
          s.support_x = po.support_foot.x();
          s.support_y = po.support_foot.y();
          s.next_x = po.next_footstep.x();
          s.next_y = po.next_footstep.y();
          s.s_x = po.step.s_x;
          s.s_y = po.step.s_y;
          s.T = po.step.T;
          s.swing_ref_x = po.swing_foot_position.x();
          s.swing_ref_y = po.swing_foot_position.y();
          s.swing_ref_z = po.swing_foot_position.z();
          s.a_push_x = po.push_acceleration.x();
          s.a_push_y = po.push_acceleration.y();
        }
        s.swing_x = sw.x();
        s.swing_y = sw.y();
        s.swing_z = sw.z();
        s.swinging = swinging ? 1 : 0;
        s.trunk = st.trunk_angle;
        s.L_x = d->subtree_angmom[3 * base];
        s.L_y = d->subtree_angmom[3 * base + 1];
        s.pelvis_z = pelvis_z;
        s.tilt_deg = tilt;
        const Eigen::Vector2d f = PushAt(sc, t);
        s.force_x = f.x();
        s.force_y = f.y();
        s.max_torque_ratio = st.max_torque_ratio;
        s.ankle_clamped = st.ankle_clamped;
        s.torque.assign(command.torque.data(), command.torque.data() + nu);
        s.q.assign(readings.joint_position.data(), readings.joint_position.data() + nu);
        s.q_ref.assign(command.position_reference.data(), command.position_reference.data() + nu);
        s.qpos.assign(d->qpos, d->qpos + m->nq);  // the whole configuration (pictures, video)
        r.samples.push_back(std::move(s));
      }
      r.end_time = t;
      if (!fall.empty()) {
        r.fell = true;
        r.fall_time = t;
        r.fall_reason = fall;
        r.message = "fell (" + fall + ") at t = " + Num(t) + " s: pelvis height " + Num(pelvis_z) + " m, tilt " +
                    Num(tilt) + " deg";
        break;
      }
    }

    // push on the pelvis over [onset, onset + duration)
    const Eigen::Vector2d f = PushAt(sc, t);
    mjtNum* xf = d->xfrc_applied + 6 * base;
    xf[0] = f.x();
    xf[1] = f.y();
    r.applied_impulse_x += f.x() * h;
    r.applied_impulse_y += f.y() * h;
    for (std::size_t i = 0; i < sc.pushes.size(); ++i) {
      const Push& p = sc.pushes[i];
      if (t >= p.onset - 1e-9 && t < p.onset + p.duration - 1e-9) {
        r.push_impulse_x[i] += p.force_x * h;
        r.push_impulse_y[i] += p.force_y * h;
      }
    }
    // series-elastic joints: the motor side stepped on the link state of this step, the spring torque on the link
    if (sea != nullptr) {
      link_state();
      sea->Step(h, physics_->tau_command, physics_->q_link, physics_->qdot_link, &physics_->tau_link);
      for (int u = 0; u < nu; ++u) d->qfrc_applied[joints[u].dof_adr] = physics_->tau_link[u];
    }
    mj_step2(m, d);
    only_soles = true_cop(&cop_true, &normal) && only_soles;

    // instability: MuJoCo warnings or a non-finite state
    int warn = 0;
    for (int i = 0; i < mjNWARNING; ++i) {
      if (d->warning[i].number > 0) {
        warn += d->warning[i].number;
        if (r.warning_names.find(WarningName(i)) == std::string::npos) {
          r.warning_names += (r.warning_names.empty() ? "" : ",") + std::string(WarningName(i));
        }
        d->warning[i].number = 0;
      }
    }
    bool finite = true;
    for (int i = 0; i < m->nq && finite; ++i) finite = std::isfinite(d->qpos[i]);
    for (int i = 0; i < m->nv && finite; ++i) finite = std::isfinite(d->qvel[i]);
    r.warnings += warn;
    if (warn > 0 || !finite) {
      r.unstable = true;
      r.end_time = t;
      r.message = "unstable at t = " + Num(t) + " s: " + (finite ? "MuJoCo warning " + r.warning_names
                                                                   : std::string("non-finite state"));
      break;
    }
  }
  const auto wall1 = std::chrono::steady_clock::now();
  r.wall_time = std::chrono::duration<double>(wall1 - wall0).count();
  r.real_time_factor = r.wall_time > 0.0 ? (r.end_time - t0) / r.wall_time : 0.0;
  r.ticks = static_cast<int>(tick_us.size());
  if (!tick_us.empty()) {
    std::vector<float> sorted = tick_us;
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    r.tick_median_us = sorted[sorted.size() / 2];
    r.tick_max_us = *std::max_element(tick_us.begin(), tick_us.end());
  }
  r.noise = noise.counts();
  if (sea != nullptr) {
    r.max_spring_deflection = sea->max_deflection();
    r.motor_saturated_steps = sea->saturated_steps();
  }
  r.rms_com_position_error = Rms(e_c2, n_e);
  r.rms_com_velocity_error = Rms(e_v2, n_e);
  r.rms_com_tracking_error = Rms(e_tr2, n_e);
  r.rms_cop_error = Rms(e_p2, n_p);
  r.rms_swing_error = Rms(e_sw2, n_sw);
  return r;
}

WholeBodySimResult WholeBodySimulator::Run(const Scenario& scenario, double push_scale) {
  return recovery_.Run(*this, scenario, push_scale, sim_.record);
}

double WholeBodySimulator::MaxPushScale(const Scenario& scenario, double tolerance, double max_scale) {
  return recovery_.MaxPushScale(*this, scenario, tolerance, max_scale);
}

std::string WholeBodyStepTable(const WholeBodySimResult& r) {
  std::ostringstream o;
  char b[200];
  o << "step  support   s_x (m)   s_y (m)  |s_y| (m)   T (s)   landing error vs plan (m)\n";
  for (const WholeBodyStep& s : r.steps) {
    std::snprintf(b, sizeof(b), "%4d  %-7s  %+8.4f  %+8.4f  %8.4f  %7.4f   %+7.4f %+7.4f\n", s.index + 1,
                  s.right_support ? "right" : "left", s.s_x, s.s_y, std::abs(s.s_y), s.T, s.landing_x - s.planned_x,
                  s.landing_y - s.planned_y);
    o << b;
  }
  return o.str();
}

std::string WholeBodySummaryJson(const WholeBodySimResult& r) {
  std::ostringstream o;
  o << "{\"scenario\": \"" << r.scenario << "\", \"push_scale\": " << Num(r.push_scale)
    << ", \"fell\": " << (r.fell ? "true" : "false") << ", \"fall_time\": ";
  if (r.fell) o << Num(r.fall_time); else o << "null";
  o << ", \"fall_reason\": \"" << r.fall_reason << "\", \"unstable\": " << (r.unstable ? "true" : "false")
    << ", \"message\": \"" << r.message << "\", \"recovered\": " << (r.recovered ? "true" : "false")
    << ", \"recovery_note\": \"" << r.recovery_note << "\", \"max_footstep_error\": " << Num(r.max_footstep_error)
    << ", \"applied_impulse\": [" << Num(r.applied_impulse_x) << ", " << Num(r.applied_impulse_y) << "]"
    << ", \"push_impulses\": [";
  for (std::size_t i = 0; i < r.push_impulse_x.size(); ++i) {
    o << (i ? ", " : "") << "[" << Num(r.push_impulse_x[i]) << ", " << Num(r.push_impulse_y[i]) << "]";
  }
  o << "]"
    << ", \"estimator\": {\"max_com_position_error\": " << Num(r.max_com_position_error)
    << ", \"rms_com_position_error\": " << Num(r.rms_com_position_error)
    << ", \"max_com_velocity_error\": " << Num(r.max_com_velocity_error)
    << ", \"rms_com_velocity_error\": " << Num(r.rms_com_velocity_error)
    << ", \"max_cop_error\": " << Num(r.max_cop_error) << ", \"rms_cop_error\": " << Num(r.rms_cop_error) << "}"
    << ", \"tracking\": {\"max_com\": " << Num(r.max_com_tracking_error) << ", \"rms_com\": "
    << Num(r.rms_com_tracking_error) << ", \"max_com_command\": " << Num(r.max_com_command_error)
    << ", \"max_swing\": " << Num(r.max_swing_error) << ", \"rms_swing\": " << Num(r.rms_swing_error) << "}"
    << ", \"max_torque_ratio\": " << Num(r.max_torque_ratio) << ", \"max_torque_joint\": \"" << r.max_torque_joint
    << "\", \"saturated_ticks\": " << r.saturated_ticks << ", \"ankle_clamped_ticks\": " << r.ankle_clamped_ticks
    << ", \"noise_ticks\": " << r.noise.ticks << ", \"ft_dropouts\": " << r.noise.ft_dropouts
    << ", \"ft_dropout_ticks\": " << r.noise.ft_dropout_ticks
    << ", \"max_spring_deflection\": " << Num(r.max_spring_deflection)
    << ", \"motor_saturated_steps\": " << r.motor_saturated_steps
    << ", \"warnings\": " << r.warnings << ", \"wall_time\": " << Num(r.wall_time)
    << ", \"real_time_factor\": " << Num(r.real_time_factor) << ", \"tick_median_us\": " << Num(r.tick_median_us)
    << ", \"tick_max_us\": " << Num(r.tick_max_us) << ", \"steps\": [";
  for (std::size_t i = 0; i < r.steps.size(); ++i) {
    const WholeBodyStep& s = r.steps[i];
    o << (i ? ", " : "") << "{\"index\": " << s.index + 1 << ", \"support\": \""
      << (s.right_support ? "right" : "left") << "\", \"s_x\": " << Num(s.s_x) << ", \"s_y\": " << Num(s.s_y)
      << ", \"T\": " << Num(s.T) << ", \"landing\": [" << Num(s.landing_x) << ", " << Num(s.landing_y) << "]}";
  }
  o << "]}";
  return o.str();
}

std::string WholeBodySamplesCsv(const WholeBodySimResult& r) {
  std::ostringstream o;
  o << "t,phase,step,support_right,c_x,c_y,c_z,cdot_x,cdot_y,ce_x,ce_y,ce_z,cedot_x,cedot_y,c_ref_x,c_ref_y,"
       "cdot_ref_x,cdot_ref_y,c_cmd_x,c_cmd_y,p_x,p_y,pm_x,pm_y,p_ref_x,p_ref_y,p_d_x,p_d_y,support_x,support_y,"
       "next_x,next_y,s_x,s_y,T,swing_ref_x,swing_ref_y,swing_ref_z,swing_x,swing_y,swing_z,swinging,trunk,L_x,L_y,pelvis_z,"
       "tilt_deg,force_x,force_y,a_push_x,a_push_y,max_torque_ratio,ankle_clamped";
  const std::size_t nu = r.samples.empty() ? 0 : r.samples.front().torque.size();
  // per joint, named by the joint (actuator order) when the run knows the names
  auto name = [&](std::size_t u) {
    return u < r.joint_names.size() ? r.joint_names[u] : std::to_string(u);
  };
  for (std::size_t u = 0; u < nu; ++u) o << ",tau_" << name(u);
  for (std::size_t u = 0; u < nu; ++u) o << ",q_" << name(u);
  for (std::size_t u = 0; u < nu; ++u) o << ",qref_" << name(u);
  o << "\n";
  char b[64];
  auto put = [&](double v) {
    std::snprintf(b, sizeof(b), ",%.6g", v);
    o << b;
  };
  for (const WholeBodySample& s : r.samples) {
    std::snprintf(b, sizeof(b), "%.4f", s.t);
    o << b << "," << s.phase << "," << s.step << "," << s.support_right;
    for (double v : {s.c_x, s.c_y, s.c_z, s.cdot_x, s.cdot_y, s.ce_x, s.ce_y, s.ce_z, s.cedot_x, s.cedot_y,
                     s.c_ref_x, s.c_ref_y, s.cdot_ref_x, s.cdot_ref_y, s.c_cmd_x, s.c_cmd_y, s.p_x, s.p_y, s.pm_x,
                     s.pm_y, s.p_ref_x, s.p_ref_y, s.p_d_x, s.p_d_y, s.support_x, s.support_y, s.next_x, s.next_y,
                     s.s_x, s.s_y, s.T, s.swing_ref_x, s.swing_ref_y, s.swing_ref_z, s.swing_x, s.swing_y,
                     s.swing_z}) {
      put(v);
    }
    o << "," << s.swinging;
    for (double v : {s.trunk, s.L_x, s.L_y, s.pelvis_z, s.tilt_deg, s.force_x, s.force_y, s.a_push_x, s.a_push_y,
                     s.max_torque_ratio}) {
      put(v);
    }
    o << "," << s.ankle_clamped;
    for (double v : s.torque) put(v);
    for (double v : s.q) put(v);
    for (double v : s.q_ref) put(v);
    o << "\n";
  }
  return o.str();
}

std::string WholeBodyStepsCsv(const WholeBodySimResult& r) {
  std::ostringstream o;
  o << "step,support,start,T,s_x,s_y,foot_x,foot_y,landing_x,landing_y,planned_x,planned_y,ref_landing_x,"
       "ref_landing_y,planner_s_x,planner_s_y,planner_T\n";
  for (const WholeBodyStep& s : r.steps) {
    o << s.index + 1 << "," << (s.right_support ? "right" : "left");
    for (double v : {s.start, s.T, s.s_x, s.s_y, s.foot_x, s.foot_y, s.landing_x, s.landing_y, s.planned_x,
                     s.planned_y, s.ref_landing_x, s.ref_landing_y, s.planner_s_x, s.planner_s_y, s.planner_T}) {
      o << "," << Num(v);
    }
    o << "\n";
  }
  return o.str();
}

}  // namespace gaitsynth::sim
