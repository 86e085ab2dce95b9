// `gaitsynth qcqp`: one solve from a JSON state, text and --json output, errors naming the field.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <string>

#include "testing/tool_runner.h"

namespace {

struct Result {
  int code = -1;
  std::string out;
};

// Runs the tool with `args`, stdout and stderr captured together.
Result RunQcqp(const std::string& args) {
  const gaitsynth::testing::ToolRun run =
      gaitsynth::testing::RunCommand(std::string(GAITSYNTH_TOOL) + " qcqp " + args);
  return Result{run.exit_code, run.output};
}

std::string WriteState(const std::string& name, const std::string& json) {
  const std::string path = ::testing::TempDir() + "/" + name;
  std::ofstream(path) << json;
  return path;
}

// The Sec. V.A push (300 N forward + 225 N left, 0.1 s, 69 kg) at the start of a left-support step.
const char* kPushed =
    R"({"support_leg": "left", "elapsed_time": 0.1, "com_position": [-0.0103, -0.0637],
        "com_velocity": [0.5999, 0.5131], "cop": [0.0, 0.0], "s_x_ref": 0.1, "s_y_ref": -0.206, "T_ref": 0.7})";

double JsonNumber(const std::string& out, const std::string& key) {
  const std::size_t k = out.find("\"" + key + "\": ");
  if (k == std::string::npos) return NAN;
  return std::stod(out.substr(k + key.size() + 4));
}

TEST(QcqpTool, SolvesThePushedStateAndPrintsJson) {
  const Result r = RunQcqp("--state " + WriteState("pushed.json", kPushed) + " --json");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NEAR(JsonNumber(r.out, "s_x"), 0.2, 1e-9);
  EXPECT_NEAR(JsonNumber(r.out, "s_y"), -0.11, 1e-9);
  EXPECT_NEAR(JsonNumber(r.out, "p_x"), 0.07, 1e-9);
  EXPECT_LT(JsonNumber(r.out, "T"), 0.7);
  EXPECT_NE(r.out.find("\"termination\": \"converged\""), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\"active_constraints\": [\"step_x_max\", \"step_y_inner\", \"duration_min\", \"cop_x_max\", \"cop_y_max\"]"),
            std::string::npos)
      << r.out;
}

TEST(QcqpTool, TextOutputNamesXTCostTerminationAndActiveSet) {
  const Result r = RunQcqp("--state " + WriteState("pushed_text.json", kPushed));
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("X = [s_x 0.200000, s_y -0.110000"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("T = "), std::string::npos);
  EXPECT_NE(r.out.find("cost = "), std::string::npos);
  EXPECT_NE(r.out.find("termination = converged (exact"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("active = step_x_max step_y_inner duration_min cop_x_max cop_y_max"), std::string::npos) << r.out;
}

// The shipped config with SLSQP's 1 ms wall-time budget lifted to 1 s: the agreement below is about SLSQP's
// converged answer, and a slow (sanitizer) build or a loaded machine can otherwise stop it early.
std::string ConfigWithoutSqpTimeBudget() {
  std::ifstream in(std::string(GAITSYNTH_SOURCE_DIR) + "/artifacts/config/comanplus.pbtxt");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string key = "sqp_max_time: 0.001";
  const std::size_t k = text.find(key);
  if (k == std::string::npos) return "";
  text.replace(k, key.size(), "sqp_max_time: 1.0");
  return WriteState("comanplus_no_sqp_budget.pbtxt", text);
}

TEST(QcqpTool, SqpAndExactAgreeAndTheLinearizedFormFlipsTheCop) {
  const std::string path = WriteState("pushed_sqp.json", kPushed);
  const std::string config = ConfigWithoutSqpTimeBudget();
  ASSERT_FALSE(config.empty()) << "artifacts/config/comanplus.pbtxt no longer sets sqp_max_time: 0.001";
  const Result sqp = RunQcqp("--config " + config + " --state " + path + " --json --solver sqp");
  const Result exact = RunQcqp("--state " + path + " --json --solver exact");
  const Result lin = RunQcqp("--state " + path + " --json --form linearized");
  ASSERT_EQ(sqp.code, 0) << sqp.out;
  EXPECT_NEAR(JsonNumber(sqp.out, "cost"), JsonNumber(exact.out, "cost"), 1e-6 * JsonNumber(exact.out, "cost"));
  EXPECT_NE(sqp.out.find("\"solver\": \"sqp\""), std::string::npos);
  EXPECT_NEAR(JsonNumber(lin.out, "p_x"), -0.03, 1e-9);
}

TEST(QcqpTool, PresetAndSolverCanComeFromTheStateFile) {
  std::string s = kPushed;
  s.replace(s.rfind('}'), 1, R"(, "preset": "whole_body", "solver": "sqp"})");
  const Result r = RunQcqp("--state " + WriteState("pushed_wb.json", s) + " --json");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("\"solver\": \"sqp\""), std::string::npos) << r.out;
}

TEST(QcqpTool, BadInputIsReportedWithFileFieldAndRule) {
  std::string s = kPushed;
  s.replace(s.find("\"left\""), 6, "\"middle\"");
  Result r = RunQcqp("--state " + WriteState("bad_leg.json", s));
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find("bad_leg.json: support_leg = 'middle' violates one of left, right"), std::string::npos) << r.out;

  s = kPushed;
  s.replace(s.find("-0.206"), 6, "0.206");
  r = RunQcqp("--state " + WriteState("bad_sign.json", s));
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find("bad_sign.json: s_y_ref = 0.206000 violates sign by support leg"), std::string::npos) << r.out;

  r = RunQcqp("--state " + WriteState("bad_cop.json", R"({"support_leg": "left", "com_position": [0, 0],
      "com_velocity": [0, 0], "cop": [0], "s_x_ref": 0.1, "s_y_ref": -0.2, "T_ref": 0.7})"));
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find("bad_cop.json: cop: expected 2 values [x, y], got 1"), std::string::npos) << r.out;

  r = RunQcqp("--state " + WriteState("bad_json.json", R"({"support_leg": "left", "typo_field": 1})"));
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find("bad_json.json: "), std::string::npos) << r.out;

  r = RunQcqp("--state " + WriteState("ok.json", kPushed) + " --preset lipp");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find("--preset: preset = 'lipp' violates one of lip, whole_body"), std::string::npos) << r.out;

  r = RunQcqp("");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("--state is required"), std::string::npos) << r.out;
}

TEST(QcqpTool, TakesItsOptionsFromThePlannerConfig) {
  const std::string path = WriteState("pushed_cfg.json", kPushed);
  const Result r = RunQcqp("--config " GAITSYNTH_SOURCE_DIR "/artifacts/config/comanplus.pbtxt --state " + path + " --json");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NEAR(JsonNumber(r.out, "s_x"), 0.2, 1e-9);
  const Result missing = RunQcqp("--config /nonexistent/planner.pbtxt --state " + path);
  EXPECT_EQ(missing.code, 1);
  EXPECT_NE(missing.out.find("/nonexistent/planner.pbtxt"), std::string::npos) << missing.out;
}

TEST(QcqpTool, AbsurdStateExitsWithFallbackStatus) {
  std::string s = kPushed;
  s.replace(s.find("0.5999"), 6, "25.0");  // |cdot| > 10 m/s
  const Result r = RunQcqp("--state " + WriteState("absurd.json", s) + " --json");
  EXPECT_EQ(r.code, 3) << r.out;
  EXPECT_NE(r.out.find("\"termination\": \"invalid_state\""), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\"fallback\": \"reference\""), std::string::npos) << r.out;
  EXPECT_NEAR(JsonNumber(r.out, "s_x"), 0.1, 1e-12);
}

}  // namespace
