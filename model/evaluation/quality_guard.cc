// The quality guard of the sampling presets (model/evaluation/quality_guard.h).
#include "model/evaluation/quality_guard.h"

#include <Eigen/Dense>
#include <chrono>
#include <cmath>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>

#include "model/evaluation/parts.h"
#include "model/sampling/sampling_presets.h"
#include "model/text/text_encoder.h"
#include "model/torch/motionstreamer.h"

namespace kinema::model {
namespace {

using namespace evaluation_parts;  // NOLINT: the evaluation's own parts
constexpr double kFps = 30.0;
constexpr uint64_t kOtherSeeds = 7777777;  // offset of the second exact set's seeds
constexpr int kMinClipFrames = 8;          // shorter generations have no meaningful features

// Joints whose motion the features describe: head, wrists, ankles (SMPL indices).
constexpr int kTrackedJoints[] = {15, 20, 21, 7, 8};

double Mean(const std::vector<double>& v) {
  double sum = 0.0;
  for (double x : v) sum += x;
  return v.empty() ? 0.0 : sum / v.size();
}
double Std(const std::vector<double>& v) {
  const double m = Mean(v);
  double sum = 0.0;
  for (double x : v) sum += (x - m) * (x - m);
  return v.size() < 2 ? 0.0 : std::sqrt(sum / (v.size() - 1));
}

// Per-clip kinematic features (see the header), 22 values.
std::vector<double> ClipFeatures(const std::vector<SmplPose>& poses) {
  const size_t n = poses.size();
  std::vector<double> speed, height, turn;
  const std::vector<double> yaw = UnwrappedYaw(poses);
  for (size_t t = 0; t < n; ++t) {
    height.push_back(poses[t].root_position.y());
    if (t + 1 < n) {
      Eigen::Vector3d step = poses[t + 1].root_position - poses[t].root_position;
      step.y() = 0.0;
      speed.push_back(step.norm() * kFps);
      turn.push_back(std::abs(yaw[t + 1] - yaw[t]) * kFps);
    }
  }
  const double seconds = n / kFps;
  std::vector<double> f = {Mean(speed), Std(speed), Mean(height),
                           Std(height), Mean(turn), (yaw.back() - yaw.front()) / seconds};
  for (int joint : kTrackedJoints) {
    std::vector<double> local_speed, joint_height;
    Eigen::Vector3d previous = Eigen::Vector3d::Zero();
    for (size_t t = 0; t < n; ++t) {
      // In the pelvis frame: the limb's own motion, whatever the body's path and heading.
      const Eigen::Vector3d local = poses[t].root_orientation.transpose() *
                                    (poses[t].positions[joint] - poses[t].root_position);
      if (t > 0) local_speed.push_back((local - previous).norm() * kFps);
      previous = local;
      joint_height.push_back(poses[t].positions[joint].y());
    }
    f.push_back(Mean(local_speed));
    f.push_back(Mean(joint_height));
    f.push_back(Std(joint_height));
  }
  f.push_back(seconds);
  return f;
}

struct Job {
  size_t family;
  std::string caption;
  uint64_t seed;
};

struct Trial {
  bool success = false;
  std::optional<std::vector<double>> features;  // none for a too-short generation
  std::vector<float> latents;                   // [latents * latent_dim]
};

std::vector<Job> Jobs(const QualityGuardOptions& options) {
  std::vector<Job> jobs;
  const std::vector<ProbedFamily> probed = ProbedFamilies();
  for (size_t f = 0; f < probed.size(); ++f) {
    for (const auto& [caption, tier] :
         HeldOutCaptions(probed[f], options.captions_per_family, options.seed + f)) {
      for (int s = 0; s < options.seeds_per_caption; ++s) {
        jobs.push_back({f, caption, options.seed * 1000003 + jobs.size()});
      }
    }
  }
  return jobs;
}

std::vector<Trial> RunTrials(const MotionStreamer& model, const std::vector<Job>& jobs,
                             uint64_t seed_offset, const QualityGuardOptions& options,
                             const std::string& what, const QualityGuardProgress& progress) {
  const std::vector<ProbedFamily> probed = ProbedFamilies();
  const int64_t frame_dim = model.config().tae.frame_dim;
  std::vector<Trial> trials(jobs.size());
  RunParallel(static_cast<int64_t>(jobs.size()), options.threads, what, progress, [&](int64_t i) {
    const Job& job = jobs[i];
    const Generation g =
        Generate(model, {job.caption}, job.seed + seed_offset, options.max_latents);
    const std::vector<SmplPose> poses = Poses(g.frames, frame_dim);
    Trial& trial = trials[i];
    trial.success = probed[job.family].probe(poses, kFps).success;
    if (static_cast<int>(poses.size()) >= kMinClipFrames) {
      trial.features = ClipFeatures(poses);
    }
    trial.latents = g.latents_values;
  });
  return trials;
}

double SuccessRate(const std::vector<Trial>& trials) {
  int successes = 0;
  for (const Trial& t : trials) successes += t.success ? 1 : 0;
  return trials.empty() ? 0.0 : static_cast<double>(successes) / trials.size();
}

// The deviation probes: (job, context length) pairs over the exact set's generations.
struct Probe {
  size_t job;
  int context;  // latents of the exact generation used as context
  uint64_t seed;
};

std::vector<Probe> Probes(const std::vector<Job>& jobs, const std::vector<Trial>& exact,
                          int latent_dim, const QualityGuardOptions& options) {
  std::vector<Probe> probes;
  const int pairs = std::min<int>(options.deviation_prompts, static_cast<int>(jobs.size()));
  for (int p = 0; p < pairs; ++p) {
    const size_t job = static_cast<size_t>(p) * jobs.size() / pairs;  // spread over families
    const int available = static_cast<int>(exact[job].latents.size()) / latent_dim;
    for (int k = 0; k < options.deviation_positions; ++k) {
      const int context = options.deviation_positions == 1
                              ? 0
                              : k * std::max(0, std::min(available, options.max_latents) - 1) /
                                    (options.deviation_positions - 1);
      probes.push_back({job, context, jobs[job].seed * 31 + static_cast<uint64_t>(k)});
    }
  }
  return probes;
}

// The next latent after each probe's context, sampled with the probe's seed (+ offset).
std::vector<std::vector<float>> NextLatents(
    const MotionStreamer& model, const std::vector<Job>& jobs, const std::vector<Trial>& exact,
    const std::vector<Probe>& probes, uint64_t offset, const QualityGuardOptions& options,
    const std::string& what, const QualityGuardProgress& progress) {
  const int latent_dim = model.config().tae.latent_dim;
  std::vector<std::vector<float>> out(probes.size());
  RunParallel(static_cast<int64_t>(probes.size()), options.threads, what, progress, [&](int64_t i) {
    const Probe& probe = probes[i];
    StreamOptions stream_options = model.DefaultStreamOptions();
    stream_options.end_threshold = 0.0f;  // the next latent, whatever it is
    stream_options.seed = probe.seed + offset;
    std::unique_ptr<MotionStream> stream = model.NewStream(stream_options);
    const std::vector<float>& latents = exact[probe.job].latents;
    stream->Start(
        jobs[probe.job].caption,
        std::vector<float>(latents.begin(), latents.begin() + probe.context * latent_dim));
    MotionChunk chunk;
    if (stream->Next(&chunk) != StreamStatus::kLatent) {
      throw std::runtime_error("deviation probe: " + stream->error());
    }
    out[i] = chunk.latent;
  });
  return out;
}

double MeanDistance(const std::vector<std::vector<float>>& a,
                    const std::vector<std::vector<float>>& b) {
  double sum = 0.0;
  for (size_t i = 0; i < a.size(); ++i) {
    double squares = 0.0;
    for (size_t j = 0; j < a[i].size(); ++j) squares += std::pow(a[i][j] - b[i][j], 2);
    sum += std::sqrt(squares);
  }
  return a.empty() ? 0.0 : sum / a.size();
}

// The feature rows of `trials`, each dimension standardised by `reference`'s spread.
std::vector<std::vector<double>> Standardised(const std::vector<Trial>& trials,
                                              const std::vector<Trial>& reference) {
  std::vector<std::vector<double>> ref_rows;
  for (const Trial& t : reference) {
    if (t.features) ref_rows.push_back(*t.features);
  }
  if (ref_rows.empty()) throw std::runtime_error("quality guard: no exact generation has frames");
  const size_t dims = ref_rows.front().size();
  std::vector<double> scale(dims, 1.0);
  for (size_t d = 0; d < dims; ++d) {
    std::vector<double> column;
    for (const auto& row : ref_rows) column.push_back(row[d]);
    const double s = Std(column);
    if (s > 1e-12) scale[d] = s;
  }
  std::vector<std::vector<double>> rows;
  for (const Trial& t : trials) {
    if (!t.features) continue;
    std::vector<double> row = *t.features;
    for (size_t d = 0; d < dims; ++d) row[d] /= scale[d];
    rows.push_back(std::move(row));
  }
  return rows;
}

void CheckOptions(const QualityGuardOptions& options) {
  if (options.captions_per_family < 1 || options.seeds_per_caption < 1 || options.max_latents < 2 ||
      options.deviation_prompts < 1 || options.deviation_positions < 1 ||
      options.speed_latents < 1 || options.threads < 1 || options.speed_threads < 1) {
    throw std::invalid_argument(
        "quality guard: captions, seeds, deviation prompts and positions, speed latents and "
        "threads must be >= 1, max_latents >= 2");
  }
}

// The presets options.presets names (std::invalid_argument for an unknown one); none named:
// every preset but "exact".
std::vector<const SamplingPreset*> SelectedPresets(const QualityGuardOptions& options) {
  std::vector<const SamplingPreset*> presets;
  if (options.presets.empty()) {
    for (const SamplingPreset& p : SamplingPresets()) {
      if (p.name != "exact") presets.push_back(&p);
    }
  } else {
    for (const std::string& name : options.presets) presets.push_back(&FindSamplingPreset(name));
  }
  return presets;
}

std::unique_ptr<MotionStreamer> LoadPreset(const ModelBundle& bundle, const SamplingPreset& preset,
                                           const std::shared_ptr<const TextEncoder>& encoder,
                                           const QualityGuardOptions& options) {
  return MotionStreamer::Load(WithPreset(bundle.config, preset), bundle.files, encoder,
                              {options.threads});
}

// What the presets are measured against, from the exact mode: two sets of generations (the
// presets' seeds and other seeds), the deviation probes with the next latents of each seed set.
struct ExactReference {
  std::vector<Trial> trials, other_seeds;
  std::vector<Probe> probes;
  std::vector<std::vector<float>> next, next_other_seeds;
};

// Generates the exact reference and fills the report's exact row.
ExactReference MeasureExact(const ModelBundle& bundle,
                            const std::shared_ptr<const TextEncoder>& encoder,
                            const std::vector<Job>& jobs, const QualityGuardOptions& options,
                            const QualityGuardProgress& progress, QualityGuardReport* report) {
  ExactReference exact;
  {
    const std::unique_ptr<MotionStreamer> model =
        LoadPreset(bundle, FindSamplingPreset("exact"), encoder, options);
    exact.trials = RunTrials(*model, jobs, 0, options, "exact", progress);
    exact.other_seeds =
        RunTrials(*model, jobs, kOtherSeeds, options, "exact, other seeds", progress);
    exact.probes = Probes(jobs, exact.trials, model->config().tae.latent_dim, options);
    exact.next = NextLatents(*model, jobs, exact.trials, exact.probes, 0, options,
                             "exact next latents", progress);
    exact.next_other_seeds = NextLatents(*model, jobs, exact.trials, exact.probes, kOtherSeeds,
                                         options, "exact next latents, other seeds", progress);
    const SpeedResult speed = MeasureSpeed(*model, options.speed_threads, options.speed_latents);
    report->exact_ms_per_latent = speed.ms_per_latent_p50;
    report->exact_realtime_factor = speed.realtime_factor;
  }
  report->exact_success_rate = SuccessRate(exact.trials);
  report->exact_frechet_floor = FrechetDistance(Standardised(exact.other_seeds, exact.trials),
                                                Standardised(exact.trials, exact.trials));
  report->exact_spread = MeanDistance(exact.next_other_seeds, exact.next);
  Say(progress, "exact: success " + std::to_string(report->exact_success_rate) + ", FD floor " +
                    std::to_string(report->exact_frechet_floor));
  return exact;
}

// Whether `q` lies within `bounds` of the exact row of `report`, and why not, in words.
void JudgePreset(const QualityBounds& bounds, const QualityGuardReport& report, PresetQuality* q) {
  const bool success_ok = q->success_rate >= report.exact_success_rate - bounds.max_success_drop;
  const bool frechet_ok =
      q->frechet_distance <= bounds.max_frechet_ratio * report.exact_frechet_floor;
  const bool deviation_ok = q->deviation_ratio <= bounds.max_deviation_ratio;
  q->passes = success_ok && frechet_ok && deviation_ok;
  std::string why;
  if (!success_ok) why += "prompt following drops more than the bound; ";
  if (!frechet_ok) why += "its motions are further from exact's than the bound; ";
  if (!deviation_ok) why += "its latents deviate more than an independent sample; ";
  q->verdict = q->passes ? "within every bound" : why.substr(0, why.size() - 2);
}

// Measures `preset` on the jobs against the exact reference and judges it.
PresetQuality MeasurePreset(const ModelBundle& bundle, const SamplingPreset& preset,
                            const std::shared_ptr<const TextEncoder>& encoder,
                            const std::vector<Job>& jobs, const ExactReference& exact,
                            const QualityGuardOptions& options,
                            const QualityGuardProgress& progress,
                            const QualityGuardReport& report) {
  const std::unique_ptr<MotionStreamer> model = LoadPreset(bundle, preset, encoder, options);
  PresetQuality q;
  q.preset = preset.name;
  q.description = preset.description;
  const std::vector<Trial> trials = RunTrials(*model, jobs, 0, options, preset.name, progress);
  q.success_rate = SuccessRate(trials);
  // Against the exact set of the other seeds, as the floor is: the preset's shared x_T with
  // the first exact set must not make it look closer than it is.
  q.frechet_distance = FrechetDistance(Standardised(trials, exact.trials),
                                       Standardised(exact.other_seeds, exact.trials));
  const std::vector<std::vector<float>> next =
      NextLatents(*model, jobs, exact.trials, exact.probes, 0, options,
                  preset.name + " next latents", progress);
  q.deviation = MeanDistance(next, exact.next);
  q.deviation_ratio = report.exact_spread > 0 ? q.deviation / report.exact_spread : 0.0;
  const SpeedResult speed = MeasureSpeed(*model, options.speed_threads, options.speed_latents);
  q.ms_per_latent = speed.ms_per_latent_p50;
  q.realtime_factor = speed.realtime_factor;
  JudgePreset(options.bounds, report, &q);
  Say(progress, preset.name + ": success " + std::to_string(q.success_rate) + ", FD " +
                    std::to_string(q.frechet_distance) + ", deviation ratio " +
                    std::to_string(q.deviation_ratio) + ", " + std::to_string(q.ms_per_latent) +
                    " ms/latent: " + q.verdict);
  return q;
}

}  // namespace

double FrechetDistance(const std::vector<std::vector<double>>& a,
                       const std::vector<std::vector<double>>& b) {
  if (a.size() < 2 || b.size() < 2 || a.front().size() != b.front().size()) {
    throw std::invalid_argument("Frechet distance: needs >= 2 rows of equal width in each set");
  }
  const auto fit = [](const std::vector<std::vector<double>>& rows, Eigen::VectorXd* mean,
                      Eigen::MatrixXd* covariance) {
    const Eigen::Index n = static_cast<Eigen::Index>(rows.size());
    const Eigen::Index d = static_cast<Eigen::Index>(rows.front().size());
    Eigen::MatrixXd x(n, d);
    for (Eigen::Index i = 0; i < n; ++i) {
      if (static_cast<Eigen::Index>(rows[i].size()) != d) {
        throw std::invalid_argument("Frechet distance: rows of different widths");
      }
      for (Eigen::Index j = 0; j < d; ++j) x(i, j) = rows[i][j];
    }
    *mean = x.colwise().mean().transpose();
    const Eigen::MatrixXd centred = x.rowwise() - mean->transpose();
    *covariance = centred.transpose() * centred / static_cast<double>(n - 1);
  };
  Eigen::VectorXd mean_a, mean_b;
  Eigen::MatrixXd cov_a, cov_b;
  fit(a, &mean_a, &cov_a);
  fit(b, &mean_b, &cov_b);
  // tr((S_a S_b)^(1/2)) = tr((S_a^(1/2) S_b S_a^(1/2))^(1/2)), a symmetric matrix's root.
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig_a(cov_a);
  const Eigen::VectorXd roots = eig_a.eigenvalues().cwiseMax(0.0).cwiseSqrt();
  const Eigen::MatrixXd root_a =
      eig_a.eigenvectors() * roots.asDiagonal() * eig_a.eigenvectors().transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig_m(root_a * cov_b * root_a);
  const double cross = eig_m.eigenvalues().cwiseMax(0.0).cwiseSqrt().sum();
  return (mean_a - mean_b).squaredNorm() + cov_a.trace() + cov_b.trace() - 2.0 * cross;
}

QualityGuardReport RunQualityGuard(const ModelBundle& bundle, const std::string& model_path,
                                   const QualityGuardOptions& options,
                                   const QualityGuardProgress& progress) {
  CheckOptions(options);
  const std::vector<const SamplingPreset*> presets = SelectedPresets(options);
  const auto start = std::chrono::steady_clock::now();
  const std::shared_ptr<const TextEncoder> encoder = MakeTextEncoder(bundle.text_encoder);
  QualityGuardReport report;
  report.model = model_path;
  report.bounds = options.bounds;
  const std::vector<Job> jobs = Jobs(options);
  report.generations = static_cast<int>(jobs.size());
  Say(progress, std::to_string(jobs.size()) + " generations per preset");
  const ExactReference exact = MeasureExact(bundle, encoder, jobs, options, progress, &report);
  for (const SamplingPreset* preset : presets) {
    report.presets.push_back(
        MeasurePreset(bundle, *preset, encoder, jobs, exact, options, progress, report));
  }
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

std::string QualityGuardJson(const QualityGuardReport& r) {
  nlohmann::json out;
  out["model"] = r.model;
  out["generations_per_preset"] = r.generations;
  out["bounds"] = {{"max_success_drop", r.bounds.max_success_drop},
                   {"max_frechet_ratio", r.bounds.max_frechet_ratio},
                   {"max_deviation_ratio", r.bounds.max_deviation_ratio}};
  out["exact"] = {{"success_rate", r.exact_success_rate},
                  {"frechet_floor", r.exact_frechet_floor},
                  {"spread", r.exact_spread},
                  {"ms_per_latent", r.exact_ms_per_latent},
                  {"realtime_factor", r.exact_realtime_factor}};
  for (const PresetQuality& q : r.presets) {
    out["presets"].push_back({{"preset", q.preset},
                              {"description", q.description},
                              {"success_rate", q.success_rate},
                              {"frechet_distance", q.frechet_distance},
                              {"deviation", q.deviation},
                              {"deviation_ratio", q.deviation_ratio},
                              {"ms_per_latent", q.ms_per_latent},
                              {"realtime_factor", q.realtime_factor},
                              {"passes", q.passes},
                              {"verdict", q.verdict}});
  }
  out["seconds"] = r.seconds;
  return out.dump(2) + "\n";
}

std::string QualityGuardMarkdown(const QualityGuardReport& r) {
  std::string md = "# Quality guard of the sampling presets\n\n";
  md += "Model: `" + r.model + "`; " + std::to_string(r.generations) +
        " generations per preset (held-out captions of the six probed families).\n\n";
  md += "Bounds: prompt following at most " + Fixed(100 * r.bounds.max_success_drop, 0) +
        " points below exact; Frechet distance at most " + Fixed(r.bounds.max_frechet_ratio, 1) +
        "x the exact-vs-exact floor; per-latent deviation at most " +
        Fixed(r.bounds.max_deviation_ratio, 1) + "x the exact-vs-exact spread.\n\n";
  md +=
      "| preset | prompt following | Frechet distance | deviation (ratio) | ms/latent | "
      "real time | verdict |\n|---|---|---|---|---|---|---|\n";
  md += "| exact (published DDPM, 50 steps, float32) | " + Fixed(100 * r.exact_success_rate, 1) +
        " % | " + Fixed(r.exact_frechet_floor, 2) + " (floor: other seeds) | " +
        Fixed(r.exact_spread, 3) + " (1.00: other seeds) | " + Fixed(r.exact_ms_per_latent, 1) +
        " | " + Fixed(r.exact_realtime_factor, 1) + "x | reference |\n";
  for (const PresetQuality& q : r.presets) {
    md += "| " + q.preset + " (" + q.description + ") | " + Fixed(100 * q.success_rate, 1) +
          " % | " + Fixed(q.frechet_distance, 2) + " | " + Fixed(q.deviation, 3) + " (" +
          Fixed(q.deviation_ratio, 2) + ") | " + Fixed(q.ms_per_latent, 1) + " | " +
          Fixed(q.realtime_factor, 1) + "x | " + (q.passes ? "**passes**: " : "fails: ") +
          q.verdict + " |\n";
  }
  md += "\nWall time: " + Fixed(r.seconds, 0) + " s.\n";
  return md;
}

}  // namespace kinema::model
