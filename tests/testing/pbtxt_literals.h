#pragma once

// The numeric literals of a protobuf text file (after "field:", comments skipped, string contents ignored), for
// the corruption tests that replace each one by nan/inf and expect the loader to name its line.
#include <cstddef>
#include <regex>
#include <string>
#include <vector>

namespace gaitsynth::testing {

struct PbtxtLiteral {
  std::size_t offset = 0, length = 0;  // in the text
  int line = 0;                        // 1-based
};

inline std::vector<PbtxtLiteral> PbtxtNumberLiterals(const std::string& text) {
  std::vector<PbtxtLiteral> out;
  const std::regex number(R"(:\s*(-?[0-9][0-9.eE+-]*))");
  std::size_t line_begin = 0;
  for (int line = 1; line_begin < text.size(); ++line) {
    std::size_t line_end = text.find('\n', line_begin);
    if (line_end == std::string::npos) line_end = text.size();
    // the line up to its comment, with string contents blanked (a description may hold "V.A: 300 N")
    std::string code = text.substr(line_begin, line_end - line_begin);
    bool quoted = false;
    for (std::size_t c = 0; c < code.size(); ++c) {
      if (code[c] == '"') quoted = !quoted;
      if (!quoted && code[c] == '#') {
        code.resize(c);
        break;
      }
      if (quoted && code[c] != '"') code[c] = ' ';
    }
    for (std::sregex_iterator it(code.begin(), code.end(), number), end; it != end; ++it) {
      out.push_back({line_begin + static_cast<std::size_t>(it->position(1)), static_cast<std::size_t>(it->length(1)),
                     line});
    }
    line_begin = line_end + 1;
  }
  return out;
}

}  // namespace gaitsynth::testing
