// Exclusive endpoints: a bind to an endpoint another live process holds is refused with an
// error naming the holder, never done silently. (ZeroMQ itself binds an ipc endpoint by
// unlinking the socket file and creating a new one: the live node that had it keeps running,
// cut off from every new subscriber.)
//
//  * ipc://PATH: the lock file "PATH.lock" (msgs/lock_file.h), taken before the bind and held
//    for the socket's life; the kernel releases it when the socket's owner closes it or dies, so
//    a lock file and a socket file a dead process left are taken over.
//  * tcp://HOST:PORT and ipc://@NAME (the abstract namespace): the kernel refuses a second bind
//    itself (EADDRINUSE); DescribeEndpointHolder names the process that has it.
//  * inproc:// is within one process, and a wildcard ("tcp://127.0.0.1:*", "ipc://*") never
//    collides: nothing to lock.
#pragma once

#include <optional>
#include <string>

#include "msgs/lock_file.h"

namespace kinema::msgs {

// The claim on one bind endpoint; move-only. Publisher and CommandServer hold one beside their
// socket.
class EndpointLock {
 public:
  EndpointLock() = default;  // holds nothing
  // For ipc://PATH takes PATH.lock; other endpoints need none. Throws std::runtime_error
  // "ipc:///tmp/x.pub is in use by pid 1234 (kinema_generation), which holds /tmp/x.pub.lock"
  // when a live process holds the lock, and one naming the lock file when it cannot be created
  // (e.g. in a read-only folder).
  explicit EndpointLock(const std::string& endpoint);

  bool held() const { return lock_.has_value(); }

 private:
  std::optional<LockFile> lock_;
};

// The lock file of an ipc://PATH endpoint ("PATH.lock"), or "" for an endpoint without one.
std::string EndpointLockPath(const std::string& endpoint);

// Who holds `endpoint` now: the holder recorded in an ipc endpoint's lock file; for tcp the
// process with a socket listening on its port (from /proc/net/tcp, /proc/net/tcp6 and the
// sockets in /proc/<pid>/fd, which shows only this user's processes). "pid 1234 (kinema_sim)",
// "another socket of this process" for inproc, or "another process" when it cannot be told.
std::string DescribeEndpointHolder(const std::string& endpoint);

}  // namespace kinema::msgs
