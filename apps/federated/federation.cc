#include "apps/federated/federation.h"

#include "apps/ranks/ranks.h"
#include "base/atomic_file.h"
#include "base/config_reader.h"
#include "base/crc32.h"
#include "base/format.h"
#include "base/manifested_directory.h"
#include "base/rng.h"
#include "core/scenario.h"


#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <numeric>
#include <optional>
#include <sstream>

namespace vp::federated {
namespace {

namespace fs = std::filesystem;
using Moments = learning::PolicyParameters::Moments;

std::string Resolve(const std::string& base_file, const std::string& path) {
  if (path.empty() || fs::path(path).is_absolute()) return path;
  return (fs::path(base_file).parent_path() / path).lexically_normal().string();
}

}  // namespace

Federation LoadFederation(const std::string& path) {
  using io::Bound;
  io::MapReader r(io::LoadYamlFile(path), path);
  Federation f;
  f.file = path;
  r.Read("train_config", &f.train_config);
  f.train_config = Resolve(path, f.train_config);
  r.Read("algo", &f.algo);
  if (f.algo != "dream" && f.algo != "nno") r.Fail("algo", "value '" + f.algo + "' must be dream or nno");
  r.Read("init_policy", &f.init_policy);
  f.init_policy = Resolve(path, f.init_policy);
  r.Read("seed", &f.seed);
  r.Require("rounds", &f.rounds, 0, 100000);
  r.Require("local_iterations", &f.local_iterations, 1, 100000);
  std::string local = "ppo";
  r.Read("local_training", &local);
  if (local == "ppo") {
    f.local_training = Federation::LocalTraining::kPpo;
  } else if (local == "dagger") {
    f.local_training = Federation::LocalTraining::kDagger;
  } else {
    r.Fail("local_training", "value '" + local + "' must be ppo or dagger");
  }
  std::string weighting = "samples";
  r.Read("weighting", &weighting);
  if (weighting == "samples") {
    f.weighting = Weighting::kSamples;
  } else if (weighting == "uniform") {
    f.weighting = Weighting::kUniform;
  } else {
    r.Fail("weighting", "value '" + weighting + "' must be samples or uniform");
  }
  r.Read("participation", &f.participation, Bound::kPositive);
  if (f.participation > 1.0) r.Fail("participation", "value " + io::Format("%g", f.participation) + " must be in (0, 1]");
  r.Read("deadline_s", &f.deadline_s, Bound::kNonNegative);
  r.Read("validation_episodes", &f.validation_episodes, 1, 100000);
  r.Read("validation_seed", &f.validation_seed);
  r.Read("held_out", &f.held_out);
  f.held_out = Resolve(path, f.held_out);
  if (!r.Has("clients")) r.Fail("clients", "is required but missing");
  std::vector<io::MapReader> clients = r.ChildList("clients");
  if (clients.empty()) r.Fail("clients", "needs at least one client");
  for (io::MapReader& c : clients) {
    Client client;
    c.Require("name", &client.name);
    if (client.name.empty() || client.name.find_first_of(",/\\ \n\"") != std::string::npos ||
        client.name.rfind("held_out", 0) == 0) {
      c.Fail("name", "value '" + client.name + "' must be a non-empty word without ',', '/', spaces "
                     "or quotes, not starting with held_out");
    }
    for (const Client& other : f.clients) {
      if (other.name == client.name) c.Fail("name", "value '" + client.name + "' is used by two clients");
    }
    c.Require("scenario", &client.scenario);
    client.scenario = Resolve(path, client.scenario);
    c.Require("seed", &client.seed);
    c.Read("expert", &client.expert);
    c.Read("demos", &client.demos);
    client.demos = Resolve(path, client.demos);
    c.Read("compute_rate", &client.compute_rate, Bound::kPositive);
    if (c.Has("link")) {
      io::MapReader link = c.Child("link");
      link.Read("latency_ms", &client.link.latency_ms, Bound::kNonNegative);
      link.Read("bandwidth_mbps", &client.link.bandwidth_mbps, Bound::kNonNegative);
      link.Read("loss", &client.link.loss, Bound::kNonNegative);
      if (client.link.loss > 1.0) {
        link.Fail("loss", "value " + io::Format("%g", client.link.loss) + " must be in [0, 1]");
      }
      link.Finish();
    }
    c.Finish();
    f.clients.push_back(client);
  }
  r.Finish();
  return f;
}

Moments Combine(const Moments& a, const Moments& b) {
  if (b.count <= 0.0) return a;
  if (a.count <= 0.0) return b;
  Moments out = a;
  const double total = a.count + b.count;
  for (std::size_t k = 0; k < a.mean.size(); ++k) {
    const double delta = b.mean[k] - a.mean[k];
    out.mean[k] = a.mean[k] + delta * (b.count / total);
    out.var[k] = (a.var[k] * a.count + b.var[k] * b.count + delta * delta * (a.count * b.count / total)) / total;
  }
  out.count = total;
  return out;
}

Moments Remove(const Moments& whole, const Moments& part) {
  Moments rest;
  rest.count = whole.count - part.count;
  rest.mean.assign(whole.mean.size(), 0.0);
  rest.var.assign(whole.var.size(), 0.0);
  if (rest.count <= 0.0) {
    rest.count = 0.0;
    return rest;
  }
  if (part.count <= 0.0) return whole;
  // Combine solved for b: whole.mean = part.mean + delta * n / total, and the variance line.
  const double total = whole.count, n = rest.count, c = part.count;
  for (std::size_t k = 0; k < whole.mean.size(); ++k) {
    const double delta = (whole.mean[k] - part.mean[k]) * total / n;
    rest.mean[k] = part.mean[k] + delta;
    const double v = (whole.var[k] * total - part.var[k] * c - delta * delta * (c * n / total)) / n;
    rest.var[k] = std::max(0.0, v);  // rounding can take a zero variance just below zero
  }
  return rest;
}

learning::PolicyParameters Average(const learning::PolicyParameters& global,
                                   const std::vector<ClientUpdate>& updates, Weighting weighting) {
  if (updates.empty()) return global;
  double total = 0.0;
  for (const ClientUpdate& u : updates) total += weighting == Weighting::kSamples ? u.samples : 1.0;
  if (!(total > 0.0)) {
    throw std::invalid_argument("federated average: the updates hold no samples to weight by");
  }
  learning::PolicyParameters out = global;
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

namespace {

constexpr char kMagic[8] = {'V', 'P', 'F', 'E', 'D', 'A', 'V', '1'};

template <typename T>
void Put(std::string* out, const T& v) {
  out->append(reinterpret_cast<const char*>(&v), sizeof(T));
}
template <typename T>
void PutVector(std::string* out, const std::vector<T>& v) {
  Put<std::uint64_t>(out, v.size());
  out->append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
}

class Reader {
 public:
  explicit Reader(const std::string& b) : b_(b) {}
  template <typename T>
  T Get() {
    Need(sizeof(T));
    T v;
    std::memcpy(&v, b_.data() + at_, sizeof(T));
    at_ += sizeof(T);
    return v;
  }
  template <typename T>
  std::vector<T> GetVector() {
    const auto n = Get<std::uint64_t>();
    if (n > (b_.size() - at_) / sizeof(T)) throw std::invalid_argument("federated message: truncated");
    std::vector<T> v(n);
    if (n > 0) std::memcpy(v.data(), b_.data() + at_, n * sizeof(T));  // data() may be null
    at_ += n * sizeof(T);
    return v;
  }
  bool AtEnd() const { return at_ == b_.size(); }

 private:
  void Need(std::size_t n) const {
    if (b_.size() - at_ < n) throw std::invalid_argument("federated message: truncated");
  }
  const std::string& b_;
  std::size_t at_ = 0;
};

}  // namespace

std::string Pack(const ClientUpdate& u) {
  std::string out(kMagic, sizeof(kMagic));
  Put(&out, u.samples);
  PutVector(&out, u.params.weights);
  for (const Moments* m : {&u.params.ego, &u.params.entities}) {
    Put(&out, m->count);
    PutVector(&out, m->mean);
    PutVector(&out, m->var);
  }
  const std::uint32_t crc = io::Crc32(out);
  Put(&out, crc);
  return out;
}

ClientUpdate Unpack(const std::string& bytes) {
  if (bytes.size() < sizeof(kMagic) + 4 || std::memcmp(bytes.data(), kMagic, sizeof(kMagic)) != 0) {
    throw std::invalid_argument("federated message: not a model update");
  }
  std::uint32_t crc;
  std::memcpy(&crc, bytes.data() + bytes.size() - 4, 4);
  const std::string body = bytes.substr(0, bytes.size() - 4);
  if (io::Crc32(body) != crc) throw std::invalid_argument("federated message: CRC-32 mismatch");
  const std::string payload = body.substr(sizeof(kMagic));
  Reader r(payload);
  ClientUpdate u;
  u.samples = r.Get<double>();
  u.params.weights = r.GetVector<float>();
  for (Moments* m : {&u.params.ego, &u.params.entities}) {
    m->count = r.Get<double>();
    m->mean = r.GetVector<double>();
    m->var = r.GetVector<double>();
  }
  if (!r.AtEnd()) throw std::invalid_argument("federated message: trailing bytes");
  return u;
}

// ---------------------------------------------------------------------------------------------
// The rounds.

namespace {

using Clock = std::chrono::steady_clock;

// One client's part of a round, as rank 0 logs it.
struct ClientRound {
  int client = 0;
  bool participated = false;
  int iterations = 0;
  std::int64_t samples = 0;           // agent steps trained on this round
  std::int64_t experience_bytes = 0;  // central mode: the observations uploaded
  double local_success = -1.0;        // before averaging, on its own world (-1: not trained)
  double global_success = -1.0;       // the new global model on its own world
  std::string update;                 // Pack()ed update (participants)
};

std::string Encode(const ClientRound& c) {
  std::string out;
  Put(&out, c.client);
  Put<std::uint8_t>(&out, c.participated);
  Put(&out, c.iterations);
  Put(&out, c.samples);
  Put(&out, c.experience_bytes);
  Put(&out, c.local_success);
  Put(&out, c.global_success);
  PutVector(&out, std::vector<char>(c.update.begin(), c.update.end()));
  return out;
}

std::vector<ClientRound> DecodeAll(const std::vector<std::string>& per_rank) {
  std::vector<ClientRound> out;
  for (const std::string& bytes : per_rank) {
    Reader r(bytes);
    while (!r.AtEnd()) {
      ClientRound c;
      c.client = r.Get<int>();
      c.participated = r.Get<std::uint8_t>() != 0;
      c.iterations = r.Get<int>();
      c.samples = r.Get<std::int64_t>();
      c.experience_bytes = r.Get<std::int64_t>();
      c.local_success = r.Get<double>();
      c.global_success = r.Get<double>();
      const std::vector<char> u = r.GetVector<char>();
      c.update.assign(u.begin(), u.end());
      out.push_back(std::move(c));
    }
  }
  std::sort(out.begin(), out.end(), [](const ClientRound& a, const ClientRound& b) { return a.client < b.client; });
  return out;
}

// Files of a checkpoint, flattened to one message (name, bytes)*.
std::string EncodeFiles(const std::vector<std::pair<std::string, std::string>>& files) {
  std::string out;
  for (const auto& [name, bytes] : files) {
    PutVector(&out, std::vector<char>(name.begin(), name.end()));
    PutVector(&out, std::vector<char>(bytes.begin(), bytes.end()));
  }
  return out;
}

std::vector<std::pair<std::string, std::string>> DecodeFiles(const std::string& bytes) {
  std::vector<std::pair<std::string, std::string>> out;
  Reader r(bytes);
  while (!r.AtEnd()) {
    const std::vector<char> n = r.GetVector<char>();
    const std::vector<char> b = r.GetVector<char>();
    out.emplace_back(std::string(n.begin(), n.end()), std::string(b.begin(), b.end()));
  }
  return out;
}

constexpr const char* kLogHeader =
    "round,client,participated,included,reason,local_iterations,local_samples,"
    "local_validation_success,global_validation_success,bytes_up,bytes_down,arrival_s,round_time_s\n";

// A trainer slot of this rank: a client's trainer (central: the one trainer) and the experts
// of its worlds.
struct Local {
  int client = 0;
  std::vector<std::unique_ptr<core::Controller>> experts;
  std::unique_ptr<learning::LocalTrainer> trainer;
};

// rounds/<r>/ holds every client's trainer files, the global policy and the log so far; the
// manifest federation.json, written last, names it with each file's size and CRC-32 (the
// scheme of the trainer's own checkpoints, io::ManifestedDirectory: a kill at any instruction
// leaves a complete one).
io::ManifestedDirectory Rounds(const std::string& dir) {
  return io::ManifestedDirectory(dir, {"federation.json", "rounds", "round", 6});
}

const std::string* FindFile(const std::vector<std::pair<std::string, std::string>>& files, const std::string& name) {
  for (const auto& f : files) {
    if (f.first == name) return &f.second;
  }
  return nullptr;
}

// Seconds a message of `bytes` takes over `link`.
double Transfer(const ClientLink& link, std::size_t bytes) {
  const double serialise = link.bandwidth_mbps > 0.0 ? 8.0 * double(bytes) / (link.bandwidth_mbps * 1e6) : 0.0;
  return link.latency_ms / 1000.0 + serialise;
}

}  // namespace

namespace {

struct Setup {
  learning::TrainConfig config;
  std::vector<Client> clients;
  std::vector<std::unique_ptr<core::Model>> worlds;
  std::unique_ptr<core::Model> held_out;
  std::vector<Local> locals;
  learning::PolicyParameters global;
  std::string log = kLogHeader;
  int done_rounds = -1;  // last completed round (0: the warm start)
};

void Prepare(const Federation& f, const FederationRequest& request, const ranks::Ranks& ranks, Setup* s) {
  learning::TrainConfig& config = s->config;
  if (!f.train_config.empty()) config = learning::LoadTrainConfig(f.train_config);
  if (!f.train_config.empty() && config.algo != f.algo) {
    throw io::ConfigError(f.file + ": algo: value '" + f.algo + "' contradicts " + f.train_config +
                          " (algo " + config.algo + ")");
  }
  config.algo = f.algo;
  if (config.lr_schedule != "constant") {
    throw io::ConfigError(f.train_config + ": lr_schedule: value '" + config.lr_schedule +
                          "' is not supported in a federation (constant only)");
  }

  // Which clients this run has: all, or the one named by --only; central: one trainer.
  std::vector<Client>& clients = s->clients;
  clients = f.clients;
  if (request.mode == Mode::kAlone) {
    auto it = std::find_if(clients.begin(), clients.end(), [&](const Client& c) { return c.name == request.only; });
    if (it == clients.end()) {
      throw io::ConfigError("--only: value '" + request.only + "' is not a client of " + f.file);
    }
    clients = {*it};
  }
  const int k = static_cast<int>(clients.size());
  const bool central = request.mode == Mode::kCentral;
  // Trainer slots: one per client, or one for the central run.
  const int slots = central ? 1 : k;
  if (ranks.size() > slots) {
    throw io::ConfigError("mpirun: " + std::to_string(ranks.size()) + " ranks for " + std::to_string(slots) +
                          " trainer(s); use at most one rank per client");
  }
  auto owner = [&](int slot) { return slot % ranks.size(); };

  // Every rank checks every world (bad input fails on all ranks alike, before training).
  auto& worlds = s->worlds;
  for (const Client& c : clients) {
    try {
      worlds.push_back(std::make_unique<core::Model>(core::Model::Load(c.scenario)));
    } catch (const io::ConfigError& e) {
      throw io::ConfigError(f.file + ": clients." + c.name + ".scenario: " + e.what());
    }
    try {
      learning::CheckDrawnWorldsFit(config, *worlds.back());
    } catch (const io::ConfigError& e) {
      throw io::ConfigError(f.train_config + " with " + f.file + ": clients." + c.name + ".scenario: " + e.what());
    }
    const bool dagger = f.local_training == Federation::LocalTraining::kDagger;
    if ((config.dagger_rounds > 0 || dagger) && c.expert.empty()) {
      throw io::ConfigError(f.file + ": clients." + c.name + ".expert: needed for " +
                            (dagger ? std::string("local_training dagger")
                                    : "dagger_rounds " + std::to_string(config.dagger_rounds) + " in " + f.train_config));
    }
  }
  if (!f.held_out.empty()) s->held_out = std::make_unique<core::Model>(core::Model::Load(f.held_out));

  if (ranks.root()) {
    io::PrepareRunDirectory(request.out_dir, request.resume, request.force,
                            {"federation.json", "rounds", "policy.pt", "federated_log.csv"});
  }

  // The global model of round 0: a fresh net seeded by the federation seed, or init_policy.
  learning::PolicyParameters& global = s->global;
  {
    learning::TrainWorld w;
    w.model = worlds[0].get();
    learning::LocalTrainer init(config, {w}, f.seed, f.init_policy);
    global = init.Parameters();
  }

  // This rank's trainers, all starting from the global model.
  auto& locals = s->locals;
  for (int slot = 0; slot < slots; ++slot) {
    if (owner(slot) != ranks.rank()) continue;
    Local l;
    l.client = slot;
    std::vector<learning::TrainWorld> tw;
    for (int c = 0; c < k; ++c) {
      if (!central && c != slot) continue;
      learning::TrainWorld w;
      w.model = worlds[c].get();
      w.seed = clients[c].seed;
      w.bc_demos = clients[c].demos;
      if (!clients[c].expert.empty()) {
        l.experts.push_back(request.make_expert(clients[c].expert, *worlds[c]));
        w.expert = l.experts.back().get();
      }
      tw.push_back(w);
    }
    l.trainer = std::make_unique<learning::LocalTrainer>(config, tw, central ? f.seed : clients[slot].seed);
    l.trainer->SetParameters(global);
    locals.push_back(std::move(l));
  }

  // Resume: every rank reads its trainers' files of the last complete round.
  std::string& log = s->log;
  int& done_rounds = s->done_rounds;
  if (request.resume) {
    const std::optional<io::ManifestedDirectory::Snapshot> round = Rounds(request.out_dir).Read();
    if (round) {
      done_rounds = static_cast<int>(round->number);
      const std::vector<std::pair<std::string, std::string>>& files = round->files;
      const std::string where = request.out_dir + "/federation.json";
      for (Local& l : locals) {
        const std::string prefix = "clients/" + (central ? std::string("central") : clients[l.client].name) + "/";
        std::vector<std::pair<std::string, std::string>> mine;
        for (const auto& [name, bytes] : files) {
          if (name.rfind(prefix, 0) == 0) mine.emplace_back(name.substr(prefix.size()), bytes);
        }
        if (mine.empty()) throw io::ConfigError(where + ": files: no checkpoint of " + prefix + " (another federation?)");
        // Messages name the files themselves: <out>/rounds/<r>/clients/<name>/model.pt.
        l.trainer->LoadState(mine, round->directory + "/" + prefix.substr(0, prefix.size() - 1));
      }
      const std::string* saved_log = FindFile(files, "federated_log.csv");
      if (!saved_log) throw io::ConfigError(where + ": files: federated_log.csv missing");
      log = *saved_log;
      global = locals.front().trainer->Parameters();  // checkpoints are taken after the broadcast
      if (request.progress && ranks.root()) std::cerr << "resuming after round " << done_rounds << "\n";
    } else if (ranks.root()) {
      std::cerr << "no federation checkpoint in " << request.out_dir << ": starting fresh\n";
    }
  }
}

}  // namespace

namespace {

int RunRounds(const Federation& f, const FederationRequest& request, const ranks::Ranks& ranks, Setup* s) {
  const learning::TrainConfig& config = s->config;
  const std::vector<Client>& clients = s->clients;
  const auto& worlds = s->worlds;
  const auto& held_out = s->held_out;
  auto& locals = s->locals;
  learning::PolicyParameters& global = s->global;
  std::string& log = s->log;
  const int done_rounds = s->done_rounds;
  const int rounds = request.rounds >= 0 ? request.rounds : f.rounds;
  const int k = static_cast<int>(clients.size());
  const bool central = request.mode == Mode::kCentral;
  const bool communicates = request.mode == Mode::kFederated;
  const int slots = central ? 1 : k;
  const bool warm_start = [&] {
    if (config.dagger_rounds > 0) return true;
    for (const Client& c : clients) {
      if (!c.demos.empty()) return true;
    }
    return false;
  }();
  const auto t_start = Clock::now();
  const int first_round = warm_start ? 0 : 1;
  for (int round = std::max(first_round, done_rounds + 1); round <= rounds; ++round) {
    // Participants: the same draw on every rank (round 0: all, every client must warm up).
    std::vector<bool> chosen(slots, true);
    if (round > 0 && communicates && f.participation < 1.0) {
      const int m = std::max(1, static_cast<int>(std::ceil(f.participation * slots - 1e-9)));
      std::vector<int> order(slots);
      std::iota(order.begin(), order.end(), 0);
      core::Rng pick(core::DeriveSeed(f.seed, 0xFEDC11E7, static_cast<std::uint64_t>(round)));
      pick.Shuffle(order.begin(), order.end());
      std::fill(chosen.begin(), chosen.end(), false);
      for (int i = 0; i < m; ++i) chosen[order[i]] = true;
    }

    // Local training on this rank's chosen clients.
    std::vector<std::int64_t> central_bytes(k, 0);  // central: the experience each world uploads
    std::string mine;
    for (Local& l : locals) {
      ClientRound cr;
      cr.client = l.client;
      cr.participated = chosen[l.client];
      if (cr.participated) {
        if (round == 0) {
          l.trainer->WarmStart(request.progress);
        } else {
          for (int it = 0; it < f.local_iterations; ++it) {
            const learning::IterationReport rep = f.local_training == Federation::LocalTraining::kDagger
                                                      ? l.trainer->DaggerIterate()
                                                      : l.trainer->Iterate();
            if (rep.diverged) {
              throw std::runtime_error("client " + (central ? std::string("central") : clients[l.client].name) +
                                       ": training diverged in round " + std::to_string(round));
            }
            cr.samples += rep.agent_steps;
            for (std::size_t w = 0; w < rep.experience_bytes.size(); ++w) {
              if (central) central_bytes[w] += rep.experience_bytes[w];
              cr.experience_bytes += rep.experience_bytes[w];
            }
            ++cr.iterations;
          }
        }
        if (central) {
          cr.local_success = -1.0;  // validated per world below
        } else {
          cr.local_success = l.trainer->ValidationSuccess(*worlds[l.client], f.validation_seed, 0, f.validation_episodes);
        }
        ClientUpdate u;
        u.params = l.trainer->Parameters();
        // Round 0 (warm start) has no PPO samples: weigh the clients by the round's data anyway.
        u.samples = static_cast<double>(std::max<std::int64_t>(cr.samples, 1));
        cr.update = Pack(u);
      }
      mine += Encode(cr);
    }
    std::vector<ClientRound> all = DecodeAll(ranks.GatherToRoot(mine));

    // The server: who arrives in time, the average, the round's simulated time.
    std::string global_bytes;
    std::vector<std::string> reason(slots, "idle");
    std::vector<double> arrival(slots, 0.0);
    std::vector<std::size_t> bytes_up(slots, 0);
    double round_time = 0.0;
    if (ranks.root()) {
      std::vector<ClientUpdate> included;
      bool waited_for_deadline = false;
      const std::size_t down = Pack(ClientUpdate{global, 0.0}).size();
      for (const ClientRound& c : all) {
        if (!c.participated) continue;
        const Client& cl = clients[central ? 0 : c.client];
        bytes_up[c.client] = communicates ? c.update.size() : 0;
        if (!communicates) {
          reason[c.client] = "ok";
          included.push_back(Unpack(c.update));
          continue;
        }
        // One loss draw per client per round, whatever happens to the others.
        core::Rng link(core::DeriveSeed(f.seed, 0x11AC0000 + static_cast<std::uint64_t>(c.client),
                                        static_cast<std::uint64_t>(round)));
        const bool lost = link.Uniform() < cl.link.loss;
        arrival[c.client] = Transfer(cl.link, down) + double(c.samples) / cl.compute_rate +
                            Transfer(cl.link, c.update.size());
        const bool late = f.deadline_s > 0.0 && arrival[c.client] > f.deadline_s;
        if (lost || late) {
          reason[c.client] = lost ? "lost" : "late";
          waited_for_deadline = true;
          continue;
        }
        reason[c.client] = "ok";
        round_time = std::max(round_time, arrival[c.client]);
        included.push_back(Unpack(c.update));
      }
      // A lost update is noticed when the deadline passes (without one: at once).
      if (waited_for_deadline && f.deadline_s > 0.0) round_time = f.deadline_s;
      global = Average(global, included, communicates ? f.weighting : Weighting::kSamples);
      global_bytes = Pack(ClientUpdate{global, 0.0});
    }
    ranks.Broadcast(&global_bytes);
    if (!ranks.root()) global = Unpack(global_bytes).params;

    // Everyone takes the global model and validates it on its own world.
    mine.clear();
    for (Local& l : locals) {
      l.trainer->SetParameters(global);
      if (central) continue;
      ClientRound cr;
      cr.client = l.client;
      cr.global_success = l.trainer->ValidationSuccess(*worlds[l.client], f.validation_seed, 0, f.validation_episodes);
      mine += Encode(cr);
    }
    const std::vector<ClientRound> validated = DecodeAll(ranks.GatherToRoot(mine));
    // Every rank sends its trainers' files; rank 0 writes the round.
    mine.clear();
    for (Local& l : locals) {
      Put(&mine, l.client);
      PutVector(&mine, [&] {
        const std::string s = EncodeFiles(l.trainer->SaveState());
        return std::vector<char>(s.begin(), s.end());
      }());
    }
    const std::vector<std::string> states = ranks.GatherToRoot(mine);
    if (!ranks.root()) continue;

    learning::LocalTrainer& root_trainer = *locals.front().trainer;  // holds the global model now
    std::vector<double> global_success(k, -1.0);
    for (const ClientRound& v : validated) global_success[v.client] = v.global_success;
    if (central) {
      for (int c = 0; c < k; ++c) {
        global_success[c] = root_trainer.ValidationSuccess(*worlds[c], f.validation_seed, 0, f.validation_episodes);
      }
    }
    for (int c = 0; c < k; ++c) {
      const int slot = central ? 0 : c;
      const ClientRound* cr = nullptr;
      for (const ClientRound& a : all) {
        if (a.client == slot) cr = &a;
      }
      const bool participated = cr && cr->participated;
      const std::size_t up = central ? std::size_t(central_bytes[c]) : bytes_up[slot];
      const std::size_t down = communicates ? global_bytes.size() : 0;
      log += io::Format("%d,%s,%d,%d,%s,%d,%lld,%.4f,%.4f,%zu,%zu,%.4f,%.4f\n", round, clients[c].name.c_str(),
                        participated ? 1 : 0, reason[slot] == "ok" ? 1 : 0, reason[slot].c_str(),
                        participated ? cr->iterations : 0, participated ? (long long)cr->samples : 0LL,
                        participated ? cr->local_success : -1.0, global_success[c], up, down,
                        arrival[slot], round_time);
    }
    if (held_out) {
      const double s = root_trainer.ValidationSuccess(*held_out, f.validation_seed, 0, f.validation_episodes);
      log += io::Format("%d,held_out,0,0,held_out,0,0,-1.0000,%.4f,0,0,0.0000,%.4f\n", round, s, round_time);
    }
    std::vector<std::pair<std::string, std::string>> files;
    for (const std::string& rank_bytes : states) {
      Reader r(rank_bytes);
      while (!r.AtEnd()) {
        const int slot = r.Get<int>();
        const std::vector<char> b = r.GetVector<char>();
        const std::string prefix = "clients/" + (central ? std::string("central") : clients[slot].name) + "/";
        for (auto& [name, bytes] : DecodeFiles(std::string(b.begin(), b.end()))) {
          files.emplace_back(prefix + name, std::move(bytes));
        }
      }
    }
    std::sort(files.begin(), files.end());
    const std::string policy = root_trainer.PolicyFileBytes();
    files.emplace_back("policy.pt", policy);
    files.emplace_back("federated_log.csv", log);
    Rounds(request.out_dir).Save(round, files);
    io::WriteFileAtomically(request.out_dir + "/policy.pt", policy);
    io::WriteFileAtomically(request.out_dir + "/federated_log.csv", log);
    if (request.progress) {
      std::fprintf(stderr, "round %3d/%d  ", round, rounds);
      for (int c = 0; c < k; ++c) {
        std::fprintf(stderr, "%s %s %.0f%%  ", clients[c].name.c_str(), reason[central ? 0 : c].c_str(),
                     100.0 * global_success[c]);
      }
      std::fprintf(stderr, "(%.0f s)\n", std::chrono::duration<double>(Clock::now() - t_start).count());
    }
  }
  return 0;
}

}  // namespace

int RunFederation(const Federation& f, const FederationRequest& request, ranks::Ranks& ranks) {
  // Setup on every rank; all ranks then agree whether to go on, so that bad input on one
  // (rank 0 owns the output directory) never leaves the others waiting.
  Setup setup;
  int failed = 0;
  std::string error;
  try {
    Prepare(f, request, ranks, &setup);
  } catch (const io::ConfigError& e) {
    failed = 2;
    error = e.what();
  }
  if (ranks.MaxOverRanks(failed) != 0) {
    if (failed) throw io::ConfigError(error);
    return 2;  // another rank reports its error
  }
  try {
    return RunRounds(f, request, ranks, &setup);
  } catch (const std::exception& e) {
    if (ranks.size() == 1) throw;
    std::cerr << "error: rank " << ranks.rank() << ": " << e.what() << "\n";
    ranks.Abort(1);
  }
}

}  // namespace vp::federated
