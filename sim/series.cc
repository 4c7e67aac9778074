#include "sim/series.h"

#include <cmath>
#include <cstring>
#include <stdexcept>

namespace kinema::sim {

MetricSeries::MetricSeries(std::vector<Channel> channels, size_t capacity)
    : channels_(std::move(channels)), capacity_(capacity + capacity % 2) {
  if (channels_.empty()) throw std::invalid_argument("MetricSeries needs at least one channel");
  if (capacity < 2) {
    throw std::invalid_argument("MetricSeries capacity must be >= 2, got " +
                                std::to_string(capacity_));
  }
  data_.resize(capacity_ * (1 + channels_.size()));
}

double MetricSeries::Combine(size_t c, double a, double b) const {
  if (std::isnan(a)) return b;
  if (std::isnan(b)) return a;
  return channels_[c].pool == Pool::kMax ? std::max(a, b) : std::min(a, b);
}

void MetricSeries::Add(double time_s, const double* values) {
  const size_t width = 1 + channels_.size();
  if (size_ > 0 && pending_ < stride_) {
    double* last = &data_[(size_ - 1) * width];
    for (size_t c = 0; c < channels_.size(); ++c) last[1 + c] = Combine(c, last[1 + c], values[c]);
    ++pending_;
    return;
  }
  if (size_ == capacity_) {
    // Every entry is complete here (the last one holds stride_ frames): merge neighbours, entry
    // i taking entries 2i and 2i+1 (the capacity is even).
    const size_t half = size_ / 2;
    for (size_t i = 0; i < half; ++i) {
      double* dst = &data_[i * width];
      const double* a = &data_[2 * i * width];
      const double* b = &data_[(2 * i + 1) * width];
      dst[0] = a[0];
      for (size_t c = 0; c < channels_.size(); ++c) dst[1 + c] = Combine(c, a[1 + c], b[1 + c]);
    }
    size_ = half;
    stride_ *= 2;
  }
  double* entry = &data_[size_ * width];
  entry[0] = time_s;
  for (size_t c = 0; c < channels_.size(); ++c) entry[1 + c] = values[c];
  ++size_;
  pending_ = 1;
}

std::vector<double> MetricSeries::Times() const {
  std::vector<double> t(size_);
  for (size_t i = 0; i < size_; ++i) t[i] = data_[i * (1 + channels_.size())];
  return t;
}

std::vector<double> MetricSeries::Values(size_t c) const {
  std::vector<double> v(size_);
  for (size_t i = 0; i < size_; ++i) v[i] = data_[i * (1 + channels_.size()) + 1 + c];
  return v;
}

int MetricSeries::Find(const std::string& name) const {
  for (size_t c = 0; c < channels_.size(); ++c) {
    if (channels_[c].name == name) return static_cast<int>(c);
  }
  return -1;
}

FrameStore::FrameStore(int nq, uint64_t stride, size_t capacity)
    : nq_(nq), stride_(stride), capacity_(capacity) {
  if (nq < 1 || stride < 1 || capacity < 2) {
    throw std::invalid_argument("FrameStore: nq " + std::to_string(nq) + ", stride " +
                                std::to_string(stride) + ", capacity " + std::to_string(capacity) +
                                " (need >= 1, >= 1, >= 2)");
  }
  sequences_.resize(capacity_);
  times_.resize(capacity_);
  states_.resize(capacity_ * static_cast<size_t>(nq_));
}

void FrameStore::Offer(uint64_t sequence, double time_s, const double* qpos) {
  if (sequence % stride_ != 0) return;
  if (size_ == capacity_) {
    // Keep the entries on the doubled stride.
    size_t kept = 0;
    for (size_t i = 0; i < size_; ++i) {
      if (sequences_[i] % (2 * stride_) != 0) continue;
      sequences_[kept] = sequences_[i];
      times_[kept] = times_[i];
      std::memmove(&states_[kept * nq_], &states_[i * nq_], sizeof(double) * nq_);
      ++kept;
    }
    size_ = kept;
    stride_ *= 2;
    if (sequence % stride_ != 0) return;
  }
  sequences_[size_] = sequence;
  times_[size_] = time_s;
  std::memcpy(&states_[size_ * nq_], qpos, sizeof(double) * nq_);
  ++size_;
}

}  // namespace kinema::sim
