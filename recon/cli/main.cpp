// pelvimesh: organ masks -> finite-element-ready meshes. See README.md.
#include <cstring>
#include <iostream>
#if defined(__GLIBC__)
#include <malloc.h>
#endif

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

// glibc gives freed memory back to the system early (blocks above a threshold that adapts
// upwards, the heap's free top above 128 KiB), and every page touched again afterwards is a page
// fault, which on virtual machines like the CI's costs ~10 us: one organ's forward pass touches
// ~60 MB of tape (~15 000 pages). Freed memory is kept for reuse instead (blocks up to 32 MiB,
// the largest mmap threshold glibc accepts, come from the heap; its free top is trimmed only
// above 1 GiB). Measured on reconstruct (docs/reconstruct.md): the first organ's input and
// forward pass 20-30 % faster. The process keeps the memory until it ends (reconstruct's peak:
// 171 -> 179 MB with 1 thread, docs/reconstruct.md).
void keep_freed_memory() {
#if defined(__GLIBC__)
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
#endif
}

}  // namespace

int main(int argc, char** argv) {
  keep_freed_memory();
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
