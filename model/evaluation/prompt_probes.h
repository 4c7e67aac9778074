// The probes of the held-out prompts (model/evaluation/prompt_set.h): whether a motion did what a
// prompt's label says, its family and what it states (an angle within 30 degrees, a count within
// one, a distance within 40 %), and, for motions done in place, that the body stayed there. Pure
// functions of decoded poses (30 fps, Y up, +X the body's left at frame 0), tested on the
// procedural data set's own clips.
#pragma once

#include <vector>

#include "model/evaluation/motion_measures.h"
#include "model/evaluation/probes.h"
#include "model/evaluation/prompt_set.h"
#include "model/motion/smpl_body.h"

namespace kinema::model {

// How a part is judged: alone, or as one half of a simultaneous composition, where the lower
// body's part ignores the arms (an idle body may wave) and the upper body's ignores where the
// body goes (a wave while walking).
enum class PartRole { kAlone, kLowerBody, kUpperBody };

// Whether the motion did what `part` asks for (one of PromptFamilies()). An empty motion fails.
ProbeResult ProbePromptPart(const PromptPart& part, const std::vector<SmplPose>& poses, double fps,
                            PartRole role = PartRole::kAlone);

// Whether the motion did what the prompt asks for: a single family by its part's probe; a
// sequence when the motion splits, on a 0.5 s grid into stretches of at least 1 s, so that each
// part passes on its own stretch, in order; a simultaneous composition when both parts pass on
// one window of at least 2 s (the lower body's part as kLowerBody, the upper's as kUpperBody).
// The detail says where the parts were found.
ProbeResult ProbePrompt(const HeldOutPrompt& prompt, const std::vector<SmplPose>& poses,
                        double fps);

// The success rule of a family in words, for reports.
std::string PromptProbeRule(const std::string& family);

}  // namespace kinema::model
