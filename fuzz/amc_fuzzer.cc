// libFuzzer harness of the AMC parser (train/src/mocap/amc_parser.cc): ParseAmcString against the CMU
// subject-08 skeleton (datasets/cmu/08/08.asf, read once; GAITSYNTH_FUZZ_ASF overrides the path), then the
// forward kinematics of every accepted frame.
#include <cmath>
#include <cstdlib>
#include <memory>
#include <string>
#include <string_view>

#include "fuzz_harness.h"
#include "gaitsynth/train/mocap/amc_parser.h"
#include "gaitsynth/train/mocap/asf_parser.h"
#include "gaitsynth/train/mocap/forward_kinematics.h"

namespace {
std::unique_ptr<gaitsynth::train::Skeleton> g_skeleton;
}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  const char* env = std::getenv("GAITSYNTH_FUZZ_ASF");
  const std::string path = env != nullptr ? env : GAITSYNTH_SOURCE_DIR "/datasets/cmu/08/08.asf";
  try {
    g_skeleton = std::make_unique<gaitsynth::train::Skeleton>(gaitsynth::train::ParseAsf(path));
  } catch (const gaitsynth::Error& e) {
    std::fprintf(stderr, "amc_fuzzer needs a skeleton (run datasets/fetch_cmu.sh or set GAITSYNTH_FUZZ_ASF): %s\n",
                 e.what());
    std::exit(2);
  }
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using gaitsynth::fuzz::Require;
  const std::string origin = "fuzz.amc";
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  gaitsynth::fuzz::g_last_outcome = gaitsynth::fuzz::Run(origin, [&] {
    const gaitsynth::train::Motion motion = gaitsynth::train::ParseAmcString(text, origin, *g_skeleton);
    Require(motion.num_frames >= 1, "at least one frame");
    Require(motion.values.size() ==
                static_cast<std::size_t>(motion.num_frames) * static_cast<std::size_t>(motion.values_per_frame),
            "num_frames * values_per_frame values");
    for (double v : motion.values) Require(std::isfinite(v), "every value finite (no unset channel)");
    // a motion the parser accepts must be usable by the kinematics
    const gaitsynth::train::JointTrajectories joints = gaitsynth::train::ComputeForwardKinematics(*g_skeleton, motion);
    Require(joints.positions.size() == static_cast<std::size_t>(motion.num_frames), "one pose per frame");
  });
  return 0;
}
