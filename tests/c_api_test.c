/* The C interface driven from C (compiled as C99): errors as statuses with messages, two
 * controllers without shared state, and a closed loop of the C API's controller and plant that
 * must give the same positions, bit for bit, as `hyservo run` of the same scenario (the CLI's
 * CSV, argv[1]: the built-in consistent Case 1, 1 s, SRISE). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hyservo/bindings/c_api.h"

static int failures = 0;
#define CHECK(cond)                                                      \
  do {                                                                   \
    if (!(cond)) {                                                       \
      fprintf(stderr, "%s:%d: FAILED: %s\n", __FILE__, __LINE__, #cond); \
      ++failures;                                                        \
    }                                                                    \
  } while (0)

/* Column 3 (x1_m) of the CLI's CSV, row by row. */
static long read_x1(const char* path, double* x1, long max_rows) {
  FILE* f = fopen(path, "r");
  char line[4096];
  long n = 0;
  if (!f) return -1;
  if (!fgets(line, sizeof line, f)) { /* the header */
    fclose(f);
    return -1;
  }
  while (n < max_rows && fgets(line, sizeof line, f)) {
    char* p = line;
    int col;
    for (col = 0; col < 2; ++col) p = strchr(p, ',') + 1;
    x1[n++] = strtod(p, NULL);
  }
  fclose(f);
  return n;
}

int main(int argc, char** argv) {
  hyservo_scenario* s = NULL;
  hyservo_controller *c = NULL, *c2 = NULL, *rise = NULL;
  hyservo_plant* p = NULL;
  const char* bad_names[] = {"k1"};
  const double bad_values[] = {-1.0};
  const char* unknown_names[] = {"no_such_parameter"};
  hyservo_measurement y;
  hyservo_reference r;
  double u, u2, u_sat, *x1;
  long rows, k;
  size_t n_internals;
  const char* name;

  if (argc != 2) return 2;
  CHECK(hyservo_scenario_load("this is not TOML", "bad.toml", &s) == HYSERVO_ERROR_SCENARIO);
  CHECK(s == NULL && strstr(hyservo_last_error(), "bad.toml:1:") != NULL);
  CHECK(hyservo_scenario_load(NULL, NULL, &s) == HYSERVO_OK &&
        strcmp(hyservo_last_error(), "") == 0);
  CHECK(hyservo_controller_create(s, "srise", bad_names, bad_values, 1, &c) ==
        HYSERVO_ERROR_SCENARIO);
  CHECK(c == NULL && strstr(hyservo_last_error(), "k1") != NULL);
  CHECK(hyservo_controller_create(s, "sirse", NULL, NULL, 0, &c) == HYSERVO_ERROR_SCENARIO);
  CHECK(strstr(hyservo_last_error(), "did you mean 'srise'") != NULL);
  CHECK(hyservo_controller_create(NULL, "srise", NULL, NULL, 0, &c) == HYSERVO_ERROR_ARGUMENT);
  CHECK(hyservo_plant_create(s, unknown_names, bad_values, 1, 1, &p) == HYSERVO_ERROR_SCENARIO);
  CHECK(hyservo_controller_create(s, "srise", NULL, NULL, 0, &c) == HYSERVO_OK);
  CHECK(hyservo_controller_create(s, "srise", NULL, NULL, 0, &c2) == HYSERVO_OK);
  CHECK(hyservo_plant_create(s, NULL, NULL, 0, 1, &p) == HYSERVO_OK);
  CHECK(hyservo_scenario_u_sat(s, &u_sat) == HYSERVO_OK && u_sat == 0.8);
  CHECK(hyservo_controller_internal_count(c, &n_internals) == HYSERVO_OK && n_internals == 2);
  CHECK(hyservo_controller_internal_name(c, 0, &name) == HYSERVO_OK &&
        strcmp(name, "tanh_zf") == 0);
  CHECK(hyservo_controller_internal_name(c, 2, &name) == HYSERVO_ERROR_ARGUMENT);

  x1 = malloc(sizeof(double) * 6000);
  rows = read_x1(argv[1], x1, 6000);
  CHECK(rows == 5001);
  for (k = 0; k < rows; ++k) {
    CHECK(hyservo_plant_measure(p, &y) == HYSERVO_OK);
    if (y.x1_m != x1[k]) {
      fprintf(stderr, "period %ld: x1 = %.17g, the CLI's %.17g\n", k, y.x1_m, x1[k]);
      ++failures;
      break;
    }
    CHECK(hyservo_scenario_reference(s, k, &r) == HYSERVO_OK);
    CHECK(hyservo_controller_step(c, &y, &r, &u) == HYSERVO_OK);
    /* a second controller, stepped on other inputs in between, changes nothing of the first */
    y.x1_m += 1e-3;
    CHECK(hyservo_controller_step(c2, &y, &r, &u2) == HYSERVO_OK);
    u = u > u_sat ? u_sat : (u < -u_sat ? -u_sat : u);
    CHECK(hyservo_plant_set_input(p, u, 0.0) == HYSERVO_OK);
    if (k + 1 < rows) CHECK(hyservo_plant_advance(p) == HYSERVO_OK);
  }
  /* finite inputs whose command overflows (RISE's; SRISE's is bounded): an error status, not a
   * NaN with HYSERVO_OK */
  CHECK(hyservo_controller_create(s, "rise", NULL, NULL, 0, &rise) == HYSERVO_OK);
  y.x1_m = 1e308;
  y.x2_m_per_s = 1e308;
  y.x3_m_per_s2 = 1e308;
  CHECK(hyservo_controller_step(rise, &y, &r, &u2) == HYSERVO_ERROR_RUN && !isfinite(u2));
  CHECK(strstr(hyservo_last_error(), "not finite for finite inputs") != NULL);
  hyservo_controller_destroy(rise);
  y.x2_m_per_s = NAN;
  CHECK(hyservo_controller_step(c, &y, &r, &u) == HYSERVO_ERROR_ARGUMENT);
  CHECK(strstr(hyservo_last_error(), "not finite") != NULL);
  CHECK(hyservo_plant_set_input(p, INFINITY, 0.0) == HYSERVO_ERROR_ARGUMENT);
  CHECK(hyservo_plant_reset(p) == HYSERVO_OK && hyservo_plant_period_index(p, &k) == HYSERVO_OK &&
        k == 0);

  hyservo_plant_destroy(p);
  hyservo_controller_destroy(c2);
  hyservo_controller_destroy(c);
  hyservo_scenario_destroy(s);
  free(x1);
  if (failures == 0) printf("c_api_test: all checks passed (%ld periods bit for bit)\n", rows);
  return failures == 0 ? 0 : 1;
}
