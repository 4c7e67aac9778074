// CURVE keys (ZeroMQ's elliptic-curve security: Curve25519, 40-character Z85 text) and the files
// that hold them, in ZeroMQ's certificate format (czmq's zcert), so that ZeroMQ's own tools read
// them too:
//
//   NAME.key (the secret one, mode 0600)     NAME.pub (to give to the peers)
//     curve                                    curve
//         public-key = "<40 characters>"           public-key = "<40 characters>"
//         secret-key = "<40 characters>"
#pragma once

#include <string>
#include <string_view>

namespace kinema::msgs {

struct CurveKeyPair {
  std::string public_key;  // Z85, 40 characters
  std::string secret_key;  // Z85, 40 characters
};

// Whether libzmq was built with CURVE (Debian's is, with libsodium).
bool HasCurve();

// A new key pair. Throws std::runtime_error when libzmq has no CURVE.
CurveKeyPair GenerateCurveKeyPair();

// Whether `key` is a Z85-encoded 32-byte key (40 characters of the Z85 alphabet).
bool IsCurveKey(std::string_view key);

// Writes DIR/NAME.key (both keys, mode 0600) and DIR/NAME.pub (the public key). Throws
// std::runtime_error naming the file when it exists (unless `overwrite`) or cannot be written,
// std::invalid_argument for a NAME that is not [A-Za-z0-9_.-]+.
void WriteCurveKeyFiles(const CurveKeyPair& keys, const std::string& dir, const std::string& name,
                        bool overwrite);

// Reads a .key file: both keys. Throws std::runtime_error naming the file and what is wrong
// (unreadable, no secret-key, not a key, readable by others than its owner).
CurveKeyPair ReadCurveSecretKeyFile(const std::string& path);

// A public key given as Z85 text or as the path of a .pub or .key file. Throws
// std::runtime_error naming it when it is neither.
std::string ReadCurvePublicKey(const std::string& key_or_path);

}  // namespace kinema::msgs
