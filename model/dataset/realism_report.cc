#include "model/dataset/realism_report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "model/dataset/body_plan.h"
#include "model/dataset/curves.h"
#include "model/motion/motion_codec.h"

namespace kinema::model {
namespace {

using synthesis::kPi;

std::string Fmt(const char* format, double a, double b = 0.0, double c = 0.0) {
  char buffer[128];
  std::snprintf(buffer, sizeof(buffer), format, a, b, c);
  return buffer;
}

std::string Cell(const Distribution& d, double scale, const char* unit, int decimals) {
  if (d.n == 0) return "-";
  char format[64];
  std::snprintf(format, sizeof(format), "%%.%df ± %%.%df (%%.%df–%%.%df)%s", decimals, decimals,
                decimals, decimals, unit);
  char buffer[128];
  std::snprintf(buffer, sizeof(buffer), format, d.mean * scale, d.sd * scale, d.min * scale,
                d.max * scale);
  return buffer;
}

// Stature of a skeleton: head joint height standing plus 0.1 m to the top of the head.
double Stature(const Skeleton& skeleton) {
  const synthesis::BodyGeometry geometry(skeleton);
  const auto& o = skeleton.offsets;
  return geometry.standing_height + (o[3] + o[6] + o[9] + o[12] + o[15]).y() + 0.1;
}

}  // namespace

Distribution Summarize(std::vector<double> values) {
  Distribution d;
  d.n = static_cast<int>(values.size());
  if (values.empty()) return d;
  std::sort(values.begin(), values.end());
  double sum = 0.0;
  for (double v : values) sum += v;
  d.mean = sum / d.n;
  double var = 0.0;
  for (double v : values) var += (v - d.mean) * (v - d.mean);
  d.sd = d.n > 1 ? std::sqrt(var / (d.n - 1)) : 0.0;
  d.min = values.front();
  d.max = values.back();
  d.median = values[values.size() / 2];
  return d;
}

void AddJumps(const std::vector<SmplPose>& poses, double fps, JumpStatistics* stats) {
  const JumpAnalysis analysis = AnalyzeJumps(poses, fps);
  ++stats->clips;
  stats->standing_heights.push_back(analysis.standing_pelvis_height);
  stats->events.insert(stats->events.end(), analysis.jumps.begin(), analysis.jumps.end());
  std::vector<double> flight, rise, clearance, crouch, hop, knee;
  stats->in_place = stats->forward = stats->backward = stats->left = stats->right = 0;
  for (const JumpEvent& e : stats->events) {
    flight.push_back(e.flight_time);
    rise.push_back(e.pelvis_rise);
    clearance.push_back(e.foot_clearance);
    crouch.push_back(e.crouch_depth);
    hop.push_back(e.hop_length);
    knee.push_back(e.landing_knee_flexion * 180.0 / kPi);
    if (e.hop_length < 0.1) {
      ++stats->in_place;
    } else if (std::abs(e.hop_direction) <= 0.25 * kPi) {
      ++stats->forward;
    } else if (std::abs(e.hop_direction) >= 0.75 * kPi) {
      ++stats->backward;
    } else if (e.hop_direction > 0.0) {
      ++stats->left;
    } else {
      ++stats->right;
    }
  }
  stats->flight_time = Summarize(flight);
  stats->pelvis_rise = Summarize(rise);
  stats->foot_clearance = Summarize(clearance);
  stats->crouch_depth = Summarize(crouch);
  stats->hop_length = Summarize(hop);
  stats->landing_knee = Summarize(knee);
  stats->standing_height = Summarize(stats->standing_heights);
}

RealismReport BuildRealismReport(const RealismConfig& config) {
  RealismReport report;
  report.real_clip_path = config.real_clip;
  if (!config.real_clip.empty()) {
    const std::vector<SmplPose> poses = DecodeSequence(ReadFeatures(config.real_clip));
    AddJumps(poses, config.real_fps, &report.real);
  }
  // Generated jumps: the four jump families, clips drawn as the data set draws them.
  ClipSamplerConfig jumps;
  jumps.families = {"jump_in_place", "jump_forward", "jump_backward", "jump_sideways"};
  jumps.two_segment_fraction = 0.0;
  for (int i = 0; i < config.jump_clips; ++i) {
    Rng rng = Rng::ForStream(config.seed, static_cast<uint64_t>(i));
    const SynthesizedClip clip = SynthesizeClip(SampleClipSpec(rng, jumps));
    AddJumps(clip.poses, clip.fps, &report.generated);
    report.generated_seconds += clip.poses.size() / clip.fps;
  }
  // Steady walking by pace: walk_forward parameters, started mid-stride, no stop.
  const std::vector<MotionFamily> families = MotionFamilies();
  const MotionFamily* walk = FindMotionFamily(families, "walk_forward");
  struct Pace {
    const char* label;
    double lo, hi;
  };
  const Pace paces[] = {{"slow", 0.0, 1.0}, {"normal", 1.0, 1.55}, {"fast", 1.55, 9.0}};
  std::vector<std::vector<double>> speed(3), cadence(3), stride(3), per_leg(3), per_height(3),
      oscillation(3), duty(3);
  std::vector<int> clips(3, 0);
  for (int i = 0; i < 3 * config.gait_clips && walk != nullptr; ++i) {
    Rng rng = Rng::ForStream(config.seed + 1, static_cast<uint64_t>(i));
    ClipSpec spec;
    spec.style = SampleBodyStyle(rng);
    MotionParams params = walk->sample(rng, {5.0, 6.0, false, true});
    auto& loco = std::get<LocomotionParams>(params);
    loco.start_moving = true;
    loco.stop_at_end = false;
    spec.segments.push_back({"walk_forward", params});
    const SynthesizedClip clip = SynthesizeClip(spec);
    const GaitStats g = MeasureGait(clip.poses, clip.contacts, clip.fps);
    if (g.strides == 0) continue;
    int k = 0;
    while (k < 2 && loco.speed >= paces[k].hi) ++k;
    const synthesis::BodyGeometry geometry(clip.skeleton);
    ++clips[static_cast<size_t>(k)];
    speed[k].push_back(g.speed);
    cadence[k].push_back(g.cadence);
    stride[k].push_back(g.stride_length);
    per_leg[k].push_back(g.stride_length / geometry.leg_length);
    per_height[k].push_back(0.5 * g.stride_length / Stature(clip.skeleton));
    oscillation[k].push_back(g.pelvis_oscillation);
    duty[k].push_back(g.duty_factor);
  }
  for (int k = 0; k < 3; ++k) {
    GaitStatistics s;
    s.label = paces[k].label;
    s.clips = clips[static_cast<size_t>(k)];
    s.speed = Summarize(speed[k]);
    s.cadence = Summarize(cadence[k]);
    s.stride_length = Summarize(stride[k]);
    s.stride_per_leg = Summarize(per_leg[k]);
    s.step_per_height = Summarize(per_height[k]);
    s.pelvis_oscillation = Summarize(oscillation[k]);
    s.duty_factor = Summarize(duty[k]);
    report.gait.push_back(s);
  }
  return report;
}

std::string FormatRealismReport(const RealismReport& r) {
  std::ostringstream out;
  out << "### Jumps: the real clip vs the generator's jump families\n\n";
  out << "Measured identically from joint positions (model/dataset/motion_quality.h AnalyzeJumps): "
         "a jump "
         "is both feet more than 3 cm above their contact level for >= 2 frames at 30 fps. Mean ± "
         "sd (min–max).\n\n";
  out << "| quantity | real clip (" << r.real.clips << " clip, " << r.real.flight_time.n
      << " jumps) | generated (" << r.generated.clips << " clips, " << r.generated.flight_time.n
      << " jumps) |\n|---|---|---|\n";
  const auto row = [&](const char* name, const Distribution& a, const Distribution& b, double scale,
                       const char* unit, int decimals) {
    out << "| " << name << " | " << Cell(a, scale, unit, decimals) << " | "
        << Cell(b, scale, unit, decimals) << " |\n";
  };
  row("standing pelvis height", r.real.standing_height, r.generated.standing_height, 1.0, " m", 3);
  row("flight time", r.real.flight_time, r.generated.flight_time, 1.0, " s", 3);
  row("pelvis rise above standing at apex", r.real.pelvis_rise, r.generated.pelvis_rise, 1.0, " m",
      3);
  row("foot clearance (lower foot)", r.real.foot_clearance, r.generated.foot_clearance, 1.0, " m",
      3);
  row("crouch depth before take-off", r.real.crouch_depth, r.generated.crouch_depth, 1.0, " m", 3);
  const auto relative = [](const Distribution& d, const Distribution& standing) {
    Distribution out = d;
    const double h = standing.mean > 0.0 ? standing.mean : 1.0;
    out.mean /= h;
    out.sd /= h;
    out.min /= h;
    out.max /= h;
    out.median /= h;
    return out;
  };
  row("pelvis rise / standing pelvis height", relative(r.real.pelvis_rise, r.real.standing_height),
      relative(r.generated.pelvis_rise, r.generated.standing_height), 1.0, "", 3);
  row("foot clearance / standing pelvis height",
      relative(r.real.foot_clearance, r.real.standing_height),
      relative(r.generated.foot_clearance, r.generated.standing_height), 1.0, "", 3);
  row("crouch depth / standing pelvis height",
      relative(r.real.crouch_depth, r.real.standing_height),
      relative(r.generated.crouch_depth, r.generated.standing_height), 1.0, "", 3);
  row("hop length (feet)", r.real.hop_length, r.generated.hop_length, 1.0, " m", 2);
  row("landing knee flexion (max, 0.5 s)", r.real.landing_knee, r.generated.landing_knee, 1.0, "°",
      0);
  const auto directions = [](const JumpStatistics& s) {
    return std::to_string(s.in_place) + " in place / " + std::to_string(s.forward) + " fwd / " +
           std::to_string(s.backward) + " back / " + std::to_string(s.left) + " left / " +
           std::to_string(s.right) + " right";
  };
  out << "| hop direction (rel. facing) | " << directions(r.real) << " | "
      << directions(r.generated) << " |\n\n";

  out << "### Walking: generated steady gait vs published values\n\n";
  out << "| pace | clips | speed (m/s) | cadence (steps/min) | stride (m) | stride / leg length "
         "| step / stature | pelvis vertical oscillation (m) | duty factor |\n"
         "|---|---|---|---|---|---|---|---|---|\n";
  for (const GaitStatistics& g : r.gait) {
    out << "| " << g.label << " | " << g.clips << " | " << Cell(g.speed, 1.0, "", 2) << " | "
        << Cell(g.cadence, 1.0, "", 0) << " | " << Cell(g.stride_length, 1.0, "", 2) << " | "
        << Cell(g.stride_per_leg, 1.0, "", 2) << " | " << Cell(g.step_per_height, 1.0, "", 2)
        << " | " << Cell(g.pelvis_oscillation, 1.0, "", 3) << " | "
        << Cell(g.duty_factor, 1.0, "", 2) << " |\n";
  }
  out << "\nPublished (healthy adults, self-selected speed unless noted):\n"
         "- speed: comfortable 1.27–1.46 m/s, maximum 1.75–2.53 m/s by age and sex "
         "(Bohannon 1997, Age and Ageing 26:15–19);\n"
         "- cadence 117 steps/min, step 0.79 m / stride 1.58 m at 1.54 m/s (men; Murray, Drought & "
         "Kory 1964), step 0.66 m / stride 1.32 m at 1.31 m/s (women; Murray, Kory & Sepic 1970): "
         "step / cadence (the walk ratio) 0.0056–0.0068 m per step/min, and the ratio stays "
         "nearly constant over a wide range of speeds (Murakami & Otaka 2017, J Phys Ther Sci "
         "29:722);\n"
         "- vertical excursion of the trunk about 46 mm over a stride at free speed (Perry 1992, "
         "as "
         "cited by Whittle 1997, Hum Mov Sci 16:347); the pelvis moves slightly more than the "
         "body's centre of mass (Whittle 1997);\n"
         "- stance ~60 % and swing ~40 % of the gait cycle, double support ~10 % twice (Perry & "
         "Burnfield, Gait Analysis).\n";
  out << "\nGenerated motion measured: " << Fmt("%.0f", r.generated_seconds) << " s of jumps.\n";
  return out.str();
}

}  // namespace kinema::model
