/* hyservo's C interface: a registered controller's step and the plant, for a PLC runtime, a
 * dSPACE or Speedgoat target, a ROS node or an FMU (docs/fmu.md). Plain C (C99); no exception
 * crosses it: every call returns a status, and hyservo_last_error() says what went wrong (per
 * thread). Handles are opaque; each is used by one thread at a time, and separate handles share
 * no state.
 *
 *   hyservo_scenario* s; hyservo_controller* c;
 *   hyservo_scenario_load(NULL, NULL, &s);                  // the built-in consistent Case 1
 *   const char* names[] = {"k1"}; double values[] = {60.0};
 *   hyservo_controller_create(s, "srise", names, values, 1, &c);
 *   hyservo_reference r; hyservo_measurement y = {0};
 *   hyservo_scenario_reference(s, 0, &r);                   // x1d at period 0
 *   double u; hyservo_controller_step(c, &y, &r, &u);       // allocation-free
 *   hyservo_controller_destroy(c); hyservo_scenario_destroy(s);
 */
#ifndef HYSERVO_C_API_H
#define HYSERVO_C_API_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef enum hyservo_status {
  HYSERVO_OK = 0,
  HYSERVO_ERROR_ARGUMENT = 1, /* a null pointer, a NaN, an index out of range */
  HYSERVO_ERROR_SCENARIO = 2, /* the scenario, a gain or a parameter is refused (message says) */
  HYSERVO_ERROR_RUN = 3,      /* a state or a command became non-finite, or left its envelope */
  HYSERVO_ERROR_INTERNAL = 4  /* anything else (out of memory) */
} hyservo_status;

/* What the controller measures (SI units), as hyservo::Measurement. */
typedef struct hyservo_measurement {
  double x1_m, x2_m_per_s, x3_m_per_s2; /* y, y', y'' */
  double pL_Pa, p1_Pa, p2_Pa;           /* load and chamber pressures (NaN: not modelled) */
  double u_applied_V;                   /* the previous period's input after the limit */
} hyservo_measurement;

/* The desired trajectory at a sample, as hyservo::ReferenceSample. */
typedef struct hyservo_reference {
  double x_m, v_m_per_s, a_m_per_s2, j_m_per_s3;
} hyservo_reference;

typedef struct hyservo_scenario hyservo_scenario;
typedef struct hyservo_controller hyservo_controller;
typedef struct hyservo_plant hyservo_plant;

/* The message of this thread's last failed call ("" if none). Valid until its next call. */
const char* hyservo_last_error(void);
/* The library's version, "0.4.0". */
const char* hyservo_version(void);

/* A scenario from TOML text (NULL: the built-in consistent Case 1); source names it in messages. */
hyservo_status hyservo_scenario_load(const char* toml_text, const char* source,
                                     hyservo_scenario** out);
hyservo_status hyservo_scenario_load_file(const char* path, hyservo_scenario** out);
void hyservo_scenario_destroy(hyservo_scenario* s);
/* T_s and u_sat of the scenario. */
hyservo_status hyservo_scenario_period(const hyservo_scenario* s, double* period_s);
hyservo_status hyservo_scenario_u_sat(const hyservo_scenario* s, double* u_sat_V);
/* The scenario's reference at period k (t = k T_s). */
hyservo_status hyservo_scenario_reference(const hyservo_scenario* s, long k,
                                          hyservo_reference* out);

/* A registered controller with the scenario's gains, the n named ones replaced (checked against
 * the controller's field table: name, range). */
hyservo_status hyservo_controller_create(const hyservo_scenario* s, const char* name,
                                         const char* const* gain_names, const double* gain_values,
                                         size_t n, hyservo_controller** out);
void hyservo_controller_destroy(hyservo_controller* c);
hyservo_status hyservo_controller_reset(hyservo_controller* c);
/* One controller period: u_cmd [V] before the actuator limit. Real-time safe for the built-in
 * controllers (no allocation, no lock); a NaN in y or r is refused (HYSERVO_ERROR_ARGUMENT, the
 * controller not stepped), and a command that comes out not finite from finite inputs (such as
 * 1e308) is HYSERVO_ERROR_RUN: *u_cmd_V holds it, and the controller wants a reset. */
hyservo_status hyservo_controller_step(hyservo_controller* c, const hyservo_measurement* y,
                                       const hyservo_reference* r, double* u_cmd_V);
hyservo_status hyservo_controller_internal_count(const hyservo_controller* c, size_t* n);
hyservo_status hyservo_controller_internal_name(const hyservo_controller* c, size_t i,
                                                const char** name);
hyservo_status hyservo_controller_internal(const hyservo_controller* c, size_t i, double* value);

/* The scenario's true plant with the n named [plant] parameters replaced, at its initial state;
 * with_scenario_force != 0 applies the scenario's disturbance inside (an external force adds to
 * it), 0 leaves only the external force. */
hyservo_status hyservo_plant_create(const hyservo_scenario* s, const char* const* names,
                                    const double* values, size_t n, int with_scenario_force,
                                    hyservo_plant** out);
void hyservo_plant_destroy(hyservo_plant* p);
hyservo_status hyservo_plant_reset(hyservo_plant* p);
/* The input held over the next period: valve command u [V] (not limited here) and an external
 * load force f [N]. */
hyservo_status hyservo_plant_set_input(hyservo_plant* p, double u_V, double f_N);
/* Integrates one period T_s; on HYSERVO_ERROR_RUN the state stays where it was. */
hyservo_status hyservo_plant_advance(hyservo_plant* p);
/* The true state now (y'' with the force at this time). */
hyservo_status hyservo_plant_measure(const hyservo_plant* p, hyservo_measurement* out);
hyservo_status hyservo_plant_period_index(const hyservo_plant* p, long* k);

#ifdef __cplusplus
}
#endif

#endif /* HYSERVO_C_API_H */
