#include "learning/fedavg.h"

#include "base/byte_io.h"
#include "base/crc32.h"
#include "base/moments.h"
#include "learning/policy_net.h"

#include <cstring>
#include <stdexcept>

namespace vp::learning {
namespace {

using Moments = PolicyParameters::Moments;

// Feature k of `m` as one scalar's moments.
io::Moments Feature(const Moments& m, std::size_t k) { return {m.mean[k], m.var[k], m.count}; }

}  // namespace

Moments Combine(const Moments& a, const Moments& b) {
  if (b.count <= 0.0) return a;
  if (a.count <= 0.0) return b;
  Moments out = a;
  for (std::size_t k = 0; k < a.mean.size(); ++k) {
    const io::Moments merged = io::MergeMoments(Feature(a, k), Feature(b, k));
    out.mean[k] = merged.mean;
    out.var[k] = merged.var;
  }
  out.count = a.count + b.count;
  return out;
}

Moments Remove(const Moments& whole, const Moments& part) {
  Moments rest;
  rest.mean.assign(whole.mean.size(), 0.0);
  rest.var.assign(whole.var.size(), 0.0);
  if (whole.count - part.count <= 0.0) return rest;
  if (part.count <= 0.0) return whole;
  for (std::size_t k = 0; k < whole.mean.size(); ++k) {
    const io::Moments r = io::RemoveMoments(Feature(whole, k), Feature(part, k));
    rest.mean[k] = r.mean;
    rest.var[k] = r.var;
  }
  rest.count = whole.count - part.count;
  return rest;
}

PolicyParameters Average(const PolicyParameters& global, const std::vector<ClientUpdate>& updates,
                         Weighting weighting) {
  if (updates.empty()) return global;
  double total = 0.0;
  for (const ClientUpdate& u : updates) total += weighting == Weighting::kSamples ? u.samples : 1.0;
  if (!(total > 0.0)) {
    throw std::invalid_argument("federated average: the updates hold no samples to weight by");
  }
  PolicyParameters out = global;
  std::vector<double> sum(global.weights.size(), 0.0);
  for (const ClientUpdate& u : updates) {
    if (u.params.weights.size() != sum.size()) {
      throw std::invalid_argument("federated average: an update of " + std::to_string(u.params.weights.size()) +
                                  " weights for a model of " + std::to_string(sum.size()));
    }
    const double w = (weighting == Weighting::kSamples ? u.samples : 1.0) / total;
    for (std::size_t k = 0; k < sum.size(); ++k) sum[k] += w * u.params.weights[k];
  }
  for (std::size_t k = 0; k < sum.size(); ++k) out.weights[k] = static_cast<float>(sum[k]);
  if (updates.size() == 1) {  // the same merge, without the rounding of taking it apart
    out.ego = updates[0].params.ego;
    out.entities = updates[0].params.entities;
    return out;
  }
  // Each client's statistics are the global ones plus its own data: merge what each added.
  for (const ClientUpdate& u : updates) {
    out.ego = Combine(out.ego, Remove(u.params.ego, global.ego));
    out.entities = Combine(out.entities, Remove(u.params.entities, global.entities));
  }
  return out;
}

PolicyParameters FlatParameters(PolicyNet& net) {
  PolicyParameters p;
  for (const auto& t : net->parameters()) {
    const torch::Tensor c = t.detach().to(torch::kFloat32).contiguous();
    p.weights.insert(p.weights.end(), c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
  }
  auto buffers = net->named_buffers();
  auto doubles = [&](const char* name) {
    const torch::Tensor c = buffers[name].contiguous();
    return std::vector<double>(c.data_ptr<double>(), c.data_ptr<double>() + c.numel());
  };
  p.ego = {doubles("ego_mean"), doubles("ego_var"), doubles("ego_count").at(0)};
  p.entities = {doubles("ent_mean"), doubles("ent_var"), doubles("ent_count").at(0)};
  return p;
}

void SetFlatParameters(const PolicyParameters& p, PolicyNet& net) {
  torch::NoGradGuard no_grad;
  std::size_t offset = 0;
  auto params = net->parameters();
  std::size_t total = 0;
  for (const auto& t : params) total += static_cast<std::size_t>(t.numel());
  if (p.weights.size() != total) {
    throw std::invalid_argument("parameters: " + std::to_string(p.weights.size()) + " weights for a net of " +
                                std::to_string(total));
  }
  for (auto& t : params) {
    const std::int64_t n = t.numel();
    t.copy_(torch::from_blob(const_cast<float*>(p.weights.data() + offset), t.sizes()));
    offset += static_cast<std::size_t>(n);
  }
  auto buffers = net->named_buffers();
  auto put = [&](const char* name, const std::vector<double>& v) {
    torch::Tensor& b = buffers[name];
    if (static_cast<std::int64_t>(v.size()) != b.numel()) {
      throw std::invalid_argument(std::string("parameters: ") + name + " of " + std::to_string(v.size()) +
                                  " values for " + std::to_string(b.numel()));
    }
    b.copy_(torch::from_blob(const_cast<double*>(v.data()), b.sizes(), torch::kFloat64));
  };
  put("ego_mean", p.ego.mean);
  put("ego_var", p.ego.var);
  put("ego_count", {p.ego.count});
  put("ent_mean", p.entities.mean);
  put("ent_var", p.entities.var);
  put("ent_count", {p.entities.count});
}

namespace {
constexpr char kMagic[] = "VPFEDAV1";
constexpr const char* kWhere = "federated message";
}  // namespace

std::string Pack(const ClientUpdate& u) {
  io::ByteWriter out;
  out.PutRaw(kMagic);
  out.Put(u.samples);
  out.PutVector(u.params.weights);
  for (const Moments* m : {&u.params.ego, &u.params.entities}) {
    out.Put(m->count);
    out.PutVector(m->mean);
    out.PutVector(m->var);
  }
  out.Put<std::uint32_t>(io::Crc32(out.bytes()));
  return out.Take();
}

ClientUpdate Unpack(const std::string& bytes) {
  const std::size_t magic = sizeof(kMagic) - 1;
  if (bytes.size() < magic + 4 || bytes.compare(0, magic, kMagic) != 0) {
    throw io::ConfigError(std::string(kWhere) + ": not a model update");
  }
  std::uint32_t crc;
  std::memcpy(&crc, bytes.data() + bytes.size() - 4, 4);
  const std::string_view body(bytes.data(), bytes.size() - 4);
  if (io::Crc32(reinterpret_cast<const unsigned char*>(body.data()), body.size()) != crc) throw io::ConfigError(std::string(kWhere) + ": CRC-32 mismatch");
  io::ByteReader in(body, kWhere);
  in.GetRaw(magic, "magic");
  ClientUpdate u;
  u.samples = in.Get<double>("samples");
  u.params.weights = in.GetVector<float>("weights");
  for (Moments* m : {&u.params.ego, &u.params.entities}) {
    m->count = in.Get<double>("count");
    m->mean = in.GetVector<double>("mean");
    m->var = in.GetVector<double>("var");
  }
  if (!in.AtEnd()) in.Fail("trailing bytes");
  return u;
}

}  // namespace vp::learning
