// A read prompt part (model/reading/prompt_reader.h) written as the default model's training
// captions say it (model/dataset/captions.h): "a person turns to the left ninety degrees",
// "a person jumps forward three times", "a person walks forward while waving the right hand".
//
// What the training grammar cannot say is written the nearest way it can: angles to the nearest
// 45 degrees (turns) or half turn (spins), counts within the data set's ranges, an unstated turn
// as ninety degrees and an unstated side or hand as the right one. Distances and step counts of
// walks are not in the grammar and are left out.
#pragma once

#include <string>

#include "model/reading/prompt_reader.h"

namespace kinema::model {

// What the model's captions can say beyond the base grammar.
struct CanonicalCaptionOptions {
  // Straight walks, jogs and runs state their distance ("walks forward three metres") and walks
  // their steps ("takes four steps forward"): a model trained with distance captions.
  bool distances = false;
};

// The training grammar's words for amounts, which the data set's captions (model/dataset/
// captions.h) write with these too: "zero" ... "twenty" (clamped), and "forty-five degrees",
// "ninety degrees", "a hundred and thirty-five degrees", "a hundred and eighty degrees" (other
// angles "N degrees").
std::string CaptionNumber(int n);
std::string CaptionAngle(int degrees);

std::string CanonicalCaption(const ReadPart& part, const CanonicalCaptionOptions& options = {});

}  // namespace kinema::model
