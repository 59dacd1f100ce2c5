// Output-path rules shared by every subcommand: an output never replaces one of the command's
// inputs, and an existing file is only replaced with --force. Writes themselves are atomic
// (common/file_io.h), so a failed run leaves nothing behind.
#pragma once

#include <string>
#include <vector>

#include "common/json.h"

namespace pm::cli {

// Throws InputError naming `output` if it is one of `inputs` (same file), is a directory, or
// exists while `force` is false.
void check_output(const std::string& output, const std::vector<std::string>& inputs, bool force);

// Creates `dir` if needed; throws InputError if it exists as a file or cannot be created.
void ensure_directory(const std::string& dir);

// Writes a JSON summary (pretty-printed, newline-terminated) atomically.
void write_json(const std::string& path, const Json& json);

// True when stderr is a terminal (progress lines are shown only then).
bool stderr_is_terminal();

}  // namespace pm::cli
