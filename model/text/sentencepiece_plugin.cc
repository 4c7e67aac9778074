// The SentencePiece plugin: libsentencepiece behind the plain C functions of
// sentencepiece_plugin.h. Built as its own shared module, never linked into a program.
#include "model/text/sentencepiece_plugin.h"

#include <sentencepiece_processor.h>

#include <algorithm>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

namespace {

void CopyString(const std::string& text, char* out, size_t capacity) {
  if (out == nullptr || capacity == 0) return;
  const size_t n = std::min(text.size(), capacity - 1);
  std::memcpy(out, text.data(), n);
  out[n] = '\0';
}

const sentencepiece::SentencePieceProcessor& Processor(const void* handle) {
  return *static_cast<const sentencepiece::SentencePieceProcessor*>(handle);
}

}  // namespace

extern "C" {

__attribute__((visibility("default"))) void* kinema_spm_load(const char* path, char* error,
                                                             size_t error_size) {
  try {
    auto processor = std::make_unique<sentencepiece::SentencePieceProcessor>();
    const auto status = processor->Load(path);
    if (!status.ok()) {
      CopyString(status.ToString(), error, error_size);
      return nullptr;
    }
    return processor.release();
  } catch (const std::exception& e) {
    CopyString(e.what(), error, error_size);
    return nullptr;
  }
}

__attribute__((visibility("default"))) void kinema_spm_free(void* handle) {
  delete static_cast<sentencepiece::SentencePieceProcessor*>(handle);
}

__attribute__((visibility("default"))) long kinema_spm_encode(const void* handle, const char* text,
                                                              size_t size, int* ids,
                                                              size_t capacity, char* error,
                                                              size_t error_size) {
  try {
    std::vector<int> pieces;
    const auto status = Processor(handle).Encode(std::string(text, size), &pieces);
    if (!status.ok()) {
      CopyString(status.ToString(), error, error_size);
      return -1;
    }
    std::copy_n(pieces.begin(), std::min(pieces.size(), capacity), ids);
    return static_cast<long>(pieces.size());
  } catch (const std::exception& e) {
    CopyString(e.what(), error, error_size);
    return -1;
  }
}

__attribute__((visibility("default"))) int kinema_spm_piece_to_id(const void* handle,
                                                                  const char* piece) {
  return Processor(handle).PieceToId(piece);
}

__attribute__((visibility("default"))) size_t kinema_spm_id_to_piece(const void* handle, int id,
                                                                     char* piece, size_t capacity) {
  const int count = Processor(handle).GetPieceSize();
  const std::string text = id >= 0 && id < count ? Processor(handle).IdToPiece(id) : "";
  CopyString(text, piece, capacity);
  return text.size();
}

__attribute__((visibility("default"))) int kinema_spm_piece_count(const void* handle) {
  return Processor(handle).GetPieceSize();
}
}
