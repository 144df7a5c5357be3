// Python binding of the cueing pipeline (pipeline.hpp) and its stages (cueing.hpp,
// vestibular.hpp): conversion only. The runs over series release the GIL.
#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "common.hpp"
#include "cueing_common.hpp"
#include "hexapilot/batch.hpp"
#include "hexapilot/mpc.hpp"
#include "hexapilot/pipeline.hpp"

namespace hexapilot::bindings {

namespace {

AircraftSample aircraft(const py::object& force, const py::object& rate) {
  AircraftSample s;
  auto f = py::array_t<double, py::array::forcecast>::ensure(force);
  auto r = py::array_t<double, py::array::forcecast>::ensure(rate);
  if (!f || f.size() != 3 || !r || r.size() != 3)
    throw py::value_error(
        "an aircraft sample is a specific force (3,) [m/s^2] and an angular velocity (3,) [rad/s]");
  for (int i = 0; i < 3; ++i) s.force[i] = f.data()[i], s.rate[i] = r.data()[i];
  return s;
}

Vec6 six(const py::object& obj, const char* name) {
  auto a = py::array_t<double, py::array::forcecast>::ensure(obj);
  if (!a || a.size() != 6) throw py::value_error(std::string(name) + " must be a (6,) array of numbers");
  Vec6 v;
  for (int i = 0; i < 6; ++i) v[i] = a.data()[i];
  return v;
}

// The settings from the Python arguments, each checked where it enters (as_number, as_name: a
// bool or a string is no number, a number no name).
PipelineSettings settings_of(const py::handle& dt_obj, const py::object& head, bool hold,
                             const py::object& torque_limit, const py::object& ranges,
                             const py::handle& source_obj) {
  const double dt = as_number(dt_obj, "dt");
  const std::string source = as_name(source_obj, "source");
  PipelineSettings s;
  s.loop.dt = dt;
  s.loop.hold = hold;
  if (!torque_limit.is_none()) {
    s.loop.saturate = true;
    if (py::isinstance<py::float_>(torque_limit) || py::isinstance<py::int_>(torque_limit))
      s.loop.torque_limit = Vec6::Constant(as_number(torque_limit, "torque_limit"));
    else
      s.loop.torque_limit = as_vector<6>(torque_limit, "torque_limit");
  }
  if (!head.is_none()) {
    auto h = py::array_t<double, py::array::forcecast>::ensure(head);
    if (!h || h.size() != 3 || !std::isfinite(h.data()[0]) || !std::isfinite(h.data()[1]) ||
        !std::isfinite(h.data()[2]))
      throw py::value_error("head must be a finite (3,) point in the platform's frame [m], got " +
                            std::string(py::str(head)));
    s.head = Vec3(h.data()[0], h.data()[1], h.data()[2]);
  }
  if (!ranges.is_none()) s.use_ranges = true, s.ranges = ranges_of(ranges);
  if (source == "simulated")
    s.source = PlantSource::simulated;
  else if (source == "measured")
    s.source = PlantSource::measured;
  else
    throw py::value_error("source must be 'simulated' or 'measured', got '" + source + "'");
  if (!(std::isfinite(dt) && dt > 0.0)) throw py::value_error("dt must be > 0 s, got " + std::to_string(dt));
  return s;
}

py::dict sample_dict(const CueingSample& o) {
  py::dict d;
  d["k"] = o.k;
  d["t"] = o.t;
  d["aircraft_force"] = vec<3>(o.aircraft.force);
  d["aircraft_rate"] = vec<3>(o.aircraft.rate);
  d["u_d"] = vec<6>(o.reference.u);
  d["u_d_dot"] = vec<6>(o.reference.u_dot);
  d["u_d_ddot"] = vec<6>(o.reference.u_ddot);
  d["force_scaled"] = vec<3>(o.trace.force_scaled);
  d["tilt"] = pair(o.trace.tilt);
  d["tilt_rate"] = pair(o.trace.tilt_rate);
  d["tilt_target"] = pair(o.trace.tilt_target);
  d["u"] = vec<6>(o.u);
  d["u_dot"] = vec<6>(o.u_dot);
  d["u_ddot"] = vec<6>(o.u_ddot);
  d["tau"] = vec<6>(o.tau);
  d["platform_force"] = vec<3>(o.platform_force);
  d["platform_rate"] = vec<3>(o.platform_rate);
  d["perceived_aircraft_force"] = vec<3>(o.perceived_aircraft_force);
  d["perceived_aircraft_rate"] = vec<3>(o.perceived_aircraft_rate);
  d["perceived_platform_force"] = vec<3>(o.perceived_platform_force);
  d["perceived_platform_rate"] = vec<3>(o.perceived_platform_rate);
  return d;
}

// The outcome of a push or finish as Python sees it: the samples completed, or an error.
py::list outcome(CueingPipeline& p, PipelineStatus st, const char* what) {
  switch (st) {
    case PipelineStatus::ok:
    case PipelineStatus::failed:
      break;
    case PipelineStatus::non_finite_input:
      throw py::value_error(std::string(what) + ": sample " + std::to_string(p.pushed()) +
                            " has a non-finite entry; refused, the pipeline's state is unchanged");
    case PipelineStatus::not_reset:
      throw py::value_error(std::string(what) +
                            " before reset(): reset the pipeline to the first sample first");
    case PipelineStatus::ended:
      throw py::value_error(std::string(what) + " after the run ended (" +
                            (p.status() == RunStatus::ok ? std::string("finished") : p.message()) +
                            "); reset() starts another");
    case PipelineStatus::wrong_source:
      throw py::value_error(std::string(what) + " does not fit this pipeline's source '" +
                            (p.settings().source == PlantSource::simulated ? "simulated" : "measured") + "'");
    case PipelineStatus::forward_kinematics:
      throw py::value_error(std::string(what) + ": the crank angles of sample " + std::to_string(p.pushed()) +
                            " give no pose (forward kinematics did not converge); refused");
    case PipelineStatus::start_outside_workspace:
      throw py::value_error("start pose is outside the workspace");
  }
  py::list out;
  CueingSample o;
  while (p.pop(o)) out.append(sample_dict(o));
  return out;
}

PlantState plant_state(const py::object& u, const py::object& u_dot, const py::object& u_ddot) {
  PlantState m;
  m.u = six(u, "u");
  m.u_dot = six(u_dot, "u_dot");
  m.u_ddot = six(u_ddot, "u_ddot");
  return m;
}

template <class M>
py::array owned(M* m, const py::capsule& owner) {
  return py::array_t<double>({static_cast<py::ssize_t>(m->rows()), static_cast<py::ssize_t>(m->cols())},
                             m->data(), owner);
}

py::dict run_dict(CueingPipeline& p, const py::object& force, const py::object& rate) {
  auto f = rows_of(force, "specific_force", 3);
  auto r = rows_of(rate, "angular_velocity", 3);
  if (f.shape(0) != r.shape(0))
    throw py::value_error("specific_force and angular_velocity must have as many rows");
  auto series = std::make_unique<CueingSeries>();
  CueingRun run;
  std::string error;
  // A model-predictive washout reads the recorded future when its parameters ask for look-ahead
  // (the recording is this call's arrays: handed over for the run only).
  auto* mpc = dynamic_cast<MpcWashout*>(&p.washout());
  if (mpc) mpc->set_recording(f.data(), r.data(), static_cast<int>(f.shape(0)));
  {
    py::gil_scoped_release release;
    try {
      run = run_cueing(p, f.data(), r.data(), static_cast<int>(f.shape(0)), series.get());
    } catch (const std::invalid_argument& e) {
      error = e.what();
    }
  }
  if (mpc) mpc->set_recording(nullptr, nullptr, 0);
  if (!error.empty()) throw py::value_error(error);
  if (!run.started) raise(errors().workspace, run.message);
  py::dict d;
  d["status"] = status_name(run.status);
  d["failure_time"] = run.status == RunStatus::ok ? NAN : run.failure_time;
  d["failed_axis"] =
      run.status == RunStatus::ok ? py::object(py::none()) : py::object(py::int_(run.failed.axis));
  d["message"] = run.message;
  d["metrics"] = metrics_dict(run.metrics);
  if (mpc) d["mpc"] = mpc_counters(mpc->counters());
  CueingSeries* s = series.release();
  const py::capsule owner(s, [](void* q) { delete static_cast<CueingSeries*>(q); });
  d["t"] = py::array_t<double>({static_cast<py::ssize_t>(s->t.size())}, s->t.data(), owner);
  const std::pair<const char*, RowsX6*> six_cols[] = {
      {"u", &s->u},     {"u_dot", &s->u_dot},     {"u_ddot", &s->u_ddot},
      {"u_d", &s->u_d}, {"u_d_dot", &s->u_d_dot}, {"u_d_ddot", &s->u_d_ddot},
      {"tau", &s->tau}};
  for (const auto& [name, m] : six_cols) d[name] = owned(m, owner);
  const std::pair<const char*, RowsX3*> three_cols[] = {
      {"aircraft_force", &s->aircraft_force},
      {"aircraft_rate", &s->aircraft_rate},
      {"platform_force", &s->platform_force},
      {"platform_rate", &s->platform_rate},
      {"perceived_aircraft_force", &s->perceived_aircraft_force},
      {"perceived_aircraft_rate", &s->perceived_aircraft_rate},
      {"perceived_platform_force", &s->perceived_platform_force},
      {"perceived_platform_rate", &s->perceived_platform_rate}};
  for (const auto& [name, m] : three_cols) d[name] = owned(m, owner);
  const std::pair<const char*, RowsX2*> two_cols[] = {
      {"tilt", &s->tilt}, {"tilt_rate", &s->tilt_rate}, {"tilt_target", &s->tilt_target}};
  for (const auto& [name, m] : two_cols) d[name] = owned(m, owner);
  return d;
}

}  // namespace

void init_pipeline(py::module_& m) {
  py::class_<CueingPipeline>(m, "CueingPipeline", R"doc(
The cueing pipeline one sample at a time (pipeline.hpp): the washout (ClassicalWashout, or MPCWashout),
its reference, the closed loop (or a measured platform), head motion, otolith and canal filters, the metrics.

CueingPipeline(platform, controller, washout, dt, head=None, hold=True, torque_limit=None,
ranges=None, source="simulated"). reset(force, rate) to the first sample (trim); push(force, rate)
each next sample, returning the samples completed (a list of dicts; the washout answers sample k
when it receives sample k + 1, so a push completes the sample `latency` before it); finish() at the
end. With source="measured", push_measured(force, rate, u, u_dot, u_ddot) or push_cranks(force,
rate, beta, beta_dot) give the platform's state at the sample the push completes. run(force, rate)
is reset, every push and finish over (N, 3) series in one call (GIL released).)doc")
      .def(py::init([](const Platform& plant, const Controller& controller, const WashoutParams& washout,
                       const NumberArg& dt, const py::object& head, bool hold, const py::object& torque_limit,
                       const py::object& ranges, const NameArg& source) {
             const PipelineSettings s = settings_of(dt, head, hold, torque_limit, ranges, source);
             try {
               return std::make_unique<CueingPipeline>(plant, controller, washout, s);
             } catch (const std::invalid_argument& e) {
               throw py::value_error(e.what());
             }
           }),
           py::arg("platform"), py::arg("controller"), py::arg("washout"), py::arg("dt"),
           py::arg("head") = py::none(), py::arg("hold") = true, py::arg("torque_limit") = py::none(),
           py::arg("ranges") = py::none(), py::arg("source") = "simulated")
      .def(py::init([](const Platform& plant, const Controller& controller, const MpcParams& washout,
                       const NumberArg& dt, const py::object& head, bool hold, const py::object& torque_limit,
                       const py::object& ranges, const NameArg& source) {
             const PipelineSettings s = settings_of(dt, head, hold, torque_limit, ranges, source);
             try {
               return std::make_unique<CueingPipeline>(plant, controller,
                                                       MpcWashout(plant, washout, s.loop.dt, s.head), s);
             } catch (const std::invalid_argument& e) {
               if (std::string(e.what()).rfind("mpc.", 0) == 0) refuse_mpc(e);
               throw py::value_error(e.what());
             }
           }),
           py::arg("platform"), py::arg("controller"), py::arg("washout"), py::arg("dt"),
           py::arg("head") = py::none(), py::arg("hold") = true, py::arg("torque_limit") = py::none(),
           py::arg("ranges") = py::none(), py::arg("source") = "simulated",
           "The same with the model-predictive washout (MPCWashout, mpc.hpp) as the pipeline's washout:\n"
           "its QP solved every control period; with lookahead, run() hands it the recorded future.")
      .def_property_readonly(
          "mpc_counters",
          [](CueingPipeline& p) -> py::object {
            auto* mpc = dynamic_cast<MpcWashout*>(&p.washout());
            if (!mpc) return py::none();
            return mpc_counters(mpc->counters());
          },
          "The model-predictive washout's solve counters (a dict; None for the classical washout).")
      .def(
          "reset",
          [](CueingPipeline& p, const py::object& force, const py::object& rate) {
            const AircraftSample s = aircraft(force, rate);
            const PipelineStatus st = p.reset(s);
            if (st == PipelineStatus::non_finite_input)
              throw py::value_error("reset: sample 0 has a non-finite entry; refused");
            if (st == PipelineStatus::start_outside_workspace) {
              WorkspaceFailure f;
              Configuration c;
              inverse_kinematics(p.plant(), p.washout().next_pose(), c, &f);
              raise(errors().workspace, "start pose is outside the workspace: " + f.message());
            }
          },
          py::arg("specific_force"), py::arg("angular_velocity"),
          "Start a run at the first sample (trim): the filters in steady state, the platform at rest at "
          "u_d(0).")
      .def(
          "push",
          [](CueingPipeline& p, const py::object& force, const py::object& rate) {
            return outcome(p, p.push(aircraft(force, rate)), "push");
          },
          py::arg("specific_force"), py::arg("angular_velocity"),
          "The next aircraft sample (simulated platform): the samples completed, as dicts.")
      .def(
          "push_measured",
          [](CueingPipeline& p, const py::object& force, const py::object& rate, const py::object& u,
             const py::object& u_dot, const py::object& u_ddot) {
            return outcome(p, p.push(aircraft(force, rate), plant_state(u, u_dot, u_ddot)), "push_measured");
          },
          py::arg("specific_force"), py::arg("angular_velocity"), py::arg("u"), py::arg("u_dot"),
          py::arg("u_ddot"),
          "The next aircraft sample with the measured platform state at the sample it completes.")
      .def(
          "push_cranks",
          [](CueingPipeline& p, const py::object& force, const py::object& rate, const py::object& beta,
             const py::object& beta_dot) {
            return outcome(p,
                           p.push_cranks(aircraft(force, rate), six(beta, "beta"), six(beta_dot, "beta_dot")),
                           "push_cranks");
          },
          py::arg("specific_force"), py::arg("angular_velocity"), py::arg("beta"), py::arg("beta_dot"),
          "The next aircraft sample with the measured crank angles and rates [rad, rad/s] at the sample it "
          "completes.")
      .def(
          "finish", [](CueingPipeline& p) { return outcome(p, p.finish(), "finish"); },
          "No more samples (simulated platform): the samples completed.")
      .def(
          "finish_measured",
          [](CueingPipeline& p, const py::object& u, const py::object& u_dot, const py::object& u_ddot) {
            return outcome(p, p.finish(plant_state(u, u_dot, u_ddot)), "finish_measured");
          },
          py::arg("u"), py::arg("u_dot"), py::arg("u_ddot"),
          "No more samples, with the measured state at the last.")
      .def(
          "finish_cranks",
          [](CueingPipeline& p, const py::object& beta, const py::object& beta_dot) {
            return outcome(p, p.finish_cranks(six(beta, "beta"), six(beta_dot, "beta_dot")), "finish_cranks");
          },
          py::arg("beta"), py::arg("beta_dot"),
          "No more samples, with the measured crank angles at the last.")
      .def("run", &run_dict, py::arg("specific_force"), py::arg("angular_velocity"),
           "reset, push and finish over (N, 3) series in one call (GIL released): a dict of every series, "
           "the\n"
           "status, failure_time, failed_axis (index or None), message and metrics.")
      .def_property_readonly("latency", &CueingPipeline::latency,
                             "Pushes between a sample and its output: 1, or 2 (simulated, hold=False).")
      .def_property_readonly("pushed", &CueingPipeline::pushed, "Samples accepted since reset.")
      .def_property_readonly("samples", &CueingPipeline::samples, "Samples output since reset.")
      .def_property_readonly("ended", &CueingPipeline::ended, "The run finished or failed.")
      .def_property_readonly(
          "status", [](const CueingPipeline& p) { return std::string(status_name(p.status())); },
          "'ok', or why the platform could not follow: 'workspace', 'singular', 'diverged', 'error_bound'.")
      .def_property_readonly(
          "failure_time",
          [](const CueingPipeline& p) { return p.status() == RunStatus::ok ? NAN : p.failure_time(); })
      .def_property_readonly(
          "failed_axis",
          [](const CueingPipeline& p) -> py::object {
            if (p.status() == RunStatus::ok) return py::none();
            return py::str(pose_axis_names()[p.failed().axis]);
          },
          "The pose axis that ran out (POSE_AXES), or None while ok.")
      .def_property_readonly("message", &CueingPipeline::message)
      .def_property_readonly(
          "metrics", [](const CueingPipeline& p) { return metrics_dict(p.metrics()); },
          "The metrics of the samples output so far (a dict; cost inf after a failure).")
      .def_property_readonly("ranges", [](const CueingPipeline& p) { return array_of(p.ranges()); });

  m.def(
      "_cueing_batch",
      [](const Platform& plant, const Platform& model, const Controller& controller,
         const py::object& washout_rows, const py::object& controller_rows, const py::list& motions,
         const NumberArg& dt, const py::object& head, bool hold, const py::object& torque_limit,
         const py::object& ranges, int threads, int lanes) {
        const PipelineSettings s = settings_of(dt, head, hold, torque_limit, ranges, py::str("simulated"));
        auto W = rows_of(washout_rows, "washout_rows", kWashoutParameters);
        const py::ssize_t n = W.shape(0);
        RowsArray C;
        const int G = gene_count(controller.gains().kind);
        if (!controller_rows.is_none()) C = rows_of(controller_rows, "controller_rows", G, n);
        std::vector<RowsArray> keep;
        std::vector<CueingMotion> ms;
        for (const py::handle& item : motions) {
          const py::tuple t = py::reinterpret_borrow<py::tuple>(item);
          keep.push_back(rows_of(t[0], "specific_force", 3));
          keep.push_back(rows_of(t[1], "angular_velocity", 3, keep.back().shape(0)));
        }
        for (size_t j = 0; j < keep.size(); j += 2)
          ms.push_back({keep[j].data(), keep[j + 1].data(), static_cast<int>(keep[j].shape(0))});
        const Platform plant_copy = plant, model_copy = model;
        const Controller controller_copy = controller;
        CueingBatchResult r;
        std::string error;
        {
          py::gil_scoped_release release;
          try {
            r = cueing_batch(plant_copy, model_copy, controller_copy, W.data(),
                             controller_rows.is_none() ? nullptr : C.data(), static_cast<int>(n), ms, s,
                             threads, lanes);
          } catch (const std::invalid_argument& e) {
            error = e.what();
          }
        }
        if (!error.empty()) throw py::value_error(error);
        const py::ssize_t nm = static_cast<py::ssize_t>(ms.size());
        py::array_t<double> cost({n, nm});
        py::list status;
        py::array_t<bool> refused(n);
        for (py::ssize_t i = 0; i < n; ++i) {
          py::list row;
          for (py::ssize_t j = 0; j < nm; ++j) {
            cost.mutable_at(i, j) = r.cost[i * nm + j];
            row.append(r.refused[i] ? "refused" : status_name(r.status[i * nm + j]));
          }
          status.append(row);
          refused.mutable_at(i) = r.refused[i] != 0;
        }
        py::dict d;
        d["cost"] = cost;
        d["status"] = status;
        d["refused"] = refused;
        return d;
      },
      py::arg("plant"), py::arg("model"), py::arg("controller"), py::arg("washout_rows"),
      py::arg("controller_rows"), py::arg("motions"), py::arg("dt"), py::arg("head") = py::none(),
      py::arg("hold") = true, py::arg("torque_limit") = py::none(), py::arg("ranges") = py::none(),
      py::arg("threads") = 0, py::arg("lanes") = kLanesBest,
      "The cueing cost of every washout row (N, 32) (and controller row (N, G), or None for the "
      "controller's\n"
      "gains) on every motion (a list of (force, rate) (n_j, 3) pairs at dt): a dict of cost (N, M) (inf for "
      "a\n"
      "failed run or a refused row), status (N lists of M str) and refused (N,). C++ threads, GIL released.");
}

}  // namespace hexapilot::bindings
