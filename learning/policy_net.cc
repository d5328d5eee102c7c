#include "learning/policy_net.h"

#include "base/atomic_file.h"
#include "base/config_reader.h"
#include "base/format.h"
#include "base/moments.h"
#include "learning/policy_file.h"
#include "learning/policy_inference.h"

#include <nlohmann/json.hpp>

#include <dlfcn.h>
#ifdef __GLIBC__
#include <malloc.h>
#endif

#include <algorithm>
#include <cmath>
#include <cstring>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <unistd.h>

namespace vp::learning {
namespace {

constexpr int kOwnState = 6;  // p_i, v_i: ego features [3, 9)
constexpr double kClip = 10.0;  // normalised inputs are clipped to +-kClip
constexpr std::int64_t kFileVersion = 1;

torch::nn::Sequential Mlp(int in, int h1, int h2, int out, double last_gain) {
  torch::nn::Sequential net(torch::nn::Linear(in, h1), torch::nn::ReLU(),
                            torch::nn::Linear(h1, h2), torch::nn::ReLU(),
                            torch::nn::Linear(h2, out));
  // Orthogonal initialisation (the usual PPO recipe); small last layer for the actor.
  int layer = 0;
  for (auto& m : net->modules(/*include_self=*/false)) {
    if (auto* lin = m->as<torch::nn::Linear>()) {
      const double gain = (++layer == 3) ? last_gain : std::sqrt(2.0);
      torch::nn::init::orthogonal_(lin->weight, gain);
      torch::nn::init::zeros_(lin->bias);
    }
  }
  return net;
}

int NnoSlotFeatures(const NetConfig& c) { return core::kEntityFeatures + (c.nno_presence ? 1 : 0); }

int HeadInput(const NetConfig& c) {
  return core::kEgoFeatures +
         (c.encoder == EncoderKind::kDeepSet ? c.embedding : c.nno_k * NnoSlotFeatures(c));
}

// Merges a batch's moments into the running ones, feature by feature (io::MergeMoments).
void Merge(torch::Tensor& mean, torch::Tensor& var, torch::Tensor& count, const torch::Tensor& x) {
  if (x.size(0) == 0) return;
  const torch::Tensor xd = x.to(torch::kFloat64);
  const torch::Tensor bm = xd.mean(0).contiguous();
  const torch::Tensor bv = xd.var(0, /*unbiased=*/false).contiguous();
  const double n = static_cast<double>(x.size(0));
  const double c = count.item<double>();
  double* m = mean.data_ptr<double>();
  double* v = var.data_ptr<double>();
  const double* batch_mean = bm.data_ptr<double>();
  const double* batch_var = bv.data_ptr<double>();
  for (std::int64_t k = 0; k < mean.numel(); ++k) {
    const io::Moments merged = io::MergeMoments({m[k], v[k], c}, {batch_mean[k], batch_var[k], n});
    m[k] = merged.mean;
    v[k] = merged.var;
  }
  count.fill_(c + n);
}

// Architecture fields must be in the ranges `train` accepts before any layer is allocated:
// a width of 0 divides by zero in the initialiser, 4e12 asks for terabytes.
std::int64_t ArchField(const std::string& path, const std::vector<std::int64_t>& arch, int index,
                       const char* name, std::int64_t lo, std::int64_t hi) {
  const std::int64_t v = arch[index];
  if (v < lo || v > hi) {
    throw io::ConfigError(path + ": architecture." + name + ": value " + std::to_string(v) +
                          " must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  }
  return v;
}

StoredType TypeOf(const torch::Tensor& t) {
  switch (t.scalar_type()) {
    case torch::kFloat32: return StoredType::kFloat32;
    case torch::kFloat64: return StoredType::kFloat64;
    case torch::kInt64: return StoredType::kInt64;
    case torch::kUInt8: return StoredType::kUInt8;
    default: throw std::logic_error("policy tensor of type " + std::string(c10::toString(t.scalar_type())));
  }
}

}  // namespace

const char* ToString(EncoderKind kind) { return kind == EncoderKind::kDeepSet ? "dream" : "nno"; }

ObsBatch MakeBatch(const core::Observation& obs, const std::vector<int>& rows_in) {
  std::vector<int> rows = rows_in;
  if (rows.empty()) {
    rows.resize(obs.num_agents);
    for (int a = 0; a < obs.num_agents; ++a) rows[a] = a;
  }
  const std::int64_t b = static_cast<std::int64_t>(rows.size());
  std::int64_t e = 0;
  for (int a : rows) e += obs.num_entities(a);
  ObsBatch out;
  out.ego = torch::empty({b, core::kEgoFeatures});
  out.entities = torch::empty({e, core::kEntityFeatures});
  out.entity_agent = torch::empty({e}, torch::kInt64);
  out.counts = torch::empty({b});
  float* ego = out.ego.data_ptr<float>();
  float* ent = out.entities.data_ptr<float>();
  std::int64_t* owner = out.entity_agent.data_ptr<std::int64_t>();
  float* counts = out.counts.data_ptr<float>();
  for (std::int64_t i = 0; i < b; ++i) {
    const int a = rows[i];
    std::copy(obs.ego_of(a), obs.ego_of(a) + core::kEgoFeatures, ego + i * core::kEgoFeatures);
    const int n = obs.num_entities(a);
    if (n > 0) std::copy(obs.entity(a, 0), obs.entity(a, 0) + n * core::kEntityFeatures, ent);
    ent += n * core::kEntityFeatures;
    for (int k = 0; k < n; ++k) *owner++ = i;
    counts[i] = static_cast<float>(n);
  }
  return out;
}

PolicyNetImpl::PolicyNetImpl(const NetConfig& config) : config_(config) {
  if (config_.encoder == EncoderKind::kDeepSet) {
    phi_ = register_module("phi", Mlp(kOwnState + core::kEntityFeatures, config_.hidden1,
                                      config_.hidden2, config_.embedding, std::sqrt(2.0)));
  }
  actor_ = register_module("actor", Mlp(HeadInput(config_), config_.hidden1, config_.hidden2, 3, 0.01));
  critic_ = register_module("critic", Mlp(HeadInput(config_), config_.hidden1, config_.hidden2, 1, 1.0));
  log_std = register_parameter("log_std", torch::full({3}, config_.init_log_std));
  auto opts = torch::TensorOptions().dtype(torch::kFloat64);
  ego_mean_ = register_buffer("ego_mean", torch::zeros({core::kEgoFeatures}, opts));
  ego_var_ = register_buffer("ego_var", torch::ones({core::kEgoFeatures}, opts));
  ego_count_ = register_buffer("ego_count", torch::zeros({1}, opts));
  ent_mean_ = register_buffer("ent_mean", torch::zeros({core::kEntityFeatures}, opts));
  ent_var_ = register_buffer("ent_var", torch::ones({core::kEntityFeatures}, opts));
  ent_count_ = register_buffer("ent_count", torch::zeros({1}, opts));
  // Architecture as buffers so that a file says what it holds.
  register_buffer("arch", torch::tensor({kFileVersion, static_cast<std::int64_t>(config_.encoder),
                                         static_cast<std::int64_t>(config_.pooling),
                                         std::int64_t(config_.hidden1), std::int64_t(config_.hidden2),
                                         std::int64_t(config_.embedding), std::int64_t(config_.nno_k),
                                         std::int64_t(core::kEgoFeatures),
                                         std::int64_t(core::kEntityFeatures)}));
  register_buffer("arch_real", torch::tensor({config_.sensing_range, config_.init_log_std},
                                             torch::kFloat64));
  // Only in files of canonical-frame nets, so files written before it load unchanged.
  if (config_.canonical_frame) register_buffer("canonical_frame", torch::ones({1}, torch::kInt64));
  if (config_.nno_presence) register_buffer("nno_presence", torch::ones({1}, torch::kInt64));
}

namespace {

// Rotates the (x, y) components at `column` of every row of x (N x F) by quadrant[row] x 90
// degrees counter-clockwise (times `sign`): exact, a permutation with sign changes.
torch::Tensor RotateColumns(const torch::Tensor& x, const torch::Tensor& quadrant, int sign,
                            std::initializer_list<int> columns) {
  const torch::Tensor c = torch::tensor({1.0f, 0.0f, -1.0f, 0.0f}).index_select(0, quadrant).unsqueeze(1);
  const torch::Tensor s = (torch::tensor({0.0f, 1.0f, 0.0f, -1.0f}) * float(sign)).index_select(0, quadrant).unsqueeze(1);
  std::vector<torch::Tensor> parts;
  int next = 0;
  for (int col : columns) {
    if (col > next) parts.push_back(x.slice(1, next, col));
    const torch::Tensor px = x.slice(1, col, col + 1), py = x.slice(1, col + 1, col + 2);
    parts.push_back(c * px - s * py);
    parts.push_back(s * px + c * py);
    next = col + 2;
  }
  if (next < x.size(1)) parts.push_back(x.slice(1, next, x.size(1)));
  return torch::cat(parts, 1);
}

}  // namespace

torch::Tensor DestinationQuadrant(const torch::Tensor& dx, const torch::Tensor& dy) {
  const torch::Tensor phi = torch::atan2(dy, dx);
  return torch::remainder(torch::floor((phi + (M_PI / 4 + 1e-3)) / (M_PI / 2)), 4.0).to(torch::kInt64);
}

std::pair<ObsBatch, torch::Tensor> PolicyNetImpl::ToCanonical(const ObsBatch& batch) const {
  namespace ef = core::entity_feature;
  // The destination is ego[0..2] + ego[3..5].
  const torch::Tensor quadrant = DestinationQuadrant(batch.ego.select(1, 0) + batch.ego.select(1, 3),
                                                     batch.ego.select(1, 1) + batch.ego.select(1, 4));
  ObsBatch out = batch;
  out.ego = RotateColumns(batch.ego, quadrant, -1, {0, 3, 6});
  if (batch.entities.size(0) > 0) {
    const torch::Tensor q = quadrant.index_select(0, batch.entity_agent);
    torch::Tensor e = RotateColumns(batch.entities, q, -1,
                                    {ef::kRelativePosition, ef::kRelativeVelocity, ef::kAxis});
    // A cylinder's axis has no sign: the rotated frame's x-axis bar would otherwise show as
    // -x in two quadrants. Sign chosen so the first nonzero component is positive.
    const torch::Tensor axis = e.slice(1, ef::kAxis, ef::kAxis + 3);
    const torch::Tensor ax = axis.select(1, 0), ay = axis.select(1, 1), az = axis.select(1, 2);
    const torch::Tensor flip = (ax < 0) | ((ax == 0) & (ay < 0)) | ((ax == 0) & (ay == 0) & (az < 0));
    const torch::Tensor sign = 1.0 - 2.0 * flip.to(torch::kFloat32).unsqueeze(1);
    out.entities = torch::cat({e.slice(1, 0, ef::kAxis), axis * sign, e.slice(1, ef::kAxis + 3, e.size(1))}, 1);
  }
  return {out, quadrant};
}

void PolicyNetImpl::UpdateNormalizer(const ObsBatch& batch) {
  torch::NoGradGuard no_grad;
  // The statistics of what the layers see: the canonical frame's features, when it is on.
  const ObsBatch seen = config_.canonical_frame ? ToCanonical(batch).first : batch;
  Merge(ego_mean_, ego_var_, ego_count_, seen.ego);
  Merge(ent_mean_, ent_var_, ent_count_, seen.entities);
}

torch::Tensor PolicyNetImpl::NormEgo(const torch::Tensor& ego) const {
  const auto mean = ego_mean_.to(torch::kFloat32);
  const auto std = (ego_var_ + 1e-8).sqrt().to(torch::kFloat32);
  return ((ego - mean) / std).clamp(-kClip, kClip);
}

torch::Tensor PolicyNetImpl::NormEntities(const torch::Tensor& entities) const {
  const auto mean = ent_mean_.to(torch::kFloat32);
  const auto std = (ent_var_ + 1e-8).sqrt().to(torch::kFloat32);
  return ((entities - mean) / std).clamp(-kClip, kClip);
}

torch::Tensor PolicyNetImpl::Embed(const ObsBatch& batch) { return Pool(batch, NormEgo(batch.ego)); }

torch::Tensor PolicyNetImpl::Pool(const ObsBatch& batch, const torch::Tensor& ego) {
  const torch::Tensor ent = NormEntities(batch.entities);
  const torch::Tensor own = ego.index_select(0, batch.entity_agent).slice(1, 3, 3 + kOwnState);
  return PoolSets(phi_->forward(torch::cat({own, ent}, 1)), batch.entity_agent, batch.counts, batch.size());
}

torch::Tensor PolicyNetImpl::PoolSets(const torch::Tensor& h, const torch::Tensor& entity_row,
                                      const torch::Tensor& counts, std::int64_t rows) const {
  torch::Tensor pooled = torch::zeros({rows, config_.embedding});
  if (config_.pooling == Pooling::kMax) {
    // A row that sees nothing keeps the zero embedding (no -inf from an empty max).
    if (h.size(0) > 0) {
      const auto index = entity_row.unsqueeze(1).expand_as(h);
      pooled = pooled.scatter_reduce(0, index, h, "amax", /*include_self=*/false);
    }
  } else {
    pooled = pooled.index_add(0, entity_row, h);
    if (config_.pooling == Pooling::kMean) {
      // Empty sets: 0 / 1 = the zero embedding, never NaN.
      pooled = pooled / counts.clamp_min(1.0).unsqueeze(1);
    }
  }
  return pooled;
}

torch::Tensor PolicyNetImpl::Features(const ObsBatch& batch) {
  const torch::Tensor ego = NormEgo(batch.ego);
  if (config_.encoder == EncoderKind::kDeepSet) return torch::cat({ego, Pool(batch, ego)}, 1);
  // NNO: slot j of agent a holds its j-th nearest entity (entities arrive nearest first).
  const std::int64_t b = batch.size();
  const int k = config_.nno_k;
  const int width = NnoSlotFeatures(config_);
  torch::Tensor ent = NormEntities(batch.entities);
  if (config_.nno_presence) ent = torch::cat({ent, torch::ones({ent.size(0), 1})}, 1);
  torch::Tensor slots = torch::zeros({b * k, width});
  const std::int64_t e = batch.entities.size(0);
  if (e > 0) {
    // Rank of each entity within its agent: position minus the agent's first entity index.
    const torch::Tensor counts = batch.counts.to(torch::kInt64);
    const torch::Tensor starts = torch::cumsum(counts, 0) - counts;
    const torch::Tensor rank = torch::arange(e) - starts.index_select(0, batch.entity_agent);
    const torch::Tensor keep = rank < k;
    const torch::Tensor target = batch.entity_agent.masked_select(keep) * k + rank.masked_select(keep);
    slots = slots.index_copy(0, target, ent.index({keep}));
  }
  return torch::cat({ego, slots.view({b, k * width})}, 1);
}

std::pair<torch::Tensor, torch::Tensor> PolicyNetImpl::Forward(const ObsBatch& batch) {
  if (!config_.canonical_frame) {
    const torch::Tensor x = Features(batch);
    return {actor_->forward(x), critic_->forward(x).squeeze(1)};
  }
  const auto [canonical, quadrant] = ToCanonical(batch);
  const torch::Tensor x = Features(canonical);
  // The action back in the world frame; the value is a scalar.
  return {RotateColumns(actor_->forward(x), quadrant, +1, {0}), critic_->forward(x).squeeze(1)};
}

std::pair<torch::Tensor, torch::Tensor> PolicyNetImpl::Forward(const PolicyInputs& in) {
  // Views of the builder's buffers: inputs need no gradient, so nothing writes to them. A
  // buffer of another size than its shape (inputs built for another architecture) is refused.
  const auto view = [](const auto& v, std::initializer_list<std::int64_t> shape) {
    using T = typename std::decay_t<decltype(v)>::value_type;
    const torch::ScalarType type = c10::CppTypeToScalarType<T>::value;
    std::int64_t elements = 1;
    for (std::int64_t d : shape) elements *= d;
    if (static_cast<std::int64_t>(v.size()) != elements) {
      throw std::logic_error("PolicyNet::Forward: inputs of " + std::to_string(v.size()) +
                             " values for a tensor of " + std::to_string(elements));
    }
    return v.empty() ? torch::empty(shape, type) : torch::from_blob(const_cast<T*>(v.data()), shape, type);
  };
  const std::int64_t n = in.rows;
  torch::Tensor x;
  if (config_.encoder == EncoderKind::kDeepSet) {
    const auto e = static_cast<std::int64_t>(in.entity_row.size());
    const torch::Tensor h = phi_->forward(view(in.phi_in, {e, kOwnState + core::kEntityFeatures}));
    const torch::Tensor pooled = PoolSets(h, view(in.entity_row, {e}), view(in.counts, {n}), n);
    x = torch::cat({view(in.ego, {n, core::kEgoFeatures}), pooled}, 1);
  } else {
    x = view(in.nno_head, {n, HeadInput(config_)});
  }
  torch::Tensor mean = actor_->forward(x);
  if (config_.canonical_frame) mean = RotateColumns(mean, view(in.quadrant, {n}), +1, {0});
  return {mean, critic_->forward(x).squeeze(1)};
}

void SetComputeThreads(int threads) {
  torch::set_num_threads(threads);
  // Looked up at run time: Debian's BLAS alternative may be another library.
  using SetThreads = void (*)(int);
  if (auto set = reinterpret_cast<SetThreads>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"))) set(threads);
#ifdef __GLIBC__
  // Every minibatch frees and reallocates the same activation and gradient buffers (0.1-2 MB
  // each). glibc hands blocks that large back to the kernel (mmap, heap trimming), so each
  // minibatch page-faults them in again: DREAM's PPO update ran 3-4x slower for it
  // (learning_bench BM_PpoUpdate). Keeping freed memory in the heap avoids that; 32 MB is the
  // largest mmap threshold glibc accepts.
  static const bool tuned = [] {
    mallopt(M_MMAP_THRESHOLD, 32 << 20);
    mallopt(M_TRIM_THRESHOLD, 1 << 30);
    return true;
  }();
  (void)tuned;
#endif
}

torch::Tensor GaussianLogProb(const torch::Tensor& u, const torch::Tensor& mean,
                              const torch::Tensor& log_std) {
  const double log_sqrt_2pi = 0.5 * std::log(2.0 * M_PI);
  const torch::Tensor z = (u - mean) * torch::exp(-log_std);
  return (-0.5 * z.pow(2) - log_std - log_sqrt_2pi).sum(1);
}

std::string SerializePolicy(PolicyNet& net) {
  std::ostringstream bytes;
  torch::save(net, bytes);
  return bytes.str();
}

void SavePolicy(PolicyNet& net, const std::string& path) {
  // Serialised in memory first: LibTorch's file writer throws from its destructor when the
  // disk fills (std::terminate during unwinding); our writer checks every byte and fsyncs.
  io::WriteFileAtomically(path, SerializePolicy(net));
}

std::string PolicyNetImpl::provenance() const {
  if (!provenance_.defined()) return "";
  return std::string(reinterpret_cast<const char*>(provenance_.data_ptr<std::uint8_t>()),
                     static_cast<std::size_t>(provenance_.numel()));
}

void PolicyNetImpl::SetProvenance(const std::string& json) {
  torch::Tensor bytes = torch::empty({static_cast<std::int64_t>(json.size())}, torch::kUInt8);
  if (!json.empty()) std::memcpy(bytes.data_ptr<std::uint8_t>(), json.data(), json.size());
  if (!provenance_.defined()) {
    provenance_ = register_buffer("provenance", bytes);
  } else {
    provenance_.resize_({bytes.numel()});
    provenance_.copy_(bytes);
  }
}

namespace {

// The provenance record of a file, if it has one: JSON text of an object (the keys are
// provenance.h's; this only checks that it parses), else "".
std::string ReadProvenanceRecord(const std::string& path, const std::map<std::string, StoredTensor>& file) {
  const auto it = file.find("provenance");
  if (it == file.end()) return "";
  const StoredTensor& t = it->second;
  if (t.type != StoredType::kUInt8 || t.sizes.size() != 1) {
    throw io::ConfigError(path + ": provenance: expected a 1-D byte tensor, got " + ToString(t.type));
  }
  try {
    if (!nlohmann::json::parse(t.bytes).is_object()) throw std::runtime_error("not a JSON object");
  } catch (const std::exception& e) {
    throw io::ConfigError(path + ": provenance: value does not parse (" + e.what() + ")");
  }
  return t.bytes;
}

// An optional flag of the architecture, stored as a buffer only when on (so files written
// before it load unchanged): on when present, which it may only be as the int64 value 1.
bool ReadFlag(const std::string& path, const std::map<std::string, StoredTensor>& file,
              const char* name) {
  const auto it = file.find(name);
  if (it == file.end()) return false;
  const StoredTensor& t = it->second;
  if (t.sizes != std::vector<std::int64_t>{1} || t.type != StoredType::kInt64 ||
      Elements<std::int64_t>(t)[0] != 1) {
    throw io::ConfigError(path + ": " + name + ": expected the int64 value 1");
  }
  return true;
}

// The architecture record of a policy archive, every field range-checked (the ranges `train`
// accepts) before anything is allocated from it.
NetConfig ReadArchitecture(const std::string& path, const std::map<std::string, StoredTensor>& file,
                           const EncoderKind* expected) {
  const auto arch_it = file.find("arch");
  const auto arch_real_it = file.find("arch_real");
  if (arch_it == file.end() || arch_real_it == file.end()) {
    throw io::ConfigError(path + ": architecture: no record (not a vertiport policy file)");
  }
  const StoredTensor& arch_t = arch_it->second;
  const StoredTensor& arch_real_t = arch_real_it->second;
  if (arch_t.sizes.size() != 1 || arch_t.type != StoredType::kInt64 || arch_t.sizes[0] != 9) {
    throw io::ConfigError(path + ": architecture: expected 9 int64 values, got " +
                          std::to_string(arch_t.bytes.size() / ElementBytes(arch_t.type)) +
                          " of type " + ToString(arch_t.type));
  }
  if (arch_real_t.sizes.size() != 1 || arch_real_t.type != StoredType::kFloat64 ||
      arch_real_t.sizes[0] != 2) {
    throw io::ConfigError(path + ": arch_real: expected 2 float64 values, got " +
                          std::to_string(arch_real_t.bytes.size() / ElementBytes(arch_real_t.type)));
  }
  const std::vector<std::int64_t> arch = Elements<std::int64_t>(arch_t);
  const std::vector<double> arch_real = Elements<double>(arch_real_t);
  if (arch[0] != kFileVersion) {
    throw io::ConfigError(path + ": architecture.version: value " + std::to_string(arch[0]) +
                          " is not supported (1)");
  }
  // The same ranges as LoadTrainConfig.
  NetConfig c;
  c.encoder = static_cast<EncoderKind>(ArchField(path, arch, 1, "encoder", 0, 1));
  c.pooling = static_cast<Pooling>(ArchField(path, arch, 2, "pooling", 0, 2));
  c.hidden1 = static_cast<int>(ArchField(path, arch, 3, "hidden1", 1, 4096));
  c.hidden2 = static_cast<int>(ArchField(path, arch, 4, "hidden2", 1, 4096));
  c.embedding = static_cast<int>(ArchField(path, arch, 5, "embedding", 1, 1024));
  c.nno_k = static_cast<int>(ArchField(path, arch, 6, "nno_k", 1, 64));
  c.sensing_range = arch_real[0];
  c.init_log_std = arch_real[1];
  if (!(std::isfinite(c.sensing_range) && c.sensing_range > 0.0 && c.sensing_range <= 1e4)) {
    throw io::ConfigError(path + ": architecture.sensing_range: value " +
                          std::to_string(c.sensing_range) + " must be in (0, 1e4] m");
  }
  if (!std::isfinite(c.init_log_std)) {
    throw io::ConfigError(path + ": architecture.init_log_std: value must be finite");
  }
  c.canonical_frame = ReadFlag(path, file, "canonical_frame");
  c.nno_presence = ReadFlag(path, file, "nno_presence");
  if (c.nno_presence && c.encoder != EncoderKind::kNno) {
    throw io::ConfigError(path + ": nno_presence: set in a " + std::string(ToString(c.encoder)) +
                          " policy (NNO only)");
  }
  if (expected && *expected != c.encoder) {
    throw io::ConfigError(path + ": is a " + ToString(c.encoder) + " policy, not a " +
                          ToString(*expected) + " policy");
  }
  if (arch[7] != core::kEgoFeatures || arch[8] != core::kEntityFeatures) {
    throw io::ConfigError(path + ": trained for observations of " + std::to_string(arch[7]) +
                          " ego / " + std::to_string(arch[8]) + " entity features; this build has " +
                          std::to_string(core::kEgoFeatures) + " / " +
                          std::to_string(core::kEntityFeatures));
  }
  return c;
}

// Copies every parameter and buffer of `net` from `file` after checking all of them: the same
// set of names, each tensor's shape and type, finite values, no negative variance or count.
// Nothing is written into `net` unless every check passes.
void CopyTensors(const std::string& path, const std::map<std::string, StoredTensor>& file, PolicyNet& net) {
  std::vector<std::pair<std::string, torch::Tensor>> tensors;
  for (const auto& p : net->named_parameters()) tensors.emplace_back(p.key(), p.value());
  for (const auto& p : net->named_buffers()) tensors.emplace_back(p.key(), p.value());
  if (file.size() != tensors.size()) {
    for (const auto& [name, t] : file) {
      if (std::none_of(tensors.begin(), tensors.end(), [&name = name](const auto& p) { return p.first == name; })) {
        throw io::ConfigError(path + ": " + name + ": not a tensor of this architecture");
      }
    }
  }
  std::vector<std::pair<torch::Tensor, const StoredTensor*>> copies;
  for (auto& [name, tensor] : tensors) {
    const auto it = file.find(name);
    if (it == file.end()) throw io::ConfigError(path + ": " + name + ": missing");
    const StoredTensor& got = it->second;
    if (got.sizes != tensor.sizes().vec() || got.type != TypeOf(tensor)) {
      throw io::ConfigError(path + ": " + name + ": shape " + c10::str(c10::IntArrayRef(got.sizes)) +
                            " of " + ToString(got.type) + ", the architecture needs " +
                            c10::str(tensor.sizes()) + " of " + ToString(TypeOf(tensor)));
    }
    if (!AllFinite(got)) throw io::ConfigError(path + ": " + name + ": holds NaN or infinite values");
    copies.emplace_back(tensor, &got);
  }
  for (const char* var : {"ego_var", "ent_var", "ego_count", "ent_count"}) {
    if (AnyNegative(file.at(var))) {
      throw io::ConfigError(path + ": " + var + ": holds negative values (a variance or count)");
    }
  }
  torch::NoGradGuard no_grad;
  for (auto& [tensor, got] : copies) {
    // Same sizes and type as a contiguous CPU tensor: the bytes are its elements.
    TORCH_INTERNAL_ASSERT(tensor.is_contiguous());
    if (!got->bytes.empty()) std::memcpy(tensor.data_ptr(), got->bytes.data(), got->bytes.size());
  }
}

}  // namespace

PolicyNet LoadPolicy(const std::string& path, const EncoderKind* expected) {
  if (!std::filesystem::is_regular_file(path)) {
    throw io::ConfigError(path + ": policy file not found");
  }
  // Our own reader: no byte of the file reaches LibTorch's deserialiser (policy_file.h).
  const std::map<std::string, StoredTensor> file = ReadPolicyTensors(path);
  // Read the architecture first, then build the matching net and copy every tensor in.
  PolicyNet net(ReadArchitecture(path, file, expected));
  const std::string provenance = ReadProvenanceRecord(path, file);
  if (!provenance.empty()) net->SetProvenance(provenance);
  CopyTensors(path, file, net);
  return net;
}

void LoadPolicyState(const std::string& where, const std::string& bytes, PolicyNet& net) {
  const std::map<std::string, StoredTensor> file = ReadArchiveTensors(where, bytes);
  const NetConfig& want = net->config();
  const NetConfig got = ReadArchitecture(where, file, &want.encoder);
  // The net was built from the training config: the file must be of that architecture.
  auto same = [&](const char* field, double a, double b) {
    if (a != b) {
      throw io::ConfigError(where + ": architecture." + field + ": value " + io::Format("%g", a) +
                            " differs from the training config's " + io::Format("%g", b));
    }
  };
  same("hidden1", got.hidden1, want.hidden1);
  same("hidden2", got.hidden2, want.hidden2);
  if (want.encoder == EncoderKind::kDeepSet) {
    same("pooling", double(got.pooling), double(want.pooling));
    same("embedding", got.embedding, want.embedding);
  } else {
    same("nno_k", got.nno_k, want.nno_k);
    same("nno_presence", got.nno_presence, want.nno_presence);
  }
  same("sensing_range", got.sensing_range, want.sensing_range);
  same("canonical_frame", got.canonical_frame, want.canonical_frame);
  const std::string provenance = ReadProvenanceRecord(where, file);
  if (!provenance.empty()) net->SetProvenance(provenance);
  CopyTensors(where, file, net);
}

}  // namespace vp::learning
