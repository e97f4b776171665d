#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace aurora::viewer {

// RFC 6455 on a byte stream, written here (why not websocketpp: its asio transport queues
// without a bound and runs its own loop; the viewer needs a per-client queue that drops the
// oldest frame, and one poll loop it owns): the HTTP upgrade handshake and the frame codec.

// The head of an HTTP/1.1 request; header names lower-cased.
struct HttpRequest {
  std::string method, target, version;
  std::map<std::string, std::string> headers;
  bool Has(const std::string& name, const std::string& token) const;  // comma-separated, no case
};

enum class ParseStatus { kIncomplete, kComplete, kBad };

// Parses a request head from the start of `buffer` (up to the blank line); `consumed` gets its
// length. kBad: `error` says what is wrong.
ParseStatus ParseHttpRequest(const std::string& buffer, HttpRequest* request, size_t* consumed,
                             std::string* error);

// Sec-WebSocket-Accept for a client's Sec-WebSocket-Key (SHA-1 + base64, RFC 6455 §4.2.2).
std::string WebSocketAccept(const std::string& key);

// The first subprotocol the client offered (Sec-WebSocket-Protocol, in its order) that is in
// `supported`; "" when none.
std::string ChooseSubprotocol(const std::string& offered,
                              const std::vector<std::string>& supported);

enum class WsOpcode : uint8_t {
  kContinuation = 0x0,
  kText = 0x1,
  kBinary = 0x2,
  kClose = 0x8,
  kPing = 0x9,
  kPong = 0xA,
};

// One unmasked, final server frame.
std::string EncodeFrame(WsOpcode opcode, const std::string& payload);
// One final client frame, masked with `mask` (the test and bench clients'; any opcode value,
// a reserved one included, is sent as given).
std::string EncodeMaskedFrame(WsOpcode opcode, const std::string& payload,
                              const std::array<uint8_t, 4>& mask);
std::string EncodeCloseFrame(uint16_t code, const std::string& reason);

// Client frames in, whole messages out: unmasks, reassembles fragments, answers nothing itself.
// A protocol violation (an unmasked frame, reserved bits, an unknown opcode, a fragmented or
// long control frame, a message over the bound) stops the decoder with a reason.
class FrameDecoder {
 public:
  struct Message {
    WsOpcode opcode;
    std::string payload;
  };

  explicit FrameDecoder(size_t max_message_bytes) : max_message_bytes_(max_message_bytes) {}

  // Appends the messages completed by `data` to `out`; false on a violation (see error()).
  bool Feed(const char* data, size_t size, std::vector<Message>* out);
  const std::string& error() const { return error_; }

 private:
  size_t max_message_bytes_;
  std::string buffer_;
  std::string message_;  // a fragmented text/binary message so far
  WsOpcode message_opcode_ = WsOpcode::kContinuation;
  bool in_message_ = false;
  std::string error_;
};

}  // namespace aurora::viewer
