// ccdm::Error and the check macros: always-on checks throw with file and line; CCDM_ASSERT is
// debug-only and meant for inner-loop invariants.
#pragma once
#include <stdexcept>
#include <string>

namespace ccdm {

// Exit codes of SPEC.md.
enum class ExitCode : int { ok = 0, other = 1, invalid_input = 2, numerical = 3 };

// An error with the exit code it maps to. `where` is the source location (for developers);
// the message is what the user reads.
class Error : public std::runtime_error {
 public:
  Error(ExitCode code, const std::string& message, std::string where = {})
      : std::runtime_error(message), code_(code), where_(std::move(where)) {}
  ExitCode code() const { return code_; }
  const std::string& where() const { return where_; }

 private:
  ExitCode code_;
  std::string where_;
};

// Invalid user input (exit 2). Thrown by the case layer; message names file:line:col and key.
class InputError : public Error {
 public:
  explicit InputError(const std::string& message) : Error(ExitCode::invalid_input, message) {}
};

// Numerical failure (exit 3): NaN, overlap beyond the limit, escape, diverged solve.
class NumericalError : public Error {
 public:
  explicit NumericalError(const std::string& message) : Error(ExitCode::numerical, message) {}
};

}  // namespace ccdm

#define CCDM_STRINGIFY2(x) #x
#define CCDM_STRINGIFY(x) CCDM_STRINGIFY2(x)
#define CCDM_CHECK(cond, msg)                                                             \
  do {                                                                                    \
    if (!(cond))                                                                          \
      throw ::ccdm::Error(::ccdm::ExitCode::other, std::string(msg),                      \
                          std::string(__FILE__ ":" CCDM_STRINGIFY(__LINE__) ": " #cond)); \
  } while (0)
#ifndef NDEBUG
#define CCDM_ASSERT(cond) CCDM_CHECK(cond, "internal assertion failed")
#else
#define CCDM_ASSERT(cond) ((void)0)
#endif
