#include "model/text/hashing_text_encoder.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "model/reading/canonical_caption.h"
#include "model/reading/prompt_reader.h"
#include "model/reading/prompt_tokens.h"

namespace kinema::model {
namespace {

// Words on indented lines of at most 100 characters.
void PrintWords(const std::set<std::string>& words, std::ostream& out) {
  std::string line = " ";
  for (const std::string& word : words) {
    if (line.size() + 1 + word.size() > 100) {
      out << line << "\n";
      line = " ";
    }
    line += " " + word;
  }
  if (line.size() > 1) out << line << "\n";
}

constexpr char kFormat[] = "kinema-hashing-text-encoder";
constexpr int kVersion = 2;  // 2 added the optional lexicon ("synonyms", "forms")

// 64-bit FNV-1a of `seed` (as 8 bytes) followed by `text`, then one more mixing step for the
// low bits (FNV's low bits alone are weak for short strings).
uint64_t Hash(uint64_t seed, const std::string& text, uint64_t salt) {
  uint64_t h = 1469598103934665603ULL;
  const auto mix = [&h](uint8_t byte) {
    h ^= byte;
    h *= 1099511628211ULL;
  };
  for (int i = 0; i < 8; ++i) mix(static_cast<uint8_t>(seed >> (8 * i)));
  for (int i = 0; i < 8; ++i) mix(static_cast<uint8_t>(salt >> (8 * i)));
  for (char c : text) mix(static_cast<uint8_t>(c));
  h ^= h >> 33;
  h *= 0xff51afd7ed558ccdULL;
  h ^= h >> 33;
  return h;
}

}  // namespace

void HashingTextEncoderConfig::Validate() const {
  const auto fail = [](const std::string& what) {
    throw TextEncoderError("hashing text encoder: " + what);
  };
  if (dim <= 0) fail("dim must be positive, got " + std::to_string(dim));
  if (hashes <= 0) fail("hashes must be positive, got " + std::to_string(hashes));
  if (!(word_weight >= 0) || !(stem_weight >= 0) || !(bigram_weight >= 0) || !(ngram_weight >= 0))
    fail("weights must be >= 0");
  if (ngram_min < 1 || ngram_max < ngram_min)
    fail("n-gram lengths must satisfy 1 <= ngram_min <= ngram_max, got " +
         std::to_string(ngram_min) + ", " + std::to_string(ngram_max));
  for (const auto& [from, to] : synonyms) {
    const auto it = forms.find(to);
    if (it == forms.end() || it->second.count("*") == 0) {
      fail("synonym \"" + from + "\" -> \"" + to + "\": no \"*\" form of \"" + to + "\" in forms");
    }
    if (!vocabulary.empty() && vocabulary.count(it->second.at("*")) == 0) {
      fail("synonym \"" + from + "\" -> \"" + to + "\": \"" + it->second.at("*") +
           "\" is not in the vocabulary");
    }
  }
}

HashingTextEncoderConfig DefaultHashingTextEncoderConfig() {
  HashingTextEncoderConfig config;
  // Articles, pronouns, prepositions and the subjects captions start with: they say nothing
  // about the motion.
  config.stop_words = {"a",     "an",    "the",        "person", "someone", "somebody", "man",
                       "woman", "human", "individual", "he",     "she",     "they",     "his",
                       "her",   "their", "its",        "it",     "is",      "are",      "and",
                       "with",  "of",    "to",         "in",     "on",      "at",       "by"};
  return config;
}

HashingTextEncoder::HashingTextEncoder(HashingTextEncoderConfig config)
    : config_(std::move(config)) {
  config_.Validate();
  for (const std::string& word : config_.vocabulary) known_stems_.insert(Stem(word));
}

std::shared_ptr<const HashingTextEncoder> HashingTextEncoder::Load(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw TextEncoderError(path + ": cannot open the hashing text encoder file");
  HashingTextEncoderConfig config;
  try {
    const nlohmann::json json = nlohmann::json::parse(in);
    if (!json.is_object() || json.value("format", std::string()) != kFormat) {
      throw TextEncoderError(path + ": not a hashing text encoder file (\"format\" must be \"" +
                             kFormat + "\")");
    }
    const int version = json.value("version", 0);
    if (version != 1 && version != kVersion) {
      throw TextEncoderError(path + ": version " + json.value("version", nlohmann::json()).dump() +
                             " is not supported; this build reads versions 1 and " +
                             std::to_string(kVersion));
    }
    config.dim = json.at("dim").get<int>();
    config.seed = json.at("seed").get<uint64_t>();
    config.hashes = json.at("hashes").get<int>();
    config.word_weight = json.at("word_weight").get<float>();
    config.stem_weight = json.at("stem_weight").get<float>();
    config.bigram_weight = json.at("bigram_weight").get<float>();
    config.ngram_weight = json.at("ngram_weight").get<float>();
    config.ngram_min = json.at("ngram_min").get<int>();
    config.ngram_max = json.at("ngram_max").get<int>();
    for (const auto& word : json.at("stop_words"))
      config.stop_words.insert(word.get<std::string>());
    if (json.contains("synonyms")) {
      config.synonyms = json.at("synonyms").get<std::map<std::string, std::string>>();
      config.forms =
          json.at("forms").get<std::map<std::string, std::map<std::string, std::string>>>();
    }
    if (json.contains("vocabulary")) {
      config.vocabulary = json.at("vocabulary").get<std::set<std::string>>();
    }
    config.read_prompts = json.value("read_prompts", false);
  } catch (const nlohmann::json::exception& e) {
    throw TextEncoderError(path + ": not a valid hashing text encoder file: " + e.what());
  }
  try {
    auto encoder = std::make_shared<HashingTextEncoder>(std::move(config));
    encoder->source_ = path;
    return encoder;
  } catch (const TextEncoderError& e) {
    throw TextEncoderError(path + ": " + e.what());
  }
}

void HashingTextEncoder::Save(const std::string& path) const {
  const nlohmann::json json = {{"format", kFormat},
                               {"version", kVersion},
                               {"dim", config_.dim},
                               {"seed", config_.seed},
                               {"hashes", config_.hashes},
                               {"word_weight", config_.word_weight},
                               {"stem_weight", config_.stem_weight},
                               {"bigram_weight", config_.bigram_weight},
                               {"ngram_weight", config_.ngram_weight},
                               {"ngram_min", config_.ngram_min},
                               {"ngram_max", config_.ngram_max},
                               {"stop_words", config_.stop_words},
                               {"synonyms", config_.synonyms},
                               {"forms", config_.forms},
                               {"vocabulary", config_.vocabulary},
                               {"read_prompts", config_.read_prompts}};
  std::ofstream out(path, std::ios::trunc);
  out << json.dump(2) << "\n";
  if (!out.flush()) throw TextEncoderError(path + ": cannot write the hashing text encoder file");
}

std::string HashingTextEncoder::name() const {
  return "hashing text encoder (dim " + std::to_string(config_.dim) + ", seed " +
         std::to_string(config_.seed) + (source_.empty() ? "" : ", " + source_) + ")";
}

std::vector<std::string> HashingTextEncoder::Tokens(const std::string& text) const {
  std::vector<std::string> words;
  std::string word;
  const auto flush = [&] {
    if (!word.empty() && config_.stop_words.count(word) == 0) words.push_back(word);
    word.clear();
  };
  for (char c : text) {
    const unsigned char u = static_cast<unsigned char>(c);
    if (u < 128 && std::isalnum(u)) {
      word.push_back(static_cast<char>(std::tolower(u)));
    } else {
      flush();
    }
  }
  flush();
  return words;
}

std::vector<std::string> HashingTextEncoder::ContentWords(const std::string& text) const {
  std::vector<std::string> words = Tokens(text);
  for (std::string& word : words) word = Substitute(word);
  return words;
}

PromptPlan HashingTextEncoder::Plan(const std::string& text) const {
  if (!config_.read_prompts) return {{text}, ""};
  const PromptReading reading = ReadPrompt(text);
  if (!reading.understood()) return {{text}, ""};
  // A model whose captions never layered an arm action over a walk or a turn ("walks forward
  // while waving the right hand") plays the two one after the other instead.
  const bool layers = config_.vocabulary.empty() || config_.vocabulary.count("waving") > 0;
  // Distances likewise, when the captions stated them.
  CanonicalCaptionOptions captions;
  captions.distances = config_.vocabulary.empty() || config_.vocabulary.count("metres") > 0;
  std::vector<ReadPart> parts;
  for (const ReadPart& part : reading.parts) {
    if (part.layered && !layers) {
      parts.push_back({part.action, false, {}});
      parts.push_back({part.layer, false, {}});
    } else {
      parts.push_back(part);
    }
  }
  PromptPlan plan;
  for (const ReadPart& part : parts) {
    plan.parts.push_back(CanonicalCaption(part, captions));
    if (!plan.reading.empty()) plan.reading += ", then ";
    plan.reading += DescribePart(part);
  }
  return plan;
}

PromptWords HashingTextEncoder::Words(const std::string& text) const {
  PromptWords words;
  words.any_known = false;
  std::set<std::string> read_words;
  if (config_.read_prompts) {
    const PromptReading reading = ReadPrompt(text);
    words.any_known = reading.understood();
    read_words.insert(reading.used_words.begin(), reading.used_words.end());
  }
  const auto unknown = [&](const std::string& word) {
    if (std::find(words.unknown.begin(), words.unknown.end(), word) == words.unknown.end()) {
      words.unknown.push_back(word);
    }
  };
  // Words here are runs of ASCII letters and digits and of non-ASCII bytes: Encode keeps only
  // the ASCII parts, so a word with non-ASCII letters ("fünf", any non-Latin script) has no
  // meaning of its own.
  std::string word;
  bool ascii = true;
  const auto flush = [&] {
    if (word.empty()) return;
    if (!ascii) {
      unknown(word);
    } else if (config_.read_prompts) {
      // With the reader, what it did not use means nothing to the motion ("tango", "crowd").
      if (config_.stop_words.count(word) == 0 && read_words.count(word) == 0) unknown(word);
    } else if (config_.stop_words.count(word) == 0) {
      if (known_stems_.empty() || known_stems_.count(Stem(Substitute(word))) > 0) {
        words.any_known = true;
      } else {
        unknown(word);
      }
    }
    word.clear();
    ascii = true;
  };
  for (char c : text) {
    const unsigned char u = static_cast<unsigned char>(c);
    if (u >= 128) {
      word.push_back(c);
      ascii = false;
    } else if (std::isalnum(u)) {
      word.push_back(static_cast<char>(std::tolower(u)));
    } else {
      flush();
    }
  }
  flush();
  return words;
}

void HashingTextEncoder::PrintVocabulary(std::ostream& out) const {
  out << name() << "\n";
  if (config_.vocabulary.empty()) {
    out << "Its file records no vocabulary: every word counts as known (a word the training "
           "captions did not use has only its character n-grams).\n";
  } else {
    out << config_.vocabulary.size()
        << " words of the training captions (each also with its other endings: walk, walks, "
           "walked, walking):\n";
    PrintWords(config_.vocabulary, out);
  }
  out << config_.synonyms.size()
      << " synonyms (the stem of a word -> the training word it is read as):\n";
  for (const auto& [stem, target] : config_.synonyms) {
    out << "  " << stem << " -> " << config_.forms.at(target).at("*") << "\n";
  }
  out << config_.stop_words.size() << " words left out as naming no motion:\n";
  PrintWords(config_.stop_words, out);
  if (config_.read_prompts) PrintReaderWords(out);
}

void HashingTextEncoder::AddHashed(const std::string& item, float weight,
                                   std::vector<float>* feature) const {
  for (int k = 0; k < config_.hashes; ++k) {
    const uint64_t h = Hash(config_.seed, item, static_cast<uint64_t>(k));
    const size_t index = static_cast<size_t>(h % static_cast<uint64_t>(config_.dim));
    (*feature)[index] += (h >> 63) ? -weight : weight;
  }
}

std::string HashingTextEncoder::Substitute(const std::string& word) const {
  if (config_.synonyms.empty()) return word;
  const auto synonym = config_.synonyms.find(Stem(word));
  if (synonym == config_.synonyms.end()) return word;
  const std::map<std::string, std::string>& forms = config_.forms.at(synonym->second);
  const auto same_ending = forms.find(Ending(word));
  return same_ending != forms.end() ? same_ending->second : forms.at("*");
}

std::string HashingTextEncoder::Ending(const std::string& word) {
  const std::string stem = Stem(word);
  for (const char* ending : {"ing", "ed"}) {
    const size_t n = std::char_traits<char>::length(ending);
    if (word.size() > n && word.compare(word.size() - n, n, ending) == 0 &&
        stem.size() < word.size())
      return ending;
  }
  if (stem.size() < word.size() && word.back() == 's') return "s";
  return "";
}

std::string HashingTextEncoder::Stem(const std::string& word) { return WordStem(word); }

std::vector<float> HashingTextEncoder::Encode(const std::string& text) const {
  std::vector<float> feature(static_cast<size_t>(config_.dim), 0.0f);
  const std::vector<std::string> words = ContentWords(text);
  std::vector<std::string> stems;
  for (const std::string& w : words) stems.push_back(Stem(w));
  for (size_t i = 0; i < words.size(); ++i) {
    const std::string& w = words[i];
    AddHashed("w:" + w, config_.word_weight, &feature);
    AddHashed("s:" + stems[i], config_.stem_weight, &feature);
    if (i + 1 < words.size()) {
      AddHashed("b:" + stems[i] + " " + stems[i + 1], config_.bigram_weight, &feature);
    }
    const std::string wrapped = "<" + w + ">";
    std::vector<std::string> grams;
    for (int n = config_.ngram_min; n <= config_.ngram_max; ++n) {
      for (size_t s = 0; s + n <= wrapped.size(); ++s) grams.push_back(wrapped.substr(s, n));
    }
    for (const std::string& g : grams) {
      AddHashed("#" + g, config_.ngram_weight / std::sqrt(static_cast<float>(grams.size())),
                &feature);
    }
  }
  double squares = 0.0;
  for (float v : feature) squares += static_cast<double>(v) * v;
  if (squares > 0.0) {
    const float inverse = static_cast<float>(1.0 / std::sqrt(squares));
    for (float& v : feature) v *= inverse;
  }
  return feature;
}

}  // namespace kinema::model
