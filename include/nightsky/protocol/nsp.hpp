// NSP messages (st16-protocol.md "Message"): destination, source, MCF, data, CRC-16/MCRF4XX
// little-endian, carried in one SLIP frame. No length field: the frame gives the length.
#pragma once

#include "nightsky/protocol/layer.hpp"

#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "nightsky/core/result.hpp"
#include "nightsky/protocol/protocol_config.hpp"

namespace nightsky::nsp {

/// One NSP message, owning its data.
struct Message {
  std::uint8_t dst = 0;  ///< destination address
  std::uint8_t src = 0;  ///< source address
  std::uint8_t mcf = 0;  ///< message control field: P, B, A bits and the command code
  std::vector<std::uint8_t> data;
};

/// One NSP message viewing the frame it was parsed from (valid while that frame is).
struct MessageView {
  std::uint8_t dst = 0;
  std::uint8_t src = 0;
  std::uint8_t mcf = 0;
  std::span<const std::uint8_t> data;

  Message to_message() const { return Message{dst, src, mcf, {data.begin(), data.end()}}; }
};

enum class ParseError : std::uint8_t {
  too_short,     ///< fewer than header + CRC bytes
  crc_mismatch,  ///< CRC over bytes 0 .. n-3 differs from bytes n-2, n-1
  oversize,      ///< data longer than the configured maximum (public drivers: 2048)
};

std::string_view to_string(ParseError e) noexcept;

/// The longest unescaped frame for a given data limit: header + data + CRC.
constexpr std::size_t max_message_bytes(std::size_t max_data_bytes) noexcept {
  return kHeaderBytes + max_data_bytes + kCrcBytes;
}

// MCF fields (st16-protocol.md "Message": 0x80 P, 0x40 B, 0x20 A, low 5 bits command).
constexpr std::uint8_t mcf_command(std::uint8_t mcf) noexcept {
  return static_cast<std::uint8_t>(mcf & kMcfCommandMask);
}
constexpr bool mcf_poll(std::uint8_t mcf) noexcept {
  return (mcf & kMcfPoll) != 0;
}
constexpr bool mcf_ack(std::uint8_t mcf) noexcept {
  return (mcf & kMcfAck) != 0;
}
constexpr bool mcf_b(std::uint8_t mcf) noexcept {
  return (mcf & kMcfB) != 0;
}
constexpr std::uint8_t make_mcf(std::uint8_t command, bool poll, bool ack = false) noexcept {
  return static_cast<std::uint8_t>((command & kMcfCommandMask) | (poll ? kMcfPoll : 0U) |
                                   (ack ? kMcfAck : 0U));
}

/// Appends the wire bytes of a message (CRC appended little-endian, then SLIP) to out.
void encode_message_append(const MessageView& m, std::vector<std::uint8_t>& out);
std::vector<std::uint8_t> encode_message(const MessageView& m);
std::vector<std::uint8_t> encode_message(const Message& m);

/// Parses one unescaped SLIP frame. The view points into `unescaped`; no allocation.
Expected<MessageView, ParseError> parse_message_view(std::span<const std::uint8_t> unescaped,
                                                     std::size_t max_data_bytes) noexcept;
/// As parse_message_view, copying the data.
Expected<Message, ParseError> parse_message(std::span<const std::uint8_t> unescaped,
                                            std::size_t max_data_bytes);

// Host requests (host_address -> tracker_address, P set: a reply is wanted).
Message make_ping_request(const ProtocolConfig& cfg);
/// INIT with a u32 LE application start address (public drivers: 0x00002000, cfg.init_address).
Message make_init_request(const ProtocolConfig& cfg, std::uint32_t application_address);
Message make_init_request(const ProtocolConfig& cfg);
/// COMBINATION: GO flags, then the low 3 bytes (LE) of the selection (higher bits are not sent).
Message make_combination_request(const ProtocolConfig& cfg, std::uint8_t go_flags,
                                 std::uint32_t selection);
/// COMBINATION with cfg.go_flags and cfg.selection.
Message make_combination_request(const ProtocolConfig& cfg);
/// READ_RESULT (kReadResultRequestBytes): u16 LE image address, u16 LE length.
Message make_read_result_request(const ProtocolConfig& cfg, std::uint16_t address,
                                 std::uint16_t length);

// Tracker replies, for the simulator (tracker_address -> host_address; a reply swaps the
// addresses and echoes the command code; A set = ACK; P set on the final frame).
/// Wire bytes of one reply frame.
std::vector<std::uint8_t> make_reply(const ProtocolConfig& cfg, std::uint8_t command, bool ack,
                                     bool final_frame, std::span<const std::uint8_t> data);
/// PING reply: ACK, final, the ASCII identification string as data (cut to cfg.max_data_bytes).
std::vector<std::uint8_t> make_ping_reply(const ProtocolConfig& cfg, std::string_view ident);
/// INIT reply: final, no data; ACK unless ack is false.
std::vector<std::uint8_t> make_init_reply(const ProtocolConfig& cfg, bool ack = true);

}  // namespace nightsky::nsp
