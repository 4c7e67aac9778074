#include "msgs/tools/bag_tools.h"

#include <chrono>
#include <thread>

#include "msgs/clock.h"
#include "msgs/recording.h"
#include "msgs/transport.h"

namespace kinema::msgs {
namespace {

using Clock = std::chrono::steady_clock;

bool MatchesAny(const std::string& topic, const std::vector<std::string>& prefixes) {
  if (prefixes.empty()) return true;
  for (const std::string& p : prefixes) {
    if (topic.compare(0, p.size(), p) == 0) return true;
  }
  return false;
}

// "FILE is damaged: 120 bytes skipped in 1 damaged region at offset 5000"
std::string Damaged(const std::string& path, const RecordingDamage& damage) {
  return path + " is damaged: " + DescribeDamage(damage);
}

}  // namespace

int RunRecord(zmq::context_t& context, const RecordOptions& options, const StopRequested& stop,
              std::ostream& out, std::ostream& err) {
  RecordingWriter writer(options.path);
  SubscriberOptions sub_options;
  sub_options.endpoints = options.endpoints;
  sub_options.topics = options.topics;
  sub_options.receive_hwm = 1000000;  // a recorder must not lose what it can store
  Subscriber sub(context, sub_options);
  out << "recording to " << options.path << " from";
  for (const std::string& e : options.endpoints) out << " " << e;
  out << std::endl;
  const auto start = Clock::now();
  while (!stop()) {
    if (options.duration_s > 0 &&
        std::chrono::duration<double>(Clock::now() - start).count() >= options.duration_s) {
      break;
    }
    if (options.max_messages >= 0 &&
        writer.records() >= static_cast<uint64_t>(options.max_messages)) {
      break;
    }
    std::optional<ReceivedMessage> m = sub.Receive(std::chrono::milliseconds(100));
    if (!m) continue;
    writer.Write({m->topic, m->body, WallNs(), m->receive_mono_ns});
  }
  out << "recorded " << writer.records() << " messages (" << writer.bytes() << " bytes)";
  if (sub.malformed() > 0) out << ", skipped " << sub.malformed() << " malformed";
  out << std::endl;
  (void)err;
  return 0;
}

int RunPlay(zmq::context_t& context, const PlayOptions& options, const StopRequested& stop,
            std::ostream& out, std::ostream& err) {
  if (!(options.rate > 0)) {
    err << "--rate must be > 0, got " << options.rate << "\n";
    return 1;
  }
  RecordingReader reader(options.path);
  if (!options.force) {
    const RecordingDamage damage = reader.CheckAll();
    if (damage.any()) {
      err << "kinema_bag: error: " << Damaged(options.path, damage)
          << "; not playing it (--force plays its intact records)\n";
      return 1;
    }
  }
  PublisherOptions pub_options{options.endpoint, options.allow_remote};
  pub_options.send_hwm = 100000;  // fast replay must not outrun a subscriber that keeps up
  pub_options.linger_ms = 2000;   // let the last messages go out before exiting
  Publisher pub(context, pub_options);
  if (options.wait_subscribers > 0) {
    out << "waiting for " << options.wait_subscribers << " subscriber(s) on " << pub.endpoint()
        << std::endl;
    const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                             std::chrono::duration<double>(options.wait_timeout_s));
    while (pub.Subscribers("") < options.wait_subscribers) {
      if (stop()) return 0;
      if (Clock::now() >= deadline) {
        err << "no subscriber connected to " << pub.endpoint() << " within "
            << options.wait_timeout_s << " s (use --wait-subscribers 0 to play regardless)\n";
        return 1;
      }
      pub.WaitForSubscribers("", options.wait_subscribers, std::chrono::milliseconds(100));
    }
  }
  uint64_t played = 0;
  int loops = 0;
  do {
    reader.Rewind();
    const auto start = Clock::now();
    int64_t first_ns = -1;
    while (std::optional<Record> record = reader.Next()) {
      if (stop()) break;
      if (!MatchesAny(record->topic, options.topics)) continue;
      if (first_ns < 0) first_ns = record->receive_mono_ns;
      if (!options.fast) {
        const auto due =
            start + std::chrono::nanoseconds(static_cast<int64_t>(
                        static_cast<double>(record->receive_mono_ns - first_ns) / options.rate));
        // Wait by polling the socket: it keeps ZeroMQ's flow control current (transport.h).
        while (Clock::now() < due && !stop()) {
          const auto left =
              std::chrono::duration_cast<std::chrono::milliseconds>(due - Clock::now());
          pub.WaitForSubscribers("", INT32_MAX, std::min(left, std::chrono::milliseconds(100)));
        }
      } else {
        pub.ProcessSubscriptions();
      }
      pub.Publish(record->topic, record->body);
      ++played;
    }
    ++loops;
  } while (options.loop && !stop());
  out << "played " << played << " messages"
      << (loops > 1 ? " in " + std::to_string(loops) + " loops" : "");
  out << std::endl;
  if (reader.damage().any()) {
    err << "kinema_bag: warning: " << Damaged(options.path, reader.damage())
        << "; the records there were not played\n";
  }
  return 0;
}

int RunBagInfo(const InfoOptions& options, std::ostream& out, std::ostream& err) {
  const RecordingSummary s = SummarizeRecording(options.path);
  out << "path:      " << options.path << "\n"
      << "records:   " << s.records << "\n"
      << "bytes:     " << s.bytes << "\n"
      << "duration:  " << s.duration_s << " s\n"
      << "damage:    " << DescribeDamage(s.damage) << "\n"
      << "topics:\n";
  for (const auto& t : s.topics) {
    out << "  " << t.topic << "  (" << t.type << ")  " << t.count << " messages\n";
  }
  if (!s.damage.any()) return 0;
  if (options.force) {
    err << "kinema_bag: warning: " << Damaged(options.path, s.damage)
        << "; the summary counts its intact records only\n";
    return 0;
  }
  err << "kinema_bag: error: " << Damaged(options.path, s.damage)
      << "; the summary counts its intact records only (--force to accept it)\n";
  return 1;
}

}  // namespace kinema::msgs
