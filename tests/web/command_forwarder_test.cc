// The pages' commands sent on to a real command server (ZeroMQ REQ/REP over ipc://), and every
// way a command can go without an answer: no server, too many waiting, stopping, a bad endpoint.
#include "web/command_forwarder.h"

#include <gtest/gtest.h>

#include <atomic>
#include <condition_variable>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "msgs/transport.h"
#include "tests/support/temp_dir.h"

namespace kinema::web {
namespace {

using kinema::testing::TempDir;
using std::chrono::milliseconds;
using std::chrono::seconds;
using Clock = std::chrono::steady_clock;

msgs::MotionCommand Start(const std::string& stream, const std::string& text) {
  msgs::MotionCommand c;
  c.action = msgs::CommandAction::kStart;
  c.stream = stream;
  c.text = text;
  return c;
}

// The answers of a forwarder, collected from its thread.
class Answers {
 public:
  CommandForwarder::Done Collect() {
    return [this](const msgs::CommandReply& reply) {
      std::lock_guard<std::mutex> lock(mutex_);
      replies_.push_back(reply);
      changed_.notify_all();
    };
  }
  // Waits until `count` answers came (or `timeout`); returns them.
  std::vector<msgs::CommandReply> Wait(size_t count, milliseconds timeout = seconds(3)) {
    std::unique_lock<std::mutex> lock(mutex_);
    changed_.wait_for(lock, timeout, [&] { return replies_.size() >= count; });
    return replies_;
  }

 private:
  std::mutex mutex_;
  std::condition_variable changed_;
  std::vector<msgs::CommandReply> replies_;
};

TEST(WebForwarderTest, TheGenerationNodesReplyComesBackWithItsUnknownWords) {
  TempDir dir("kinema-web-forwarder");
  const std::string endpoint = "ipc://" + dir.path() + "/generation.cmd";
  zmq::context_t context;
  msgs::CommandServer server(context, endpoint);
  std::vector<msgs::MotionCommand> received;
  std::thread serving([&] {
    for (int served = 0; served < 2;) {
      const msgs::ServeOutcome outcome = server.ServeOne(
          seconds(3),
          [&](std::string_view request) {
            const msgs::MotionCommand c = msgs::DecodeMotionCommand(request);
            received.push_back(c);
            return msgs::Encode(msgs::CommandReply{
                c.text != "fly", c.text == "fly" ? "no" : "", c.stream, {"zorp"}});
          },
          [](const std::string& reason) {
            return msgs::Encode(msgs::CommandReply{false, reason, "", {}});
          });
      if (outcome == msgs::ServeOutcome::kIdle) break;
      ++served;
    }
  });
  Answers answers;
  {
    CommandForwarder forwarder(context, endpoint, seconds(3));
    forwarder.Submit(Start("walk_1", "walk zorp"), answers.Collect());
    forwarder.Submit(Start("walk_2", "fly"), answers.Collect());
    const std::vector<msgs::CommandReply> replies = answers.Wait(2);
    ASSERT_EQ(replies.size(), 2u);
    EXPECT_TRUE(replies[0].accepted);
    EXPECT_EQ(replies[0].stream, "walk_1");
    EXPECT_EQ(replies[0].unknown_words, std::vector<std::string>{"zorp"});
    EXPECT_FALSE(replies[1].accepted) << "in order, one at a time";
    EXPECT_EQ(replies[1].reason, "no");
    EXPECT_EQ(replies[1].stream, "walk_2");
    EXPECT_EQ(forwarder.forwarded(), 2u);
    EXPECT_EQ(forwarder.unanswered(), 0u);
  }
  serving.join();
  ASSERT_EQ(received.size(), 2u);
  EXPECT_EQ(received[0].text, "walk zorp");
  EXPECT_EQ(received[0].action, msgs::CommandAction::kStart);
}

TEST(WebForwarderTest, NoServerIsADidNotAnswerRefusalAfterTheTimeout) {
  TempDir dir("kinema-web-forwarder");
  zmq::context_t context;
  Answers answers;
  CommandForwarder forwarder(context, "ipc://" + dir.path() + "/nobody.cmd", milliseconds(300));
  const Clock::time_point start = Clock::now();
  forwarder.Submit(Start("walk", "walk"), answers.Collect());
  const std::vector<msgs::CommandReply> replies = answers.Wait(1);
  const auto elapsed = Clock::now() - start;
  ASSERT_EQ(replies.size(), 1u);
  EXPECT_FALSE(replies[0].accepted);
  EXPECT_EQ(replies[0].stream, "walk");
  EXPECT_NE(replies[0].reason.find("did not answer within 300 ms"), std::string::npos)
      << replies[0].reason;
  EXPECT_GE(elapsed, milliseconds(300));
  EXPECT_LT(elapsed, milliseconds(1500));
  EXPECT_EQ(forwarder.unanswered(), 1u);
  EXPECT_EQ(forwarder.forwarded(), 0u);
}

TEST(WebForwarderTest, MoreThanMaxWaitingAreRefusedAtOnceAndTheRestAnsweredAtTheEnd) {
  TempDir dir("kinema-web-forwarder");
  zmq::context_t context;
  Answers answers;
  constexpr size_t kCommands = CommandForwarder::kMaxWaiting + 2;
  std::atomic<bool> in_submit{false};
  std::vector<std::string> refused_in_submit;  // written by Submit's caller (this thread)
  const std::thread::id test_thread = std::this_thread::get_id();
  {
    CommandForwarder forwarder(context, "ipc://" + dir.path() + "/nobody.cmd", milliseconds(300));
    for (size_t i = 0; i < kCommands; ++i) {
      CommandForwarder::Done collect = answers.Collect();
      in_submit = true;
      forwarder.Submit(Start("s" + std::to_string(i), "walk"),
                       [&, collect](const msgs::CommandReply& reply) {
                         if (in_submit && std::this_thread::get_id() == test_thread) {
                           refused_in_submit.push_back(reply.reason);
                         }
                         collect(reply);
                       });
      in_submit = false;
    }
    // One or two may be on their way (the forwarder's thread took them); the rest wait, and at
    // least one more than kMaxWaiting was refused in Submit itself.
    ASSERT_GE(refused_in_submit.size(), 1u);
    EXPECT_LE(refused_in_submit.size(), 2u);
    EXPECT_NE(refused_in_submit[0].find("already waiting"), std::string::npos)
        << refused_in_submit[0];
  }  // stopping: the one in flight runs out its timeout, the waiting ones are told
  const std::vector<msgs::CommandReply> replies = answers.Wait(kCommands, milliseconds(0));
  ASSERT_EQ(replies.size(), kCommands) << "every command answered once";
  size_t stopping = 0;
  for (const msgs::CommandReply& r : replies) {
    EXPECT_FALSE(r.accepted);
    stopping += r.reason.find("stopping") != std::string::npos;
  }
  EXPECT_GE(stopping, CommandForwarder::kMaxWaiting - 1);
}

TEST(WebForwarderTest, ABadEndpointIsARefusalNotACrash) {
  zmq::context_t context;
  Answers answers;
  CommandForwarder forwarder(context, "not-an-endpoint", milliseconds(300));
  forwarder.Submit(Start("walk", "walk"), answers.Collect());
  const std::vector<msgs::CommandReply> replies = answers.Wait(1);
  ASSERT_EQ(replies.size(), 1u);
  EXPECT_FALSE(replies[0].accepted);
  EXPECT_NE(replies[0].reason.find("not-an-endpoint"), std::string::npos) << replies[0].reason;
}

}  // namespace
}  // namespace kinema::web
