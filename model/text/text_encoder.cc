#include "model/text/text_encoder.h"

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "model/text/hashing_text_encoder.h"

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
  const auto it = table_.find(text);
  if (it == table_.end()) {
    throw TextEncoderError(
        "no precomputed text embedding for the prompt '" + text + "' in " +
        (source_.empty() ? "the table" : source_) + " (" + std::to_string(table_.size()) +
        " prompts); add it to the table (launch/write_embeddings.py writes the table)");
  }
  return it->second;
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
  throw TextEncoderError("unknown text encoder kind '" + config.kind +
                         "' (known kinds: table, hashing)");
}

}  // namespace kinema::model
