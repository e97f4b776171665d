#pragma once

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>

#include "services/viewer/core/websocket.h"

namespace aurora::viewer::testing {

using Json = nlohmann::json;

// A blocking TCP client speaking just enough WebSocket for the tests (masked frames out,
// unmasked frames in), every read bounded by a timeout.
class Client {
 public:
  explicit Client(int port) {
    fd_ = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<uint16_t>(port));
    inet_pton(AF_INET, "127.0.0.1", &a.sin_addr);
    connected_ = connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof(a)) == 0;
  }
  ~Client() { Close(); }
  void Close() {
    if (fd_ >= 0) close(fd_);
    fd_ = -1;
  }
  bool connected() const { return connected_; }
  void Send(const std::string& s) {
    ASSERT_EQ(send(fd_, s.data(), s.size(), MSG_NOSIGNAL), static_cast<ssize_t>(s.size()));
  }
  // Reads until `pred(buffer)` or the timeout; returns the buffer.
  bool ReadUntil(const std::function<bool(const std::string&)>& pred, double timeout_s = 3) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (!pred(in_)) {
      const int left = static_cast<int>(std::chrono::duration_cast<std::chrono::milliseconds>(
                                            end - std::chrono::steady_clock::now())
                                            .count());
      if (left <= 0) return false;
      pollfd p{fd_, POLLIN, 0};
      if (poll(&p, 1, left) <= 0) return false;
      char buf[65536];
      const ssize_t n = recv(fd_, buf, sizeof(buf), 0);
      if (n <= 0) return pred(in_);
      in_.append(buf, static_cast<size_t>(n));
    }
    return true;
  }
  bool Handshake(const std::string& protocol) {
    Send(
        "GET / HTTP/1.1\r\nHost: x\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
        "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n"
        "Sec-WebSocket-Protocol: " +
        protocol + "\r\n\r\n");
    if (!ReadUntil([](const std::string& b) { return b.find("\r\n\r\n") != std::string::npos; }))
      return false;
    const size_t end = in_.find("\r\n\r\n");
    head_ = in_.substr(0, end);
    in_.erase(0, end + 4);
    return head_.rfind("HTTP/1.1 101", 0) == 0;
  }
  const std::string& head() const { return head_; }
  const std::string& raw() const { return in_; }
  void SendText(const std::string& t, uint8_t opcode = 0x1) {
    Send(viewer::EncodeMaskedFrame(static_cast<viewer::WsOpcode>(opcode), t, {1, 2, 3, 4}));
  }
  // The next whole server frame: (opcode, payload); false on timeout.
  bool NextFrame(uint8_t* opcode, std::string* payload, double timeout_s = 3) {
    size_t need = 0;
    auto whole = [&](const std::string& b) {
      if (b.size() < 2) return false;
      uint64_t n = static_cast<uint8_t>(b[1]) & 0x7f;
      size_t h = 2;
      if (n == 126) {
        if (b.size() < 4) return false;
        n = (static_cast<uint64_t>(static_cast<uint8_t>(b[2])) << 8) | static_cast<uint8_t>(b[3]);
        h = 4;
      } else if (n == 127) {
        if (b.size() < 10) return false;
        n = 0;
        for (int i = 0; i < 8; ++i) n = (n << 8) | static_cast<uint8_t>(b[2 + i]);
        h = 10;
      }
      need = h + n;
      return b.size() >= need;
    };
    if (!ReadUntil(whole, timeout_s)) return false;
    *opcode = static_cast<uint8_t>(in_[0]) & 0x0f;
    const uint8_t l = static_cast<uint8_t>(in_[1]) & 0x7f;
    const size_t head = l == 126 ? 4 : l == 127 ? 10 : 2;
    *payload = in_.substr(head, need - head);
    in_.erase(0, need);
    return true;
  }
  // The next text frame parsed as JSON (binary frames before it are skipped).
  Json NextJson(double timeout_s = 3) {
    uint8_t op = 0;
    std::string p;
    while (NextFrame(&op, &p, timeout_s)) {
      if (op == 0x1) return Json::parse(p);
    }
    return Json();
  }
  int fd() const { return fd_; }

 private:
  int fd_ = -1;
  bool connected_ = false;
  std::string in_, head_;
};

}  // namespace aurora::viewer::testing
