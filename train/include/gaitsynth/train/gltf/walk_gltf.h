#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "gaitsynth/sim/simulator.h"

namespace gaitsynth::train {

// Options of the glTF 2.0 export of a simulated walk.
struct WalkGltfOptions {
  // one animation key every key_stride simulator ticks (5 ticks of 2 ms: 100 Hz), plus the last tick
  int key_stride = 5;
  // height of the CoM node; the LIP keeps the CoM at Z_c (Sec. V: 0.89 m; ExportScenarioGltf takes the config's)
  double com_height_m = 0.89;
  // false: "gltf2", a .gltf (JSON) next to its .bin buffer; true: "glb2", one binary .glb
  bool binary = false;
  // an octahedron of this radius on every node, so that glTF viewers show the nodes (0: empty nodes)
  double marker_radius_m = 0.025;

  // Throws gaitsynth::Error naming the field, its value and the rule it breaks.
  void Validate() const;
};

// glTF is y up, metres, right-handed, and a model faces +Z with +X on its left. The project's world frame is
// x forward, y left, z up, so (X, Y, Z)_gltf = (y, z, x)_world (a proper rotation: the robot walks along +Z).
Eigen::Vector3d GltfFromWorld(const Eigen::Vector3d& p_W);

// One animated node: a position key per time (glTF frame).
struct WalkTrack {
  std::string node;
  std::vector<double> times_s;
  std::vector<Eigen::Vector3d> positions;
};

// One static node (glTF frame).
struct WalkMarker {
  std::string node;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
};

// What is exported: animated nodes "com" (c_x, c_y, com_height), "cop" (applied CoP, on the floor), "dcm" (xi, on
// the floor), "swing_foot" (the planner's KMP swing foot), "left_foot" / "right_foot" (the stance foot on the floor
// or the swing foot), and static nodes "footstep_000", ... under "footsteps" (the stance foot of every completed
// step, then the last landing).
struct WalkAnimation {
  std::vector<WalkTrack> tracks;
  std::vector<WalkMarker> footsteps;
  double duration_s = 0.0;
};

// Samples a simulator run (SimResult::samples must be recorded). Throws gaitsynth::Error if it has no samples.
WalkAnimation BuildWalkAnimation(const sim::SimResult& result, const WalkGltfOptions& options = {});

// Writes the walk with assimp's glTF 2.0 exporter: root node "gaitsynth_walk" (identity), one child per track and
// the "footsteps" group, one aiAnimation "walk" with position keys (times in seconds). Files are exported into a
// temporary folder beside `path` and renamed into place (.bin first), so a failed export leaves old files intact.
// Throws gaitsynth::Error naming the path and assimp's message.
void ExportWalkGltf(const WalkAnimation& walk, const std::string& path, const WalkGltfOptions& options = {});

// The `gaitsynth-train gltf` command: loads the scenario, the planner config ("" = artifacts/config/comanplus.pbtxt
// or built-in defaults) and the model ("" = artifacts/swing_kmp.pb or "synthetic"), simulates the walk (pushes
// times push_scale) and exports it; com_height_m is taken from the config's Z_c. Returns the simulated run.
sim::SimResult ExportScenarioGltf(const std::string& scenario_path, const std::string& config_path,
                                  const std::string& model, double push_scale, const std::string& out_path,
                                  WalkGltfOptions options = {});

}  // namespace gaitsynth::train
