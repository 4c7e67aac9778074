// Reading and writing NumPy .npz archives: a zip of .npy members, one per array, named
// "<key>.npy" (np.savez stores them, np.savez_compressed deflates them; both are read).
// Zip handling is libzip's; each member is parsed by ParseNpy (model/motion/npy.h).
#pragma once

#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "model/motion/npy.h"

namespace kinema::model {

// The archive itself is unreadable (not a zip, truncated, a CRC mismatch), or a key is missing.
// A member that is not a valid .npy raises NpyError instead.
class NpzError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// An open archive. Move-only (it owns the libzip handle). Not thread-safe: use one archive from
// one thread at a time.
class NpzArchive {
 public:
  // Opens a file. Throws NpzError naming the path and libzip's reason.
  static NpzArchive Open(const std::string& path);
  // Opens an archive held in memory; `source` names it in messages. Throws NpzError.
  static NpzArchive FromBytes(std::string bytes, const std::string& source);

  NpzArchive(NpzArchive&&) noexcept;
  NpzArchive& operator=(NpzArchive&&) noexcept;
  ~NpzArchive();

  // The keys, i.e. member names without ".npy", in archive order.
  std::vector<std::string> Keys() const;
  bool Contains(const std::string& key) const;

  // Reads and parses member "<key>.npy". Throws NpzError if it is missing, larger than
  // kMaxMemberBytes or unreadable, and NpyError if it is not a supported .npy array.
  NpyArray Read(const std::string& key) const;

  const std::string& source() const;

  // Members are read whole into memory; larger ones are refused.
  static constexpr uint64_t kMaxMemberBytes = uint64_t{1} << 31;  // 2 GiB

 private:
  struct Impl;
  explicit NpzArchive(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// Writes arrays as an uncompressed archive (like np.savez); keys get ".npy" appended. Throws
// NpzError if the file cannot be written or a key repeats, NpyError if an array is inconsistent.
void WriteNpz(const std::string& path, const std::vector<std::pair<std::string, NpyArray>>& arrays);

}  // namespace kinema::model
