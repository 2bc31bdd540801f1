#pragma once

// Properties every message parser must have, shared by the tests of each format: truncations
// are rejected, random bytes never crash and are rejected or parse exactly, single-byte
// corruptions are rejected or parse exactly. "Parse exactly" means the parsed value
// re-serialises to the very same bytes: the parser neither ignored nor altered a byte.

#include <gtest/gtest.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "common/random.h"
#include "planner/wire.h"

namespace canopy::planner::wire_testing {

/// Parses bytes and serialises the result again; the parse error when the bytes are rejected.
using RoundTrip =
    std::function<wire::Parsed<std::vector<std::uint8_t>>(std::span<const std::uint8_t>)>;

/// The RoundTrip of a Parse* / Serialize* pair.
template <class Parse, class Serialize>
RoundTrip MakeRoundTrip(Parse parse, Serialize serialize) {
  return [parse, serialize](
             std::span<const std::uint8_t> bytes) -> wire::Parsed<std::vector<std::uint8_t>> {
    auto parsed = parse(bytes);
    if (!parsed) return parsed.error();
    return serialize(*parsed);
  };
}

/// What a batch of parses did.
struct Tally {
  int accepted = 0;
  int rejected = 0;
};

/// Runs `round_trip` on `bytes` (a copy: the parser sees exactly bytes.size() bytes of heap);
/// an accepted buffer must re-serialise to itself.
inline bool CheckOne(const RoundTrip& round_trip, const std::vector<std::uint8_t>& bytes,
                     Tally* tally) {
  const wire::Parsed<std::vector<std::uint8_t>> out = round_trip(bytes);
  if (!out) {
    EXPECT_FALSE(out.error().message.empty());
    ++tally->rejected;
    return false;
  }
  ++tally->accepted;
  if (*out != bytes) {
    const auto [in, re] = std::mismatch(bytes.begin(), bytes.end(), out->begin(), out->end());
    ADD_FAILURE() << "accepted " << bytes.size() << " bytes re-serialise to " << out->size()
                  << " bytes, first difference at byte " << (in - bytes.begin());
  }
  return true;
}

/// (a) Every proper prefix of `good` (a valid message) is rejected as kTruncated; `good` itself
/// round-trips exactly.
inline void ExpectEveryTruncationRejected(const RoundTrip& round_trip,
                                          const std::vector<std::uint8_t>& good) {
  const wire::Parsed<std::vector<std::uint8_t>> whole = round_trip(good);
  ASSERT_TRUE(whole.ok()) << whole.error().message;
  EXPECT_EQ(*whole, good);
  for (std::size_t n = 0; n < good.size(); ++n) {
    // A heap copy of exactly n bytes: a read past it is a heap overflow under ASan.
    const std::vector<std::uint8_t> cut(good.begin(),
                                        good.begin() + static_cast<std::ptrdiff_t>(n));
    const wire::Parsed<std::vector<std::uint8_t>> out = round_trip(cut);
    ASSERT_FALSE(out.ok()) << "a truncation to " << n << " of " << good.size()
                           << " bytes was accepted";
    EXPECT_EQ(out.error().code, wire::ErrorCode::kTruncated)
        << n << " bytes: " << out.error().message;
  }
}

/// (b) `num_trials` seeded random buffers: a third of random length in [0, max_length], a third
/// of one of `lengths`, a third the first bytes of `valid` (magic, version, header: whatever
/// `keep` bytes of it) then random bytes up to one of `lengths`. Each must be rejected or parse
/// exactly. Returns the tally so a test can check that both paths were taken.
inline Tally ExpectRandomBytesRejectedOrExact(const RoundTrip& round_trip,
                                              const std::vector<std::uint8_t>& valid,
                                              std::size_t keep,
                                              const std::vector<std::size_t>& lengths,
                                              std::size_t max_length, std::uint64_t seed,
                                              int num_trials) {
  Rng rng(seed);
  Tally tally;
  for (int trial = 0; trial < num_trials; ++trial) {
    const int kind = trial % 3;
    const std::size_t length =
        kind == 0 ? rng.UniformIndex(max_length + 1) : lengths[rng.UniformIndex(lengths.size())];
    std::vector<std::uint8_t> bytes(length);
    for (std::uint8_t& b : bytes) b = static_cast<std::uint8_t>(rng.NextU64());
    if (kind == 2) {
      std::copy_n(valid.begin(), std::min({keep, length, valid.size()}), bytes.begin());
    }
    CheckOne(round_trip, bytes, &tally);
  }
  return tally;
}

/// (c) Every single-byte corruption of `good` (each position, each of the 255 other values) is
/// rejected or parses exactly.
inline Tally ExpectSingleByteCorruptionsRejectedOrExact(const RoundTrip& round_trip,
                                                        const std::vector<std::uint8_t>& good) {
  Tally tally;
  std::vector<std::uint8_t> bytes = good;
  for (std::size_t at = 0; at < good.size(); ++at) {
    for (int delta = 1; delta < 256; ++delta) {
      bytes[at] = static_cast<std::uint8_t>(good[at] ^ delta);
      CheckOne(round_trip, bytes, &tally);
    }
    bytes[at] = good[at];
  }
  return tally;
}

}  // namespace canopy::planner::wire_testing
