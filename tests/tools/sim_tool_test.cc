// End-to-end checks of `gaitsynth sim`, `validate` and `sweep` (the binary, run from the source tree).
#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "gaitsynth/sim_result.pb.h"

namespace {

const std::string kTool = GAITSYNTH_TOOL;
const std::string kSrc = GAITSYNTH_SOURCE_DIR;

// Runs a command from the source tree; returns its exit code and stdout.
int RunTool(const std::string& args, std::string* out) {
  const std::string cmd = "cd " + kSrc + " && " + kTool + " " + args + " 2>/dev/null";
  FILE* p = popen(cmd.c_str(), "r");
  if (p == nullptr) return -1;
  std::string s;
  char buf[4096];
  std::size_t n;
  while ((n = fread(buf, 1, sizeof(buf), p)) > 0) s.append(buf, n);
  const int status = pclose(p);
  if (out != nullptr) *out = s;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string TempPath(const std::string& name) { return std::string(GAITSYNTH_BINARY_DIR) + "/" + name; }

const char* kGolden[] = {"sec5a_push_recovery_full", "sec5a_push_recovery_0.55", "sec5b2_stepping_in_place",
                         "sec5b1_non_periodic"};

TEST(SimTool, ValidatePassesOnEveryCommittedGoldenFile) {
  for (const char* g : kGolden) {
    std::string out;
    EXPECT_EQ(RunTool(std::string("validate artifacts/golden/") + g + ".golden.pb", &out), 0) << g << "\n" << out;
    EXPECT_NE(out.find("PASS"), std::string::npos) << out;
    EXPECT_NE(out.find("c_x"), std::string::npos) << out;
  }
}

TEST(SimTool, ValidateFailsOnAPerturbedCopy) {
  gaitsynth::proto::GoldenRecord g;
  {
    std::ifstream in(kSrc + "/artifacts/golden/sec5a_push_recovery_0.55.golden.pb", std::ios::binary);
    ASSERT_TRUE(g.ParseFromIstream(&in));
  }
  bool perturbed = false;
  for (auto& c : *g.mutable_run()->mutable_channels()) {
    if (c.name() == "c_y" && c.values_size() > 100) {
      c.set_values(100, c.values(100) + 1e-4);  // 0.1 mm on one sample of one channel
      perturbed = true;
    }
  }
  ASSERT_TRUE(perturbed);
  const std::string path = TempPath("perturbed.golden.pb");
  {
    std::ofstream out(path, std::ios::binary);
    ASSERT_TRUE(g.SerializeToOstream(&out));
  }
  std::string out;
  EXPECT_EQ(RunTool("validate " + path, &out), 1) << out;
  EXPECT_NE(out.find("FAIL"), std::string::npos) << out;
  // a different model is refused by its sha256
  g.set_model_sha256(std::string(64, 'f'));
  {
    std::ofstream o2(path, std::ios::binary);
    ASSERT_TRUE(g.SerializeToOstream(&o2));
  }
  EXPECT_EQ(RunTool("validate " + path, &out), 1) << out;
  EXPECT_NE(out.find("sha256"), std::string::npos) << out;
}

TEST(SimTool, SimJsonReportsRecoveryFallTimeAndSteps) {
  std::string out;
  ASSERT_EQ(RunTool("sim --scenario artifacts/scenarios/sec5a_push_recovery.pbtxt --model synthetic --json", &out), 0);
  EXPECT_NE(out.find("\"recovered\": false"), std::string::npos) << out;
  EXPECT_NE(out.find("\"fall_time\": 2.18"), std::string::npos) << out;
  EXPECT_NE(out.find("\"steps\": [{\"index\": 1, \"support\": \"right\", \"s_x\": 0.1"), std::string::npos) << out;
  ASSERT_EQ(RunTool("sim --scenario artifacts/scenarios/sec5b1_non_periodic.pbtxt --model synthetic --json", &out), 0);
  EXPECT_NE(out.find("\"recovered\": true"), std::string::npos) << out;
  EXPECT_NE(out.find("\"fall_time\": null"), std::string::npos) << out;
}

TEST(SimTool, MaxPushScaleJsonAndOutputs) {
  std::string out;
  const std::string dir = TempPath("sim_tool_out");
  ASSERT_EQ(RunTool("sim --scenario artifacts/scenarios/sec5a_push_recovery.pbtxt --model synthetic --max-push-scale "
                "--json --out " + dir, &out), 0);
  const auto pos = out.find("\"max_push_scale\": ");
  ASSERT_NE(pos, std::string::npos) << out;
  const double k = std::atof(out.c_str() + pos + 18);
  EXPECT_NEAR(k, 0.5977, 0.01);  // measured (simulator_test)
  EXPECT_NE(out.find("\"recovered\": true"), std::string::npos);
  for (const char* f : {"timeseries.csv", "steps.csv", "steps.txt", "run.pb", "summary.json", "capturability.txt"}) {
    EXPECT_TRUE(std::ifstream(dir + "/" + f).good()) << f;
  }
}

TEST(SimTool, BadScenarioNamesFileAndLine) {
  const std::string path = TempPath("bad_scenario.pbtxt");
  std::ofstream(path) << "schema_version: 1\nname: \"b\"\nweights: \"nope\"\n";
  std::string out;
  const std::string cmd = "cd " + kSrc + " && " + kTool + " sim --scenario " + path + " --model synthetic 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  ASSERT_NE(p, nullptr);
  char buf[4096];
  std::size_t n;
  while ((n = fread(buf, 1, sizeof(buf), p)) > 0) out.append(buf, n);
  const int status = pclose(p);
  EXPECT_EQ(WEXITSTATUS(status), 1);
  EXPECT_NE(out.find("bad_scenario.pbtxt:3: weights = \"nope\""), std::string::npos) << out;
}

TEST(SimTool, SweepJsonHasMaxForcePerStrategyAndDirection) {
  std::string out;
  ASSERT_EQ(RunTool("sweep --model synthetic --strategies ankle,ankle_stepping --directions 8 --phases 1 "
                "--force-tolerance 10 --json", &out), 0);
  EXPECT_NE(out.find("\"ankle\": [{\"direction\": 0, \"angle_deg\": 0.0, \"max_force_N\": "), std::string::npos)
      << out;
  EXPECT_NE(out.find("\"ankle_stepping\": ["), std::string::npos) << out;
  EXPECT_NE(out.find("\"angle_deg\": 315.0"), std::string::npos) << out;
}

TEST(SimTool, SimWithInjectedSensorFaultsKeepsWalkingAndReportsThem) {
  std::string out;
  ASSERT_EQ(RunTool("sim --scenario artifacts/scenarios/sec5b1_non_periodic.pbtxt --model synthetic --faults all "
                    "--fault-seed 3 --json", &out), 0);
  EXPECT_NE(out.find("\"fall_time\": null"), std::string::npos) << out;
  EXPECT_NE(out.find("\"recovered\": true"), std::string::npos) << out;
  EXPECT_NE(out.find("\"non_finite_com\""), std::string::npos) << out;
  EXPECT_NE(out.find("\"frozen_estimate\""), std::string::npos) << out;
  EXPECT_NE(out.find("\"tick_jitter\""), std::string::npos) << out;
  // an unknown fault name and a golden file of a faulted run are refused
  EXPECT_EQ(RunTool("sim --scenario artifacts/scenarios/sec5b1_non_periodic.pbtxt --model synthetic --faults bogus",
                    &out), 1);
  EXPECT_EQ(RunTool("sim --scenario artifacts/scenarios/sec5b1_non_periodic.pbtxt --model synthetic --faults nan "
                    "--write-golden " + TempPath("faulted.golden.pb"), &out), 1);
}

TEST(SimTool, SoakWalksWithPushesWithoutFalling) {
  std::string out;
  ASSERT_EQ(RunTool("soak --model synthetic --duration 120 --json", &out), 0) << out;
  EXPECT_NE(out.find("\"fell\": false"), std::string::npos) << out;
  EXPECT_NE(out.find("\"unrecovered_pushes\": 0"), std::string::npos) << out;
  EXPECT_NE(out.find("\"ticks\": 60000"), std::string::npos) << out;
  const auto pos = out.find("\"pushes\": ");
  ASSERT_NE(pos, std::string::npos);
  EXPECT_GE(std::atoi(out.c_str() + pos + 10), 14);  // one every 5-8 s after 3 s
  EXPECT_EQ(RunTool("soak --model synthetic --fraction-max 2", &out), 1);
}

}  // namespace
