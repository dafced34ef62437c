#pragma once
// Error handling (Drake's DRAKE_THROW_UNLESS / DRAKE_DEMAND). Misuse and malformed input at an
// API edge throw `arcnav::InputError` with a message naming what is wrong (ARCNAV_THROW_UNLESS);
// a broken internal invariant throws `arcnav::InvariantError` (ARCNAV_DEMAND); expected
// run-time failures are values (statuses), never exceptions.

#include <sstream>
#include <stdexcept>
#include <string>

namespace arcnav {

/// Malformed or out-of-range input at a library boundary (bad image, NaN pose, time going
/// backwards, unknown configuration key, ...). The message names the offending field.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// An internal invariant does not hold: a bug in arcnav, not the caller's input (Drake's
/// DRAKE_DEMAND). Never caught to hide it.
class InvariantError : public std::logic_error {
 public:
  using std::logic_error::logic_error;
};

namespace internal {
[[noreturn]] void ThrowInputError(const char* condition, const char* file, int line,
                                  const std::string& message);
[[noreturn]] void ThrowInvariantError(const char* condition, const char* file, int line,
                                      const std::string& message);
}  // namespace internal

}  // namespace arcnav

/// Throws arcnav::InputError with `message` (a streamable expression) unless `condition`.
#define ARCNAV_THROW_UNLESS(condition, message)                           \
  do {                                                                    \
    if (!(condition)) {                                                   \
      std::ostringstream arcnav_throw_stream_;                            \
      arcnav_throw_stream_ << message;                                    \
      ::arcnav::internal::ThrowInputError(#condition, __FILE__, __LINE__, \
                                          arcnav_throw_stream_.str());    \
    }                                                                     \
  } while (false)

/// Throws arcnav::InvariantError naming the condition and the place unless `condition`: for
/// internal invariants (a bug in arcnav), never for the caller's input.
#define ARCNAV_DEMAND(condition, message)                                     \
  do {                                                                        \
    if (!(condition)) {                                                       \
      std::ostringstream arcnav_demand_stream_;                               \
      arcnav_demand_stream_ << message;                                       \
      ::arcnav::internal::ThrowInvariantError(#condition, __FILE__, __LINE__, \
                                              arcnav_demand_stream_.str());   \
    }                                                                         \
  } while (false)
