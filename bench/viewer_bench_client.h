#pragma once

// A WebSocket client for `aurora bench realtime --view`: it connects to the viewer, subscribes
// to every advertised channel and reads everything on a thread of its own, as a Foxglove
// client that keeps up would.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "services/viewer/core/websocket.h"

namespace aurora::viewer {

class BenchClient {
 public:
  explicit BenchClient(int port) : thread_([this, port] { Run(port); }) {}
  ~BenchClient() {
    stop_ = true;
    thread_.join();
  }
  double bytes_read() const { return static_cast<double>(bytes_); }

 private:
  void SendText(int fd, const std::string& t) {
    const std::string f = aurora::viewer::EncodeMaskedFrame(aurora::viewer::WsOpcode::kText, t,
                                                            {0, 0, 0, 0});  // a zero mask
    [[maybe_unused]] ssize_t n = send(fd, f.data(), f.size(), MSG_NOSIGNAL);
  }

  void Run(int port) {
    const int fd = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<uint16_t>(port));
    inet_pton(AF_INET, "127.0.0.1", &a.sin_addr);
    if (connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)) != 0) return;
    const std::string hs =
        "GET / HTTP/1.1\r\nHost: b\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
        "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n"
        "Sec-WebSocket-Protocol: foxglove.websocket.v1\r\n\r\n";
    [[maybe_unused]] ssize_t n = send(fd, hs.data(), hs.size(), MSG_NOSIGNAL);
    std::string in;
    bool subscribed = false;
    char buf[1 << 16];
    while (!stop_) {
      pollfd p{fd, POLLIN, 0};
      if (poll(&p, 1, 100) <= 0) continue;
      const ssize_t r = recv(fd, buf, sizeof(buf), 0);
      if (r <= 0) break;
      bytes_ += r;
      if (subscribed) continue;
      in.append(buf, static_cast<size_t>(r));
      // The advertise message: a text frame holding "advertise" after the 101 response.
      const size_t at = in.find("{\"channels\"");
      const size_t end = in.find("\"op\":\"advertise\"}");
      if (at == std::string::npos || end == std::string::npos) continue;
      const auto adv = nlohmann::json::parse(in.substr(at, end + 17 - at), nullptr, false);
      if (adv.is_discarded()) continue;
      nlohmann::json subs = nlohmann::json::array();
      for (const auto& c : adv["channels"])
        subs.push_back({{"id", c["id"]}, {"channelId", c["id"]}});
      SendText(fd, nlohmann::json{{"op", "subscribe"}, {"subscriptions", subs}}.dump());
      subscribed = true;
    }
    close(fd);
  }

  std::atomic<bool> stop_{false};
  std::atomic<int64_t> bytes_{0};
  std::thread thread_;
};

}  // namespace aurora::viewer
