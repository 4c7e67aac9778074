#include "model/training/progress.h"

#include <cstdio>

namespace kinema::model {
namespace {

std::string Duration(double seconds) {
  char text[32];
  const long s = static_cast<long>(seconds + 0.5);
  std::snprintf(text, sizeof(text), "%ldh%02ldm%02lds", s / 3600, s / 60 % 60, s % 60);
  return text;
}

}  // namespace

ProgressCallback PrintProgress() {
  return [](const TrainingProgress& p) {
    std::string losses;
    for (const auto& [name, value] : p.losses) {
      char item[64];
      std::snprintf(item, sizeof(item), "  %s %.5g", name.c_str(), value);
      losses += item;
    }
    std::fprintf(stderr, "[%s] it %lld/%lld%s  lr %.3g  %.3g it/s  ETA %s\n", p.stage.c_str(),
                 static_cast<long long>(p.iteration), static_cast<long long>(p.iterations),
                 losses.c_str(), p.learning_rate, p.iterations_per_second,
                 Duration(p.eta_seconds).c_str());
    std::fflush(stderr);
  };
}

}  // namespace kinema::model
