#include "nightsky/protocol/nsp.hpp"

#include <array>

#include "nightsky/protocol/crc16.hpp"
#include "nightsky/protocol/little_endian.hpp"
#include "nightsky/protocol/slip.hpp"

namespace nightsky::nsp {

std::string_view to_string(ParseError e) noexcept {
  switch (e) {
    case ParseError::too_short:
      return "too_short";
    case ParseError::crc_mismatch:
      return "crc_mismatch";
    case ParseError::oversize:
      return "oversize";
  }
  return "unknown";
}

void encode_message_append(const MessageView& m, std::vector<std::uint8_t>& out) {
  // Unescaped message first (the CRC covers addresses, MCF and data), then SLIP-escape it.
  std::vector<std::uint8_t> raw;
  raw.reserve(kMinMessageBytes + m.data.size());
  raw.push_back(m.dst);
  raw.push_back(m.src);
  raw.push_back(m.mcf);
  raw.insert(raw.end(), m.data.begin(), m.data.end());
  const std::uint16_t crc = crc16_mcrf4xx(raw);
  std::array<std::uint8_t, kCrcBytes> crc_le{};
  le::store_u16(crc_le.data(), crc);
  raw.insert(raw.end(), crc_le.begin(), crc_le.end());
  slip_encode_append(raw, out);
}

std::vector<std::uint8_t> encode_message(const MessageView& m) {
  std::vector<std::uint8_t> out;
  encode_message_append(m, out);
  return out;
}

std::vector<std::uint8_t> encode_message(const Message& m) {
  return encode_message(MessageView{m.dst, m.src, m.mcf, m.data});
}

Expected<MessageView, ParseError> parse_message_view(std::span<const std::uint8_t> unescaped,
                                                     std::size_t max_data_bytes) noexcept {
  if (unescaped.size() < kMinMessageBytes) return Unexpected{ParseError::too_short};
  const std::size_t data_bytes = unescaped.size() - kMinMessageBytes;
  if (data_bytes > max_data_bytes) return Unexpected{ParseError::oversize};
  const std::size_t body_bytes = unescaped.size() - kCrcBytes;
  const std::uint16_t sent = le::load_u16(unescaped.data() + body_bytes);
  if (crc16_mcrf4xx(unescaped.first(body_bytes)) != sent) {
    return Unexpected{ParseError::crc_mismatch};
  }
  return MessageView{unescaped[0], unescaped[1], unescaped[2],
                     unescaped.subspan(kHeaderBytes, data_bytes)};
}

Expected<Message, ParseError> parse_message(std::span<const std::uint8_t> unescaped,
                                            std::size_t max_data_bytes) {
  auto v = parse_message_view(unescaped, max_data_bytes);
  if (!v) return Unexpected{v.error()};
  return v->to_message();
}

namespace {
Message request(const ProtocolConfig& cfg, std::uint8_t command) {
  return Message{cfg.tracker_address, cfg.host_address, make_mcf(command, /*poll=*/true), {}};
}
}  // namespace

Message make_ping_request(const ProtocolConfig& cfg) {
  return request(cfg, kCmdPing);
}

Message make_init_request(const ProtocolConfig& cfg, std::uint32_t application_address) {
  Message m = request(cfg, kCmdInit);
  m.data.resize(4);
  le::store_u32(m.data.data(), application_address);
  return m;
}

Message make_init_request(const ProtocolConfig& cfg) {
  return make_init_request(cfg, cfg.init_address);
}

Message make_combination_request(const ProtocolConfig& cfg, std::uint8_t go_flags,
                                 std::uint32_t selection) {
  Message m = request(cfg, kCmdCombination);
  std::array<std::uint8_t, 4> sel{};
  le::store_u32(sel.data(), selection);
  m.data.push_back(go_flags);
  for (std::size_t i = 0; i < kSelectionWireBytes; ++i) m.data.push_back(sel[i]);
  return m;
}

Message make_combination_request(const ProtocolConfig& cfg) {
  return make_combination_request(cfg, cfg.go_flags, cfg.selection);
}

Message make_read_result_request(const ProtocolConfig& cfg, std::uint16_t address,
                                 std::uint16_t length) {
  Message m = request(cfg, kCmdReadResult);
  m.data = {static_cast<std::uint8_t>(address & 0xFF), static_cast<std::uint8_t>(address >> 8),
            static_cast<std::uint8_t>(length & 0xFF), static_cast<std::uint8_t>(length >> 8)};
  return m;
}

std::vector<std::uint8_t> make_reply(const ProtocolConfig& cfg, std::uint8_t command, bool ack,
                                     bool final_frame, std::span<const std::uint8_t> data) {
  return encode_message(MessageView{cfg.host_address, cfg.tracker_address,
                                    make_mcf(command, final_frame, ack), data});
}

std::vector<std::uint8_t> make_ping_reply(const ProtocolConfig& cfg, std::string_view ident) {
  if (ident.size() > cfg.max_data_bytes) ident = ident.substr(0, cfg.max_data_bytes);
  const auto* p = reinterpret_cast<const std::uint8_t*>(ident.data());
  return make_reply(cfg, kCmdPing, /*ack=*/true, /*final_frame=*/true, {p, ident.size()});
}

std::vector<std::uint8_t> make_init_reply(const ProtocolConfig& cfg, bool ack) {
  return make_reply(cfg, kCmdInit, ack, /*final_frame=*/true, {});
}

}  // namespace nightsky::nsp
