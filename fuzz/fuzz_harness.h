#pragma once

// Shared by the libFuzzer harnesses in fuzz/: the contract every loader is fuzzed against.
// An input is either accepted (the loader returns a value that passes the harness's own checks) or
// rejected with gaitsynth::Error whose message names the origin; anything else -- another exception,
// a crash, a hang, a sanitizer report, a message without the origin -- is a finding and aborts.

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <typeinfo>

#include "gaitsynth/core/error.h"

namespace gaitsynth::fuzz {

enum class Outcome { kAccepted, kRejected };

// The outcome of the harness's last input (each harness is its own executable), read by the replay driver.
inline Outcome g_last_outcome = Outcome::kRejected;

// Stops the process with a message: libFuzzer reports the input as a crash.
[[noreturn]] inline void Finding(const std::string& what) {
  std::fprintf(stderr, "gaitsynth fuzz finding: %s\n", what.c_str());
  std::fflush(stderr);
  std::abort();
}

// Aborts unless the condition holds (a property of an accepted value).
inline void Require(bool ok, const char* what) {
  if (!ok) Finding(std::string("accepted value violates: ") + what);
}

// Runs load(); gaitsynth::Error naming `origin` is a rejection, anything else that escapes is a finding.
template <class F>
Outcome Run(const std::string& origin, F&& load) {
  try {
    load();
    return Outcome::kAccepted;
  } catch (const gaitsynth::Error& e) {
    const std::string message = e.what();
    if (message.rfind(origin, 0) != 0) Finding("error message does not start with the origin: " + message);
    return Outcome::kRejected;
  } catch (const std::exception& e) {
    Finding(std::string("unexpected exception ") + typeid(e).name() + ": " + e.what());
  } catch (...) {
    Finding("unexpected non-std exception");
  }
}

}  // namespace gaitsynth::fuzz

// Every harness defines both (the replay driver fuzz/replay_main.cc calls them for files).
extern "C" int LLVMFuzzerInitialize(int* argc, char*** argv);
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);
// The outcome of the last LLVMFuzzerTestOneInput call, for the replay driver.
inline gaitsynth::fuzz::Outcome LastOutcome() { return gaitsynth::fuzz::g_last_outcome; }
