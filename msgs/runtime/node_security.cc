#include "msgs/runtime/node_security.h"

namespace kinema::msgs {
namespace {

// A public key given as Z85 text or a file: the text as is, a file beside the config.
std::string PublicKey(const Config& config, const std::string& key, const std::string& where) {
  try {
    return ReadCurvePublicKey(IsCurveKey(key) ? key : PathBesideConfig(config.source(), key));
  } catch (const std::exception& e) {
    throw ConfigError(config.source() + ": " + where + ": " + e.what());
  }
}

}  // namespace

NodeSecurity ReadNodeSecurity(const Config& config) {
  NodeSecurity s;
  if (!config.Has("security")) return s;
  config.CheckKnownKeys("security", {"key", "clients", "servers", "allow_insecure"});
  s.allow_insecure = config.GetBool("security.allow_insecure", false);
  const std::string key = config.GetString("security.key", "");
  if (!key.empty()) {
    try {
      s.keys = ReadCurveSecretKeyFile(PathBesideConfig(config.source(), key));
    } catch (const std::exception& e) {
      throw ConfigError(config.source() + ": security.key: " + e.what());
    }
  }
  for (const std::string& client : config.GetStringList("security.clients", {})) {
    s.clients.push_back(PublicKey(config, client, "security.clients"));
  }
  for (const std::vector<std::string>& pair : config.GetStringListList("security.servers", 2)) {
    s.servers[pair[0]] = PublicKey(config, pair[1], "security.servers \"" + pair[0] + "\"");
  }
  if (!s.keys && (!s.clients.empty() || !s.servers.empty())) {
    throw ConfigError(config.source() +
                      ": security: clients and servers need the node's own key (security.key; "
                      "kinema_keys generate NAME writes one)");
  }
  return s;
}

SecureSockets::SecureSockets(zmq::context_t& context, NodeSecurity security)
    : security_(std::move(security)) {
  if (security_.keys) authenticator_ = std::make_unique<ZapAuthenticator>(context);
}

void SecureSockets::CheckBind(const std::string& endpoint) const {
  if (!security_.keys && !security_.allow_insecure && IsRemoteEndpoint(endpoint)) {
    throw std::invalid_argument(
        "endpoint \"" + endpoint +
        "\" is reachable from the network and would be plaintext: give the node a key "
        "(security.key, with security.clients) or allow it explicitly "
        "(security.allow_insecure: true)");
  }
}

std::optional<CurveServer> SecureSockets::ServerFor(const std::string& endpoint) const {
  CheckBind(endpoint);
  if (!security_.keys) return std::nullopt;
  return CurveServer{*security_.keys, security_.clients, authenticator_.get()};
}

std::optional<CurveClient> SecureSockets::ClientFor(const std::string& endpoint) const {
  const auto it = security_.servers.find(endpoint);
  if (it == security_.servers.end() || !security_.keys) return std::nullopt;
  return CurveClient{it->second, *security_.keys};
}

}  // namespace kinema::msgs
