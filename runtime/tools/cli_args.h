#pragma once

#include <cerrno>
#include <climits>
#include <cstdlib>
#include <string>

#include "gaitsynth/core/error.h"

namespace gaitsynth::tools {

// The number after a command-line flag; throws Error "<flag> = '<text>' violates a number".
inline double ParseDouble(const std::string& flag, const char* text) {
  char* end = nullptr;
  const double d = std::strtod(text, &end);
  if (end == text || *end != '\0') throw Error(flag + " = '" + text + "' violates a number");
  return d;
}

// The integer after a command-line flag; throws Error "<flag> = '<text>' violates an integer".
inline int ParseInt(const std::string& flag, const char* text) {
  char* end = nullptr;
  errno = 0;
  const long n = std::strtol(text, &end, 10);
  if (end == text || *end != '\0') throw Error(flag + " = '" + text + "' violates an integer");
  if (errno == ERANGE || n < INT_MIN || n > INT_MAX) throw Error(flag + " = '" + text + "' violates the int range");
  return static_cast<int>(n);
}

}  // namespace gaitsynth::tools
