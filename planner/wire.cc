#include "planner/wire.h"

#include <algorithm>

namespace canopy::planner::wire {

const char* ToString(ErrorCode code) {
  switch (code) {
    case ErrorCode::kTruncated:
      return "truncated";
    case ErrorCode::kBadMagic:
      return "bad magic";
    case ErrorCode::kBadVersion:
      return "bad version";
    case ErrorCode::kWrongType:
      return "wrong type";
    case ErrorCode::kBadChecksum:
      return "bad checksum";
    case ErrorCode::kBadSize:
      return "bad size";
    case ErrorCode::kBadValue:
      return "bad value";
  }
  return "unknown error code";
}

std::ostream& operator<<(std::ostream& out, ErrorCode code) { return out << ToString(code); }

ParseError MakeError(std::string_view parser, ErrorCode code, std::string_view detail) {
  std::string message(parser);
  message += ": ";
  message += ToString(code);
  if (!detail.empty()) {
    message += ": ";
    message += detail;
  }
  return ParseError{code, std::move(message)};
}

std::optional<ParseError> ReadPrefix(Reader* reader, std::span<const std::uint8_t> magic,
                                     std::uint8_t version, std::string_view parser) {
  const std::size_t available = std::min(reader->remaining(), magic.size());
  const std::span<const std::uint8_t> head = reader->Bytes(available);
  if (!std::equal(head.begin(), head.end(), magic.begin())) {
    return MakeError(parser, ErrorCode::kBadMagic, "");
  }
  if (available < magic.size()) {
    return MakeError(parser, ErrorCode::kTruncated,
                     std::to_string(available) + " bytes, shorter than the magic");
  }
  const std::uint8_t v = reader->U8();
  if (!reader->ok()) return MakeError(parser, ErrorCode::kTruncated, "no version byte");
  if (v != version) {
    return MakeError(parser, ErrorCode::kBadVersion,
                     "version " + std::to_string(v) + ", expected " + std::to_string(version));
  }
  return std::nullopt;
}

}  // namespace canopy::planner::wire
