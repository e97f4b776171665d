#pragma once

// The one way our tools and benches read their flags: CLI11, with usage errors that name the
// flag on stderr and exit code 2 (0 for --help).

#include <CLI/CLI.hpp>
#include <cstdio>
#include <optional>
#include <string>

namespace aurora::tools {

// A number > 0: "--budget-s: must be > 0 (got -1)".
inline CLI::Validator Positive() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        double v = 0;
        if (!CLI::detail::lexical_cast(text, v)) return "not a number: '" + text + "'";
        return v > 0 ? "" : "must be > 0 (got " + text + ")";
      },
      "> 0");
}

// A whole number >= 0 (an unsigned flag given "-1" would otherwise wrap around).
inline CLI::Validator NonNegative() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        double v = 0;
        if (!CLI::detail::lexical_cast(text, v)) return "not a number: '" + text + "'";
        return v >= 0 ? "" : "must be >= 0 (got " + text + ")";
      },
      ">= 0");
}

// Parses argv into `app`'s options. Returns the exit code when the program should stop now
// (--help: 0, the help on stdout; bad usage: 2, "PROGRAM: what is wrong" on stderr), or
// nothing when it should go on.
inline std::optional<int> ParseFlags(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp&) {
    std::printf("%s", app.help().c_str());
    return 0;
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "%s: %s\n(see %s --help)\n", app.get_name().c_str(), e.what(),
                 app.get_name().c_str());
    return 2;
  }
  return std::nullopt;
}

// A usage error found after parsing (one that no single flag's check can see): exit code 2.
inline int UsageError(const CLI::App& app, const std::string& why) {
  std::fprintf(stderr, "%s: %s\n(see %s --help)\n", app.get_name().c_str(), why.c_str(),
               app.get_name().c_str());
  return 2;
}

}  // namespace aurora::tools
