#include "learning/checkpoint.h"

#include "base/byte_io.h"
#include "base/format.h"
#include "learning/policy_file.h"

#include <nlohmann/json.hpp>

#include <cstring>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

namespace vp::learning {
namespace {

// state.json: 2 added schema_version itself.
constexpr int kStateSchema = 2;
// Fields of a learning curve row in state.json.
constexpr std::size_t kCurveFields = 14;


// The files of a checkpoint directory (see SaveCheckpoint).
const char* const kCheckpointFiles[] = {"model.pt", "optimizer.pt", "critic_optimizer.pt", "state.json"};

// The Adam optimiser's state as named tensors in the policy files' archive format (a module of
// buffers, written by torch::save, read back by our own reader; no byte of a checkpoint reaches
// LibTorch's unpickler):
//   format   int64 [3]: version, number of parameters, amsgrad (0/1)
//   options  float64 [5]: lr, beta1, beta2, eps, weight_decay
//   step_<i>, exp_avg_<i>, exp_avg_sq_<i> (and max_exp_avg_sq_<i> with amsgrad) for each
//   parameter i (the optimiser's order) that has state; step int64 [1], the others the
//   parameter's shape and type.
constexpr std::int64_t kAdamFormat = 1;

std::string SerializeAdam(const ShardedAdam& opt) {
  const torch::optim::AdamOptions& o = opt.options();
  auto m = std::make_shared<torch::nn::Module>();
  const std::vector<torch::Tensor>& params = opt.params();
  m->register_buffer("format", torch::tensor({kAdamFormat, static_cast<std::int64_t>(params.size()),
                                              std::int64_t(o.amsgrad() ? 1 : 0)}));
  m->register_buffer("options", torch::tensor({o.lr(), std::get<0>(o.betas()), std::get<1>(o.betas()),
                                               o.eps(), o.weight_decay()}, torch::kFloat64));
  for (std::size_t i = 0; i < params.size(); ++i) {
    const torch::optim::AdamParamState* st = opt.StateOf(i);
    if (!st) continue;  // no step taken for this parameter yet
    const std::string n = std::to_string(i);
    m->register_buffer("step_" + n, torch::tensor({static_cast<std::int64_t>(st->step())}));
    m->register_buffer("exp_avg_" + n, st->exp_avg().contiguous());
    m->register_buffer("exp_avg_sq_" + n, st->exp_avg_sq().contiguous());
    if (st->max_exp_avg_sq().defined()) m->register_buffer("max_exp_avg_sq_" + n, st->max_exp_avg_sq().contiguous());
  }
  std::ostringstream bytes;
  torch::save(m, bytes);
  return bytes.str();
}

// Restores SerializeAdam's file (`where` names it) into a freshly built `opt` of the same
// parameters, every tensor's shape, type and values checked before anything is allocated or set.
void RestoreAdam(const std::string& where, const std::string& bytes, ShardedAdam& opt) {
  const std::map<std::string, StoredTensor> file = ReadArchiveTensors(where, bytes);
  auto fail = [&where](const std::string& tensor, const std::string& what) {
    throw io::ConfigError(where + ": " + tensor + ": " + what);
  };
  std::set<std::string> used;  // names of the file this state has a place for
  auto get = [&](const std::string& name, StoredType type, const std::vector<std::int64_t>& sizes) -> const StoredTensor* {
    const auto it = file.find(name);
    if (it == file.end()) return nullptr;
    used.insert(name);
    const StoredTensor& t = it->second;
    if (t.type != type || t.sizes != sizes) {
      fail(name, "shape " + c10::str(c10::IntArrayRef(t.sizes)) + " of " + ToString(t.type) + ", expected " +
                     c10::str(c10::IntArrayRef(sizes)) + " of " + ToString(type));
    }
    if (!AllFinite(t)) fail(name, "holds NaN or infinite values");
    return &t;
  };
  const std::vector<torch::Tensor>& params = opt.params();
  const StoredTensor* format = get("format", StoredType::kInt64, {3});
  if (!format) fail("format", "missing (not an optimiser state of this version; start a new run)");
  const std::vector<std::int64_t> f = Elements<std::int64_t>(*format);
  if (f[0] != kAdamFormat) fail("format", "version " + std::to_string(f[0]) + " is not supported (1)");
  if (f[1] != static_cast<std::int64_t>(params.size())) {
    fail("format", "value " + std::to_string(f[1]) + " parameters; the training config's net has " +
                       std::to_string(params.size()));
  }
  if (f[2] != 0 && f[2] != 1) fail("format", "amsgrad value " + std::to_string(f[2]) + " is not 0 or 1");
  const bool amsgrad = f[2] == 1;
  const StoredTensor* options = get("options", StoredType::kFloat64, {5});
  if (!options) fail("options", "missing");
  const std::vector<double> o = Elements<double>(*options);
  if (o[0] < 0.0) fail("options", "lr value " + io::Format("%g", o[0]) + " is negative");
  for (int b : {1, 2}) {
    if (o[b] < 0.0 || o[b] >= 1.0) {
      fail("options", "beta" + std::to_string(b) + " value " + io::Format("%g", o[b]) + " must be in [0, 1)");
    }
  }
  if (o[3] <= 0.0) fail("options", "eps value " + io::Format("%g", o[3]) + " must be > 0");
  if (o[4] < 0.0) fail("options", "weight_decay value " + io::Format("%g", o[4]) + " is negative");

  struct Entry {
    std::size_t param;
    std::int64_t step;
    const StoredTensor *exp_avg, *exp_avg_sq, *max_exp_avg_sq;
  };
  std::vector<Entry> entries;
  for (std::size_t i = 0; i < params.size(); ++i) {
    const std::string n = std::to_string(i);
    const std::vector<std::int64_t> shape = params[i].sizes().vec();
    const StoredType type = StoredType::kFloat32;
    if (params[i].scalar_type() != torch::kFloat32) throw std::logic_error("optimiser parameter not float32");
    const StoredTensor* step = get("step_" + n, StoredType::kInt64, {1});
    Entry e{i, 0, get("exp_avg_" + n, type, shape), get("exp_avg_sq_" + n, type, shape),
            get("max_exp_avg_sq_" + n, type, shape)};
    const int present = (step != nullptr) + (e.exp_avg != nullptr) + (e.exp_avg_sq != nullptr);
    if (present == 0 && !e.max_exp_avg_sq) continue;
    if (present != 3) fail("step_" + n, "parameter " + n + "'s state is incomplete (needs step, exp_avg, exp_avg_sq)");
    if (amsgrad != (e.max_exp_avg_sq != nullptr)) {
      fail("max_exp_avg_sq_" + n, amsgrad ? "missing (amsgrad)" : "present without amsgrad");
    }
    e.step = Elements<std::int64_t>(*step)[0];
    // Bias correction divides by 1 - beta^step: step 0 is a division by zero.
    if (e.step < 1 || e.step > (std::int64_t(1) << 53)) {
      fail("step_" + n, "value " + std::to_string(e.step) + " must be in [1, 2^53]");
    }
    if (AnyNegative(*e.exp_avg_sq)) fail("exp_avg_sq_" + n, "holds negative values (a second moment)");
    if (e.max_exp_avg_sq && AnyNegative(*e.max_exp_avg_sq)) {
      fail("max_exp_avg_sq_" + n, "holds negative values (a second moment)");
    }
    entries.push_back(e);
  }
  if (file.size() != used.size()) {
    for (const auto& [name, t] : file) {
      if (!used.count(name)) fail(name, "not a tensor of this optimiser's state");
    }
  }
  // Every check passed: set the state (the optimiser is fresh) and the options it was saved with.
  auto tensor = [](const StoredTensor& t) {
    torch::Tensor out = torch::empty(t.sizes, torch::kFloat32);
    if (!t.bytes.empty()) std::memcpy(out.data_ptr(), t.bytes.data(), t.bytes.size());
    return out;
  };
  std::vector<std::unique_ptr<torch::optim::AdamParamState>> states(params.size());
  for (const Entry& e : entries) {
    auto st = std::make_unique<torch::optim::AdamParamState>();
    st->step(e.step);
    st->exp_avg(tensor(*e.exp_avg));
    st->exp_avg_sq(tensor(*e.exp_avg_sq));
    if (e.max_exp_avg_sq) st->max_exp_avg_sq(tensor(*e.max_exp_avg_sq));
    states[e.param] = std::move(st);
  }
  opt.SetStates(std::move(states));
  torch::optim::AdamOptions saved = opt.options();
  saved.lr(o[0]).betas({o[1], o[2]}).eps(o[3]).weight_decay(o[4]).amsgrad(amsgrad);
  opt.SetOptions(saved);
}

std::string StateJson(const core::Rng& rng, const TrainerState& st) {
  nlohmann::json j;
  j["schema_version"] = kStateSchema;
  j["iteration"] = st.iteration;
  j["env_steps"] = st.env_steps;
  j["agent_steps"] = st.agent_steps;
  j["wall_time_s"] = st.wall_time_s;
  nlohmann::json rs = nlohmann::json::array();
  for (int i = 0; i < 4; ++i) rs.push_back(std::to_string(rng.state()[i]));
  j["rng"] = rs;
  nlohmann::json curve = nlohmann::json::array();
  for (const CurveRow& r : st.curve) {
    curve.push_back({r.env_steps, r.agent_steps, r.mean_episode_reward, r.success_rate,
                     r.collision_rate, r.timeout_rate, r.approx_kl, r.clip_fraction,
                     r.explained_variance, r.entropy, r.learning_rate, r.epochs, r.start_radius,
                     r.wall_time_s});
  }
  j["curve"] = curve;
  // Exact doubles: a resumed run scales rewards exactly as the uninterrupted one.
  j["dagger_rounds"] = st.dagger_rounds;
  j["earlier_phases"] = st.earlier_phases;
  j["curriculum_radius"] = io::Format("%a", st.curriculum_radius);
  j["return_moments"] = {io::Format("%a", st.return_moments.mean), io::Format("%a", st.return_moments.var),
                         io::Format("%a", st.return_moments.count)};
  return j.dump() + "\n";
}


void RestoreState(const io::NamedFiles& files, const std::string& where, PolicyNet& net, ShardedAdam& opt,
                  ShardedAdam& critic_opt, core::Rng* rng, TrainerState* st) {
  auto fail = [](const std::string& at, const std::string& what) {
    throw io::ConfigError(at + ": " + what);
  };
  auto find = [&](const char* name) -> const std::string& {
    for (const auto& f : files) {
      if (f.first == name) return f.second;
    }
    throw io::ConfigError(where + ": checkpoint: file " + name + " missing");
  };
  // Our own readers, every shape and value checked before it is used (no byte of a
  // checkpoint reaches LibTorch's unpickler, which trusts its input).
  LoadPolicyState(where + "/model.pt", find("model.pt"), net);
  RestoreAdam(where + "/optimizer.pt", find("optimizer.pt"), opt);
  RestoreAdam(where + "/critic_optimizer.pt", find("critic_optimizer.pt"), critic_opt);
  const std::string state_path = where + "/state.json";
  try {
    const nlohmann::json j = nlohmann::json::parse(find("state.json"));
    // Version 1 files have no schema_version; they read as version 2 does.
    const int schema = j.value("schema_version", 1);
    if (schema < 1 || schema > kStateSchema) {
      fail(state_path, "schema_version: value " + std::to_string(schema) + " is not supported (this build reads 1-" +
                           std::to_string(kStateSchema) + ")");
    }
    st->iteration = j.at("iteration").get<int>();
    st->env_steps = j.at("env_steps").get<std::int64_t>();
    st->agent_steps = j.at("agent_steps").get<std::int64_t>();
    st->wall_time_s = j.at("wall_time_s").get<double>();
    std::uint64_t s[4];
    for (int i = 0; i < 4; ++i) s[i] = std::stoull(j.at("rng").at(i).get<std::string>());
    rng->set_state(s);
    st->curve.clear();
    for (const auto& r : j.at("curve")) {
      if (r.size() != kCurveFields) throw std::runtime_error("curve row of " + std::to_string(r.size()) + " fields");
      CurveRow c;
      c.env_steps = r.at(0).get<std::int64_t>();
      c.agent_steps = r.at(1).get<std::int64_t>();
      double* d[] = {&c.mean_episode_reward, &c.success_rate, &c.collision_rate, &c.timeout_rate,
                     &c.approx_kl, &c.clip_fraction, &c.explained_variance, &c.entropy,
                     &c.learning_rate};
      for (int k = 0; k < 9; ++k) *d[k] = r.at(2 + k).get<double>();
      c.epochs = r.at(11).get<int>();
      c.start_radius = r.at(12).get<double>();
      c.wall_time_s = r.at(13).get<double>();
      st->curve.push_back(c);
    }
    st->dagger_rounds = j.value("dagger_rounds", 0);
    st->earlier_phases = j.value("earlier_phases", nlohmann::json::array());
    if (!st->earlier_phases.is_array()) throw std::runtime_error("earlier_phases is not a list");
    st->curriculum_radius = std::strtod(j.at("curriculum_radius").get<std::string>().c_str(), nullptr);
    if (!(st->curriculum_radius >= 0.0 && st->curriculum_radius <= 1e4)) {
      throw std::runtime_error("curriculum_radius " + std::to_string(st->curriculum_radius));
    }
    const auto& m = j.at("return_moments");
    st->return_moments.mean = std::strtod(m.at(0).get<std::string>().c_str(), nullptr);
    st->return_moments.var = std::strtod(m.at(1).get<std::string>().c_str(), nullptr);
    st->return_moments.count = std::strtod(m.at(2).get<std::string>().c_str(), nullptr);
  } catch (const std::exception& e) {
    fail(state_path, std::string("state: malformed (") + e.what() + ")");
  }
}

// The DAgger data kept between rounds, as a checkpoint file.
constexpr char kDaggerMagic[] = "VPDAGGR1";

std::string SerializeDemoSet(const DemoSet& d) {
  io::ByteWriter out;
  out.PutRaw(kDaggerMagic);
  out.PutVector(d.obs.agent_uav);
  out.PutVector(d.obs.ego);
  out.PutVector(d.obs.entity_offset);
  out.PutVector(d.obs.entities);
  out.PutVector(d.actions);
  return out.Take();
}

DemoSet ParseDemoSet(const std::string& bytes, const std::string& where) {
  io::ByteReader in(bytes, where);
  if (in.GetRaw(8, "magic") != kDaggerMagic) in.Fail("not a DAgger data file");
  DemoSet d;
  d.obs.agent_uav = in.GetVector<int>("agent_uav");
  d.obs.ego = in.GetVector<float>("ego");
  d.obs.entity_offset = in.GetVector<int>("entity_offset");
  d.obs.entities = in.GetVector<float>("entities");
  d.actions = in.GetVector<float>("actions");
  d.obs.num_agents = static_cast<int>(d.obs.agent_uav.size());
  const std::size_t n = d.obs.agent_uav.size();
  bool ok = in.AtEnd() && d.obs.ego.size() == n * core::kEgoFeatures && d.actions.size() == 3 * n &&
            d.obs.entity_offset.size() == n + 1 && d.obs.entity_offset.front() == 0 &&
            std::size_t(d.obs.entity_offset.back()) * core::kEntityFeatures == d.obs.entities.size();
  for (std::size_t a = 0; ok && a < n; ++a) ok = d.obs.entity_offset[a] <= d.obs.entity_offset[a + 1];
  if (!ok) in.Fail("DAgger data: inconsistent sizes");
  return d;
}

constexpr const char* kDaggerDataFile = "dagger_data.bin";
}  // namespace

std::string CurveCsv(const std::vector<CurveRow>& curve) {
  std::ostringstream out;
  out << "env_steps,agent_steps,mean_episode_reward,success_rate,collision_rate,timeout_rate,"
         "approx_kl,clip_fraction,explained_variance,entropy,learning_rate,epochs,start_radius,"
         "wall_time_s\n";
  for (const CurveRow& r : curve) {
    out << io::Format("%lld,%lld,%.3f,%.5f,%.5f,%.5f,%.6f,%.4f,%.4f,%.4f,%.3g,%d,%.4g,%.2f\n",
                      (long long)r.env_steps, (long long)r.agent_steps, r.mean_episode_reward,
                      r.success_rate, r.collision_rate, r.timeout_rate, r.approx_kl,
                      r.clip_fraction, r.explained_variance, r.entropy, r.learning_rate, r.epochs,
                      r.start_radius, r.wall_time_s);
  }
  return out.str();
}

// A checkpoint is a directory OUT/checkpoints/<iteration>/ holding the trainer's files and the
// manifest OUT/checkpoint.json, written last, that names it with every file's size and CRC-32
// (io::ManifestedDirectory: a kill at any instruction leaves a complete checkpoint named).
io::ManifestedDirectory Checkpoints(const std::string& dir) {
  return io::ManifestedDirectory(dir, {"checkpoint.json", "checkpoints", "iteration", 8});
}

io::NamedFiles CheckpointFiles(const TrainerParts& p) {
  io::NamedFiles files = {{kCheckpointFiles[0], SerializePolicy(p.net)},
                          {kCheckpointFiles[1], SerializeAdam(p.opt)},
                          {kCheckpointFiles[2], SerializeAdam(p.critic_opt)},
                          {kCheckpointFiles[3], StateJson(p.rng, p.state)}};
  if (p.dagger_data.size() > 0) files.emplace_back(kDaggerDataFile, SerializeDemoSet(p.dagger_data));
  return files;
}

void RestoreCheckpoint(const io::NamedFiles& files, const std::string& where, const TrainerParts& p) {
  RestoreState(files, where, p.net, p.opt, p.critic_opt, &p.rng, &p.state);
  p.dagger_data = DemoSet();
  p.dagger_data.obs.Clear();
  for (const auto& [name, bytes] : files) {
    if (name == kDaggerDataFile) p.dagger_data = ParseDemoSet(bytes, where + "/" + kDaggerDataFile);
  }
}

}  // namespace vp::learning
