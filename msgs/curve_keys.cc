#include "msgs/curve_keys.h"

#include <sys/stat.h>
#include <zmq.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace kinema::msgs {
namespace {

constexpr size_t kZ85KeyChars = 40;
constexpr std::string_view kZ85Alphabet =
    "0123456789abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ.-:+=^!/*?&<>()[]{}@%$#";

// The value of `name = "..."` in a certificate's text, "" when absent.
std::string CertificateValue(const std::string& text, std::string_view name) {
  std::istringstream lines(text);
  std::string line;
  while (std::getline(lines, line)) {
    const size_t start = line.find_first_not_of(" \t");
    if (start == std::string::npos || line.compare(start, name.size(), name) != 0) continue;
    const size_t open = line.find('"', start + name.size());
    const size_t close = open == std::string::npos ? open : line.find('"', open + 1);
    if (close == std::string::npos) return "";
    return line.substr(open + 1, close - open - 1);
  }
  return "";
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot read the key file");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

void Write(const std::filesystem::path& path, const std::string& text, bool secret,
           bool overwrite) {
  if (!overwrite && std::filesystem::exists(path)) {
    throw std::runtime_error(path.string() + " exists (--force replaces it)");
  }
  std::filesystem::remove(path);
  {
    std::ofstream out(path);
    if (!out) throw std::runtime_error(path.string() + ": cannot write");
    if (secret)
      std::filesystem::permissions(
          path, std::filesystem::perms::owner_read | std::filesystem::perms::owner_write);
    out << text;
    if (!out) throw std::runtime_error(path.string() + ": cannot write");
  }
}

}  // namespace

bool HasCurve() { return zmq_has("curve") == 1; }

CurveKeyPair GenerateCurveKeyPair() {
  char public_key[kZ85KeyChars + 1], secret_key[kZ85KeyChars + 1];
  if (!HasCurve() || zmq_curve_keypair(public_key, secret_key) != 0) {
    throw std::runtime_error("this libzmq has no CURVE security (it needs libsodium)");
  }
  return {public_key, secret_key};
}

bool IsCurveKey(std::string_view key) {
  return key.size() == kZ85KeyChars && key.find_first_not_of(kZ85Alphabet) == std::string::npos;
}

void WriteCurveKeyFiles(const CurveKeyPair& keys, const std::string& dir, const std::string& name,
                        bool overwrite) {
  if (name.empty() ||
      name.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_.-") !=
          std::string::npos) {
    throw std::invalid_argument("key name \"" + name +
                                "\": expected letters, digits, '_', '.' and '-'");
  }
  std::filesystem::create_directories(dir);
  const std::string header = "#   Kinema CURVE key \"" + name + "\" (kinema_keys generate)\n";
  const std::string pub = "    public-key = \"" + keys.public_key + "\"\n";
  Write(std::filesystem::path(dir) / (name + ".key"),
        header + "#   Secret: give peers " + name + ".pub, never this file.\ncurve\n" + pub +
            "    secret-key = \"" + keys.secret_key + "\"\n",
        true, overwrite);
  Write(std::filesystem::path(dir) / (name + ".pub"), header + "curve\n" + pub, false, overwrite);
}

CurveKeyPair ReadCurveSecretKeyFile(const std::string& path) {
  struct stat info {};
  if (stat(path.c_str(), &info) != 0) throw std::runtime_error(path + ": no such key file");
  if ((info.st_mode & (S_IRWXG | S_IRWXO)) != 0) {
    throw std::runtime_error(path +
                             ": a secret key file must be readable by its owner only "
                             "(chmod 600 " +
                             path + ")");
  }
  const std::string text = ReadFile(path);
  CurveKeyPair keys{CertificateValue(text, "public-key"), CertificateValue(text, "secret-key")};
  if (keys.secret_key.empty()) throw std::runtime_error(path + ": no secret-key (a .pub file?)");
  if (!IsCurveKey(keys.secret_key) || !IsCurveKey(keys.public_key)) {
    throw std::runtime_error(path + ": its keys are not 40-character Z85 CURVE keys");
  }
  return keys;
}

std::string ReadCurvePublicKey(const std::string& key_or_path) {
  if (IsCurveKey(key_or_path) && !std::filesystem::exists(key_or_path)) return key_or_path;
  if (!std::filesystem::is_regular_file(key_or_path)) {
    throw std::runtime_error("\"" + key_or_path +
                             "\" is neither a 40-character Z85 CURVE key nor a key file");
  }
  const std::string key = CertificateValue(ReadFile(key_or_path), "public-key");
  if (!IsCurveKey(key)) throw std::runtime_error(key_or_path + ": no valid public-key");
  return key;
}

}  // namespace kinema::msgs
