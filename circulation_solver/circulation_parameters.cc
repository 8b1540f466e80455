#include "circulation_parameters.h"

#include "errors.h"
#include "scene.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <stdexcept>
#include <vector>

namespace heart::circulation
{
  namespace
  {
    // Regazzoni, Salvador, Africa, Fedele, Dede', Quarteroni 2022, "A cardiac
    // electromechanical model coupled with a lumped-parameter model for closed-loop blood
    // circulation", J Comput Phys 457:111083, appendix A (values as in docs/benchmarks.md section 6).
    CirculationParameters regazzoni2022()
    {
      CirculationParameters p;
      p.LA             = {0.07, 0.09, 0.80, 0.17, 0.17, 4.0};
      p.LV             = {2.75, 0.08, 0.00, 0.34, 0.17, 5.0};
      p.RA             = {0.06, 0.07, 0.80, 0.17, 0.17, 4.0};
      p.RV             = {0.55, 0.05, 0.00, 0.34, 0.17, 10.0};
      p.AR_SYS         = {0.8, 1.2, 5e-3};
      p.VEN_SYS        = {0.26, 60.0, 5e-4};
      p.AR_PUL         = {0.1625, 10.0, 5e-4};
      p.VEN_PUL        = {0.1625, 16.0, 5e-4};
      p.R_upstream_SYS = 0.0;
      p.R_min          = 0.0075;
      p.R_max          = 75006.2;
      p.valve_law      = ValveLaw::smooth;
      p.initial        = {{65.0, 120.0, 65.0, 145.0, 80.0, 30.0, 35.0, 24.0, 0.0, 0.0, 0.0, 0.0}};
      return p;
    }

    // Bucelli et al. 2023 (the reference paper), appendix D, tables "Parameters used in the
    // circulation model" (a: systemic and pulmonary, b: right heart and valves). LA and LV
    // are 3D there; standalone they come from regazzoni2022. The paper's valves are sharp.
    CirculationParameters bucelli2023()
    {
      CirculationParameters p = regazzoni2022();
      p.RA             = {0.06, 0.07, 0.8, 0.17, 0.17, 4.0};
      p.RV             = {0.55, 0.05, 0.0, 0.34, 0.15, 16.0};
      p.AR_SYS         = {0.45, 2.19, 2.7e-3};
      p.VEN_SYS        = {0.26, 60.0, 5e-4};
      p.AR_PUL         = {0.05, 10.0, 5e-4};
      p.VEN_PUL        = {0.025, 38.4, 2.083e-4};
      p.R_upstream_SYS = 0.07;
      p.R_min          = 7.5e-3;
      p.R_max          = 7.5e4;
      p.valve_law      = ValveLaw::sharp;
      p.initial[V_RA]      = 64.1702;
      p.initial[V_RV]      = 148.9384;
      p.initial[p_AR_SYS]  = 80.0;
      p.initial[p_VEN_SYS] = 30.9029;
      p.initial[p_AR_PUL]  = 20.0;
      p.initial[p_VEN_PUL] = 17.0;
      p.initial[Q_AR_SYS]  = 66.5775;
      p.initial[Q_VEN_SYS] = 89.6295;
      p.initial[Q_AR_PUL]  = 69.3166;
      p.initial[Q_VEN_PUL] = 105.523;
      return p;
    }

    enum class Check
    {
      positive,     // resistances, compliances, inductances, durations
      non_negative, // elastances, resting volumes, initial volumes
      fraction,     // start of contraction in [0, 1)
      any           // initial pressures and flows
    };

    /// One overridable model value: where it lives in the file and in the struct.
    struct Entry
    {
      std::string                                     section, key, unit, doc;
      Check                                           check;
      std::function<double &(CirculationParameters &)> value;
    };

    void add_chamber(std::vector<Entry> &list, const std::string &name,
                     ChamberParameters CirculationParameters::*c, StateIndex volume)
    {
      using P = CirculationParameters;
      list.push_back({name, "E_A", "mmHg/mL", "active elastance", Check::non_negative,
                      [c](P &p) -> double & { return (p.*c).E_A; }});
      list.push_back({name, "E_B", "mmHg/mL", "passive elastance", Check::positive,
                      [c](P &p) -> double & { return (p.*c).E_B; }});
      list.push_back({name, "t_C", "fraction of the period", "start of contraction",
                      Check::fraction, [c](P &p) -> double & { return (p.*c).t_C; }});
      list.push_back({name, "T_C", "fraction of the period", "contraction duration",
                      Check::positive, [c](P &p) -> double & { return (p.*c).T_C; }});
      list.push_back({name, "T_R", "fraction of the period", "relaxation duration",
                      Check::positive, [c](P &p) -> double & { return (p.*c).T_R; }});
      list.push_back({name, "V0", "mL", "resting volume", Check::non_negative,
                      [c](P &p) -> double & { return (p.*c).V0; }});
      list.push_back({name, "Initial volume", "mL", "volume at t = 0", Check::non_negative,
                      [volume](P &p) -> double & { return p.initial[volume]; }});
    }

    void add_compartment(std::vector<Entry> &list, const std::string &name,
                         CompartmentParameters CirculationParameters::*c, StateIndex pressure,
                         StateIndex flow, Check inductance = Check::positive)
    {
      using P = CirculationParameters;
      list.push_back({name, "R", "mmHg s/mL", "resistance", Check::positive,
                      [c](P &p) -> double & { return (p.*c).R; }});
      list.push_back({name, "C", "mL/mmHg", "compliance", Check::positive,
                      [c](P &p) -> double & { return (p.*c).C; }});
      list.push_back({name, "L", "mmHg s^2/mL", "inductance", inductance,
                      [c](P &p) -> double & { return (p.*c).L; }});
      list.push_back({name, "Initial pressure", "mmHg", "pressure at t = 0", Check::any,
                      [pressure](P &p) -> double & { return p.initial[pressure]; }});
      list.push_back({name, "Initial flow", "mL/s", "flow at t = 0", Check::any,
                      [flow](P &p) -> double & { return p.initial[flow]; }});
    }

    const std::vector<Entry> &entries()
    {
      using P                              = CirculationParameters;
      static const std::vector<Entry> list = [] {
        std::vector<Entry> l;
        add_chamber(l, "Left atrium", &P::LA, V_LA);
        add_chamber(l, "Left ventricle", &P::LV, V_LV);
        add_chamber(l, "Right atrium", &P::RA, V_RA);
        add_chamber(l, "Right ventricle", &P::RV, V_RV);
        add_compartment(l, "Systemic arteries", &P::AR_SYS, p_AR_SYS, Q_AR_SYS);
        add_compartment(l, "Systemic veins", &P::VEN_SYS, p_VEN_SYS, Q_VEN_SYS);
        add_compartment(l, "Pulmonary arteries", &P::AR_PUL, p_AR_PUL, Q_AR_PUL);
        // Coupled to a 3D left heart, the pulmonary veins' L only enters p_in's derivative by the
        // flux (R + L/Δt, which the fluid takes implicitly), and may be 0 (docs/left_heart.md);
        // the 0D left heart divides by it (circulation_solver).
        add_compartment(l, "Pulmonary veins", &P::VEN_PUL, p_VEN_PUL, Q_VEN_PUL, Check::non_negative);
        l.push_back({"Systemic arteries", "R_upstream", "mmHg s/mL",
                     "resistance between the aortic valve and the systemic arteries",
                     Check::non_negative, [](P &p) -> double & { return p.R_upstream_SYS; }});
        l.push_back({"Valves", "R_min", "mmHg s/mL", "resistance of an open valve",
                     Check::positive, [](P &p) -> double & { return p.R_min; }});
        l.push_back({"Valves", "R_max", "mmHg s/mL", "resistance of a closed valve",
                     Check::positive, [](P &p) -> double & { return p.R_max; }});
        return l;
      }();
      return list;
    }

    std::string reason(Check check)
    {
      switch (check)
        {
          case Check::positive:
            return "must be positive";
          case Check::non_negative:
            return "must not be negative";
          case Check::fraction:
            return "must lie in [0, 1) (a fraction of the heartbeat period)";
          default:
            return "must be finite";
        }
    }

    bool passes(Check check, double v)
    {
      switch (check)
        {
          case Check::positive:
            return v > 0;
          case Check::non_negative:
            return v >= 0;
          case Check::fraction:
            return v >= 0 && v < 1;
          default:
            return std::isfinite(v);
        }
    }

    template <typename F>
    void in_section(dealii::ParameterHandler &prm, const std::string &section, F &&f)
    {
      prm.enter_subsection(section);
      f();
      prm.leave_subsection();
    }
  } // namespace

  CirculationParameters CirculationParameters::preset(const std::string &name)
  {
    if (name == "regazzoni2022")
      return regazzoni2022();
    if (name == "bucelli2023")
      return bucelli2023();
    throw std::invalid_argument("unknown circulation preset '" + name +
                                "' (known: regazzoni2022, bucelli2023)");
  }

  void CirculationParameters::declare(dealii::ParameterHandler &prm)
  {
    prm.declare_entry("Preset", "regazzoni2022",
                      dealii::Patterns::Selection("regazzoni2022|bucelli2023"),
                      "Parameter set: regazzoni2022 (Regazzoni et al. 2022, J Comput Phys) or "
                      "bucelli2023 (the reference paper's tables, LA and LV from "
                      "regazzoni2022). Every value below overrides the preset when set.");
    prm.declare_entry("Valve law", "", dealii::Patterns::Selection("|sharp|smooth"),
                      "Valve switch: sharp (R_min/R_max) or smooth (atan blend of log R). "
                      "Empty: the preset's (regazzoni2022 smooth, bucelli2023 sharp).");
    const double inf = std::numeric_limits<double>::max();
    for (const auto &e : entries())
      in_section(prm, e.section, [&] {
        prm.declare_entry(e.key, "", OptionalDouble(-inf, inf),
                          e.doc + " [" + e.unit + "]; empty: the preset's value");
      });
  }

  CirculationParameters CirculationParameters::parse(dealii::ParameterHandler &prm,
                                                     const std::string        &file)
  {
    CirculationParameters p = preset(prm.get("Preset"));
    const std::string     law = prm.get("Valve law");
    if (!law.empty())
      p.valve_law = law == "sharp" ? ValveLaw::sharp : ValveLaw::smooth;

    for (const auto &e : entries())
      in_section(prm, e.section, [&] {
        const std::string text = prm.get(e.key);
        if (!text.empty())
          e.value(p) = prm.get_double(e.key);
        const double v = e.value(p);
        if (!passes(e.check, v))
          throw InputError(file, "Circulation/" + e.section + "/" + e.key,
                           text.empty() ? std::to_string(v) + " (preset)" : text,
                           e.doc + " " + reason(e.check));
      });

    if (p.R_max <= p.R_min)
      throw InputError(file, "Circulation/Valves/R_max", std::to_string(p.R_max),
                       "must exceed R_min = " + std::to_string(p.R_min));
    const std::pair<const char *, const ChamberParameters *> chambers[] = {
      {"Left atrium", &p.LA}, {"Left ventricle", &p.LV}, {"Right atrium", &p.RA},
      {"Right ventricle", &p.RV}};
    for (const auto &[name, c] : chambers)
      if (c->T_C + c->T_R >= 1.0)
        throw InputError(file, std::string("Circulation/") + name + "/T_R",
                         std::to_string(c->T_R),
                         "contraction and relaxation (T_C + T_R = " +
                           std::to_string(c->T_C + c->T_R) + ") must fit in one heartbeat");
    return p;
  }

  double CirculationParameters::shortest_contraction(double period) const
  {
    return period * std::min(std::min(LA.T_C, LV.T_C), std::min(RA.T_C, RV.T_C));
  }
} // namespace heart::circulation
