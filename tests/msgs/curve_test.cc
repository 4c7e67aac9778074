// CURVE security on the transport: key files, and over real tcp sockets on loopback a listed
// client served while a plaintext client, a client with another server key and an unlisted one
// get nothing (the unlisted one refused by the ZAP handler, with its key).
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <mutex>

#include "msgs/curve_keys.h"
#include "msgs/transport.h"
#include "msgs/zap_authenticator.h"
#include "tests/support/temp_dir.h"

namespace kinema::msgs {
namespace {

using std::chrono::milliseconds;

TEST(CurveKeysTest, KeyFilesRoundTripAndTheSecretOneIsTheOwnersOnly) {
  ASSERT_TRUE(HasCurve());
  testing::TempDir dir("kinema_curve");
  const CurveKeyPair keys = GenerateCurveKeyPair();
  EXPECT_TRUE(IsCurveKey(keys.public_key));
  EXPECT_TRUE(IsCurveKey(keys.secret_key));
  EXPECT_NE(keys.public_key, GenerateCurveKeyPair().public_key);
  WriteCurveKeyFiles(keys, dir.path(), "sim", false);
  const std::string key_file = dir.path() + "/sim.key", pub_file = dir.path() + "/sim.pub";
  struct stat info {};
  ASSERT_EQ(stat(key_file.c_str(), &info), 0);
  EXPECT_EQ(info.st_mode & 0777, 0600u);
  const CurveKeyPair back = ReadCurveSecretKeyFile(key_file);
  EXPECT_EQ(back.public_key, keys.public_key);
  EXPECT_EQ(back.secret_key, keys.secret_key);
  EXPECT_EQ(ReadCurvePublicKey(pub_file), keys.public_key);
  EXPECT_EQ(ReadCurvePublicKey(keys.public_key), keys.public_key);
  std::ifstream pub(pub_file);
  const std::string text((std::istreambuf_iterator<char>(pub)), std::istreambuf_iterator<char>());
  EXPECT_EQ(text.find(keys.secret_key), std::string::npos);

  // Refused: an existing file, a .pub as a secret key, a secret key others can read, garbage.
  EXPECT_THROW(WriteCurveKeyFiles(keys, dir.path(), "sim", false), std::runtime_error);
  EXPECT_THROW(WriteCurveKeyFiles(keys, dir.path(), "a/b", false), std::invalid_argument);
  EXPECT_THROW(ReadCurveSecretKeyFile(pub_file), std::runtime_error);
  chmod(key_file.c_str(), 0644);
  try {
    ReadCurveSecretKeyFile(key_file);
    ADD_FAILURE() << "a world-readable secret key was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("chmod 600"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ReadCurvePublicKey("not a key"), std::runtime_error);
  EXPECT_FALSE(IsCurveKey("short"));
}

// Messages `subscriber` receives within `wait`.
int Received(Subscriber& subscriber, milliseconds wait) {
  int count = 0;
  const auto deadline = std::chrono::steady_clock::now() + wait;
  while (std::chrono::steady_clock::now() < deadline) {
    if (subscriber.Receive(milliseconds(20))) ++count;
  }
  return count;
}

struct CurveFixture : ::testing::Test {
  zmq::context_t context;
  std::mutex mutex;
  std::vector<ZapAuthenticator::Refusal> refusals;
  ZapAuthenticator authenticator{context, [this](const ZapAuthenticator::Refusal& r) {
                                   std::lock_guard<std::mutex> lock(mutex);
                                   refusals.push_back(r);
                                 }};
  CurveKeyPair server = GenerateCurveKeyPair();
  CurveKeyPair listed = GenerateCurveKeyPair();
  CurveKeyPair unlisted = GenerateCurveKeyPair();

  CurveServer Server() const { return CurveServer{server, {listed.public_key}, nullptr}; }
  std::vector<ZapAuthenticator::Refusal> Refusals() {
    std::lock_guard<std::mutex> lock(mutex);
    return refusals;
  }
};

TEST_F(CurveFixture, APublisherServesOnlyItsListedClients) {
  PublisherOptions options;
  options.endpoint = "tcp://127.0.0.1:*";
  options.curve = Server();
  options.curve->authenticator = &authenticator;
  Publisher publisher(context, options);
  const std::string endpoint = publisher.endpoint();  // the port the wildcard resolved to

  const auto subscriber = [&](std::optional<CurveClient> curve) {
    SubscriberOptions s;
    s.endpoints = {endpoint};
    if (curve) s.curve[endpoint] = *curve;
    return Subscriber(context, s);
  };
  Subscriber good = subscriber(CurveClient{server.public_key, listed});
  Subscriber plaintext = subscriber(std::nullopt);
  Subscriber wrong_server = subscriber(CurveClient{unlisted.public_key, listed});
  Subscriber not_listed = subscriber(CurveClient{server.public_key, unlisted});
  ASSERT_TRUE(publisher.WaitForSubscribers("t", 1, milliseconds(5000)));
  for (int i = 0; i < 20; ++i) {
    publisher.Publish("t", "secret motion");
    publisher.ProcessSubscriptions();
  }
  EXPECT_EQ(Received(good, milliseconds(500)), 20);
  EXPECT_EQ(publisher.Subscribers("t"), 1);  // the others never subscribed
  EXPECT_EQ(Received(plaintext, milliseconds(200)), 0);
  EXPECT_EQ(Received(wrong_server, milliseconds(200)), 0);
  EXPECT_EQ(Received(not_listed, milliseconds(200)), 0);
  const std::vector<ZapAuthenticator::Refusal> refused = Refusals();
  ASSERT_FALSE(refused.empty());
  EXPECT_EQ(refused.front().client_key, unlisted.public_key);
  EXPECT_EQ(refused.front().address, "127.0.0.1");
  EXPECT_EQ(refused.front().reason, "key not listed");
  EXPECT_GE(authenticator.admitted(), 1u);
}

TEST_F(CurveFixture, ACommandServerAnswersOnlyItsListedClients) {
  CurveServer curve = Server();
  curve.authenticator = &authenticator;
  CommandServer server_socket(context, "tcp://127.0.0.1:*", false, kMaxRequestFrameBytes, curve);
  const std::string endpoint = server_socket.endpoint();
  const auto serve = [&] {
    return server_socket.ServeOne(
        milliseconds(1000), [](std::string_view request) { return std::string(request); },
        [](const std::string& reason) { return reason; });
  };

  CommandClient good(context, endpoint, CurveClient{server.public_key, listed});
  CommandClient not_listed(context, endpoint, CurveClient{server.public_key, unlisted});
  CommandClient plaintext(context, endpoint);
  std::optional<std::string> answer;
  std::thread client([&] { answer = good.Request("start", milliseconds(3000)); });
  EXPECT_EQ(serve(), ServeOutcome::kServed);
  client.join();
  EXPECT_EQ(answer, std::optional<std::string>("start"));

  std::optional<std::string> refused_answer = std::string("unset"), plain_answer = refused_answer;
  std::thread refused_client(
      [&] { refused_answer = not_listed.Request("stop", milliseconds(500)); });
  std::thread plain_client([&] { plain_answer = plaintext.Request("stop", milliseconds(500)); });
  EXPECT_EQ(serve(), ServeOutcome::kIdle);  // neither request reaches the server
  refused_client.join();
  plain_client.join();
  EXPECT_FALSE(refused_answer.has_value());
  EXPECT_FALSE(plain_answer.has_value());
  const std::vector<ZapAuthenticator::Refusal> refused = Refusals();
  ASSERT_FALSE(refused.empty());
  EXPECT_EQ(refused.front().client_key, unlisted.public_key);
  EXPECT_EQ(refused.front().domain, "tcp://127.0.0.1:*");  // the endpoint as the server gave it
}

TEST(CurveTest, ACurveServerWithoutItsAuthenticatorOrWithBadKeysIsRefused) {
  zmq::context_t context;
  PublisherOptions options;
  options.endpoint = "tcp://127.0.0.1:*";
  options.curve = CurveServer{GenerateCurveKeyPair(), {}, nullptr};
  EXPECT_THROW(Publisher(context, options), std::invalid_argument);
  ZapAuthenticator authenticator(context);
  options.curve->authenticator = &authenticator;
  options.curve->allowed_clients = {"not a key"};
  EXPECT_THROW(Publisher(context, options), std::invalid_argument);
  EXPECT_THROW(ZapAuthenticator another(context), std::runtime_error);  // one per context
}

}  // namespace
}  // namespace kinema::msgs
