// Python binding of the augmentations for unknown payloads (adaptive.hpp): their parameters,
// the payload regressor, gene names and bounds. The controllers themselves are _core.Controller
// (bind_loop.cpp) built with an Adaptation.
#include "common.hpp"
#include "hexapilot/adaptive.hpp"

namespace hexapilot::bindings {

namespace {

py::array vec6(const Vec6& v) {
  py::array_t<double> a(6);
  std::copy(v.data(), v.data() + 6, a.mutable_data());
  return a;
}

const char* augmentation_name(Augmentation a) {
  switch (a) {
    case Augmentation::none:
      return "none";
    case Augmentation::integral:
      return "integral";
    case Augmentation::adaptive:
      return "adaptive";
    case Augmentation::neuro_fuzzy:
      return "neuro_fuzzy";
  }
  return "none";
}

Augmentation augmentation_of(const std::string& s) {
  for (Augmentation a :
       {Augmentation::none, Augmentation::integral, Augmentation::adaptive, Augmentation::neuro_fuzzy})
    if (s == augmentation_name(a)) return a;
  throw py::value_error("unknown augmentation '" + s +
                        "': expected 'none', 'integral', 'adaptive' or 'neuro_fuzzy'");
}

ControllerSpec spec_of(const std::string& name) {
  try {
    return controller_spec(name);
  } catch (const std::invalid_argument& e) {
    throw py::value_error(e.what());
  }
}

}  // namespace

void init_adaptive(py::module_& m) {
  py::class_<Adaptation> ad(m, "Adaptation", R"doc(
Parameters of a computed-torque law's augmentation for unknown payloads (docs/adaptive.md).
Plain data with the core's defaults; validated when a Controller is built with it.)doc");
  ad.def(py::init([](const std::string& kind) {
           Adaptation a;
           a.kind = augmentation_of(kind);
           return a;
         }),
         py::arg("kind") = "none")
      .def_property(
          "kind", [](const Adaptation& a) { return augmentation_name(a.kind); },
          [](Adaptation& a, const std::string& s) { a.kind = augmentation_of(s); },
          "'none', 'integral', 'adaptive' or 'neuro_fuzzy'.")
      .def_readwrite("rate_mass", &Adaptation::rate_mass, "Adaptive: P for the mass [kg s^2/m^2].")
      .def_readwrite("rate_first_moment", &Adaptation::rate_first_moment, "Adaptive: P for m c [kg s^2].")
      .def_readwrite("rate_inertia", &Adaptation::rate_inertia,
                     "Adaptive: P for I's diagonal [kg m^2 s^2] (off-diagonal entries: half).")
      .def_readwrite("mass_min", &Adaptation::mass_min, "Adaptive: lower bound of the mass estimate [kg].")
      .def_readwrite("mass_max", &Adaptation::mass_max, "Adaptive: upper bound of the mass estimate [kg].")
      .def_readwrite(
          "payload_radius", &Adaptation::payload_radius,
          "Adaptive: the payload lies within this distance of the body origin [m] (bounds m c and I).")
      .def_readwrite("inertia_floor", &Adaptation::inertia_floor,
                     "Adaptive: smallest eigenvalue of the inertia estimate [kg m^2].")
      .def_readwrite("memberships", &Adaptation::memberships, "Neuro-fuzzy: Gaussian sets per input (2..7).")
      .def_readwrite("width", &Adaptation::width,
                     "Neuro-fuzzy: membership standard deviation / centre spacing.")
      .def_readwrite("compensation_limit", &Adaptation::compensation_limit,
                     "Neuro-fuzzy: bound of each consequent [m/s^2 or rad/s^2].");
  struct V {
    const char* name;
    Vec6 Adaptation::*field;
    const char* doc;
  };
  for (const V& v :
       {V{"ki", &Adaptation::ki, "Integral: K_i per axis [1/s^3], (6,)."},
        V{"gamma", &Adaptation::gamma, "Neuro-fuzzy: adaptation rate per axis [1/s^2], (6,)."},
        V{"lambda_", &Adaptation::lambda, "Neuro-fuzzy: s = e_dot + lambda e per axis [1/s], (6,)."},
        V{"error_range", &Adaptation::error_range,
          "Neuro-fuzzy: membership centres span [-range, range] of e per axis [m, rad], (6,)."},
        V{"rate_range", &Adaptation::rate_range,
          "Neuro-fuzzy: the same for e_dot per axis [m/s, rad/s], (6,)."}}) {
    Vec6 Adaptation::*f = v.field;
    const std::string name = v.name;
    ad.def_property(
        v.name, [f](const Adaptation& a) { return vec6(a.*f); },
        [f, name](Adaptation& a, const py::object& x) { a.*f = as_vector<6>(x, name.c_str()); }, v.doc);
  }

  m.def(
      "payload_parameters", [](const Platform& p) { return Eigen::VectorXd(payload_parameters(p.params())); },
      py::arg("platform"),
      "theta (10,): [m, m c_x, m c_y, m c_z, I_xx, I_xy, I_xz, I_yy, I_yz, I_zz], body frame, inertia about "
      "the "
      "body origin [kg, kg m, kg m^2].");
  m.def("payload_parameter_names", [] {
    std::vector<std::string> n;
    for (int i = 0; i < kPayloadParameters; ++i) n.push_back(payload_parameter_name(i));
    return n;
  });
  m.def(
      "payload_regressor",
      [](const Platform& p, const py::object& u, const py::object& u_dot, const py::object& a) {
        Configuration c;
        WorkspaceFailure f;
        if (!inverse_kinematics(p, as_vector<6>(u, "u"), c, &f))
          raise(errors().workspace, "u is outside the workspace: " + f.message());
        return Eigen::MatrixXd(
            payload_regressor(c, as_vector<6>(u_dot, "u_dot"), as_vector<6>(a, "a"), p.params().gravity));
      },
      py::arg("platform"), py::arg("u"), py::arg("u_dot"), py::arg("a"),
      "Y (6, 10) with M_p a + h_p = Y theta: the platform's share of Mbar a + hbar (docs/adaptive.md).");
  m.def(
      "adaptation_gene_bounds",
      [](const std::string& name) {
        const ControllerSpec s = spec_of(name);
        std::vector<std::pair<double, double>> b;
        for (int i = 0; i < adaptation_gene_count(s.augmentation); ++i)
          b.push_back(adaptation_gene_bounds(s.augmentation, i));
        return b;
      },
      py::arg("name"),
      "(low, high) of each augmentation gene of controller `name`, after the outer loop's genes.");
  m.def(
      "estimate_count", [](const std::string& name) { return estimate_count(spec_of(name).augmentation); },
      py::arg("name"), "Columns of SimulationResult.estimates for controller `name`.");
  m.def(
      "controller_names",
      [] {
        // Every name controller_spec accepts, from the core's own naming (controller_name):
        // augmentation by augmentation, CTC before NCT.
        std::vector<std::string> names;
        for (const Augmentation a :
             {Augmentation::none, Augmentation::integral, Augmentation::adaptive, Augmentation::neuro_fuzzy})
          for (const ControllerKind k : {ControllerKind::ctc, ControllerKind::nct}) {
            const std::string name = controller_name({k, a});
            try {
              const ControllerSpec s = controller_spec(name);
              if (s.kind == k && s.augmentation == a) names.push_back(name);
            } catch (const std::invalid_argument&) {
              // a combination the core does not build (adaptive NCT, neuro-fuzzy NCT)
            }
          }
        return names;
      },
      "Names of every controller the core builds, in order: 'ctc', 'nct', then the augmented ones "
      "(docs/adaptive.md).");
}

}  // namespace hexapilot::bindings
