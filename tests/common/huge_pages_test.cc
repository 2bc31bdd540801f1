#include "common/huge_pages.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <numeric>

namespace canopy {
namespace {

TEST(HugePagesTest, LargeBlocksAreHugePageAlignedAndHoldTheirValues) {
  constexpr std::size_t kHuge = HugePageAllocator<float>::kHugePage;
  // Just below, at and above the 2 MiB threshold, and a block of several huge pages.
  for (const std::size_t bytes : {kHuge - 4, kHuge, kHuge + 4, 5 * kHuge + 12}) {
    HugeVector<float> v(bytes / sizeof(float));
    if (bytes >= kHuge) {
      EXPECT_EQ(reinterpret_cast<std::uintptr_t>(v.data()) % kHuge, 0u) << bytes;
    }
    EXPECT_TRUE(std::all_of(v.begin(), v.end(), [](float x) { return x == 0.0f; }));
    std::iota(v.begin(), v.end(), 0.0f);
    EXPECT_EQ(v.back(), static_cast<float>(v.size() - 1));
    // Growing past the threshold moves the values into a huge block.
    HugeVector<std::uint8_t> grown(16, 7);
    grown.resize(kHuge + 1, 9);
    EXPECT_EQ(grown[15], 7);
    EXPECT_EQ(grown[16], 9);
    EXPECT_EQ(reinterpret_cast<std::uintptr_t>(grown.data()) % kHuge, 0u);
  }
}

}  // namespace
}  // namespace canopy
