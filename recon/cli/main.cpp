// pelvimesh: organ masks -> finite-element-ready meshes. See README.md.
#include <cstring>
#include <iostream>

#include "recon/cli/args.h"
#include "recon/cli/commands.h"

namespace {

void print_help() {
  std::cout << "usage: pelvimesh <command> [options]\n\n"
               "Turns segmentation masks of pelvic organs into closed, FE-ready surface and volume meshes.\n\n"
               "commands:\n";
  for (const auto& c : pm::cli::commands()) std::cout << "  " << c.name << std::string(12 - std::strlen(c.name), ' ') << c.summary << "\n";
  std::cout << "\n`pelvimesh <command> --help` describes each command. `pelvimesh --version` prints the version.\n";
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    print_help();
    return pm::cli::ExitCode::usage;
  }
  const std::string name = argv[1];
  if (name == "--help" || name == "-h" || name == "help") {
    print_help();
    return pm::cli::ExitCode::ok;
  }
  if (name == "--version") {
    std::cout << "pelvimesh " << PELVIMESH_VERSION << "\n";
    return pm::cli::ExitCode::ok;
  }
  for (const auto& c : pm::cli::commands())
    if (name == c.name) return c.run(argc, argv);
  std::cerr << "pelvimesh: unknown command '" << name << "' (see pelvimesh --help)\n";
  return pm::cli::ExitCode::usage;
}
