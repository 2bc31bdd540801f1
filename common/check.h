#pragma once

#include <sstream>
#include <stdexcept>
#include <string>

namespace canopy {

/// Thrown when an internal invariant is broken: a bug in Canopy, not a caller's mistake.
class InternalError : public std::logic_error {
 public:
  using std::logic_error::logic_error;
};

namespace internal {
[[noreturn]] inline void ThrowCheckFailure(const char* condition, const char* file, int line,
                                           const std::string& message) {
  std::ostringstream out;
  out << file << ":" << line << ": check failed: " << condition;
  if (!message.empty()) out << ": " << message;
  throw InternalError(out.str());
}
}  // namespace internal

}  // namespace canopy

/// Always-on invariant check (also in Release). Use for internal invariants only; a caller's
/// mistake at a public API throws std::invalid_argument instead.
#define CANOPY_CHECK(condition)                                                     \
  do {                                                                              \
    if (!(condition)) ::canopy::internal::ThrowCheckFailure(#condition, __FILE__, __LINE__, ""); \
  } while (false)

#define CANOPY_CHECK_MSG(condition, message)                                          \
  do {                                                                                \
    if (!(condition)) {                                                               \
      std::ostringstream canopy_check_stream_;                                        \
      canopy_check_stream_ << message;                                                \
      ::canopy::internal::ThrowCheckFailure(#condition, __FILE__, __LINE__,           \
                                            canopy_check_stream_.str());              \
    }                                                                                 \
  } while (false)

/// Throws std::invalid_argument naming the function when `condition` is false.
#define CANOPY_REQUIRE(condition, message)                                 \
  do {                                                                     \
    if (!(condition)) {                                                    \
      std::ostringstream canopy_require_stream_;                           \
      canopy_require_stream_ << __func__ << ": " << message;               \
      throw std::invalid_argument(canopy_require_stream_.str());           \
    }                                                                      \
  } while (false)
