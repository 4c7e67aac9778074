// The console's HTTP and WebSocket server over real sockets on 127.0.0.1 (port 0): its files,
// who may reach it (Host, token, Origin, max_clients), the pages' outboxes (newest pose per
// stream, a page too far behind disconnected) and a prompt stop.
#include "web/web_server.h"

#include <gtest/gtest.h>

#include <condition_variable>
#include <filesystem>
#include <functional>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "msgs/runtime/logging.h"
#include "tests/support/temp_dir.h"
#include "tests/web/web_client.h"

namespace kinema::web {
namespace {

using kinema::testing::TempDir;
using nlohmann::json;
using std::chrono::milliseconds;
using std::chrono::seconds;
using testing::Headers;
using testing::Http;
using testing::HttpResponse;
using testing::WsClient;
using testing::WsMessage;
using testing::WsOptions;
using Clock = std::chrono::steady_clock;

constexpr char kIndex[] = "<!doctype html><title>kinema</title>\n";
constexpr char kScript[] = "console.log('kinema');\n";
constexpr char kToken[] = "0123456789abcdef-test-token";

// Waits until `done` holds, or `timeout` passes; returns whether it held.
bool WaitFor(const std::function<bool()>& done, milliseconds timeout = seconds(3)) {
  const Clock::time_point deadline = Clock::now() + timeout;
  while (!done()) {
    if (Clock::now() >= deadline) return false;
    std::this_thread::sleep_for(milliseconds(2));
  }
  return true;
}

// A pose message of `key`, `bytes` long, whose first 4 bytes hold `index`.
PageMessage Pose(const std::string& key, uint32_t index, size_t bytes = 64) {
  std::string data(bytes, '\0');
  std::memcpy(data.data(), &index, sizeof index);
  return Binary(std::move(data), key);
}
WsOptions At(const std::string& target, const Headers& headers = {}, int receive_buffer = 0) {
  WsOptions options;
  options.target = target;
  options.headers = headers;
  options.receive_buffer_bytes = receive_buffer;
  return options;
}

uint32_t IndexOf(const std::string& data) {
  uint32_t index = 0;
  std::memcpy(&index, data.data(), sizeof index);
  return index;
}

class WebServerTest : public ::testing::Test {
 protected:
  WebServerTest() : root_("kinema-web-root") {
    root_.Write("index.html", kIndex);
    std::filesystem::create_directories(root_.path() + "/js");
    root_.Write("js/app.js", kScript);
  }

  // A server on a free port serving root_, welcoming each page with welcome_ and recording
  // what pages send.
  std::unique_ptr<WebServer> Serve(WebServerOptions options = {}) {
    options.root = root_.path();
    options.port = 0;
    auto server = std::make_unique<WebServer>(
        options, [this] { return welcome_; },
        [this](WebServer::SessionId session, const std::string& text) {
          std::lock_guard<std::mutex> lock(mutex_);
          texts_.emplace_back(session, text);
          got_text_.notify_all();
        },
        log_);
    server->Start();
    EXPECT_GT(server->port(), 0);
    return server;
  }

  // Connects a page and waits until the server counts it.
  std::unique_ptr<WsClient> Connect(const WebServer& server, WsOptions options = {}) {
    const uint64_t before = server.counters().connections;
    auto client = std::make_unique<WsClient>(server.port(), options);
    EXPECT_TRUE(client->ok()) << client->error();
    EXPECT_TRUE(WaitFor([&] { return server.counters().connections > before; }));
    return client;
  }

  TempDir root_;
  std::shared_ptr<spdlog::logger> log_ = msgs::MakeLogger("web-test", "error");
  std::vector<PageMessage> welcome_;
  std::mutex mutex_;
  std::condition_variable got_text_;
  std::vector<std::pair<WebServer::SessionId, std::string>> texts_;
};

TEST_F(WebServerTest, ServesTheFilesOfItsRootAndNothingElse) {
  const std::unique_ptr<WebServer> server = Serve();
  const int port = server->port();
  const HttpResponse index = Http(port, "GET", "/");
  ASSERT_EQ(index.status, 200) << index.error;
  EXPECT_EQ(index.body, kIndex);
  EXPECT_EQ(index.Header("Content-Type").rfind("text/html", 0), 0u) << index.Header("Content-Type");
  EXPECT_EQ(index.Header("X-Content-Type-Options"), "nosniff");
  EXPECT_EQ(Http(port, "GET", "/index.html").body, kIndex);
  const HttpResponse script = Http(port, "GET", "/js/app.js?v=3");
  EXPECT_EQ(script.status, 200);
  EXPECT_EQ(script.body, kScript);
  EXPECT_EQ(script.Header("Content-Type").rfind("text/javascript", 0), 0u);
  const HttpResponse head = Http(port, "HEAD", "/");
  EXPECT_EQ(head.status, 200);
  EXPECT_EQ(head.Header("Content-Length"), std::to_string(std::string(kIndex).size()));

  EXPECT_EQ(Http(port, "GET", "/missing").status, 404);
  EXPECT_EQ(Http(port, "GET", "/js/missing.js").status, 404);
  EXPECT_EQ(Http(port, "GET", "/../x").status, 400);
  EXPECT_EQ(Http(port, "GET", "/js/../../x").status, 400);
  EXPECT_EQ(Http(port, "GET", "/%2e%2e/x").status, 400);
  EXPECT_EQ(Http(port, "GET", "/%zz").status, 400);
  EXPECT_EQ(Http(port, "GET", "/a\\b").status, 400);
  const HttpResponse post = Http(port, "POST", "/");
  EXPECT_EQ(post.status, 405);
  EXPECT_EQ(post.Header("Allow"), "GET, HEAD");
  EXPECT_EQ(Http(port, "DELETE", "/index.html").status, 405);
  EXPECT_EQ(server->counters().http_requests, 13u);
  EXPECT_EQ(server->counters().refused, 9u);
}

TEST_F(WebServerTest, OversizedRequestsAreRefused) {
  const std::unique_ptr<WebServer> server = Serve();
  const HttpResponse big_header =
      Http(server->port(), "GET", "/", {{"X-Filler", std::string(10000, 'x')}});
  EXPECT_EQ(big_header.status, 400) << big_header.error;
  // A page's message over 64 KiB ends its connection (WebSocket close 1009).
  WsClient page(server->port());
  ASSERT_TRUE(page.ok()) << page.error();
  ASSERT_TRUE(page.SendText(std::string(70000, ' ')));
  EXPECT_FALSE(page.Read(seconds(3)).has_value());
  EXPECT_TRUE(page.closed()) << page.error();
  std::lock_guard<std::mutex> lock(mutex_);
  EXPECT_TRUE(texts_.empty());
}

TEST_F(WebServerTest, AbsolutePathsOutsideTheRootAreNotServed) {
  // "//etc/hostname" names /etc/hostname once its first "/" is taken off: never outside root.
  TempDir outside("kinema-web-outside");
  const std::string secret = outside.Write("secret.txt", "not for pages\n");
  const std::unique_ptr<WebServer> server = Serve();
  for (const std::string& target :
       std::vector<std::string>{"/" + secret, "/%2F" + secret.substr(1), "//etc/hostname"}) {
    const HttpResponse r = Http(server->port(), "GET", target);
    EXPECT_NE(r.status, 200) << target;
    EXPECT_EQ(r.body.find("not for pages"), std::string::npos) << target;
  }
}

TEST_F(WebServerTest, WithoutATokenOnlyLoopbackNamesAreServed) {
  const std::unique_ptr<WebServer> server = Serve();
  const int port = server->port();
  EXPECT_EQ(Http(port, "GET", "/", {{"Host", "evil.example"}}).status, 403);
  EXPECT_EQ(Http(port, "GET", "/", {{"Host", "evil.example:" + std::to_string(port)}}).status, 403);
  // A DNS-rebinding name that only begins like a loopback address.
  EXPECT_EQ(Http(port, "GET", "/", {{"Host", "127.0.0.1.evil.example"}}).status, 403);
  EXPECT_EQ(Http(port, "GET", "/", {{"Host", "127.0.0.1.nip.io:" + std::to_string(port)}}).status,
            403);
  EXPECT_EQ(Http(port, "GET", "/", {{"Host", "localhost:" + std::to_string(port)}}).status, 200);
  EXPECT_EQ(Http(port, "GET", "/", {{"Host", "127.0.0.1"}}).status, 200);
  EXPECT_EQ(Http(port, "GET", "/", {{"Host", "127.1.2.3:80"}}).status, 200);
  EXPECT_EQ(Http(port, "GET", "/", {{"Host", "[::1]:" + std::to_string(port)}}).status, 200);
  // The WebSocket too.
  WsClient ws(port, At("/ws", {{"Host", "evil.example"}}));
  EXPECT_FALSE(ws.ok());
  EXPECT_EQ(ws.status(), 403);
}

TEST_F(WebServerTest, WithATokenEveryRequestNeedsItAsAQueryOrACookie) {
  WebServerOptions options;
  options.token = kToken;
  const std::unique_ptr<WebServer> server = Serve(options);
  const int port = server->port();
  EXPECT_EQ(Http(port, "GET", "/").status, 403);
  EXPECT_EQ(Http(port, "GET", "/?token=wrong-token-of-some-length").status, 403);
  EXPECT_EQ(Http(port, "GET", "/?token=").status, 403);

  const HttpResponse with_token = Http(port, "GET", std::string("/?token=") + kToken);
  ASSERT_EQ(with_token.status, 200);
  EXPECT_EQ(with_token.body, kIndex);
  const std::string cookie = with_token.Header("Set-Cookie");
  EXPECT_EQ(cookie.rfind(std::string("kinema_token=") + kToken + ";", 0), 0u) << cookie;
  EXPECT_NE(cookie.find("HttpOnly"), std::string::npos) << cookie;
  EXPECT_NE(cookie.find("SameSite=Strict"), std::string::npos) << cookie;

  const Headers good_cookie = {{"Cookie", std::string("theme=dark; kinema_token=") + kToken}};
  const HttpResponse by_cookie = Http(port, "GET", "/js/app.js", good_cookie);
  EXPECT_EQ(by_cookie.status, 200);
  EXPECT_EQ(by_cookie.Header("Set-Cookie"), "") << "set once, by the query";
  EXPECT_EQ(Http(port, "GET", "/", {{"Cookie", "kinema_token=wrong-token-of-some-length"}}).status,
            403);
  // With a token the console may be reached by other names (it may listen beyond loopback).
  EXPECT_EQ(Http(port, "GET", "/", {{"Host", "robot.lab:8470"}, good_cookie[0]}).status, 200);

  // The WebSocket: refused without, accepted with the query or the cookie.
  WsClient none(port);
  EXPECT_FALSE(none.ok());
  EXPECT_EQ(none.status(), 403);
  WsClient query(port, At(std::string("/ws?token=") + kToken));
  EXPECT_TRUE(query.ok()) << query.error();
  EXPECT_EQ(query.status(), 101);
  WsClient by_cookie_ws(port, At("/ws", good_cookie));
  EXPECT_TRUE(by_cookie_ws.ok()) << by_cookie_ws.error();
}

TEST_F(WebServerTest, AWebSocketElsewhereThanWsIsNotFound) {
  const std::unique_ptr<WebServer> server = Serve();
  WsClient ws(server->port(), At("/socket"));
  EXPECT_FALSE(ws.ok());
  EXPECT_EQ(ws.status(), 404);
}

TEST_F(WebServerTest, APageGetsTheWelcomeFirstInOrderAndItsTextsReachTheTextFn) {
  welcome_ = {Text(R"({"type": "hello"})"), Binary(std::string("\x02\0\0\0", 4)),
              Text(R"({"type": "scene"})"), Binary(std::string("\x01\0\0\0", 4), "pose:")};
  const std::unique_ptr<WebServer> server = Serve();
  const std::unique_ptr<WsClient> page = Connect(*server);
  std::vector<WsMessage> got;
  for (int i = 0; i < 5; ++i) {
    // (Poses go after the messages queued before them: broadcast once the welcome is read.)
    if (i == 4) server->Broadcast({Text(R"({"type": "status"})")});
    std::optional<WsMessage> m = page->Read();
    ASSERT_TRUE(m.has_value()) << page->error();
    got.push_back(*m);
  }
  EXPECT_FALSE(got[0].binary);
  EXPECT_EQ(got[0].data, R"({"type": "hello"})");
  EXPECT_TRUE(got[1].binary);
  EXPECT_EQ(got[1].data, std::string("\x02\0\0\0", 4));
  EXPECT_EQ(got[2].data, R"({"type": "scene"})");
  EXPECT_TRUE(got[3].binary);
  EXPECT_EQ(got[3].data, std::string("\x01\0\0\0", 4));
  EXPECT_EQ(got[4].data, R"({"type": "status"})");
  EXPECT_EQ(server->counters().clients, 1u);

  ASSERT_TRUE(page->SendText(R"({"type": "ping", "id": 1})"));
  WebServer::SessionId session = 0;
  {
    std::unique_lock<std::mutex> lock(mutex_);
    ASSERT_TRUE(got_text_.wait_for(lock, seconds(3), [&] { return !texts_.empty(); }));
    EXPECT_EQ(texts_[0].second, R"({"type": "ping", "id": 1})");
    session = texts_[0].first;
  }
  // An answer to that page alone.
  const std::unique_ptr<WsClient> other = Connect(*server);
  server->Send(session, Text(R"({"type": "pong", "id": 1})"));
  const std::optional<WsMessage> pong = page->Read();
  ASSERT_TRUE(pong.has_value()) << page->error();
  EXPECT_EQ(pong->data, R"({"type": "pong", "id": 1})");
  for (size_t i = 0; i < welcome_.size(); ++i) ASSERT_TRUE(other->Read().has_value());
  server->Broadcast({Text(R"({"type": "after"})")});
  const std::optional<WsMessage> after = other->Read();
  ASSERT_TRUE(after.has_value());
  EXPECT_EQ(after->data, R"({"type": "after"})") << "the other page did not get the pong";

  // A binary message from a page is answered with an error, not passed on.
  ASSERT_TRUE(page->SendBinary("\x01\x02"));
  std::optional<WsMessage> error = page->Read();
  ASSERT_TRUE(error.has_value()) << page->error();
  if (error->data == R"({"type": "after"})") error = page->Read();
  ASSERT_TRUE(error.has_value()) << page->error();
  EXPECT_EQ(json::parse(error->data)["type"], "error");
  std::lock_guard<std::mutex> lock(mutex_);
  EXPECT_EQ(texts_.size(), 1u);
}

TEST_F(WebServerTest, AWebSocketFromAnotherSiteIsRefused) {
  const std::unique_ptr<WebServer> server = Serve();
  const int port = server->port();
  WsClient evil(port, At("/ws", {{"Origin", "http://evil.example"}}));
  EXPECT_FALSE(evil.ok());
  EXPECT_EQ(evil.status(), 403);
  WsClient other_port(port, At("/ws", {{"Origin", "http://127.0.0.1:1"}}));
  EXPECT_EQ(other_port.status(), 403);
  WsClient own(port, At("/ws", {{"Origin", "http://127.0.0.1:" + std::to_string(port)}}));
  EXPECT_TRUE(own.ok()) << own.error();
  EXPECT_EQ(own.status(), 101);

  // With a token too: the cookie of the console would go along with a cross-site request.
  WebServerOptions options;
  options.token = kToken;
  const std::unique_ptr<WebServer> with_token = Serve(options);
  WsClient cross(with_token->port(),
                 At("/ws", {{"Origin", "http://evil.example"},
                            {"Cookie", std::string("kinema_token=") + kToken}}));
  EXPECT_EQ(cross.status(), 403);
}

TEST_F(WebServerTest, MaxClientsPagesAtOnceThenServiceUnavailable) {
  WebServerOptions options;
  options.max_clients = 2;
  const std::unique_ptr<WebServer> server = Serve(options);
  std::unique_ptr<WsClient> first = Connect(*server);
  const std::unique_ptr<WsClient> second = Connect(*server);
  ASSERT_TRUE(WaitFor([&] { return server->counters().clients == 2; }));
  WsClient third(server->port());
  EXPECT_FALSE(third.ok());
  EXPECT_EQ(third.status(), 503);
  // A page that leaves makes room.
  first->Close();
  first.reset();
  ASSERT_TRUE(WaitFor([&] { return server->counters().clients == 1; }));
  WsClient fourth(server->port());
  EXPECT_TRUE(fourth.ok()) << fourth.error();
}

TEST_F(WebServerTest, ASlowPageGetsTheNewestPoseNotEveryPose) {
  const std::unique_ptr<WebServer> server = Serve();
  WsOptions options;
  options.receive_buffer_bytes = 16384;
  const std::unique_ptr<WsClient> page = Connect(*server, options);
  // 2000 poses of one stream, 32 KiB each, while the page does not read: far more than the
  // socket buffers hold.
  constexpr uint32_t kPoses = 2000;
  for (uint32_t i = 0; i < kPoses; ++i) server->Broadcast({Pose("pose:walk", i, 32768)});
  server->Broadcast({Text(R"({"type": "report"})")});
  ASSERT_TRUE(WaitFor([&] { return server->counters().poses_skipped > 0; }));

  std::vector<uint32_t> received;
  bool report = false;
  while (received.empty() || received.back() != kPoses - 1) {
    const std::optional<WsMessage> m = page->Read();
    ASSERT_TRUE(m.has_value()) << page->error() << " after " << received.size() << " poses";
    if (m->binary) {
      received.push_back(IndexOf(m->data));
    } else {
      report = true;
    }
  }
  EXPECT_TRUE(report);
  EXPECT_LT(received.size(), kPoses / 2) << "most were skipped";
  for (size_t i = 1; i < received.size(); ++i) EXPECT_LT(received[i - 1], received[i]);
  // Every pose was either written or skipped for a newer one.
  EXPECT_TRUE(WaitFor([&] {
    const WebServerCounters c = server->counters();
    return c.poses_sent + c.poses_skipped == kPoses;
  })) << server->counters().poses_sent
      << " + " << server->counters().poses_skipped;
  EXPECT_EQ(server->counters().poses_sent, received.size());
  EXPECT_EQ(server->counters().slow_disconnects, 0u);
}

TEST_F(WebServerTest, PosesOfEachStreamAreKeptApart) {
  const std::unique_ptr<WebServer> server = Serve();
  const std::unique_ptr<WsClient> page = Connect(*server);
  // One batch: the first is being written while the rest wait, newest per key.
  server->Broadcast({Pose("pose:a", 1), Pose("pose:b", 2), Pose("pose:a", 3), Pose("pose:b", 4),
                     Pose("smpl:a", 5)});
  std::vector<uint32_t> received;
  while (received.size() < 4) {
    const std::optional<WsMessage> m = page->Read();
    ASSERT_TRUE(m.has_value()) << page->error();
    received.push_back(IndexOf(m->data));
  }
  EXPECT_EQ(received, (std::vector<uint32_t>{1, 4, 3, 5}))
      << "pose:a 1 was being written; b's newest came into b's place, then a's, then smpl:a";
}

TEST_F(WebServerTest, APageTooFarBehindIsDisconnected) {
  WebServerOptions options;
  options.client_queue_bytes = 1u << 20;
  const std::unique_ptr<WebServer> server = Serve(options);
  WsOptions small;
  small.receive_buffer_bytes = 16384;
  const std::unique_ptr<WsClient> reader = Connect(*server);
  const std::unique_ptr<WsClient> page = Connect(*server, small);
  // Reliable messages (16 KiB each, 10 MiB in all) while the page does not read. (Not 64 KiB:
  // a message just over loopback's 64 KiB segments waits for a delayed acknowledgement.)
  const std::string text = "{\"type\": \"notice\", \"text\": \"" + std::string(16384, 'x') + "\"}";
  constexpr int kMessages = 640;
  int read_by_reader = 0;
  for (int i = 0; i < kMessages; ++i) {
    server->Broadcast({Text(text)});
    // The other page keeps up (and is not disconnected).
    const std::optional<WsMessage> m = reader->Read();
    ASSERT_TRUE(m.has_value()) << reader->error();
    read_by_reader += m->data == text;
  }
  EXPECT_EQ(read_by_reader, kMessages);
  // The slow page is dropped without reading anything (its socket is full).
  EXPECT_TRUE(WaitFor([&] { return server->counters().clients == 1; }))
      << server->counters().clients << " clients";
  EXPECT_EQ(server->counters().slow_disconnects, 1u);
  int received = 0;
  while (page->Read(seconds(3))) ++received;
  EXPECT_LT(received, kMessages);
  EXPECT_TRUE(page->closed()) << page->error();
}

TEST_F(WebServerTest, AWelcomeLargerThanTheQueueBoundIsSentWhole) {
  // A robot's meshes can be more than client_queue_bytes: what a page is sent on connecting
  // does not count against it.
  WebServerOptions options;
  options.client_queue_bytes = 1u << 20;
  for (int i = 0; i < 3; ++i) welcome_.push_back(Binary(std::string(1u << 20, char('a' + i))));
  const std::unique_ptr<WebServer> server = Serve(options);
  const std::unique_ptr<WsClient> page = Connect(*server);
  for (int i = 0; i < 3; ++i) {
    const std::optional<WsMessage> m = page->Read(seconds(10));
    ASSERT_TRUE(m.has_value()) << page->error();
    EXPECT_EQ(m->data.size(), 1u << 20);
    EXPECT_EQ(m->data[0], char('a' + i));
  }
  EXPECT_EQ(server->counters().slow_disconnects, 0u);
  EXPECT_EQ(server->counters().clients, 1u);
}

TEST_F(WebServerTest, StopWithPagesConnectedReturnsPromptly) {
  std::unique_ptr<WebServer> server = Serve();
  const std::unique_ptr<WsClient> page = Connect(*server);
  const std::unique_ptr<WsClient> idle = Connect(*server, At("/ws", {}, 16384));
  for (uint32_t i = 0; i < 100; ++i) server->Broadcast({Pose("pose:walk", i, 65536)});
  ASSERT_TRUE(WaitFor([&] { return server->counters().clients == 2; }));
  const Clock::time_point start = Clock::now();
  server->Stop();
  EXPECT_LT(Clock::now() - start, milliseconds(1000));
  // The pages see the end of the connection.
  bool ended = false;
  for (int i = 0; i < 200 && !ended; ++i) ended = !page->Read(seconds(2)).has_value();
  EXPECT_TRUE(ended);
  EXPECT_NE(Http(server->port(), "GET", "/", {}, milliseconds(500)).status, 200);
  server.reset();  // and a second stop (the destructor's) is nothing
}

TEST_F(WebServerTest, APortInUseIsRefusedNamingIt) {
  const std::unique_ptr<WebServer> first = Serve();
  WebServerOptions options;
  options.root = root_.path();
  options.port = first->port();
  WebServer second(
      options, [] { return std::vector<PageMessage>{}; },
      [](WebServer::SessionId, const std::string&) {}, log_);
  try {
    second.Start();
    ADD_FAILURE() << "started on a port in use";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("127.0.0.1:" + std::to_string(first->port())),
              std::string::npos)
        << e.what();
  }
  options.bind = "not-an-address";
  WebServer third(
      options, [] { return std::vector<PageMessage>{}; },
      [](WebServer::SessionId, const std::string&) {}, log_);
  EXPECT_THROW(third.Start(), std::runtime_error);
}

}  // namespace
}  // namespace kinema::web
