// A node's CURVE settings, the `security` section of its config file:
//
//   security:
//     key: certs/generation.key        # this node's key pair (kinema_keys generate generation)
//     clients: [certs/web.pub, certs/prompt.pub]   # client keys admitted to what it binds
//     servers: [[tcp://192.0.2.10:7101, certs/retarget.pub]]  # keys of servers it connects to
//     allow_insecure: false            # bind a non-loopback tcp address without CURVE
//
// With `key`, every socket the node binds is a CURVE server admitting only `clients` (key text or
// .pub/.key files), and every endpoint it connects to that `servers` lists is a CURVE client of
// that key. A non-loopback tcp bind needs `key` (or allow_insecure: true): a node reachable from
// a network is encrypted and authenticated unless plaintext is chosen explicitly.
#pragma once

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "msgs/curve_keys.h"
#include "msgs/runtime/config.h"
#include "msgs/transport.h"
#include "msgs/zap_authenticator.h"

namespace kinema::msgs {

struct NodeSecurity {
  std::optional<CurveKeyPair> keys;            // none: plaintext
  std::vector<std::string> clients;            // Z85 public keys admitted
  std::map<std::string, std::string> servers;  // connected endpoint -> its server's Z85 key
  bool allow_insecure = false;
};

// Reads the `security` section (absent: plaintext); relative files are taken from the config
// file's folder. Throws ConfigError naming the key and the file (unreadable, not a key, a secret
// key readable by others, clients or servers without a key of its own).
NodeSecurity ReadNodeSecurity(const Config& config);

// What the node's sockets need: the context's ZAP handler (made when the node has a key; it
// counts refusals) and the CURVE of each socket.
class SecureSockets {
 public:
  SecureSockets(zmq::context_t& context, NodeSecurity security);
  // The CURVE of a socket bound at `endpoint` (none without a key). Throws
  // std::invalid_argument naming the endpoint when it is remote and would be plaintext.
  std::optional<CurveServer> ServerFor(const std::string& endpoint) const;
  // The CURVE of a connection to `endpoint`: none unless `servers` lists it.
  std::optional<CurveClient> ClientFor(const std::string& endpoint) const;
  // ServerFor's rule alone, for endpoints bound elsewhere.
  void CheckBind(const std::string& endpoint) const;
  uint64_t refused() const { return authenticator_ ? authenticator_->refused() : 0; }

 private:
  NodeSecurity security_;
  std::unique_ptr<ZapAuthenticator> authenticator_;
};

}  // namespace kinema::msgs
