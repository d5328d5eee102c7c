// The `vertiport._vertiport` extension: the only translation unit that includes pybind11.
// The Python package (python/vertiport/) builds ParallelEnv, VectorEnv, spaces and the
// evaluation loop on top of the classes bound here.

#include "base/config_reader.h"
#include "controllers/controllers.h"
#include "core/simulator.h"
#include "python/env_core.h"

#include <nlohmann/json.hpp>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

namespace py = pybind11;

namespace vp::python {
namespace {

using ModelPtr = std::shared_ptr<const core::Model>;

ModelPtr LoadModel(const std::string& scenario, const py::dict& overrides) {
  core::ScenarioConfig config = core::LoadScenarioConfig(scenario);
  for (const auto& item : overrides) {
    const std::string key = py::str(item.first);
    double value = 0.0;
    try {
      value = item.second.cast<double>();
    } catch (const py::cast_error&) {
      throw io::ConfigError("override '" + key + "': value " + std::string(py::repr(item.second)) +
                            " is not a number");
    }
    ApplyOverride(&config, key, value);
  }
  geometry::VertiportStructure structure = geometry::VertiportStructure::Load(config.vertiport_file);
  try {
    return std::make_shared<const core::Model>(std::move(config), std::move(structure));
  } catch (const io::ConfigError& e) {
    throw io::ConfigError(scenario + ": " + e.what());
  }
}

py::dict ConfigDict(const core::Model& model) {
  const core::ScenarioConfig& c = model.config();
  py::dict d;
  d["name"] = c.name;
  d["vertiport_file"] = c.vertiport_file;
  d["seed"] = c.seed;
  d["dt"] = c.dt;
  d["horizon_steps"] = c.horizon_steps;
  d["airspace_lo"] = py::make_tuple(c.airspace_lo.x(), c.airspace_lo.y(), c.airspace_lo.z());
  d["airspace_hi"] = py::make_tuple(c.airspace_hi.x(), c.airspace_hi.y(), c.airspace_hi.z());
  d["num_uavs"] = c.num_uavs;
  d["uav_radius"] = c.uav_radius;
  d["v_max"] = c.v_max;
  d["a_max"] = c.a_max;
  d["landing_probability"] = c.landing_probability;
  d["start_radius"] = c.start_radius;
  d["num_nces"] = c.num_nces;
  d["nce_radius"] = c.nce_radius;
  d["nce_speed"] = c.nce_speed;
  d["delta"] = c.delta;
  d["eps_dis"] = c.eps_dis;
  d["eps_spd"] = c.eps_spd;
  d["sensing_range"] = c.sensing_range;
  d["reward_success"] = c.reward.success;
  d["reward_collision"] = c.reward.collision;
  d["reward_boundary"] = c.reward.boundary;
  d["reward_limit"] = c.reward.limit;
  d["reward_step"] = c.reward.step;
  d["reward_progress"] = c.reward.progress;
  // The two choices as the YAML spells them (the scenario table's echo).
  const nlohmann::json echo = core::ScenarioParamsJson(c);
  d["reward_unit"] = echo["reward"]["unit"].get<std::string>();
  d["reward_boundary_per"] = echo["reward"]["boundary_per"].get<std::string>();
  d["link_latency_ms"] = c.link.latency_ms;
  d["link_jitter_ms"] = c.link.jitter_ms;
  d["link_loss"] = c.link.loss;
  d["num_components"] = model.num_components();
  return d;
}

py::array_t<double> Vec3Rows(const std::vector<core::Vec3>& rows) {
  py::array_t<double> out({static_cast<py::ssize_t>(rows.size()), py::ssize_t{3}});
  auto m = out.mutable_unchecked<2>();
  for (py::ssize_t i = 0; i < static_cast<py::ssize_t>(rows.size()); ++i) {
    for (int k = 0; k < 3; ++k) m(i, k) = rows[i][k];
  }
  return out;
}

/// (a, ...) as messages describe a Python value: "shape (2, 3)" or "a list".
std::string ShapeOf(const py::handle& h) {
  if (!py::hasattr(h, "shape")) return std::string("a ") + std::string(py::str(py::type::of(h).attr("__name__")));
  return "shape " + std::string(py::str(h.attr("shape")));
}

/// The binding of EnvCore (python/env_core.h), the state behind ParallelEnv: Python values in
/// and out, the environment's logic in EnvCore.
class Env {
 public:
  Env(ModelPtr model, int max_entities) : core_(std::move(model), max_entities) {
    for (const std::string& name : core_.names()) py_names_.push_back(py::str(name));
  }

  const EnvCore& core() const { return core_; }
  const core::Model& model() const { return core_.model(); }
  const ModelPtr& model_ptr() const { return core_.model_ptr(); }
  const core::EpisodeState& state() const { return core_.state(); }
  std::int64_t generation() const { return core_.generation(); }
  bool has_reset() const { return core_.has_reset(); }

  void Reset(std::uint64_t seed, std::int64_t episode) { core_.Reset(seed, episode); }

  py::array_t<float> Observe(int uav) const {
    py::array_t<float> out(core_.layout().size);
    core_.Observe(uav, out.mutable_data());
    return out;
  }

  py::dict Observations() const {
    py::dict obs;
    for (int i : core_.ActiveUavs()) obs[py_names_[i]] = Observe(i);
    return obs;
  }

  py::list Agents() const {
    py::list agents;
    for (int i : core_.ActiveUavs()) agents.append(py_names_[i]);
    return agents;
  }

  /// PettingZoo step over a dict {agent: action(3)}: returns (observations, rewards,
  /// terminations, truncations, infos, agents), every dict keyed by the agents that were
  /// active at the start of the step; `agents` are those still active after it.
  py::tuple StepDicts(const py::dict& actions) {
    core_.BeginStep();
    for (const auto& item : actions) {
      const std::string key = py::str(item.first);
      const int uav = core_.ActiveIndex(key);
      core_.SetAction(uav, ReadAction(item.second, key));
    }
    const std::vector<AgentStep> steps = core_.FinishStep();

    py::dict obs, rewards, terms, truncs, infos;
    for (const AgentStep& a : steps) {
      const py::str& name = py_names_[a.uav];
      obs[name] = Observe(a.uav);
      rewards[name] = a.reward;
      terms[name] = a.terminated;
      truncs[name] = a.truncated;
      py::dict info;
      if (a.limit_exceeded) info["limit_exceeded"] = true;
      if (a.ended) {
        info["outcome"] = a.outcome;
        if (a.collided) {
          info["collision_with"] = a.collision_with;
          info["partner"] = a.partner;
        }
        if (a.arrived) info["arrival_time_s"] = a.arrival_time_s;
      }
      if (a.boundary_exit) info["boundary_exit"] = true;
      infos[name] = info;
    }
    return py::make_tuple(obs, rewards, terms, truncs, infos, Agents());
  }

  /// Low-level step with a (num_uavs, 3) array; rows of inactive UAVs are ignored.
  void StepArray(const py::handle& actions) {
    core_.RequireSteppable();
    auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(actions);
    const int n = core_.num_uavs();
    if (!a || a.ndim() != 2 || a.shape(0) != n || a.shape(1) != 3) {
      throw std::invalid_argument("step_array: actions must be a float array of shape (" +
                                  std::to_string(n) + ", 3), got " + ShapeOf(actions));
    }
    core_.StepRows(a.data());
  }

  py::array_t<double> LastRewards() const {
    const std::vector<double>& rewards = core_.result().rewards;
    py::array_t<double> out(static_cast<py::ssize_t>(rewards.size()));
    std::copy(rewards.begin(), rewards.end(), out.mutable_data());
    return out;
  }

  /// The full state (render()): arrays and per-UAV lists.
  py::dict StateDict() const {
    py::dict d;
    const core::EpisodeState& s = core_.state();
    d["seed"] = s.seed;
    d["episode"] = s.episode;
    d["t"] = s.t;
    d["time_s"] = s.t * core_.model().config().dt;
    d["done"] = s.done;
    std::vector<core::Vec3> p, v, start, dest, np, nv, nw;
    py::list status, mission, collision;
    std::vector<int> partner, end_step, exits, pad;
    std::vector<double> clearance, reward;
    for (const core::UavState& u : s.uavs) {
      p.push_back(u.p);
      v.push_back(u.v);
      start.push_back(u.mission.start);
      dest.push_back(u.mission.destination);
      status.append(core::ToString(u.status));
      mission.append(core::ToString(u.mission.type));
      collision.append(core::ToString(u.collision));
      partner.push_back(u.partner);
      end_step.push_back(u.end_step);
      exits.push_back(u.boundary_exits);
      pad.push_back(u.mission.pad);
      clearance.push_back(u.min_clearance);
      reward.push_back(u.episode_reward);
    }
    for (const core::NceState& n : s.nces) {
      np.push_back(n.p);
      nv.push_back(n.v);
      nw.push_back(n.waypoint);
    }
    d["uav_p"] = Vec3Rows(p);
    d["uav_v"] = Vec3Rows(v);
    d["uav_start"] = Vec3Rows(start);
    d["uav_destination"] = Vec3Rows(dest);
    d["uav_status"] = status;
    d["uav_mission"] = mission;
    d["uav_collision"] = collision;
    d["uav_partner"] = partner;
    d["uav_end_step"] = end_step;
    d["uav_boundary_exits"] = exits;
    d["uav_pad"] = pad;
    d["uav_min_clearance"] = clearance;
    d["uav_episode_reward"] = reward;
    d["nce_p"] = Vec3Rows(np);
    d["nce_v"] = Vec3Rows(nv);
    d["nce_waypoint"] = Vec3Rows(nw);
    d["non_finite_actions"] = s.non_finite_actions;
    return d;
  }

 private:
  /// A Python value as an action of 3 numbers (its finiteness is EnvCore's check).
  static core::Vec3 ReadAction(const py::handle& value, const std::string& who) {
    py::array_t<double, py::array::c_style | py::array::forcecast> a;
    try {
      a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(value);
    } catch (const py::error_already_set&) {
      a = {};
    }
    if (!a || a.ndim() != 1 || a.shape(0) != 3) {
      PyErr_Clear();
      throw std::invalid_argument("step: action for '" + who + "' must be 3 numbers (shape (3,), m/s^2), got " +
                                  ShapeOf(value));
    }
    const double* d = a.data();
    return core::Vec3(d[0], d[1], d[2]);
  }

  EnvCore core_;
  std::vector<py::str> py_names_;
};

/// n environments stepped in C++ into preallocated numpy arrays.
class VectorEnvBinding {
 public:
  VectorEnvBinding(ModelPtr model, int num_envs, std::uint64_t seed, int max_entities)
      : model_(std::move(model)), layout_(MakeLayout(*model_, max_entities)) {
    if (num_envs < 1) throw std::invalid_argument("VectorEnv: n = " + std::to_string(num_envs) + " must be >= 1");
    const py::ssize_t n = num_envs, u = model_->config().num_uavs;
    actions_ = py::array_t<double>({n, u, py::ssize_t{3}});
    std::fill(actions_.mutable_data(), actions_.mutable_data() + n * u * 3, 0.0);
    observations_ = py::array_t<float>({n, u, static_cast<py::ssize_t>(layout_.size)});
    agent_mask_ = py::array_t<bool>({n, u});
    rewards_ = py::array_t<double>({n, u});
    terminated_ = py::array_t<bool>({n, u});
    truncated_ = py::array_t<bool>({n, u});
    events_ = py::array_t<std::uint8_t>({n, u});
    collision_kind_ = py::array_t<std::int8_t>({n, u});
    done_ = py::array_t<bool>(n);
    episode_ = py::array_t<std::int64_t>(n);
    t_ = py::array_t<std::int32_t>(n);
    BatchBuffers b;
    b.actions = actions_.mutable_data();
    b.observations = observations_.mutable_data();
    b.agent_mask = reinterpret_cast<std::uint8_t*>(agent_mask_.mutable_data());
    b.rewards = rewards_.mutable_data();
    b.terminated = reinterpret_cast<std::uint8_t*>(terminated_.mutable_data());
    b.truncated = reinterpret_cast<std::uint8_t*>(truncated_.mutable_data());
    b.events = events_.mutable_data();
    b.collision_kind = collision_kind_.mutable_data();
    b.done = reinterpret_cast<std::uint8_t*>(done_.mutable_data());
    b.episode = episode_.mutable_data();
    b.t = t_.mutable_data();
    batch_ = std::make_unique<Batch>(*model_, seed, num_envs, layout_, b);
    step_result_ = py::make_tuple(observations_, rewards_, terminated_, truncated_, done_);
  }

  void Reset(std::uint64_t seed) {
    std::unique_lock<std::mutex> lock(stepping_, std::try_to_lock);
    if (!lock.owns_lock()) throw std::runtime_error("VectorEnv.reset: stepping in another thread");
    batch_->Reset(seed);
  }

  /// Copies `actions` (if not None) into the action buffer, checks it, steps. Returns the
  /// same tuple object every call (observations, rewards, terminated, truncated, done).
  py::tuple Step(const py::object& actions) {
    if (!actions.is_none()) {
      const int n = batch_->size(), u = model_->config().num_uavs;
      auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(actions);
      if (!a || a.ndim() != 3 || a.shape(0) != n || a.shape(1) != u || a.shape(2) != 3) {
        PyErr_Clear();
        const std::string got = py::hasattr(actions, "shape") ? "shape " + std::string(py::str(actions.attr("shape")))
                                                               : std::string(py::str(py::type::of(actions).attr("__name__")));
        throw std::invalid_argument("VectorEnv.step: actions must have shape (" + std::to_string(n) + ", " +
                                    std::to_string(u) + ", 3), got " + got);
      }
      if (a.ptr() != actions_.ptr()) {
        std::copy(a.data(), a.data() + static_cast<std::size_t>(n) * u * 3, actions_.mutable_data());
      }
    }
    // The GIL is released while stepping: refuse a second thread instead of racing on the buffers.
    std::unique_lock<std::mutex> lock(stepping_, std::try_to_lock);
    if (!lock.owns_lock()) throw std::runtime_error("VectorEnv.step: already stepping in another thread");
    batch_->CheckActions();
    {
      py::gil_scoped_release release;
      batch_->Step();
    }
    return step_result_;
  }

  ModelPtr model_;
  ObservationLayout layout_;
  py::array_t<double> actions_, rewards_;
  py::array_t<float> observations_;
  py::array_t<bool> agent_mask_, terminated_, truncated_, done_;
  py::array_t<std::uint8_t> events_;
  py::array_t<std::int8_t> collision_kind_;
  py::array_t<std::int64_t> episode_;
  py::array_t<std::int32_t> t_;
  std::unique_ptr<Batch> batch_;
  py::tuple step_result_;
  std::mutex stepping_;
};

/// Python's Controller over ControllerCore.
class ControllerBinding {
 public:
  ControllerBinding(const std::string& name, const Env& env, const std::string& safety)
      : core_(name, env.core(), safety) {}
  py::array_t<double> Act(const Env& env) { return Vec3Rows(core_.Act(env.core())); }
  void EndEpisode(const Env& env) { core_.EndEpisode(env.core()); }
  std::string Stats() const { return core_.StatsJson(); }
  std::string name() const { return core_.name(); }
  std::string placement() const { return core_.placement(); }

 private:
  ControllerCore core_;
};

/// Python's SafetyFilter over SafetyFilterCore.
class SafetyFilterBinding {
 public:
  SafetyFilterBinding(const Env& env, const std::string& safety) : core_(env.core(), safety) {}

  /// Returns (safe actions (U, 3), modified (U,) bool); rows of inactive UAVs are copied.
  py::tuple Filter(const Env& env, const py::handle& proposed) {
    core_.RequireEnv(env.core());
    const int n = core_.num_uavs();
    auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(proposed);
    if (!a || a.ndim() != 2 || a.shape(0) != n || a.shape(1) != 3) {
      PyErr_Clear();
      throw std::invalid_argument("SafetyFilter.filter: actions must have shape (" + std::to_string(n) + ", 3)");
    }
    py::array_t<double> out({py::ssize_t{n}, py::ssize_t{3}});
    py::array_t<bool> modified(n);
    core_.Filter(env.core(), a.data(), out.mutable_data(), modified.mutable_data());
    return py::make_tuple(out, modified);
  }

  std::string Stats() const { return core_.StatsJson(); }

 private:
  SafetyFilterCore core_;
};

/// Python's RunAccumulator over RunAccumulatorCore.
class RunAccumulator {
 public:
  void AddEpisode(const Env& env) { core_.AddEpisode(env.core()); }
  void AddLimitSteps(std::int64_t n) { core_.AddLimitSteps(n); }
  void SetWallTime(double s) { core_.SetWallTime(s); }
  std::string SummaryJson() const { return core_.SummaryJson(); }
  py::list Missions() const {
    py::list out;
    for (const core::MissionRecord& m : core_.missions()) {
      py::dict d;
      d["episode"] = m.episode;
      d["uav"] = m.uav;
      d["mission"] = core::ToString(m.type);
      d["outcome"] = core::ToString(m.outcome);
      d["collision"] = core::ToString(m.collision);
      d["partner"] = m.partner;
      d["arrival_time_s"] = m.arrival_time_s;
      d["boundary_exits"] = m.boundary_exits;
      d["min_clearance_m"] = m.min_clearance_m;
      d["reward"] = m.reward;
      out.append(d);
    }
    return out;
  }

 private:
  RunAccumulatorCore core_;
};

py::dict LayoutDict(const ObservationLayout& l) {
  py::dict d;
  d["size"] = l.size;
  d["max_entities"] = l.max_entities;
  d["ego"] = py::make_tuple(l.ego_offset, core::kEgoFeatures);
  d["entities"] = py::make_tuple(l.entities_offset, l.max_entities * core::kEntityFeatures);
  d["entity_mask"] = py::make_tuple(l.mask_offset, l.max_entities);
  d["ego_features"] = std::vector<std::string>{"dest_rel_x", "dest_rel_y", "dest_rel_z", "p_x", "p_y", "p_z",
                                               "v_x", "v_y", "v_z"};
  // Placed by the indices of core/observation.h, so a reader can look a feature up by name.
  namespace ef = core::entity_feature;
  std::vector<std::string> entity(core::kEntityFeatures);
  const char* types[] = {"is_uav", "is_nce", "is_structure"};
  for (int i = 0; i < 3; ++i) {
    const std::string axis(1, "xyz"[i]);
    entity[ef::kTypeOneHot + i] = types[i];
    entity[ef::kRelativePosition + i] = "rel_p_" + axis;
    entity[ef::kRelativeVelocity + i] = "rel_v_" + axis;
    entity[ef::kAxis + i] = "axis_" + axis;
  }
  entity[ef::kRadius] = "radius";
  entity[ef::kHalfLength] = "half_length";
  entity[ef::kSurfaceDistance] = "surface_distance";
  d["entity_features"] = entity;
  return d;
}

py::tuple SignedDistance(const geometry::VertiportStructure& structure, const py::handle& points) {
  auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(points);
  if (!a || a.ndim() < 1 || a.shape(a.ndim() - 1) != 3) {
    PyErr_Clear();
    throw std::invalid_argument("signed_distance: points must be an array of shape (..., 3), m");
  }
  const py::ssize_t count = a.size() / 3;
  std::vector<py::ssize_t> shape(a.shape(), a.shape() + a.ndim() - 1);
  py::array_t<double> dist(shape);
  py::array_t<std::int32_t> comp(shape);
  const double* p = a.data();
  double* d = dist.mutable_data();
  std::int32_t* c = comp.mutable_data();
  {
    py::gil_scoped_release release;
    for (py::ssize_t i = 0; i < count; ++i) {
      const geometry::StructureDistance sd = structure.PointDistance(core::Vec3(p[3 * i], p[3 * i + 1], p[3 * i + 2]));
      d[i] = sd.signed_distance;
      c[i] = sd.component;
    }
  }
  return py::make_tuple(dist, comp);
}

}  // namespace
}  // namespace vp::python

PYBIND11_MODULE(_vertiport, m) {
  using namespace vp::python;
  using vp::core::Model;
  m.doc() = "C++ core of the vertiport testbed (see the vertiport package for the Python API)";
  m.attr("source_dir") = VP_SOURCE_DIR;
  m.attr("with_learning") = vp::controllers::WithLearning();
  m.attr("override_names") = OverrideNames();
  // Bad user input is a ValueError carrying the C++ message (file, field, value).
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const vp::io::ConfigError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    }
  });

  py::class_<Model, std::shared_ptr<Model>>(m, "Model")
      .def_property_readonly("config", [](const Model& model) { return ConfigDict(model); })
      .def_property_readonly("components", [](const Model& model) {
        py::list out;
        for (const auto& c : model.structure().components()) {
          py::dict d;
          d["name"] = c.name;
          d["kind"] = vp::geometry::ToString(c.kind);
          d["shape"] = vp::geometry::ToString(c.shape.kind);
          const vp::geometry::Cylinder& cyl = c.shape.cylinder;
          d["center"] = py::make_tuple(cyl.center.x(), cyl.center.y(), cyl.center.z());
          d["axis"] = py::make_tuple(cyl.axis.x(), cyl.axis.y(), cyl.axis.z());
          d["radius"] = cyl.radius;
          d["half_length"] = cyl.half_length();
          out.append(d);
        }
        return out;
      })
      .def("signed_distance", [](const Model& model, const py::handle& pts) { return SignedDistance(model.structure(), pts); },
           py::arg("points"));
  m.def("load_model", [](const std::string& s, const py::dict& o) { return std::const_pointer_cast<Model>(LoadModel(s, o)); },
        py::arg("scenario"), py::arg("overrides") = py::dict());
  m.def("layout", [](const Model& model, int k) { return LayoutDict(MakeLayout(model, k)); }, py::arg("model"),
        py::arg("max_entities") = -1);

  py::class_<vp::geometry::VertiportStructure>(m, "Structure")
      .def(py::init([](const std::string& path) { return vp::geometry::VertiportStructure::Load(path); }), py::arg("path"))
      .def("signed_distance", &SignedDistance, py::arg("points"));

  py::class_<Env>(m, "Env")
      .def(py::init([](const std::shared_ptr<Model>& model, int k) { return std::make_unique<Env>(model, k); }),
           py::arg("model"), py::arg("max_entities") = -1)
      .def("reset", &Env::Reset, py::arg("seed"), py::arg("episode") = 0)
      .def("step_dicts", &Env::StepDicts, py::arg("actions"))
      .def("step_array", &Env::StepArray, py::arg("actions"))
      .def("observations", &Env::Observations)
      .def("observe", &Env::Observe, py::arg("uav"))
      .def("agents", &Env::Agents)
      .def("state", &Env::StateDict)
      .def("last_rewards", &Env::LastRewards)
      .def_property_readonly("layout", [](const Env& e) { return LayoutDict(e.core().layout()); })
      .def_property_readonly("names", [](const Env& e) { return e.core().names(); })
      .def_property_readonly("model", [](const Env& e) { return std::const_pointer_cast<Model>(e.model_ptr()); })
      .def_property_readonly("done", [](const Env& e) { return e.state().done; })
      .def_property_readonly("t", [](const Env& e) { return e.state().t; })
      .def_property_readonly("episode", [](const Env& e) { return e.state().episode; })
      .def_property_readonly("has_reset", &Env::has_reset);

  py::class_<VectorEnvBinding>(m, "VectorEnvCore")
      .def(py::init([](const std::shared_ptr<Model>& model, int n, std::uint64_t seed, int k) {
             return std::make_unique<VectorEnvBinding>(model, n, seed, k);
           }),
           py::arg("model"), py::arg("n"), py::arg("seed"), py::arg("max_entities") = -1)
      .def("reset", &VectorEnvBinding::Reset, py::arg("seed"))
      .def("step", &VectorEnvBinding::Step, py::arg("actions") = py::none())
      .def_readonly("actions", &VectorEnvBinding::actions_)
      .def_readonly("observations", &VectorEnvBinding::observations_)
      .def_readonly("agent_mask", &VectorEnvBinding::agent_mask_)
      .def_readonly("rewards", &VectorEnvBinding::rewards_)
      .def_readonly("terminated", &VectorEnvBinding::terminated_)
      .def_readonly("truncated", &VectorEnvBinding::truncated_)
      .def_readonly("events", &VectorEnvBinding::events_)
      .def_readonly("collision_kind", &VectorEnvBinding::collision_kind_)
      .def_readonly("done", &VectorEnvBinding::done_)
      .def_readonly("episode", &VectorEnvBinding::episode_)
      .def_readonly("t", &VectorEnvBinding::t_)
      .def_property_readonly("layout", [](const VectorEnvBinding& v) { return LayoutDict(v.layout_); })
      .def_property_readonly("agent_steps", [](const VectorEnvBinding& v) { return v.batch_->agent_steps(); })
      .def_property_readonly("episodes_done", [](const VectorEnvBinding& v) { return v.batch_->env().episodes_done(); });

  py::class_<ControllerBinding>(m, "Controller")
      .def(py::init<const std::string&, const Env&, const std::string&>(), py::arg("name"),
           py::arg("env"), py::arg("safety") = "none")
      .def("act", &ControllerBinding::Act, py::arg("env"))
      .def("end_episode", &ControllerBinding::EndEpisode, py::arg("env"))
      .def("stats_json", &ControllerBinding::Stats)
      .def_property_readonly("name", &ControllerBinding::name)
      .def_property_readonly("placement", &ControllerBinding::placement);

  py::class_<SafetyFilterBinding>(m, "SafetyFilter")
      .def(py::init<const Env&, const std::string&>(), py::arg("env"),
           py::arg("safety") = "ipopt,braking_decel=0.5")
      .def("filter", &SafetyFilterBinding::Filter, py::arg("env"), py::arg("actions"))
      .def("stats_json", &SafetyFilterBinding::Stats);

  py::class_<RunAccumulator>(m, "RunAccumulator")
      .def(py::init<>())
      .def("add_episode", &RunAccumulator::AddEpisode, py::arg("env"))
      .def("add_limit_steps", &RunAccumulator::AddLimitSteps)
      .def("set_wall_time", &RunAccumulator::SetWallTime)
      .def("summary_json", &RunAccumulator::SummaryJson)
      .def("missions", &RunAccumulator::Missions);
}
