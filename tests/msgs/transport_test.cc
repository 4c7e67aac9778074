// The transport over real sockets: ipc:// and tcp:// on loopback with ephemeral ports, explicit
// subscription handshakes (no sleeps), loss accounting, latching, request/reply, and
// exclusive endpoints (a second bind refused naming the holder; a dead holder's leftovers taken
// over).
#include "msgs/transport.h"

#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <vector>

#include "msgs/decode_error.h"
#include "msgs/limits.h"
#include "msgs/loss_tracker.h"
#include "msgs/motion_command.h"
#include "msgs/node_status.h"
#include "msgs/robot_description.h"
#include "msgs/smpl_frame.h"
#include "msgs/topics.h"

namespace kinema::msgs {
namespace {

using std::chrono::milliseconds;
using std::chrono::seconds;

std::string Ipc(const std::string& name) {
  return "ipc:///tmp/kinema-test-" + std::to_string(::getpid()) + "/" + name;
}

SmplFrame Frame(uint64_t seq) {
  SmplFrame f;
  f.stream = "s";
  f.seq = seq;
  f.frame = seq;
  for (int j = 0; j < kSmplJointCount; ++j) f.local_rotations[4 * j] = 1.0f;
  f.joint_positions[0] = static_cast<float>(seq);
  return f;
}

Subscriber Subscribe(zmq::context_t& context, const std::string& endpoint,
                     std::vector<std::string> topics = {}, int hwm = 1000) {
  SubscriberOptions options;
  options.endpoints = {endpoint};
  options.topics = std::move(topics);
  options.receive_hwm = hwm;
  return Subscriber(context, options);
}

TEST(TransportTest, EveryMessageTypeCrossesIpc) {
  zmq::context_t context;
  Publisher pub(context, {Ipc("types.pub")});
  Subscriber sub = Subscribe(context, pub.endpoint());
  ASSERT_TRUE(pub.WaitForSubscribers("", 1, seconds(5)));

  RobotDescription d;
  d.robot = "r";
  d.joint_names = {"a"};
  d.lower_limits = {-1};
  d.upper_limits = {1};
  RobotFrame rf;
  rf.stream = "s";
  rf.joint_positions = {0.5f};
  rf.joint_velocities = {0.0f};
  MotionCommand c;
  c.stream = "s";
  c.text = "walk";
  NodeStatus s;
  s.node = "n";
  SimReport report;
  report.stream = "s";
  report.metrics = {{"m", 1.0}};
  const std::vector<std::pair<std::string, std::string>> sent = {
      {"motion/smpl", Encode(Frame(3))},
      {"robot/description", Encode(d)},
      {"robot/frame", Encode(rf)},
      {"x/command", Encode(c)},
      {"x/reply", Encode(CommandReply{true, "", "s", {}})},
      {"n/status", Encode(s)},
      {"sim/report", Encode(report)}};
  for (const auto& [topic, body] : sent) ASSERT_TRUE(pub.Publish(topic, body));
  for (const auto& [topic, body] : sent) {
    const std::optional<ReceivedMessage> m = sub.Receive(seconds(5));
    ASSERT_TRUE(m.has_value()) << topic;
    EXPECT_EQ(m->topic, topic);
    EXPECT_EQ(m->body, body);
    EXPECT_GT(m->receive_mono_ns, 0);
  }
  EXPECT_EQ(DecodeSmplFrame(sent[0].second).seq, 3u);
  EXPECT_EQ(DecodeRobotDescription(sent[1].second).joint_names, d.joint_names);
  EXPECT_EQ(DecodeRobotFrame(sent[2].second).joint_positions, rf.joint_positions);
  EXPECT_EQ(DecodeMotionCommand(sent[3].second).text, "walk");
  EXPECT_TRUE(DecodeCommandReply(sent[4].second).accepted);
  EXPECT_EQ(DecodeNodeStatus(sent[5].second).node, "n");
  EXPECT_EQ(DecodeSimReport(sent[6].second).metrics, report.metrics);
}

// 10 000 frames arrive in order without loss when the subscriber keeps up (the publisher never
// runs more than 200 frames ahead of it).
void SendTenThousandFrames(const std::string& endpoint) {
  constexpr int kFrames = 10000;
  zmq::context_t context;
  Publisher pub(context, {endpoint});
  std::atomic<int> received{0};
  std::atomic<bool> in_order{true};
  LossTracker tracker;
  Subscriber sub = Subscribe(context, pub.endpoint(), {std::string(kSmplFrameTopic)});
  ASSERT_TRUE(pub.WaitForSubscribers(kSmplFrameTopic, 1, seconds(5)));
  std::thread reader([&] {
    while (received < kFrames) {
      std::optional<ReceivedMessage> m = sub.Receive(seconds(10));
      if (!m) break;
      const SmplFrame f = DecodeSmplFrame(m->body);
      if (f.seq != static_cast<uint64_t>(received.load()) ||
          f.joint_positions[0] != static_cast<float>(f.seq)) {
        in_order = false;
      }
      tracker.Observe(m->topic, 0, f.seq);
      ++received;
    }
  });
  const auto deadline = std::chrono::steady_clock::now() + seconds(30);
  for (int seq = 0; seq < kFrames && std::chrono::steady_clock::now() < deadline; ++seq) {
    while (seq - received.load() > 200 && std::chrono::steady_clock::now() < deadline) {
      pub.ProcessSubscriptions();  // lets ZeroMQ see the reader's progress (see transport.h)
      std::this_thread::yield();
    }
    pub.Publish(kSmplFrameTopic, Encode(Frame(seq)));
  }
  reader.join();
  EXPECT_EQ(received.load(), kFrames);
  EXPECT_TRUE(in_order.load());
  EXPECT_EQ(tracker.lost(), 0u);
  EXPECT_EQ(sub.malformed(), 0u);
}

TEST(TransportTest, TenThousandFramesInOrderOverIpc) { SendTenThousandFrames(Ipc("10k.pub")); }
TEST(TransportTest, TenThousandFramesInOrderOverTcp) { SendTenThousandFrames("tcp://127.0.0.1:*"); }

TEST(TransportTest, StalledSubscriberLosesCountedFramesAndNeverBlocksThePublisher) {
  constexpr int kFrames = 20000;
  zmq::context_t context;
  PublisherOptions options{Ipc("stall.pub")};
  options.send_hwm = 1000;
  Publisher pub(context, options);
  Subscriber stalled = Subscribe(context, pub.endpoint(), {}, /*hwm=*/100);
  Subscriber healthy = Subscribe(context, pub.endpoint(), {}, /*hwm=*/1000);
  ASSERT_TRUE(pub.WaitForSubscribers("", 2, seconds(5)));
  // The stalled subscriber reads nothing while all frames go out; a blocking publisher would
  // hang here. The healthy one keeps reading and must lose nothing.
  std::atomic<int> healthy_received{0};
  std::thread healthy_reader([&] {
    while (healthy_received < kFrames && healthy.Receive(seconds(10))) ++healthy_received;
  });
  bool kept_up = true;
  for (int seq = 0; seq < kFrames && kept_up; ++seq) {
    pub.Publish("motion/smpl", Encode(Frame(seq)));
    // The healthy reader keeps up: the publisher stays far within its send HWM of it. Waiting
    // polls the socket, as a node loop does, so that ZeroMQ processes the readers' flow-control
    // acknowledgements (without that, its queue accounting goes stale and it drops at the HWM).
    const auto deadline = std::chrono::steady_clock::now() + seconds(10);
    while (seq - healthy_received.load() > 20 && kept_up) {
      pub.ProcessSubscriptions();
      kept_up = std::chrono::steady_clock::now() < deadline;
      std::this_thread::yield();
    }
  }
  healthy_reader.join();
  ASSERT_TRUE(kept_up) << "healthy subscriber stuck at " << healthy_received.load();
  EXPECT_EQ(healthy_received.load(), kFrames);

  LossTracker tracker;
  uint64_t got = 0;
  while (std::optional<ReceivedMessage> m = stalled.Receive(milliseconds(200))) {
    EXPECT_NE(tracker.Observe(m->topic, 0, DecodeSmplFrame(m->body).seq),
              LossTracker::Verdict::kDuplicateOrOld);
    ++got;
  }
  // The stream goes on: the next frame reveals, as a sequence gap, every frame lost meanwhile.
  ASSERT_TRUE(pub.Publish("motion/smpl", Encode(Frame(kFrames))));
  std::optional<ReceivedMessage> next = stalled.Receive(seconds(5));
  ASSERT_TRUE(next.has_value());
  tracker.Observe(next->topic, 0, DecodeSmplFrame(next->body).seq);
  ++got;
  // The queue towards the stalled subscriber is bounded (HWMs plus the kernel's socket
  // buffer): it got a bounded part, and every other frame is counted as lost.
  EXPECT_LT(got, 3000u);
  EXPECT_GT(tracker.lost(), 0u);
  EXPECT_EQ(got + tracker.lost(), static_cast<uint64_t>(kFrames) + 1);
}

TEST(TransportTest, LateSubscribersReceiveTheLatchedDescription) {
  zmq::context_t context;
  Publisher pub(context, {"tcp://127.0.0.1:*"});
  RobotDescription d;
  d.robot = "latched_robot";
  d.joint_names = {"j"};
  d.lower_limits = {0};
  d.upper_limits = {1};
  pub.PublishLatched(kRobotDescriptionTopic, Encode(d));  // nobody is listening yet
  pub.Publish(kRobotFrameTopic, "not latched");

  const std::vector<std::string> topics = {std::string(kRobotDescriptionTopic)};
  auto expect_description = [](Subscriber& sub, const char* who) {
    const std::optional<ReceivedMessage> m = sub.Receive(seconds(5));
    ASSERT_TRUE(m.has_value()) << who;
    EXPECT_EQ(m->topic, kRobotDescriptionTopic) << who;
    EXPECT_EQ(DecodeRobotDescription(m->body).robot, "latched_robot") << who;
  };
  {
    Subscriber first = Subscribe(context, pub.endpoint(), topics);
    ASSERT_TRUE(pub.WaitForSubscribers(kRobotDescriptionTopic, 1, seconds(5)));
    expect_description(first, "first late subscriber");
    Subscriber second = Subscribe(context, pub.endpoint(), topics);  // same topic, still sent
    ASSERT_TRUE(pub.WaitForSubscribers(kRobotDescriptionTopic, 2, seconds(5)));
    expect_description(second, "second late subscriber");
  }
  // Both left: their unsubscriptions are counted, and a third one is served again.
  const auto deadline = std::chrono::steady_clock::now() + seconds(5);
  while (pub.Subscribers(kRobotDescriptionTopic) > 0 &&
         std::chrono::steady_clock::now() < deadline) {
    pub.WaitForSubscribers(kRobotDescriptionTopic, 1, milliseconds(10));
  }
  EXPECT_EQ(pub.Subscribers(kRobotDescriptionTopic), 0);
  Subscriber third = Subscribe(context, pub.endpoint(), topics);
  ASSERT_TRUE(pub.WaitForSubscribers(kRobotDescriptionTopic, 1, seconds(5)));
  expect_description(third, "third late subscriber");
}

TEST(TransportTest, ReceiveLatestKeepsTheNewestMessagePerTopic) {
  zmq::context_t context;
  Publisher pub(context, {Ipc("latest.pub")});
  Subscriber sub = Subscribe(context, pub.endpoint());
  ASSERT_TRUE(pub.WaitForSubscribers("", 1, seconds(5)));
  for (int i = 0; i < 50; ++i) pub.Publish("a", Encode(Frame(i)));
  for (int i = 0; i < 3; ++i) pub.Publish("b", Encode(Frame(100 + i)));
  // Everything sent is queued once the marker arrives (one connection keeps order).
  pub.Publish("marker", "x");
  std::vector<ReceivedMessage> newest;
  while (newest.empty() || newest.back().topic != "marker") {
    std::vector<ReceivedMessage> batch = sub.ReceiveLatest(seconds(5));
    ASSERT_FALSE(batch.empty());
    for (auto& m : batch) newest.push_back(std::move(m));
  }
  // Whatever the batching, the newest "a" and "b" are among the returned ones.
  uint64_t newest_a = 0, newest_b = 0;
  for (const ReceivedMessage& m : newest) {
    if (m.topic == "a") newest_a = DecodeSmplFrame(m.body).seq;
    if (m.topic == "b") newest_b = DecodeSmplFrame(m.body).seq;
  }
  EXPECT_EQ(newest_a, 49u);
  EXPECT_EQ(newest_b, 102u);
  EXPECT_EQ(sub.superseded() + newest.size(), 54u);
}

TEST(TransportTest, MalformedAndOversizedMessagesNeverReachTheReader) {
  zmq::context_t context;
  const std::string endpoint = Ipc("raw.pub");
  zmq::socket_t raw(context, zmq::socket_type::xpub);
  std::filesystem::create_directories(std::filesystem::path(endpoint.substr(6)).parent_path());
  raw.bind(endpoint);
  SubscriberOptions options;
  options.endpoints = {endpoint};
  options.max_message_bytes = 4096;
  Subscriber sub(context, options);
  zmq::message_t subscription;
  ASSERT_TRUE(raw.recv(subscription));  // handshake: the subscription arrived

  raw.send(zmq::str_buffer("t"), zmq::send_flags::sndmore);  // three frames
  raw.send(zmq::str_buffer("a"), zmq::send_flags::sndmore);
  raw.send(zmq::str_buffer("b"), zmq::send_flags::none);
  raw.send(zmq::str_buffer("lonely topic"), zmq::send_flags::none);  // one frame
  raw.send(zmq::str_buffer("t"), zmq::send_flags::sndmore);
  raw.send(zmq::str_buffer("ok"), zmq::send_flags::none);
  std::optional<ReceivedMessage> m = sub.Receive(seconds(5));
  ASSERT_TRUE(m.has_value());
  EXPECT_EQ(m->body, "ok");
  EXPECT_EQ(sub.malformed(), 2u);

  // An oversized frame makes ZeroMQ drop the connection before anything reaches us.
  raw.send(zmq::str_buffer("t"), zmq::send_flags::sndmore);
  raw.send(zmq::buffer(std::string(10000, 'x')), zmq::send_flags::none);
  EXPECT_FALSE(sub.Receive(milliseconds(300)).has_value());
}

TEST(TransportTest, CommandServerAnswersEveryRequestAndSurvivesGarbage) {
  zmq::context_t context;
  CommandServer server(context, Ipc("cmd"));
  std::atomic<int> decode_errors{0};
  std::atomic<bool> stop{false};
  std::thread serving([&] {
    while (!stop) {
      server.ServeOne(
          milliseconds(20),
          [&](std::string_view request) {
            try {
              const MotionCommand c = DecodeMotionCommand(request);
              return Encode(CommandReply{true, "", c.stream, {}});
            } catch (const DecodeError& e) {
              ++decode_errors;
              return Encode(CommandReply{false, e.what(), "", {}});
            }
          },
          [](const std::string& what) {
            return Encode(CommandReply{false, what, "", {}});
          });
    }
  });
  CommandClient client(context, server.endpoint());
  MotionCommand c;
  c.stream = "s1";
  c.text = "a person walks";
  const std::vector<std::string> garbage = {"", "\xc1", std::string("\x81\xa4type\xa3xyz", 10),
                                            std::string(5000, '\xff')};
  for (const std::string& g : garbage) {
    const std::optional<std::string> reply = client.Request(g, seconds(5));
    ASSERT_TRUE(reply.has_value());
    const CommandReply r = DecodeCommandReply(*reply);
    EXPECT_FALSE(r.accepted);
    EXPECT_NE(r.reason.find("motion_command"), std::string::npos) << r.reason;
  }
  const std::optional<std::string> ok = client.Request(Encode(c), seconds(5));
  ASSERT_TRUE(ok.has_value());
  EXPECT_TRUE(DecodeCommandReply(*ok).accepted);
  EXPECT_EQ(DecodeCommandReply(*ok).stream, "s1");
  EXPECT_EQ(decode_errors.load(), static_cast<int>(garbage.size()));
  stop = true;
  serving.join();
}

// Every request that reaches the server is answered: one beyond kMaxRequestBytes and one of
// two frames by the transport itself (counted), the others by the handler; one beyond the
// socket's own limit is dropped by ZeroMQ with its connection, and the server goes on.
TEST(TransportTest, CommandServerAnswersOversizedAndMultiFrameRequests) {
  zmq::context_t context;
  CommandServer server(context, Ipc("limits.cmd"));
  std::atomic<bool> stop{false};
  std::atomic<int> handled{0};
  std::vector<ServeOutcome> outcomes;
  std::thread serving([&] {
    while (!stop) {
      const ServeOutcome outcome = server.ServeOne(
          milliseconds(20),
          [&](std::string_view request) {
            ++handled;
            return "handled " + std::to_string(request.size());
          },
          [](const std::string& reason) { return "rejected: " + reason; });
      if (outcome != ServeOutcome::kIdle) outcomes.push_back(outcome);
    }
  });
  const auto ask = [&](const std::vector<std::string>& frames) -> std::optional<std::string> {
    zmq::socket_t req(context, zmq::socket_type::req);
    req.set(zmq::sockopt::linger, 0);
    req.connect(server.endpoint());
    for (size_t i = 0; i < frames.size(); ++i) {
      req.send(zmq::buffer(frames[i]),
               i + 1 < frames.size() ? zmq::send_flags::sndmore : zmq::send_flags::none);
    }
    zmq::pollitem_t item{req.handle(), 0, ZMQ_POLLIN, 0};
    if (zmq::poll(&item, 1, seconds(10)) <= 0) return std::nullopt;
    zmq::message_t reply;
    if (!req.recv(reply, zmq::recv_flags::none)) return std::nullopt;
    return reply.to_string();
  };
  EXPECT_EQ(ask({std::string(kMaxRequestBytes, 'x')}), "handled 1048576");
  EXPECT_EQ(ask({std::string(2 * kMaxRequestBytes, 'x')}),
            "rejected: request of 2097152 bytes exceeds the limit of 1048576 bytes");
  EXPECT_EQ(ask({"a", "b"}), "rejected: expected one frame, found 2");
  EXPECT_EQ(ask({"a", "b", std::string(3 * kMaxRequestBytes, 'c')}),
            "rejected: expected one frame, found 3");
  // Beyond the socket's limit: no reply (ZeroMQ drops the connection), and nothing is counted.
  {
    zmq::socket_t req(context, zmq::socket_type::req);
    req.set(zmq::sockopt::linger, 0);
    req.connect(server.endpoint());
    req.send(zmq::buffer(std::string(kMaxRequestFrameBytes + 1, 'z')), zmq::send_flags::none);
    zmq::pollitem_t item{req.handle(), 0, ZMQ_POLLIN, 0};
    EXPECT_EQ(zmq::poll(&item, 1, milliseconds(500)), 0);
  }
  EXPECT_EQ(ask({"after"}), "handled 5");
  stop = true;
  serving.join();
  EXPECT_EQ(handled.load(), 2);
  EXPECT_EQ(server.requests_oversized(), 1u);
  EXPECT_EQ(server.requests_malformed(), 2u);
  EXPECT_EQ(outcomes, (std::vector<ServeOutcome>{ServeOutcome::kServed, ServeOutcome::kOversized,
                                                 ServeOutcome::kMalformed, ServeOutcome::kMalformed,
                                                 ServeOutcome::kServed}));
}

// A handler that throws is answered through `reject`, never left without a reply.
TEST(TransportTest, AHandlerThatThrowsIsAnsweredAsAnInternalError) {
  zmq::context_t context;
  CommandServer server(context, Ipc("throws.cmd"));
  std::thread serving([&] {
    server.ServeOne(
        seconds(10), [](std::string_view) -> std::string { throw std::runtime_error("boom"); },
        [](const std::string& reason) { return reason; });
  });
  CommandClient client(context, server.endpoint());
  EXPECT_EQ(client.Request("x", seconds(10)), "internal error: boom");
  serving.join();
}

// The client refuses, without sending, a request the server could never answer.
TEST(TransportTest, ClientRefusesRequestsBeyondTheSocketLimit) {
  zmq::context_t context;
  CommandServer server(context, Ipc("refuse.cmd"));
  std::thread serving([&] {
    server.ServeOne(
        seconds(10), [](std::string_view r) { return "echo:" + std::string(r); },
        [](const std::string& w) { return w; });
  });
  CommandClient client(context, server.endpoint());
  try {
    client.Request(std::string(kMaxRequestFrameBytes + 1, 'x'), seconds(1));
    ADD_FAILURE() << "sent";
  } catch (const std::length_error& e) {
    EXPECT_NE(std::string(e.what()).find("a request of 67108865 bytes exceeds the transport's "
                                         "limit of 67108864 bytes"),
              std::string::npos)
        << e.what();
  }
  EXPECT_EQ(client.Request("next", seconds(10)), "echo:next");  // the client is not stuck
  serving.join();
}

TEST(TransportTest, ClientTimesOutWithoutServerAndRecoversWhenItAppears) {
  zmq::context_t context;
  const std::string endpoint = Ipc("late.cmd");
  CommandClient client(context, endpoint);
  EXPECT_FALSE(client.Request("first", milliseconds(100)).has_value());
  CommandServer server(context, endpoint);
  std::thread serving([&] {
    // Both requests may reach the server (the first was queued): answer whatever comes.
    for (int i = 0; i < 2; ++i) {
      server.ServeOne(
          seconds(5), [](std::string_view r) { return "echo:" + std::string(r); },
          [](const std::string& w) { return w; });
    }
  });
  const std::optional<std::string> reply = client.Request("second", seconds(5));
  ASSERT_TRUE(reply.has_value());
  EXPECT_EQ(*reply, "echo:second");  // a late reply to "first" died with the replaced socket
  // Unblock the server if only one request reached it.
  CommandClient other(context, endpoint);
  other.Request("third", milliseconds(500));
  serving.join();
}

TEST(TransportTest, EndpointsAreLocalUnlessAllowed) {
  EXPECT_NO_THROW(CheckEndpoint("ipc:///tmp/x", false));
  EXPECT_NO_THROW(CheckEndpoint("tcp://127.0.0.1:5555", false));
  EXPECT_NO_THROW(CheckEndpoint("tcp://localhost:*", false));
  EXPECT_THROW(CheckEndpoint("tcp://0.0.0.0:5555", false), std::invalid_argument);
  EXPECT_THROW(CheckEndpoint("tcp://*:5555", false), std::invalid_argument);
  EXPECT_NO_THROW(CheckEndpoint("tcp://0.0.0.0:5555", true));
  EXPECT_THROW(CheckEndpoint("udp://127.0.0.1:1", false), std::invalid_argument);
  EXPECT_THROW(CheckEndpoint("tcp://127.0.0.1", false), std::invalid_argument);
  zmq::context_t context;
  EXPECT_THROW(Publisher(context, {"tcp://0.0.0.0:*"}), std::invalid_argument);
  try {
    Publisher(context, {"ipc:///proc/kinema-cannot-bind-here/x"});
    ADD_FAILURE();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/proc/kinema-cannot-bind-here/x"), std::string::npos);
  }
}

// ---- Exclusive endpoints ----------------------------------------------------------------------

// What a holder of `endpoint` is called in the error: "pid 1234 (msgs_transport_test)".
std::string ThisProcess() {
  return "pid " + std::to_string(::getpid()) + " (" + ProgramName(::getpid()) + ")";
}

// The message of the std::runtime_error `bind` throws, or "" if it throws none.
template <typename Bind>
std::string BindError(Bind&& bind) {
  try {
    bind();
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

std::string FileText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// Publishes one heartbeat on `pub` and returns whether `sub` (subscribed to it) receives it.
bool Serves(Publisher& pub, Subscriber& sub) {
  if (!pub.WaitForSubscribers("", 1, seconds(5))) return false;
  pub.Publish("x/status", "ping");
  const std::optional<ReceivedMessage> m = sub.Receive(seconds(5));
  return m.has_value() && m->body == "ping";
}

TEST(EndpointLockTest, ASecondBindOfAnIpcPathIsRefusedNamingTheHolder) {
  zmq::context_t context;
  const std::string endpoint = Ipc("twice.pub");
  const std::string path = endpoint.substr(6);
  {
    Publisher first(context, {endpoint});
    EXPECT_EQ(FileText(path + ".lock"),
              std::to_string(::getpid()) + " " + ProgramName(::getpid()) + "\n");
    const std::string error = BindError([&] { Publisher second(context, {endpoint}); });
    EXPECT_EQ(error.rfind(endpoint + " is in use by " + ThisProcess(), 0), 0u) << error;
    EXPECT_NE(error.find(path + ".lock"), std::string::npos) << error;
    // A command server is refused the same way, and the first publisher still serves.
    EXPECT_NE(BindError([&] { CommandServer server(context, endpoint); }).find("is in use by"),
              std::string::npos);
    Subscriber sub = Subscribe(context, endpoint);
    EXPECT_TRUE(Serves(first, sub));
    // Moving keeps the claim: the moved-from publisher's end releases nothing.
    Publisher moved = std::move(first);
    {
      Publisher gone = std::move(moved);
      first = std::move(gone);
    }
    EXPECT_NE(BindError([&] { Publisher third(context, {endpoint}); }), "");
  }
  // The first is gone: the endpoint is free again, and the new publisher really serves it.
  Publisher again(context, {endpoint});
  Subscriber sub = Subscribe(context, endpoint);
  EXPECT_TRUE(Serves(again, sub));
}

TEST(EndpointLockTest, CommandServersAreExclusiveToo) {
  zmq::context_t context;
  const std::string endpoint = Ipc("twice.cmd");
  std::optional<CommandServer> first(std::in_place, context, endpoint);
  const std::string error = BindError([&] { CommandServer second(context, endpoint); });
  EXPECT_EQ(error.rfind(endpoint + " is in use by " + ThisProcess(), 0), 0u) << error;
  first.reset();
  EXPECT_NO_THROW(CommandServer(context, endpoint));
}

// A child process takes the endpoint's lock and binds a unix socket at its path, as a node
// does, and waits until told to end; it ends with _exit, leaving both files behind.
TEST(EndpointLockTest, ALiveHolderInAnotherProcessIsNamedAndADeadOnesFilesAreTakenOver) {
  const std::string endpoint = Ipc("stale.pub");
  const std::string path = endpoint.substr(6);
  std::filesystem::create_directories(std::filesystem::path(path).parent_path());
  int ready[2], finish[2];
  ASSERT_EQ(pipe(ready), 0);
  ASSERT_EQ(pipe(finish), 0);
  // Forked before this test makes a ZeroMQ context: the child has no threads to lose.
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    close(ready[0]);
    close(finish[1]);  // else its own copy keeps the pipe open: no end of file
    EndpointLock lock(endpoint);
    const int fd = socket(AF_UNIX, SOCK_STREAM, 0);
    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    std::strncpy(address.sun_path, path.c_str(), sizeof(address.sun_path) - 1);
    ::unlink(path.c_str());
    const bool bound = fd >= 0 &&
                       bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof(address)) == 0 &&
                       listen(fd, 1) == 0;
    char byte = bound ? 'y' : 'n';
    if (write(ready[1], &byte, 1) != 1) _exit(2);
    while (read(finish[0], &byte, 1) > 0) {
    }
    _exit(0);  // no destructors: the lock file and the socket file stay
  }
  close(ready[1]);
  close(finish[0]);
  char bound = 0;
  ASSERT_EQ(read(ready[0], &bound, 1), 1);
  close(ready[0]);
  EXPECT_EQ(bound, 'y');

  zmq::context_t context;
  // While the child lives, its claim holds.
  const std::string error = BindError([&] { Publisher pub(context, {endpoint}); });
  EXPECT_EQ(error.rfind(endpoint + " is in use by pid " + std::to_string(child), 0), 0u) << error;

  close(finish[1]);  // the child ends
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  // What it left: a lock file naming it and a socket file nobody listens on.
  EXPECT_EQ(FileText(path + ".lock").rfind(std::to_string(child) + " ", 0), 0u);
  struct stat info {};
  ASSERT_EQ(stat(path.c_str(), &info), 0);
  EXPECT_TRUE(S_ISSOCK(info.st_mode));

  // Both are taken over, and the new publisher serves its subscribers.
  Publisher pub(context, {endpoint});
  EXPECT_EQ(FileText(path + ".lock").rfind(std::to_string(::getpid()) + " ", 0), 0u);
  Subscriber sub = Subscribe(context, endpoint);
  EXPECT_TRUE(Serves(pub, sub));
}

TEST(EndpointLockTest, ATcpPortInUseNamesTheEndpointAndTheProcessListening) {
  zmq::context_t context;
  Publisher first(context, {"tcp://127.0.0.1:*"});
  const std::string endpoint = first.endpoint();  // the port the wildcard resolved to
  const std::string error = BindError([&] { Publisher second(context, {endpoint}); });
  EXPECT_EQ(error.rfind(endpoint + " is in use by " + ThisProcess(), 0), 0u) << error;
  EXPECT_NE(error.find("Address already in use"), std::string::npos) << error;
  const std::string command = BindError([&] { CommandServer server(context, endpoint); });
  EXPECT_EQ(command.rfind(endpoint + " is in use by " + ThisProcess(), 0), 0u) << command;
  // Wildcards never collide, and the first publisher still serves.
  EXPECT_NO_THROW(Publisher(context, {"tcp://127.0.0.1:*"}));
  Subscriber sub = Subscribe(context, endpoint);
  EXPECT_TRUE(Serves(first, sub));
}

TEST(EndpointLockTest, OnlyIpcPathsHaveALockFile) {
  EXPECT_EQ(EndpointLockPath("ipc:///tmp/k/x.pub"), "/tmp/k/x.pub.lock");
  EXPECT_EQ(EndpointLockPath("ipc://@abstract"), "");
  EXPECT_EQ(EndpointLockPath("ipc://*"), "");
  EXPECT_EQ(EndpointLockPath("tcp://127.0.0.1:5555"), "");
  EXPECT_EQ(EndpointLockPath("inproc://x"), "");
  EXPECT_FALSE(EndpointLock("inproc://x").held());
  // inproc names are refused by ZeroMQ itself, within one context.
  zmq::context_t context;
  Publisher first(context, {"inproc://twice"});
  EXPECT_EQ(BindError([&] {
              Publisher second(context, {"inproc://twice"});
            }).rfind("inproc://twice is in use by another socket of this process", 0),
            0u);
  EXPECT_FALSE(EndpointLock("tcp://127.0.0.1:5555").held());
  // A folder where no lock file can be created: the error names the endpoint and the file.
  const std::string error = BindError([] { EndpointLock lock("ipc:///proc/self/x.pub"); });
  EXPECT_NE(error.find("cannot bind ipc:///proc/self/x.pub"), std::string::npos) << error;
  EXPECT_NE(error.find("/proc/self/x.pub.lock"), std::string::npos) << error;
}

}  // namespace
}  // namespace kinema::msgs
