#include "core/demonstrations.h"

#include "base/atomic_file.h"
#include "base/byte_io.h"
#include "base/config_reader.h"

#include <cmath>
#include <cstring>

namespace vp::core {
namespace {

constexpr char kMagic[8] = {'V', 'P', 'D', 'E', 'M', 'O', '1', '\0'};
constexpr std::uint32_t kVersion = 1;

// Reads n floats; NaN or infinity is an error (it would poison every gradient of training).
void GetFiniteFloats(io::ByteReader& in, float* out, std::size_t n, const char* what) {
  const std::size_t start = in.offset();
  in.GetArray(out, n, what);
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(out[i])) {
      in.FailAt(start + i * sizeof(float), std::string(what) + ": value " + std::to_string(out[i]) + " is not finite");
    }
  }
}

}  // namespace

void AppendObservationRow(const Observation& src, int agent, Observation* dst) {
  if (dst->entity_offset.empty()) dst->entity_offset.push_back(0);
  dst->agent_uav.push_back(src.agent_uav[agent]);
  dst->ego.insert(dst->ego.end(), src.ego_of(agent), src.ego_of(agent) + kEgoFeatures);
  const int n = src.num_entities(agent);
  if (n > 0) {
    dst->entities.insert(dst->entities.end(), src.entity(agent, 0),
                         src.entity(agent, 0) + n * kEntityFeatures);
  }
  dst->entity_offset.push_back(dst->entity_offset.back() + n);
  ++dst->num_agents;
}

void DemonstrationRecorder::BeginEpisode(const Model&, const EpisodeState&) {
  episode_ = Demonstrations{};
  episode_.obs.Clear();
}

void DemonstrationRecorder::OnStep(const Model& model, const EpisodeState& before,
                                   const std::vector<Vec3>&, const StepResult& result,
                                   const EpisodeState&) {
  for (int i = 0; i < static_cast<int>(before.uavs.size()); ++i) {
    if (!result.was_active[i]) continue;
    AppendAgentObservation(model, before, i, &episode_.obs);
    DemoRecord r;
    r.episode = before.episode;
    r.uav = i;
    r.step = before.t;
    r.mission = before.uavs[i].mission.type;
    episode_.records.push_back(r);
    for (int d = 0; d < 3; ++d) episode_.actions.push_back(static_cast<float>(result.applied[i][d]));
  }
}

void DemonstrationRecorder::EndEpisode(const Model&, const EpisodeState& state) {
  if (kept_.obs.entity_offset.empty()) kept_.obs.Clear();
  for (const UavState& u : state.uavs) {
    ++missions_seen_;
    missions_kept_ += u.status == UavStatus::kSuccess;
  }
  for (std::size_t k = 0; k < episode_.records.size(); ++k) {
    const DemoRecord& r = episode_.records[k];
    if (state.uavs[r.uav].status != UavStatus::kSuccess) continue;
    kept_.records.push_back(r);
    AppendObservationRow(episode_.obs, static_cast<int>(k), &kept_.obs);
    kept_.actions.insert(kept_.actions.end(), &episode_.actions[3 * k], &episode_.actions[3 * k] + 3);
  }
}

void WriteDemonstrations(const std::string& path, const Demonstrations& demos) {
  io::ByteWriter out;
  out.PutArray(kMagic, sizeof(kMagic));
  out.Put(kVersion);
  out.Put(static_cast<std::uint32_t>(kEgoFeatures));
  out.Put(static_cast<std::uint32_t>(kEntityFeatures));
  out.Put(std::uint32_t{0});
  out.Put(static_cast<std::uint64_t>(demos.size()));
  for (std::size_t k = 0; k < demos.size(); ++k) {
    const DemoRecord& r = demos.records[k];
    out.Put(static_cast<std::int64_t>(r.episode));
    out.Put(static_cast<std::int32_t>(r.uav));
    out.Put(static_cast<std::int32_t>(r.step));
    out.Put(static_cast<std::uint8_t>(r.mission == MissionType::kLanding ? 0 : 1));
    out.Put(r.outcome);
    const int n = demos.obs.num_entities(static_cast<int>(k));
    out.Put(static_cast<std::uint16_t>(n));
    out.PutArray(demos.obs.ego_of(static_cast<int>(k)), kEgoFeatures);
    if (n > 0) out.PutArray(demos.obs.entity(static_cast<int>(k), 0), static_cast<std::size_t>(n) * kEntityFeatures);
    out.PutArray(&demos.actions[3 * k], 3);
  }
  io::WriteFileAtomically(path, out.bytes());
}

Demonstrations ReadDemonstrations(const std::string& path) {
  const std::string bytes = io::ReadFileBytes(path, "demonstrations file");
  io::ByteReader in(bytes, path);
  char magic[8];
  in.GetArray(magic, sizeof(magic), "magic");
  if (std::memcmp(magic, kMagic, sizeof(kMagic)) != 0) in.Fail("not a demonstrations file (bad magic)");
  const auto version = in.Get<std::uint32_t>("version");
  if (version != kVersion) in.Fail("unsupported version " + std::to_string(version));
  const auto ego = in.Get<std::uint32_t>("ego_features");
  const auto ent = in.Get<std::uint32_t>("entity_features");
  if (ego != kEgoFeatures || ent != kEntityFeatures) {
    in.Fail("recorded with " + std::to_string(ego) + " ego / " + std::to_string(ent) +
            " entity features; this build has " + std::to_string(kEgoFeatures) + " / " +
            std::to_string(kEntityFeatures));
  }
  in.Get<std::uint32_t>("reserved");
  const auto count = in.Get<std::uint64_t>("record_count");
  Demonstrations d;
  d.obs.Clear();
  float ego_buf[kEgoFeatures];
  std::vector<float> ent_buf;
  for (std::uint64_t k = 0; k < count; ++k) {
    DemoRecord r;
    r.episode = in.Get<std::int64_t>("episode");
    r.uav = in.Get<std::int32_t>("uav");
    r.step = in.Get<std::int32_t>("step");
    if (r.episode < 0 || r.uav < 0 || r.uav >= 1000 || r.step < 0) {
      in.Fail("record " + std::to_string(k) + ": episode " + std::to_string(r.episode) + ", uav " +
              std::to_string(r.uav) + ", step " + std::to_string(r.step) +
              " out of range (>= 0, uav < 1000)");
    }
    const auto mission = in.Get<std::uint8_t>("mission");
    if (mission > 1) in.Fail("mission type " + std::to_string(mission) + " is not 0 or 1");
    r.mission = mission == 0 ? MissionType::kLanding : MissionType::kTakeoff;
    r.outcome = in.Get<std::uint8_t>("outcome");
    const auto n = in.Get<std::uint16_t>("entity_count");
    GetFiniteFloats(in, ego_buf, kEgoFeatures, "ego features");
    ent_buf.resize(static_cast<std::size_t>(n) * kEntityFeatures);
    GetFiniteFloats(in, ent_buf.data(), ent_buf.size(), "entity features");
    float a[3];
    GetFiniteFloats(in, a, 3, "action");
    d.records.push_back(r);
    d.obs.agent_uav.push_back(r.uav);
    d.obs.ego.insert(d.obs.ego.end(), ego_buf, ego_buf + kEgoFeatures);
    d.obs.entities.insert(d.obs.entities.end(), ent_buf.begin(), ent_buf.end());
    d.obs.entity_offset.push_back(d.obs.entity_offset.back() + n);
    ++d.obs.num_agents;
    d.actions.insert(d.actions.end(), a, a + 3);
  }
  if (!in.AtEnd()) in.Fail("trailing bytes after " + std::to_string(count) + " records");
  return d;
}

}  // namespace vp::core
