#pragma once

#include <bit>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <ostream>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

#include "common/check.h"

/// The byte level of every message format Canopy sends (map, consensus, stop, DPSO): one
/// little-endian writer, one bounds-checked reader and one parse-result convention.
/// Multi-byte values are always composed with shifts, so the bytes are the same on any host.
namespace canopy::planner::wire {

/// Why a parser rejected a byte buffer.
enum class ErrorCode : std::uint8_t {
  kTruncated,    ///< Shorter than the header or than the payload it declares.
  kBadMagic,     ///< Not a message of the asked-for format.
  kBadVersion,   ///< Another wire-format version.
  kWrongType,    ///< Type byte unknown or not the one asked for.
  kBadChecksum,  ///< Checksum mismatch (corrupted bytes).
  kBadSize,      ///< Longer than declared, or counts out of range.
  kBadValue,     ///< A field holds a value the format forbids (NaN, reserved byte set, ...).
};

/// "truncated", "bad magic", ... (for messages and test output).
const char* ToString(ErrorCode code);
std::ostream& operator<<(std::ostream& out, ErrorCode code);

/// A rejected buffer: what kind of fault, and a message naming the parser and the field.
struct ParseError {
  ErrorCode code = ErrorCode::kBadValue;
  std::string message;  ///< "ParseStateMessage: truncated: 10 bytes, expected 96".
};

/// ParseError{code, "<parser>: <ToString(code)>: <detail>"}.
ParseError MakeError(std::string_view parser, ErrorCode code, std::string_view detail);

/// What every Parse* function returns: the parsed value, or the ParseError that says why the
/// bytes were rejected. Malformed bytes are an expected outcome, never an exception.
template <class T>
class [[nodiscard]] Parsed {
  static_assert(!std::is_same_v<std::remove_cv_t<T>, ParseError>, "Parsed<ParseError>");

 public:
  Parsed(T value) : state_(std::in_place_index<0>, std::move(value)) {}           // NOLINT
  Parsed(ParseError error) : state_(std::in_place_index<1>, std::move(error)) {}  // NOLINT

  bool ok() const { return state_.index() == 0; }
  explicit operator bool() const { return ok(); }

  /// The value; calling these on a rejected parse is a bug (throws InternalError).
  const T& value() const& { return *Get(); }
  T& value() & { return *Get(); }
  T&& value() && { return std::move(*Get()); }
  const T& operator*() const& { return *Get(); }
  T& operator*() & { return *Get(); }
  T&& operator*() && { return std::move(*Get()); }
  const T* operator->() const { return Get(); }
  T* operator->() { return Get(); }

  /// Why the bytes were rejected; calling this on a successful parse is a bug.
  const ParseError& error() const {
    CANOPY_CHECK_MSG(!ok(), "Parsed::error() on a successful parse");
    return std::get<1>(state_);
  }

 private:
  const T* Get() const {
    CANOPY_CHECK_MSG(ok(), "Parsed::value() on a rejected parse: " << std::get<1>(state_).message);
    return &std::get<0>(state_);
  }
  T* Get() {
    CANOPY_CHECK_MSG(ok(), "Parsed::value() on a rejected parse: " << std::get<1>(state_).message);
    return &std::get<0>(state_);
  }

  std::variant<T, ParseError> state_;
};

/// Appends little-endian values to a byte vector.
class Writer {
 public:
  Writer() = default;
  /// Reserves `capacity` bytes (the size the message will have).
  explicit Writer(std::size_t capacity) { bytes_.reserve(capacity); }

  void U8(std::uint8_t v) { bytes_.push_back(v); }
  void U16(std::uint16_t v) { Put(v, 2); }
  void U32(std::uint32_t v) { Put(v, 4); }
  void U64(std::uint64_t v) { Put(v, 8); }
  /// IEEE 754 binary32 / binary64, bit pattern as written (NaN payloads included).
  void F32(float v) { Put(std::bit_cast<std::uint32_t>(v), 4); }
  void F64(double v) { Put(std::bit_cast<std::uint64_t>(v), 8); }
  void Bytes(std::span<const std::uint8_t> bytes) {
    bytes_.insert(bytes_.end(), bytes.begin(), bytes.end());
  }
  /// Overwrites the 4 bytes at `offset` with `v` (a checksum written last). Throws
  /// std::invalid_argument when they are not all inside what was written.
  void PatchU32(std::size_t offset, std::uint32_t v) {
    CANOPY_REQUIRE(offset <= bytes_.size() && bytes_.size() - offset >= 4,
                   "offset = " << offset << " of " << bytes_.size() << " bytes");
    for (int i = 0; i < 4; ++i) bytes_[offset + i] = static_cast<std::uint8_t>(v >> (8 * i));
  }

  std::size_t size() const { return bytes_.size(); }
  std::span<const std::uint8_t> bytes() const { return bytes_; }
  /// The bytes written; the writer is left empty.
  std::vector<std::uint8_t> Finish() { return std::exchange(bytes_, {}); }

 private:
  void Put(std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i) bytes_.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  }

  std::vector<std::uint8_t> bytes_;
};

/// Reads little-endian values from a byte span, front to back. A read past the end touches no
/// memory outside the span: it marks the reader failed and returns 0 (an empty span for
/// Bytes). Failure is sticky: every later read fails too and consumes nothing, so a parser may
/// read a whole header and check ok() once.
class Reader {
 public:
  explicit Reader(std::span<const std::uint8_t> bytes) : bytes_(bytes) {}

  std::uint8_t U8() { return static_cast<std::uint8_t>(Get(1)); }
  std::uint16_t U16() { return static_cast<std::uint16_t>(Get(2)); }
  std::uint32_t U32() { return static_cast<std::uint32_t>(Get(4)); }
  std::uint64_t U64() { return Get(8); }
  float F32() { return std::bit_cast<float>(static_cast<std::uint32_t>(Get(4))); }
  double F64() { return std::bit_cast<double>(Get(8)); }
  /// The next `n` bytes, as a view into the span.
  std::span<const std::uint8_t> Bytes(std::size_t n) {
    if (!Take(n)) return {};
    return bytes_.subspan(offset_ - n, n);
  }

  /// No read has gone past the end.
  bool ok() const { return ok_; }
  /// Bytes consumed by successful reads.
  std::size_t offset() const { return offset_; }
  /// Bytes left after offset().
  std::size_t remaining() const { return bytes_.size() - offset_; }
  /// remaining() == 0.
  bool AtEnd() const { return remaining() == 0; }

 private:
  bool Take(std::size_t n) {
    if (!ok_ || n > remaining()) {
      ok_ = false;
      return false;
    }
    offset_ += n;
    return true;
  }
  std::uint64_t Get(int n) {
    if (!Take(static_cast<std::size_t>(n))) return 0;
    const std::uint8_t* p = bytes_.data() + (offset_ - static_cast<std::size_t>(n));
    std::uint64_t v = 0;
    for (int i = 0; i < n; ++i) v |= static_cast<std::uint64_t>(p[i]) << (8 * i);
    return v;
  }

  std::span<const std::uint8_t> bytes_;
  std::size_t offset_ = 0;
  bool ok_ = true;
};

/// The first step of every parser: reads `magic` and then one version byte. The error names
/// `parser`: kBadMagic when a byte read differs from `magic` (even in a buffer too short for
/// all of it), else kTruncated when the buffer ends first, else kBadVersion when the version
/// byte is not `version`. Nothing when the prefix is right (the reader is then after it).
std::optional<ParseError> ReadPrefix(Reader* reader, std::span<const std::uint8_t> magic,
                                     std::uint8_t version, std::string_view parser);

}  // namespace canopy::planner::wire
