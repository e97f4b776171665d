#include "services/viewer/core/websocket.h"

#include <gtest/gtest.h>

namespace aurora::viewer {
namespace {

// A client frame: masked with `mask`, FIN as given.
std::string ClientFrame(uint8_t opcode, const std::string& payload, bool fin = true,
                        const std::string& mask = "abcd") {
  std::string f;
  f.push_back(static_cast<char>((fin ? 0x80 : 0) | opcode));
  const size_t n = payload.size();
  if (n < 126) {
    f.push_back(static_cast<char>(0x80 | n));
  } else if (n <= 0xffff) {
    f.push_back(static_cast<char>(0x80 | 126));
    f.push_back(static_cast<char>(n >> 8));
    f.push_back(static_cast<char>(n & 0xff));
  } else {
    f.push_back(static_cast<char>(0x80 | 127));
    for (int i = 7; i >= 0; --i)
      f.push_back(static_cast<char>((static_cast<uint64_t>(n) >> (8 * i)) & 0xff));
  }
  f += mask;
  for (size_t i = 0; i < n; ++i) f.push_back(static_cast<char>(payload[i] ^ mask[i % 4]));
  return f;
}

TEST(WebSocketTest, AcceptKeyIsTheRfcExample) {
  // RFC 6455 §1.3.
  EXPECT_EQ(WebSocketAccept("dGhlIHNhbXBsZSBub25jZQ=="), "s3pPLMBiTxaQ9kYGzzhZRbK+xOo=");
}

TEST(WebSocketTest, SubprotocolIsTheFirstOfferedThatIsSupported) {
  const std::vector<std::string> ours = {"foxglove.websocket.v1", "foxglove.sdk.v1"};
  EXPECT_EQ(ChooseSubprotocol("foxglove.sdk.v1", ours), "foxglove.sdk.v1");
  EXPECT_EQ(ChooseSubprotocol("x, foxglove.websocket.v1 ,foxglove.sdk.v1", ours),
            "foxglove.websocket.v1");
  EXPECT_EQ(ChooseSubprotocol("chat, superchat", ours), "");
  EXPECT_EQ(ChooseSubprotocol("", ours), "");
}

TEST(WebSocketTest, ParsesARequestHeadAndSaysWhatIsMissingOrBad) {
  HttpRequest r;
  size_t used = 0;
  std::string error;
  const std::string head =
      "GET /x HTTP/1.1\r\nHost: a\r\nUpgrade: WebSocket\r\nConnection: keep-alive, Upgrade\r\n\r\n";
  EXPECT_EQ(ParseHttpRequest(head.substr(0, 20), &r, &used, &error), ParseStatus::kIncomplete);
  ASSERT_EQ(ParseHttpRequest(head + "rest", &r, &used, &error), ParseStatus::kComplete);
  EXPECT_EQ(used, head.size());
  EXPECT_EQ(r.method, "GET");
  EXPECT_EQ(r.target, "/x");
  EXPECT_TRUE(r.Has("upgrade", "websocket"));
  EXPECT_TRUE(r.Has("connection", "upgrade"));
  EXPECT_EQ(ParseHttpRequest("garbage\r\n\r\n", &r, &used, &error), ParseStatus::kBad);
  EXPECT_NE(error.find("bad request line"), std::string::npos);
  EXPECT_EQ(ParseHttpRequest("GET / SPDY/3\r\n\r\n", &r, &used, &error), ParseStatus::kBad);
  EXPECT_EQ(ParseHttpRequest("GET / HTTP/1.1\r\nno colon\r\n\r\n", &r, &used, &error),
            ParseStatus::kBad);
  EXPECT_NE(error.find("bad header line"), std::string::npos);
}

TEST(WebSocketTest, ServerFramesCarryTheirLengthInEachForm) {
  for (size_t n : {0u, 125u, 126u, 65535u, 65536u}) {
    const std::string f = EncodeFrame(WsOpcode::kBinary, std::string(n, 'x'));
    EXPECT_EQ(static_cast<uint8_t>(f[0]), 0x82);
    const size_t head = n < 126 ? 2 : n <= 0xffff ? 4 : 10;
    ASSERT_EQ(f.size(), head + n) << n;
    EXPECT_EQ(static_cast<uint8_t>(f[1]) & 0x80, 0) << "server frames are not masked";
  }
}

// The test and bench clients' encoder against this file's own, and through the decoder.
TEST(WebSocketTest, MaskedClientFramesCarryTheirLengthInEachFormAndDecode) {
  for (size_t n : {0u, 125u, 126u, 65535u, 65536u}) {
    std::string payload(n, 'x');
    for (size_t i = 0; i < n; ++i) payload[i] = static_cast<char>('a' + i % 26);
    const std::string f = EncodeMaskedFrame(WsOpcode::kText, payload, {'w', 'x', 'y', 'z'});
    EXPECT_EQ(f, ClientFrame(0x1, payload, true, "wxyz")) << n;
    FrameDecoder d(1 << 20);
    std::vector<FrameDecoder::Message> out;
    ASSERT_TRUE(d.Feed(f.data(), f.size(), &out)) << d.error();
    ASSERT_EQ(out.size(), 1u) << n;
    EXPECT_EQ(out[0].payload, payload);
  }
}

TEST(WebSocketTest, DecoderUnmasksReassemblesAndPassesControlFramesBetweenFragments) {
  FrameDecoder d(1 << 20);
  std::vector<FrameDecoder::Message> out;
  const std::string big(70000, 'q');
  const std::string bytes = ClientFrame(0x1, "hel", false) + ClientFrame(0x9, "p") +
                            ClientFrame(0x0, "lo", true) + ClientFrame(0x2, big);
  // Fed one byte at a time: nothing depends on how TCP splits it.
  for (char c : bytes) ASSERT_TRUE(d.Feed(&c, 1, &out)) << d.error();
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(out[0].opcode, WsOpcode::kPing);
  EXPECT_EQ(out[0].payload, "p");
  EXPECT_EQ(out[1].opcode, WsOpcode::kText);
  EXPECT_EQ(out[1].payload, "hello");
  EXPECT_EQ(out[2].opcode, WsOpcode::kBinary);
  EXPECT_EQ(out[2].payload, big);
}

TEST(WebSocketTest, DecoderRefusesEachViolationWithAReason) {
  struct Case {
    std::string bytes, reason;
  };
  std::string unmasked = ClientFrame(0x1, "hi");
  unmasked[1] = static_cast<char>(unmasked[1] & 0x7f);
  unmasked.erase(2, 4);
  std::string reserved = ClientFrame(0x1, "hi");
  reserved[0] = static_cast<char>(reserved[0] | 0x40);
  const std::vector<Case> cases = {
      {unmasked, "unmasked"},
      {reserved, "reserved bits"},
      {ClientFrame(0x3, "x"), "unknown frame opcode 3"},
      {ClientFrame(0x9, std::string(126, 'p')), "control frame"},
      {ClientFrame(0x8, "", false), "control frame"},
      {ClientFrame(0x0, "x"), "continuation frame outside"},
      {ClientFrame(0x1, "a", false) + ClientFrame(0x1, "b"), "new message inside"},
      {ClientFrame(0x2, std::string(2000, 'z')), "over 1024 bytes"},
      {ClientFrame(0x1, std::string(600, 'a'), false) + ClientFrame(0x0, std::string(600, 'b')),
       "over 1024 bytes"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.reason);
    FrameDecoder d(1024);
    std::vector<FrameDecoder::Message> out;
    EXPECT_FALSE(d.Feed(c.bytes.data(), c.bytes.size(), &out));
    EXPECT_NE(d.error().find(c.reason), std::string::npos) << d.error();
    EXPECT_FALSE(d.Feed("x", 1, &out)) << "a stopped decoder stays stopped";
  }
}

TEST(WebSocketTest, AnOverlongLengthIsRefusedBeforeItsPayloadArrives) {
  FrameDecoder d(1024);
  std::string head = {static_cast<char>(0x82), static_cast<char>(0xff)};
  for (int i = 0; i < 8; ++i) head.push_back(static_cast<char>(0x7f));  // 2^63-ish bytes
  std::vector<FrameDecoder::Message> out;
  EXPECT_FALSE(d.Feed(head.data(), head.size(), &out));
}

}  // namespace
}  // namespace aurora::viewer
