#pragma once

#include <cstddef>
#include <string>

#include "world_gen/world_description.h"

namespace canopy::world_gen {

/// JSON text of a world. Doubles are written with round-trip precision, so
/// WorldFromJson(WorldToJson(w)) == w exactly.
std::string WorldToJson(const WorldDescription& world);

/// Parses and validates a world. Throws std::invalid_argument naming `source` (a file name or
/// "<string>") and the offending key.
WorldDescription WorldFromJson(const std::string& text, const std::string& source = "<string>");

/// Largest world file LoadWorld reads, bytes (a 10^5-tree forest is about 15 MB).
inline constexpr std::size_t kMaxWorldFileBytes = std::size_t{64} << 20;

/// File variants. SaveWorld writes a temporary file and renames it (no half-written file).
/// Throw std::runtime_error on I/O failure, std::invalid_argument on bad content (also a file
/// larger than kMaxWorldFileBytes).
void SaveWorld(const WorldDescription& world, const std::string& path);
WorldDescription LoadWorld(const std::string& path);

}  // namespace canopy::world_gen
