// EndpointLock and who holds an endpoint (msgs/endpoint_lock.h).
#include "msgs/endpoint_lock.h"

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "msgs/strings.h"

namespace kinema::msgs {
namespace {

namespace fs = std::filesystem;

constexpr std::string_view kIpc = "ipc://";
constexpr std::string_view kTcp = "tcp://";

// The port of "tcp://HOST:PORT", or 0 for a wildcard or anything else.
int TcpPort(const std::string& endpoint) {
  if (!StartsWith(endpoint, kTcp)) return 0;
  const size_t colon = endpoint.rfind(':');
  const std::string port = endpoint.substr(colon + 1);
  if (port.empty() || port.find_first_not_of("0123456789") != std::string::npos) return 0;
  return std::atoi(port.c_str());
}

// The inodes of the sockets listening on `port`, from a /proc/net/tcp-format table: one line a
// socket, "sl local_address(HEXADDR:HEXPORT) rem_address st ... uid timeout inode ...", state
// 0A = LISTEN.
std::vector<std::string> ListeningInodes(const std::string& table, int port) {
  std::vector<std::string> inodes;
  std::ifstream in(table);
  std::string line;
  std::getline(in, line);  // the header
  while (std::getline(in, line)) {
    std::istringstream fields(line);
    std::string slot, local, remote, state, queues, timer, retransmits, uid, timeout, inode;
    if (!(fields >> slot >> local >> remote >> state >> queues >> timer >> retransmits >> uid >>
          timeout >> inode)) {
      continue;
    }
    const size_t colon = local.rfind(':');
    if (colon == std::string::npos || state != "0A") continue;
    if (std::strtol(local.c_str() + colon + 1, nullptr, 16) == port) inodes.push_back(inode);
  }
  return inodes;
}

// The first process with an open file descriptor on socket `inode`, or 0.
pid_t SocketOwner(const std::string& inode) {
  const std::string target = "socket:[" + inode + "]";
  std::error_code error;
  for (const fs::directory_entry& process : fs::directory_iterator("/proc", error)) {
    const std::string name = process.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::error_code fd_error;
    for (const fs::directory_entry& fd : fs::directory_iterator(process.path() / "fd", fd_error)) {
      std::error_code link_error;
      if (fs::read_symlink(fd.path(), link_error).string() == target) {
        return static_cast<pid_t>(std::atol(name.c_str()));
      }
    }
  }
  return 0;
}

std::string DescribeTcpHolder(const std::string& endpoint) {
  const int port = TcpPort(endpoint);
  if (port <= 0) return LockHolder{}.Describe();
  for (const char* table : {"/proc/net/tcp", "/proc/net/tcp6"}) {
    for (const std::string& inode : ListeningInodes(table, port)) {
      if (const pid_t pid = SocketOwner(inode); pid > 0) {
        return LockHolder{pid, ProgramName(pid)}.Describe();
      }
    }
  }
  return LockHolder{}.Describe();
}

}  // namespace

std::string EndpointLockPath(const std::string& endpoint) {
  if (!StartsWith(endpoint, kIpc)) return "";
  const std::string path = endpoint.substr(kIpc.size());
  // Abstract (@NAME): the kernel refuses a second bind. Wildcard (*): ZeroMQ picks a new path.
  if (path.empty() || StartsWith(path, "@") || path == "*") return "";
  return path + ".lock";
}

EndpointLock::EndpointLock(const std::string& endpoint) {
  const std::string path = EndpointLockPath(endpoint);
  if (path.empty()) return;
  try {
    lock_ = LockFile::TryTake(path);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error("cannot bind " + endpoint + ": " + e.what());
  }
  if (!lock_) {
    throw std::runtime_error(endpoint + " is in use by " + LockFile::ReadHolder(path).Describe() +
                             ", which holds " + path);
  }
}

std::string DescribeEndpointHolder(const std::string& endpoint) {
  if (StartsWith(endpoint, "inproc://")) return "another socket of this process";
  const std::string path = EndpointLockPath(endpoint);
  if (!path.empty()) return LockFile::ReadHolder(path).Describe();
  return DescribeTcpHolder(endpoint);
}

}  // namespace kinema::msgs
