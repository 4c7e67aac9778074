// The project's own text encoder: deterministic 768-dim features where captions of one motion
// family are closer to each other than to other families', unknown words degrade gracefully,
// and the empty text is the (zero) unconditional feature.
#include "model/text/hashing_text_encoder.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>

namespace kinema::model {
namespace {

double Cosine(const std::vector<float>& a, const std::vector<float>& b) {
  double ab = 0, aa = 0, bb = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    ab += static_cast<double>(a[i]) * b[i];
    aa += static_cast<double>(a[i]) * a[i];
    bb += static_cast<double>(b[i]) * b[i];
  }
  return aa > 0 && bb > 0 ? ab / std::sqrt(aa * bb) : 0.0;
}

double Norm(const std::vector<float>& a) {
  double squares = 0;
  for (float v : a) squares += static_cast<double>(v) * v;
  return std::sqrt(squares);
}

// Captions in the data set's phrasing (model/dataset/captions.h), a few per family.
const std::map<std::string, std::vector<std::string>>& Families() {
  static const auto* families = new std::map<std::string, std::vector<std::string>>{
      {"walk_forward",
       {"a person walks forward slowly", "someone walks forward at a normal pace",
        "a man walks straight ahead quickly", "the person walks forward"}},
      {"turn_left",
       {"a person turns to the left ninety degrees", "someone turns left",
        "a woman turns around to the left", "the person turns left in place"}},
      {"jump",
       {"a person jumps in place twice", "someone jumps up and down",
        "a man jumps in place three times", "the person jumps once"}},
      {"wave",
       {"a person waves with the right hand", "someone waves the right hand",
        "a woman waves with both hands", "the person waves hello with the left hand"}},
      {"squat",
       {"a person squats down twice", "someone does three squats", "a man squats down slowly",
        "the person squats once"}},
      {"spin",
       {"a person spins around one full turn", "someone spins around twice",
        "a woman spins in place", "the person spins around to the left"}},
  };
  return *families;
}

TEST(HashingTextEncoderTest, IsDeterministic768AndUnitLength) {
  const HashingTextEncoder encoder(DefaultHashingTextEncoderConfig());
  EXPECT_EQ(encoder.dim(), 768);
  const std::vector<float> a = encoder.Encode("a person walks forward slowly");
  ASSERT_EQ(a.size(), 768u);
  EXPECT_EQ(a, HashingTextEncoder(DefaultHashingTextEncoderConfig())
                   .Encode("a person walks forward slowly"));
  EXPECT_NEAR(Norm(a), 1.0, 1e-5);
  // Case, punctuation and the subject do not matter; the motion words do.
  EXPECT_EQ(a, encoder.Encode("Someone walks forward, slowly."));
  EXPECT_NE(a, encoder.Encode("a person walks backward slowly"));
  // Another seed is another encoder.
  HashingTextEncoderConfig other = DefaultHashingTextEncoderConfig();
  other.seed = 2;
  EXPECT_LT(std::abs(Cosine(a, HashingTextEncoder(other).Encode("a person walks forward slowly"))),
            0.5);
}

TEST(HashingTextEncoderTest, EmptyTextIsTheZeroUnconditionalFeature) {
  const HashingTextEncoder encoder(DefaultHashingTextEncoderConfig());
  const std::vector<float> zero(768, 0.0f);
  EXPECT_EQ(encoder.Encode(""), zero);
  EXPECT_EQ(encoder.Encode("  ,. "), zero);
  EXPECT_EQ(encoder.Encode("a person"), zero);  // only stop words: no content
}

TEST(HashingTextEncoderTest, SameFamilyIsCloserThanOtherFamilies) {
  const HashingTextEncoder encoder(DefaultHashingTextEncoderConfig());
  std::map<std::string, std::vector<std::vector<float>>> features;
  for (const auto& [family, captions] : Families()) {
    for (const std::string& c : captions) features[family].push_back(encoder.Encode(c));
  }
  for (const auto& [family, own] : features) {
    double within = 0, between = 0, max_between = -1;
    int n_within = 0, n_between = 0;
    for (size_t i = 0; i < own.size(); ++i) {
      for (size_t j = i + 1; j < own.size(); ++j, ++n_within) within += Cosine(own[i], own[j]);
      for (const auto& [other, theirs] : features) {
        if (other == family) continue;
        for (const auto& f : theirs) {
          const double c = Cosine(own[i], f);
          between += c;
          max_between = std::max(max_between, c);
          ++n_between;
        }
      }
    }
    within /= n_within;
    between /= n_between;
    EXPECT_GT(within, 0.3) << family;
    EXPECT_LT(between, 0.15) << family;
    EXPECT_GT(within, between + 0.25) << family << ": within " << within << ", between " << between
                                      << " (max " << max_between << ")";
    std::printf("%-13s mean cosine within %.3f, to other families %.3f (max %.3f)\n",
                family.c_str(), within, between, max_between);
  }
}

TEST(HashingTextEncoderTest, UnknownWordsDegradeGracefully) {
  const HashingTextEncoder encoder(DefaultHashingTextEncoderConfig());
  // A word never seen in training shares character n-grams with its relatives.
  const std::vector<float> walks = encoder.Encode("a person walks forward");
  const std::vector<float> walking = encoder.Encode("a person walking forward");
  EXPECT_GT(Cosine(walks, walking), 0.35);
  EXPECT_GT(Cosine(walks, walking),
            Cosine(encoder.Encode("a person jumps forward"), walking) + 0.1);
  EXPECT_GT(Cosine(encoder.Encode("walks"), encoder.Encode("walking")), 0.3);
  EXPECT_EQ(HashingTextEncoder::Stem("spinning"), "spin");
  EXPECT_EQ(HashingTextEncoder::Stem("waves"), HashingTextEncoder::Stem("waving"));
  EXPECT_EQ(HashingTextEncoder::Stem("rolls"), "roll");
  EXPECT_LT(std::abs(Cosine(encoder.Encode("jumps"), encoder.Encode("walking"))), 0.1);
  // A caption of unknown words is a valid, finite unit feature; odd bytes are separators.
  const std::vector<float> odd = encoder.Encode("zxqv \xc3\xa9lan flurbs!!");
  EXPECT_NEAR(Norm(odd), 1.0, 1e-5);
  EXPECT_LT(std::abs(Cosine(odd, walks)), 0.3);
}

TEST(HashingTextEncoderTest, FileRoundTripAndRegistry) {
  const std::string path = "/tmp/kinema-hashing-" + std::to_string(::getpid()) + ".json";
  HashingTextEncoder(DefaultHashingTextEncoderConfig()).Save(path);
  const std::shared_ptr<const TextEncoder> loaded = MakeTextEncoder({"hashing", path});
  EXPECT_EQ(loaded->Encode("someone jumps twice"),
            HashingTextEncoder(DefaultHashingTextEncoderConfig()).Encode("someone jumps twice"));
  EXPECT_NE(loaded->name().find("hashing"), std::string::npos);

  std::ofstream(path) << R"({"format": "kinema-hashing-text-encoder", "version": 1, "dim": 0,
    "seed": 1, "hashes": 2, "word_weight": 1, "stem_weight": 1, "bigram_weight": 1, "ngram_weight": 1,
    "ngram_min": 3, "ngram_max": 4, "stop_words": []})";
  try {
    MakeTextEncoder({"hashing", path});
    ADD_FAILURE() << "a zero dim was accepted";
  } catch (const TextEncoderError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("dim"), std::string::npos) << e.what();
  }
  std::ofstream(path) << R"({"format": "kinema-hashing-text-encoder", "version": 3})";
  EXPECT_THROW(MakeTextEncoder({"hashing", path}), TextEncoderError);
  // Version 1 files (before the lexicon) still load, with no synonyms.
  std::ofstream(path) << R"({"format": "kinema-hashing-text-encoder", "version": 1, "dim": 768,
    "seed": 1, "hashes": 2, "word_weight": 1, "stem_weight": 0.8, "bigram_weight": 0.6,
    "ngram_weight": 0.5, "ngram_min": 3, "ngram_max": 4, "stop_words": ["a"]})";
  EXPECT_TRUE(HashingTextEncoder::Load(path)->config().synonyms.empty());
  std::remove(path.c_str());
  EXPECT_THROW(MakeTextEncoder({"hashing", path}), TextEncoderError);  // missing file
}

HashingTextEncoderConfig WithLexicon() {
  HashingTextEncoderConfig config = DefaultHashingTextEncoderConfig();
  config.synonyms = {{"leap", "jump"}, {"twirl", "spin"}};
  config.forms = {{"jump", {{"*", "jumps"}, {"s", "jumps"}, {"ing", "jumping"}, {"", "jump"}}},
                  {"spin", {{"*", "spins"}}}};
  return config;
}

TEST(HashingTextEncoderTest, ALexiconWordEncodesAsItsTrainingWordWithTheSameEnding) {
  const HashingTextEncoder encoder(WithLexicon());
  EXPECT_EQ(encoder.Encode("someone leaps forward"), encoder.Encode("someone jumps forward"));
  EXPECT_EQ(encoder.Encode("leaping"), encoder.Encode("jumping"));
  EXPECT_EQ(encoder.Encode("a leap"), encoder.Encode("a jump"));
  EXPECT_EQ(encoder.Encode("she twirled"), encoder.Encode("she spins")) << "no -ed form: the *";
  EXPECT_EQ(encoder.ContentWords("an individual leaps"), (std::vector<std::string>{"jumps"}));
  EXPECT_NE(encoder.Encode("someone leapt"), encoder.Encode("someone jumps"))
      << "an irregular form has another stem: not in this lexicon";
}

TEST(HashingTextEncoderTest, ALexiconLeavesTrainingWordsAsTheyWere) {
  const HashingTextEncoder plain(DefaultHashingTextEncoderConfig());
  const HashingTextEncoder with(WithLexicon());
  for (const auto& [family, captions] : Families()) {
    for (const std::string& caption : captions) {
      EXPECT_EQ(with.Encode(caption), plain.Encode(caption)) << caption;
    }
  }
}

TEST(HashingTextEncoderTest, TheLexiconSurvivesTheFileAndABrokenOneIsRefused) {
  const std::string path = "/tmp/kinema-hashing-lexicon-" + std::to_string(::getpid()) + ".json";
  HashingTextEncoder(WithLexicon()).Save(path);
  const auto loaded = HashingTextEncoder::Load(path);
  EXPECT_EQ(loaded->config().synonyms, WithLexicon().synonyms);
  EXPECT_EQ(loaded->Encode("leaps"), HashingTextEncoder(WithLexicon()).Encode("jumps"));
  std::remove(path.c_str());

  HashingTextEncoderConfig broken = WithLexicon();
  broken.forms.erase("spin");
  try {
    HashingTextEncoder encoder(broken);
    ADD_FAILURE() << "a synonym without forms was accepted";
  } catch (const TextEncoderError& e) {
    EXPECT_NE(std::string(e.what()).find("twirl"), std::string::npos) << e.what();
  }
}

TEST(HashingTextEncoderTest, WordsOutsideTheVocabularyAndItsSynonymsAreUnknown) {
  HashingTextEncoderConfig config = WithLexicon();
  config.vocabulary = {"jumps", "spins", "walks", "forward"};
  const HashingTextEncoder encoder(config);
  // Other endings of a training word and lexicon synonyms are known; stop words are neither.
  const PromptWords known = encoder.Words("The man LEAPS forward, then walking; she twirled");
  EXPECT_TRUE(known.any_known);
  EXPECT_EQ(known.unknown, std::vector<std::string>{"then"});
  const PromptWords salsa = encoder.Words("a person dances the salsa, dances!");
  EXPECT_FALSE(salsa.any_known);
  EXPECT_EQ(salsa.unknown, (std::vector<std::string>{"dances", "salsa"}));
  const PromptWords subject = encoder.Words("a person");
  EXPECT_FALSE(subject.any_known);
  EXPECT_TRUE(subject.unknown.empty());
  // Digits are words too: unknown unless the training captions used them.
  EXPECT_EQ(encoder.Words("walks 3 metres").unknown, (std::vector<std::string>{"3", "metres"}));

  // Without a vocabulary every word counts as known (files before it), but for those that are
  // not ASCII: the encoder sees only a word's ASCII letters.
  const PromptWords any = HashingTextEncoder(WithLexicon()).Words("a person dances the salsa");
  EXPECT_TRUE(any.any_known);
  EXPECT_TRUE(any.unknown.empty());
  const PromptWords cyrillic =
      HashingTextEncoder(WithLexicon()).Words("\xd0\xb8\xd0\xb4\xd1\x91\xd1\x82, Caf\xc3\xa9!");
  EXPECT_FALSE(cyrillic.any_known);
  EXPECT_EQ(cyrillic.unknown,
            (std::vector<std::string>{"\xd0\xb8\xd0\xb4\xd1\x91\xd1\x82", "caf\xc3\xa9"}));

  // The vocabulary survives the file; it must hold the synonyms' training words.
  const std::string path = "/tmp/kinema-hashing-words-" + std::to_string(::getpid()) + ".json";
  encoder.Save(path);
  EXPECT_EQ(HashingTextEncoder::Load(path)->config().vocabulary, config.vocabulary);
  std::remove(path.c_str());
  config.vocabulary.erase("spins");
  EXPECT_THROW(HashingTextEncoder{config}, TextEncoderError);
}

// With read_prompts the encoder plays the reader's captions, and a prompt is known when it reads
// a motion: its unknown words are those neither the reader used nor the vocabulary holds.
TEST(HashingTextEncoderTest, ReadPromptsPlansTheReadPartsAndJudgesTheirWords) {
  HashingTextEncoderConfig config = WithLexicon();
  config.vocabulary = {"jumps", "spins", "walks", "forward", "turns", "left", "ninety", "degrees"};
  const PromptPlan verbatim = HashingTextEncoder(config).Plan("walk ahead, then turn left");
  EXPECT_EQ(verbatim.parts, std::vector<std::string>{"walk ahead, then turn left"});
  EXPECT_TRUE(verbatim.reading.empty());

  config.read_prompts = true;
  const HashingTextEncoder encoder(config);
  const PromptPlan plan = encoder.Plan("She strolls ahead, then pivots 90 degrees to the left.");
  EXPECT_EQ(plan.parts, (std::vector<std::string>{"a person walks forward slowly",
                                                  "a person turns to the left ninety degrees"}));
  EXPECT_EQ(plan.reading, "walk forward slowly, then turn left 90 deg");
  // An arm action during a turn: one after the other for a vocabulary without layered captions.
  EXPECT_EQ(encoder.Plan("turn left and wave").parts,
            (std::vector<std::string>{"a person turns to the left ninety degrees",
                                      "a person waves with the right hand"}));
  HashingTextEncoderConfig layered = config;
  layered.vocabulary.insert({"waving", "waves"});
  EXPECT_EQ(HashingTextEncoder(layered).Plan("turn left and wave").parts,
            std::vector<std::string>{
                "a person turns to the left ninety degrees while waving the right hand"});
  // Nothing read: played as typed, and refused by its words.
  EXPECT_EQ(encoder.Plan("a person dances the salsa").parts,
            std::vector<std::string>{"a person dances the salsa"});
  const PromptWords salsa = encoder.Words("a person dances the salsa");
  EXPECT_FALSE(salsa.any_known);
  EXPECT_EQ(salsa.unknown, (std::vector<std::string>{"dances", "salsa"}));
  const PromptWords shelf = encoder.Words("reach up to the top shelf");
  EXPECT_TRUE(shelf.any_known);
  EXPECT_EQ(shelf.unknown, std::vector<std::string>{"shelf"});
  EXPECT_TRUE(encoder.Words("hop 2 times, then turn a hundred and eighty degrees").unknown.empty());

  const std::string path = "/tmp/kinema-hashing-read-" + std::to_string(::getpid()) + ".json";
  encoder.Save(path);
  EXPECT_TRUE(HashingTextEncoder::Load(path)->config().read_prompts);
  std::remove(path.c_str());
}

TEST(HashingTextEncoderTest, TheVocabularyIsPrintedForPeople) {
  HashingTextEncoderConfig config = WithLexicon();
  config.vocabulary = {"jumps", "spins"};
  std::ostringstream out;
  HashingTextEncoder(config).PrintVocabulary(out);
  EXPECT_NE(out.str().find("2 words of the training captions"), std::string::npos) << out.str();
  EXPECT_NE(out.str().find("  jumps spins\n"), std::string::npos) << out.str();
  EXPECT_NE(out.str().find("  leap -> jumps\n"), std::string::npos) << out.str();
  EXPECT_NE(out.str().find(" person "), std::string::npos) << out.str();
  std::ostringstream none;
  HashingTextEncoder(WithLexicon()).PrintVocabulary(none);
  EXPECT_NE(none.str().find("no vocabulary"), std::string::npos) << none.str();
  EXPECT_EQ(out.str().find("prompt reader"), std::string::npos);
  // With the reader, its motion words too.
  config.read_prompts = true;
  std::ostringstream read;
  HashingTextEncoder(config).PrintVocabulary(read);
  EXPECT_NE(read.str().find("The prompt reader reads these words"), std::string::npos);
  EXPECT_NE(read.str().find("  spin: spin spun twirl"), std::string::npos) << read.str();
}

TEST(HashingTextEncoderTest, EndingIsWhatStemRemoves) {
  EXPECT_EQ(HashingTextEncoder::Ending("walks"), "s");
  EXPECT_EQ(HashingTextEncoder::Ending("waves"), "s");
  EXPECT_EQ(HashingTextEncoder::Ending("spinning"), "ing");
  EXPECT_EQ(HashingTextEncoder::Ending("jumped"), "ed");
  EXPECT_EQ(HashingTextEncoder::Ending("wave"), "");
  EXPECT_EQ(HashingTextEncoder::Ending("roll"), "");
  EXPECT_EQ(HashingTextEncoder::Ending("is"), "") << "too short to carry an ending";
}

}  // namespace
}  // namespace kinema::model
