// A minimal 500 Hz walking controller on the installed gaitsynth package: loads the installed COMAN+ config and
// swing model, walks the LIP (Sec. V) for a few seconds, pushes it, and checks that it neither falls nor outputs
// non-finite references. Exit status: 0 ok, 1 fell, 2 non-finite output, 3 rejected ticks, 4 load error.
//
// usage: gaitsynth_controller [--config FILE] [--model FILE] [--push-scale K] [--duration S]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <memory>
#include <string>

#include <Eigen/Core>

#include "gaitsynth/artifact/kmp_artifact.h"
#include "gaitsynth/config/planner_config.h"
#include "gaitsynth/lip/lip_model.h"
#include "gaitsynth/planner/planner.h"

namespace {

bool Finite(const Eigen::Vector2d& v) { return v.allFinite(); }
bool Finite(const Eigen::Vector3d& v) { return v.allFinite(); }

bool AllFinite(const gaitsynth::planner::PlannerOutput& o) {
  return Finite(o.cop_reference) && Finite(o.com_position_reference) && Finite(o.com_velocity_reference) &&
         Finite(o.support_foot) && Finite(o.next_footstep) && Finite(o.swing_foot_position) &&
         Finite(o.swing_foot_velocity) && std::isfinite(o.step.s_x) && std::isfinite(o.step.s_y) &&
         std::isfinite(o.step.T) && std::isfinite(o.step.p_x) && std::isfinite(o.step.p_y);
}

}  // namespace

int main(int argc, char** argv) {
  std::string config_path = GAITSYNTH_DEFAULT_CONFIG;
  std::string model_path = GAITSYNTH_DEFAULT_MODEL;
  double push_scale = 0.4;  // of the Sec. V.A forward-left push (300 N, 225 N); the controller recovers up to ~0.6
  double duration = 6.0;    // s
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--config") {
      config_path = argv[i + 1];
    } else if (a == "--model") {
      model_path = argv[i + 1];
    } else if (a == "--push-scale") {
      push_scale = std::atof(argv[i + 1]);
    } else if (a == "--duration") {
      duration = std::atof(argv[i + 1]);
    } else {
      std::fprintf(stderr, "unknown option %s\n", a.c_str());
      return 4;
    }
  }

  // set-up: validate and allocate everything (may throw gaitsynth::Error)
  std::unique_ptr<gaitsynth::planner::Planner> planner;
  try {
    const gaitsynth::planner::PlannerOptions options = gaitsynth::config::LoadPlannerConfig(config_path);
    const gaitsynth::KmpModel model = gaitsynth::LoadKmpModel(model_path);
    planner = gaitsynth::planner::Planner::Create(options, model);
    std::printf("config %s (%s), model %s (N = %zu)\n", config_path.c_str(), options.robot_name.c_str(),
                model_path.c_str(), model.reference.phase.size());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "gaitsynth_controller: %s\n", e.what());
    return 4;
  }
  const gaitsynth::planner::PlannerOptions& options = planner->options();
  const double omega = planner->omega();
  const double mass = options.robot.mass;

  // the LIP starts on the reference orbit
  const gaitsynth::planner::ReferenceState start = planner->ReferenceStateAt(0.0);
  gaitsynth::lip::LipAxisState x{start.com_position.x(), start.com_velocity.x()};
  gaitsynth::lip::LipAxisState y{start.com_position.y(), start.com_velocity.y()};
  Eigen::Vector2d cop = start.cop;

  // Sec. V.A's first push, scaled: forward-left during the 4th step
  const double push_onset = 2.1, push_duration = 0.1;
  const Eigen::Vector2d push_force = push_scale * Eigen::Vector2d(300.0, 225.0);

  const double dt = 0.002;  // 500 Hz (Sec. V.B)
  const int ticks = static_cast<int>(std::lround(duration / dt));
  gaitsynth::planner::PlannerOutput out;
  double worst_tick_us = 0.0, max_dcm_offset = 0.0;
  int rejected = 0;
  for (int i = 0; i < ticks; ++i) {
    const double t = i * dt;
    gaitsynth::planner::PlannerInput in;
    in.t = t;
    in.com_position = {x.c, y.c};
    in.com_velocity = {x.cdot, y.cdot};
    in.cop = cop;
    const auto t0 = std::chrono::steady_clock::now();
    planner->Tick(in, &out);
    const auto t1 = std::chrono::steady_clock::now();
    worst_tick_us = std::fmax(worst_tick_us, std::chrono::duration<double, std::micro>(t1 - t0).count());
    if (out.input_rejected) ++rejected;
    if (!AllFinite(out)) {
      std::fprintf(stderr, "gaitsynth_controller: non-finite planner output at t = %.3f s\n", t);
      return 2;
    }

    // fall: the DCM far outside the support foot, or the CoM far from the CoP (the LIP is meaningless there)
    const Eigen::Vector2d xi(x.c + x.cdot / omega, y.c + y.cdot / omega);
    const double dcm_offset = (xi - out.support_foot).cwiseAbs().maxCoeff();
    max_dcm_offset = std::fmax(max_dcm_offset, dcm_offset);
    if (dcm_offset > 0.35 || (Eigen::Vector2d(x.c, y.c) - out.cop_reference).norm() > 0.5) {
      std::fprintf(stderr, "gaitsynth_controller: fell at t = %.3f s (DCM offset %.3f m from the support foot)\n", t,
                   dcm_offset);
      return 1;
    }

    // the LIP over one tick with the planner's CoP and the push (eq. 1 with an external force)
    cop = out.cop_reference;
    const bool pushed = t >= push_onset - 1e-9 && t < push_onset + push_duration - 1e-9;
    const Eigen::Vector2d a = pushed ? Eigen::Vector2d(push_force / mass) : Eigen::Vector2d::Zero();
    x = gaitsynth::lip::PropagateAxisWithForce(x, cop.x(), a.x(), omega, dt);
    y = gaitsynth::lip::PropagateAxisWithForce(y, cop.y(), a.y(), omega, dt);
  }

  std::printf("walked %.1f s at 500 Hz: %d steps, CoM x %.3f m, largest DCM offset %.3f m, worst tick %.0f us, "
              "%d QCQP solves, %d rejected ticks, push %.0f N x %.0f N at %.1f s\n",
              duration, out.step_index, x.c, max_dcm_offset, worst_tick_us, out.num_solves, rejected, push_force.x(),
              push_force.y(), push_onset);
  if (rejected > 0) return 3;
  // it walks: about 0.1 m per 0.7 s step (Sec. V)
  if (x.c < 0.5 * 0.1 * duration / 0.7) {
    std::fprintf(stderr, "gaitsynth_controller: did not walk (CoM x %.3f m)\n", x.c);
    return 1;
  }
  return 0;
}
