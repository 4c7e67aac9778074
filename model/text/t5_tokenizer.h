// T5's tokenisation as sentence-transformers feeds a T5 encoder (the slow `T5Tokenizer` of
// Hugging Face transformers): the text stripped of leading and trailing whitespace as Python's
// str.strip() does, SentencePiece ids from the model's `spiece.model` (libsentencepiece: its own
// normalisation, whitespace collapsing and `▁` prefix; a run of unknown characters is one
// <unk>), then </s> appended. Truncation to max_seq_length keeps the first max_seq_length - 1
// ids and always the final </s>; the empty text is [</s>].
//
// libsentencepiece is reached through the plugin libkinema_sentencepiece.so
// (model/text/sentencepiece_plugin.h says why), found at $KINEMA_SENTENCEPIECE_PLUGIN if set,
// else in the build tree it was built in, else where it is installed.
#pragma once

#include <memory>
#include <string>
#include <vector>

namespace kinema::model {

class T5Tokenizer {
 public:
  // Loads `spiece_model`. Throws TextEncoderError naming the file if it cannot be read, or if
  // its special pieces are not T5's (<pad> 0, </s> 1, <unk> 2), or if max_seq_length < 1; or
  // naming the plugin if that cannot be loaded.
  T5Tokenizer(const std::string& spiece_model, int max_seq_length);
  ~T5Tokenizer();
  T5Tokenizer(const T5Tokenizer&) = delete;
  T5Tokenizer& operator=(const T5Tokenizer&) = delete;

  static constexpr int kPad = 0;
  static constexpr int kEos = 1;
  static constexpr int kUnk = 2;

  // The ids of `text` (any bytes; invalid UTF-8 is the library's business), ending in </s>,
  // at most max_seq_length of them. Thread-safe.
  std::vector<int> Encode(const std::string& text) const;
  // The pieces of `ids`, for people and logs ("▁walk", "s", "</s>").
  std::vector<std::string> Pieces(const std::vector<int>& ids) const;
  int vocabulary_size() const;  // pieces in spiece.model
  int max_seq_length() const { return max_seq_length_; }

 private:
  struct Plugin;
  std::unique_ptr<Plugin> plugin_;
  void* processor_ = nullptr;  // the plugin's handle
  int max_seq_length_;
};

// `text` without the leading and trailing characters Python's str.isspace() counts as
// whitespace (ASCII whitespace, U+001C..U+001F, U+0085, U+00A0, U+1680, U+2000..U+200A, U+2028,
// U+2029, U+202F, U+205F, U+3000), as str.strip() with no argument removes them.
std::string StripPythonWhitespace(const std::string& text);

}  // namespace kinema::model
