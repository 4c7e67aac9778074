#include "model/text/synonym_lexicon.h"

#include <wn.h>

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <set>
#include <vector>

namespace kinema::model {
namespace {

// A plain lowercase word as the encoder sees one (no multi-word entries, no hyphens, no
// capitalised names); WordNet adjectives may carry a "(a)" / "(p)" marker, which is dropped.
bool PlainWord(std::string* word) {
  const size_t marker = word->find('(');
  if (marker != std::string::npos) word->erase(marker);
  if (word->size() < 3) return false;
  return std::all_of(word->begin(), word->end(), [](char c) { return c >= 'a' && c <= 'z'; });
}

// The WordNet base forms of `word` in part of speech `pos`: the word itself if WordNet has it,
// and what WordNet's morphology gives ("jumps" -> "jump").
std::vector<std::string> BaseForms(const std::string& word, int pos) {
  std::vector<std::string> forms;
  std::vector<char> buffer(word.begin(), word.end());
  buffer.push_back('\0');
  if (IndexPtr index = index_lookup(buffer.data(), pos)) {
    forms.push_back(word);
    free_index(index);
  }
  for (char* base = morphstr(buffer.data(), pos); base != nullptr; base = morphstr(nullptr, pos)) {
    if (std::find(forms.begin(), forms.end(), base) == forms.end()) forms.emplace_back(base);
  }
  return forms;
}

// Where the synset at `offset` ranks among the senses of `word` (0: its most frequent sense),
// or `fallback` when WordNet does not list it there.
int SenseRank(const std::string& word, int pos, long offset, int fallback) {
  std::vector<char> buffer(word.begin(), word.end());
  buffer.push_back('\0');
  IndexPtr index = index_lookup(buffer.data(), pos);
  if (index == nullptr) return fallback;
  int rank = fallback;
  for (int k = 0; k < index->off_cnt; ++k) {
    if (static_cast<long>(index->offset[k]) == offset) {
      rank = k;
      break;
    }
  }
  free_index(index);
  return rank;
}

// `encoder` without its lexicon: what a model trained on the plain captions sees.
HashingTextEncoder WithoutLexicon(const HashingTextEncoder& encoder) {
  HashingTextEncoderConfig config = encoder.config();
  config.synonyms.clear();
  config.forms.clear();
  return HashingTextEncoder(config);
}

struct Candidate {
  double score = 0.0;
  std::string target;  // training stem
  long frequency = 0;  // of the target in the training captions
};

// Opens WordNet's data files from `wordnet_dir` (empty: the library's default directory).
// Throws LexiconError when they are not there.
void OpenWordNet(const std::string& wordnet_dir) {
  if (!wordnet_dir.empty()) setenv("WNSEARCHDIR", wordnet_dir.c_str(), 1);
  if ((wordnet_dir.empty() ? wninit() : re_wninit()) != 0) {
    throw LexiconError(
        "cannot open WordNet" +
        (wordnet_dir.empty() ? std::string(" (install wordnet-base)") : " in " + wordnet_dir) +
        ": its data files (data.verb, index.verb, ...) were not found");
  }
}

// The training vocabulary: word and stem frequencies, and each stem's most frequent word per
// ending.
struct TrainingVocabulary {
  std::map<std::string, long> word_count, stem_count;
  // stem -> ending ("*": any ending) -> (count, word)
  std::map<std::string, std::map<std::string, std::pair<long, std::string>>> best_form;
};

TrainingVocabulary CountVocabulary(const std::vector<std::string>& training_captions,
                                   const HashingTextEncoder& base) {
  TrainingVocabulary v;
  for (const std::string& caption : training_captions) {
    for (const std::string& w : base.ContentWords(caption)) {
      ++v.word_count[w];
      ++v.stem_count[HashingTextEncoder::Stem(w)];
    }
  }
  for (const auto& [w, n] : v.word_count) {
    const std::string stem = HashingTextEncoder::Stem(w);
    for (const std::string& ending : {HashingTextEncoder::Ending(w), std::string("*")}) {
      std::pair<long, std::string>& best = v.best_form[stem][ending];
      if (n > best.first) best = {n, w};
    }
  }
  return v;
}

// The search of WordNet for the words that may stand for training words: for each WordNet
// word's stem, the best training stem it maps to.
class CandidateSearch {
 public:
  CandidateSearch(const TrainingVocabulary& vocabulary, const std::set<std::string>& stop_words)
      : vocabulary_(vocabulary), stop_words_(stop_words) {}

  // Offers the words of every sense of every base form of training word `w` in each part of
  // speech; false when WordNet has none of them.
  bool SearchWord(const std::string& w) {
    const std::string target = HashingTextEncoder::Stem(w);
    bool found = false;
    for (int pos : {VERB, NOUN, ADJ, ADV}) {
      for (const std::string& lemma : BaseForms(w, pos)) {
        found = OfferSenses(lemma, pos, target) || found;
      }
    }
    return found;
  }

  const std::map<std::string, Candidate>& candidates() const { return candidates_; }

 private:
  // Offers the synonyms and hyponyms of each sense of `lemma` in part of speech `pos` for
  // training stem `target`; false when WordNet does not have the lemma.
  bool OfferSenses(const std::string& lemma, int pos, const std::string& target) {
    std::vector<char> buffer(lemma.begin(), lemma.end());
    buffer.push_back('\0');
    IndexPtr index = index_lookup(buffer.data(), pos);
    if (index == nullptr) return false;
    for (int rank = 0; rank < index->off_cnt; ++rank) {
      const long offset = static_cast<long>(index->offset[rank]);
      SynsetPtr synset = read_synset(pos, offset, buffer.data());
      if (synset == nullptr) continue;
      OfferSynset(synset, pos, offset, rank, target);
      free_synset(synset);
    }
    free_index(index);
    return true;
  }

  // The words of `synset` (sense `rank` of the training word, at `offset`) as synonyms, and the
  // words of its hyponyms in the same part of speech.
  void OfferSynset(SynsetPtr synset, int pos, long offset, int rank, const std::string& target) {
    for (int k = 0; k < synset->wcount; ++k) {
      Offer(synset->words[k], pos, offset, 1.0, rank, target);
    }
    for (int p = 0; p < synset->ptrcount; ++p) {
      if (synset->ptrtyp[p] != HYPOPTR || synset->ppos[p] != pos) continue;
      SynsetPtr hyponym = read_synset(pos, synset->ptroff[p], nullptr);
      if (hyponym == nullptr) continue;
      for (int k = 0; k < hyponym->wcount; ++k) {
        Offer(hyponym->words[k], pos, synset->ptroff[p], 0.5, rank, target);
      }
      free_synset(hyponym);
    }
  }

  // A word of the synset at `offset`, `relation` 1 for a synonym and 0.5 for a hyponym. The
  // score is how central that synset is to the word itself ("race" means "run" first, and
  // "move" only in a later sense), then to the training word (`target_rank`).
  void Offer(std::string word, int pos, long offset, double relation, int target_rank,
             const std::string& target) {
    if (!PlainWord(&word) || stop_words_.count(word) > 0) return;
    const std::string key = HashingTextEncoder::Stem(word);
    if (vocabulary_.stem_count.count(key) > 0) return;  // a training stem keeps its own meaning
    const int rank = SenseRank(word, pos, offset, 20);
    const double score = relation / (1 + rank) + 0.01 * relation / (1 + target_rank);
    Candidate& c = candidates_[key];
    const long frequency = vocabulary_.stem_count.at(target);
    if (score > c.score || (score == c.score && frequency > c.frequency)) {
      c = {score, target, frequency};
    }
  }

  const TrainingVocabulary& vocabulary_;
  const std::set<std::string>& stop_words_;
  std::map<std::string, Candidate> candidates_;  // WordNet word's stem -> best training stem
};

}  // namespace

SynonymLexicon BuildSynonymLexicon(const std::vector<std::string>& training_captions,
                                   const HashingTextEncoder& encoder,
                                   const std::string& wordnet_dir) {
  OpenWordNet(wordnet_dir);
  const HashingTextEncoder base = WithoutLexicon(encoder);
  const TrainingVocabulary vocabulary = CountVocabulary(training_captions, base);
  SynonymLexicon lexicon;
  lexicon.training_words = vocabulary.word_count.size();
  lexicon.training_stems = vocabulary.stem_count.size();
  CandidateSearch search(vocabulary, base.config().stop_words);
  for (const auto& [w, n] : vocabulary.word_count) {
    lexicon.found_in_wordnet += search.SearchWord(w) ? 1 : 0;
  }
  for (const auto& [word, n] : vocabulary.word_count) lexicon.vocabulary.insert(word);
  for (const auto& [key, c] : search.candidates()) {
    lexicon.synonyms[key] = c.target;
    for (const auto& [ending, form] : vocabulary.best_form.at(c.target)) {
      lexicon.forms[c.target][ending] = form.second;
    }
  }
  return lexicon;
}

LexiconCoverage Coverage(const std::vector<std::string>& texts,
                         const std::vector<std::string>& training_captions,
                         const HashingTextEncoder& base_encoder, const SynonymLexicon& lexicon) {
  const HashingTextEncoder base = WithoutLexicon(base_encoder);
  std::set<std::string> training_stems;
  for (const std::string& caption : training_captions) {
    for (const std::string& w : base.ContentWords(caption)) {
      training_stems.insert(HashingTextEncoder::Stem(w));
    }
  }
  std::set<std::string> unknown;
  for (const std::string& text : texts) {
    for (const std::string& w : base.ContentWords(text)) {
      if (training_stems.count(HashingTextEncoder::Stem(w)) == 0) unknown.insert(w);
    }
  }
  LexiconCoverage coverage;
  coverage.unknown_words = unknown.size();
  for (const std::string& w : unknown) {
    coverage.mapped += lexicon.synonyms.count(HashingTextEncoder::Stem(w));
  }
  return coverage;
}

}  // namespace kinema::model
