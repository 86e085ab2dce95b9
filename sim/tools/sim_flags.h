#pragma once

// The option loop and the flag groups shared by the simulation commands (sim, wholebody, sweep, soak). A group's
// Parse takes one flag of the group, with its value from `value()`, and returns false for a flag outside it.
#include <cstdio>
#include <string>

#include "cli_args.h"
#include "gaitsynth/core/error.h"

namespace gaitsynth::tools {

inline constexpr const char* kDefaultRobot = "sim/robots/comanplus/comanplus.xml";

// The options of `gaitsynth <name>`, argv[1..argc): -h/--help prints `usage` and gives 0; every other flag goes to
// `take(flag, value)`, where value() consumes the next argument (throws Error "<flag> needs a value"); a flag that
// `take` refuses (false) prints "gaitsynth <name>: unknown option '<flag>'" and `usage` to stderr and gives 2.
// Gives -1 when every flag was taken.
template <class Take>
int ParseOptions(int argc, char** argv, const char* name, const char* usage, Take take) {
  int i = 1;
  // the argument after the flag argv[i]
  const auto value = [&]() -> const char* {
    if (i + 1 >= argc) throw Error(std::string(argv[i]) + " needs a value");
    return argv[++i];
  };
  for (; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::printf("%s", usage);
      return 0;
    }
    if (!take(a, value)) {
      std::fprintf(stderr, "gaitsynth %s: unknown option '%s'\n%s", name, a.c_str(), usage);
      return 2;
    }
  }
  return -1;
}

// `*to` = value() if `a` is the flag `name`; true if it is.
template <class Value>
bool TakeText(const std::string& a, const char* name, const Value& value, std::string* to) {
  if (a != name) return false;
  *to = value();
  return true;
}

// `*on` = true if `a` is the switch `name`; true if it is.
inline bool TakeSwitch(const std::string& a, const char* name, bool* on) {
  if (a != name) return false;
  *on = true;
  return true;
}

// The inputs and outputs of a simulation (sim, wholebody, sweep, soak): --scenario, --config, --model, --out, --json.
struct SimFlags {
  std::string scenario;       // the command's default until --scenario
  bool scenario_set = false;  // --scenario given
  std::string config, model, out;
  bool json = false;

  template <class Value>
  bool Parse(const std::string& a, const Value& value) {
    scenario_set |= TakeText(a, "--scenario", value, &scenario);
    return a == "--scenario" || TakeText(a, "--config", value, &config) || TakeText(a, "--model", value, &model) ||
           TakeText(a, "--out", value, &out) || TakeSwitch(a, "--json", &json);
  }
};

// The push scale of one run and its record (sim, wholebody): --push-scale, --max-push-scale, --write-golden.
struct PushFlags {
  double push_scale = 1.0;
  bool max_scale = false;
  std::string golden;

  template <class Value>
  bool Parse(const std::string& a, const Value& value) {
    if (a == "--push-scale") {
      push_scale = ParseDouble("--push-scale", value());
      if (!(push_scale >= 0.0 && push_scale <= 100.0)) throw Error("--push-scale violates in [0, 100]");
      return true;
    }
    return TakeSwitch(a, "--max-push-scale", &max_scale) || TakeText(a, "--write-golden", value, &golden);
  }
};

// The whole-body robot and its variants (wholebody, sweep --wholebody): --robot, --noise, --noise-seed,
// --default-estimator, --compliance, --stiffness; ApplyWholeBodyFlags (wholebody_tool.h) sets them on the options.
struct WholeBodyFlags {
  std::string robot = kDefaultRobot;
  bool noise = false, default_estimator = false, compliance = false;
  long noise_seed = -1;     // < 0: the options' seed
  double stiffness = -1.0;  // <= 0: the options' stiffness

  template <class Value>
  bool Parse(const std::string& a, const Value& value) {
    if (a == "--noise-seed") {
      noise_seed = ParseInt(a, value());
      if (noise_seed < 0) throw Error("--noise-seed violates >= 0");
      return true;
    }
    if (a == "--stiffness") {
      stiffness = ParseDouble(a, value());
      if (!(stiffness > 0.0)) throw Error("--stiffness violates > 0");
      return true;
    }
    return TakeText(a, "--robot", value, &robot) || TakeSwitch(a, "--noise", &noise) ||
           TakeSwitch(a, "--default-estimator", &default_estimator) || TakeSwitch(a, "--compliance", &compliance);
  }
};

}  // namespace gaitsynth::tools
