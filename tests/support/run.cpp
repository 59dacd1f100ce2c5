#include "tests/support/run.h"

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace pm::test {

RunResult run_command(const std::string& command) {
  namespace fs = std::filesystem;
  static int counter = 0;
  const fs::path err_file = fs::temp_directory_path() / ("pelvimesh_test_stderr_" + std::to_string(::getpid()) + "_" +
                                                         std::to_string(counter++));
  RunResult r;
  const std::string full = command + " 2>" + err_file.string();
  std::FILE* pipe = popen(full.c_str(), "r");
  if (!pipe) return r;
  char buffer[4096];
  std::size_t got;
  while ((got = std::fread(buffer, 1, sizeof buffer, pipe)) > 0) r.out.append(buffer, got);
  const int status = pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::ifstream in(err_file);
  std::stringstream ss;
  ss << in.rdbuf();
  r.err = ss.str();
  fs::remove(err_file);
  return r;
}

RunResult run_cli(const std::string& args) { return run_command(std::string(PELVIMESH_CLI) + " " + args); }

}  // namespace pm::test
