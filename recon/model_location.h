// Where `reconstruct` finds its model without configuration (the bundled model, models/ in the
// source tree, installed by `cmake --install` beside the CLI):
//   1. the path the user gave (--model), as it is;
//   2. the PELVIMESH_MODEL environment variable;
//   3. the installed data folder: <folder of the running program>/../share/pelvimesh/models, then
//      the install prefix configured at build time (<prefix>/share/pelvimesh/models);
//   4. models/ in the source tree the library was built from.
// In 3 and 4 the file is default_model_name. The first place that names an existing file wins;
// an explicit path or PELVIMESH_MODEL that does not exist is an error (no fallback, so a typo is
// never silently replaced by the bundled model).
// Throws FileError naming the file (1, 2) or, when no default is found, listing where it looked.
#pragma once

#include <string>
#include <vector>

namespace pm::recon {

inline constexpr const char* default_model_name = "pelvimesh.pmw";

// The candidate default locations of step 3 and 4, in order.
std::vector<std::string> default_model_locations();

std::string find_model(const std::string& explicit_path = "");

}  // namespace pm::recon
