// Typed errors shared by every library (STYLE.md habit 8).
//
//   InputError  bad input from a user: a file or an argument. The message names it and says
//               what was expected; the CLI prints it on one line and exits 1.
//   UsageError  an InputError that lies in the command line itself, whatever the files hold (an
//               option out of range, two outputs on one path): the CLI exits 2.
//   LimitError  an InputError for an input that asks for more work or memory than a bound
//               allows (common/limits.h); it names the limit, so the CLI can say how to raise it.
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

class UsageError : public InputError {
public:
  using InputError::InputError;
};

// `what`: "<file>: <problem>"; the file and the problem are kept separately for callers that want them.
class FileError : public InputError {
public:
  FileError(const std::string& file, const std::string& problem)
      : InputError(file + ": " + problem), file_(file), problem_(problem) {}
  const std::string& file() const { return file_; }
  const std::string& problem() const { return problem_; }

private:
  std::string file_, problem_;
};

class LimitError : public InputError {
public:
  LimitError(const std::string& message, std::string limit) : InputError(message), limit_(std::move(limit)) {}
  const std::string& limit() const { return limit_; }  // e.g. "max_voxels"

private:
  std::string limit_;
};

class InternalError : public std::logic_error {
public:
  using std::logic_error::logic_error;
};

[[noreturn]] void assertion_failed(const char* expr, const char* file, int line);

}  // namespace pm

#define PELVIMESH_ASSERT(expr) \
  ((expr) ? static_cast<void>(0) : ::pm::assertion_failed(#expr, __FILE__, __LINE__))
