#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <stdexcept>

#include "plex/cli/commands.h"
#include "plex/core/error.h"

namespace plex::cli {

namespace {

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

// "" when `text` is a finite number accepted by `ok`, else the message CLI11 prints
CLI::Validator NumberCheck(const std::string& rule, const std::function<bool(double)>& ok) {
  return CLI::Validator(
      [rule, ok](std::string& text) -> std::string {
        errno = 0;
        char* end = nullptr;
        const double v = std::strtod(text.c_str(), &end);
        if (text.empty() || end == text.c_str() || *end != '\0' || errno == ERANGE || !std::isfinite(v))
          return "'" + text + "' is not a finite number (expected " + rule + ")";
        if (!ok(v)) return "'" + text + "' is out of range (expected " + rule + ")";
        return "";
      },
      rule);
}

}  // namespace

CLI::Validator NonNegative() {
  return NumberCheck("a number >= 0", [](double v) { return v >= 0; });
}
CLI::Validator Positive() {
  return NumberCheck("a number > 0", [](double v) { return v > 0; });
}
CLI::Validator InRange(double lo, double hi) {
  return NumberCheck("a number from " + Num(lo) + " to " + Num(hi), [lo, hi](double v) { return v >= lo && v <= hi; });
}

CLI::Validator WholeNumber(long long lo, long long hi) {
  std::string rule = "an integer >= " + std::to_string(lo);
  if (hi < 9223372036854775807LL) rule += " and <= " + std::to_string(hi);
  return CLI::Validator(
      [rule, lo, hi](std::string& text) -> std::string {
        errno = 0;
        char* end = nullptr;
        const long long v = std::strtoll(text.c_str(), &end, 10);
        if (text.empty() || end == text.c_str() || *end != '\0' || errno == ERANGE)
          return "'" + text + "' is not " + rule;
        if (v < lo || v > hi) return "'" + text + "' is out of range (expected " + rule + ")";
        return "";
      },
      rule);
}

CLI::Validator Seed() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        const bool digits = !text.empty() && text.find_first_not_of("0123456789") == std::string::npos;
        errno = 0;
        if (digits) (void)std::strtoull(text.c_str(), nullptr, 10);
        if (!digits || errno == ERANGE)
          return "'" + text + "' is not a seed (expected a whole number from 0 to 18446744073709551615)";
        return "";
      },
      "SEED");
}

int Parse(CLI::App& app, int argc, char** argv, const char* program) {
  if (argc >= 2 && argv[1][0] != '-') {
    std::string names;
    bool known = false;
    for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) {
      known = known || sub->check_name(argv[1]);
      names += (names.empty() ? "" : ", ") + sub->get_name();
    }
    if (!known) {
      std::cerr << program << ": unknown command '" << argv[1] << "' (commands: " << names << ")\n";
      return 2;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  return -1;
}

int Dispatch(const std::vector<Command>& commands, const char* program) {
  try {
    for (const auto& c : commands)
      if (c.app->parsed()) return c.run();
  } catch (const plex::UserError& e) {
    // one write per message: the ranks of a job share a terminal and must not interleave
    std::cerr << (std::string(program) + ": " + e.what() + "\n") << std::flush;
    return 2;
  } catch (const std::exception& e) {
    // not plainly the user's fault (a MuJoCo, GL or LibTorch failure): say what failed
    std::cerr << (std::string(program) + ": error: " + plex::DescribeError(e) + "\n") << std::flush;
    return 1;
  } catch (...) {
    std::cerr << program << ": error: an unknown exception\n";
    return 1;
  }
  return 0;
}

}  // namespace plex::cli
