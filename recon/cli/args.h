// The argument parser shared by every `pelvimesh` subcommand, so that all of them follow the
// same conventions: `--help`, `-o`, `--json`, `--seed`, `--threads`, exit codes.
//
// Exit codes: 0 success, 1 bad input or failed run (one line on stderr), 2 usage error,
// 3 internal error (a bug: please report).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "common/error.h"

namespace pm::cli {

enum ExitCode : int { ok = 0, failure = 1, usage = 2, internal = 3 };

using pm::UsageError;  // common/error.h: exit code 2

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
              int* out);
  void option(const std::string& name, char short_name, const std::string& metavar, const std::string& help,
              double* out);
  void option(const std::string& name, char short_name, const std::string& metavar, const std::string& help,
              std::uint64_t* out);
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

// Standard wrapper for a subcommand body: maps exceptions to one stderr line and an exit code.
int run_guarded(const std::string& command, const std::function<int()>& body);

}  // namespace pm::cli
