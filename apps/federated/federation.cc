#include "apps/federated/federation.h"

#include "apps/ranks/ranks.h"
#include "base/atomic_file.h"
#include "base/config_reader.h"
#include "base/byte_io.h"
#include "base/param_table.h"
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

std::string Resolve(const std::string& base_file, const std::string& path) {
  if (path.empty() || fs::path(path).is_absolute()) return path;
  return (fs::path(base_file).parent_path() / path).lexically_normal().string();
}

}  // namespace

const std::vector<io::Param<Federation>>& FederationParams() {
  using K = io::ParamKind;
  using F = Federation;
  using io::kNoBound;
  static const std::vector<io::Param<F>> params = [] {
    io::Param<F> rounds = io::Field("rounds", K::kInt, "", 0, false, 100000, false, &F::rounds,
                                    "communication rounds");
    rounds.required = true;
    io::Param<F> local = io::Field("local_iterations", K::kInt, "", 1, false, 100000, false, &F::local_iterations,
                                   "local iterations per client per round (E)");
    local.required = true;
    return std::vector<io::Param<F>>{
        io::Field("train_config", K::kText, "", 0, false, 0, false, &F::train_config,
                  "training config shared by all clients, relative to this file (empty: the defaults)"),
        io::Choice<F>(
            "algo", {"dream", "nno"}, "encoder; must agree with train_config",
            [](const F& f) { return nlohmann::json(f.algo); },
            [](F* f, const nlohmann::json& v) { f->algo = v.get<std::string>(); }),
        io::Field("init_policy", K::kText, "", 0, false, 0, false, &F::init_policy,
                  "global model of round 0 (empty: a fresh net seeded by seed)"),
        io::Field("seed", K::kUint64, "", 0, false, 0, false, &F::seed,
                  "global init, client selection and link draws"),
        rounds,
        local,
        io::EnumChoice<F, F::LocalTraining>(
            "local_training", {{"ppo", F::LocalTraining::kPpo}, {"dagger", F::LocalTraining::kDagger}},
            &F::local_training,
            "a local iteration is a PPO iteration, or a DAgger round labelled by the client's expert"),
        io::EnumChoice<F, Weighting>("weighting", {{"samples", Weighting::kSamples}, {"uniform", Weighting::kUniform}},
                                     &F::weighting, "FedAvg weights: by local samples, or uniform"),
        io::Field("participation", K::kReal, "", 0.0, true, 1.0, false, &F::participation,
                  "fraction of clients chosen per round (at least one)"),
        io::Field("deadline_s", K::kReal, "s", 0.0, false, kNoBound, true, &F::deadline_s,
                  "updates arriving later are left out (0: no deadline)"),
        io::Field("validation_episodes", K::kInt, "", 1, false, 100000, false, &F::validation_episodes,
                  "episodes of each client's world flown with the global model after a round"),
        io::Field("validation_seed", K::kUint64, "", 0, false, 0, false, &F::validation_seed,
                  "seed of the validation episodes"),
        io::Field("held_out", K::kText, "", 0, false, 0, false, &F::held_out,
                  "scenario evaluated with the global model, relative to this file (empty: none)"),
    };
  }();
  return params;
}

const std::vector<io::Param<Client>>& ClientParams() {
  using K = io::ParamKind;
  using io::kNoBound;
  static const std::vector<io::Param<Client>> params = [] {
    auto required = [](io::Param<Client> p) {
      p.required = true;
      return p;
    };
    return std::vector<io::Param<Client>>{
        required(io::Field("name", K::kText, "", 0, false, 0, false, &Client::name,
                           "a non-empty word without ',', '/', spaces or quotes, not starting with held_out")),
        required(io::Field("scenario", K::kText, "", 0, false, 0, false, &Client::scenario,
                           "the client's world, relative to this file")),
        required(io::Field("seed", K::kUint64, "", 0, false, 0, false, &Client::seed,
                           "training episodes and the client's trainer")),
        io::Field("expert", K::kText, "", 0, false, 0, false, &Client::expert,
                  "controller that labels states for DAgger (empty: none)"),
        io::Field("demos", K::kText, "", 0, false, 0, false, &Client::demos,
                  "demonstrations for behaviour cloning, relative to this file (empty: none)"),
        io::Field("compute_rate", K::kReal, "agent steps/s", 0.0, true, kNoBound, true, &Client::compute_rate,
                  "how fast its edge server trains: the simulated compute time of a round"),
        io::Field("link.latency_ms", K::kReal, "ms", 0.0, false, kNoBound, true,
                  +[](Client* c) { return &c->link.latency_ms; }, "one way, per model update"),
        io::Field("link.bandwidth_mbps", K::kReal, "Mbit/s", 0.0, false, kNoBound, true,
                  +[](Client* c) { return &c->link.bandwidth_mbps; }, "0: unlimited"),
        io::Field("link.loss", K::kReal, "", 0.0, false, 1.0, false, +[](Client* c) { return &c->link.loss; },
                  "probability that the client's update of a round is lost"),
    };
  }();
  return params;
}

Federation LoadFederation(const std::string& path) {
  io::MapReader r(io::LoadYamlFile(path), path);
  Federation f;
  f.file = path;
  io::ReadParams(FederationParams(), &r, &f);
  f.train_config = Resolve(path, f.train_config);
  f.init_policy = Resolve(path, f.init_policy);
  f.held_out = Resolve(path, f.held_out);
  if (!r.Has("clients")) r.Fail("clients", "is required but missing");
  std::vector<io::MapReader> clients = r.ChildList("clients");
  if (clients.empty()) r.Fail("clients", "needs at least one client");
  for (io::MapReader& c : clients) {
    Client client;
    io::ReadParams(ClientParams(), &c, &client);
    if (client.name.empty() || client.name.find_first_of(",/\\ \n\"") != std::string::npos ||
        client.name.rfind("held_out", 0) == 0) {
      c.Fail("name", "value '" + client.name + "' must be a non-empty word without ',', '/', spaces "
                     "or quotes, not starting with held_out");
    }
    for (const Client& other : f.clients) {
      if (other.name == client.name) c.Fail("name", "value '" + client.name + "' is used by two clients");
    }
    client.scenario = Resolve(path, client.scenario);
    client.demos = Resolve(path, client.demos);
    c.Finish();
    f.clients.push_back(client);
  }
  r.Finish();
  return f;
}

using learning::Average;
using learning::Pack;
using learning::Unpack;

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

// Messages between ranks (io::ByteWriter's layout).
constexpr const char* kMessage = "federated message";

std::string Encode(const ClientRound& c) {
  io::ByteWriter out;
  out.Put(c.client);
  out.Put<std::uint8_t>(c.participated);
  out.Put(c.iterations);
  out.Put(c.samples);
  out.Put(c.experience_bytes);
  out.Put(c.local_success);
  out.Put(c.global_success);
  out.PutString(c.update);
  return out.Take();
}

std::vector<ClientRound> DecodeAll(const std::vector<std::string>& per_rank) {
  std::vector<ClientRound> out;
  for (const std::string& bytes : per_rank) {
    io::ByteReader r(bytes, kMessage);
    while (!r.AtEnd()) {
      ClientRound c;
      c.client = r.Get<int>("client");
      c.participated = r.Get<std::uint8_t>("participated") != 0;
      c.iterations = r.Get<int>("iterations");
      c.samples = r.Get<std::int64_t>("samples");
      c.experience_bytes = r.Get<std::int64_t>("experience_bytes");
      c.local_success = r.Get<double>("local_success");
      c.global_success = r.Get<double>("global_success");
      c.update = r.GetString("update");
      out.push_back(std::move(c));
    }
  }
  std::sort(out.begin(), out.end(), [](const ClientRound& a, const ClientRound& b) { return a.client < b.client; });
  return out;
}

// Files of a checkpoint, flattened to one message (name, bytes)*.
std::string EncodeFiles(const std::vector<std::pair<std::string, std::string>>& files) {
  io::ByteWriter out;
  for (const auto& [name, bytes] : files) {
    out.PutString(name);
    out.PutString(bytes);
  }
  return out.Take();
}

std::vector<std::pair<std::string, std::string>> DecodeFiles(const std::string& bytes) {
  std::vector<std::pair<std::string, std::string>> out;
  io::ByteReader r(bytes, kMessage);
  while (!r.AtEnd()) {
    std::string name = r.GetString("file name");
    out.emplace_back(std::move(name), r.GetString("file bytes"));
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
    io::ByteWriter state;
    for (Local& l : locals) {
      state.Put(l.client);
      state.PutString(EncodeFiles(l.trainer->SaveState()));
    }
    const std::vector<std::string> states = ranks.GatherToRoot(state.Take());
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
      io::ByteReader r(rank_bytes, kMessage);
      while (!r.AtEnd()) {
        const int slot = r.Get<int>("client");
        const std::string b = r.GetString("files");
        const std::string prefix = "clients/" + (central ? std::string("central") : clients[slot].name) + "/";
        for (auto& [name, bytes] : DecodeFiles(b)) {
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
