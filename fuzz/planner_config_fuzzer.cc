// libFuzzer harness of the planner config loader (runtime/src/config/planner_config.cc): ParsePlannerConfig on
// protobuf text; an accepted config must pass PlannerOptions::Validate again.
#include <string>

#include "fuzz_harness.h"
#include "gaitsynth/config/planner_config.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) { return 0; }

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string origin = "fuzz.pbtxt";
  const std::string text(reinterpret_cast<const char*>(data), size);
  gaitsynth::fuzz::g_last_outcome = gaitsynth::fuzz::Run(origin, [&] {
    const gaitsynth::planner::PlannerOptions options = gaitsynth::config::ParsePlannerConfig(text, origin);
    std::string error;
    gaitsynth::fuzz::Require(options.Validate(&error), "accepted options validate");
  });
  return 0;
}
