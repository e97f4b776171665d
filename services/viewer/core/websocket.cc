#include "services/viewer/core/websocket.h"

#include <openssl/evp.h>

#include <algorithm>
#include <cctype>

#include "services/viewer/core/foxglove_schema.h"

namespace aurora::viewer {
namespace {

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::string Trim(const std::string& s) {
  const size_t b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return "";
  const size_t e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

std::vector<std::string> SplitTokens(const std::string& s) {
  std::vector<std::string> out;
  size_t at = 0;
  while (at <= s.size()) {
    const size_t comma = std::min(s.find(',', at), s.size());
    const std::string t = Trim(s.substr(at, comma - at));
    if (!t.empty()) out.push_back(t);
    at = comma + 1;
  }
  return out;
}

bool IsControl(WsOpcode op) { return static_cast<uint8_t>(op) >= 0x8; }

}  // namespace

bool HttpRequest::Has(const std::string& name, const std::string& token) const {
  const auto it = headers.find(name);
  if (it == headers.end()) return false;
  for (const std::string& t : SplitTokens(it->second)) {
    if (Lower(t) == Lower(token)) return true;
  }
  return false;
}

ParseStatus ParseHttpRequest(const std::string& buffer, HttpRequest* request, size_t* consumed,
                             std::string* error) {
  const size_t end = buffer.find("\r\n\r\n");
  if (end == std::string::npos) return ParseStatus::kIncomplete;
  *consumed = end + 4;
  *request = HttpRequest{};
  size_t at = 0;
  bool first = true;
  while (at < end) {
    size_t eol = buffer.find("\r\n", at);
    if (eol == std::string::npos || eol > end) eol = end;
    const std::string line = buffer.substr(at, eol - at);
    at = eol + 2;
    if (first) {
      first = false;
      const size_t s1 = line.find(' ');
      const size_t s2 = s1 == std::string::npos ? s1 : line.find(' ', s1 + 1);
      if (s2 == std::string::npos) {
        *error = "bad request line '" + line.substr(0, 80) + "'";
        return ParseStatus::kBad;
      }
      request->method = line.substr(0, s1);
      request->target = line.substr(s1 + 1, s2 - s1 - 1);
      request->version = line.substr(s2 + 1);
      if (request->version.rfind("HTTP/1.", 0) != 0) {
        *error = "not HTTP/1.x: '" + request->version.substr(0, 20) + "'";
        return ParseStatus::kBad;
      }
      continue;
    }
    const size_t colon = line.find(':');
    if (colon == std::string::npos || colon == 0) {
      *error = "bad header line '" + line.substr(0, 80) + "'";
      return ParseStatus::kBad;
    }
    std::string& value = request->headers[Lower(Trim(line.substr(0, colon)))];
    const std::string v = Trim(line.substr(colon + 1));
    value = value.empty() ? v : value + ", " + v;  // repeated headers join (RFC 7230 §3.2.2)
  }
  if (first) {
    *error = "empty request";
    return ParseStatus::kBad;
  }
  return ParseStatus::kComplete;
}

std::string WebSocketAccept(const std::string& key) {
  const std::string input = key + "258EAFA5-E914-47DA-95CA-C5AB0DC85B11";
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int length = 0;
  EVP_Digest(input.data(), input.size(), digest, &length, EVP_sha1(), nullptr);
  return Base64Encode(std::string(reinterpret_cast<const char*>(digest), length));
}

std::string ChooseSubprotocol(const std::string& offered,
                              const std::vector<std::string>& supported) {
  for (const std::string& t : SplitTokens(offered)) {
    if (std::find(supported.begin(), supported.end(), t) != supported.end()) return t;
  }
  return "";
}

namespace {

// A final frame's head: FIN and the opcode, the mask bit and the payload length (7, 16 or 64
// bits).
std::string FrameHead(WsOpcode opcode, uint64_t n, bool masked) {
  std::string f;
  f.push_back(static_cast<char>(0x80 | static_cast<uint8_t>(opcode)));
  const uint8_t mask_bit = masked ? 0x80 : 0;
  if (n < 126) {
    f.push_back(static_cast<char>(mask_bit | n));
  } else if (n <= 0xffff) {
    f.push_back(static_cast<char>(mask_bit | 126));
    f.push_back(static_cast<char>(n >> 8));
    f.push_back(static_cast<char>(n & 0xff));
  } else {
    f.push_back(static_cast<char>(mask_bit | 127));
    for (int i = 7; i >= 0; --i) f.push_back(static_cast<char>((n >> (8 * i)) & 0xff));
  }
  return f;
}

}  // namespace

std::string EncodeFrame(WsOpcode opcode, const std::string& payload) {
  std::string f = FrameHead(opcode, payload.size(), /*masked=*/false);
  f.reserve(f.size() + payload.size());
  f.append(payload);
  return f;
}

std::string EncodeMaskedFrame(WsOpcode opcode, const std::string& payload,
                              const std::array<uint8_t, 4>& mask) {
  std::string f = FrameHead(opcode, payload.size(), /*masked=*/true);
  f.reserve(f.size() + 4 + payload.size());
  for (const uint8_t m : mask) f.push_back(static_cast<char>(m));
  for (size_t i = 0; i < payload.size(); ++i) {
    f.push_back(static_cast<char>(static_cast<uint8_t>(payload[i]) ^ mask[i % 4]));
  }
  return f;
}

std::string EncodeCloseFrame(uint16_t code, const std::string& reason) {
  std::string p;
  p.push_back(static_cast<char>(code >> 8));
  p.push_back(static_cast<char>(code & 0xff));
  p.append(reason.substr(0, 123));
  return EncodeFrame(WsOpcode::kClose, p);
}

bool FrameDecoder::Feed(const char* data, size_t size, std::vector<Message>* out) {
  if (!error_.empty()) return false;
  buffer_.append(data, size);
  size_t at = 0;
  auto fail = [&](const std::string& why) {
    error_ = why;
    buffer_.clear();
    return false;
  };
  while (true) {
    const size_t left = buffer_.size() - at;
    if (left < 2) break;
    const auto* b = reinterpret_cast<const uint8_t*>(buffer_.data() + at);
    const bool fin = (b[0] & 0x80) != 0;
    if ((b[0] & 0x70) != 0) return fail("reserved bits set (no extension was negotiated)");
    const uint8_t op = b[0] & 0x0f;
    if (!(op <= 0x2 || (op >= 0x8 && op <= 0xA))) {
      return fail("unknown frame opcode " + std::to_string(op));
    }
    const auto opcode = static_cast<WsOpcode>(op);
    if ((b[1] & 0x80) == 0) return fail("an unmasked client frame (RFC 6455 §5.1)");
    uint64_t n = b[1] & 0x7f;
    size_t head = 2;
    if (n == 126) {
      if (left < 4) break;
      n = (static_cast<uint64_t>(b[2]) << 8) | b[3];
      head = 4;
    } else if (n == 127) {
      if (left < 10) break;
      n = 0;
      for (int i = 0; i < 8; ++i) n = (n << 8) | b[2 + i];
      head = 10;
    }
    if (IsControl(opcode) && (!fin || n > 125)) {
      return fail("a fragmented or over-long control frame");
    }
    const size_t pending = in_message_ ? message_.size() : 0;
    if (n > max_message_bytes_ || pending + n > max_message_bytes_) {
      return fail("a message over " + std::to_string(max_message_bytes_) + " bytes");
    }
    if (left < head + 4 + n) break;
    const uint8_t* mask = b + head;
    std::string payload(reinterpret_cast<const char*>(b + head + 4), static_cast<size_t>(n));
    for (size_t i = 0; i < payload.size(); ++i)
      payload[i] = static_cast<char>(payload[i] ^ mask[i % 4]);
    at += head + 4 + static_cast<size_t>(n);

    if (IsControl(opcode)) {
      out->push_back({opcode, std::move(payload)});
      continue;
    }
    if (opcode == WsOpcode::kContinuation) {
      if (!in_message_) return fail("a continuation frame outside a message");
      message_.append(payload);
    } else {
      if (in_message_) return fail("a new message inside a fragmented one");
      message_ = std::move(payload);
      message_opcode_ = opcode;
      in_message_ = true;
    }
    if (fin) {
      out->push_back({message_opcode_, std::move(message_)});
      message_.clear();
      in_message_ = false;
    }
  }
  buffer_.erase(0, at);
  return true;
}

}  // namespace aurora::viewer
