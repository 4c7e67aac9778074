#include "msgs/runtime/node_security.h"

#include <filesystem>

namespace kinema::msgs {
namespace {

// A file named in the config, resolved against the config file's folder.
std::string Beside(const Config& config, const std::string& file) {
  const std::filesystem::path path(file);
  if (path.is_absolute() || config.source().empty()) return file;
  return (std::filesystem::path(config.source()).parent_path() / path).lexically_normal().string();
}

// A public key given as Z85 text or a file: the text as is, a file beside the config.
std::string PublicKey(const Config& config, const std::string& key, const std::string& where) {
  try {
    return ReadCurvePublicKey(IsCurveKey(key) ? key : Beside(config, key));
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
      s.keys = ReadCurveSecretKeyFile(Beside(config, key));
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

bool IsRemoteEndpoint(const std::string& endpoint) {
  if (endpoint.rfind("tcp://", 0) != 0) return false;
  const std::string address = endpoint.substr(6);
  const size_t colon = address.rfind(':');
  return !IsLoopbackHost(colon == std::string::npos ? address : address.substr(0, colon));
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
