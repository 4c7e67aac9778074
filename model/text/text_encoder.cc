#include "model/text/text_encoder.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "model/text/hashing_text_encoder.h"
#include "model/text/sentence_t5.h"

namespace kinema::model {
namespace {

constexpr char kFormat[] = "kinema-text-embeddings";
constexpr int kVersion = 1;

}  // namespace

EmbeddingTable::EmbeddingTable(std::map<std::string, std::vector<float>> table, int dim,
                               std::string encoder)
    : table_(std::move(table)), dim_(dim), encoder_(std::move(encoder)) {
  if (dim_ <= 0)
    throw TextEncoderError("embedding table: dim must be positive, got " + std::to_string(dim_));
  for (const auto& [prompt, vector] : table_) {
    if (static_cast<int>(vector.size()) != dim_) {
      throw TextEncoderError("embedding table: the vector for '" + prompt + "' has " +
                             std::to_string(vector.size()) + " values, expected " +
                             std::to_string(dim_));
    }
    for (float v : vector) {
      if (!std::isfinite(v))
        throw TextEncoderError("embedding table: the vector for '" + prompt + "' is not finite");
    }
  }
}

std::shared_ptr<const EmbeddingTable> EmbeddingTable::Load(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw TextEncoderError(path + ": cannot open the text embedding table");
  std::shared_ptr<EmbeddingTable> result;
  try {
    const nlohmann::json json = nlohmann::json::parse(in);
    if (!json.is_object() || json.value("format", std::string()) != kFormat) {
      throw TextEncoderError(path + ": not a text embedding table (\"format\" must be \"" +
                             kFormat + "\")");
    }
    if (json.value("version", 0) != kVersion) {
      throw TextEncoderError(
          path + ": table version " + json.value("version", nlohmann::json()).dump() +
          " is not supported; this build reads version " + std::to_string(kVersion));
    }
    if (!json.contains("dim") || !json["dim"].is_number_integer() || !json.contains("embeddings") ||
        !json["embeddings"].is_object()) {
      throw TextEncoderError(path + ": needs an integer \"dim\" and an object \"embeddings\"");
    }
    std::map<std::string, std::vector<float>> table;
    for (const auto& [prompt, vector] : json["embeddings"].items()) {
      if (!vector.is_array())
        throw TextEncoderError(path + ": the entry for '" + prompt + "' is not an array");
      std::vector<float> values;
      values.reserve(vector.size());
      for (const auto& v : vector) {
        if (!v.is_number())
          throw TextEncoderError(path + ": the entry for '" + prompt + "' holds a non-number");
        values.push_back(v.get<float>());
      }
      table.emplace(prompt, std::move(values));
    }
    const std::string encoder = json.contains("encoder") && json["encoder"].is_string()
                                    ? json["encoder"].get<std::string>()
                                    : std::string();
    result = std::make_shared<EmbeddingTable>(std::move(table), json["dim"].get<int>(), encoder);
  } catch (const nlohmann::json::exception& e) {
    throw TextEncoderError(path + ": not a valid table: " + e.what());
  } catch (const TextEncoderError& e) {
    const std::string what = e.what();
    throw TextEncoderError(what.rfind(path, 0) == 0 ? what : path + ": " + what);
  }
  result->source_ = path;
  return result;
}

void EmbeddingTable::Save(const std::string& path) const {
  nlohmann::json json = {{"format", kFormat},
                         {"version", kVersion},
                         {"encoder", encoder_},
                         {"dim", dim_},
                         {"embeddings", table_}};
  std::ofstream out(path, std::ios::trunc);
  out << json.dump() << "\n";
  if (!out.flush()) throw TextEncoderError(path + ": cannot write the text embedding table");
}

std::string EmbeddingTable::name() const {
  return (encoder_.empty() ? std::string("text") : encoder_) + " embedding table (" +
         std::to_string(table_.size()) + " prompts)";
}

std::vector<float> EmbeddingTable::Encode(const std::string& text) const {
  const std::vector<float>* vector = Find(text);
  if (vector == nullptr) {
    throw TextEncoderError(
        "no precomputed text embedding for the prompt '" + text + "' in " +
        (source_.empty() ? "the table" : source_) + " (" + std::to_string(table_.size()) +
        " prompts); add it to the table (launch/write_embeddings.py writes the table), or use the "
        "sentence-t5 encoder, which takes any prompt");
  }
  return *vector;
}

const std::vector<float>* EmbeddingTable::Find(const std::string& text) const {
  const auto it = table_.find(text);
  return it == table_.end() ? nullptr : &it->second;
}

CachedTextEncoder::CachedTextEncoder(std::shared_ptr<const EmbeddingTable> cache,
                                     std::shared_ptr<const TextEncoder> encoder)
    : cache_(std::move(cache)), encoder_(std::move(encoder)) {
  if (cache_->dim() != encoder_->dim()) {
    throw TextEncoderError("the cache table " + cache_->name() + " has " +
                           std::to_string(cache_->dim()) + " values per prompt, the encoder " +
                           encoder_->name() + " " + std::to_string(encoder_->dim()));
  }
}

std::string CachedTextEncoder::name() const {
  return encoder_->name() + ", with a cache of " + std::to_string(cache_->size()) + " prompts";
}

std::vector<float> CachedTextEncoder::Encode(const std::string& text) const {
  return EncodePausing(text, {});
}

std::vector<float> CachedTextEncoder::EncodePausing(const std::string& text,
                                                    const EncodePause& pause) const {
  if (const std::vector<float>* cached = cache_->Find(text)) return *cached;
  return encoder_->EncodePausing(text, pause);
}

std::vector<float> TextEncoder::EncodePausing(const std::string& text, const EncodePause&) const {
  return Encode(text);
}

PromptWords TextEncoder::Words(const std::string&) const { return {}; }

PromptPlan TextEncoder::Plan(const std::string& text) const { return {{text}, ""}; }

void EmbeddingTable::PrintVocabulary(std::ostream& out) const {
  out << name() << ": these prompts, each matched exactly (byte for byte)\n";
  for (const auto& [prompt, feature] : table_) out << "  " << prompt << "\n";
}

std::shared_ptr<const TextEncoder> MakeTextEncoder(const TextEncoderConfig& config) {
  if (config.kind == "table") {
    if (config.path.empty())
      throw TextEncoderError("text encoder 'table' needs a path to the table file");
    return EmbeddingTable::Load(config.path);
  }
  if (config.kind == "hashing") {
    if (config.path.empty())
      return std::make_shared<HashingTextEncoder>(DefaultHashingTextEncoderConfig());
    return HashingTextEncoder::Load(config.path);
  }
  if (config.kind == "sentence-t5") {
    if (config.path.empty()) {
      throw TextEncoderError(
          "text encoder 'sentence-t5' needs a path to the sentence-transformers folder");
    }
    const int threads = config.threads > 0
                            ? config.threads
                            : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
    std::shared_ptr<const TextEncoder> encoder = SentenceT5Encoder::Load(config.path, threads);
    if (config.cache.empty()) return encoder;
    return std::make_shared<CachedTextEncoder>(EmbeddingTable::Load(config.cache), encoder);
  }
  throw TextEncoderError("unknown text encoder kind '" + config.kind +
                         "' (known kinds: table, hashing, sentence-t5)");
}

}  // namespace kinema::model
