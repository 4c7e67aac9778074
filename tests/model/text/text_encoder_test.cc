#include "model/text/text_encoder.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <sstream>

namespace kinema::model {
namespace {

std::string TempPath(const std::string& name) {
  return "/tmp/kinema-text-" + std::to_string(::getpid()) + "-" + name;
}

void ExpectRejected(const std::string& json, const std::string& needle) {
  const std::string path = TempPath("bad.json");
  std::ofstream(path) << json;
  try {
    EmbeddingTable::Load(path);
    ADD_FAILURE() << "accepted; expected an error mentioning '" << needle << "'";
  } catch (const TextEncoderError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  std::remove(path.c_str());
}

TEST(TextEncoderTest, TableRoundTripsExactlyAndNamesMissingPrompts) {
  const std::vector<float> a = {0.1f, -0.25f, 1e-7f}, empty = {0.0f, 1.0f, -2.0f};
  EmbeddingTable table({{"a person walks", a}, {"", empty}}, 3, "test-encoder");
  const std::string path = TempPath("table.json");
  table.Save(path);
  const std::shared_ptr<const TextEncoder> loaded = MakeTextEncoder({"table", path});
  EXPECT_EQ(loaded->dim(), 3);
  EXPECT_EQ(loaded->Encode("a person walks"), a);  // float32 values survive JSON exactly
  EXPECT_EQ(loaded->Encode(""), empty);
  EXPECT_NE(loaded->name().find("test-encoder"), std::string::npos);
  try {
    loaded->Encode("a person runs");
    ADD_FAILURE();
  } catch (const TextEncoderError& e) {
    EXPECT_NE(std::string(e.what()).find("'a person runs'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  // A table takes its prompts as meant: no unknown words; its vocabulary is its prompts.
  const PromptWords words = loaded->Words("a person walks");
  EXPECT_TRUE(words.any_known);
  EXPECT_TRUE(words.unknown.empty());
  std::ostringstream vocabulary;
  loaded->PrintVocabulary(vocabulary);
  EXPECT_NE(vocabulary.str().find("\n  a person walks\n"), std::string::npos) << vocabulary.str();
  std::remove(path.c_str());
}

TEST(TextEncoderTest, BadTablesAndKindsAreClearErrors) {
  ExpectRejected("{", "not a valid table");
  ExpectRejected(R"({"format": "kinema-text-embeddings", "version": "one"})", "not a valid table");
  ExpectRejected(R"({"format": "other"})", "not a text embedding table");
  ExpectRejected(R"({"format": "kinema-text-embeddings", "version": 2})", "version 2");
  ExpectRejected(R"({"format": "kinema-text-embeddings", "version": 1, "dim": 2})",
                 "\"embeddings\"");
  ExpectRejected(R"({"format": "kinema-text-embeddings", "version": 1, "dim": 2,
                    "embeddings": {"x": [1, 2, 3]}})",
                 "has 3 values, expected 2");
  ExpectRejected(R"({"format": "kinema-text-embeddings", "version": 1, "dim": 2,
                    "embeddings": {"x": [1, "a"]}})",
                 "non-number");
  EXPECT_THROW(MakeTextEncoder({"sentence-t5", "x"}), TextEncoderError);
  EXPECT_THROW(MakeTextEncoder({"table", ""}), TextEncoderError);
  EXPECT_THROW(EmbeddingTable({{"x", {NAN}}}, 1, "t"), TextEncoderError);
}

}  // namespace
}  // namespace kinema::model
