// The C interface (c_api.h) over the library: exceptions stop here and become a status and a
// per-thread message.
#include "hyservo/bindings/c_api.h"

#include <cmath>
#include <fstream>
#include <memory>
#include <new>
#include <sstream>
#include <string>

#include "hyservo/core/version.hpp"
#include "hyservo/engine/open_loop.hpp"
#include "hyservo/engine/simulator.hpp"
#include "hyservo/registry.hpp"
#include "hyservo/scenario/scenario.hpp"

struct hyservo_scenario {
  std::string text, source;
  hyservo::Scenario scenario;
};

struct hyservo_controller {
  hyservo::Scenario scenario;
  std::unique_ptr<hyservo::Controller> controller;
};

struct hyservo_plant {
  hyservo::Scenario scenario;
  std::unique_ptr<hyservo::OpenLoopPlant> plant;
  double u_V = 0.0, f_N = 0.0;
};

namespace {

thread_local std::string g_error;

hyservo_status fail(hyservo_status status, std::string message) {
  g_error = std::move(message);
  return status;
}

// Runs `body`, turning exceptions into statuses.
template <class Body>
hyservo_status guarded(Body body) noexcept {
  try {
    g_error.clear();
    return body();
  } catch (const hyservo::ScenarioError& e) {
    return fail(HYSERVO_ERROR_SCENARIO, e.what());
  } catch (const std::invalid_argument& e) {
    return fail(HYSERVO_ERROR_SCENARIO, e.what());
  } catch (const std::bad_alloc&) {
    return fail(HYSERVO_ERROR_INTERNAL, "out of memory");
  } catch (const std::exception& e) {
    return fail(HYSERVO_ERROR_INTERNAL, e.what());
  } catch (...) {
    return fail(HYSERVO_ERROR_INTERNAL, "unknown error");
  }
}

// The scenario again, with `prefix.<names[i]> = values[i]` written into it: checked by the same
// field tables as a file's values.
hyservo::Scenario with_values(const hyservo_scenario& s, const std::string& prefix,
                              const char* const* names, const double* values, size_t n) {
  std::vector<hyservo::ScenarioOverride> o = s.scenario.overrides;
  for (size_t i = 0; i < n; ++i) {
    if (!names[i]) throw std::invalid_argument("parameter name " + std::to_string(i) + " is null");
    o.push_back({prefix + names[i], hyservo::toml_number(values[i])});
  }
  return hyservo::parse_scenario(s.text, s.source, o);
}

bool finite(const hyservo_measurement& y) {
  return std::isfinite(y.x1_m) && std::isfinite(y.x2_m_per_s) && std::isfinite(y.x3_m_per_s2) &&
         !std::isinf(y.pL_Pa) && !std::isinf(y.p1_Pa) && !std::isinf(y.p2_Pa) &&
         std::isfinite(y.u_applied_V);
}

}  // namespace

extern "C" {

const char* hyservo_last_error(void) {
  return g_error.c_str();
}

const char* hyservo_version(void) {
  return hyservo::kVersion;
}

hyservo_status hyservo_scenario_load(const char* text, const char* source, hyservo_scenario** out) {
  if (!out) return fail(HYSERVO_ERROR_ARGUMENT, "hyservo_scenario_load: out is null");
  *out = nullptr;
  return guarded([&] {
    auto s = std::make_unique<hyservo_scenario>();
    s->text = text ? text : std::string(hyservo::default_scenario_text());
    s->source = source ? source : (text ? "<C API text>" : "<built-in consistent-case1>");
    s->scenario = hyservo::parse_scenario(s->text, s->source);
    *out = s.release();
    return HYSERVO_OK;
  });
}

hyservo_status hyservo_scenario_load_file(const char* path, hyservo_scenario** out) {
  if (!out || !path) return fail(HYSERVO_ERROR_ARGUMENT, "hyservo_scenario_load_file: null");
  *out = nullptr;
  return guarded([&] {
    auto s = std::make_unique<hyservo_scenario>();
    s->scenario = hyservo::load_scenario(path);
    std::ifstream in(path, std::ios::binary);
    std::ostringstream buf;
    buf << in.rdbuf();
    s->text = buf.str();
    s->source = path;
    *out = s.release();
    return HYSERVO_OK;
  });
}

void hyservo_scenario_destroy(hyservo_scenario* s) {
  delete s;
}

hyservo_status hyservo_scenario_period(const hyservo_scenario* s, double* period_s) {
  if (!s || !period_s) return fail(HYSERVO_ERROR_ARGUMENT, "hyservo_scenario_period: null");
  *period_s = s->scenario.simulation.period_s;
  return HYSERVO_OK;
}

hyservo_status hyservo_scenario_u_sat(const hyservo_scenario* s, double* u_sat_V) {
  if (!s || !u_sat_V) return fail(HYSERVO_ERROR_ARGUMENT, "hyservo_scenario_u_sat: null");
  *u_sat_V = s->scenario.simulation.u_sat_V;
  return HYSERVO_OK;
}

hyservo_status hyservo_scenario_reference(const hyservo_scenario* s, long k,
                                          hyservo_reference* out) {
  if (!s || !out || k < 0) {
    return fail(HYSERVO_ERROR_ARGUMENT, "hyservo_scenario_reference: null or k < 0");
  }
  const hyservo::ReferenceSample r = hyservo::evaluate(
      s->scenario.trajectory, static_cast<double>(k) * s->scenario.simulation.period_s);
  *out = {r.x_m, r.v_m_per_s, r.a_m_per_s2, r.j_m_per_s3};
  return HYSERVO_OK;
}

hyservo_status hyservo_controller_create(const hyservo_scenario* s, const char* name,
                                         const char* const* gain_names, const double* gain_values,
                                         size_t n, hyservo_controller** out) {
  if (!out) return fail(HYSERVO_ERROR_ARGUMENT, "hyservo_controller_create: out is null");
  *out = nullptr;
  if (!s || !name || (n > 0 && (!gain_names || !gain_values))) {
    return fail(HYSERVO_ERROR_ARGUMENT, "hyservo_controller_create: null argument");
  }
  return guarded([&] {
    auto c = std::make_unique<hyservo_controller>();
    c->scenario =
        with_values(*s, std::string("controllers.") + name + ".", gain_names, gain_values, n);
    c->controller = hyservo::make_controller(c->scenario, name);
    c->controller->reset();
    *out = c.release();
    return HYSERVO_OK;
  });
}

void hyservo_controller_destroy(hyservo_controller* c) {
  delete c;
}

hyservo_status hyservo_controller_reset(hyservo_controller* c) {
  if (!c) return fail(HYSERVO_ERROR_ARGUMENT, "hyservo_controller_reset: null");
  c->controller->reset();
  return HYSERVO_OK;
}

hyservo_status hyservo_controller_step(hyservo_controller* c, const hyservo_measurement* y,
                                       const hyservo_reference* r, double* u_cmd_V) {
  if (!c || !y || !r || !u_cmd_V)
    return fail(HYSERVO_ERROR_ARGUMENT, "hyservo_controller_step: null");
  if (!finite(*y) || !std::isfinite(r->x_m) || !std::isfinite(r->v_m_per_s) ||
      !std::isfinite(r->a_m_per_s2) || !std::isfinite(r->j_m_per_s3)) {
    return fail(HYSERVO_ERROR_ARGUMENT,
                "hyservo_controller_step: a measurement or reference "
                "value is not finite; the controller was not stepped");
  }
  hyservo::Measurement m{y->x1_m, y->x2_m_per_s, y->x3_m_per_s2};
  m.pL_Pa = y->pL_Pa;
  m.p1_Pa = y->p1_Pa;
  m.p2_Pa = y->p2_Pa;
  m.u_applied_V = y->u_applied_V;
  *u_cmd_V = c->controller->step(m, {r->x_m, r->v_m_per_s, r->a_m_per_s2, r->j_m_per_s3});
  if (!std::isfinite(*u_cmd_V)) {
    return fail(HYSERVO_ERROR_RUN,
                "hyservo_controller_step: u_cmd_V is not finite for finite inputs (too large for "
                "the controller's arithmetic); reset the controller before stepping it again");
  }
  return HYSERVO_OK;
}

hyservo_status hyservo_controller_internal_count(const hyservo_controller* c, size_t* n) {
  if (!c || !n) return fail(HYSERVO_ERROR_ARGUMENT, "hyservo_controller_internal_count: null");
  *n = c->controller->internal_names().size();
  return HYSERVO_OK;
}

hyservo_status hyservo_controller_internal_name(const hyservo_controller* c, size_t i,
                                                const char** name) {
  if (!c || !name) return fail(HYSERVO_ERROR_ARGUMENT, "hyservo_controller_internal_name: null");
  const auto names = c->controller->internal_names();
  if (i >= names.size()) {
    return fail(HYSERVO_ERROR_ARGUMENT, "internal " + std::to_string(i) + " of " +
                                            std::to_string(names.size()) + ": out of range");
  }
  *name = names[i];
  return HYSERVO_OK;
}

hyservo_status hyservo_controller_internal(const hyservo_controller* c, size_t i, double* value) {
  if (!c || !value) return fail(HYSERVO_ERROR_ARGUMENT, "hyservo_controller_internal: null");
  if (i >= c->controller->internal_names().size()) {
    return fail(HYSERVO_ERROR_ARGUMENT, "internal " + std::to_string(i) + ": out of range");
  }
  *value = c->controller->internal(i);
  return HYSERVO_OK;
}

hyservo_status hyservo_plant_create(const hyservo_scenario* s, const char* const* names,
                                    const double* values, size_t n, int with_scenario_force,
                                    hyservo_plant** out) {
  if (!out) return fail(HYSERVO_ERROR_ARGUMENT, "hyservo_plant_create: out is null");
  *out = nullptr;
  if (!s || (n > 0 && (!names || !values))) {
    return fail(HYSERVO_ERROR_ARGUMENT, "hyservo_plant_create: null argument");
  }
  return guarded([&] {
    auto p = std::make_unique<hyservo_plant>();
    p->scenario = with_values(*s, "plant.", names, values, n);
    const hyservo::Disturbance none;
    p->plant = hyservo::make_plant(p->scenario)
                   .open_loop(with_scenario_force ? p->scenario.disturbance : none,
                              p->scenario.simulation);
    *out = p.release();
    return HYSERVO_OK;
  });
}

void hyservo_plant_destroy(hyservo_plant* p) {
  delete p;
}

hyservo_status hyservo_plant_reset(hyservo_plant* p) {
  if (!p) return fail(HYSERVO_ERROR_ARGUMENT, "hyservo_plant_reset: null");
  p->plant->reset();
  p->u_V = p->f_N = 0.0;
  return HYSERVO_OK;
}

hyservo_status hyservo_plant_set_input(hyservo_plant* p, double u_V, double f_N) {
  if (!p) return fail(HYSERVO_ERROR_ARGUMENT, "hyservo_plant_set_input: null");
  if (!std::isfinite(u_V) || !std::isfinite(f_N)) {
    return fail(HYSERVO_ERROR_ARGUMENT,
                "hyservo_plant_set_input: u_V = " + hyservo::toml_number(u_V) +
                    ", f_N = " + hyservo::toml_number(f_N) + ": not finite");
  }
  p->u_V = u_V;
  p->f_N = f_N;
  return HYSERVO_OK;
}

hyservo_status hyservo_plant_advance(hyservo_plant* p) {
  if (!p) return fail(HYSERVO_ERROR_ARGUMENT, "hyservo_plant_advance: null");
  if (!p->plant->advance(p->u_V, p->f_N)) {
    return fail(HYSERVO_ERROR_RUN, std::string("hyservo_plant_advance at period ") +
                                       std::to_string(p->plant->period_index()) + ": " +
                                       p->plant->failure());
  }
  return HYSERVO_OK;
}

hyservo_status hyservo_plant_measure(const hyservo_plant* p, hyservo_measurement* out) {
  if (!p || !out) return fail(HYSERVO_ERROR_ARGUMENT, "hyservo_plant_measure: null");
  const hyservo::Measurement m = p->plant->measure(p->f_N);
  *out = {m.x1_m, m.x2_m_per_s, m.x3_m_per_s2, m.pL_Pa, m.p1_Pa, m.p2_Pa, m.u_applied_V};
  return HYSERVO_OK;
}

hyservo_status hyservo_plant_period_index(const hyservo_plant* p, long* k) {
  if (!p || !k) return fail(HYSERVO_ERROR_ARGUMENT, "hyservo_plant_period_index: null");
  *k = p->plant->period_index();
  return HYSERVO_OK;
}

}  // extern "C"
