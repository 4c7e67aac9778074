#include "model/torch/diffusion_head.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "model/torch/tensor_util.h"

namespace kinema::model::torch_impl {
namespace {

constexpr char kNet[] = "diff_loss.net.";
constexpr double kMaxPeriod = 10000.0;
constexpr float kLayerNormEps = 1e-6f;

std::string Key(const std::string& name) { return kNet + name; }
std::string BlockKey(size_t i, const std::string& name) {
  return Key("res_blocks." + std::to_string(i) + "." + name);
}

inline float Silu(float v) { return v / (1.0f + std::exp(-v)); }

}  // namespace

std::vector<ExpectedTensor> DiffusionHead::ExpectedWeights(const ModelConfig& config) {
  const int64_t w = config.head.width;
  const int64_t latent = config.tae.latent_dim;
  std::vector<ExpectedTensor> out = {
      {Key("time_embed.mlp.0.weight"), {w, config.head.frequency_dim}},
      {Key("time_embed.mlp.0.bias"), {w}},
      {Key("time_embed.mlp.2.weight"), {w, w}},
      {Key("time_embed.mlp.2.bias"), {w}},
      {Key("cond_embed.weight"), {w, config.transformer.embed_dim}},
      {Key("cond_embed.bias"), {w}},
      {Key("input_proj.weight"), {w, latent}},
      {Key("input_proj.bias"), {w}},
      {Key("final_layer.linear.weight"), {latent, w}},
      {Key("final_layer.linear.bias"), {latent}},
      {Key("final_layer.adaLN_modulation.1.weight"), {2 * w, w}},
      {Key("final_layer.adaLN_modulation.1.bias"), {2 * w}},
  };
  for (int i = 0; i < config.head.blocks; ++i) {
    out.push_back({BlockKey(i, "in_ln.weight"), {w}});
    out.push_back({BlockKey(i, "in_ln.bias"), {w}});
    out.push_back({BlockKey(i, "mlp.0.weight"), {w, w}});
    out.push_back({BlockKey(i, "mlp.0.bias"), {w}});
    out.push_back({BlockKey(i, "mlp.2.weight"), {w, w}});
    out.push_back({BlockKey(i, "mlp.2.bias"), {w}});
    out.push_back({BlockKey(i, "adaLN_modulation.1.weight"), {3 * w, w}});
    out.push_back({BlockKey(i, "adaLN_modulation.1.bias"), {3 * w}});
  }
  return out;
}

DiffusionHead::DiffusionHead(const ModelConfig& config, StateDict* weights)
    : latent_dim_(config.tae.latent_dim),
      width_(config.head.width),
      frequency_dim_(config.head.frequency_dim),
      train_steps_(config.diffusion.train_steps) {
  const kernels::WeightPrecision step_precision = config.precision.head;
  const kernels::WeightPrecision once_precision = config.precision.head_modulation;
  cond_ = TakePackedLinear(weights, Key("cond_embed.weight"), once_precision);
  cond_bias_ = TakeParam(weights, Key("cond_embed.bias"));
  input_ = TakePackedLinear(weights, Key("input_proj.weight"), step_precision);
  input_bias_ = TakeParam(weights, Key("input_proj.bias"));
  // The adaLN layers' weights [out, W] one after another: the modulation layer's rows.
  std::vector<float> modulation_weight;
  modulation_weight.reserve(static_cast<size_t>(modulation_width()) * width_);
  const auto append_modulation = [&](const std::string& weight, const std::string& bias) {
    const at::Tensor w = Param(*weights, weight).contiguous();
    const at::Tensor b = Param(*weights, bias).contiguous();
    modulation_weight.insert(modulation_weight.end(), w.data_ptr<float>(),
                             w.data_ptr<float>() + w.numel());
    modulation_bias_.insert(modulation_bias_.end(), b.data_ptr<float>(),
                            b.data_ptr<float>() + b.numel());
    weights->erase(weight);
    weights->erase(bias);
  };
  for (int i = 0; i < config.head.blocks; ++i) {
    Block b;
    b.ln_weight = TakeParam(weights, BlockKey(i, "in_ln.weight"));
    b.ln_bias = TakeParam(weights, BlockKey(i, "in_ln.bias"));
    b.fc1 = TakePackedLinear(weights, BlockKey(i, "mlp.0.weight"), step_precision);
    b.fc1_bias = TakeParam(weights, BlockKey(i, "mlp.0.bias"));
    b.fc2 = TakePackedLinear(weights, BlockKey(i, "mlp.2.weight"), step_precision);
    b.fc2_bias = TakeParam(weights, BlockKey(i, "mlp.2.bias"));
    append_modulation(BlockKey(i, "adaLN_modulation.1.weight"),
                      BlockKey(i, "adaLN_modulation.1.bias"));
    blocks_.push_back(std::move(b));
  }
  append_modulation(Key("final_layer.adaLN_modulation.1.weight"),
                    Key("final_layer.adaLN_modulation.1.bias"));
  modulation_ = kernels::PackedLinear(modulation_weight.data(),
                                      static_cast<int>(modulation_width()), width_, once_precision);
  final_ = TakePackedLinear(weights, Key("final_layer.linear.weight"), step_precision);
  final_bias_ = TakeParam(weights, Key("final_layer.linear.bias"));

  // time_embed(t) for every timestep: Linear -> SiLU -> Linear, as nn.Sequential computes it.
  const at::Tensor frequencies = TimestepFrequencies(at::arange(train_steps_, at::kLong));
  const at::Tensor hidden =
      at::silu(at::linear(frequencies, TakeParam(weights, Key("time_embed.mlp.0.weight")),
                          TakeParam(weights, Key("time_embed.mlp.0.bias"))));
  time_table_ = at::linear(hidden, TakeParam(weights, Key("time_embed.mlp.2.weight")),
                           TakeParam(weights, Key("time_embed.mlp.2.bias")))
                    .contiguous();
}

HeadWorkspace DiffusionHead::NewWorkspace(int rows) const {
  HeadWorkspace ws;
  ws.rows = rows;
  ws.h = at::zeros({rows, width_});
  ws.normed = at::zeros({rows, width_});
  ws.hidden = at::zeros({rows, width_});
  ws.mlp_out = at::zeros({rows, width_});
  ws.y = at::zeros({rows, width_});
  return ws;
}

at::Tensor DiffusionHead::TimestepFrequencies(const at::Tensor& timesteps) const {
  const int64_t half = frequency_dim_ / 2;
  const at::Tensor freqs =
      at::exp(at::arange(0, half, at::kFloat).mul(-std::log(kMaxPeriod)).div(half));
  const at::Tensor args = timesteps.unsqueeze(1).to(at::kFloat) * freqs.unsqueeze(0);
  return at::cat({at::cos(args), at::sin(args)}, -1);
}

void DiffusionHead::Modulations(const int64_t* t, const float* c, at::Tensor* mods,
                                HeadWorkspace* ws) const {
  const int rows = ws->rows;
  const int64_t mw = modulation_width();
  if (mods->size(0) != rows || mods->size(1) != mw) {
    throw std::invalid_argument("diffusion head: modulation buffer of the wrong shape");
  }
  float* y = ws->y.data_ptr<float>();
  ApplyLinear(cond_, c, rows, y);
  const float* bias = cond_bias_.data_ptr<float>();
  for (int r = 0; r < rows; ++r) {
    if (t[r] < 0 || t[r] >= train_steps_) {
      throw std::out_of_range("diffusion head: timestep " + std::to_string(t[r]) + " outside [0, " +
                              std::to_string(train_steps_) + ")");
    }
    const float* temb = time_table_.data_ptr<float>() + t[r] * width_;
    float* row = y + static_cast<size_t>(r) * width_;
    for (int i = 0; i < width_; ++i) row[i] = Silu(temb[i] + (row[i] + bias[i]));
  }
  ApplyLinear(modulation_, y, rows, mods->data_ptr<float>(), modulation_bias_.data());
}

void DiffusionHead::Modulate(const float* h, const float* weight, const float* bias,
                             const float* shift, const float* scale, float* normed) const {
  double sum = 0.0;
  for (int i = 0; i < width_; ++i) sum += h[i];
  const double mean = sum / width_;
  double squares = 0.0;
  for (int i = 0; i < width_; ++i) squares += (h[i] - mean) * (h[i] - mean);
  const float rstd = static_cast<float>(1.0 / std::sqrt(squares / width_ + kLayerNormEps));
  const float mean_f = static_cast<float>(mean);
  for (int i = 0; i < width_; ++i) {
    float v = (h[i] - mean_f) * rstd;
    if (weight) v = v * weight[i] + bias[i];
    normed[i] = v * (1.0f + scale[i]) + shift[i];
  }
}

void DiffusionHead::Predict(const float* x, const float* mods, float* eps,
                            HeadWorkspace* ws) const {
  const int rows = ws->rows;
  const int64_t mw = modulation_width();
  const int w = width_;
  float* h = ws->h.data_ptr<float>();
  float* normed = ws->normed.data_ptr<float>();
  float* hidden = ws->hidden.data_ptr<float>();
  float* mlp_out = ws->mlp_out.data_ptr<float>();
  ApplyLinear(input_, x, rows, h, input_bias_.data_ptr<float>());
  for (size_t j = 0; j < blocks_.size(); ++j) {
    const Block& b = blocks_[j];
    for (int r = 0; r < rows; ++r) {
      const float* m = mods + r * mw + static_cast<int64_t>(j) * 3 * w;  // shift, scale, gate
      Modulate(h + r * w, b.ln_weight.data_ptr<float>(), b.ln_bias.data_ptr<float>(), m, m + w,
               normed + r * w);
    }
    ApplyLinear(b.fc1, normed, rows, hidden, b.fc1_bias.data_ptr<float>());
    for (int i = 0; i < rows * w; ++i) hidden[i] = Silu(hidden[i]);
    ApplyLinear(b.fc2, hidden, rows, mlp_out, b.fc2_bias.data_ptr<float>());
    for (int r = 0; r < rows; ++r) {
      const float* gate = mods + r * mw + static_cast<int64_t>(j) * 3 * w + 2 * w;
      for (int i = 0; i < w; ++i) h[r * w + i] += gate[i] * mlp_out[r * w + i];
    }
  }
  const int64_t final_column = static_cast<int64_t>(blocks_.size()) * 3 * w;
  for (int r = 0; r < rows; ++r) {
    const float* m = mods + r * mw + final_column;  // shift, scale
    Modulate(h + r * w, nullptr, nullptr, m, m + w, normed + r * w);
  }
  ApplyLinear(final_, normed, rows, eps, final_bias_.data_ptr<float>());
}

HeadDenoiser::HeadDenoiser(const DiffusionHead& head, std::vector<int64_t> timesteps, int cond_dim,
                           bool guided)
    : head_(head),
      timesteps_(std::move(timesteps)),
      cond_dim_(cond_dim),
      branches_(guided ? 2 : 1) {
  const int rows = static_cast<int>(timesteps_.size()) * branches_;
  for (int64_t t : timesteps_) row_timesteps_.insert(row_timesteps_.end(), branches_, t);
  row_conditions_.resize(static_cast<size_t>(rows) * cond_dim_);
  mods_ = at::zeros({rows, head.modulation_width()});
  mods_ws_ = head.NewWorkspace(rows);
  step_ws_ = head.NewWorkspace(branches_);
  x_rows_.resize(static_cast<size_t>(branches_) * head.latent_dim());
  eps_rows_.resize(x_rows_.size());
}

void HeadDenoiser::SetConditions(const float* cond, const float* uncond) {
  if ((uncond != nullptr) != (branches_ == 2)) {
    throw std::logic_error("HeadDenoiser: made for " + std::to_string(branches_) +
                           " branches, given " + (uncond ? "2" : "1"));
  }
  for (size_t s = 0; s < timesteps_.size(); ++s) {
    float* row = row_conditions_.data() + s * branches_ * cond_dim_;
    std::copy(cond, cond + cond_dim_, row);
    if (uncond) std::copy(uncond, uncond + cond_dim_, row + cond_dim_);
  }
  head_.Modulations(row_timesteps_.data(), row_conditions_.data(), &mods_, &mods_ws_);
}

void HeadDenoiser::PredictNoise(int step, const float* x, float* eps_cond, float* eps_uncond) {
  const int n = head_.latent_dim();
  for (int b = 0; b < branches_; ++b) std::copy(x, x + n, x_rows_.begin() + b * n);
  const float* mods =
      mods_.data_ptr<float>() + static_cast<int64_t>(step) * branches_ * head_.modulation_width();
  head_.Predict(x_rows_.data(), mods, eps_rows_.data(), &step_ws_);
  std::copy(eps_rows_.begin(), eps_rows_.begin() + n, eps_cond);
  if (eps_uncond) std::copy(eps_rows_.begin() + n, eps_rows_.begin() + 2 * n, eps_uncond);
}

BatchHeadDenoiser::BatchHeadDenoiser(const DiffusionHead& head, std::vector<int64_t> timesteps,
                                     int cond_dim)
    : head_(head), timesteps_(std::move(timesteps)), cond_dim_(cond_dim) {}

void BatchHeadDenoiser::Reserve(int rows) {
  if (rows <= capacity_) return;
  const int capacity = std::max(rows, 2 * capacity_);
  const int64_t steps = static_cast<int64_t>(timesteps_.size());
  mods_all_ = at::zeros({steps * capacity, head_.modulation_width()});
  y_all_ = at::zeros({steps * capacity, head_.width()});
  step_all_ = head_.NewWorkspace(capacity);
  capacity_ = capacity;
}

void BatchHeadDenoiser::SetConditions(int count, const float* const* cond,
                                      const float* const* uncond) {
  item_rows_.assign(1, 0);
  for (int b = 0; b < count; ++b) item_rows_.push_back(item_rows_.back() + (uncond[b] ? 2 : 1));
  rows_ = item_rows_.back();
  Reserve(rows_);
  const int64_t steps = static_cast<int64_t>(timesteps_.size());
  const int64_t all = steps * rows_;
  // Step-major: the rows of step s are [s * rows_, (s + 1) * rows_).
  row_timesteps_.resize(static_cast<size_t>(all));
  row_conditions_.resize(static_cast<size_t>(all) * cond_dim_);
  for (int64_t s = 0; s < steps; ++s) {
    for (int b = 0; b < count; ++b) {
      const int64_t row = s * rows_ + item_rows_[b];
      row_timesteps_[row] = timesteps_[s];
      std::copy(cond[b], cond[b] + cond_dim_, row_conditions_.begin() + row * cond_dim_);
      if (uncond[b]) {
        row_timesteps_[row + 1] = timesteps_[s];
        std::copy(uncond[b], uncond[b] + cond_dim_,
                  row_conditions_.begin() + (row + 1) * cond_dim_);
      }
    }
  }
  mods_ = mods_all_.narrow(0, 0, all);
  mods_ws_.rows = static_cast<int>(all);
  mods_ws_.y = y_all_.narrow(0, 0, all);
  head_.Modulations(row_timesteps_.data(), row_conditions_.data(), &mods_, &mods_ws_);

  step_ws_.rows = rows_;
  for (at::Tensor HeadWorkspace::*t : {&HeadWorkspace::h, &HeadWorkspace::normed,
                                       &HeadWorkspace::hidden, &HeadWorkspace::mlp_out}) {
    step_ws_.*t = (step_all_.*t).narrow(0, 0, rows_);
  }
  x_rows_.resize(static_cast<size_t>(rows_) * head_.latent_dim());
  eps_rows_.resize(x_rows_.size());
}

void BatchHeadDenoiser::PredictNoise(int step, const float* x, float* eps_cond, float* eps_uncond) {
  const int n = head_.latent_dim();
  const int count = static_cast<int>(item_rows_.size()) - 1;
  for (int b = 0; b < count; ++b) {
    for (int row = item_rows_[b]; row < item_rows_[b + 1]; ++row) {
      std::copy(x + b * n, x + (b + 1) * n, x_rows_.begin() + row * n);
    }
  }
  const float* mods =
      mods_.data_ptr<float>() + static_cast<int64_t>(step) * rows_ * head_.modulation_width();
  head_.Predict(x_rows_.data(), mods, eps_rows_.data(), &step_ws_);
  for (int b = 0; b < count; ++b) {
    const float* rows = eps_rows_.data() + static_cast<size_t>(item_rows_[b]) * n;
    std::copy(rows, rows + n, eps_cond + b * n);
    if (item_rows_[b + 1] - item_rows_[b] == 2)
      std::copy(rows + n, rows + 2 * n, eps_uncond + b * n);
  }
}

}  // namespace kinema::model::torch_impl
