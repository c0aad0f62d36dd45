/*
 * Lifecycle test of the C ABI: a body from a box mesh built in code (mass properties against
 * the closed-form values), a point body, configurations, open CMD and VMD solves through five
 * keys with large rotations, a cyclic solve, chord-length times, the progress callback, and
 * every read-out function including the struct_size protocol of the growing structs.
 * Everything created is freed, so that valgrind and LeakSanitizer see no leaks.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "vm_test.h"

/* Box half-extents (distinct, ascending so that the second moments come out in this order)
 * and an off-origin centre, so that the barycenter is checked too. */
#define BOX_A 0.4
#define BOX_B 0.7
#define BOX_C 1.1
static const double box_center[3] = {0.3, -0.2, 0.5};

static const double key_times_open[VM_TEST_KEYS] = {0.0, 1.0, 2.5, 3.5, 5.0};
static const double key_times_cyclic[VM_TEST_KEYS + 1] = {0.0, 1.0, 2.0, 3.5, 4.5, 6.0};

/* Relative closeness for values of arbitrary scale. */
static int rel_near(double a, double b, double rel) {
  return fabs(a - b) <= rel * fmax(fabs(a), fabs(b));
}

static vm_body *make_box_body(void) {
  double v[3 * VM_BOX_VERTICES];
  uint32_t t[3 * VM_BOX_TRIANGLES];
  vm_body *body = NULL;
  vm_test_box(BOX_A, BOX_B, BOX_C, box_center, v, t);
  /* The test's own mesh must be outward oriented, or the checks below mean nothing. */
  CHECK_NEAR(vm_test_mesh_volume(v, t, VM_BOX_TRIANGLES), 8.0 * BOX_A * BOX_B * BOX_C, 1e-12);
  CHECK_OK(vm_body_from_mesh(v, VM_BOX_VERTICES, t, VM_BOX_TRIANGLES, &body));
  CHECK(body != NULL);
  CHECK(strcmp(vm_last_error_message(), "") == 0);
  return body;
}

/* Closed-form mass properties of a solid box of half-extents a < b < c (unit density). */
static void check_box_properties(const vm_mass_properties *p, double a, double b, double c,
                                 const double center[3]) {
  const double m = 8.0 * a * b * c;
  const double lam[3] = {m * a * a / 3.0, m * b * b / 3.0, m * c * c / 3.0};
  const double tr = lam[0] + lam[1] + lam[2];
  double r[3][3];
  const double *q = p->principal_frame;
  int j;
  CHECK(p->struct_size == sizeof(vm_mass_properties));
  CHECK(p->reserved == 0);
  CHECK_NEAR(p->mass, m, 1e-12 * m);
  for (j = 0; j < 3; ++j) {
    CHECK_NEAR(p->barycenter[j], center[j], 1e-12);
    CHECK_NEAR(p->second_moments[j], lam[j], 1e-10 * lam[j]);
    CHECK_NEAR(p->principal_inertia[j], tr - lam[j], 1e-10 * tr);
    CHECK_NEAR(p->metric_weights[j], lam[j] / m, 1e-10 * lam[j] / m);
  }
  CHECK(p->second_moments[0] <= p->second_moments[1]);
  CHECK(p->second_moments[1] <= p->second_moments[2]);
  CHECK_NEAR(p->bounding_radius, sqrt(a * a + b * b + c * c), 1e-12);
  /* The principal frame of an axis-aligned box is the identity up to the axes' signs. */
  CHECK_NEAR(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3], 1.0, 1e-12);
  r[0][0] = 1 - 2 * (q[2] * q[2] + q[3] * q[3]);
  r[1][1] = 1 - 2 * (q[1] * q[1] + q[3] * q[3]);
  r[2][2] = 1 - 2 * (q[1] * q[1] + q[2] * q[2]);
  for (j = 0; j < 3; ++j) {
    CHECK_NEAR(fabs(r[j][j]), 1.0, 1e-9);
  }
}

static void test_mass_properties(const vm_body *body) {
  vm_mass_properties p;
  union {
    vm_mass_properties p;
    unsigned char bytes[sizeof(vm_mass_properties) + 16];
  } u;
  size_t prefix = offsetof(vm_mass_properties, barycenter), i;

  memset(&p, 0, sizeof p);
  p.struct_size = sizeof p;
  CHECK_OK(vm_body_mass_properties(body, &p));
  check_box_properties(&p, BOX_A, BOX_B, BOX_C, box_center);
  printf("box body: mass %.6f, second moments %.6f %.6f %.6f, bounding radius %.6f\n", p.mass,
         p.second_moments[0], p.second_moments[1], p.second_moments[2], p.bounding_radius);

  /* An older caller's smaller struct: only the prefix is written. */
  memset(&u, 0xA5, sizeof u);
  u.p.struct_size = (uint32_t)prefix;
  CHECK_OK(vm_body_mass_properties(body, &u.p));
  CHECK(u.p.struct_size == prefix);
  CHECK(u.p.mass == p.mass);
  for (i = prefix; i < sizeof u.bytes; ++i) {
    CHECK(u.bytes[i] == 0xA5);
  }
  /* A newer caller's larger struct: the library writes what it knows and says so. */
  memset(&u, 0xA5, sizeof u);
  u.p.struct_size = (uint32_t)sizeof u;
  CHECK_OK(vm_body_mass_properties(body, &u.p));
  CHECK(u.p.struct_size == sizeof(vm_mass_properties));
  CHECK(u.p.bounding_radius == p.bounding_radius);
  CHECK(memcmp(u.p.metric_weights, p.metric_weights, sizeof p.metric_weights) == 0);
  for (i = sizeof(vm_mass_properties); i < sizeof u.bytes; ++i) {
    CHECK(u.bytes[i] == 0xA5);
  }
  printf("ok   mass properties of the box, struct_size prefix %u and oversize %u\n",
         (unsigned)prefix, (unsigned)sizeof u);
}

/* A box mesh with every triangle reversed (inward) is accepted with the same properties. */
static void test_inward_box(void) {
  double v[3 * VM_BOX_VERTICES];
  uint32_t t[3 * VM_BOX_TRIANGLES];
  vm_body *body = NULL;
  vm_mass_properties p;
  const double c0[3] = {0.0, 0.0, 0.0};
  int k;
  vm_test_box(1.0, 2.0, 3.0, c0, v, t);
  for (k = 0; k < VM_BOX_TRIANGLES; ++k) {
    uint32_t tmp = t[3 * k + 1];
    t[3 * k + 1] = t[3 * k + 2];
    t[3 * k + 2] = tmp;
  }
  CHECK_OK(vm_body_from_mesh(v, VM_BOX_VERTICES, t, VM_BOX_TRIANGLES, &body));
  memset(&p, 0, sizeof p);
  p.struct_size = sizeof p;
  CHECK_OK(vm_body_mass_properties(body, &p));
  check_box_properties(&p, 1.0, 2.0, 3.0, c0);
  vm_body_free(body);
  printf("ok   inward-oriented box accepted, mass %.6f\n", p.mass);
}

/* Unit point masses at the corners of a box: J = diag(8a², 8b², 8c²); with weights. */
static void test_point_body(void) {
  double v[3 * VM_BOX_VERTICES], w[VM_BOX_VERTICES];
  uint32_t t[3 * VM_BOX_TRIANGLES];
  vm_body *body = NULL;
  vm_mass_properties p;
  const double c0[3] = {1.0, 2.0, 3.0};
  int j;
  vm_test_box(0.5, 1.0, 2.0, c0, v, t);
  CHECK_OK(vm_body_from_points(v, VM_BOX_VERTICES, NULL, &body));
  memset(&p, 0, sizeof p);
  p.struct_size = sizeof p;
  CHECK_OK(vm_body_mass_properties(body, &p));
  CHECK_NEAR(p.mass, 8.0, 1e-12);
  CHECK_NEAR(p.second_moments[0], 8.0 * 0.25, 1e-10);
  CHECK_NEAR(p.second_moments[1], 8.0 * 1.0, 1e-10);
  CHECK_NEAR(p.second_moments[2], 8.0 * 4.0, 1e-10);
  for (j = 0; j < 3; ++j) {
    CHECK_NEAR(p.barycenter[j], c0[j], 1e-12);
  }
  CHECK_NEAR(p.bounding_radius, sqrt(0.25 + 1.0 + 4.0), 1e-12);
  vm_body_free(body);

  /* Weight 3 everywhere: mass and moments scale, metric weights (per unit mass) do not. */
  for (j = 0; j < VM_BOX_VERTICES; ++j) {
    w[j] = 3.0;
  }
  body = NULL;
  CHECK_OK(vm_body_from_points(v, VM_BOX_VERTICES, w, &body));
  CHECK_OK(vm_body_mass_properties(body, &p));
  CHECK_NEAR(p.mass, 24.0, 1e-12);
  CHECK_NEAR(p.second_moments[2], 24.0 * 4.0, 1e-9);
  CHECK_NEAR(p.metric_weights[2], 4.0, 1e-12);
  vm_body_free(body);
  printf("ok   point body: corner masses, unit and weighted\n");
}

static vm_config *make_config(int32_t method, int32_t cyclic, size_t samples) {
  vm_config *cfg = NULL;
  CHECK_OK(vm_config_new(&cfg));
  CHECK(cfg != NULL);
  CHECK_OK(vm_config_set_method(cfg, method));
  CHECK_OK(vm_config_set_cyclic(cfg, cyclic));
  CHECK_OK(vm_config_set_sample_count(cfg, samples));
  return cfg;
}

static void get_report(const vm_motion *m, vm_report *r) {
  memset(r, 0, sizeof *r);
  r->struct_size = sizeof *r;
  CHECK_OK(vm_motion_report(m, r));
  CHECK(r->struct_size == sizeof *r);
}

static void print_report(const char *label, const vm_report *r, size_t poses) {
  printf("%-12s method %d, energy %d: E initial %.6g, final %.6g, affine bound %.6g, "
         "%u iterations, converged %d, residual %.3g, %u backtracks, %u medial-axis "
         "fallbacks, %zu poses, %.4f s\n",
         label, r->method, r->energy, r->energy_initial, r->energy_final, r->energy_affine,
         r->iterations, r->converged, r->residual, r->backtracks, r->medial_axis_fallbacks,
         poses, r->seconds);
}

/*
 * Reads every output of `m` and checks the contract: `keys` reproduced at their times
 * (`times` may be NULL for chord-length times), unit and sign-continuous quaternions,
 * vm_motion_sample hitting every output pose, and the time range.
 */
static void check_motion(const vm_motion *m, const vm_pose *keys, const double *times,
                         size_t key_count, int cyclic, size_t expected_poses,
                         const char *label) {
  size_t n = 0, i, k;
  vm_pose *poses;
  double *t;
  size_t kidx[VM_TEST_KEYS + 1], nk = 0;
  double t_start = NAN, t_end = NAN, max_key_err = 0.0, max_sample_err = 0.0;

  CHECK_OK(vm_motion_pose_count(m, &n));
  CHECK(n == expected_poses);
  CHECK_OK(vm_motion_key_count(m, &nk));
  CHECK(nk == key_count);
  if (n < 2 || key_count > VM_TEST_KEYS + 1) {
    return;
  }
  poses = (vm_pose *)malloc(n * sizeof *poses);
  t = (double *)malloc(n * sizeof *t);
  CHECK(poses != NULL && t != NULL);
  if (poses == NULL || t == NULL) {
    free(poses);
    free(t);
    return;
  }
  CHECK_OK(vm_motion_poses(m, poses, n));
  CHECK_OK(vm_motion_times(m, t, n));
  CHECK_OK(vm_motion_key_indices(m, kidx, key_count));
  CHECK_OK(vm_motion_time_range(m, &t_start, &t_end));

  /* Times: strictly increasing, range as documented. */
  for (i = 1; i < n; ++i) {
    CHECK(t[i] > t[i - 1]);
  }
  CHECK(t_start == t[0]);
  if (cyclic) {
    CHECK(t_end > t[n - 1]);
    if (times != NULL) {
      CHECK_NEAR(t_end, times[key_count], 1e-12);
    }
  } else {
    CHECK(t_end == t[n - 1]);
  }
  if (times == NULL) {
    CHECK(t[0] == 0.0); /* chord-length times start at 0 */
  }

  /* Keys: at their indices and times, poses as given (q and -q the same key). */
  CHECK(kidx[0] == 0);
  if (!cyclic) {
    CHECK(kidx[key_count - 1] == n - 1);
  }
  for (k = 0; k < key_count; ++k) {
    const vm_pose *p;
    if (k > 0) {
      CHECK(kidx[k] > kidx[k - 1] + 1); /* at least one pose inside every key interval */
    }
    CHECK(kidx[k] < n);
    if (kidx[k] >= n) {
      continue;
    }
    p = &poses[kidx[k]];
    if (times != NULL) {
      CHECK_NEAR(t[kidx[k]], times[k], 1e-12);
    }
    max_key_err = fmax(max_key_err, vm_test_quat_dist(p->rotation, keys[k].rotation));
    max_key_err = fmax(max_key_err, vm_test_vec3_dist(p->translation, keys[k].translation));
  }
  CHECK(max_key_err <= 1e-9);

  /* Quaternions: unit to 1e-12 and sign-continuous. */
  for (i = 0; i < n; ++i) {
    const double *q = poses[i].rotation;
    CHECK_NEAR(sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]), 1.0, 1e-12);
    if (i > 0) {
      const double *p = poses[i - 1].rotation;
      CHECK(p[0] * q[0] + p[1] * q[1] + p[2] * q[2] + p[3] * q[3] >= 0.0);
    }
  }

  /* The interpolant hits every output pose, with the output's quaternion sign. */
  for (i = 0; i < n; ++i) {
    vm_pose s;
    int j;
    CHECK_OK(vm_motion_sample(m, t[i], &s));
    for (j = 0; j < 4; ++j) {
      max_sample_err = fmax(max_sample_err, fabs(s.rotation[j] - poses[i].rotation[j]));
    }
    max_sample_err = fmax(max_sample_err, vm_test_vec3_dist(s.translation, poses[i].translation));
  }
  CHECK(max_sample_err <= 1e-9);

  /* Between the output poses: unit quaternions close to the neighbouring poses. */
  for (i = 0; i + 1 < n; ++i) {
    vm_pose s;
    const double *q = s.rotation;
    CHECK_OK(vm_motion_sample(m, 0.5 * (t[i] + t[i + 1]), &s));
    CHECK_NEAR(sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]), 1.0, 1e-12);
    /* The sign follows the pose at the start of the interval; 50 poses per key interval
     * make consecutive rotations close, so the midpoint is close to both neighbours. */
    {
      const double *a = poses[i].rotation, *b = poses[i + 1].rotation;
      const double da = q[0] * a[0] + q[1] * a[1] + q[2] * a[2] + q[3] * a[3];
      const double db = vm_test_quat_absdot(q, b), dab = vm_test_quat_absdot(a, b);
      CHECK(da > 0.9 && db > 0.9);
      if (!(da > 0.9 && db > 0.9)) {
        fprintf(stderr, "  %s: sample at %.6g between poses %zu and %zu: q = (%g, %g, %g, %g),"
                " dots %g and %g with the poses, %g between the poses\n",
                label, 0.5 * (t[i] + t[i + 1]), i, i + 1, q[0], q[1], q[2], q[3], da, db, dab);
      }
    }
  }

  if (cyclic) {
    /* Cyclic motions wrap t modulo the period: the end is the start again. */
    const double period = t_end - t_start;
    vm_pose s;
    CHECK_OK(vm_motion_sample(m, t_end, &s));
    CHECK(vm_test_quat_dist(s.rotation, poses[0].rotation) <= 1e-9);
    CHECK(vm_test_vec3_dist(s.translation, poses[0].translation) <= 1e-9);
    for (i = 0; i < n; i += n / 7 + 1) {
      vm_pose a, b;
      CHECK_OK(vm_motion_sample(m, t[i] + 2.0 * period, &a));
      CHECK_OK(vm_motion_sample(m, t[i] - 3.0 * period, &b));
      CHECK(vm_test_quat_dist(a.rotation, poses[i].rotation) <= 1e-9);
      CHECK(vm_test_vec3_dist(a.translation, poses[i].translation) <= 1e-9);
      CHECK(vm_test_quat_dist(b.rotation, poses[i].rotation) <= 1e-9);
      CHECK(vm_test_vec3_dist(b.translation, poses[i].translation) <= 1e-9);
    }
  }

  printf("ok   %s: %zu poses over [%g, %g], key error %.2g, sample error %.2g\n", label, n,
         t_start, t_end, max_key_err, max_sample_err);
  for (i = 0; i < n; i += (n - 1) / 4) {
    const vm_pose *p = &poses[i];
    printf("       t = %8.4f  q = (%+.5f, %+.5f, %+.5f, %+.5f)  x = (%+.4f, %+.4f, %+.4f)\n",
           t[i], p->rotation[0], p->rotation[1], p->rotation[2], p->rotation[3],
           p->translation[0], p->translation[1], p->translation[2]);
  }
  free(poses);
  free(t);
}

/* The struct_size protocol of vm_report: smaller and larger structs than the library's. */
static void test_report_sizes(const vm_motion *m, const vm_report *full) {
  union {
    vm_report r;
    unsigned char bytes[sizeof(vm_report) + 16];
  } u;
  const size_t prefix = offsetof(vm_report, energy_initial);
  size_t i;

  memset(&u, 0xA5, sizeof u);
  u.r.struct_size = (uint32_t)prefix;
  CHECK_OK(vm_motion_report(m, &u.r));
  CHECK(u.r.struct_size == prefix);
  CHECK(u.r.method == full->method && u.r.energy == full->energy &&
        u.r.curve_scheme == full->curve_scheme && u.r.iterations == full->iterations &&
        u.r.converged == full->converged);
  for (i = prefix; i < sizeof u.bytes; ++i) {
    CHECK(u.bytes[i] == 0xA5);
  }

  /* A size between two fields: only the fields that fit completely (here just struct_size). */
  memset(&u, 0xA5, sizeof u);
  u.r.struct_size = 6;
  CHECK_OK(vm_motion_report(m, &u.r));
  CHECK(u.r.struct_size == 4);
  for (i = 4; i < sizeof u.bytes; ++i) {
    CHECK(u.bytes[i] == 0xA5);
  }

  memset(&u, 0xA5, sizeof u);
  u.r.struct_size = (uint32_t)sizeof u;
  CHECK_OK(vm_motion_report(m, &u.r));
  CHECK(u.r.struct_size == sizeof(vm_report));
  CHECK(u.r.energy_final == full->energy_final && u.r.keys_interpolated == full->keys_interpolated);
  for (i = sizeof(vm_report); i < sizeof u.bytes; ++i) {
    CHECK(u.bytes[i] == 0xA5);
  }
  printf("ok   report struct_size protocol: prefix %u, 6 -> 4, oversize %u -> %u\n",
         (unsigned)prefix, (unsigned)sizeof u, (unsigned)sizeof(vm_report));
}

/* Converged means: residual within the tolerance or at the rounding floor. */
static void check_converged(const vm_report *r, double tolerance) {
  CHECK(isfinite(r->residual_floor) && r->residual_floor >= 0.0);
  CHECK(isfinite(r->residual) && r->residual >= 0.0);
  if (r->converged) {
    CHECK(r->residual <= fmax(tolerance, r->residual_floor) * (1.0 + 1e-12));
  }
}

static void check_common_report(const vm_report *r, int32_t method, int32_t energy) {
  CHECK(r->method == method);
  CHECK(r->energy == energy);
  CHECK(r->curve_scheme == VM_SCHEME_CUBIC);
  CHECK(r->certified == 1);
  CHECK(isinf(r->min_clearance) && r->min_clearance > 0);
  CHECK(r->keys_interpolated == 1);
  CHECK(r->seconds >= 0.0 && r->seconds < 60.0);
  CHECK(isfinite(r->energy_initial) && r->energy_initial > 0.0);
  CHECK(isfinite(r->energy_final) && r->energy_final > 0.0);
  /* The affine minimiser is a lower bound of every rigid motion's energy. */
  CHECK(r->energy_affine <= r->energy_final * (1.0 + 1e-9));
}

/* Open motion through the five keys: CMD, then VMD, which must lower the energy. */
static void test_open(const vm_body *body) {
  vm_pose keys[VM_TEST_KEYS];
  vm_config *cmd = make_config(VM_METHOD_CMD, 0, 0);
  vm_config *vmd = make_config(VM_METHOD_VMD, 0, 0);
  vm_motion *m_cmd = NULL, *m_vmd = NULL;
  vm_report r_cmd, r_vmd;
  /* the documented default */
  const size_t expected = VM_DEFAULT_SAMPLES_PER_INTERVAL * (VM_TEST_KEYS - 1) + 1;
  size_t n = 0;

  vm_test_keys(keys);
  /* q and -q are the same key: pass one key with the other sign. */
  keys[3].rotation[0] = -keys[3].rotation[0];
  keys[3].rotation[1] = -keys[3].rotation[1];
  keys[3].rotation[2] = -keys[3].rotation[2];
  keys[3].rotation[3] = -keys[3].rotation[3];

  CHECK_OK(vm_solve(body, NULL, keys, key_times_open, VM_TEST_KEYS, cmd, &m_cmd));
  CHECK(m_cmd != NULL);
  CHECK(strcmp(vm_last_error_message(), "") == 0);
  CHECK_OK(vm_solve(body, NULL, keys, key_times_open, VM_TEST_KEYS, vmd, &m_vmd));
  CHECK(m_vmd != NULL);
  if (m_cmd == NULL || m_vmd == NULL) {
    vm_motion_free(m_cmd);
    vm_motion_free(m_vmd);
    vm_config_free(cmd);
    vm_config_free(vmd);
    return;
  }
  check_motion(m_cmd, keys, key_times_open, VM_TEST_KEYS, 0, expected, "open CMD");
  check_motion(m_vmd, keys, key_times_open, VM_TEST_KEYS, 0, expected, "open VMD");

  get_report(m_cmd, &r_cmd);
  get_report(m_vmd, &r_vmd);
  CHECK_OK(vm_motion_pose_count(m_vmd, &n));
  print_report("CMD:", &r_cmd, n);
  print_report("VMD:", &r_vmd, n);
  check_common_report(&r_cmd, VM_METHOD_CMD, VM_ENERGY_E2);
  check_common_report(&r_vmd, VM_METHOD_VMD, VM_ENERGY_E2);
  CHECK(r_cmd.iterations == 0);
  CHECK(r_cmd.converged == 1);
  CHECK(r_cmd.energy_initial == r_cmd.energy_final);
  /* VMD starts from CMD and must improve on it. */
  CHECK(rel_near(r_vmd.energy_initial, r_cmd.energy_final, 1e-9));
  CHECK(r_vmd.energy_final < r_cmd.energy_final);
  CHECK(r_vmd.iterations >= 1 && r_vmd.iterations <= VM_DEFAULT_MAX_ITERATIONS);
  check_converged(&r_vmd, VM_DEFAULT_TOLERANCE);
  CHECK(r_cmd.residual == 0.0);
  printf("ok   VMD energy %.6g < CMD energy %.6g (affine bound %.6g)\n", r_vmd.energy_final,
         r_cmd.energy_final, r_vmd.energy_affine);
  test_report_sizes(m_vmd, &r_vmd);

  vm_motion_free(m_cmd);
  vm_motion_free(m_vmd);
  vm_config_free(cmd);
  vm_config_free(vmd);
}

/* Cyclic motion: key_count + 1 times, the last when the motion is back at key 0. */
static void test_cyclic(const vm_body *body) {
  vm_pose keys[VM_TEST_KEYS];
  vm_config *cfg = make_config(VM_METHOD_VMD, 1, 0);
  vm_config *cmd = make_config(VM_METHOD_CMD, 1, 0);
  vm_motion *m = NULL, *mc = NULL;
  vm_report r, rc;
  /* default: VM_DEFAULT_SAMPLES_PER_INTERVAL per interval, no closing pose */
  const size_t expected = VM_DEFAULT_SAMPLES_PER_INTERVAL * VM_TEST_KEYS;

  vm_test_keys(keys);
  CHECK_OK(vm_solve(body, NULL, keys, key_times_cyclic, VM_TEST_KEYS, cfg, &m));
  CHECK_OK(vm_solve(body, NULL, keys, key_times_cyclic, VM_TEST_KEYS, cmd, &mc));
  if (m != NULL && mc != NULL) {
    check_motion(m, keys, key_times_cyclic, VM_TEST_KEYS, 1, expected, "cyclic VMD");
    check_motion(mc, keys, key_times_cyclic, VM_TEST_KEYS, 1, expected, "cyclic CMD");
    get_report(m, &r);
    get_report(mc, &rc);
    print_report("cyclic CMD:", &rc, expected);
    print_report("cyclic VMD:", &r, expected);
    check_common_report(&r, VM_METHOD_VMD, VM_ENERGY_E2);
    check_converged(&r, VM_DEFAULT_TOLERANCE);
    CHECK(r.energy_final < rc.energy_final);
  }
  vm_motion_free(m);
  vm_motion_free(mc);
  vm_config_free(cfg);
  vm_config_free(cmd);
}

/* NULL times: chord length in the metric, from 0; an explicit sample count. */
static void test_chord_times(const vm_body *body) {
  vm_pose keys[VM_TEST_KEYS];
  vm_config *cfg = make_config(VM_METHOD_VMD, 0, 41);
  vm_motion *m = NULL;
  vm_test_keys(keys);
  CHECK_OK(vm_solve(body, NULL, keys, NULL, VM_TEST_KEYS, cfg, &m));
  if (m != NULL) {
    check_motion(m, keys, NULL, VM_TEST_KEYS, 0, 41, "chord-length times, 41 poses");
  }
  vm_motion_free(m);
  vm_config_free(cfg);
}

/* An empty scene is the same as no scene. */
static void test_empty_scene(const vm_body *body) {
  vm_pose keys[VM_TEST_KEYS];
  vm_config *cfg = make_config(VM_METHOD_AUTO, 0, 21);
  vm_scene *scene = NULL;
  vm_motion *m = NULL;
  size_t count = 99;
  vm_report r;
  vm_test_keys(keys);
  CHECK_OK(vm_scene_new(&scene));
  CHECK_OK(vm_scene_obstacle_count(scene, &count));
  CHECK(count == 0);
  CHECK_OK(vm_solve(body, scene, keys, key_times_open, VM_TEST_KEYS, cfg, &m));
  if (m != NULL) {
    get_report(m, &r);
    /* Auto without obstacles runs VMD, and the report names it. */
    CHECK(r.method == VM_METHOD_VMD);
    check_motion(m, keys, key_times_open, VM_TEST_KEYS, 0, 21, "empty scene, method auto");
  }
  vm_motion_free(m);
  vm_scene_free(scene);
  vm_config_free(cfg);
}

struct progress_log {
  int calls;
  int bad;
  uint32_t last_iteration;
  uint32_t max_iterations;
  const void *self;
};

static int32_t log_progress(void *user_data, const vm_progress *p) {
  struct progress_log *log = (struct progress_log *)user_data;
  if (log->self != log || p == NULL || p->struct_size < sizeof(vm_progress) ||
      p->max_iterations != log->max_iterations || p->iteration > p->max_iterations ||
      (log->calls > 0 && p->iteration < log->last_iteration) || !isfinite(p->energy) ||
      !(p->residual >= 0.0) || p->reserved != 0) {
    ++log->bad;
  }
  log->last_iteration = p != NULL ? p->iteration : 0;
  ++log->calls;
  return 0;
}

/* The progress callback: called on this thread with user_data passed through. */
static void test_progress(const vm_body *body) {
  vm_pose keys[VM_TEST_KEYS];
  vm_config *cfg = make_config(VM_METHOD_VMD, 0, 41);
  vm_motion *m = NULL;
  vm_report r;
  struct progress_log log;
  vm_test_keys(keys);

  /* The default iteration limit, as the callback sees it. */
  memset(&log, 0, sizeof log);
  log.self = &log;
  log.max_iterations = VM_DEFAULT_MAX_ITERATIONS;
  CHECK_OK(vm_config_set_progress(cfg, log_progress, &log));
  CHECK_OK(vm_solve(body, NULL, keys, key_times_open, VM_TEST_KEYS, cfg, &m));
  CHECK(log.calls >= 1);
  CHECK(log.bad == 0);
  vm_motion_free(m);
  m = NULL;

  memset(&log, 0, sizeof log);
  log.self = &log;
  log.max_iterations = 15;
  CHECK_OK(vm_config_set_iterations(cfg, 15, 1e-14));
  CHECK_OK(vm_config_set_step_rule(cfg, VM_STEP_ARMIJO));
  CHECK_OK(vm_config_set_progress(cfg, log_progress, &log));
  CHECK_OK(vm_solve(body, NULL, keys, key_times_open, VM_TEST_KEYS, cfg, &m));
  CHECK(log.calls >= 1);
  CHECK(log.bad == 0);
  if (m != NULL) {
    get_report(m, &r);
    CHECK(r.iterations <= 15);
    check_converged(&r, 1e-14);
    printf("ok   progress callback: %d calls, last iteration %u, report %u iterations, "
           "converged %d\n",
           log.calls, log.last_iteration, r.iterations, r.converged);
  }
  vm_motion_free(m);
  m = NULL;

  /* Cleared callback: not called any more. */
  log.calls = 0;
  CHECK_OK(vm_config_set_progress(cfg, NULL, NULL));
  CHECK_OK(vm_solve(body, NULL, keys, key_times_open, VM_TEST_KEYS, cfg, &m));
  CHECK(log.calls == 0);
  vm_motion_free(m);
  vm_config_free(cfg);
}

/* The other energies: E1 and splines in tension, named in the report. */
static void test_energies(const vm_body *body) {
  vm_pose keys[VM_TEST_KEYS];
  const int32_t energies[2] = {VM_ENERGY_E1, VM_ENERGY_TENSION};
  int e;
  vm_test_keys(keys);
  for (e = 0; e < 2; ++e) {
    vm_config *cfg = make_config(VM_METHOD_VMD, 0, 41);
    vm_motion *m = NULL;
    vm_report r;
    CHECK_OK(vm_config_set_energy(cfg, energies[e], 2.0));
    CHECK_OK(vm_config_set_iterations(cfg, 50, 1e-9));
    CHECK_OK(vm_solve(body, NULL, keys, key_times_open, VM_TEST_KEYS, cfg, &m));
    if (m != NULL) {
      get_report(m, &r);
      check_common_report(&r, VM_METHOD_VMD, energies[e]);
      check_converged(&r, 1e-9);
      CHECK(r.energy_final <= r.energy_initial);
      check_motion(m, keys, key_times_open, VM_TEST_KEYS, 0, 41,
                   energies[e] == VM_ENERGY_E1 ? "energy E1" : "energy tension w = 2");
    }
    vm_motion_free(m);
    vm_config_free(cfg);
  }
}

int main(void) {
  vm_body *body = make_box_body();
  if (body == NULL) {
    return vm_test_finish("lifecycle");
  }
  test_mass_properties(body);
  test_inward_box();
  test_point_body();
  test_open(body);
  test_cyclic(body);
  test_chord_times(body);
  test_empty_scene(body);
  test_progress(body);
  test_energies(body);
  vm_body_free(body);
  return vm_test_finish("lifecycle");
}
