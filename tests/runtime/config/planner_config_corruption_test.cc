// The shipped COMAN+ config under seeded corruption: truncations, byte flips and every number replaced by a
// non-finite or extreme literal. Every load either returns options that validate or throws Error whose message
// starts with the file name (and, for a non-finite number, names the line and the rule).
#include <algorithm>
#include <cmath>
#include <random>
#include <regex>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "testing/pbtxt_literals.h"

#include "gaitsynth/config/planner_config.h"
#include "gaitsynth/core/error.h"
#include "gaitsynth/core/file_io.h"

namespace gaitsynth::config {
namespace {

const std::string kShipped = std::string(GAITSYNTH_SOURCE_DIR) + "/" + kDefaultPlannerConfigPath;

// "" on acceptance (the options are checked), the message otherwise.
std::string LoadOrMessage(const std::string& text, const std::string& origin) {
  try {
    const planner::PlannerOptions o = ParsePlannerConfig(text, origin);
    std::string error;
    EXPECT_TRUE(o.Validate(&error)) << error;
    for (double v : {o.robot.mass, o.robot.z_c, o.robot.g, o.qcqp.T_min, o.qcqp.T_max, o.qcqp.s_x_min,
                     o.qcqp.s_x_max, o.planner.qcqp_period_s, o.swing.l_h}) {
      EXPECT_TRUE(std::isfinite(v));
    }
    return "";
  } catch (const Error& e) {
    return e.what();
  }
}

// Offsets and lengths of the numeric literals of a protobuf text (comments skipped).
std::vector<std::pair<std::size_t, std::size_t>> NumberLiterals(const std::string& text) {
  std::vector<std::pair<std::size_t, std::size_t>> out;
  for (const auto& l : gaitsynth::testing::PbtxtNumberLiterals(text)) out.emplace_back(l.offset, l.length);
  return out;
}

TEST(PlannerConfigCorruption, TruncationsAreRejectedNamingTheFileOrGiveValidOptions) {
  const std::string text = ReadFileToString(kShipped);
  std::mt19937 rng(1);
  int accepted = 0, rejected = 0;
  for (int i = 0; i < 300; ++i) {
    const std::string message = LoadOrMessage(text.substr(0, rng() % text.size()), "cut.pbtxt");
    if (message.empty()) {
      ++accepted;
    } else {
      ++rejected;
      ASSERT_EQ(message.rfind("cut.pbtxt:", 0), 0u) << message;
    }
  }
  // a cut at the end of a line leaves a shorter valid file (the missing fields keep their defaults)
  EXPECT_GT(rejected, 150);
  std::printf("truncations: %d accepted (valid), %d rejected\n", accepted, rejected);
}

TEST(PlannerConfigCorruption, ByteFlipsAreRejectedNamingTheFileOrGiveValidOptions) {
  const std::string text = ReadFileToString(kShipped);
  std::mt19937 rng(2);
  static const char kBytes[] = "0123456789.-+eEnaif{}:# \n\"xyz";
  int accepted = 0, rejected = 0;
  for (int i = 0; i < 500; ++i) {
    std::string corrupt = text;
    for (int f = 0, n = 1 + static_cast<int>(rng() % 3); f < n; ++f) {
      const std::size_t at = rng() % corrupt.size();
      corrupt[at] = i % 2 ? kBytes[rng() % (sizeof(kBytes) - 1)] : static_cast<char>(rng() & 0xff);
    }
    const std::string message = LoadOrMessage(corrupt, "flip.pbtxt");
    if (message.empty()) {
      ++accepted;
    } else {
      ++rejected;
      ASSERT_EQ(message.rfind("flip.pbtxt:", 0), 0u) << message;
    }
  }
  EXPECT_GT(rejected, 100);
  std::printf("byte flips: %d accepted (valid), %d rejected\n", accepted, rejected);
}

TEST(PlannerConfigCorruption, EveryNumberMadeNonFiniteIsRejectedNamingLineAndRule) {
  const std::string text = ReadFileToString(kShipped);
  const auto literals = NumberLiterals(text);
  ASSERT_GT(literals.size(), 50u);
  int rejected_extreme = 0;
  for (const auto& [at, length] : literals) {
    const int line = 1 + static_cast<int>(std::count(text.begin(), text.begin() + at, '\n'));
    for (const char* bad : {"nan", "inf", "-inf"}) {
      std::string corrupt = text;
      corrupt.replace(at, length, bad);
      const std::string message = LoadOrMessage(corrupt, "nan.pbtxt");
      ASSERT_FALSE(message.empty()) << "line " << line << ": " << bad << " accepted";
      // a double field: the validator names its line and the rule; an integer field: the parser names the line
      ASSERT_EQ(message.rfind("nan.pbtxt:" + std::to_string(line) + ":", 0), 0u) << message;
    }
    for (const char* extreme : {"1e308", "-1e308", "1e-320", "0", "-0"}) {
      std::string corrupt = text;
      corrupt.replace(at, length, extreme);
      const std::string message = LoadOrMessage(corrupt, "extreme.pbtxt");
      if (!message.empty()) {
        ++rejected_extreme;
        ASSERT_EQ(message.rfind("extreme.pbtxt:", 0), 0u) << message;
      }
    }
  }
  EXPECT_GT(rejected_extreme, 0);
}

}  // namespace
}  // namespace gaitsynth::config
