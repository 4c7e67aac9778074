#include "model/text/t5_tokenizer.h"

#include <dlfcn.h>

#include <cstdint>
#include <cstdlib>

#include "model/text/sentencepiece_plugin.h"
#include "model/text/text_encoder.h"

namespace kinema::model {
namespace {

bool IsPythonWhitespace(uint32_t c) {
  return (c >= 0x09 && c <= 0x0d) || (c >= 0x1c && c <= 0x20) || c == 0x85 || c == 0xa0 ||
         c == 0x1680 || (c >= 0x2000 && c <= 0x200a) || c == 0x2028 || c == 0x2029 || c == 0x202f ||
         c == 0x205f || c == 0x3000;
}

// The code point of the UTF-8 sequence at text[i], its length in *length. A byte that does not
// start a well-formed sequence is one character, U+FFFD (not whitespace).
uint32_t DecodeAt(const std::string& text, size_t i, size_t* length) {
  const auto byte = [&](size_t k) { return static_cast<unsigned char>(text[k]); };
  const unsigned char lead = byte(i);
  *length = 1;
  if (lead < 0x80) return lead;
  int extra = 0;
  uint32_t c = 0;
  if ((lead & 0xe0) == 0xc0) {
    extra = 1;
    c = lead & 0x1f;
  } else if ((lead & 0xf0) == 0xe0) {
    extra = 2;
    c = lead & 0x0f;
  } else if ((lead & 0xf8) == 0xf0) {
    extra = 3;
    c = lead & 0x07;
  } else {
    return 0xfffd;
  }
  for (int k = 1; k <= extra; ++k) {
    if (i + k >= text.size() || (byte(i + k) & 0xc0) != 0x80) return 0xfffd;
    c = (c << 6) | (byte(i + k) & 0x3f);
  }
  *length = static_cast<size_t>(extra) + 1;
  return c;
}

}  // namespace

std::string StripPythonWhitespace(const std::string& text) {
  // Code point boundaries from the front; the last non-whitespace one ends the result.
  size_t begin = text.size();
  size_t end = 0;
  for (size_t i = 0; i < text.size();) {
    size_t length = 1;
    const uint32_t c = DecodeAt(text, i, &length);
    if (!IsPythonWhitespace(c)) {
      if (begin == text.size()) begin = i;
      end = i + length;
    }
    i += length;
  }
  return begin < end ? text.substr(begin, end - begin) : std::string();
}

// The plugin's functions, from a dlopen handle kept open for the tokenizer's lifetime.
struct T5Tokenizer::Plugin {
  void* library = nullptr;
  KinemaSpmLoad load = nullptr;
  KinemaSpmFree free = nullptr;
  KinemaSpmEncode encode = nullptr;
  KinemaSpmPieceToId piece_to_id = nullptr;
  KinemaSpmIdToPiece id_to_piece = nullptr;
  KinemaSpmPieceCount piece_count = nullptr;

  Plugin() {
    const char* override_path = std::getenv("KINEMA_SENTENCEPIECE_PLUGIN");
    std::string tried;
    for (const char* path : {override_path, KINEMA_SENTENCEPIECE_PLUGIN_BUILT,
                             KINEMA_SENTENCEPIECE_PLUGIN_INSTALLED}) {
      if (path == nullptr || *path == '\0') continue;
      library = dlopen(path, RTLD_NOW | RTLD_LOCAL | RTLD_DEEPBIND);
      if (library != nullptr) break;
      tried += std::string("\n  ") + dlerror();
      if (path == override_path) break;  // an explicit choice is not second-guessed
    }
    if (library == nullptr) throw TextEncoderError("cannot load the SentencePiece plugin:" + tried);
    Bind(&load, "kinema_spm_load");
    Bind(&free, "kinema_spm_free");
    Bind(&encode, "kinema_spm_encode");
    Bind(&piece_to_id, "kinema_spm_piece_to_id");
    Bind(&id_to_piece, "kinema_spm_id_to_piece");
    Bind(&piece_count, "kinema_spm_piece_count");
  }
  ~Plugin() {
    if (library != nullptr) dlclose(library);
  }
  Plugin(const Plugin&) = delete;
  Plugin& operator=(const Plugin&) = delete;

  template <typename F>
  void Bind(F* function, const char* name) {
    *function = reinterpret_cast<F>(dlsym(library, name));
    if (*function == nullptr) {
      dlclose(library);
      library = nullptr;
      throw TextEncoderError(std::string("the SentencePiece plugin has no function ") + name);
    }
  }
};

T5Tokenizer::T5Tokenizer(const std::string& spiece_model, int max_seq_length)
    : max_seq_length_(max_seq_length) {
  if (max_seq_length < 1) {
    throw TextEncoderError(spiece_model + ": max_seq_length must be at least 1, got " +
                           std::to_string(max_seq_length));
  }
  plugin_ = std::make_unique<Plugin>();
  char error[512] = "";
  processor_ = plugin_->load(spiece_model.c_str(), error, sizeof(error));
  if (processor_ == nullptr)
    throw TextEncoderError(spiece_model + ": cannot load the SentencePiece model: " + error);
  const struct {
    const char* piece;
    int id;
  } specials[] = {{"<pad>", kPad}, {"</s>", kEos}, {"<unk>", kUnk}};
  for (const auto& special : specials) {
    const int id = plugin_->piece_to_id(processor_, special.piece);
    const std::vector<std::string> piece = Pieces({special.id});
    if (id != special.id || piece.front() != special.piece) {
      plugin_->free(processor_);
      throw TextEncoderError(spiece_model + ": not a T5 SentencePiece model: '" + special.piece +
                             "' must be id " + std::to_string(special.id) + ", it is " +
                             std::to_string(id));
    }
  }
}

T5Tokenizer::~T5Tokenizer() { plugin_->free(processor_); }

std::vector<int> T5Tokenizer::Encode(const std::string& text) const {
  const std::string stripped = StripPythonWhitespace(text);
  std::vector<int> ids(stripped.size() + 8);
  char error[512] = "";
  for (;;) {
    const long n = plugin_->encode(processor_, stripped.data(), stripped.size(), ids.data(),
                                   ids.size(), error, sizeof(error));
    if (n < 0)
      throw TextEncoderError(std::string("SentencePiece cannot encode the text: ") + error);
    const bool fits = static_cast<size_t>(n) <= ids.size();
    ids.resize(static_cast<size_t>(n));
    if (fits) break;
  }
  if (static_cast<int>(ids.size()) > max_seq_length_ - 1) ids.resize(max_seq_length_ - 1);
  ids.push_back(kEos);
  return ids;
}

std::vector<std::string> T5Tokenizer::Pieces(const std::vector<int>& ids) const {
  std::vector<std::string> pieces;
  pieces.reserve(ids.size());
  for (int id : ids) {
    std::string piece(64, '\0');
    size_t length = plugin_->id_to_piece(processor_, id, piece.data(), piece.size());
    if (length + 1 > piece.size()) {
      piece.assign(length + 1, '\0');
      length = plugin_->id_to_piece(processor_, id, piece.data(), piece.size());
    }
    piece.resize(length);
    pieces.push_back(std::move(piece));
  }
  return pieces;
}

int T5Tokenizer::vocabulary_size() const { return plugin_->piece_count(processor_); }

}  // namespace kinema::model
