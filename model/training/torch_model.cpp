#include "model/training/torch_model.hpp"

#include <stdexcept>

namespace evd {

GraphTensors GraphTensors::index(const torch::Tensor& rows) const {
  return {fx.index_select(0, rows),         fy.index_select(0, rows),      ft.index_select(0, rows),  fp.index_select(0, rows),
          nodes.index_select(0, rows),      labels.index_select(0, rows),  weights.index_select(0, rows),
          noise_rate.index_select(0, rows), event_rate.index_select(0, rows), own.index_select(0, rows), around.index_select(0, rows),
          counts.index_select(0, rows)};
}

GraphTensors to_tensors(const GraphSamples& s, int split) {
  std::vector<std::int64_t> rows;
  for (std::size_t i = 0; i < s.size(); ++i)
    if (split < 0 || s.split[i] == split) rows.push_back(static_cast<std::int64_t>(i));
  const auto n = static_cast<std::int64_t>(rows.size());
  const std::int64_t N = s.N_max;
  const auto D = static_cast<std::int64_t>(s.support_windows_us.size());
  GraphTensors g{torch::empty({n, N}), torch::empty({n, N}), torch::empty({n, N}), torch::zeros({n, N}), torch::empty({n}, torch::kInt64),
                 torch::empty({n}, torch::kInt64), torch::ones({n}), torch::zeros({n}), torch::zeros({n}), torch::zeros({n}), torch::zeros({n}),
                 torch::zeros({n, D})};
  auto rate = g.noise_rate.accessor<float, 1>(), event_rate = g.event_rate.accessor<float, 1>(), own = g.own.accessor<float, 1>(),
       around = g.around.accessor<float, 1>();
  auto counts = g.counts.accessor<float, 2>();
  auto fx = g.fx.accessor<float, 2>(), fy = g.fy.accessor<float, 2>(), ft = g.ft.accessor<float, 2>(), fp = g.fp.accessor<float, 2>();
  auto nodes = g.nodes.accessor<std::int64_t, 1>(), labels = g.labels.accessor<std::int64_t, 1>();
  for (std::int64_t r = 0; r < n; ++r) {
    const auto i = static_cast<std::size_t>(rows[static_cast<std::size_t>(r)]);
    for (std::int64_t j = 0; j < N; ++j) {
      const std::size_t at = i * static_cast<std::size_t>(N) + static_cast<std::size_t>(j);
      fx[r][j] = s.x[at], fy[r][j] = s.y[at], ft[r][j] = s.t[at];
      if (!s.p.empty()) fp[r][j] = static_cast<float>(s.p[at]);
    }
    nodes[r] = s.nodes[i];
    labels[r] = s.label[i];
    if (!s.noise_rate.empty()) rate[r] = s.noise_rate[i];
    if (!s.event_rate.empty()) event_rate[r] = s.event_rate[i];
    if (!s.activity.empty()) own[r] = s.activity[2 * i], around[r] = s.activity[2 * i + 1];
    for (std::int64_t d = 0; d < D; ++d) counts[r][d] = static_cast<float>(s.support_counts[i * static_cast<std::size_t>(D) + static_cast<std::size_t>(d)]);
  }
  return g;
}

TorchGnnTransformerImpl::TorchGnnTransformerImpl(const ModelSpec& spec, double dropout) : spec_(spec) {
  const int q = spec.quantities, k = spec.width();
  if (q != 3 && q != 4 && q != 6 && q != 7) throw std::invalid_argument("quantities must be 3, 4, 6 or 7");
  if (spec.layers < 0 || spec.layers > 3) throw std::invalid_argument("layers must be 0..3");
  if (spec.embedding != 0 && spec.embedding != 16 && spec.embedding != 32) throw std::invalid_argument("width must be 16 or 32 (or 0: k)");
  torch::nn::Sequential conv;
  conv->push_back("linear", torch::nn::Linear(spec.inputs(), k));
  eventconv_ = register_module("eventconv", conv);
  const int hidden = spec.stream_inputs ? spec.stream_inputs->hidden : 0;
  classifier_ = register_module("classifier", torch::nn::Linear(k + hidden, 2));
  if (spec.stream_inputs) {
    torch::nn::Sequential in;
    in->push_back("linear1", torch::nn::Linear(spec.stream_inputs->first_layer_inputs(k), hidden));
    in->push_back("relu1", torch::nn::ReLU());
    in->push_back("linear2", torch::nn::Linear(hidden, hidden));
    in->push_back("relu2", torch::nn::ReLU());
    stream_inputs_ = register_module("stream_inputs", in);
  }
  if (spec.layers > 0) {
    target_ = register_module("target", torch::nn::Linear(k, k));
    transformer_ = register_module(
        "transformer", torch::nn::Transformer(torch::nn::TransformerOptions(k, k)
                                                  .num_encoder_layers(spec.layers)
                                                  .num_decoder_layers(spec.layers)
                                                  .dim_feedforward(2 * k)
                                                  .dropout(dropout)));
  }
}

torch::Tensor TorchGnnTransformerImpl::quantities(const GraphTensors& g) const {
  const std::int64_t N = g.fx.size(1);
  const torch::Tensor n = g.nodes.to(torch::kFloat).unsqueeze(1);                              // [B, 1]
  const torch::Tensor mask = (torch::arange(N).unsqueeze(0) < n).to(torch::kFloat);           // [B, N]
  const auto own = [](const torch::Tensor& f) { return f.narrow(1, 0, 1); };                  // node 0, [B, 1]
  const torch::Tensor dx = (g.fx - own(g.fx)) * mask, dy = (g.fy - own(g.fy)) * mask, dt = (g.ft - own(g.ft)) * mask;
  std::vector<torch::Tensor> q{dx, dy, dt};
  const auto spread = [&](const torch::Tensor& f) {  // |node 0 - mean over the graph| / sqrt(n), the same for every node
    return ((own(f) - (f * mask).sum(1, true) / n).abs() / n.sqrt()).expand({-1, N});
  };
  if (spec_.quantities == 4) q.push_back((dx * dx + dy * dy + dt * dt).sqrt());
  if (spec_.quantities >= 6) {
    q.push_back(spread(g.fx));
    q.push_back(spread(g.fy));
    q.push_back(spread(g.ft));
  }
  if (spec_.quantities == 7) q.push_back((dx * dx + dy * dy + dt * dt).sqrt());
  if (spec_.polarity) q.push_back(1 - (g.fp - own(g.fp)).abs());  // 1: the event's polarity
  return torch::stack(q, 2);  // [B, N, k]
}

torch::Tensor TorchGnnTransformerImpl::signature(const GraphTensors& g) {
  const std::int64_t N = g.fx.size(1);
  const torch::Tensor mask = (torch::arange(N).unsqueeze(0) < g.nodes.unsqueeze(1)).to(torch::kFloat).unsqueeze(2);
  return (torch::sigmoid(eventconv_->forward(quantities(g))) * mask).sum(1) / static_cast<double>(spec_.N_max);
}

torch::Tensor TorchGnnTransformerImpl::forward(const GraphTensors& g) {
  torch::Tensor o = signature(g);
  if (spec_.layers > 0) {
    // Sequences of length 1: [1, B, width], source h and target W_t h + b_t.
    const torch::Tensor src = o.unsqueeze(0);
    o = transformer_->forward(src, target_->forward(o).unsqueeze(0)).squeeze(0);
  }
  if (spec_.stream_inputs) {
    if (g.counts.size(1) != static_cast<std::int64_t>(spec_.stream_inputs->measures.support.windows()))
      throw std::invalid_argument("the samples' support counts have " + std::to_string(g.counts.size(1)) + " windows, the model's stream inputs " +
                                  std::to_string(spec_.stream_inputs->measures.support.windows()));
    std::vector<torch::Tensor> counts, features(static_cast<std::size_t>(spec_.stream_inputs->features()));
    for (std::int64_t d = 0; d < g.counts.size(1); ++d) counts.push_back(g.counts.select(1, d));
    stream_features<torch::Tensor>(*spec_.stream_inputs, g.noise_rate.clamp_min(0), g.event_rate.clamp_min(0), counts.data(), g.own.clamp_min(0),
                                   g.around.clamp_min(0), features.data());
    torch::Tensor in = torch::stack(features, 1);
    if (spec_.stream_inputs->graph) in = torch::cat({in, o}, 1);
    o = torch::cat({o, stream_inputs_->forward(in)}, 1);
  }
  return classifier_->forward(o);
}

TensorFile TorchGnnTransformerImpl::export_tensors(const std::map<std::string, std::string>& metadata) const {
  TensorFile file;
  for (const auto& p : named_parameters()) {
    const torch::Tensor t = p.value().detach().contiguous().to(torch::kFloat);
    Tensor out;
    out.shape.assign(t.sizes().begin(), t.sizes().end());
    out.data.assign(t.data_ptr<float>(), t.data_ptr<float>() + t.numel());
    file.tensors[p.key()] = std::move(out);
  }
  file.metadata = {{"quantities", std::to_string(spec_.quantities)}, {"layers", std::to_string(spec_.layers)},
                   {"L", std::to_string(spec_.L)}, {"T_us", std::to_string(spec_.T_us)},
                   {"N_max", std::to_string(spec_.N_max)}, {"threshold", std::to_string(spec_.threshold)}};
  if (spec_.polarity) file.metadata["polarity"] = "1";
  if (spec_.embedding > 0) file.metadata["width"] = std::to_string(spec_.embedding);
  if (spec_.stream_inputs) spec_.stream_inputs->to_metadata(file.metadata);
  if (spec_.operating_point) spec_.operating_point->to_metadata(file.metadata);
  for (const auto& [k, v] : metadata) file.metadata[k] = v;
  return file;
}

void TorchGnnTransformerImpl::import_tensors(const TensorFile& file) {
  torch::NoGradGuard no_grad;
  for (auto& p : named_parameters()) {
    const auto it = file.tensors.find(p.key());
    if (it == file.tensors.end()) throw std::invalid_argument("tensor '" + p.key() + "' is missing");
    const Tensor& t = it->second;
    if (static_cast<std::int64_t>(t.data.size()) != p.value().numel()) throw std::invalid_argument("tensor '" + p.key() + "' has the wrong size");
    p.value().copy_(torch::from_blob(const_cast<float*>(t.data.data()), p.value().sizes(), torch::kFloat));
  }
}

}  // namespace evd
