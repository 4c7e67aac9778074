// The topic and recording tools, as a user runs them: real processes, real sockets.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <sstream>
#include <thread>

#include "msgs/recording.h"
#include "msgs/runtime/heartbeat.h"
#include "msgs/smpl_frame.h"
#include "msgs/tools/topic_tools.h"
#include "msgs/topics.h"
#include "msgs/transport.h"
#include "tests/support/child_process.h"

namespace kinema::msgs {
namespace {

using kinema::testing::ChildProcess;
using std::chrono::milliseconds;
using std::chrono::seconds;

std::string Scratch(const std::string& name) {
  return "/tmp/kinema-tools-test-" + std::to_string(::getpid()) + "-" + name;
}

SmplFrame Frame(uint64_t seq) {
  SmplFrame f;
  f.stream = "tools";
  f.seq = seq;
  f.frame = seq;
  for (int j = 0; j < kSmplJointCount; ++j) {
    f.local_rotations[4 * j] = 1.0f;
    f.joint_positions[3 * j + 1] = 0.001f * static_cast<float>(seq + j);
  }
  return f;
}

TEST(ToolsTest, RecordSurvivesKillNineAndPlayReproducesEveryRecordByteForByte) {
  const std::string endpoint = "ipc://" + Scratch("record.pub");
  const std::string bag = Scratch("run.kbag");
  zmq::context_t context;
  // A deep queue: on a loaded machine the recorder process may not run for a while, and this
  // test is about what reaches the file, not about a slow subscriber losing messages.
  PublisherOptions options{endpoint};
  options.send_hwm = 1000000;
  Publisher pub(context, options);
  ChildProcess recorder({KINEMA_BAG_BIN, "record", bag, "-e", endpoint});
  ASSERT_TRUE(pub.WaitForSubscribers("", 1, seconds(10))) << recorder.stderr_text();

  // Publish continuously, killing the recorder in the middle of the stream.
  std::vector<std::string> sent;
  std::atomic<bool> stop{false};
  std::thread publisher([&] {
    for (uint64_t seq = 0; !stop; ++seq) {
      sent.push_back(Encode(Frame(seq)));
      pub.Publish(kSmplFrameTopic, sent.back());
      pub.WaitForSubscribers("", 2, milliseconds(1));  // pace at ~1 kHz, keep flow control fresh
    }
  });
  const auto deadline = std::chrono::steady_clock::now() + seconds(20);
  uint64_t recorded = 0;
  while (recorded < 1000 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(milliseconds(20));  // polling a file written by another process
    recorded = RecordingReader(bag).CountRecords();
  }
  recorder.Signal(SIGKILL);
  EXPECT_EQ(recorder.Wait(seconds(5)), 128 + SIGKILL);
  stop = true;
  publisher.join();
  ASSERT_GE(recorded, 1000u);

  RecordingReader reader(bag);
  std::vector<Record> records;
  while (std::optional<Record> r = reader.Next()) records.push_back(*r);
  ASSERT_GE(records.size(), recorded);
  ASSERT_LE(records.size(), sent.size());
  for (size_t i = 0; i < records.size(); ++i) {
    ASSERT_EQ(records[i].topic, kSmplFrameTopic);
    ASSERT_EQ(records[i].body, sent[i]) << "record " << i;  // nothing lost, nothing altered
  }
  // At most the last record is partial: one damaged region, shorter than a record.
  EXPECT_LE(reader.damage().regions, 1u);
  EXPECT_LT(reader.damage().skipped_bytes, 32 + records[0].topic.size() + records[0].body.size());
  const bool partial_tail = reader.damage().any();

  // Play it back as fast as possible to a subscriber of ours.
  const std::string play_endpoint = "ipc://" + Scratch("play.pub");
  SubscriberOptions sub_options;
  sub_options.endpoints = {play_endpoint};
  sub_options.receive_hwm = 1000000;
  Subscriber sub(context, sub_options);
  // A partial last record is damage: playing it needs --force.
  ChildProcess player(
      {KINEMA_BAG_BIN, "play", bag, "--endpoint", play_endpoint, "--fast", "--force"});
  for (size_t i = 0; i < records.size(); ++i) {
    const std::optional<ReceivedMessage> m = sub.Receive(seconds(10));
    ASSERT_TRUE(m.has_value()) << "played " << i << " of " << records.size() << ": "
                               << player.stderr_text();
    ASSERT_EQ(m->topic, records[i].topic);
    ASSERT_EQ(m->body, records[i].body) << "message " << i;
  }
  EXPECT_EQ(player.Wait(seconds(10)), 0) << player.stderr_text();
  EXPECT_NE(player.stdout_text().find("played " + std::to_string(records.size()) + " messages"),
            std::string::npos)
      << player.stdout_text();

  ChildProcess info({KINEMA_BAG_BIN, "info", bag});
  EXPECT_EQ(info.Wait(seconds(10)), partial_tail ? 1 : 0) << info.stderr_text();
  EXPECT_NE(info.stdout_text().find("motion/smpl  (smpl_frame)  " + std::to_string(records.size())),
            std::string::npos)
      << info.stdout_text();
}

TEST(ToolsTest, InfoAndPlayRefuseADamagedRecordingUnlessForced) {
  const std::string bag = Scratch("damaged.kbag");
  std::vector<std::string> bodies;
  std::vector<uint64_t> offsets;
  {
    RecordingWriter writer(bag);
    for (uint64_t seq = 0; seq < 50; ++seq) {
      bodies.push_back(Encode(Frame(seq)));
      offsets.push_back(writer.bytes());
      writer.Write({std::string(kSmplFrameTopic), bodies.back(), 1, 1000 + int64_t(seq)});
    }
    offsets.push_back(writer.bytes());
  }
  ChildProcess intact({KINEMA_BAG_BIN, "info", bag});
  EXPECT_EQ(intact.Wait(seconds(10)), 0) << intact.stderr_text();
  EXPECT_NE(intact.stdout_text().find("damage:    no damage"), std::string::npos)
      << intact.stdout_text();

  {  // Flip one byte of record 20's body.
    std::FILE* file = std::fopen(bag.c_str(), "r+b");
    ASSERT_NE(file, nullptr);
    std::fseek(file, static_cast<long>(offsets[20] + 100), SEEK_SET);
    const int byte = std::fgetc(file);
    std::fseek(file, static_cast<long>(offsets[20] + 100), SEEK_SET);
    std::fputc(byte ^ 0x01, file);
    std::fclose(file);
  }
  const std::string damage = std::to_string(offsets[21] - offsets[20]) +
                             " bytes skipped in 1 damaged region at offset " +
                             std::to_string(offsets[20]);

  ChildProcess info({KINEMA_BAG_BIN, "info", bag});
  EXPECT_EQ(info.Wait(seconds(10)), 1);
  EXPECT_NE(info.stderr_text().find(bag + " is damaged: " + damage), std::string::npos)
      << info.stderr_text();
  EXPECT_NE(info.stderr_text().find("--force"), std::string::npos) << info.stderr_text();
  EXPECT_NE(info.stdout_text().find("records:   49\n"), std::string::npos) << info.stdout_text();
  EXPECT_NE(info.stdout_text().find("damage:    " + damage), std::string::npos)
      << info.stdout_text();

  ChildProcess forced({KINEMA_BAG_BIN, "info", bag, "--force"});
  EXPECT_EQ(forced.Wait(seconds(10)), 0) << forced.stderr_text();
  EXPECT_NE(forced.stderr_text().find("warning: " + bag + " is damaged: " + damage),
            std::string::npos)
      << forced.stderr_text();
  EXPECT_NE(forced.stdout_text().find("motion/smpl  (smpl_frame)  49 messages"), std::string::npos)
      << forced.stdout_text();

  const std::string endpoint = "ipc://" + Scratch("damaged-play.pub");
  ChildProcess refused(
      {KINEMA_BAG_BIN, "play", bag, "--endpoint", endpoint, "--fast", "--wait-subscribers", "0"});
  EXPECT_EQ(refused.Wait(seconds(10)), 1);
  EXPECT_NE(refused.stderr_text().find(bag + " is damaged: " + damage + "; not playing it"),
            std::string::npos)
      << refused.stderr_text();
  EXPECT_EQ(refused.stdout_text().find("played"), std::string::npos) << refused.stdout_text();

  // With --force every intact record is played, byte for byte, and the damage is reported.
  zmq::context_t context;
  SubscriberOptions sub_options;
  sub_options.endpoints = {endpoint};
  sub_options.receive_hwm = 100000;
  Subscriber sub(context, sub_options);
  ChildProcess player({KINEMA_BAG_BIN, "play", bag, "--endpoint", endpoint, "--fast", "--force"});
  for (size_t i = 0; i < bodies.size(); ++i) {
    if (i == 20) continue;
    const std::optional<ReceivedMessage> m = sub.Receive(seconds(10));
    ASSERT_TRUE(m.has_value()) << "message " << i << ": " << player.stderr_text();
    ASSERT_EQ(m->body, bodies[i]) << "message " << i;
  }
  EXPECT_EQ(player.Wait(seconds(10)), 0) << player.stderr_text();
  EXPECT_NE(player.stdout_text().find("played 49 messages"), std::string::npos)
      << player.stdout_text();
  EXPECT_NE(player.stderr_text().find("warning: " + bag + " is damaged: " + damage),
            std::string::npos)
      << player.stderr_text();
  ::unlink(bag.c_str());
  ::unlink((bag + ".idx").c_str());
}

TEST(ToolsTest, EchoReportsBadMessagesAndKeepsPrintingGoodOnes) {
  const std::string endpoint = "ipc://" + Scratch("echo.pub");
  zmq::context_t context;
  Publisher pub(context, {endpoint});
  ChildProcess echo({KINEMA_TOPIC_BIN, "echo", "motion/smpl", "-e", endpoint, "-n", "2", "--json"});
  ASSERT_TRUE(pub.WaitForSubscribers("motion/smpl", 1, seconds(10)));
  const std::string truncated = Encode(Frame(0)).substr(0, 100);
  for (const std::string& bad : {std::string("\xc1"), truncated, std::string("garbage")}) {
    pub.Publish(kSmplFrameTopic, bad);
  }
  pub.Publish("motion/smpl_other", Encode(Frame(9)));  // same prefix, other topic: not shown
  pub.Publish(kSmplFrameTopic, Encode(Frame(1)));
  pub.Publish(kSmplFrameTopic, Encode(Frame(2)));
  EXPECT_EQ(echo.Wait(seconds(10)), 0) << echo.stderr_text();
  std::istringstream lines(echo.stdout_text());
  std::string line;
  int count = 0;
  while (std::getline(lines, line)) {
    ++count;
    EXPECT_NE(line.find("\"seq\":" + std::to_string(count)), std::string::npos) << line;
    EXPECT_NE(line.find("\"topic\":\"motion/smpl\""), std::string::npos) << line;
  }
  EXPECT_EQ(count, 2);
  EXPECT_NE(echo.stderr_text().find("dropped a bad message"), std::string::npos);
  EXPECT_NE(echo.stderr_text().find("3 bad message(s) dropped"), std::string::npos)
      << echo.stderr_text();
}

TEST(ToolsTest, HzCountsLossesFromSequenceGaps) {
  zmq::context_t context;
  Publisher pub(context, {"tcp://127.0.0.1:*"});
  HzOptions options;
  options.topic = "motion/smpl";
  options.endpoints = {pub.endpoint()};
  options.duration_s = 2.5;
  std::ostringstream out, err;
  std::thread hz([&] {
    RunTopicHz(
        context, options, [] { return false; }, out, err);
  });
  ASSERT_TRUE(pub.WaitForSubscribers("motion/smpl", 1, seconds(10)));
  for (uint64_t seq = 0; seq < 60; ++seq) {
    if (seq >= 20 && seq < 25) continue;  // five lost frames
    pub.Publish(kSmplFrameTopic, Encode(Frame(seq)));
    pub.WaitForSubscribers("", 2, milliseconds(10));  // ~100 Hz
  }
  hz.join();
  const std::string text = out.str();
  const std::string last = text.substr(text.rfind("motion/smpl:"));
  EXPECT_NE(last.find("lost 5 "), std::string::npos) << text;
  EXPECT_NE(last.find("total 55"), std::string::npos) << text;
}

TEST(ToolsTest, ListShowsTopicsAndTheirPublisherFromHeartbeats) {
  zmq::context_t context;
  Publisher pub(context, {"tcp://127.0.0.1:*"});
  ListOptions options;
  options.endpoints = {pub.endpoint()};
  options.duration_s = 1.5;
  std::ostringstream out, err;
  std::thread list([&] {
    RunTopicList(
        context, options, [] { return false; }, out, err);
  });
  ASSERT_TRUE(pub.WaitForSubscribers("", 1, seconds(10)));
  Heartbeat heartbeat("tester", {"motion/smpl"}, 7, milliseconds(100));
  NodeHealth health;
  for (int i = 0; i < 10; ++i) {
    heartbeat.MaybePublish(pub, NodeState::kRunning, health);
    pub.Publish(kSmplFrameTopic, Encode(Frame(i)));
    pub.WaitForSubscribers("", 2, milliseconds(100));
  }
  list.join();
  const std::string text = out.str();
  EXPECT_NE(text.find("motion/smpl"), std::string::npos) << text;
  EXPECT_NE(text.find("smpl_frame"), std::string::npos) << text;
  EXPECT_NE(text.find("tester/status"), std::string::npos) << text;
  EXPECT_NE(text.find("node_status"), std::string::npos) << text;
  EXPECT_NE(text.find("tester (pid " + std::to_string(::getpid()) + ", running, " + pub.endpoint()),
            std::string::npos)
      << text;
}

TEST(ToolsTest, BadCommandLinesExitWithStatusTwo) {
  ChildProcess no_sub({KINEMA_TOPIC_BIN});
  EXPECT_EQ(no_sub.Wait(seconds(10)), 2);
  ChildProcess missing({KINEMA_BAG_BIN, "play", "/nonexistent.kbag"});
  EXPECT_EQ(missing.Wait(seconds(10)), 2);
  EXPECT_NE(missing.stderr_text().find("/nonexistent.kbag"), std::string::npos);
  ChildProcess not_a_bag({KINEMA_BAG_BIN, "info", "/etc/hostname"});
  EXPECT_EQ(not_a_bag.Wait(seconds(10)), 1);
  EXPECT_NE(not_a_bag.stderr_text().find("not a kinema recording"), std::string::npos);
}

TEST(ToolsTest, SigtermStopsTheRecorderCleanlyWithinASecond) {
  const std::string bag = Scratch("term.kbag");
  ChildProcess recorder({KINEMA_BAG_BIN, "record", bag, "-e", "ipc://" + Scratch("none.pub")});
  ASSERT_TRUE(recorder.WaitForOutput("recording to", seconds(10)));
  const auto start = std::chrono::steady_clock::now();
  recorder.Signal(SIGTERM);
  EXPECT_EQ(recorder.Wait(seconds(5)), 0);
  EXPECT_LT(std::chrono::steady_clock::now() - start, seconds(1));
  EXPECT_NE(recorder.stdout_text().find("recorded 0 messages"), std::string::npos);
}

}  // namespace
}  // namespace kinema::msgs
