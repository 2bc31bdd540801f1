#pragma once

#include <cstdint>

namespace canopy::rng_streams {

// Every sub-stream of a trial's seed (Rng::ForStream), in one place so that no two uses share
// an id. Per-UAV and per-tick streams add the index to the base.

inline constexpr std::uint64_t kForest = 0x466f72657374ULL;         ///< "Forest": tree placement.
inline constexpr std::uint64_t kSharpCorner = 0x436f726e6572ULL;    ///< "Corner": hidden poles.
inline constexpr std::uint64_t kNarrowCorridor = 0x4e6172726f77ULL; ///< "Narrow": trees.
inline constexpr std::uint64_t kNetwork = 0x4e6574ULL;              ///< "Net": latency and loss.
inline constexpr std::uint64_t kCamera = 0xCA3000ULL;               ///< + UAV: depth noise, dropout.
inline constexpr std::uint64_t kMapFit = 0x4d6170ULL;               ///< "Map" + UAV: EM seeding.
inline constexpr std::uint64_t kPlanner = 0x504c414eULL;            ///< "PLAN" + UAV, ^ tick << 16.
inline constexpr std::uint64_t kDpsoParticles = 0xD7500000ULL;      ///< + tick: particle draws.
inline constexpr std::uint64_t kDpsoLoss = 0xD7510000ULL;           ///< + tick: exchange losses.

}  // namespace canopy::rng_streams
