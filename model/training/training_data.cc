#include "model/training/training_data.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "model/motion/features.h"
#include "model/motion/motion_codec.h"
#include "model/motion/npy.h"
#include "model/motion/resample.h"

namespace kinema::model {
namespace {

namespace fs = std::filesystem;

void RequireFolder(const std::string& dataset) {
  if (!fs::is_directory(dataset)) {
    throw std::runtime_error(dataset +
                             ": no such data set folder (make one with kinema_dataset generate)");
  }
}

std::vector<float> ReadStat(const std::string& path, int frame_dim) {
  if (!fs::exists(path)) throw std::runtime_error(path + ": missing (the data set is incomplete)");
  const NpyArray array = ReadNpy(path);
  if (array.element_count() != frame_dim) {
    throw std::runtime_error(path + ": " + std::to_string(array.element_count()) +
                             " values, expected " + std::to_string(frame_dim));
  }
  std::vector<float> values = array.ToFloats();
  for (float v : values) {
    if (!std::isfinite(v)) throw std::runtime_error(path + ": holds a non-finite value");
  }
  return values;
}

}  // namespace

std::vector<std::string> ReadSplit(const std::string& dataset, const std::string& split) {
  RequireFolder(dataset);
  const std::string path = (fs::path(dataset) / (split + ".txt")).string();
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open the split file");
  std::vector<std::string> ids;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
    if (line.empty()) continue;
    bool digits = true;
    for (char c : line) digits = digits && c >= '0' && c <= '9';
    if (!digits) {
      throw std::runtime_error(path + ":" + std::to_string(number) + ": '" + line +
                               "' is not a clip id (expected digits, e.g. 000042)");
    }
    const fs::path motion = fs::path(dataset) / "motions" / (line + ".npy");
    if (!fs::exists(motion)) {
      throw std::runtime_error(path + ":" + std::to_string(number) + ": clip " + line +
                               " has no motion file " + motion.string());
    }
    ids.push_back(line);
  }
  if (ids.empty()) throw std::runtime_error(path + ": the split lists no clips");
  return ids;
}

std::vector<ClipCaption> ReadCaptions(const std::string& dataset, const std::string& id) {
  const std::string path = (fs::path(dataset) / "texts" / (id + ".txt")).string();
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open the caption file");
  std::vector<ClipCaption> captions;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    if (line.empty()) continue;
    std::vector<std::string> fields;
    std::stringstream stream(line);
    for (std::string field; std::getline(stream, field, '#');) fields.push_back(field);
    ClipCaption caption;
    try {
      if (fields.size() != 4) throw std::invalid_argument("fields");
      caption.text = fields[0];
      caption.from_seconds = std::stod(fields[2]);
      caption.to_seconds = std::stod(fields[3]);
    } catch (const std::exception&) {
      throw std::runtime_error(path + ":" + std::to_string(number) +
                               ": expected 'caption#tokens#from#to', got '" + line + "'");
    }
    if (std::isnan(caption.from_seconds) || std::isnan(caption.to_seconds)) {
      caption.from_seconds = caption.to_seconds = 0.0;  // HumanML3D writes nan for the whole clip
    }
    captions.push_back(std::move(caption));
  }
  if (captions.empty()) throw std::runtime_error(path + ": no captions");
  return captions;
}

TrainingSet ReadTrainingSet(const std::string& dataset, const TrainingSetOptions& options,
                            int frame_dim) {
  TrainingSet set;
  std::vector<std::string> ids = ReadSplit(dataset, options.split);
  if (options.max_clips > 0 && static_cast<int64_t>(ids.size()) > options.max_clips)
    ids.resize(static_cast<size_t>(options.max_clips));
  set.mean = ReadStat((fs::path(dataset) / "mean.npy").string(), frame_dim);
  set.std = ReadStat((fs::path(dataset) / "std.npy").string(), frame_dim);
  for (const std::string& id : ids) {
    TrainingClip clip;
    clip.id = id;
    clip.captions = ReadCaptions(dataset, id);
    if (options.read_motions) {
      const std::string path = (fs::path(dataset) / "motions" / (id + ".npy")).string();
      const NpyArray array = ReadNpy(path);
      if (array.shape.size() != 2 || array.shape[1] != frame_dim || array.shape[0] < 1) {
        throw std::runtime_error(path + ": expected a motion [T, " + std::to_string(frame_dim) +
                                 "]");
      }
      std::vector<float> values = array.ToFloats();
      for (size_t i = 0; i < values.size(); ++i) {
        if (!std::isfinite(values[i])) throw std::runtime_error(path + ": non-finite value");
        if (options.normalize) {
          const size_t j = i % frame_dim;
          values[i] = (values[i] - set.mean[j]) / set.std[j];
        }
      }
      clip.frames = FloatArray(array.shape, std::move(values));
    }
    set.clips.push_back(std::move(clip));
  }
  return set;
}

FloatArray ReadClipAt30Fps(const std::string& path, double fps) {
  constexpr double kModelFps = 30.0;
  FeatureMatrix features = ReadFeatures(path);
  if (std::abs(fps - kModelFps) > 1e-9) {
    features = EncodeSequence(ResampleMotion(DecodeSequence(features), fps, kModelFps));
  }
  return FeaturesToArray(features);
}

FloatArray FeaturesToArray(const FeatureMatrix& features) {
  std::vector<float> values(features.size());
  for (int64_t i = 0; i < features.size(); ++i) values[i] = static_cast<float>(features.data()[i]);
  return FloatArray({features.rows(), features.cols()}, std::move(values));
}

TrainingWindow ChooseTrainingWindow(int64_t begin, int64_t end, int64_t max_latents,
                                    double context_share, double end_share, std::mt19937_64& rng) {
  TrainingWindow w;
  const int64_t length = end - begin;
  w.count = std::min<int64_t>(length, max_latents);
  w.start = begin + static_cast<int64_t>(rng() % static_cast<uint64_t>(length - w.count + 1));
  w.first_target = begin;
  if (length > max_latents && end_share > 0 &&
      std::uniform_real_distribution<double>(0, 1)(rng) < end_share) {
    w.start = end - w.count;
  }
  if (begin > 0 && context_share > 0 &&
      std::uniform_real_distribution<double>(0, 1)(rng) < context_share) {
    const int64_t most = std::max<int64_t>(1, std::min<int64_t>(begin, max_latents / 2));
    const int64_t context = 1 + static_cast<int64_t>(rng() % static_cast<uint64_t>(most));
    w.start = begin - context;
    w.count = std::min<int64_t>(end - w.start, max_latents);
  }
  return w;
}

}  // namespace kinema::model
