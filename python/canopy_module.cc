// _canopy: the C++ side of the `canopy` Python package (python/canopy/__init__.py). It binds
// scenarios, whole trials and the stepped simulation; the package adds the numpy views and
// Python conveniences on top. The GIL is released while C++ runs.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cstdlib>
#include <filesystem>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "experiments/config_io.h"
#include "experiments/flight_render.h"
#include "experiments/run_directory.h"
#include "experiments/scenario.h"
#include "experiments/simulation.h"
#include "experiments/trial.h"
#include "world_gen/world_io.h"

namespace py = pybind11;

namespace canopy::experiments {
namespace {

using Array = py::array_t<double, py::array::c_style>;

// A (rows, cols) float64 array, filled by `fill(row_major_data)`.
template <class Fill>
Array NewArray(py::ssize_t rows, py::ssize_t cols, Fill&& fill) {
  Array a({rows, cols});
  fill(a.mutable_data());
  return a;
}

Scenario Builtin(const std::string& name) {
  for (const BuiltinScenario& b : BuiltinScenarios()) {
    if (b.name == name) return LoadScenario(name);
  }
  std::string names;
  for (const BuiltinScenario& b : BuiltinScenarios()) {
    names += std::string(names.empty() ? "" : ", ") + b.name;
  }
  throw InputError("'" + PrintableValue(name) + "' is not a built-in scenario (" + names + ")");
}

// trajectory.csv text as its column names and a (rows, columns) array of its numbers ("nan"
// cells read as NaN).
std::pair<std::vector<std::string>, Array> CsvToArray(const std::string& text) {
  std::istringstream in(text);
  std::string line;
  std::vector<std::string> names;
  if (std::getline(in, line)) {
    std::stringstream ls(line);
    for (std::string c; std::getline(ls, c, ',');) names.push_back(c);
  }
  std::vector<double> values;
  py::ssize_t rows = 0;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    const char* p = line.c_str();
    for (std::size_t c = 0; c < names.size(); ++c) {
      char* end = nullptr;
      values.push_back(std::strtod(p, &end));
      if (end == p || (c + 1 < names.size() && *end != ',')) {
        throw InputError("trajectory.csv:" + std::to_string(rows + 2) + ": malformed row");
      }
      p = end + 1;
    }
    ++rows;
  }
  const auto cols = static_cast<py::ssize_t>(names.size());
  return {names, NewArray(rows, cols, [&](double* d) {
            std::copy(values.begin(), values.end(), d);
          })};
}

py::dict WorldDict(const world_gen::GeneratedWorld& g) {
  const world_gen::WorldDescription& w = g.world;
  py::dict d;
  d["name"] = w.name;
  d["ground_z"] = w.ground_z;
  d["bounds_min"] = Eigen::Vector2d(w.bounds_min);
  d["bounds_max"] = Eigen::Vector2d(w.bounds_max);
  d["trees"] = NewArray(static_cast<py::ssize_t>(w.cylinders.size()), 4, [&](double* p) {
    for (const world_gen::Cylinder& c : w.cylinders) {
      *p++ = c.center_W.x(), *p++ = c.center_W.y(), *p++ = c.radius, *p++ = c.height;
    }
  });
  d["boxes"] = NewArray(static_cast<py::ssize_t>(w.boxes.size()), 7, [&](double* p) {
    for (const world_gen::Box& b : w.boxes) {
      for (int i = 0; i < 3; ++i) *p++ = b.center_W[i];
      for (int i = 0; i < 3; ++i) *p++ = b.half_extents[i];
      *p++ = b.yaw;
    }
  });
  d["start"] = Eigen::Vector3d(g.start_W);
  d["goal"] = Eigen::Vector3d(g.goal_W);
  d["json"] = world_gen::WorldToJson(w);
  return d;
}

// A whole trial, as `canopy run` flies it: the texts of its run directory.
struct TrialTexts {
  std::string trajectory_csv, events_csv, metrics_json, plans_jsonl;
  world_gen::GeneratedWorld world;
};

TrialTexts RunWhole(Scenario scenario, std::optional<std::uint64_t> seed) {
  if (seed) scenario.seed = *seed;
  const std::unique_ptr<Simulation> sim = BuildSimulation(scenario);
  sim->Run();
  return {sim->trajectory_csv(), sim->events_csv(), MetricsToJson(sim->metrics()),
          sim->plans_jsonl(), sim->world()};
}

UavControl ControlOf(const std::string& name) {
  if (name == "autopilot") return UavControl::kAutopilot;
  if (name == "reference") return UavControl::kReference;
  if (name == "rotor_speeds") return UavControl::kRotorSpeeds;
  if (name == "thrust_body_rates") return UavControl::kThrustBodyRates;
  throw InputError("control '" + PrintableValue(name) +
                   "' is not one of autopilot, reference, rotor_speeds, thrust_body_rates");
}

// The stepped simulation, as Python holds it.
class PySimulation {
 public:
  PySimulation(Scenario scenario, std::optional<std::uint64_t> seed) {
    if (seed) scenario.seed = *seed;
    sim_ = BuildSimulation(scenario);
  }

  // Advances n control ticks (fewer when the trial ends); returns the ticks taken.
  int Step(int n) {
    if (n < 0) throw InputError("step: n must be >= 0");
    int taken = 0;
    for (; taken < n && !sim_->done(); ++taken) {
      for (int k = 0; k < sim_->control_every() && !sim_->done(); ++k) sim_->Step();
    }
    if (sim_->done()) sim_->Finish();
    return taken;
  }
  void Run() {
    sim_->Run();
  }

  Array States() const {
    return NewArray(sim_->num_uavs(), 13, [&](double* p) {
      for (int i = 0; i < sim_->num_uavs(); ++i) {
        const physics::BodyState s = sim_->Snapshot(i).state;
        for (int k = 0; k < 3; ++k) *p++ = s.p_W[k];
        for (int k = 0; k < 3; ++k) *p++ = s.v_W[k];
        *p++ = s.q_WB.w(), *p++ = s.q_WB.x(), *p++ = s.q_WB.y(), *p++ = s.q_WB.z();
        for (int k = 0; k < 3; ++k) *p++ = s.w_B[k];
      }
    });
  }
  Array RotorSpeeds() const {
    return NewArray(sim_->num_uavs(), 4, [&](double* p) {
      for (int i = 0; i < sim_->num_uavs(); ++i) {
        const Eigen::Vector4d w = sim_->Snapshot(i).rotor_speed;
        for (int k = 0; k < 4; ++k) *p++ = w[k];
      }
    });
  }
  Array References() const {
    return NewArray(sim_->num_uavs(), 10, [&](double* p) {
      for (int i = 0; i < sim_->num_uavs(); ++i) {
        const vehicles::FlatOutput r = sim_->Snapshot(i).reference;
        for (int k = 0; k < 3; ++k) *p++ = r.p_W[k];
        for (int k = 0; k < 3; ++k) *p++ = r.v_W[k];
        for (int k = 0; k < 3; ++k) *p++ = r.a_W[k];
        *p++ = r.yaw;
      }
    });
  }
  std::vector<bool> Crashed() const {
    std::vector<bool> out;
    for (int i = 0; i < sim_->num_uavs(); ++i) out.push_back(sim_->Snapshot(i).crashed);
    return out;
  }
  std::vector<bool> Arrived() const {
    std::vector<bool> out;
    for (int i = 0; i < sim_->num_uavs(); ++i) out.push_back(sim_->Snapshot(i).arrived);
    return out;
  }
  // UAV i's adopted plan from now on, sampled every dt over horizon_s: rows [t, x, y, z, yaw]
  // (empty for missions without an onboard planner).
  Array Plan(int i, double horizon_s, double dt) const {
    CheckUav(i);
    if (!(dt > 0.0) || !(horizon_s >= 0.0) || horizon_s / dt > 1e6) {
      throw InputError("plan: need dt > 0 and 0 <= horizon_s <= 1e6 dt");
    }
    const planner::Autopilot* a = sim_->autopilot(i);
    if (a == nullptr) return NewArray(0, 5, [](double*) {});
    const auto n = static_cast<py::ssize_t>(horizon_s / dt) + 1;
    const double t0 = sim_->time();
    return NewArray(n, 5, [&](double* p) {
      for (py::ssize_t k = 0; k < n; ++k) {
        const double t = t0 + static_cast<double>(k) * dt;
        const planner::TrackingReference r = a->AgentReference(i, t);
        *p++ = t, *p++ = r.p_W.x(), *p++ = r.p_W.y(), *p++ = r.p_W.z(), *p++ = r.yaw;
      }
    });
  }

  void SetControl(int i, const std::string& control) {
    CheckUav(i);
    sim_->SetControl(i, ControlOf(control));
  }
  void CommandRotorSpeeds(int i, const Eigen::Vector4d& w) {
    CheckUav(i);
    UserCommand c = commands_.at(static_cast<size_t>(i));
    c.rotor_speed = w;
    Command(i, c);
  }
  void CommandThrustBodyRates(int i, double thrust, const Eigen::Vector3d& rates) {
    CheckUav(i);
    UserCommand c = commands_.at(static_cast<size_t>(i));
    c.thrust = thrust;
    c.body_rate_B = rates;
    Command(i, c);
  }
  void CommandReference(int i, const Eigen::Vector3d& p, const Eigen::Vector3d& v,
                        const Eigen::Vector3d& a, double yaw, double yaw_rate) {
    CheckUav(i);
    UserCommand c = commands_.at(static_cast<size_t>(i));
    c.reference.p_W = p;
    c.reference.v_W = v;
    c.reference.a_W = a;
    c.reference.j_W.setZero();
    c.reference.yaw = yaw;
    c.reference.yaw_rate = yaw_rate;
    Command(i, c);
  }

  py::dict Vehicle() const {
    const vehicles::QuadrotorModel& m = sim_->model();
    py::dict d;
    d["mass"] = m.mass();
    d["inertia"] = Eigen::Vector3d(m.inertia_B());
    d["kf"] = m.kf();
    d["km"] = m.km();
    d["hover_speed"] = m.HoverSpeed();
    d["min_speed"] = m.min_speed();
    d["max_speed"] = m.max_speed();
    d["motor_time_constant"] = m.motor_time_constant();
    d["max_thrust"] = m.MaxThrust();
    return d;
  }

  Simulation& sim() { return *sim_; }
  const Simulation& sim() const { return *sim_; }

 private:
  void CheckUav(int i) const {
    if (i < 0 || i >= sim_->num_uavs()) {
      throw InputError("uav " + std::to_string(i) + ": not in [0, " +
                       std::to_string(sim_->num_uavs()) + ")");
    }
    if (commands_.empty()) commands_.resize(static_cast<size_t>(sim_->num_uavs()));
  }
  void Command(int i, const UserCommand& c) {
    try {
      sim_->Command(i, c);
    } catch (const std::invalid_argument& e) {
      throw InputError(std::string("command: ") + e.what());
    }
    commands_[static_cast<size_t>(i)] = c;
  }

  std::unique_ptr<Simulation> sim_;
  mutable std::vector<UserCommand> commands_;
};

}  // namespace
}  // namespace canopy::experiments

PYBIND11_MODULE(_canopy, m) {
  using namespace canopy::experiments;
  m.doc() = "Canopy's C++ core; use the `canopy` package.";

  static py::exception<InputError> input_error(m, "InputError", PyExc_ValueError);
  static py::exception<ScenarioError> scenario_error(m, "ScenarioError", input_error.ptr());
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const ScenarioError& e) {
      py::object err = py::handle(scenario_error.ptr())(e.what());
      err.attr("file") = e.file();
      err.attr("line") = e.line();
      err.attr("key") = e.key();
      PyErr_SetObject(scenario_error.ptr(), err.ptr());
    } catch (const InputError& e) {
      input_error(e.what());
    }
  });

  py::class_<Scenario>(m, "Scenario")
      .def_static("load", &LoadScenario, py::arg("path"),
                  "A scenario file (YAML) or a built-in scenario's name.")
      .def_static("builtin", &Builtin, py::arg("name"))
      .def_static("from_yaml", &ParseScenario, py::arg("text"), py::arg("source") = "<string>")
      .def("to_yaml", &ScenarioToYaml)
      .def("copy", [](const Scenario& s) { return s; })
      .def_readwrite("name", &Scenario::name)
      .def_readwrite("seed", &Scenario::seed)
      .def_property_readonly("num_uavs", [](const Scenario& s) { return s.mission.num_uavs; })
      .def_property_readonly("source_file", [](const Scenario& s) { return s.source_file; });

  m.def("builtin_names", [] {
    std::vector<std::string> names;
    for (const BuiltinScenario& b : BuiltinScenarios()) names.push_back(b.name);
    return names;
  });

  m.def(
      "_run_whole",
      [](const Scenario& s, std::optional<std::uint64_t> seed) {
        TrialTexts t;
        {
          py::gil_scoped_release release;
          t = RunWhole(s, seed);
        }
        py::dict d;
        d["trajectory_csv"] = t.trajectory_csv;
        d["events_csv"] = t.events_csv;
        d["metrics_json"] = t.metrics_json;
        d["plans_jsonl"] = t.plans_jsonl;
        d["world"] = WorldDict(t.world);
        return d;
      },
      py::arg("scenario"), py::arg("seed") = py::none());
  m.def(
      "_run_to_directory",
      [](Scenario s, std::optional<std::uint64_t> seed, const std::string& out) {
        if (seed) s.seed = *seed;
        TrialOptions options;
        options.out_dir = out;
        py::gil_scoped_release release;
        RunTrial(s, options);
      },
      py::arg("scenario"), py::arg("seed"), py::arg("out"));
  m.def("_csv_to_array", &CsvToArray, py::arg("text"));
  m.def(
      "_generate_world",
      [](const Scenario& s) {
        canopy::world_gen::GeneratedWorld g;
        {
          py::gil_scoped_release release;
          try {
            g = BuildWorld(s);
          } catch (const ScenarioError&) {
            throw;
          } catch (const std::exception& e) {
            throw ScenarioError(s.source_file, 0, "world", std::string("cannot be generated: ") +
                                                               e.what());
          }
        }
        return WorldDict(g);
      },
      py::arg("scenario"));
  m.def(
      "_world_from_json",
      [](const std::string& text, const std::string& source) {
        canopy::world_gen::GeneratedWorld g;
        try {
          g.world = canopy::world_gen::WorldFromJson(text, source);
        } catch (const std::invalid_argument& e) {
          throw InputError(e.what());
        }
        return WorldDict(g);
      },
      py::arg("text"), py::arg("source"));
  m.def(
      "_render",
      [](const std::string& run_dir, const std::string& view, const std::string& out,
         double at) {
        std::optional<VideoView> kind;
        for (const auto& n : kVideoViewNames) {
          if (view == n.name) kind = n.value;
        }
        if (!kind) {
          throw InputError("view '" + PrintableValue(view) +
                           "' is not one of chase, top, fixed, side_by_side");
        }
        std::string error;
        {
          py::gil_scoped_release release;
          error = RenderRunDirectory(run_dir, *kind, out, at);
        }
        if (!error.empty()) throw std::runtime_error("render: " + error);
        // Written into the run directory: a later run that replaces the directory removes it.
        const std::filesystem::path out_path = std::filesystem::absolute(out).lexically_normal();
        if (out_path.parent_path() == std::filesystem::absolute(run_dir).lexically_normal()) {
          AddToRunManifest(out_path.parent_path(), out_path.filename().string());
        }
      },
      py::arg("run_dir"), py::arg("view"), py::arg("out"), py::arg("at"));

  py::class_<PySimulation>(m, "_Simulation")
      .def(py::init([](const Scenario& s, std::optional<std::uint64_t> seed) {
             py::gil_scoped_release release;
             return std::make_unique<PySimulation>(s, seed);
           }),
           py::arg("scenario"), py::arg("seed") = py::none())
      .def("step", &PySimulation::Step, py::arg("n") = 1,
           py::call_guard<py::gil_scoped_release>())
      .def("run", &PySimulation::Run, py::call_guard<py::gil_scoped_release>())
      .def_property_readonly("time", [](const PySimulation& p) { return p.sim().time(); })
      .def_property_readonly("done", [](const PySimulation& p) { return p.sim().done(); })
      .def_property_readonly("num_uavs", [](const PySimulation& p) { return p.sim().num_uavs(); })
      .def_property_readonly("control_period",
                             [](const PySimulation& p) {
                               return p.sim().control_every() / p.sim().scenario().rates.physics_hz;
                             })
      .def_property_readonly("physics_dt",
                             [](const PySimulation& p) {
                               return 1.0 / p.sim().scenario().rates.physics_hz;
                             })
      .def("states", &PySimulation::States)
      .def("rotor_speeds", &PySimulation::RotorSpeeds)
      .def("references", &PySimulation::References)
      .def("crashed", &PySimulation::Crashed)
      .def("arrived", &PySimulation::Arrived)
      .def("plan", &PySimulation::Plan, py::arg("uav"), py::arg("horizon_s"), py::arg("dt"))
      .def("set_control", &PySimulation::SetControl, py::arg("uav"), py::arg("control"))
      .def("command_rotor_speeds", &PySimulation::CommandRotorSpeeds, py::arg("uav"),
           py::arg("speeds"))
      .def("command_thrust_body_rates", &PySimulation::CommandThrustBodyRates, py::arg("uav"),
           py::arg("thrust"), py::arg("body_rates"))
      .def("command_reference", &PySimulation::CommandReference, py::arg("uav"), py::arg("p"),
           py::arg("v"), py::arg("a"), py::arg("yaw"), py::arg("yaw_rate"))
      .def("vehicle", &PySimulation::Vehicle)
      .def("metrics_json",
           [](const PySimulation& p) { return MetricsToJson(p.sim().MetricsSoFar()); })
      .def("trajectory_csv", [](const PySimulation& p) { return p.sim().trajectory_csv(); })
      .def("events_csv", [](const PySimulation& p) { return p.sim().events_csv(); })
      .def("world", [](const PySimulation& p) { return WorldDict(p.sim().world()); });
}
