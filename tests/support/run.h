// Runs a command line as a user would (through /bin/sh) and captures its output and exit code.
#pragma once

#include <string>

namespace pm::test {

struct RunResult {
  int exit_code = -1;
  std::string out;  // stdout
  std::string err;  // stderr
};

// `args` is appended to the pelvimesh executable's path; quote it yourself.
RunResult run_cli(const std::string& args);
RunResult run_command(const std::string& command);

}  // namespace pm::test
