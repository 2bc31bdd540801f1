#pragma once

#include <cstddef>
#include <istream>
#include <optional>
#include <string>

namespace canopy {

/// Reads `in` to its end, or until more than `max_bytes` came: then nullopt, so that a file too
/// large, or a device that never ends (/dev/zero), is refused after a bounded read. Memory grows
/// with what was read, not with the limit.
inline std::optional<std::string> ReadAtMost(std::istream& in, std::size_t max_bytes) {
  constexpr std::size_t kChunk = std::size_t{1} << 16;
  std::string text;
  char buffer[kChunk];
  while (in) {
    in.read(buffer, static_cast<std::streamsize>(kChunk));
    text.append(buffer, static_cast<std::size_t>(in.gcount()));
    if (text.size() > max_bytes) return std::nullopt;
  }
  return text;
}

}  // namespace canopy
