/*
 * Error-path test of the C ABI: for every entry point, every required pointer argument NULL,
 * and the documented bad values (meshes, point sets, keys, times, enums, sizes, buffers),
 * each with the expected status, a non-empty vm_last_error_message() naming the culprit where
 * the contract says so, and out-handles reset to NULL. Prints one line per case and exits
 * non-zero when any case fails.
 */
#include <float.h>
#include <stddef.h>
#include <limits.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "vm_test.h"

static int cases = 0;
static int failed_cases = 0;

/*
 * Checks one case: `got` (the status of the call `expr`, which must be the last vm_ call) is
 * `expected`; a failure has a non-empty message that contains `needle` (when not NULL), and
 * a success leaves the message empty.
 */
static void expect_status(const char *expr, vm_status got, vm_status expected,
                          const char *needle, int line) {
  const char *msg = vm_last_error_message();
  int ok = got == expected && msg != NULL;
  if (ok && expected == VM_OK) {
    ok = msg[0] == '\0';
  } else if (ok) {
    ok = msg[0] != '\0' && (needle == NULL || strstr(msg, needle) != NULL);
  }
  ++cases;
  if (!ok) {
    ++failed_cases;
  }
  printf("%s %-24s %s\n", ok ? "PASS" : "FAIL", vm_status_name(expected), expr);
  if (!ok || expected != VM_OK) {
    printf("       got %s, message \"%s\"%s%s%s\n", vm_status_name(got), msg ? msg : "(NULL)",
           needle ? " (expected to mention \"" : "", needle ? needle : "", needle ? "\")" : "");
  }
  if (!ok) {
    fprintf(stderr, "errors.c:%d: case failed: %s\n", line, expr);
  }
}

#define EXPECT(expected, needle, call) expect_status(#call, (call), (expected), (needle), __LINE__)

/* A non-NULL value that out-handles are set to before a call that must reset them to NULL. */
static double dummy_storage;
#define DUMMY ((void *)&dummy_storage)

/* EXPECT for a call that must also leave the out-handle `out` NULL. */
#define EXPECT_OUT_NULL(expected, needle, out, call)                   \
  do {                                                                 \
    out = DUMMY;                                                       \
    expect_status(#call, (call), (expected), (needle), __LINE__);      \
    ++cases;                                                           \
    if (out != NULL) {                                                 \
      ++failed_cases;                                                  \
      printf("FAIL out-handle %s not reset to NULL (line %d)\n", #out, __LINE__); \
    }                                                                  \
  } while (0)

/* A case that a value is within tol of the expected one. */
#define CHECK_NEAR_CASE(a, b, tol)                                                        \
  do {                                                                                    \
    double a_ = (a), b_ = (b);                                                            \
    ++cases;                                                                              \
    if (!(fabs(a_ - b_) <= (tol))) {                                                      \
      ++failed_cases;                                                                     \
      printf("FAIL %s = %.17g, expected %.17g (line %d)\n", #a, a_, b_, __LINE__);        \
    }                                                                                     \
  } while (0)

static double box_v[3 * VM_BOX_VERTICES];
static uint32_t box_t[3 * VM_BOX_TRIANGLES];
static vm_pose keys[VM_TEST_KEYS];
static const double times[VM_TEST_KEYS + 1] = {0.0, 1.0, 2.0, 3.0, 4.0, 5.0};

static void test_status_names(void) {
  static const char *const names[] = {
      "VM_OK", "VM_ERR_NULL", "VM_ERR_INVALID_ARGUMENT", "VM_ERR_INVALID_MESH",
      "VM_ERR_KEY_COLLISION", "VM_ERR_INFEASIBLE", "VM_ERR_CANCELLED",
      "VM_ERR_BUFFER_TOO_SMALL", "VM_ERR_UNSUPPORTED", "VM_ERR_LIMIT", "VM_ERR_INTERNAL",
      "VM_ERR_NEAR_MEDIAL_AXIS",
  };
  static const vm_status unknown[] = {-1, 12, 1000, INT32_MIN, INT32_MAX};
  vm_status s;
  size_t i;
  for (s = VM_OK; s <= VM_ERR_NEAR_MEDIAL_AXIS; ++s) {
    const char *name = vm_status_name(s);
    int ok = name != NULL && strcmp(name, names[s]) == 0;
    ++cases;
    failed_cases += !ok;
    printf("%s vm_status_name(%d) = \"%s\"\n", ok ? "PASS" : "FAIL", (int)s, name ? name : "");
  }
  for (i = 0; i < sizeof unknown / sizeof unknown[0]; ++i) {
    const char *name = vm_status_name(unknown[i]);
    int ok = name != NULL && strcmp(name, "VM_ERR_UNKNOWN") == 0;
    ++cases;
    failed_cases += !ok;
    printf("%s vm_status_name(%ld) = \"%s\"\n", ok ? "PASS" : "FAIL", (long)unknown[i],
           name ? name : "");
  }
}

static void test_free_null(void) {
  /* The _free functions accept NULL (nothing to check but that they return). */
  vm_body_free(NULL);
  vm_config_free(NULL);
  vm_motion_free(NULL);
  vm_scene_free(NULL);
  ++cases;
  printf("PASS vm_body_free / vm_config_free / vm_motion_free / vm_scene_free (NULL)\n");
}

static void test_body_from_mesh(void) {
  double v[3 * VM_BOX_VERTICES];
  uint32_t t[3 * VM_BOX_TRIANGLES];
  vm_body *body = NULL;
  const size_t huge = SIZE_MAX / 3 + 1; /* 3 * huge overflows size_t */

  EXPECT_OUT_NULL(VM_ERR_NULL, "vertices", body,
                  vm_body_from_mesh(NULL, VM_BOX_VERTICES, box_t, VM_BOX_TRIANGLES, &body));
  EXPECT_OUT_NULL(VM_ERR_NULL, "triangles", body,
                  vm_body_from_mesh(box_v, VM_BOX_VERTICES, NULL, VM_BOX_TRIANGLES, &body));
  EXPECT(VM_ERR_NULL, "out_body",
         vm_body_from_mesh(box_v, VM_BOX_VERTICES, box_t, VM_BOX_TRIANGLES, NULL));

  memcpy(v, box_v, sizeof v);
  v[7] = NAN;
  EXPECT_OUT_NULL(VM_ERR_INVALID_MESH, NULL, body,
                  vm_body_from_mesh(v, VM_BOX_VERTICES, box_t, VM_BOX_TRIANGLES, &body));
  v[7] = INFINITY;
  EXPECT_OUT_NULL(VM_ERR_INVALID_MESH, NULL, body,
                  vm_body_from_mesh(v, VM_BOX_VERTICES, box_t, VM_BOX_TRIANGLES, &body));
  v[7] = -INFINITY;
  EXPECT_OUT_NULL(VM_ERR_INVALID_MESH, NULL, body,
                  vm_body_from_mesh(v, VM_BOX_VERTICES, box_t, VM_BOX_TRIANGLES, &body));

  memcpy(t, box_t, sizeof t);
  t[17] = VM_BOX_VERTICES; /* one past the last vertex */
  EXPECT_OUT_NULL(VM_ERR_INVALID_MESH, "8", body,
                  vm_body_from_mesh(box_v, VM_BOX_VERTICES, t, VM_BOX_TRIANGLES, &body));
  t[17] = UINT32_MAX;
  EXPECT_OUT_NULL(VM_ERR_INVALID_MESH, NULL, body,
                  vm_body_from_mesh(box_v, VM_BOX_VERTICES, t, VM_BOX_TRIANGLES, &body));

  /* Open: the last triangle dropped. */
  EXPECT_OUT_NULL(VM_ERR_INVALID_MESH, NULL, body,
                  vm_body_from_mesh(box_v, VM_BOX_VERTICES, box_t, VM_BOX_TRIANGLES - 1, &body));

  /* One triangle flipped: closed but inconsistently oriented. */
  memcpy(t, box_t, sizeof t);
  t[3 * 5 + 1] = box_t[3 * 5 + 2];
  t[3 * 5 + 2] = box_t[3 * 5 + 1];
  EXPECT_OUT_NULL(VM_ERR_INVALID_MESH, NULL, body,
                  vm_body_from_mesh(box_v, VM_BOX_VERTICES, t, VM_BOX_TRIANGLES, &body));

  /* A repeated index within a triangle. */
  memcpy(t, box_t, sizeof t);
  t[1] = t[0];
  EXPECT_OUT_NULL(VM_ERR_INVALID_MESH, NULL, body,
                  vm_body_from_mesh(box_v, VM_BOX_VERTICES, t, VM_BOX_TRIANGLES, &body));

  /* Closed and consistently oriented but of zero volume: a flat square (the box's first four
   * vertices, all at z = -c) triangulated along one diagonal on top and the other below. */
  {
    static const uint32_t flat[12] = {0, 1, 2, 0, 2, 3, 1, 0, 3, 1, 3, 2};
    EXPECT_OUT_NULL(VM_ERR_INVALID_MESH, NULL, body, vm_body_from_mesh(box_v, 4, flat, 4, &body));
  }

  /* Closed, of positive volume, but a flat sliver (1 x 1 x 1e-8) or a needle
   * (1 x 5e-7 x 5e-7): its mass is coplanar or collinear to rounding, a mesh problem. */
  {
    static const double origin[3] = {0.0, 0.0, 0.0};
    vm_test_box(0.5, 0.5, 5e-9, origin, v, t);
    EXPECT_OUT_NULL(VM_ERR_INVALID_MESH, "sliver", body,
                    vm_body_from_mesh(v, VM_BOX_VERTICES, t, VM_BOX_TRIANGLES, &body));
    vm_test_box(0.5, 2.5e-7, 2.5e-7, origin, v, t);
    EXPECT_OUT_NULL(VM_ERR_INVALID_MESH, "needle", body,
                    vm_body_from_mesh(v, VM_BOX_VERTICES, t, VM_BOX_TRIANGLES, &body));
  }

  /* Two nested boxes facing the same way: VM_ERR_INVALID_MESH; with the inner one
   * reversed (a hollow box) a body of the volume between them. */
  {
    static const double origin[3] = {0.0, 0.0, 0.0};
    double nv[6 * VM_BOX_VERTICES];
    uint32_t nt[6 * VM_BOX_TRIANGLES];
    vm_mass_properties mp;
    int k;
    vm_test_box(1.0, 1.0, 1.0, origin, nv, nt);
    vm_test_box(0.5, 0.5, 0.5, origin, nv + 3 * VM_BOX_VERTICES, nt + 3 * VM_BOX_TRIANGLES);
    for (k = 3 * VM_BOX_TRIANGLES; k < 6 * VM_BOX_TRIANGLES; ++k) {
      nt[k] += VM_BOX_VERTICES;
    }
    EXPECT_OUT_NULL(VM_ERR_INVALID_MESH, "nested with the same orientation", body,
                    vm_body_from_mesh(nv, 2 * VM_BOX_VERTICES, nt, 2 * VM_BOX_TRIANGLES, &body));
    for (k = 3 * VM_BOX_TRIANGLES; k < 6 * VM_BOX_TRIANGLES; k += 3) {
      uint32_t tmp = nt[k + 1];
      nt[k + 1] = nt[k + 2];
      nt[k + 2] = tmp;
    }
    EXPECT(VM_OK, NULL,
           vm_body_from_mesh(nv, 2 * VM_BOX_VERTICES, nt, 2 * VM_BOX_TRIANGLES, &body));
    mp.struct_size = sizeof mp;
    EXPECT(VM_OK, NULL, vm_body_mass_properties(body, &mp));
    CHECK_NEAR_CASE(mp.mass, 8.0 - 1.0, 1e-12);
    vm_body_free(body);
    body = NULL;
  }

  /* Zero counts are mesh problems. */
  EXPECT_OUT_NULL(VM_ERR_INVALID_MESH, NULL, body,
                  vm_body_from_mesh(box_v, 0, box_t, VM_BOX_TRIANGLES, &body));
  EXPECT_OUT_NULL(VM_ERR_INVALID_MESH, NULL, body,
                  vm_body_from_mesh(box_v, VM_BOX_VERTICES, box_t, 0, &body));

  /* Counts whose 3x overflows size_t are argument errors (checked before any read). */
  EXPECT_OUT_NULL(VM_ERR_INVALID_ARGUMENT, "vertex_count", body,
                  vm_body_from_mesh(box_v, huge, box_t, VM_BOX_TRIANGLES, &body));
  EXPECT_OUT_NULL(VM_ERR_INVALID_ARGUMENT, "triangle_count", body,
                  vm_body_from_mesh(box_v, VM_BOX_VERTICES, box_t, huge, &body));
  EXPECT_OUT_NULL(VM_ERR_INVALID_ARGUMENT, NULL, body,
                  vm_body_from_mesh(box_v, SIZE_MAX, box_t, VM_BOX_TRIANGLES, &body));

  /* The good mesh still works, and the message is cleared by the successful call. */
  EXPECT(VM_OK, NULL, vm_body_from_mesh(box_v, VM_BOX_VERTICES, box_t, VM_BOX_TRIANGLES, &body));
  vm_body_free(body);
}

static void test_body_from_points(void) {
  double p[3 * VM_BOX_VERTICES], w[VM_BOX_VERTICES];
  vm_body *body = NULL;
  int i;
  /* Four points of a square plus its centre: coplanar. */
  static const double plane[15] = {0, 0, 1, 1, 0, 1, 1, 1, 1, 0, 1, 1, 0.5, 0.5, 1};

  for (i = 0; i < VM_BOX_VERTICES; ++i) {
    w[i] = 1.0;
  }
  EXPECT_OUT_NULL(VM_ERR_NULL, "points", body, vm_body_from_points(NULL, 8, NULL, &body));
  EXPECT(VM_ERR_NULL, "out_body", vm_body_from_points(box_v, 8, NULL, NULL));
  EXPECT_OUT_NULL(VM_ERR_INVALID_ARGUMENT, NULL, body, vm_body_from_points(box_v, 0, NULL, &body));
  EXPECT_OUT_NULL(VM_ERR_INVALID_ARGUMENT, NULL, body, vm_body_from_points(box_v, 3, NULL, &body));
  EXPECT_OUT_NULL(VM_ERR_INVALID_ARGUMENT, NULL, body, vm_body_from_points(plane, 5, NULL, &body));
  EXPECT_OUT_NULL(VM_ERR_INVALID_ARGUMENT, NULL, body,
                  vm_body_from_points(box_v, SIZE_MAX / 3 + 1, NULL, &body));

  w[2] = -1.0;
  EXPECT_OUT_NULL(VM_ERR_INVALID_ARGUMENT, NULL, body, vm_body_from_points(box_v, 8, w, &body));
  w[2] = NAN;
  EXPECT_OUT_NULL(VM_ERR_INVALID_ARGUMENT, NULL, body, vm_body_from_points(box_v, 8, w, &body));
  w[2] = INFINITY;
  EXPECT_OUT_NULL(VM_ERR_INVALID_ARGUMENT, NULL, body, vm_body_from_points(box_v, 8, w, &body));
  for (i = 0; i < VM_BOX_VERTICES; ++i) {
    w[i] = 0.0;
  }
  EXPECT_OUT_NULL(VM_ERR_INVALID_ARGUMENT, NULL, body, vm_body_from_points(box_v, 8, w, &body));
  /* Weight only on a coplanar subset (the -z face): the mass is coplanar. */
  w[0] = w[1] = w[2] = w[3] = 1.0;
  EXPECT_OUT_NULL(VM_ERR_INVALID_ARGUMENT, NULL, body, vm_body_from_points(box_v, 8, w, &body));

  memcpy(p, box_v, sizeof p);
  p[4] = NAN;
  EXPECT_OUT_NULL(VM_ERR_INVALID_ARGUMENT, NULL, body, vm_body_from_points(p, 8, NULL, &body));
  p[4] = INFINITY;
  EXPECT_OUT_NULL(VM_ERR_INVALID_ARGUMENT, NULL, body, vm_body_from_points(p, 8, NULL, &body));

  {
    static const double tetra[12] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1};
    EXPECT(VM_OK, NULL, vm_body_from_points(tetra, 4, NULL, &body)); /* 4 points suffice */
  }
  vm_body_free(body);
}

static void test_mass_properties(const vm_body *body) {
  vm_mass_properties p;
  EXPECT(VM_ERR_NULL, "body", vm_body_mass_properties(NULL, &p));
  EXPECT(VM_ERR_NULL, "props", vm_body_mass_properties(body, NULL));
  /* struct_size < 4 (unset) is an argument error and writes nothing. */
  memset(&p, 0, sizeof p);
  p.mass = -7.0;
  EXPECT(VM_ERR_INVALID_ARGUMENT, "struct_size", vm_body_mass_properties(body, &p));
  ++cases;
  if (p.mass != -7.0 || p.struct_size != 0) {
    ++failed_cases;
    printf("FAIL vm_body_mass_properties wrote into a struct with struct_size 0\n");
  }
  p.struct_size = 3;
  EXPECT(VM_ERR_INVALID_ARGUMENT, "struct_size", vm_body_mass_properties(body, &p));
  p.struct_size = sizeof p;
  EXPECT(VM_OK, NULL, vm_body_mass_properties(body, &p));
}

static void test_config(vm_config *cfg) {
  vm_config *out = NULL;
  EXPECT(VM_ERR_NULL, "out_config", vm_config_new(NULL));

  EXPECT(VM_ERR_NULL, "config", vm_config_set_energy(NULL, VM_ENERGY_E2, 0.0));
  EXPECT(VM_ERR_NULL, "config", vm_config_set_cyclic(NULL, 0));
  EXPECT(VM_ERR_NULL, "config", vm_config_set_method(NULL, VM_METHOD_CMD));
  EXPECT(VM_ERR_NULL, "config", vm_config_set_curve_scheme(NULL, VM_SCHEME_CUBIC));
  EXPECT(VM_ERR_NULL, "config", vm_config_set_sample_count(NULL, 0));
  EXPECT(VM_ERR_NULL, "config", vm_config_set_clearance(NULL, 0.0));
  EXPECT(VM_ERR_NULL, "config", vm_config_set_iterations(NULL, 10, 1e-9));
  EXPECT(VM_ERR_NULL, "config", vm_config_set_step_rule(NULL, VM_STEP_ARMIJO));
  EXPECT(VM_ERR_NULL, "config", vm_config_set_progress(NULL, NULL, NULL));
  EXPECT(VM_ERR_NULL, "config", vm_config_set_bspline(NULL, 3, VM_KNOTS_UNIFORM));
  EXPECT(VM_ERR_NULL, "config", vm_config_set_spline_tension(NULL, 1.0));
  EXPECT(VM_ERR_NULL, "config", vm_config_set_nu(NULL, NULL, 0));
  EXPECT(VM_ERR_NULL, "config", vm_config_set_subdivision_rounds(NULL, 3));

  /* Enums out of range. */
  EXPECT(VM_ERR_INVALID_ARGUMENT, NULL, vm_config_set_energy(cfg, 0, 0.0));
  EXPECT(VM_ERR_INVALID_ARGUMENT, NULL, vm_config_set_energy(cfg, 6, 0.0));
  EXPECT(VM_ERR_INVALID_ARGUMENT, NULL, vm_config_set_energy(cfg, -1, 0.0));
  EXPECT(VM_ERR_INVALID_ARGUMENT, NULL, vm_config_set_energy(cfg, INT32_MAX, 0.0));
  EXPECT(VM_ERR_INVALID_ARGUMENT, NULL, vm_config_set_method(cfg, -1));
  EXPECT(VM_ERR_INVALID_ARGUMENT, NULL, vm_config_set_method(cfg, 5));
  EXPECT(VM_ERR_INVALID_ARGUMENT, NULL, vm_config_set_curve_scheme(cfg, -1));
  EXPECT(VM_ERR_INVALID_ARGUMENT, "curve scheme", vm_config_set_curve_scheme(cfg, 5));
  EXPECT(VM_ERR_INVALID_ARGUMENT, "curve scheme", vm_config_set_curve_scheme(cfg, INT32_MIN));
  EXPECT(VM_ERR_INVALID_ARGUMENT, NULL, vm_config_set_step_rule(cfg, -1));
  EXPECT(VM_ERR_INVALID_ARGUMENT, NULL, vm_config_set_step_rule(cfg, 2));
  EXPECT(VM_ERR_INVALID_ARGUMENT, NULL, vm_config_set_cyclic(cfg, -1));
  EXPECT(VM_ERR_INVALID_ARGUMENT, NULL, vm_config_set_cyclic(cfg, 2));

  /* Both obstacle methods are accepted. */
  EXPECT(VM_OK, NULL, vm_config_set_method(cfg, VM_METHOD_ENCLOSING_BALL));
  EXPECT(VM_OK, NULL, vm_config_set_method(cfg, VM_METHOD_FULL_SHAPE));

  /* Bad values. */
  EXPECT(VM_ERR_INVALID_ARGUMENT, NULL, vm_config_set_energy(cfg, VM_ENERGY_TENSION, -1.0));
  EXPECT(VM_ERR_INVALID_ARGUMENT, NULL, vm_config_set_energy(cfg, VM_ENERGY_TENSION, NAN));
  EXPECT(VM_ERR_INVALID_ARGUMENT, NULL, vm_config_set_energy(cfg, VM_ENERGY_TENSION, INFINITY));
  EXPECT(VM_OK, NULL, vm_config_set_energy(cfg, VM_ENERGY_TENSION, 0.0));
  /* The smoothing weight must be positive. */
  EXPECT(VM_ERR_INVALID_ARGUMENT, "smoothing", vm_config_set_energy(cfg, VM_ENERGY_SMOOTHING, 0.0));
  EXPECT(VM_ERR_INVALID_ARGUMENT, "smoothing", vm_config_set_energy(cfg, VM_ENERGY_SMOOTHING, -1.0));
  EXPECT(VM_ERR_INVALID_ARGUMENT, "smoothing", vm_config_set_energy(cfg, VM_ENERGY_SMOOTHING, NAN));
  EXPECT(VM_ERR_INVALID_ARGUMENT, "smoothing",
         vm_config_set_energy(cfg, VM_ENERGY_SMOOTHING, INFINITY));
  EXPECT(VM_OK, NULL, vm_config_set_energy(cfg, VM_ENERGY_SMOOTHING, 1e3));
  /* The weight is ignored for the other energies. */
  EXPECT(VM_OK, NULL, vm_config_set_energy(cfg, VM_ENERGY_E3, NAN));
  EXPECT(VM_OK, NULL, vm_config_set_energy(cfg, VM_ENERGY_E2, NAN));
  EXPECT(VM_ERR_INVALID_ARGUMENT, "clearance", vm_config_set_clearance(cfg, -0.1));
  EXPECT(VM_ERR_INVALID_ARGUMENT, "clearance", vm_config_set_clearance(cfg, NAN));
  EXPECT(VM_ERR_INVALID_ARGUMENT, "clearance", vm_config_set_clearance(cfg, INFINITY));
  EXPECT(VM_OK, NULL, vm_config_set_clearance(cfg, 0.0));
  EXPECT(VM_ERR_INVALID_ARGUMENT, "tolerance", vm_config_set_iterations(cfg, 10, -1e-9));
  EXPECT(VM_ERR_INVALID_ARGUMENT, "tolerance", vm_config_set_iterations(cfg, 10, NAN));
  EXPECT(VM_ERR_INVALID_ARGUMENT, "tolerance", vm_config_set_iterations(cfg, 10, INFINITY));
  EXPECT(VM_ERR_LIMIT, NULL, vm_config_set_sample_count(cfg, VM_MAX_SAMPLE_COUNT + 1));
  EXPECT(VM_ERR_LIMIT, NULL, vm_config_set_sample_count(cfg, SIZE_MAX));
  EXPECT(VM_OK, NULL, vm_config_set_sample_count(cfg, VM_MAX_SAMPLE_COUNT));
  EXPECT(VM_OK, NULL, vm_config_set_sample_count(cfg, 0));

  out = DUMMY;
  EXPECT(VM_OK, NULL, vm_config_new(&out));
  ++cases;
  if (out == NULL || out == DUMMY) {
    ++failed_cases;
    printf("FAIL vm_config_new did not return a handle\n");
    out = NULL;
  }
  vm_config_free(out);
}

static vm_motion *solve_or_null(const vm_body *body, const vm_config *cfg) {
  vm_motion *m = NULL;
  if (vm_solve(body, NULL, keys, times, VM_TEST_KEYS, cfg, &m) != VM_OK) {
    fprintf(stderr, "vm_solve failed: %s\n", vm_last_error_message());
    ++failed_cases;
    return NULL;
  }
  return m;
}

/* Last max_iterations a callback saw (the config's limit, passed to every iterate). */
static uint32_t seen_max_iterations = 0;

static int32_t cancel_at_once(void *user_data, const vm_progress *p) {
  seen_max_iterations = p->max_iterations;
  ++*(int *)user_data;
  return 1;
}

static int32_t cancel_at_third(void *user_data, const vm_progress *p) {
  (void)p;
  return ++*(int *)user_data >= 3 ? -1 : 0;
}

/* A callback that makes a failing library call (NULL config) on every iterate and counts
 * the iterates whose call set its message. */
static int32_t failing_call_in_callback(void *user_data, const vm_progress *p) {
  (void)p;
  if (vm_config_set_method(NULL, VM_METHOD_VMD) == VM_ERR_NULL &&
      strstr(vm_last_error_message(), "config") != NULL) {
    ++*(int *)user_data;
  }
  return 0;
}

static void test_solve(const vm_body *body, vm_config *cfg) {
  vm_pose k[VM_TEST_KEYS];
  double t[VM_TEST_KEYS + 1];
  vm_motion *m = NULL;
  vm_scene *scene = NULL;
  int calls = 0;
  int i;

  EXPECT_OUT_NULL(VM_ERR_NULL, "body", m, vm_solve(NULL, NULL, keys, times, 5, cfg, &m));
  EXPECT_OUT_NULL(VM_ERR_NULL, "keys", m, vm_solve(body, NULL, NULL, times, 5, cfg, &m));
  EXPECT_OUT_NULL(VM_ERR_NULL, "config", m, vm_solve(body, NULL, keys, times, 5, NULL, &m));
  EXPECT(VM_ERR_NULL, "out_motion", vm_solve(body, NULL, keys, times, 5, cfg, NULL));

  /* Key counts. */
  EXPECT_OUT_NULL(VM_ERR_INVALID_ARGUMENT, NULL, m, vm_solve(body, NULL, keys, times, 1, cfg, &m));
  EXPECT_OUT_NULL(VM_ERR_INVALID_ARGUMENT, NULL, m, vm_solve(body, NULL, keys, times, 0, cfg, &m));
  EXPECT_OUT_NULL(VM_ERR_INVALID_ARGUMENT, NULL, m, vm_solve(body, NULL, keys, NULL, SIZE_MAX, cfg, &m));

  /* Times: equal, decreasing, non-finite. */
  memcpy(t, times, sizeof t);
  t[2] = t[1];
  EXPECT_OUT_NULL(VM_ERR_INVALID_ARGUMENT, "key_times", m, vm_solve(body, NULL, keys, t, 5, cfg, &m));
  t[2] = 0.5;
  EXPECT_OUT_NULL(VM_ERR_INVALID_ARGUMENT, "key_times", m, vm_solve(body, NULL, keys, t, 5, cfg, &m));
  t[2] = NAN;
  EXPECT_OUT_NULL(VM_ERR_INVALID_ARGUMENT, "key_times", m, vm_solve(body, NULL, keys, t, 5, cfg, &m));
  t[2] = INFINITY;
  EXPECT_OUT_NULL(VM_ERR_INVALID_ARGUMENT, "key_times", m, vm_solve(body, NULL, keys, t, 5, cfg, &m));

  /* Keys: non-finite values, quaternion norms. */
  memcpy(k, keys, sizeof k);
  k[2].rotation[1] = NAN;
  EXPECT_OUT_NULL(VM_ERR_INVALID_ARGUMENT, "key 2", m, vm_solve(body, NULL, k, times, 5, cfg, &m));
  memcpy(k, keys, sizeof k);
  k[4].translation[2] = INFINITY;
  EXPECT_OUT_NULL(VM_ERR_INVALID_ARGUMENT, "key 4", m, vm_solve(body, NULL, k, times, 5, cfg, &m));
  memcpy(k, keys, sizeof k);
  for (i = 0; i < 4; ++i) {
    k[2].rotation[i] *= 1.1;
  }
  EXPECT_OUT_NULL(VM_ERR_INVALID_ARGUMENT, "key 2", m, vm_solve(body, NULL, k, times, 5, cfg, &m));
  memcpy(k, keys, sizeof k);
  for (i = 0; i < 4; ++i) {
    k[3].rotation[i] *= 1.0 - 10.0 * VM_QUATERNION_NORM_TOLERANCE;
  }
  EXPECT_OUT_NULL(VM_ERR_INVALID_ARGUMENT, "key 3", m, vm_solve(body, NULL, k, times, 5, cfg, &m));
  memcpy(k, keys, sizeof k);
  memset(k[1].rotation, 0, sizeof k[1].rotation);
  EXPECT_OUT_NULL(VM_ERR_INVALID_ARGUMENT, "key 1", m, vm_solve(body, NULL, k, times, 5, cfg, &m));
  /* Within VM_QUATERNION_NORM_TOLERANCE (1e-6) of unit norm: normalised and accepted. */
  memcpy(k, keys, sizeof k);
  for (i = 0; i < 4; ++i) {
    k[2].rotation[i] *= 1.0 + 1e-7;
    k[3].rotation[i] *= 1.0 - 0.5 * VM_QUATERNION_NORM_TOLERANCE;
  }
  EXPECT(VM_OK, NULL, vm_solve(body, NULL, k, times, 5, cfg, &m));
  vm_motion_free(m);
  m = NULL;

  /* Equal consecutive keys: fine with times (a pose held), an error with chord-length times. */
  memcpy(k, keys, sizeof k);
  k[2] = k[1];
  EXPECT(VM_OK, NULL, vm_solve(body, NULL, k, times, 5, cfg, &m));
  vm_motion_free(m);
  m = NULL;
  EXPECT_OUT_NULL(VM_ERR_INVALID_ARGUMENT, NULL, m, vm_solve(body, NULL, k, NULL, 5, cfg, &m));

  /* Sample counts: 5 open keys need 5 + 4 poses, 5 cyclic keys 5 + 5. */
  EXPECT(VM_OK, NULL, vm_config_set_sample_count(cfg, 8));
  EXPECT_OUT_NULL(VM_ERR_INVALID_ARGUMENT, "sample_count", m,
                  vm_solve(body, NULL, keys, times, 5, cfg, &m));
  EXPECT(VM_OK, NULL, vm_config_set_sample_count(cfg, 9));
  EXPECT(VM_OK, NULL, vm_solve(body, NULL, keys, times, 5, cfg, &m));
  vm_motion_free(m);
  m = NULL;
  EXPECT(VM_OK, NULL, vm_config_set_cyclic(cfg, 1));
  EXPECT_OUT_NULL(VM_ERR_INVALID_ARGUMENT, "sample_count", m,
                  vm_solve(body, NULL, keys, times, 5, cfg, &m));
  EXPECT(VM_OK, NULL, vm_config_set_sample_count(cfg, 10));
  EXPECT(VM_OK, NULL, vm_solve(body, NULL, keys, times, 5, cfg, &m));
  vm_motion_free(m);
  m = NULL;
  EXPECT(VM_OK, NULL, vm_config_set_cyclic(cfg, 0));
  EXPECT(VM_OK, NULL, vm_config_set_sample_count(cfg, 21));

  /* Scenes: an empty scene is no scene; obstacles far from the motion are fine. */
  EXPECT(VM_ERR_NULL, "out_scene", vm_scene_new(NULL));
  EXPECT(VM_OK, NULL, vm_scene_new(&scene));
  EXPECT(VM_OK, NULL, vm_solve(body, scene, keys, times, 5, cfg, &m));
  vm_motion_free(m);
  m = NULL;
  {
    double ob[3 * VM_BOX_VERTICES];
    uint32_t id = 99;
    size_t count = 99;
    memcpy(ob, box_v, sizeof ob);
    for (i = 0; i < VM_BOX_VERTICES; ++i) {
      ob[3 * i] += 50.0; /* far from the motion */
    }
    EXPECT(VM_ERR_NULL, "scene", vm_scene_add_obstacle(NULL, ob, 8, box_t, 12, &id));
    EXPECT(VM_ERR_NULL, "vertices", vm_scene_add_obstacle(scene, NULL, 8, box_t, 12, &id));
    EXPECT(VM_ERR_NULL, "triangles", vm_scene_add_obstacle(scene, ob, 8, NULL, 12, &id));
    EXPECT(VM_ERR_INVALID_MESH, "obstacle 0", vm_scene_add_obstacle(scene, ob, 8, box_t, 11, &id));
    EXPECT(VM_ERR_INVALID_MESH, NULL, vm_scene_add_obstacle(scene, ob, 0, box_t, 12, &id));
    EXPECT(VM_ERR_INVALID_ARGUMENT, NULL,
           vm_scene_add_obstacle(scene, ob, SIZE_MAX / 3 + 1, box_t, 12, &id));
    ob[5] = NAN;
    EXPECT(VM_ERR_INVALID_MESH, "obstacle 0", vm_scene_add_obstacle(scene, ob, 8, box_t, 12, &id));
    ob[5] = box_v[5];
    {
      /* A flat closed surface (two coincident boxes' worth of zero volume). */
      double flat[3 * VM_BOX_VERTICES];
      memcpy(flat, ob, sizeof flat);
      for (i = 0; i < VM_BOX_VERTICES; ++i) {
        flat[3 * i + 2] = 0.0;
      }
      EXPECT(VM_ERR_INVALID_MESH, "volume",
             vm_scene_add_obstacle(scene, flat, 8, box_t, 12, &id));
    }
    EXPECT(VM_ERR_NULL, "scene", vm_scene_obstacle_count(NULL, &count));
    EXPECT(VM_ERR_NULL, "out_count", vm_scene_obstacle_count(scene, NULL));
    EXPECT(VM_OK, NULL, vm_scene_obstacle_count(scene, &count));
    ++cases;
    if (count != 0 || id != 99) {
      ++failed_cases;
      printf("FAIL failed vm_scene_add_obstacle calls changed the scene (count %zu, id %u)\n",
             count, (unsigned)id);
    }
    EXPECT(VM_OK, NULL, vm_scene_add_obstacle(scene, ob, 8, box_t, 12, NULL)); /* out_id optional */
    EXPECT(VM_OK, NULL, vm_scene_add_obstacle(scene, ob, 8, box_t, 12, &id));
    EXPECT(VM_OK, NULL, vm_scene_obstacle_count(scene, &count));
    ++cases;
    if (count != 2 || id != 1) {
      ++failed_cases;
      printf("FAIL obstacle count %zu and id %u, expected 2 and 1\n", count, (unsigned)id);
    }
  }
  /* The obstacles are ~40 away: the unconstrained motion keeps them at bay. */
  EXPECT(VM_OK, NULL, vm_solve(body, scene, keys, times, 5, cfg, &m));
  {
    vm_report r;
    memset(&r, 0, sizeof r);
    r.struct_size = sizeof r;
    EXPECT(VM_OK, NULL, vm_motion_report(m, &r));
    ++cases;
    /* Certified between the poses too, with a bound below the measured minimum. */
    if (!(r.min_clearance > 30.0 && r.min_clearance < 50.0) || r.certified != 1 ||
        !(r.certified_clearance >= 0.0 && r.certified_clearance <= r.min_clearance)) {
      ++failed_cases;
      printf("FAIL min_clearance %g (expected 30..50), certified %d (expected 1), bound %g\n",
             r.min_clearance, (int)r.certified, r.certified_clearance);
    }
  }
  vm_motion_free(m);
  m = NULL;
  {
    /* Key 2, moved 30 away from the others, inside obstacle 2 (a box enclosing it). */
    double big[3 * VM_BOX_VERTICES];
    uint32_t id = 0;
    const double c2[3] = {5.0, 30.0, 2.0};
    memcpy(k, keys, sizeof k);
    memcpy(k[2].translation, c2, sizeof c2);
    vm_test_box(2.5, 2.5, 2.5, c2, big, box_t);
    EXPECT(VM_OK, NULL, vm_scene_add_obstacle(scene, big, 8, box_t, 12, &id));
    EXPECT_OUT_NULL(VM_ERR_KEY_COLLISION, "key 2 penetrates obstacle 2", m,
                    vm_solve(body, scene, k, times, 5, cfg, &m));
  }
  vm_scene_free(scene);
  scene = NULL;
  EXPECT(VM_OK, NULL, vm_scene_new(&scene));
  {
    /* An obstacle 0.8 from keys 0 and 1, in the way between them. */
    double small[3 * VM_BOX_VERTICES];
    const double c[3] = {1.5, 0.5, 0.0};
    double d = 0.0;
    vm_test_box(0.2, 0.2, 0.2, c, small, box_t);
    EXPECT(VM_OK, NULL, vm_scene_add_obstacle(scene, small, 8, box_t, 12, NULL));
    EXPECT(VM_OK, NULL, vm_scene_distance(scene, body, &keys[0], &d));
    CHECK_NEAR_CASE(d, 0.8, 1e-12);
    /* CMD (the method here) does not avoid obstacles: infeasible. */
    EXPECT_OUT_NULL(VM_ERR_INFEASIBLE, "unconstrained CMD motion", m,
                    vm_solve(body, scene, keys, times, 5, cfg, &m));
    /* A clearance larger than key 0's distance: key 0 violates it. */
    EXPECT(VM_OK, NULL, vm_config_set_clearance(cfg, 0.9));
    EXPECT_OUT_NULL(VM_ERR_KEY_COLLISION, "key 0 is 0.8", m,
                    vm_solve(body, scene, keys, times, 5, cfg, &m));
    EXPECT(VM_OK, NULL, vm_config_set_clearance(cfg, 0.0));
  }
  vm_scene_free(scene);
  scene = NULL;

  /* A progress callback that cancels: at once, and after three iterates. */
  EXPECT(VM_OK, NULL, vm_config_set_method(cfg, VM_METHOD_VMD));
  EXPECT(VM_OK, NULL, vm_config_set_progress(cfg, cancel_at_once, &calls));
  EXPECT_OUT_NULL(VM_ERR_CANCELLED, NULL, m, vm_solve(body, NULL, keys, times, 5, cfg, &m));
  ++cases;
  if (calls != 1) {
    ++failed_cases;
    printf("FAIL the cancelling callback was called %d times, expected once\n", calls);
  }
  /* Every vm_config_set_iterations call so far failed: the default limit is still in force. */
  ++cases;
  if (seen_max_iterations != VM_DEFAULT_MAX_ITERATIONS) {
    ++failed_cases;
    printf("FAIL the callback saw max_iterations %u, expected the default %u\n",
           (unsigned)seen_max_iterations, (unsigned)VM_DEFAULT_MAX_ITERATIONS);
  }
  calls = 0;
  EXPECT(VM_OK, NULL, vm_config_set_iterations(cfg, 200, 0.0)); /* cannot converge early */
  EXPECT(VM_OK, NULL, vm_config_set_progress(cfg, cancel_at_third, &calls));
  EXPECT_OUT_NULL(VM_ERR_CANCELLED, NULL, m, vm_solve(body, NULL, keys, times, 5, cfg, &m));
  ++cases;
  if (calls != 3) {
    ++failed_cases;
    printf("FAIL the callback cancelling at its third call was called %d times\n", calls);
  }
  EXPECT(VM_OK, NULL, vm_config_set_progress(cfg, NULL, NULL));
  EXPECT(VM_OK, NULL, vm_config_set_iterations(cfg, 200, 1e-9));

  /* A successful solve leaves the message empty even when its callback's calls failed
   * (EXPECT checks that a VM_OK comes with ""). */
  calls = 0;
  EXPECT(VM_OK, NULL, vm_config_set_progress(cfg, failing_call_in_callback, &calls));
  EXPECT(VM_OK, NULL, vm_solve(body, NULL, keys, times, 5, cfg, &m));
  ++cases;
  if (calls == 0) {
    ++failed_cases;
    printf("FAIL the callback's failing call did not run or set no message\n");
  }
  vm_motion_free(m);
  m = NULL;
  EXPECT(VM_OK, NULL, vm_config_set_progress(cfg, NULL, NULL));

  /* A failed setter leaves the previous value: the method stays CMD. */
  EXPECT(VM_OK, NULL, vm_config_set_method(cfg, VM_METHOD_CMD));
  EXPECT(VM_ERR_INVALID_ARGUMENT, NULL, vm_config_set_method(cfg, 77));
  EXPECT(VM_OK, NULL, vm_solve(body, NULL, keys, times, 5, cfg, &m));
  {
    vm_report r;
    memset(&r, 0, sizeof r);
    r.struct_size = sizeof r;
    EXPECT(VM_OK, NULL, vm_motion_report(m, &r));
    ++cases;
    if (r.method != VM_METHOD_CMD) {
      ++failed_cases;
      printf("FAIL after a rejected vm_config_set_method the report says method %d\n", r.method);
    }
  }
  vm_motion_free(m);
}

/* Curve schemes and their parameters, and the solve-time checks that depend on the keys. */
static void test_schemes(const vm_body *body, vm_config *cfg) {
  static const int32_t schemes[] = {VM_SCHEME_CUBIC, VM_SCHEME_BSPLINE, VM_SCHEME_TENSION,
                                    VM_SCHEME_NU_SPLINE, VM_SCHEME_SUBDIVISION};
  static const int32_t interpolating[] = {1, 0, 1, 1, 1};
  const double nu_bad[2] = {1.0, NAN};
  const double nu_neg[1] = {-1.0};
  const double nu3[3] = {1.0, 2.0, 3.0};
  const double nu5[5] = {0.0, 4.0, 8.0, 4.0, 0.0};
  vm_motion *m = NULL;
  size_t i;

  /* B-spline degree and knots. */
  EXPECT(VM_ERR_INVALID_ARGUMENT, "degree", vm_config_set_bspline(cfg, 0, VM_KNOTS_UNIFORM));
  EXPECT(VM_ERR_INVALID_ARGUMENT, "degree", vm_config_set_bspline(cfg, 5, VM_KNOTS_UNIFORM));
  EXPECT(VM_ERR_INVALID_ARGUMENT, "degree", vm_config_set_bspline(cfg, -1, VM_KNOTS_UNIFORM));
  EXPECT(VM_ERR_INVALID_ARGUMENT, "degree",
         vm_config_set_bspline(cfg, INT32_MAX, VM_KNOTS_CHORD_LENGTH));
  EXPECT(VM_ERR_INVALID_ARGUMENT, "knots", vm_config_set_bspline(cfg, 3, 2));
  EXPECT(VM_ERR_INVALID_ARGUMENT, "knots", vm_config_set_bspline(cfg, 3, -1));
  EXPECT(VM_OK, NULL, vm_config_set_bspline(cfg, VM_MAX_BSPLINE_DEGREE, VM_KNOTS_CHORD_LENGTH));
  EXPECT(VM_OK, NULL, vm_config_set_bspline(cfg, VM_MIN_BSPLINE_DEGREE, VM_KNOTS_UNIFORM));
  EXPECT(VM_OK, NULL, vm_config_set_bspline(cfg, VM_DEFAULT_BSPLINE_DEGREE, VM_KNOTS_UNIFORM));

  /* Tension. */
  EXPECT(VM_ERR_INVALID_ARGUMENT, "tension", vm_config_set_spline_tension(cfg, -0.5));
  EXPECT(VM_ERR_INVALID_ARGUMENT, "tension", vm_config_set_spline_tension(cfg, NAN));
  EXPECT(VM_ERR_INVALID_ARGUMENT, "tension", vm_config_set_spline_tension(cfg, INFINITY));
  EXPECT(VM_OK, NULL, vm_config_set_spline_tension(cfg, 0.0));
  EXPECT(VM_OK, NULL, vm_config_set_spline_tension(cfg, 2.5));

  /* ν: NULL only with count 0; negative and NaN values named by index; too many. */
  EXPECT(VM_ERR_NULL, "nu", vm_config_set_nu(cfg, NULL, 1));
  EXPECT(VM_OK, NULL, vm_config_set_nu(cfg, NULL, 0));
  EXPECT(VM_ERR_INVALID_ARGUMENT, "nu[0]", vm_config_set_nu(cfg, nu_neg, 1));
  EXPECT(VM_ERR_INVALID_ARGUMENT, "nu[1]", vm_config_set_nu(cfg, nu_bad, 2));
  EXPECT(VM_ERR_LIMIT, NULL, vm_config_set_nu(cfg, nu3, (size_t)VM_MAX_SAMPLE_COUNT + 1));
  EXPECT(VM_OK, NULL, vm_config_set_nu(cfg, nu3, 3));
  /* Three values for five keys are rejected when solving. */
  EXPECT(VM_OK, NULL, vm_config_set_curve_scheme(cfg, VM_SCHEME_NU_SPLINE));
  EXPECT_OUT_NULL(VM_ERR_INVALID_ARGUMENT, "nu has 3 values", m,
                  vm_solve(body, NULL, keys, times, 5, cfg, &m));
  EXPECT(VM_OK, NULL, vm_config_set_nu(cfg, nu5, 5));

  /* Subdivision rounds. */
  EXPECT(VM_ERR_INVALID_ARGUMENT, "rounds", vm_config_set_subdivision_rounds(cfg, 0));
  EXPECT(VM_ERR_INVALID_ARGUMENT, "rounds",
         vm_config_set_subdivision_rounds(cfg, VM_MAX_SUBDIVISION_ROUNDS + 1));
  EXPECT(VM_ERR_INVALID_ARGUMENT, "rounds", vm_config_set_subdivision_rounds(cfg, UINT32_MAX));
  EXPECT(VM_OK, NULL, vm_config_set_subdivision_rounds(cfg, VM_MAX_SUBDIVISION_ROUNDS));
  /* 2^20 steps per key interval with the default sample count exceed the pose limit. */
  EXPECT(VM_OK, NULL, vm_config_set_curve_scheme(cfg, VM_SCHEME_SUBDIVISION));
  EXPECT(VM_OK, NULL, vm_config_set_sample_count(cfg, 0));
  EXPECT_OUT_NULL(VM_ERR_LIMIT, NULL, m, vm_solve(body, NULL, keys, times, 5, cfg, &m));
  EXPECT(VM_OK, NULL, vm_config_set_subdivision_rounds(cfg, 2));
  EXPECT(VM_OK, NULL, vm_solve(body, NULL, keys, times, 5, cfg, &m));
  {
    size_t count = 0;
    EXPECT(VM_OK, NULL, vm_motion_pose_count(m, &count));
    ++cases;
    if (count != 4 * 4 + 1) {
      ++failed_cases;
      printf("FAIL subdivision with 2 rounds gave %zu poses, expected 17\n", count);
    }
  }
  vm_motion_free(m);
  m = NULL;
  EXPECT(VM_OK, NULL, vm_config_set_sample_count(cfg, 21));

  /* A clamped B-spline needs degree + 1 keys. */
  EXPECT(VM_OK, NULL, vm_config_set_curve_scheme(cfg, VM_SCHEME_BSPLINE));
  EXPECT(VM_OK, NULL, vm_config_set_bspline(cfg, 4, VM_KNOTS_UNIFORM));
  EXPECT_OUT_NULL(VM_ERR_INVALID_ARGUMENT, "at least 5 keys", m,
                  vm_solve(body, NULL, keys, times, 4, cfg, &m));
  EXPECT(VM_OK, NULL, vm_config_set_cyclic(cfg, 1));
  EXPECT(VM_OK, NULL, vm_solve(body, NULL, keys, times, 4, cfg, &m)); /* periodic: fine */
  vm_motion_free(m);
  m = NULL;
  EXPECT(VM_OK, NULL, vm_config_set_cyclic(cfg, 0));
  EXPECT(VM_OK, NULL, vm_config_set_bspline(cfg, 3, VM_KNOTS_UNIFORM));

  /* E3 needs three keys for an open VMD motion. */
  EXPECT(VM_OK, NULL, vm_config_set_method(cfg, VM_METHOD_VMD));
  EXPECT(VM_OK, NULL, vm_config_set_curve_scheme(cfg, VM_SCHEME_CUBIC));
  EXPECT(VM_OK, NULL, vm_config_set_energy(cfg, VM_ENERGY_E3, 0.0));
  EXPECT_OUT_NULL(VM_ERR_INVALID_ARGUMENT, "too few", m,
                  vm_solve(body, NULL, keys, times, 2, cfg, &m));
  EXPECT(VM_OK, NULL, vm_config_set_energy(cfg, VM_ENERGY_E2, 0.0));
  EXPECT(VM_OK, NULL, vm_config_set_method(cfg, VM_METHOD_CMD));

  /* Every scheme solves; the report names it and whether the keys are interpolated. */
  for (i = 0; i < sizeof schemes / sizeof schemes[0]; ++i) {
    vm_report r;
    EXPECT(VM_OK, NULL, vm_config_set_curve_scheme(cfg, schemes[i]));
    EXPECT(VM_OK, NULL, vm_solve(body, NULL, keys, times, 5, cfg, &m));
    memset(&r, 0, sizeof r);
    r.struct_size = sizeof r;
    EXPECT(VM_OK, NULL, vm_motion_report(m, &r));
    ++cases;
    if (r.curve_scheme != schemes[i] || r.keys_interpolated != interpolating[i] ||
        r.struct_size != sizeof r) {
      ++failed_cases;
      printf("FAIL scheme %d: report curve_scheme %d, keys_interpolated %d, struct_size %u\n",
             (int)schemes[i], (int)r.curve_scheme, (int)r.keys_interpolated,
             (unsigned)r.struct_size);
    }
    vm_motion_free(m);
    m = NULL;
  }
  EXPECT(VM_OK, NULL, vm_config_set_curve_scheme(cfg, VM_SCHEME_CUBIC));
}

/* vm_smooth_motion: every pointer, the mask, counts, poses and times. */
static void test_smooth(const vm_body *body, vm_config *cfg) {
  enum { N = 24 };
  vm_pose p[N];
  double t[N + 1];
  uint8_t mask[N];
  vm_motion *m = NULL;
  size_t i;
  int calls = 0;

  for (i = 0; i < N; ++i) {
    double a = 0.15 * (double)i;
    vm_test_axis_angle(0.3, 1.0, 0.2, a + 0.02 * sin(7.0 * (double)i), p[i].rotation);
    p[i].translation[0] = (double)i * 0.2;
    p[i].translation[1] = sin(a) + 0.01 * cos(11.0 * (double)i);
    p[i].translation[2] = 0.1 * (double)i;
    t[i] = 0.1 * (double)i;
    mask[i] = (uint8_t)(i % 8 == 0 || i == N - 1);
  }
  t[N] = 0.1 * N;

  EXPECT_OUT_NULL(VM_ERR_NULL, "body", m, vm_smooth_motion(NULL, p, t, N, mask, N, cfg, &m));
  EXPECT_OUT_NULL(VM_ERR_NULL, "poses", m, vm_smooth_motion(body, NULL, t, N, mask, N, cfg, &m));
  EXPECT_OUT_NULL(VM_ERR_NULL, "config", m, vm_smooth_motion(body, p, t, N, mask, N, NULL, &m));
  EXPECT(VM_ERR_NULL, "out_motion", vm_smooth_motion(body, p, t, N, mask, N, cfg, NULL));
  EXPECT_OUT_NULL(VM_ERR_NULL, "fixed_mask", m,
                  vm_smooth_motion(body, p, t, N, NULL, N, cfg, &m));

  /* Mask length mismatch, bad mask values. */
  EXPECT_OUT_NULL(VM_ERR_INVALID_ARGUMENT, "mask_len", m,
                  vm_smooth_motion(body, p, t, N, mask, N - 1, cfg, &m));
  EXPECT_OUT_NULL(VM_ERR_INVALID_ARGUMENT, "mask_len", m,
                  vm_smooth_motion(body, p, t, N, mask, N + 1, cfg, &m));
  mask[3] = 2;
  EXPECT_OUT_NULL(VM_ERR_INVALID_ARGUMENT, "fixed_mask[3]", m,
                  vm_smooth_motion(body, p, t, N, mask, N, cfg, &m));
  mask[3] = 0;

  /* Counts: too few poses, too many. */
  EXPECT_OUT_NULL(VM_ERR_INVALID_ARGUMENT, "count", m,
                  vm_smooth_motion(body, p, t, 2, mask, 2, cfg, &m));
  EXPECT_OUT_NULL(VM_ERR_INVALID_ARGUMENT, "count", m,
                  vm_smooth_motion(body, p, t, 0, NULL, 0, cfg, &m));
  EXPECT_OUT_NULL(VM_ERR_LIMIT, NULL, m,
                  vm_smooth_motion(body, p, t, SIZE_MAX, mask, N, cfg, &m));

  /* Too few fixed poses for E2 (an open motion needs 2); none is fine with smoothing. */
  EXPECT_OUT_NULL(VM_ERR_INVALID_ARGUMENT, "fixed poses", m,
                  vm_smooth_motion(body, p, t, N, NULL, 0, cfg, &m));
  {
    uint8_t one[N];
    memset(one, 0, sizeof one);
    one[5] = 1;
    EXPECT_OUT_NULL(VM_ERR_INVALID_ARGUMENT, "fixed poses", m,
                    vm_smooth_motion(body, p, t, N, one, N, cfg, &m));
  }
  EXPECT(VM_OK, NULL, vm_config_set_energy(cfg, VM_ENERGY_SMOOTHING, 100.0));
  EXPECT(VM_OK, NULL, vm_smooth_motion(body, p, t, N, NULL, 0, cfg, &m));
  vm_motion_free(m);
  m = NULL;
  EXPECT(VM_OK, NULL, vm_config_set_energy(cfg, VM_ENERGY_E2, 0.0));

  /* Bad poses and times. */
  p[5].rotation[0] *= 1.01;
  EXPECT_OUT_NULL(VM_ERR_INVALID_ARGUMENT, "pose 5", m,
                  vm_smooth_motion(body, p, t, N, mask, N, cfg, &m));
  p[5].rotation[0] /= 1.01;
  p[6].translation[1] = NAN;
  EXPECT_OUT_NULL(VM_ERR_INVALID_ARGUMENT, "pose 6", m,
                  vm_smooth_motion(body, p, t, N, mask, N, cfg, &m));
  p[6].translation[1] = sin(0.9);
  t[4] = t[3];
  EXPECT_OUT_NULL(VM_ERR_INVALID_ARGUMENT, NULL, m,
                  vm_smooth_motion(body, p, t, N, mask, N, cfg, &m));
  t[4] = 0.4;

  /* Cancellation. */
  EXPECT(VM_OK, NULL, vm_config_set_progress(cfg, cancel_at_once, &calls));
  EXPECT_OUT_NULL(VM_ERR_CANCELLED, NULL, m, vm_smooth_motion(body, p, t, N, mask, N, cfg, &m));
  EXPECT(VM_OK, NULL, vm_config_set_progress(cfg, NULL, NULL));

  /* Success: fixed poses come back exactly, keys are the fixed poses, the energy drops. */
  EXPECT(VM_OK, NULL, vm_smooth_motion(body, p, t, N, mask, N, cfg, &m));
  if (m != NULL) {
    vm_pose out[N];
    size_t keys_out[N], nkeys = 0;
    vm_report r;
    int exact = 1;
    EXPECT(VM_OK, NULL, vm_motion_poses(m, out, N));
    EXPECT(VM_OK, NULL, vm_motion_key_count(m, &nkeys));
    EXPECT(VM_OK, NULL, vm_motion_key_indices(m, keys_out, N));
    for (i = 0; i < N; ++i) {
      if (mask[i] && (memcmp(out[i].translation, p[i].translation, sizeof p[i].translation) != 0 ||
                      vm_test_quat_absdot(out[i].rotation, p[i].rotation) < 1.0 - 1e-15)) {
        exact = 0;
      }
    }
    memset(&r, 0, sizeof r);
    r.struct_size = sizeof r;
    EXPECT(VM_OK, NULL, vm_motion_report(m, &r));
    ++cases;
    if (!exact || nkeys != 4 || keys_out[1] != 8 || r.curve_scheme != -1 ||
        r.method != VM_METHOD_VMD || !(r.energy_final < r.energy_initial)) {
      ++failed_cases;
      printf("FAIL smoothing: exact %d, keys %zu, scheme %d, method %d, energy %g -> %g\n", exact,
             nkeys, (int)r.curve_scheme, (int)r.method, r.energy_initial, r.energy_final);
    }
  }
  vm_motion_free(m);
}

static void test_motion(const vm_body *body, vm_config *cfg) {
  vm_motion *m = solve_or_null(body, cfg), *cyc = NULL;
  size_t n = 0, nk = 0, i;
  vm_pose *poses, pose;
  double *t, t0 = 0, t1 = 0;
  size_t kidx[VM_TEST_KEYS];
  vm_report r;
  const double sentinel = -12345.0;

  if (m == NULL) {
    return;
  }
  EXPECT(VM_ERR_NULL, "motion", vm_motion_pose_count(NULL, &n));
  EXPECT(VM_ERR_NULL, "out_count", vm_motion_pose_count(m, NULL));
  EXPECT(VM_OK, NULL, vm_motion_pose_count(m, &n));
  poses = (vm_pose *)malloc(n * sizeof *poses);
  t = (double *)malloc(n * sizeof *t);
  if (poses == NULL || t == NULL) {
    ++failed_cases;
    free(poses);
    free(t);
    vm_motion_free(m);
    return;
  }

  EXPECT(VM_ERR_NULL, "motion", vm_motion_poses(NULL, poses, n));
  EXPECT(VM_ERR_NULL, "out", vm_motion_poses(m, NULL, n));
  EXPECT(VM_ERR_NULL, "motion", vm_motion_times(NULL, t, n));
  EXPECT(VM_ERR_NULL, "out", vm_motion_times(m, NULL, n));
  EXPECT(VM_ERR_NULL, "motion", vm_motion_key_count(NULL, &nk));
  EXPECT(VM_ERR_NULL, "out_count", vm_motion_key_count(m, NULL));
  EXPECT(VM_ERR_NULL, "motion", vm_motion_key_indices(NULL, kidx, VM_TEST_KEYS));
  EXPECT(VM_ERR_NULL, "out", vm_motion_key_indices(m, NULL, VM_TEST_KEYS));
  EXPECT(VM_ERR_NULL, "motion", vm_motion_time_range(NULL, &t0, &t1));
  EXPECT(VM_ERR_NULL, "out_start", vm_motion_time_range(m, NULL, &t1));
  EXPECT(VM_ERR_NULL, "out_end", vm_motion_time_range(m, &t0, NULL));
  EXPECT(VM_ERR_NULL, "motion", vm_motion_sample(NULL, 1.0, &pose));
  EXPECT(VM_ERR_NULL, "out_pose", vm_motion_sample(m, 1.0, NULL));
  EXPECT(VM_ERR_NULL, "motion", vm_motion_report(NULL, &r));
  EXPECT(VM_ERR_NULL, "report", vm_motion_report(m, NULL));
  memset(&r, 0, sizeof r);
  EXPECT(VM_ERR_INVALID_ARGUMENT, "struct_size", vm_motion_report(m, &r));

  /* Capacity too small: an error, and not one element written. */
  for (i = 0; i < n; ++i) {
    int j;
    for (j = 0; j < 4; ++j) {
      poses[i].rotation[j] = sentinel;
    }
    for (j = 0; j < 3; ++j) {
      poses[i].translation[j] = sentinel;
    }
    t[i] = sentinel;
  }
  for (i = 0; i < VM_TEST_KEYS; ++i) {
    kidx[i] = 777;
  }
  EXPECT(VM_ERR_BUFFER_TOO_SMALL, NULL, vm_motion_poses(m, poses, n - 1));
  EXPECT(VM_ERR_BUFFER_TOO_SMALL, NULL, vm_motion_poses(m, poses, 0));
  EXPECT(VM_ERR_BUFFER_TOO_SMALL, NULL, vm_motion_times(m, t, n - 1));
  EXPECT(VM_ERR_BUFFER_TOO_SMALL, NULL, vm_motion_times(m, t, 1));
  EXPECT(VM_ERR_BUFFER_TOO_SMALL, NULL, vm_motion_key_indices(m, kidx, VM_TEST_KEYS - 1));
  {
    int untouched = 1;
    for (i = 0; i < n; ++i) {
      int j;
      for (j = 0; j < 4; ++j) {
        untouched &= poses[i].rotation[j] == sentinel;
      }
      for (j = 0; j < 3; ++j) {
        untouched &= poses[i].translation[j] == sentinel;
      }
      untouched &= t[i] == sentinel;
    }
    for (i = 0; i < VM_TEST_KEYS; ++i) {
      untouched &= kidx[i] == 777;
    }
    ++cases;
    failed_cases += !untouched;
    printf("%s nothing written on VM_ERR_BUFFER_TOO_SMALL (sentinels intact)\n",
           untouched ? "PASS" : "FAIL");
  }
  /* The key count sizes the key-index buffer. */
  EXPECT(VM_OK, NULL, vm_motion_key_count(m, &nk));
  ++cases;
  if (nk != VM_TEST_KEYS) {
    ++failed_cases;
    printf("FAIL vm_motion_key_count = %zu, expected %d\n", nk, VM_TEST_KEYS);
  }
  EXPECT(VM_OK, NULL, vm_motion_key_indices(m, kidx, VM_TEST_KEYS));

  /* Sampling an open motion outside its time range or at a non-finite time. */
  EXPECT(VM_OK, NULL, vm_motion_time_range(m, &t0, &t1));
  EXPECT(VM_OK, NULL, vm_motion_sample(m, t0, &pose));
  EXPECT(VM_OK, NULL, vm_motion_sample(m, t1, &pose));
  EXPECT(VM_ERR_INVALID_ARGUMENT, NULL, vm_motion_sample(m, t0 - 1e-6, &pose));
  EXPECT(VM_ERR_INVALID_ARGUMENT, NULL, vm_motion_sample(m, t1 + 1e-6, &pose));
  EXPECT(VM_ERR_INVALID_ARGUMENT, NULL, vm_motion_sample(m, t1 + 100.0, &pose));
  EXPECT(VM_ERR_INVALID_ARGUMENT, NULL, vm_motion_sample(m, NAN, &pose));
  EXPECT(VM_ERR_INVALID_ARGUMENT, NULL, vm_motion_sample(m, INFINITY, &pose));
  EXPECT(VM_ERR_INVALID_ARGUMENT, NULL, vm_motion_sample(m, -INFINITY, &pose));

  /* Cyclic motions wrap any finite t, but not NaN or infinity. */
  EXPECT(VM_OK, NULL, vm_config_set_cyclic(cfg, 1));
  EXPECT(VM_OK, NULL, vm_solve(body, NULL, keys, times, 5, cfg, &cyc));
  EXPECT(VM_OK, NULL, vm_config_set_cyclic(cfg, 0));
  EXPECT(VM_OK, NULL, vm_motion_sample(cyc, t1 + 100.0, &pose));
  EXPECT(VM_OK, NULL, vm_motion_sample(cyc, -1e3, &pose));
  EXPECT(VM_ERR_INVALID_ARGUMENT, NULL, vm_motion_sample(cyc, NAN, &pose));
  EXPECT(VM_ERR_INVALID_ARGUMENT, NULL, vm_motion_sample(cyc, INFINITY, &pose));

  vm_motion_free(cyc);
  vm_motion_free(m);
  free(poses);
  free(t);
}

/* Distance queries: NULL pointers, bad poses, NaN bounds, struct sizes. */
static void test_scene_queries(const vm_body *body) {
  vm_scene *scene = NULL;
  vm_pose pose = {{1.0, 0.0, 0.0, 0.0}, {0.0, 0.0, 0.0}};
  vm_pose bad;
  vm_distance_result r;
  vm_point_distance pr;
  const double p[3] = {0.0, 0.0, 5.0};
  double q[3] = {0.0, 0.0, 5.0};
  double d = 0.0;
  double ob[3 * VM_BOX_VERTICES];
  const double c[3] = {4.0, 0.0, 0.0};
  int i;
  vm_test_box(1.0, 1.0, 1.0, c, ob, box_t);
  EXPECT(VM_OK, NULL, vm_scene_new(&scene));
  /* An empty scene is infinitely far. */
  EXPECT(VM_OK, NULL, vm_scene_distance(scene, body, &pose, &d));
  ++cases;
  if (!(isinf(d) && d > 0.0)) {
    ++failed_cases;
    printf("FAIL empty scene distance %g, expected +INFINITY\n", d);
  }
  EXPECT(VM_OK, NULL, vm_scene_add_obstacle(scene, ob, 8, box_t, 12, NULL));

  EXPECT(VM_ERR_NULL, "scene", vm_scene_distance(NULL, body, &pose, &d));
  EXPECT(VM_ERR_NULL, "body", vm_scene_distance(scene, NULL, &pose, &d));
  EXPECT(VM_ERR_NULL, "pose", vm_scene_distance(scene, body, NULL, &d));
  EXPECT(VM_ERR_NULL, "out_signed_distance", vm_scene_distance(scene, body, &pose, NULL));
  bad = pose;
  for (i = 0; i < 4; ++i) {
    bad.rotation[i] *= 1.1;
  }
  EXPECT(VM_ERR_INVALID_ARGUMENT, "norm", vm_scene_distance(scene, body, &bad, &d));
  bad = pose;
  bad.translation[1] = NAN;
  EXPECT(VM_ERR_INVALID_ARGUMENT, "non-finite", vm_scene_distance(scene, body, &bad, &d));
  bad = pose;
  bad.rotation[0] = INFINITY;
  EXPECT(VM_ERR_INVALID_ARGUMENT, "non-finite", vm_scene_distance(scene, body, &bad, &d));
  EXPECT(VM_OK, NULL, vm_scene_distance(scene, body, &pose, &d));
  CHECK_NEAR_CASE(d, 2.5, 1e-12); /* box half-width 0.5 at 0, obstacle [3, 5] */

  memset(&r, 0, sizeof r);
  r.struct_size = sizeof r;
  EXPECT(VM_ERR_NULL, "scene", vm_scene_distance_ex(NULL, body, &pose, INFINITY, &r));
  EXPECT(VM_ERR_NULL, "body", vm_scene_distance_ex(scene, NULL, &pose, INFINITY, &r));
  EXPECT(VM_ERR_NULL, "pose", vm_scene_distance_ex(scene, body, NULL, INFINITY, &r));
  EXPECT(VM_ERR_NULL, "out", vm_scene_distance_ex(scene, body, &pose, INFINITY, NULL));
  EXPECT(VM_ERR_INVALID_ARGUMENT, "max_distance",
         vm_scene_distance_ex(scene, body, &pose, NAN, &r));
  EXPECT(VM_ERR_INVALID_ARGUMENT, "non-finite",
         vm_scene_distance_ex(scene, body, &bad, INFINITY, &r));
  r.struct_size = 0;
  EXPECT(VM_ERR_INVALID_ARGUMENT, "struct_size",
         vm_scene_distance_ex(scene, body, &pose, INFINITY, &r));
  /* A caller with an older, shorter struct gets the fields that fit. */
  r.struct_size = (uint32_t)(offsetof(vm_distance_result, signed_distance) + sizeof(double));
  r.point_on_body[0] = 123.0;
  EXPECT(VM_OK, NULL, vm_scene_distance_ex(scene, body, &pose, INFINITY, &r));
  ++cases;
  if (r.struct_size != offsetof(vm_distance_result, signed_distance) + sizeof(double) ||
      r.point_on_body[0] != 123.0 || fabs(r.signed_distance - 2.5) > 1e-12 || r.obstacle != 0) {
    ++failed_cases;
    printf("FAIL short vm_distance_result: size %u, distance %g, obstacle %u\n",
           (unsigned)r.struct_size, r.signed_distance, (unsigned)r.obstacle);
  }
  /* Stopping early at max_distance. */
  r.struct_size = sizeof r;
  EXPECT(VM_OK, NULL, vm_scene_distance_ex(scene, body, &pose, 1.0, &r));
  ++cases;
  if (r.exact != 0 || r.obstacle != VM_NO_OBSTACLE || !(r.signed_distance >= 1.0) ||
      r.struct_size != sizeof r) {
    ++failed_cases;
    printf("FAIL bounded query: exact %d, obstacle %u, distance %g\n", (int)r.exact,
           (unsigned)r.obstacle, r.signed_distance);
  }

  memset(&pr, 0, sizeof pr);
  pr.struct_size = sizeof pr;
  EXPECT(VM_ERR_NULL, "scene", vm_scene_point_distance(NULL, p, INFINITY, &pr));
  EXPECT(VM_ERR_NULL, "point", vm_scene_point_distance(scene, NULL, INFINITY, &pr));
  EXPECT(VM_ERR_NULL, "out", vm_scene_point_distance(scene, p, INFINITY, NULL));
  EXPECT(VM_ERR_INVALID_ARGUMENT, "max_distance",
         vm_scene_point_distance(scene, p, NAN, &pr));
  q[1] = NAN;
  EXPECT(VM_ERR_INVALID_ARGUMENT, "point[1]", vm_scene_point_distance(scene, q, INFINITY, &pr));
  q[1] = -INFINITY;
  EXPECT(VM_ERR_INVALID_ARGUMENT, "point[1]", vm_scene_point_distance(scene, q, INFINITY, &pr));
  pr.struct_size = 2;
  EXPECT(VM_ERR_INVALID_ARGUMENT, "struct_size",
         vm_scene_point_distance(scene, p, INFINITY, &pr));
  pr.struct_size = sizeof pr;
  EXPECT(VM_OK, NULL, vm_scene_point_distance(scene, p, INFINITY, &pr));
  CHECK_NEAR_CASE(pr.signed_distance, sqrt(9.0 + 16.0), 1e-12);
  vm_scene_free(scene);
}

int main(void) {
  vm_body *body = NULL;
  vm_config *cfg = NULL;
  const double c0[3] = {0.0, 0.0, 0.0};

  /* Before any call the message exists and is empty. */
  ++cases;
  if (vm_last_error_message() == NULL || vm_last_error_message()[0] != '\0') {
    ++failed_cases;
    printf("FAIL vm_last_error_message() before any call is not \"\"\n");
  }
  vm_test_box(0.5, 1.0, 1.5, c0, box_v, box_t);
  vm_test_keys(keys);

  test_status_names();
  test_free_null();
  test_body_from_mesh();
  test_body_from_points();

  if (vm_body_from_mesh(box_v, VM_BOX_VERTICES, box_t, VM_BOX_TRIANGLES, &body) != VM_OK ||
      vm_config_new(&cfg) != VM_OK) {
    fprintf(stderr, "setup failed: %s\n", vm_last_error_message());
    vm_body_free(body);
    return 1;
  }
  test_mass_properties(body);
  test_config(cfg);
  /* Small motions keep the test fast, also under valgrind. */
  vm_config_set_sample_count(cfg, 21);
  vm_config_set_method(cfg, VM_METHOD_CMD);
  test_solve(body, cfg);
  test_scene_queries(body);
  test_motion(body, cfg);
  test_schemes(body, cfg);
  test_smooth(body, cfg);

  vm_config_free(cfg);
  vm_body_free(body);
  printf("errors: %d cases, %d failed\n", cases, failed_cases);
  return failed_cases == 0 ? 0 : 1;
}
