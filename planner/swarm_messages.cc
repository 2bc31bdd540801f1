#include "planner/swarm_messages.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

namespace canopy::planner {
namespace {

// Every message: magic (3 bytes), version (u8), sender (u32), tick (u32), t (f64).
constexpr std::array<std::uint8_t, 3> kStateMagic = {'C', 'S', 'T'};
constexpr std::array<std::uint8_t, 3> kStopMagic = {'C', 'E', 'S'};
constexpr std::array<std::uint8_t, 3> kDeclineMagic = {'C', 'N', 'D'};
constexpr std::uint8_t kStateVersion = 1;
constexpr std::uint8_t kDeclineVersion = 1;
constexpr std::uint8_t kStopVersion = 2;
static_assert(kStateMessageBytes == 4 + 4 + 4 + 8 + 9 * 8);
static_assert(kStopMessageBytes == 4 + 4 + 4 + 8 + 8);
static_assert(kDeclineMessageBytes == 4 + 4 + 4 + 8);

void WriteHeader(std::span<const std::uint8_t> magic, std::uint8_t version, std::uint32_t sender,
                 std::uint32_t tick, double t, wire::Writer* w) {
  w->Bytes(magic);
  w->U8(version);
  w->U32(sender);
  w->U32(tick);
  w->F64(t);
}

struct Header {
  std::uint32_t sender = 0, tick = 0;
  double t = 0.0;
};

// Checks the prefix and that the buffer is exactly `size` bytes, then reads the header; `r` is
// left after it.
wire::Parsed<Header> ReadHeader(std::span<const std::uint8_t> bytes,
                                std::span<const std::uint8_t> magic, std::uint8_t version,
                                std::size_t size, const char* parser, wire::Reader* r) {
  if (auto error = wire::ReadPrefix(r, magic, version, parser)) return *std::move(error);
  if (bytes.size() != size) {
    return wire::MakeError(
        parser, bytes.size() < size ? wire::ErrorCode::kTruncated : wire::ErrorCode::kBadSize,
        std::to_string(bytes.size()) + " bytes, expected " + std::to_string(size));
  }
  Header h;
  h.sender = r->U32();
  h.tick = r->U32();
  h.t = r->F64();
  CANOPY_CHECK(r->ok());
  if (!std::isfinite(h.t)) return wire::MakeError(parser, wire::ErrorCode::kBadValue, "t");
  return h;
}

}  // namespace

std::vector<std::uint8_t> SerializeStateMessage(std::uint32_t sender, std::uint32_t tick, double t,
                                                const Eigen::Vector3d& p_W,
                                                const Eigen::Vector3d& v_W,
                                                const Eigen::Vector3d& a_W) {
  wire::Writer w(kStateMessageBytes);
  WriteHeader(kStateMagic, kStateVersion, sender, tick, t, &w);
  for (const Eigen::Vector3d* v : {&p_W, &v_W, &a_W}) {
    for (int k = 0; k < 3; ++k) w.F64((*v)[k]);
  }
  return w.Finish();
}

wire::Parsed<StateMessage> ParseStateMessage(std::span<const std::uint8_t> bytes) {
  constexpr const char* kParser = "ParseStateMessage";
  wire::Reader r(bytes);
  const wire::Parsed<Header> h =
      ReadHeader(bytes, kStateMagic, kStateVersion, kStateMessageBytes, kParser, &r);
  if (!h) return h.error();
  StateMessage m;
  m.sender = h->sender;
  m.tick = h->tick;
  m.t = h->t;
  for (Eigen::Vector3d* v : {&m.p_W, &m.v_W, &m.a_W}) {
    for (int k = 0; k < 3; ++k) (*v)[k] = r.F64();
  }
  CANOPY_CHECK(r.ok() && r.AtEnd());
  if (!m.p_W.allFinite() || !m.v_W.allFinite() || !m.a_W.allFinite()) {
    return wire::MakeError(kParser, wire::ErrorCode::kBadValue, "non-finite state");
  }
  return m;
}

std::vector<std::uint8_t> SerializeStopMessage(std::uint32_t sender, std::uint32_t tick, double t,
                                               double t_brake) {
  wire::Writer w(kStopMessageBytes);
  WriteHeader(kStopMagic, kStopVersion, sender, tick, t, &w);
  w.F64(t_brake);
  return w.Finish();
}

std::vector<std::uint8_t> SerializeStopMessage(std::uint32_t sender, std::uint32_t tick, double t) {
  return SerializeStopMessage(sender, tick, t, t);
}

wire::Parsed<StopMessage> ParseStopMessage(std::span<const std::uint8_t> bytes) {
  wire::Reader r(bytes);
  const wire::Parsed<Header> h =
      ReadHeader(bytes, kStopMagic, kStopVersion, kStopMessageBytes, "ParseStopMessage", &r);
  if (!h) return h.error();
  const double t_brake = r.F64();
  CANOPY_CHECK(r.ok() && r.AtEnd());
  if (!std::isfinite(t_brake) || t_brake < h->t) {
    return wire::MakeError("ParseStopMessage", wire::ErrorCode::kBadValue, "t_brake");
  }
  return StopMessage{h->sender, h->tick, h->t, t_brake};
}

bool IsStopMessage(std::span<const std::uint8_t> bytes) {
  return bytes.size() >= kStopMagic.size() &&
         std::equal(kStopMagic.begin(), kStopMagic.end(), bytes.begin());
}

std::vector<std::uint8_t> SerializeDeclineMessage(std::uint32_t sender, std::uint32_t tick,
                                                  double t) {
  wire::Writer w(kDeclineMessageBytes);
  WriteHeader(kDeclineMagic, kDeclineVersion, sender, tick, t, &w);
  return w.Finish();
}

wire::Parsed<DeclineMessage> ParseDeclineMessage(std::span<const std::uint8_t> bytes) {
  wire::Reader r(bytes);
  const wire::Parsed<Header> h = ReadHeader(bytes, kDeclineMagic, kDeclineVersion,
                                            kDeclineMessageBytes, "ParseDeclineMessage", &r);
  if (!h) return h.error();
  CANOPY_CHECK(r.ok() && r.AtEnd());
  return DeclineMessage{h->sender, h->tick, h->t};
}

bool IsDeclineMessage(std::span<const std::uint8_t> bytes) {
  return bytes.size() >= kDeclineMagic.size() &&
         std::equal(kDeclineMagic.begin(), kDeclineMagic.end(), bytes.begin());
}

}  // namespace canopy::planner
