#include "planner/wire.h"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#include "common/check.h"

namespace canopy::planner::wire {
namespace {

using Bytes = std::vector<std::uint8_t>;

TEST(WireWriterTest, WritesEveryTypeLittleEndian) {
  Writer w;
  w.U8(0xAB);
  w.U16(0x1234);
  w.U32(0xDEADBEEF);
  w.U64(0x0102030405060708ULL);
  w.F32(1.0f);  // 0x3F800000
  w.F64(-2.0);  // 0xC000000000000000
  const Bytes raw = {9, 8, 7};
  w.Bytes(raw);
  const Bytes expected = {0xAB,                                            // u8
                          0x34, 0x12,                                      // u16
                          0xEF, 0xBE, 0xAD, 0xDE,                          // u32
                          0x08, 0x07, 0x06, 0x05, 0x04, 0x03, 0x02, 0x01,  // u64
                          0x00, 0x00, 0x80, 0x3F,                          // f32
                          0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xC0,  // f64
                          9,    8,    7};
  EXPECT_EQ(w.size(), expected.size());
  EXPECT_EQ(Bytes(w.bytes().begin(), w.bytes().end()), expected);
  EXPECT_EQ(w.Finish(), expected);
  EXPECT_EQ(w.size(), 0u);
}

TEST(WireWriterTest, FloatsKeepTheirBitPatterns) {
  // A NaN payload, a negative zero and the smallest subnormal travel bit for bit.
  const float nan_f = std::bit_cast<float>(0x7FC01234u);
  const double nan_d = std::bit_cast<double>(0x7FF8000000ABCDEFULL);
  Writer w;
  w.F32(nan_f);
  w.F64(nan_d);
  w.F64(-0.0);
  w.F32(std::numeric_limits<float>::denorm_min());
  Reader r(w.bytes());
  EXPECT_EQ(std::bit_cast<std::uint32_t>(r.F32()), 0x7FC01234u);
  EXPECT_EQ(std::bit_cast<std::uint64_t>(r.F64()), 0x7FF8000000ABCDEFULL);
  EXPECT_EQ(std::bit_cast<std::uint64_t>(r.F64()), 0x8000000000000000ULL);
  EXPECT_EQ(r.F32(), std::numeric_limits<float>::denorm_min());
  EXPECT_TRUE(r.ok());
  EXPECT_TRUE(r.AtEnd());
}

TEST(WireWriterTest, PatchU32OverwritesInPlaceAndChecksItsBounds) {
  Writer w;
  for (int i = 0; i < 6; ++i) w.U8(0);
  w.PatchU32(2, 0xA1B2C3D4u);
  EXPECT_EQ(w.Finish(), (Bytes{0, 0, 0xD4, 0xC3, 0xB2, 0xA1}));
  for (int i = 0; i < 6; ++i) w.U8(0);
  EXPECT_THROW(w.PatchU32(3, 1), std::invalid_argument);
  EXPECT_THROW(w.PatchU32(7, 1), std::invalid_argument);
  EXPECT_THROW(w.PatchU32(std::numeric_limits<std::size_t>::max() - 1, 1), std::invalid_argument);
}

TEST(WireReaderTest, ReadsEveryTypeAtExactLittleEndianValues) {
  const Bytes bytes = {0xAB,                                            // u8
                       0x34, 0x12,                                      // u16
                       0xEF, 0xBE, 0xAD, 0xDE,                          // u32
                       0x08, 0x07, 0x06, 0x05, 0x04, 0x03, 0x02, 0x01,  // u64
                       0x00, 0x00, 0xC0, 0xBF,                          // f32 -1.5
                       0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x24, 0x40,  // f64 10
                       1,    2,    3};
  Reader r(bytes);
  EXPECT_EQ(r.remaining(), bytes.size());
  EXPECT_EQ(r.U8(), 0xAB);
  EXPECT_EQ(r.U16(), 0x1234);
  EXPECT_EQ(r.U32(), 0xDEADBEEFu);
  EXPECT_EQ(r.offset(), 7u);
  EXPECT_EQ(r.U64(), 0x0102030405060708ULL);
  EXPECT_EQ(r.F32(), -1.5f);
  EXPECT_EQ(r.F64(), 10.0);
  EXPECT_FALSE(r.AtEnd());
  const std::span<const std::uint8_t> tail = r.Bytes(3);
  EXPECT_EQ(Bytes(tail.begin(), tail.end()), (Bytes{1, 2, 3}));
  EXPECT_EQ(tail.data(), bytes.data() + 27);  // a view, not a copy
  EXPECT_TRUE(r.ok());
  EXPECT_TRUE(r.AtEnd());
  EXPECT_EQ(r.offset(), bytes.size());
  EXPECT_EQ(r.remaining(), 0u);
}

TEST(WireReaderTest, RoundTripsExtremeValuesOfEveryType) {
  Writer w;
  for (std::uint8_t v : {std::uint8_t{0}, std::uint8_t{0xFF}}) w.U8(v);
  for (std::uint16_t v : {std::uint16_t{0}, std::uint16_t{0xFFFF}, std::uint16_t{0x8001}}) {
    w.U16(v);
  }
  for (std::uint32_t v : {0u, 0xFFFFFFFFu, 0x80000001u}) w.U32(v);
  for (std::uint64_t v : {0ULL, ~0ULL, 0x8000000000000001ULL}) w.U64(v);
  const float floats[] = {0.0f,
                          -0.0f,
                          std::numeric_limits<float>::max(),
                          std::numeric_limits<float>::lowest(),
                          std::numeric_limits<float>::infinity(),
                          1.0f / 3.0f};
  const double doubles[] = {0.0,
                            -0.0,
                            std::numeric_limits<double>::max(),
                            std::numeric_limits<double>::denorm_min(),
                            -std::numeric_limits<double>::infinity(),
                            1.0 / 3.0};
  for (float v : floats) w.F32(v);
  for (double v : doubles) w.F64(v);
  EXPECT_EQ(w.size(), 2u + 3u * 2u + 3u * 4u + 3u * 8u + 6u * 4u + 6u * 8u);
  Reader r(w.bytes());
  EXPECT_EQ(r.U8(), 0);
  EXPECT_EQ(r.U8(), 0xFF);
  EXPECT_EQ(r.U16(), 0);
  EXPECT_EQ(r.U16(), 0xFFFF);
  EXPECT_EQ(r.U16(), 0x8001);
  EXPECT_EQ(r.U32(), 0u);
  EXPECT_EQ(r.U32(), 0xFFFFFFFFu);
  EXPECT_EQ(r.U32(), 0x80000001u);
  EXPECT_EQ(r.U64(), 0u);
  EXPECT_EQ(r.U64(), ~0ULL);
  EXPECT_EQ(r.U64(), 0x8000000000000001ULL);
  for (float v : floats)
    EXPECT_EQ(std::bit_cast<std::uint32_t>(r.F32()), std::bit_cast<std::uint32_t>(v));
  for (double v : doubles)
    EXPECT_EQ(std::bit_cast<std::uint64_t>(r.F64()), std::bit_cast<std::uint64_t>(v));
  EXPECT_TRUE(r.ok());
  EXPECT_TRUE(r.AtEnd());
}

// Reads of each width at each offset of a short buffer: exactly those that fit succeed; the
// first that does not fails and returns 0, and the reader stays failed.
TEST(WireReaderTest, AReadPastTheEndFailsReturnsZeroAndIsSticky) {
  const Bytes bytes = {0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF};
  for (int width : {1, 2, 4, 8}) {
    for (std::size_t size = 0; size <= bytes.size(); ++size) {
      // Exactly `size` bytes of heap, so that ASan sees any read past them.
      const Bytes buffer(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(size));
      Reader r(buffer);
      std::size_t reads = 0;
      while (true) {
        std::uint64_t v = 0;
        switch (width) {
          case 1:
            v = r.U8();
            break;
          case 2:
            v = r.U16();
            break;
          case 4:
            v = r.U32();
            break;
          default:
            v = r.U64();
            break;
        }
        if (!r.ok()) {
          EXPECT_EQ(v, 0u) << "width " << width << " size " << size;
          break;
        }
        EXPECT_NE(v, 0u);
        ++reads;
      }
      EXPECT_EQ(reads, size / static_cast<std::size_t>(width)) << "width " << width;
      const std::size_t consumed = reads * static_cast<std::size_t>(width);
      EXPECT_EQ(r.offset(), consumed);
      EXPECT_EQ(r.remaining(), size - consumed);
      // Sticky: even a read that would fit now fails, and consumes nothing.
      if (r.remaining() > 0) {
        EXPECT_EQ(r.U8(), 0);
        EXPECT_FALSE(r.ok());
        EXPECT_EQ(r.offset(), consumed);
      }
      EXPECT_TRUE(r.Bytes(0).empty());
      EXPECT_EQ(r.F64(), 0.0);
      EXPECT_EQ(r.F32(), 0.0f);
      EXPECT_FALSE(r.ok());
    }
  }
}

TEST(WireReaderTest, BytesPastTheEndFailWithAnEmptySpan) {
  const Bytes bytes = {1, 2, 3, 4};
  Reader r(bytes);
  EXPECT_EQ(r.Bytes(3).size(), 3u);
  EXPECT_TRUE(r.Bytes(2).empty());
  EXPECT_FALSE(r.ok());
  EXPECT_EQ(r.offset(), 3u);
  EXPECT_EQ(r.U8(), 0);  // the byte left is not handed out either
  Reader huge(bytes);
  EXPECT_TRUE(huge.Bytes(std::numeric_limits<std::size_t>::max()).empty());
  EXPECT_FALSE(huge.ok());
  EXPECT_EQ(huge.offset(), 0u);
  Reader empty(std::span<const std::uint8_t>{});
  EXPECT_TRUE(empty.AtEnd());
  EXPECT_TRUE(empty.Bytes(0).empty());
  EXPECT_TRUE(empty.ok());
  EXPECT_EQ(empty.U8(), 0);
  EXPECT_FALSE(empty.ok());
}

TEST(WireReadPrefixTest, ReportsMagicTruncationAndVersionInThatOrder) {
  const Bytes magic = {'A', 'B', 'C'};
  auto code_of = [&](const Bytes& bytes) -> std::optional<ErrorCode> {
    Reader r(bytes);
    const std::optional<ParseError> e = ReadPrefix(&r, magic, 7, "ParseAbc");
    if (!e) {
      EXPECT_EQ(r.offset(), 4u);
      return std::nullopt;
    }
    EXPECT_EQ(e->message.rfind("ParseAbc: ", 0), 0u) << e->message;
    return e->code;
  };
  EXPECT_EQ(code_of({'A', 'B', 'C', 7}), std::nullopt);
  EXPECT_EQ(code_of({'A', 'B', 'C', 7, 0xFF}), std::nullopt);
  EXPECT_EQ(code_of({}), ErrorCode::kTruncated);
  EXPECT_EQ(code_of({'A'}), ErrorCode::kTruncated);
  EXPECT_EQ(code_of({'A', 'B', 'C'}), ErrorCode::kTruncated);
  EXPECT_EQ(code_of({'X'}), ErrorCode::kBadMagic);
  EXPECT_EQ(code_of({'A', 'X'}), ErrorCode::kBadMagic);
  EXPECT_EQ(code_of({'A', 'B', 'X', 7}), ErrorCode::kBadMagic);
  EXPECT_EQ(code_of({'A', 'B', 'C', 8}), ErrorCode::kBadVersion);
}

TEST(WireParsedTest, HoldsAValueOrAnError) {
  const Parsed<int> good = 42;
  ASSERT_TRUE(good.ok());
  EXPECT_TRUE(static_cast<bool>(good));
  EXPECT_EQ(*good, 42);
  EXPECT_EQ(good.value(), 42);
  EXPECT_THROW((void)good.error(), InternalError);

  const Parsed<int> bad = MakeError("ParseX", ErrorCode::kBadChecksum, "CRC-32 mismatch");
  ASSERT_FALSE(bad.ok());
  EXPECT_FALSE(static_cast<bool>(bad));
  EXPECT_EQ(bad.error().code, ErrorCode::kBadChecksum);
  EXPECT_EQ(bad.error().message, "ParseX: bad checksum: CRC-32 mismatch");
  // Using the value of a rejected parse is a bug, reported with the parse error.
  try {
    (void)bad.value();
    ADD_FAILURE() << "no exception";
  } catch (const InternalError& e) {
    EXPECT_NE(std::string(e.what()).find("ParseX: bad checksum"), std::string::npos) << e.what();
  }

  Parsed<std::vector<int>> moved = std::vector<int>{1, 2, 3};
  const std::vector<int> taken = *std::move(moved);
  EXPECT_EQ(taken, (std::vector<int>{1, 2, 3}));
}

TEST(WireParsedTest, EveryErrorCodeHasItsName) {
  EXPECT_STREQ(ToString(ErrorCode::kTruncated), "truncated");
  EXPECT_STREQ(ToString(ErrorCode::kBadMagic), "bad magic");
  EXPECT_STREQ(ToString(ErrorCode::kBadVersion), "bad version");
  EXPECT_STREQ(ToString(ErrorCode::kWrongType), "wrong type");
  EXPECT_STREQ(ToString(ErrorCode::kBadChecksum), "bad checksum");
  EXPECT_STREQ(ToString(ErrorCode::kBadSize), "bad size");
  EXPECT_STREQ(ToString(ErrorCode::kBadValue), "bad value");
  EXPECT_EQ(MakeError("P", ErrorCode::kBadSize, "").message, "P: bad size");
}

}  // namespace
}  // namespace canopy::planner::wire
