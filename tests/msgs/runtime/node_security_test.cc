// A node's security section: keys from files beside the config, clients and servers, the errors
// that name what is wrong, and the rule that a network address is not bound in plaintext unless
// that is chosen.
#include "msgs/runtime/node_security.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>

namespace kinema::msgs {
namespace {

class NodeSecurityTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("node_security_" + std::to_string(getpid()));
    std::filesystem::create_directories(dir_ / "keys");
    node_ = GenerateCurveKeyPair();
    client_ = GenerateCurveKeyPair();
    WriteCurveKeyFiles(node_, (dir_ / "keys").string(), "node", false);
    WriteCurveKeyFiles(client_, (dir_ / "keys").string(), "client", false);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  // `yaml` as the config file dir_/node.yaml.
  Config Parse(const std::string& yaml) const {
    return Config::Parse(yaml, (dir_ / "node.yaml").string());
  }
  std::string ErrorOf(const std::string& yaml) const {
    try {
      ReadNodeSecurity(Parse(yaml));
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "";
  }

  std::filesystem::path dir_;
  CurveKeyPair node_, client_;
};

TEST_F(NodeSecurityTest, NoSectionIsPlaintext) {
  const NodeSecurity s = ReadNodeSecurity(Parse("node: {}\n"));
  EXPECT_FALSE(s.keys);
  EXPECT_TRUE(s.clients.empty());
  EXPECT_FALSE(s.allow_insecure);
}

TEST_F(NodeSecurityTest, ReadsKeysBesideTheConfig) {
  const NodeSecurity s = ReadNodeSecurity(
      Parse("security:\n  key: keys/node.key\n  clients: [keys/client.pub, '" + node_.public_key +
            "']\n  servers: [[\"tcp://192.0.2.10:7101\", keys/node.pub]]\n"));
  ASSERT_TRUE(s.keys);
  EXPECT_EQ(s.keys->public_key, node_.public_key);
  EXPECT_EQ(s.clients, (std::vector<std::string>{client_.public_key, node_.public_key}));
  ASSERT_EQ(s.servers.size(), 1u);
  EXPECT_EQ(s.servers.at("tcp://192.0.2.10:7101"), node_.public_key);
}

TEST_F(NodeSecurityTest, ErrorsNameTheKeyAndTheFile) {
  EXPECT_NE(ErrorOf("security: {key: keys/none.key}").find("security.key"), std::string::npos);
  EXPECT_NE(ErrorOf("security: {key: keys/none.key}").find("none.key"), std::string::npos);
  EXPECT_NE(ErrorOf("security: {key: keys/node.key, clients: [keys/nobody.pub]}")
                .find("security.clients"),
            std::string::npos);
  EXPECT_NE(ErrorOf("security: {clients: [keys/client.pub]}").find("security.key"),
            std::string::npos)
      << "clients without the node's own key";
  EXPECT_NE(ErrorOf("security: {kee: keys/node.key}").find("kee"), std::string::npos);
  std::filesystem::permissions(dir_ / "keys/node.key", std::filesystem::perms::group_read,
                               std::filesystem::perm_options::add);
  EXPECT_NE(ErrorOf("security: {key: keys/node.key}").find("chmod 600"), std::string::npos);
}

TEST_F(NodeSecurityTest, ANetworkAddressIsNotBoundInPlaintextUnlessChosen) {
  zmq::context_t context(1);
  const SecureSockets plain(context, {});
  EXPECT_FALSE(plain.ServerFor("ipc:///tmp/x.pub"));
  EXPECT_FALSE(plain.ServerFor("tcp://127.0.0.1:7000"));
  try {
    plain.ServerFor("tcp://192.0.2.1:7000");
    ADD_FAILURE() << "bound in plaintext";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("security.allow_insecure"), std::string::npos);
  }
  NodeSecurity insecure;
  insecure.allow_insecure = true;
  EXPECT_FALSE(SecureSockets(context, insecure).ServerFor("tcp://192.0.2.1:7000"));

  NodeSecurity keyed =
      ReadNodeSecurity(Parse("security: {key: keys/node.key, clients: [keys/client.pub], servers: "
                             "[[\"tcp://192.0.2.10:7101\", keys/client.pub]]}"));
  const SecureSockets secure(context, keyed);
  const std::optional<CurveServer> server = secure.ServerFor("tcp://192.0.2.1:7000");
  ASSERT_TRUE(server);
  EXPECT_EQ(server->keys.public_key, node_.public_key);
  EXPECT_EQ(server->allowed_clients, std::vector<std::string>{client_.public_key});
  EXPECT_NE(server->authenticator, nullptr);
  EXPECT_TRUE(secure.ClientFor("tcp://192.0.2.10:7101"));
  EXPECT_FALSE(secure.ClientFor("tcp://192.0.2.11:7101"));
  EXPECT_TRUE(IsRemoteEndpoint("tcp://198.51.100.4:1"));
  EXPECT_FALSE(IsRemoteEndpoint("tcp://localhost:1"));
  EXPECT_FALSE(IsRemoteEndpoint("ipc:///tmp/a"));
}

}  // namespace
}  // namespace kinema::msgs
