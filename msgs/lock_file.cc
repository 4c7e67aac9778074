// LockFile: flock(2)-held lock files that name their holder (msgs/lock_file.h).
#include "msgs/lock_file.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "msgs/strings.h"

namespace kinema::msgs {
namespace {

std::string ErrnoText() { return std::strerror(errno); }

// What a holder writes into its lock file.
std::string HolderText(pid_t pid) {
  const std::string program = ProgramName(pid);
  return std::to_string(pid) + (program.empty() ? "" : " " + program) + "\n";
}

// Parses "1234 kinema_generation\n"; a pid of 0 when the text is empty or not of that form.
LockHolder ParseHolder(const std::string& text) {
  LockHolder holder;
  std::istringstream in(text);
  long pid = 0;
  if (!(in >> pid) || pid <= 0) return holder;
  holder.pid = static_cast<pid_t>(pid);
  std::getline(in, holder.program);
  holder.program = Trim(holder.program);
  return holder;
}

}  // namespace

std::string LockHolder::Describe() const {
  if (pid <= 0) return "another process";
  return "pid " + std::to_string(pid) + (program.empty() ? "" : " (" + program + ")");
}

std::optional<LockFile> LockFile::TryTake(const std::string& path) {
  UniqueFd fd(::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644));
  if (!fd.valid()) throw std::runtime_error("cannot open lock file " + path + ": " + ErrnoText());
  if (::flock(fd.get(), LOCK_EX | LOCK_NB) != 0) {
    if (errno == EWOULDBLOCK) return std::nullopt;
    throw std::runtime_error("cannot lock " + path + ": " + ErrnoText());
  }
  // Ours now: whatever a dead holder wrote is replaced by this process.
  const std::string text = HolderText(::getpid());
  if (::ftruncate(fd.get(), 0) != 0 ||
      ::pwrite(fd.get(), text.data(), text.size(), 0) != static_cast<ssize_t>(text.size())) {
    throw std::runtime_error("cannot write lock file " + path + ": " + ErrnoText());
  }
  return LockFile(path, std::move(fd));
}

LockHolder LockFile::ReadHolder(const std::string& path) {
  // The holder writes right after it takes the lock: an empty file is a holder still writing.
  constexpr int kAttempts = 20;
  LockHolder holder;
  for (int attempt = 0; attempt < kAttempts; ++attempt) {
    std::ifstream in(path);
    std::stringstream text;
    text << in.rdbuf();
    holder = ParseHolder(text.str());
    if (holder.pid > 0) return holder;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return holder;
}

std::string ProgramName(pid_t pid) {
  const std::string proc = "/proc/" + std::to_string(pid);
  std::error_code error;
  const std::filesystem::path exe = std::filesystem::read_symlink(proc + "/exe", error);
  if (!error && !exe.filename().empty()) {
    std::string name = exe.filename().string();
    // A program whose file was replaced while it runs (a rebuild) reads "name (deleted)".
    constexpr std::string_view kDeleted = " (deleted)";
    if (EndsWith(name, kDeleted)) name.resize(name.size() - kDeleted.size());
    return name;
  }
  std::ifstream comm(proc + "/comm");
  std::string name;
  std::getline(comm, name);
  return Trim(name);
}

}  // namespace kinema::msgs
