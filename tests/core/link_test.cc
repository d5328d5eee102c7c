// The edge link (core/link.h): an ideal link is no link, a delay of k steps shows an onboard
// controller exactly the world of k steps ago (itself fresh), lost updates and commands hold
// the last one received, and every draw comes from the episode seed, whoever flies.

#include "core/link.h"
#include "core/observation.h"
#include "core/runner.h"
#include "core/world_view.h"
#include "planners/reactive.h"
#include "test_world.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace vp::core {
namespace {

Model LinkModel(double latency_ms, double jitter_ms, double loss) {
  return testing::EditedModel([&](ScenarioConfig* c) {
    c->link.latency_ms = latency_ms;
    c->link.jitter_ms = jitter_ms;
    c->link.loss = loss;
  });
}

// Raw bytes of every position, velocity, NCE, reward and command of a run.
class StateHasher : public StepObserver {
 public:
  void OnStep(const Model&, const EpisodeState& before, const std::vector<Vec3>& actions,
              const StepResult& r, const EpisodeState&) override {
    for (const UavState& u : before.uavs) Add(u.p), Add(u.v);
    for (const NceState& n : before.nces) Add(n.p);
    for (const Vec3& a : actions) Add(a);
    for (const Vec3& a : r.applied) Add(a);
    for (double x : r.rewards) bytes.append(reinterpret_cast<const char*>(&x), sizeof x);
  }
  void Add(const Vec3& v) { bytes.append(reinterpret_cast<const char*>(v.data()), 3 * sizeof(double)); }
  std::string bytes;
};

std::string RunHash(const Model& model, Controller* controller, std::uint64_t seed = 3,
                    std::int64_t episodes = 4) {
  StateHasher h;
  RunOptions options;
  options.episodes = episodes;
  options.seed = seed;
  RunEpisodes(model, controller, options, &h);
  return h.bytes;
}

// What UAV `uav` should see at the current step when it holds the picture of `old`: the
// entities of `old`, with itself taken from `now`, and no link.
EpisodeState Composite(const EpisodeState& old, const EpisodeState& now, int uav) {
  EpisodeState c = old;
  c.link = EdgeLink{};
  c.uavs[uav] = now.uavs[uav];
  return c;
}

std::vector<float> ObservationOf(const Model& model, const EpisodeState& s, int uav) {
  Observation obs;
  obs.Clear();
  AppendAgentObservation(model, s, uav, &obs);
  std::vector<float> out = obs.ego;
  out.insert(out.end(), obs.entities.begin(), obs.entities.end());
  return out;
}

/// A deterministic edge controller whose commands tell the step and UAV they were sent at:
/// small enough that the simulator applies them unchanged.
class TaggedEdgeController : public Controller {
 public:
  explicit TaggedEdgeController(Placement placement = Placement::kEdge) : placement_(placement) {}
  std::string name() const override { return "tagged"; }
  Placement placement() const override { return placement_; }
  void Act(const Model&, const EpisodeState& state, const Observation*,
           std::vector<Vec3>* actions) override {
    for (std::size_t i = 0; i < actions->size(); ++i) (*actions)[i] = Tag(state.t, int(i));
  }
  static Vec3 Tag(int t, int uav) {
    return Vec3(1e-3 * std::sin(0.37 * t + uav), 1e-3 * std::cos(0.21 * t), 1e-4 * (uav + 1));
  }

 private:
  Placement placement_;
};

TEST(LinkDelaySteps, WholeStepsRoundedUp) {
  EXPECT_EQ(LinkDelaySteps(0.0, 0.1), 0);
  EXPECT_EQ(LinkDelaySteps(1.0, 0.1), 1);
  EXPECT_EQ(LinkDelaySteps(50.0, 0.1), 1);
  EXPECT_EQ(LinkDelaySteps(100.0, 0.1), 1);
  EXPECT_EQ(LinkDelaySteps(100.001, 0.1), 2);
  EXPECT_EQ(LinkDelaySteps(150.0, 0.1), 2);
  EXPECT_EQ(LinkDelaySteps(200.0, 0.1), 2);
  EXPECT_EQ(LinkDelaySteps(300.0, 0.1), 3);
  EXPECT_EQ(LinkDelaySteps(25.0, 0.05), 1);
}

TEST(EdgeLink, IdealLinkIsDisabledAndStoresNothing) {
  const Model model = LinkModel(0.0, 0.0, 0.0);
  EpisodeState s;
  ResetEpisode(model, 1, 0, &s);
  EXPECT_FALSE(s.link.enabled());
  EXPECT_TRUE(LinkModel(100.0, 0.0, 0.0).config().link.latency_ms == 100.0);
  ResetEpisode(LinkModel(100.0, 0.0, 0.0), 1, 0, &s);
  EXPECT_TRUE(s.link.enabled());
}

// Latency 0 equals no link: the link machinery engaged with zero delay and a loss that never
// happens (probability 1e-300 per draw) flies the same bytes as the ideal link, for an
// onboard controller (delayed views) and an edge one (delivered commands).
TEST(EdgeLink, ZeroDelayEqualsNoLink) {
  const Model ideal = LinkModel(0.0, 0.0, 0.0);
  const Model engaged = LinkModel(0.0, 0.0, 1e-300);
  EpisodeState s;
  ResetEpisode(engaged, 3, 0, &s);
  ASSERT_TRUE(s.link.enabled());
  planners::PotentialController onboard;
  planners::PotentialController edge(planners::PotentialConfig{}, Placement::kEdge);
  TaggedEdgeController tagged;
  const std::string a = RunHash(ideal, &onboard);
  EXPECT_EQ(a, RunHash(engaged, &onboard));
  EXPECT_EQ(RunHash(ideal, &edge), RunHash(engaged, &edge));
  EXPECT_EQ(RunHash(ideal, &tagged), RunHash(engaged, &tagged));
  EXPECT_EQ(a, RunHash(ideal, &edge));  // at the ideal link the placement changes nothing
}

// A delay of k steps: at step t an onboard UAV sees every other entity exactly as it was at
// t - k (those flying then, at their positions and velocities then) and itself as it is now;
// its observation and the potential controller's command for it are those of that world.
void CheckShift(double latency_ms, int k) {
  SCOPED_TRACE("latency " + std::to_string(latency_ms) + " ms");
  const Model model = LinkModel(latency_ms, 0.0, 0.0);
  planners::PotentialController potential;
  EpisodeState s;
  ResetEpisode(model, 5, 2, &s);
  std::vector<EpisodeState> history;
  std::vector<Vec3> actions(s.uavs.size()), expected(s.uavs.size());
  StepResult result;
  int checked = 0, differs_from_now = 0;
  while (!s.done) {
    history.push_back(s);
    const EpisodeState& old = history[std::max(0, s.t - k)];
    for (int i = 0; i < static_cast<int>(s.uavs.size()); ++i) {
      if (!s.uavs[i].active()) continue;
      ASSERT_EQ(s.link.heard_step(i), std::max(0, s.t - k));
      WorldView seen(model), want(model);
      seen.UpdateAsSeenBy(s, i);
      want.Update(Composite(old, s, i));
      ASSERT_EQ(seen.uavs().size(), want.uavs().size()) << "t " << s.t;
      for (std::size_t e = 0; e < seen.uavs().size(); ++e) {
        ASSERT_EQ(seen.uavs()[e].index, want.uavs()[e].index);
        ASSERT_EQ(seen.uavs()[e].p, want.uavs()[e].p);
        ASSERT_EQ(seen.uavs()[e].v, want.uavs()[e].v);
      }
      for (std::size_t e = 0; e < seen.nces().size(); ++e) {
        ASSERT_EQ(seen.nces()[e].p, old.nces[e].p);
        ASSERT_EQ(seen.nces()[e].v, old.nces[e].v);
      }
      ASSERT_EQ(ObservationOf(model, s, i), ObservationOf(model, Composite(old, s, i), i));
      differs_from_now += ObservationOf(model, s, i) != ObservationOf(model, Composite(s, s, i), i);
      ++checked;
    }
    // The controller's command for UAV i is the one it gives in UAV i's delayed world.
    potential.Act(model, s, nullptr, &actions);
    for (int i = 0; i < static_cast<int>(s.uavs.size()); ++i) {
      if (!s.uavs[i].active()) continue;
      const EpisodeState c = Composite(old, s, i);
      std::fill(expected.begin(), expected.end(), Vec3::Zero());
      potential.Act(model, c, nullptr, &expected);
      ASSERT_EQ(actions[i], expected[i]) << "t " << s.t << " uav " << i;
    }
    Step(model, actions, &s, &result);
  }
  EXPECT_GT(checked, 100);
  EXPECT_GT(differs_from_now, checked / 2);  // the delay is visible, not a no-op
}

TEST(EdgeLink, KnownDelayShiftsTheOnboardViewByThatManySteps) {
  CheckShift(100.0, 1);
  CheckShift(150.0, 2);
  CheckShift(300.0, 3);
}

// An edge controller's command reaches the UAV exactly k steps later; before the first one
// arrives the UAV applies zero. An onboard controller's commands apply at once.
TEST(EdgeLink, EdgeCommandsArriveAfterTheDelay) {
  const int k = 2;
  const Model model = LinkModel(200.0, 0.0, 0.0);
  struct Applied : StepObserver {
    void OnStep(const Model&, const EpisodeState& before, const std::vector<Vec3>& actions,
                const StepResult& r, const EpisodeState&) override {
      for (std::size_t i = 0; i < actions.size(); ++i) {
        if (!r.was_active[i]) continue;
        const Vec3 want = before.t >= 2 ? TaggedEdgeController::Tag(before.t - 2, int(i)) : Vec3::Zero();
        EXPECT_EQ(actions[i], TaggedEdgeController::Tag(before.t, int(i)));  // what was sent
        if (edge) {
          EXPECT_EQ(r.applied[i], want) << "t " << before.t;
        } else {
          EXPECT_EQ(r.applied[i], actions[i]) << "t " << before.t;
        }
        ++steps;
      }
    }
    bool edge = true;
    int steps = 0;
  } observer;
  static_assert(k == 2, "the observer hard-codes the delay");
  TaggedEdgeController edge;
  RunOptions options;
  options.episodes = 2;
  RunEpisodes(model, &edge, options, &observer);
  EXPECT_GT(observer.steps, 500);
  observer.edge = false;
  TaggedEdgeController onboard(Placement::kOnboard);
  RunEpisodes(model, &onboard, options, &observer);
}

// Lost commands: the UAV keeps the last command it received. Lost updates: the UAV keeps the
// last picture it received.
TEST(EdgeLink, LossHoldsTheLastCommandAndUpdate) {
  const Model model = LinkModel(0.0, 0.0, 0.5);
  EpisodeState s;
  ResetEpisode(model, 9, 0, &s);
  std::vector<EpisodeState> history;
  std::vector<Vec3> sent(s.uavs.size()), delivered, previous(s.uavs.size(), Vec3::Zero());
  std::vector<int> last_heard(s.uavs.size(), 0);
  StepResult result;
  int held_commands = 0, fresh_commands = 0, held_updates = 0, fresh_updates = 0;
  for (int t = 0; t < 200 && !s.done; ++t) {
    history.push_back(s);
    for (std::size_t i = 0; i < sent.size(); ++i) sent[i] = TaggedEdgeController::Tag(s.t, int(i));
    s.link.DeliverCommands(s, sent, &delivered);
    for (std::size_t i = 0; i < sent.size(); ++i) {
      const int from = s.link.command_step(int(i));
      if (from == s.t) {
        EXPECT_EQ(delivered[i], sent[i]);
        ++fresh_commands;
      } else {
        EXPECT_EQ(delivered[i], previous[i]) << "t " << s.t;  // held, not zeroed
        EXPECT_EQ(delivered[i], from < 0 ? Vec3::Zero() : TaggedEdgeController::Tag(from, int(i)));
        ++held_commands;
      }
      previous[i] = delivered[i];
      const int heard = s.link.heard_step(int(i));
      EXPECT_GE(heard, last_heard[i]);
      EXPECT_LE(heard, s.t);
      (heard == s.t ? fresh_updates : held_updates) += 1;
      last_heard[i] = heard;
      for (std::size_t j = 0; j < s.uavs.size(); ++j) {
        if (j == i) continue;
        EXPECT_EQ(s.link.heard_uav(int(i), int(j)).p, history[heard].uavs[j].p);
      }
      for (std::size_t n = 0; n < s.nces.size(); ++n) {
        EXPECT_EQ(s.link.heard_nce(int(i), int(n)).p, history[heard].nces[n].p);
      }
    }
    Step(model, std::vector<Vec3>(s.uavs.size(), Vec3::Zero()), &s, &result);
  }
  // About half of each are lost: both cases happen often.
  EXPECT_GT(held_commands, 300);
  EXPECT_GT(fresh_commands, 300);
  EXPECT_GT(held_updates, 300);
  EXPECT_GT(fresh_updates, 300);
}

// Jitter and loss come from the episode seed: the same seed flies the same bytes, another seed
// other bytes; the draws do not depend on who flies (the updates two controllers receive are
// the same while both fly), and the missions and NCE paths are those of the ideal link.
TEST(EdgeLink, JitterAndLossAreSeeded) {
  const Model model = LinkModel(100.0, 80.0, 0.2);
  planners::PotentialController potential;
  TaggedEdgeController tagged;
  EXPECT_EQ(RunHash(model, &potential, 3), RunHash(model, &potential, 3));
  EXPECT_NE(RunHash(model, &potential, 3), RunHash(model, &potential, 4));
  EXPECT_EQ(RunHash(model, &tagged, 3), RunHash(model, &tagged, 3));
  EXPECT_NE(RunHash(model, &tagged, 3), RunHash(model, &tagged, 4));

  planners::StraightController straight;
  const Model ideal = LinkModel(0.0, 0.0, 0.0);
  for (std::int64_t episode = 0; episode < 3; ++episode) {
    EpisodeState a, b, c;
    ResetEpisode(model, 3, episode, &a);
    ResetEpisode(model, 3, episode, &b);
    ResetEpisode(ideal, 3, episode, &c);
    std::vector<Vec3> aa(a.uavs.size()), ab(b.uavs.size()), zero(c.uavs.size(), Vec3::Zero());
    StepResult r;
    std::vector<int> delays;
    for (int t = 0; t < 40 && !a.done && !b.done; ++t) {
      for (std::size_t i = 0; i < a.uavs.size(); ++i) {
        ASSERT_EQ(a.link.heard_step(int(i)), b.link.heard_step(int(i))) << "t " << t;
        delays.push_back(a.t - a.link.heard_step(int(i)));
      }
      for (std::size_t n = 0; n < a.nces.size(); ++n) ASSERT_EQ(a.nces[n].p, c.nces[n].p);
      potential.Act(model, a, nullptr, &aa);
      straight.Act(model, b, nullptr, &ab);
      Step(model, aa, &a, &r);
      Step(model, ab, &b, &r);
      Step(ideal, zero, &c, &r);
    }
    // Jitter 80 ms around 100 ms gives 1 or 2 steps; loss makes some older.
    EXPECT_NE(std::count(delays.begin(), delays.end(), 1), 0);
    EXPECT_NE(std::count(delays.begin(), delays.end(), 2), 0);
    EXPECT_EQ(std::count(delays.begin(), delays.end(), 0), static_cast<long>(a.uavs.size()));  // t = 0 only
  }
}

}  // namespace
}  // namespace vp::core
