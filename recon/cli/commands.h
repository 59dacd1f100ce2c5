// The subcommands of `pelvimesh`; each lives in its own cmd_<name>.cpp and takes the full argv
// with argv[1] == its name.
#pragma once

#include <string>
#include <vector>

namespace pm::cli {

struct Command {
  const char* name;
  const char* summary;
  int (*run)(int argc, char** argv);
};

// In the order `pelvimesh --help` lists them.
const std::vector<Command>& commands();

}  // namespace pm::cli
