// Captions of generated motion, in the style of HumanML3D: lowercase English sentences, a
// subject and a verb phrase with the parameters in words ("a person walks forward slowly",
// "someone turns to the left ninety degrees", "a man jumps forward twice", "the person waves with
// the right hand"). Every family has several templates and synonyms.
//
// Two disjoint pools: kTraining phrasings are what the data set's caption files use; kHeldOut
// phrasings (other verbs, subjects and constructions, listed by HeldOutPhrases) never appear in
// a training caption, so a model can be evaluated on how it generalises to unseen wording.
//
// A segment with an arm action layered over it is captioned with the base motion's verb phrase
// and the layer's. Training forms: "<base> while <gerund>" (every layer has its plain gerund:
// "waving the right hand", "raising both arms", "punching with the left hand", "clapping the
// hands", "reaching forward with the right hand", ...), "<base> while <gerund with detail>"
// ("raising both arms above the head"), "<base> and <verb>" ("walks forward and waves the right
// hand"), "<verb> while <base as a gerund>" ("waves the right hand while walking forward") and,
// for raised arms, "<base> with both arms raised". Held-out forms: "<base>, <gerund>" and "<base>
// whilst <gerund>" in held-out words ("strolls forward, greeting with the right hand").
//
// All functions are pure given the Rng state; thread-compatible.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "model/dataset/families.h"
#include "model/dataset/portable_random.h"

namespace kinema::model {

enum class CaptionPool { kTraining, kHeldOut };

// How a share of the captions is worded; each caption draws its own wording, and nothing is
// drawn for a share of 0.
struct CaptionOptions {
  // Counts and angles as digits: "jumps 3 times", "turns to the left 90 degrees", "spins 360
  // degrees" (a spin to the nearest half turn), "turns 180 degrees", "does 3 squats".
  double digits_share = 0.0;
  // Straight walks, jogs and runs forward or backward whose distance was measured state it:
  // "walks forward three metres", "walks 2 meters backward", "runs 12 metres" (whole metres,
  // half metres below 3 m, within 15 % of the measure, else not stated), and walks their steps:
  // "takes four steps forward". In words, or in digits when the caption writes digits (and
  // beyond twelve metres).
  double distance_share = 0.0;
};

// A segment as its captions describe it: its parameters, and what was measured on its motion.
struct CaptionedSegment {
  MotionParams params;
  std::optional<MotionParams> layer = std::nullopt;  // an arm action played over it
  double distance = -1.0;  // m the root travels over it (SegmentRootDistance); < 0: unknown
  int steps = -1;          // its foot landings (SegmentFootLandings); < 0: unknown
};

// "<subject> <verb phrase>", e.g. "a person walks forward slowly". No final period.
std::string CaptionSegment(const CaptionedSegment& segment, Rng& rng, CaptionPool pool,
                           const CaptionOptions& options = {});
std::string CaptionSegment(const MotionParams& params, Rng& rng, CaptionPool pool);

// The verb phrase alone, e.g. "walks forward slowly".
std::string DescribeSegment(const CaptionedSegment& segment, Rng& rng, CaptionPool pool,
                            const CaptionOptions& options = {});
std::string DescribeSegment(const MotionParams& params, Rng& rng, CaptionPool pool);

// The segments of a clip in one sentence. Two: "a person walks forward, then jumps" (also " and
// then ", ", and then "). Three: "a person A, then B, then C", "A, B and then C", "A and then B,
// then C"; held out: "A, after which the figure B, and afterwards C", "A and afterwards B, after
// which the figure C". Throws std::invalid_argument unless there are 2 or 3 segments.
std::string CaptionSequence(const std::vector<CaptionedSegment>& segments, Rng& rng,
                            CaptionPool pool, const CaptionOptions& options = {});
std::string CaptionSequence(const MotionParams& first, const MotionParams& second, Rng& rng,
                            CaptionPool pool);

// `count` distinct captions of one segment where the templates allow (fewer otherwise).
std::vector<std::string> DistinctCaptions(const CaptionedSegment& segment, Rng& rng,
                                          CaptionPool pool, int count,
                                          const CaptionOptions& options = {});
std::vector<std::string> DistinctCaptions(const MotionParams& params, Rng& rng, CaptionPool pool,
                                          int count);

// Words and phrases used only by the held-out pool.
std::vector<std::string> HeldOutPhrases();

// Number of distinct verb-phrase templates the pool has for parameters of this kind (and
// direction/side): the test that every family is captioned several ways reads it.
int CaptionTemplateCount(const MotionParams& params, CaptionPool pool);

// HumanML3D's token field: each word as "word/TAG" with a coarse part-of-speech tag from a
// fixed lexicon (verbs lemmatised: "walks" -> "walk/VERB"; numbers in digits "/NUM"; unknown
// words are "/OTHER").
std::string CaptionTokens(const std::string& caption);

}  // namespace kinema::model
