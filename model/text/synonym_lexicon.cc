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

}  // namespace

SynonymLexicon BuildSynonymLexicon(const std::vector<std::string>& training_captions,
                                   const HashingTextEncoder& encoder,
                                   const std::string& wordnet_dir) {
  if (!wordnet_dir.empty()) setenv("WNSEARCHDIR", wordnet_dir.c_str(), 1);
  if ((wordnet_dir.empty() ? wninit() : re_wninit()) != 0) {
    throw LexiconError(
        "cannot open WordNet" +
        (wordnet_dir.empty() ? std::string(" (install wordnet-base)") : " in " + wordnet_dir) +
        ": its data files (data.verb, index.verb, ...) were not found");
  }
  const HashingTextEncoder base = WithoutLexicon(encoder);
  const std::set<std::string>& stop_words = base.config().stop_words;

  // The training vocabulary: word and stem frequencies, and each stem's most frequent word per
  // ending.
  std::map<std::string, long> word_count, stem_count;
  for (const std::string& caption : training_captions) {
    for (const std::string& w : base.ContentWords(caption)) {
      ++word_count[w];
      ++stem_count[HashingTextEncoder::Stem(w)];
    }
  }
  std::map<std::string, std::map<std::string, std::pair<long, std::string>>> best_form;
  for (const auto& [w, n] : word_count) {
    const std::string stem = HashingTextEncoder::Stem(w);
    for (const std::string& ending : {HashingTextEncoder::Ending(w), std::string("*")}) {
      std::pair<long, std::string>& best = best_form[stem][ending];
      if (n > best.first) best = {n, w};
    }
  }

  SynonymLexicon lexicon;
  lexicon.training_words = word_count.size();
  lexicon.training_stems = stem_count.size();
  std::map<std::string, Candidate> candidates;  // WordNet word's stem -> best training stem
  // A word of the synset at `offset`, `relation` 1 for a synonym and 0.5 for a hyponym. The
  // score is how central that synset is to the word itself ("race" means "run" first, and
  // "move" only in a later sense), then to the training word (`target_rank`).
  const auto offer = [&](std::string word, int pos, long offset, double relation, int target_rank,
                         const std::string& target) {
    if (!PlainWord(&word) || stop_words.count(word) > 0) return;
    const std::string key = HashingTextEncoder::Stem(word);
    if (stem_count.count(key) > 0) return;  // a training stem keeps its own meaning
    const int rank = SenseRank(word, pos, offset, 20);
    const double score = relation / (1 + rank) + 0.01 * relation / (1 + target_rank);
    Candidate& c = candidates[key];
    const long frequency = stem_count[target];
    if (score > c.score || (score == c.score && frequency > c.frequency)) {
      c = {score, target, frequency};
    }
  };
  for (const auto& [w, n] : word_count) {
    const std::string target = HashingTextEncoder::Stem(w);
    bool found = false;
    for (int pos : {VERB, NOUN, ADJ, ADV}) {
      for (const std::string& lemma : BaseForms(w, pos)) {
        std::vector<char> buffer(lemma.begin(), lemma.end());
        buffer.push_back('\0');
        IndexPtr index = index_lookup(buffer.data(), pos);
        if (index == nullptr) continue;
        found = true;
        for (int rank = 0; rank < index->off_cnt; ++rank) {
          SynsetPtr synset =
              read_synset(pos, static_cast<long>(index->offset[rank]), buffer.data());
          if (synset == nullptr) continue;
          const long offset = static_cast<long>(index->offset[rank]);
          for (int k = 0; k < synset->wcount; ++k) {
            offer(synset->words[k], pos, offset, 1.0, rank, target);
          }
          for (int p = 0; p < synset->ptrcount; ++p) {
            if (synset->ptrtyp[p] != HYPOPTR || synset->ppos[p] != pos) continue;
            SynsetPtr hyponym = read_synset(pos, synset->ptroff[p], nullptr);
            if (hyponym == nullptr) continue;
            for (int k = 0; k < hyponym->wcount; ++k) {
              offer(hyponym->words[k], pos, synset->ptroff[p], 0.5, rank, target);
            }
            free_synset(hyponym);
          }
          free_synset(synset);
        }
        free_index(index);
      }
    }
    lexicon.found_in_wordnet += found ? 1 : 0;
  }
  for (const auto& [key, c] : candidates) {
    lexicon.synonyms[key] = c.target;
    for (const auto& [ending, form] : best_form.at(c.target)) {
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
