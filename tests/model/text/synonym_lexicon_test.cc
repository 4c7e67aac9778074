// The synonym lexicon from the real WordNet (Debian's wordnet-base, through wordnet-dev).
#include "model/text/synonym_lexicon.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace kinema::model {
namespace {

const std::vector<std::string>& Captions() {
  static const std::vector<std::string> captions = {
      "a person jumps forward",       "someone jumps in place twice",
      "a man walks slowly",           "the person walks forward",
      "a woman turns left",           "someone spins around",
      "a person squats down",         "a person kicks with the right foot",
      "someone waves the right hand", "a man stops"};
  return captions;
}

class SynonymLexiconTest : public ::testing::Test {
 protected:
  SynonymLexiconTest()
      : base_(DefaultHashingTextEncoderConfig()),
        lexicon_(BuildSynonymLexicon(Captions(), base_)) {}
  HashingTextEncoder base_;
  SynonymLexicon lexicon_;
};

TEST_F(SynonymLexiconTest, MapsWordNetSynonymsAndHyponymsToTrainingWords) {
  const auto target = [&](const std::string& stem) {
    const auto it = lexicon_.synonyms.find(stem);
    return it == lexicon_.synonyms.end() ? std::string("(none)") : it->second;
  };
  EXPECT_EQ(target("leap"), "jump");    // a synonym: {jump, leap, bound, spring}
  EXPECT_EQ(target("stroll"), "walk");  // a hyponym: a kind of walk
  EXPECT_EQ(target("twirl"), "spin");
  EXPECT_EQ(target("hunker"), "squat");
  EXPECT_EQ(target("halt"), "stop");
  EXPECT_EQ(lexicon_.training_words, 18u);
  EXPECT_GT(lexicon_.found_in_wordnet, 12u);
  EXPECT_GT(lexicon_.synonyms.size(), 100u);
}

TEST_F(SynonymLexiconTest, NeverRemapsATrainingStemOrAStopWord) {
  for (const std::string& caption : Captions()) {
    for (const std::string& w : base_.ContentWords(caption)) {
      EXPECT_EQ(lexicon_.synonyms.count(HashingTextEncoder::Stem(w)), 0u) << w;
    }
  }
  for (const std::string& stop : base_.config().stop_words) {
    EXPECT_EQ(lexicon_.synonyms.count(stop), 0u) << stop;
  }
  for (const auto& [from, to] : lexicon_.synonyms) {
    ASSERT_EQ(lexicon_.forms.count(to), 1u) << to;
    EXPECT_EQ(lexicon_.forms.at(to).count("*"), 1u) << to;
  }
}

TEST_F(SynonymLexiconTest, AnEncoderWithItUnderstandsAnUnseenPhrasing) {
  HashingTextEncoderConfig config = base_.config();
  config.synonyms = lexicon_.synonyms;
  config.forms = lexicon_.forms;
  const HashingTextEncoder encoder(config);
  EXPECT_EQ(encoder.Encode("an individual leaps forward"),
            encoder.Encode("a person jumps forward"));
  EXPECT_EQ(encoder.Encode("someone strolls forward"), encoder.Encode("someone walks forward"));
  EXPECT_NE(base_.Encode("an individual leaps forward"), base_.Encode("a person jumps forward"));

  const LexiconCoverage c =
      Coverage({"an individual leaps forward", "someone strolls", "a person xqzzy"}, Captions(),
               encoder, lexicon_);
  EXPECT_EQ(c.unknown_words, 3u);  // leaps, strolls, xqzzy
  EXPECT_EQ(c.mapped, 2u);
}

TEST(SynonymLexiconErrorTest, AMissingWordNetIsAClearError) {
  const HashingTextEncoder base(DefaultHashingTextEncoderConfig());
  try {
    BuildSynonymLexicon(Captions(), base, "/nonexistent/wordnet");
    ADD_FAILURE() << "no error without WordNet";
  } catch (const LexiconError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/wordnet"), std::string::npos) << e.what();
  }
  // The library can be pointed back at the real data.
  EXPECT_FALSE(BuildSynonymLexicon(Captions(), base, "/usr/share/wordnet").synonyms.empty());
}

}  // namespace
}  // namespace kinema::model
