// Replays files through a fuzz harness without libFuzzer (the regression tests of the normal build):
//   <harness>_replay [--accept] PATH...   (a PATH may be a directory: every regular file in it)
// Every input must finish without a finding (a finding aborts); inputs after --accept must be accepted, those
// after --any may be accepted or rejected. Prints one line per input and exits 0, or 1 if an --accept input
// was rejected or no input was given.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "fuzz_harness.h"
#include "gaitsynth/core/file_io.h"

int main(int argc, char** argv) {
  LLVMFuzzerInitialize(&argc, &argv);
  bool must_accept = false;
  int inputs = 0;
  int failures = 0;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--accept" || arg == "--any") {
      must_accept = arg == "--accept";
      continue;
    }
    std::vector<std::string> files;
    if (std::filesystem::is_directory(arg)) {
      for (const auto& entry : std::filesystem::directory_iterator(arg)) {
        if (entry.is_regular_file() && entry.path().filename().string()[0] != '.') files.push_back(entry.path());
      }
      std::sort(files.begin(), files.end());
    } else {
      files.push_back(arg);
    }
    for (const std::string& file : files) {
      const std::string bytes = gaitsynth::ReadFileToString(file);
      LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
      const bool accepted = LastOutcome() == gaitsynth::fuzz::Outcome::kAccepted;
      std::printf("%s: %s\n", file.c_str(), accepted ? "accepted" : "rejected");
      if (must_accept && !accepted) ++failures;
      ++inputs;
    }
  }
  if (inputs == 0) {
    std::fprintf(stderr, "no inputs\n");
    return 1;
  }
  std::printf("%d inputs replayed, %d expected acceptances failed\n", inputs, failures);
  return failures == 0 ? 0 : 1;
}
