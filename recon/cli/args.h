// The argument parser shared by every `pelvimesh` subcommand, so that all of them follow the
// same conventions: `--help`, `-o`, `--json`, `--seed`, `--threads`, exit codes.
//
// Exit codes: 0 success, 1 bad input or failed run (one line on stderr), 2 usage error,
// 3 internal error (a bug: please report).
#pragma once

#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "common/error.h"

namespace pm::cli {

enum ExitCode : int { ok = 0, failure = 1, usage = 2, internal = 3 };

using pm::UsageError;  // common/error.h: exit code 2

// The values a numeric option accepts, checked as it is parsed: outside them, a UsageError naming
// the option. A double option is also always finite (no inf or nan).
struct Range {
  double min = -std::numeric_limits<double>::infinity(), max = std::numeric_limits<double>::infinity();
  bool min_exclusive = false;

  static Range any() { return {}; }
  static Range at_least(double v) { return {v}; }
  static Range positive() { return {0.0, std::numeric_limits<double>::infinity(), true}; }
  static Range between(double lo, double hi) { return {lo, hi}; }
  bool contains(double v) const { return (min_exclusive ? v > min : v >= min) && v <= max; }
  std::string text() const;  // "> 0", ">= 1", "in [0, 1]"; empty for any()
};

class ArgParser {
public:
  ArgParser(std::string command, std::string summary);

  // Positional arguments, in order; max_count < 0 means unbounded.
  void positional(const std::string& name, const std::string& help, std::vector<std::string>* out,
                  int min_count = 1, int max_count = 1);
  // An option taking a value: --name VALUE or --name=VALUE (and -s VALUE when short_name != 0).
  void option(const std::string& name, char short_name, const std::string& metavar, const std::string& help,
              std::string* out);
  void option(const std::string& name, char short_name, const std::string& metavar, const std::string& help,
              int* out, Range range = {});
  void option(const std::string& name, char short_name, const std::string& metavar, const std::string& help,
              double* out, Range range = {});
  void option(const std::string& name, char short_name, const std::string& metavar, const std::string& help,
              std::uint64_t* out, Range range = {});
  // A switch without a value.
  void flag(const std::string& name, const std::string& help, bool* out);

  // Parses argv[first..argc). Returns false if --help was given (usage already printed on stdout).
  // Throws UsageError on unknown options, missing values or values that do not parse.
  bool parse(int argc, char** argv, int first = 1);

  std::string usage() const;
  const std::string& command() const { return command_; }

private:
  struct Option {
    std::string name;
    char short_name;
    std::string metavar;  // empty for flags
    std::string help;
    std::string default_text;
    std::string range_text;  // "" or e.g. ">= 0", printed as "(default: 2; >= 0)"
    std::function<void(const std::string&)> set;
    bool seen = false;
  };
  struct Positional {
    std::string name, help;
    std::vector<std::string>* out;
    int min_count, max_count;
  };
  Option* find_long(const std::string& name);
  Option* find_short(char c);

  std::string command_, summary_;
  std::vector<Option> options_;
  std::vector<Positional> positionals_;
};

// A number as the help texts and defaults print it (ostream's default format: 0.1, 2, -0.53).
std::string number_text(double value);

// Standard wrapper for a subcommand body: maps exceptions to one stderr line and an exit code. A
// LimitError says which option raises the limit; running out of memory says what the command
// was doing (note_activity).
int run_guarded(const std::string& command, const std::function<int()>& body);

// What the command is doing now, e.g. "reading mask.nii.gz", for the one line printed if memory
// runs out; the last note stands until the next one.
void note_activity(const std::string& what);

}  // namespace pm::cli
