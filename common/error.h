// Typed errors shared by every library (STYLE.md habit 8).
//
//   InputError  bad input from a user: a file or an argument. The message names it and says
//               what was expected; the CLI prints it on one line and exits non-zero.
//   Internal invariants use PELVIMESH_ASSERT, which stays on in every build.
//   Numerical outcomes (did not converge, poor quality) are data in a report, not errors.
#pragma once

#include <stdexcept>
#include <string>

namespace pm {

class InputError : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

// `what`: "<file>: <problem>"; the file is kept separately for callers that want it.
class FileError : public InputError {
public:
  FileError(const std::string& file, const std::string& problem)
      : InputError(file + ": " + problem), file_(file) {}
  const std::string& file() const { return file_; }

private:
  std::string file_;
};

class InternalError : public std::logic_error {
public:
  using std::logic_error::logic_error;
};

[[noreturn]] void assertion_failed(const char* expr, const char* file, int line);

}  // namespace pm

#define PELVIMESH_ASSERT(expr) \
  ((expr) ? static_cast<void>(0) : ::pm::assertion_failed(#expr, __FILE__, __LINE__))
