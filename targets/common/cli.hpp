// The command lines of the host executables (firmware, drive_emulator,
// host_sim, sensing_study, soak, urdf_tool, nominal_inertia_tool,
// bench_cycle): CLI11, with one set of conventions.
//
//   CLI::App app{"what the program does", "name"};
//   osftde::cli::conventions(app);           // before the first option
//   app.add_option("--period", o.period, "SYNC period [s]")->check(osftde::cli::Positive);
//   if (const int rc = osftde::cli::parse(app, argc, argv, [&] { cross_checks(o); }); rc >= 0) return rc;
//
// --help lists every option with its default; an error names the option
// ("name: --period: '0' is not > 0") and exits 2 (0 after --help). An option
// given twice takes the last value, as the hand-written parsers before did.
#pragma once

#include <functional>
#include <sstream>
#include <string>
#include <utility>

#include <CLI/CLI.hpp>

namespace osftde::cli {

constexpr int kUsageError = 2;

inline void conventions(CLI::App& app) {
  app.option_defaults()->always_capture_default()->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
  app.failure_message([](const CLI::App* a, const CLI::Error& e) {
    return a->get_name() + ": " + e.what() + "\nRun with --help for more information.\n";
  });
}

// A number option's bound, with a message that names the value (CLI11's own
// PositiveNumber prints DBL_MAX in full).
inline CLI::Validator number_check(const std::string& desc, std::function<bool(double)> ok, const std::string& must) {
  return CLI::Validator(
      [ok = std::move(ok), must](std::string& text) -> std::string {
        double v = 0.0;
        if (!CLI::detail::lexical_cast(text, v)) return "'" + text + "' is not a number";
        return ok(v) ? std::string() : "'" + text + "' is not " + must;
      },
      desc);
}
inline CLI::Validator at_least(double min) {
  std::ostringstream bound;
  bound << ">= " << min;
  return number_check(bound.str(), [min](double v) { return v >= min; }, bound.str());
}
inline const CLI::Validator Positive = number_check("POSITIVE", [](double v) { return v > 0.0; }, "> 0");
inline const CLI::Validator NonNegative = number_check("NONNEGATIVE", [](double v) { return v >= 0.0; }, ">= 0");

// The cross-option rules of a program, after parsing: a usage error like CLI11's own.
[[noreturn]] inline void usage_error(const std::string& option, const std::string& why) {
  throw CLI::ValidationError(option, why);
}

// Parses, then runs `check` (throws CLI::ParseError, e.g. via usage_error).
// Returns -1 to go on, else the exit code: 0 after --help, kUsageError on an
// error (printed to stderr by CLI11).
template <typename Check>
int parse(CLI::App& app, int argc, char** argv, Check&& check) {
  try {
    app.parse(argc, argv);
    check();
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : kUsageError;
  }
  return -1;
}
inline int parse(CLI::App& app, int argc, char** argv) {
  return parse(app, argc, argv, [] {});
}

}  // namespace osftde::cli
