#include "learning/policy_inference.h"

#include <algorithm>
#include <cmath>
#include <numeric>

// The BLAS LibTorch itself calls for its matrix products (Fortran interface).
extern "C" void sgemm_(const char* transa, const char* transb, const int* m, const int* n,
                       const int* k, const float* alpha, const float* a, const int* lda,
                       const float* b, const int* ldb, const float* beta, float* c, const int* ldc);

namespace vp::learning {
namespace {

namespace ef = core::entity_feature;

constexpr int kOwnState = 6;      // p_i, v_i: ego features [3, 9), the DeepSet's per-entity input
constexpr float kClip = 10.0f;    // as PolicyNetImpl: normalised inputs clipped to +-kClip

std::vector<float> ToFloats(const torch::Tensor& t) {
  const torch::Tensor c = t.to(torch::kFloat32).contiguous();
  return std::vector<float>(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
}

// x (rows of `width`) normalised in place, as NormEgo / NormEntities: ((x - mean) / std),
// clipped.
void Normalise(const std::vector<float>& mean, const std::vector<float>& std, int width, float* x,
               std::size_t rows) {
  for (std::size_t r = 0; r < rows; ++r, x += width) {
    for (int j = 0; j < width; ++j) x[j] = std::min(std::max((x[j] - mean[j]) / std[j], -kClip), kClip);
  }
}

// Rotation of (x, y) by a multiple of 90 degrees as RotateColumns computes it, with the same
// cosine and sine (signed zeros included) and the same operations: exact, a permutation with
// sign changes, so the zeros' signs are the only thing the order could change.
struct QuarterTurn {
  float c, s;
  QuarterTurn(int quadrant, int sign) {
    static constexpr float kCos[4] = {1.0f, 0.0f, -1.0f, 0.0f};
    static constexpr float kSin[4] = {0.0f, 1.0f, 0.0f, -1.0f};
    c = kCos[quadrant];
    s = kSin[quadrant] * static_cast<float>(sign);
  }
  void Apply(float* xy) const {
    const float px = xy[0], py = xy[1];
    const float cx = c * px, sy = s * py, sx = s * px, cy = c * py;
    xy[0] = cx - sy;
    xy[1] = sx + cy;
  }
};

}  // namespace

PolicyInputBuilder::PolicyInputBuilder(PolicyNet& net) : config_(net->config()) {
  torch::NoGradGuard no_grad;
  // The same conversions as NormEgo / NormEntities, so the same floats.
  ego_mean_ = ToFloats(net->ego_mean_);
  ego_std_ = ToFloats((net->ego_var_ + 1e-8).sqrt());
  ent_mean_ = ToFloats(net->ent_mean_);
  ent_std_ = ToFloats((net->ent_var_ + 1e-8).sqrt());
}

void PolicyInputBuilder::Build(const core::Observation& obs, const std::vector<int>& rows,
                               PolicyInputs* out) const {
  const int n = static_cast<int>(rows.size());
  constexpr int kEgo = core::kEgoFeatures, kEnt = core::kEntityFeatures;
  out->rows = n;
  std::vector<float>& ego = out->ego;
  std::vector<float>& entities = out->entities;
  std::vector<float>& counts = out->counts;
  ego.resize(static_cast<std::size_t>(n) * kEgo);
  counts.resize(n);
  entities.clear();
  for (int r = 0; r < n; ++r) {
    const int a = rows[r];
    const int count = obs.num_entities(a);
    std::copy(obs.ego_of(a), obs.ego_of(a) + kEgo, ego.begin() + std::size_t(r) * kEgo);
    counts[r] = static_cast<float>(count);
    if (count > 0) entities.insert(entities.end(), obs.entity(a, 0), obs.entity(a, 0) + count * kEnt);
  }
  const std::size_t num_entities = entities.size() / kEnt;

  out->quadrant.clear();
  if (config_.canonical_frame) {
    std::vector<float> dx(n), dy(n);
    for (int r = 0; r < n; ++r) {
      dx[r] = ego[r * kEgo + 0] + ego[r * kEgo + 3];
      dy[r] = ego[r * kEgo + 1] + ego[r * kEgo + 4];
    }
    const torch::Tensor q = DestinationQuadrant(torch::from_blob(dx.data(), {n}), torch::from_blob(dy.data(), {n}))
                                .contiguous();
    out->quadrant.assign(q.data_ptr<std::int64_t>(), q.data_ptr<std::int64_t>() + n);
    float* e = entities.data();
    for (int r = 0; r < n; ++r) {
      const QuarterTurn into(static_cast<int>(out->quadrant[r]), -1);
      for (int col : {0, 3, 6}) into.Apply(&ego[r * kEgo + col]);
      for (int k = 0; k < static_cast<int>(counts[r]); ++k, e += kEnt) {
        for (int col : {ef::kRelativePosition, ef::kRelativeVelocity, ef::kAxis}) into.Apply(e + col);
        // A cylinder's axis has no sign (ToCanonical): first nonzero component positive.
        float* axis = e + ef::kAxis;
        const bool flip = axis[0] < 0 || (axis[0] == 0 && axis[1] < 0) ||
                          (axis[0] == 0 && axis[1] == 0 && axis[2] < 0);
        const float sign = 1.0f - 2.0f * (flip ? 1.0f : 0.0f);
        for (int d = 0; d < 3; ++d) axis[d] = axis[d] * sign;
      }
    }
  }
  Normalise(ego_mean_, ego_std_, kEgo, ego.data(), n);
  Normalise(ent_mean_, ent_std_, kEnt, entities.data(), num_entities);

  if (config_.encoder == EncoderKind::kDeepSet) {
    // The encoder's input per entity: its row's own state beside the entity's features.
    constexpr int width = kOwnState + kEnt;
    out->phi_in.resize(num_entities * width);
    out->entity_row.resize(num_entities);
    std::size_t e = 0;
    for (int r = 0; r < n; ++r) {
      for (int k = 0; k < static_cast<int>(counts[r]); ++k, ++e) {
        float* row = &out->phi_in[e * width];
        std::copy(&ego[r * kEgo + 3], &ego[r * kEgo + 3 + kOwnState], row);
        std::copy(&entities[e * kEnt], &entities[(e + 1) * kEnt], row + kOwnState);
        out->entity_row[e] = r;
      }
    }
  } else {
    // NNO: slot j holds the j-th nearest entity (with its presence flag), zeros past the set.
    const int k_max = config_.nno_k, width = kEnt + (config_.nno_presence ? 1 : 0);
    const int head_width = kEgo + k_max * width;
    out->nno_head.assign(static_cast<std::size_t>(n) * head_width, 0.0f);
    std::size_t e = 0;
    for (int r = 0; r < n; ++r) {
      float* row = &out->nno_head[std::size_t(r) * head_width];
      std::copy(&ego[r * kEgo], &ego[(r + 1) * kEgo], row);
      for (int k = 0; k < static_cast<int>(counts[r]); ++k, ++e) {
        if (k >= k_max) continue;
        float* slot = row + kEgo + k * width;
        std::copy(&entities[e * kEnt], &entities[(e + 1) * kEnt], slot);
        if (config_.nno_presence) slot[kEnt] = 1.0f;
      }
    }
  }
}

PolicyInference::PolicyInference(PolicyNet& net) : config_(net->config()), input_builder_(net) {
  torch::NoGradGuard no_grad;
  if (config_.encoder == EncoderKind::kDeepSet) phi_ = CopyMlp(net->phi_);
  actor_ = CopyMlp(net->actor_);
  critic_ = CopyMlp(net->critic_);
}

PolicyInference::Mlp PolicyInference::CopyMlp(torch::nn::Sequential& net) {
  Mlp mlp;
  for (auto& m : net->modules(/*include_self=*/false)) {
    if (auto* lin = m->as<torch::nn::Linear>()) {
      Layer l;
      l.out = static_cast<int>(lin->weight.size(0));
      l.in = static_cast<int>(lin->weight.size(1));
      l.weight = ToFloats(lin->weight);
      l.bias = ToFloats(lin->bias);
      mlp.push_back(std::move(l));
    }
  }
  return mlp;
}

void PolicyInference::RunMlp(const Mlp& mlp, const float* x, int n, std::vector<float>* y) {
  const float one = 1.0f;
  const float* in = x;
  for (std::size_t i = 0; i < mlp.size(); ++i) {
    const Layer& l = mlp[i];
    std::vector<float>& out = i + 1 == mlp.size() ? *y : (i % 2 == 0 ? hidden_a_ : hidden_b_);
    out.resize(static_cast<std::size_t>(n) * l.out);
    for (int r = 0; r < n; ++r) std::copy(l.bias.begin(), l.bias.end(), out.begin() + std::size_t(r) * l.out);
    if (n > 0) {
      // Linear's addmm: C (column-major out x n) = W^T' x' + C, or for one output the
      // transposed problem, exactly as LibTorch lays them out.
      if (l.out == 1) {
        const int m = 1;
        sgemm_("T", "N", &n, &m, &l.in, &one, in, &l.in, l.weight.data(), &l.in, &one, out.data(), &n);
      } else {
        sgemm_("T", "N", &l.out, &n, &l.in, &one, l.weight.data(), &l.in, in, &l.in, &one, out.data(), &l.out);
      }
    }
    if (i + 1 < mlp.size()) {
      for (float& v : out) v = v < 0.0f ? 0.0f : v;  // ReLU: clamp_min(0), NaN kept
    }
    in = out.data();
  }
}

void PolicyInference::RotateOutputBack(float* mean, int n) const {
  for (int r = 0; r < n; ++r) QuarterTurn(static_cast<int>(inputs_.quadrant[r]), +1).Apply(mean + 3 * r);
}

void PolicyInference::Forward(const core::Observation& obs, std::vector<float>* mean,
                              std::vector<float>* value) {
  all_rows_.resize(obs.num_agents);
  std::iota(all_rows_.begin(), all_rows_.end(), 0);
  Forward(obs, all_rows_, mean, value);
}

void PolicyInference::Forward(const core::Observation& obs, const std::vector<int>& rows,
                              std::vector<float>* mean, std::vector<float>* value) {
  input_builder_.Build(obs, rows, &inputs_);
  const PolicyInputs& in = inputs_;
  const int n = static_cast<int>(in.rows);
  constexpr int kEgo = core::kEgoFeatures;
  const float* head = in.nno_head.data();
  if (config_.encoder == EncoderKind::kDeepSet) {
    const int emb = config_.embedding;
    RunMlp(phi_, in.phi_in.data(), static_cast<int>(in.entity_row.size()), &embedding_);
    const int head_width = kEgo + emb;
    head_.assign(static_cast<std::size_t>(n) * head_width, 0.0f);
    std::size_t e = 0;
    for (int r = 0; r < n; ++r) {
      float* row = &head_[std::size_t(r) * head_width];
      std::copy(&in.ego[r * kEgo], &in.ego[(r + 1) * kEgo], row);
      float* pooled = row + kEgo;  // zeros
      const int count = static_cast<int>(in.counts[r]);
      if (config_.pooling == Pooling::kMax) {
        // scatter_reduce "amax" without self: the max over the set, a NaN kept once met; an
        // empty set stays zero.
        for (int k = 0; k < count; ++k, ++e) {
          for (int j = 0; j < emb; ++j) {
            const float h = embedding_[e * emb + j];
            pooled[j] = k == 0 || std::isnan(h) ? h : std::max(pooled[j], h);
          }
        }
      } else {
        // index_add: the set's rows added in order onto zeros.
        for (int k = 0; k < count; ++k, ++e) {
          for (int j = 0; j < emb; ++j) pooled[j] = pooled[j] + embedding_[e * emb + j];
        }
        if (config_.pooling == Pooling::kMean) {
          const float divisor = std::max(in.counts[r], 1.0f);
          for (int j = 0; j < emb; ++j) pooled[j] = pooled[j] / divisor;
        }
      }
    }
    head = head_.data();
  }
  RunMlp(actor_, head, n, mean);
  RunMlp(critic_, head, n, value);
  if (config_.canonical_frame) RotateOutputBack(mean->data(), n);
}

}  // namespace vp::learning
