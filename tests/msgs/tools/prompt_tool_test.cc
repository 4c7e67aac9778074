// kinema_prompt against a real kinema_generation (a random-weight model written by
// `kinema_generation --write-random-model`) over real ipc sockets: start, append and stop are
// accepted and change the frames on motion/smpl; a bad request is rejected with the node's
// reason; no node gives a timeout naming the endpoint; interactive mode reads a pipe; the
// command line's exit statuses.
#include "msgs/tools/prompt_tool.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <sstream>
#include <zmq.hpp>

#include "msgs/curve_keys.h"
#include "msgs/smpl_frame.h"
#include "msgs/transport.h"
#include "tests/support/child_process.h"

namespace kinema::msgs {
namespace {

using namespace std::chrono_literals;
using kinema::testing::ChildProcess;

class PromptToolTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = "/tmp/kinema-prompt-test-" + std::to_string(::getpid());
    std::filesystem::create_directories(dir_);
    ChildProcess writer({KINEMA_GENERATION_BIN, "--write-random-model", dir_ + "/model"});
    ASSERT_EQ(writer.Wait(60s), 0) << writer.stderr_text();
    options_.endpoint = "ipc://" + dir_ + "/cmd";
    options_.stream = "prompt-test";
    options_.timeout_s = 30;  // the node starts meanwhile: the request waits in the socket
    pub_ = "ipc://" + dir_ + "/pub";
  }
  void TearDown() override {
    node_.reset();
    std::filesystem::remove_all(dir_);
  }
  void StartNode(const std::vector<std::string>& extra = {}) {
    std::vector<std::string> argv = {KINEMA_GENERATION_BIN,
                                     "--model",
                                     dir_ + "/model/model.yaml",
                                     "--threads",
                                     "1",
                                     "--set",
                                     "node.pub_endpoint=" + pub_,
                                     "--set",
                                     "node.command_endpoint=" + options_.endpoint};
    argv.insert(argv.end(), extra.begin(), extra.end());
    node_ = std::make_unique<ChildProcess>(argv);
  }
  // Runs one command in-process; the exit status, with stdout and stderr.
  int Run(CommandAction action, const std::string& text, std::string* out, std::string* err) {
    std::ostringstream o, e;
    const int status = RunPrompt(context_, options_, action, text, o, e);
    *out = o.str();
    *err = e.str();
    return status;
  }
  // Frames of our stream until `done` says so (or 30 s pass).
  template <typename Done>
  std::vector<SmplFrame> Frames(Subscriber& sub, Done done) {
    std::vector<SmplFrame> frames;
    const auto deadline = std::chrono::steady_clock::now() + 30s;
    while (std::chrono::steady_clock::now() < deadline && (frames.empty() || !done(frames))) {
      node_->Drain();
      if (auto m = sub.Receive(50ms); m && m->topic == "motion/smpl") {
        frames.push_back(DecodeSmplFrame(m->body));
      }
    }
    return frames;
  }

  std::string dir_, pub_;
  PromptOptions options_;
  zmq::context_t context_{1};
  std::unique_ptr<ChildProcess> node_;
};

TEST_F(PromptToolTest, StartAppendAndStopAreAcceptedAndSteerTheStream) {
  StartNode();
  Subscriber sub(context_, {{pub_}, {"motion/smpl", "generation/status"}});
  std::string out, err;
  options_.seed = 7;
  options_.max_duration_s = 4.0f;
  ASSERT_EQ(Run(CommandAction::kStart, "a person walks forward", &out, &err), 0)
      << err << node_->stderr_text();
  EXPECT_NE(out.find("start \"a person walks forward\" on stream \"prompt-test\": accepted"),
            std::string::npos)
      << out;
  EXPECT_EQ(err, "");
  Frames(sub, [](const std::vector<SmplFrame>& f) { return f.size() >= 10; });

  ASSERT_EQ(Run(CommandAction::kAppend, "a person waves", &out, &err), 0) << err;
  EXPECT_NE(out.find("append \"a person waves\" on stream \"prompt-test\": accepted"),
            std::string::npos)
      << out;
  const std::vector<SmplFrame> appended =
      Frames(sub, [](const std::vector<SmplFrame>& f) { return f.back().segment >= 1; });
  ASSERT_FALSE(appended.empty());
  EXPECT_EQ(appended.back().segment, 1u) << "the append starts segment 1";
  EXPECT_EQ(appended.back().stream, "prompt-test");

  ASSERT_EQ(Run(CommandAction::kStop, "", &out, &err), 0) << err;
  EXPECT_NE(out.find("stop on stream \"prompt-test\": accepted"), std::string::npos) << out;
  const std::vector<SmplFrame> last =
      Frames(sub, [](const std::vector<SmplFrame>& f) { return f.back().end_of_stream; });
  ASSERT_FALSE(last.empty());
  EXPECT_TRUE(last.back().end_of_stream) << "the stop ends the stream";
}

TEST_F(PromptToolTest, BadRequestsAreRejectedWithTheNodesReason) {
  StartNode();
  std::string out, err;
  // No prompt: the node refuses to decode the command and says what is missing.
  EXPECT_EQ(Run(CommandAction::kStart, "", &out, &err), 1);
  EXPECT_EQ(out, "");
  EXPECT_NE(err.find("kinema_prompt: start \"\" on stream \"prompt-test\" rejected: malformed "
                     "command: motion_command.text: expected a prompt for \"start\", found none"),
            std::string::npos)
      << err;
  // Appending to a stream that does not run.
  EXPECT_EQ(Run(CommandAction::kAppend, "a person waves", &out, &err), 1);
  EXPECT_NE(err.find("rejected: "), std::string::npos) << err;
  EXPECT_NE(err.find("prompt-test"), std::string::npos) << err;
  // A duration beyond the wire's limit names the limit.
  options_.max_duration_s = 1e6f;
  EXPECT_EQ(Run(CommandAction::kStart, "a person walks forward", &out, &err), 1);
  EXPECT_NE(err.find("motion_command.max_duration: expected seconds > 0 and at most 600, found "
                     "1e+06"),
            std::string::npos)
      << err;
}

TEST_F(PromptToolTest, NoNodeGivesATimeoutNamingTheEndpoint) {
  options_.timeout_s = 0.3;
  std::string out, err;
  const auto start = std::chrono::steady_clock::now();
  EXPECT_EQ(Run(CommandAction::kStart, "a person walks forward", &out, &err), 1);
  EXPECT_LT(std::chrono::steady_clock::now() - start, 5s);
  EXPECT_NE(err.find("kinema_prompt: no reply from " + options_.endpoint + " within 0.3 s"),
            std::string::npos)
      << err;
}

TEST_F(PromptToolTest, InteractiveStartsAppendsAndStopsFromLines) {
  StartNode();
  int fds[2];
  ASSERT_EQ(pipe(fds), 0);
  const std::string input = "a person walks forward\n  a person waves  \n\nnot sent\n";
  ASSERT_EQ(write(fds[1], input.data(), input.size()), static_cast<ssize_t>(input.size()));
  close(fds[1]);
  std::ostringstream out, err;
  EXPECT_EQ(RunPromptInteractive(
                context_, options_, fds[0], [] { return false; }, false, out, err),
            0)
      << err.str() << node_->stderr_text();
  close(fds[0]);
  const std::string text = out.str();
  const size_t start = text.find("start \"a person walks forward\" on stream \"prompt-test\": acc");
  const size_t append = text.find("append \"a person waves\" on stream \"prompt-test\": accepted");
  const size_t stop = text.find("stop on stream \"prompt-test\": accepted");
  ASSERT_NE(start, std::string::npos) << text;
  ASSERT_NE(append, std::string::npos) << text;
  ASSERT_NE(stop, std::string::npos) << text;
  EXPECT_LT(start, append);
  EXPECT_LT(append, stop);
  EXPECT_EQ(text.find("not sent"), std::string::npos) << "the empty line ended the session";
}

TEST_F(PromptToolTest, InteractiveEndOfInputWithoutPromptsSendsNothing) {
  int fds[2];
  ASSERT_EQ(pipe(fds), 0);
  close(fds[1]);
  options_.timeout_s = 0.2;  // no node: anything sent would fail
  std::ostringstream out, err;
  EXPECT_EQ(RunPromptInteractive(
                context_, options_, fds[0], [] { return false; }, false, out, err),
            0);
  close(fds[0]);
  EXPECT_EQ(err.str(), "");
}

TEST_F(PromptToolTest, CommandLineExitStatuses) {
  const std::string bin = KINEMA_PROMPT_BIN;
  ChildProcess bad({bin, "start"});  // the text is missing
  EXPECT_EQ(bad.Wait(10s), 2);
  ChildProcess unknown({bin, "jump", "x"});
  EXPECT_EQ(unknown.Wait(10s), 2);
  ChildProcess negative({bin, "--max-duration", "-1", "start", "x"});
  EXPECT_EQ(negative.Wait(10s), 2);
  // A stream id the nodes would refuse is a bad command line, named before anything is sent.
  ChildProcess bad_id({bin, "--stream", "../x", "stop"});
  EXPECT_EQ(bad_id.Wait(10s), 2);
  EXPECT_NE(bad_id.stderr_text().find("--stream: byte 2 (/) is not allowed in a stream id"),
            std::string::npos)
      << bad_id.stderr_text();

  ChildProcess nobody({bin, "-e", options_.endpoint, "--timeout", "0.2", "stop"});
  EXPECT_EQ(nobody.Wait(10s), 1);
  EXPECT_NE(nobody.stderr_text().find("no reply from " + options_.endpoint + " within 0.2 s"),
            std::string::npos)
      << nobody.stderr_text();

  StartNode();
  // Options after the subcommand work too.
  ChildProcess start({bin, "start", "a person walks forward", "-e", options_.endpoint, "--stream",
                      "cli", "--seed", "3", "--max-duration", "2", "--timeout", "30"});
  EXPECT_EQ(start.Wait(40s), 0) << start.stderr_text();
  EXPECT_NE(start.stdout_text().find("on stream \"cli\": accepted"), std::string::npos)
      << start.stdout_text();
  ChildProcess rejected({bin, "-e", options_.endpoint, "--stream", "cli", "append", ""});
  EXPECT_EQ(rejected.Wait(20s), 1);
  EXPECT_NE(rejected.stderr_text().find("rejected: "), std::string::npos) << rejected.stderr_text();
}

// With --key and --server-key the tool talks CURVE to a node that admits its key; without them,
// it gets no reply from that node; one of the two alone is a bad command line.
TEST_F(PromptToolTest, KeysReachANodeWithCurve) {
  const std::string bin = KINEMA_PROMPT_BIN;
  WriteCurveKeyFiles(GenerateCurveKeyPair(), dir_, "generation", false);
  WriteCurveKeyFiles(GenerateCurveKeyPair(), dir_, "prompt", false);
  StartNode({"--set", "security.key=" + dir_ + "/generation.key", "--set",
             "security.clients=[" + dir_ + "/prompt.pub]"});
  ChildProcess with_keys({bin, "-e", options_.endpoint, "--key", dir_ + "/prompt.key",
                          "--server-key", dir_ + "/generation.pub", "stop"});
  EXPECT_EQ(with_keys.Wait(40s), 1) << "answered: no such stream";
  EXPECT_NE(with_keys.stderr_text().find("no such stream"), std::string::npos)
      << with_keys.stderr_text();
  ChildProcess without({bin, "-e", options_.endpoint, "--timeout", "1", "stop"});
  EXPECT_EQ(without.Wait(20s), 1);
  EXPECT_NE(without.stderr_text().find("no reply from"), std::string::npos)
      << without.stderr_text();
  ChildProcess half({bin, "-e", options_.endpoint, "--key", dir_ + "/prompt.key", "stop"});
  EXPECT_EQ(half.Wait(20s), 2);
  EXPECT_NE(half.stderr_text().find("--server-key"), std::string::npos) << half.stderr_text();
  ChildProcess missing({bin, "-e", options_.endpoint, "--key", dir_ + "/none.key", "--server-key",
                        dir_ + "/generation.pub", "stop"});
  EXPECT_EQ(missing.Wait(20s), 1);
  EXPECT_NE(missing.stderr_text().find("none.key"), std::string::npos) << missing.stderr_text();
}

}  // namespace
}  // namespace kinema::msgs
