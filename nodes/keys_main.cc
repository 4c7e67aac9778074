// kinema_keys: CURVE key pairs for the nodes (msgs/curve_keys.h): generate one, show a public key.
#include <iostream>

#include "msgs/curve_keys.h"
#include "msgs/runtime/program.h"

int main(int argc, char** argv) {
  using namespace kinema;  // NOLINT: a main
  CLI::App app(
      "CURVE keys for the nodes: each node has a key pair, its peers its public key "
      "(msgs/README.md, \"Security\").");
  std::string name, dir = ".", file;
  bool force = false;
  CLI::App* generate = app.add_subcommand(
      "generate", "write NAME.key (the key pair, mode 0600) and NAME.pub (its public key)");
  generate->add_option("name", name, "the key's name, e.g. the node's: generation, sim")
      ->required();
  generate->add_option("--dir", dir, "where to write them (default: the current folder)");
  generate->add_flag("--force", force, "replace existing files");
  CLI::App* show = app.add_subcommand("show", "print the public key of a .pub or .key file");
  show->add_option("file", file, "a key file")->required();
  app.require_subcommand(1);
  app.footer(
      "Examples:\n  kinema_keys generate sim --dir ~/.kinema/keys\n  kinema_keys show "
      "~/.kinema/keys/sim.pub\nExit status: 0 success, 1 failure, 2 bad command line.");
  return msgs::RunProgram("kinema_keys", app, argc, argv, [&] {
    if (*generate) {
      const msgs::CurveKeyPair keys = msgs::GenerateCurveKeyPair();
      msgs::WriteCurveKeyFiles(keys, dir, name, force);
      std::cout << dir << "/" << name << ".key: the key pair (secret: keep it on this host)\n"
                << dir << "/" << name << ".pub: the public key " << keys.public_key << "\n";
      return 0;
    }
    std::cout << msgs::ReadCurvePublicKey(file) << "\n";
    return 0;
  });
}
