/*
 * Obstacle avoidance through the C ABI on a row of pillars: vm_solve with the enclosing-ball
 * and the automatic method (status, report, the clearance measured independently with
 * vm_scene_distance at every output pose and at 9 vm_motion_sample points between
 * consecutive poses, the keys, the progress callback's blend radius), vm_plan_path and its
 * accessors (buffers too small, a short vm_plan_report, the points and 9 vm_path_sample
 * points between consecutive ones checked with a point-box distance computed here), and
 * the error statuses.
 */
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "vm_test.h"

#define PILLARS 4
#define KEYS 4
#define SAMPLES 151 /* the default for 4 keys: 50 per interval + 1 */
#define CLEARANCE 0.05

static const double pillar_half[3] = {0.2, 0.2, 1.5};

static void pillar_center(int k, double c[3]) {
  c[0] = -1.5 + (double)k;
  c[1] = 0.1 * (double)(k % 2);
  c[2] = 0.0;
}

static vm_scene *pillar_scene(void) {
  vm_scene *scene = NULL;
  int k;
  CHECK_OK(vm_scene_new(&scene));
  for (k = 0; k < PILLARS; ++k) {
    double v[3 * VM_BOX_VERTICES], c[3];
    uint32_t t[3 * VM_BOX_TRIANGLES];
    uint32_t id = 99;
    pillar_center(k, c);
    vm_test_box(pillar_half[0], pillar_half[1], pillar_half[2], c, v, t);
    CHECK_OK(vm_scene_add_obstacle(scene, v, VM_BOX_VERTICES, t, VM_BOX_TRIANGLES, &id));
    CHECK(id == (uint32_t)k);
  }
  return scene;
}

/* Signed distance from a point to the pillars (negative inside), computed here. */
static double pillar_distance(const double p[3]) {
  double best = INFINITY;
  int k, j;
  for (k = 0; k < PILLARS; ++k) {
    double c[3], outside = 0.0, inside = -INFINITY;
    pillar_center(k, c);
    for (j = 0; j < 3; ++j) {
      double q = fabs(p[j] - c[j]) - pillar_half[j];
      if (q > 0.0) outside += q * q;
      inside = fmax(inside, q);
    }
    best = fmin(best, sqrt(outside) + fmin(inside, 0.0));
  }
  return best;
}

/* Keys on alternating sides of the pillars: the unconstrained motion runs through them. */
static void pillar_keys(vm_pose keys[KEYS]) {
  static const double axis_angle[KEYS][4] = {
      {0.0, 0.0, 1.0, 0.0}, {0.3, 1.0, 0.2, 1.2}, {1.0, 0.0, 0.0, 2.0}, {0.0, 0.0, 1.0, -0.5}};
  static const double trans[KEYS][3] = {
      {-3.0, -1.2, 0.0}, {-0.5, 1.4, 0.3}, {1.0, -1.3, -0.2}, {3.0, 1.0, 0.0}};
  int k;
  for (k = 0; k < KEYS; ++k) {
    vm_test_axis_angle(axis_angle[k][0], axis_angle[k][1], axis_angle[k][2], axis_angle[k][3],
                       keys[k].rotation);
    memcpy(keys[k].translation, trans[k], sizeof trans[k]);
  }
}

typedef struct progress_log {
  int calls;
  int bad_size;
  int grew;          /* a positive blend radius larger than the previous positive one */
  double first;      /* first positive blend radius */
  double last_positive;
  double last;       /* blend radius of the last call */
} progress_log;

static int32_t log_progress(void *user_data, const vm_progress *p) {
  progress_log *log = (progress_log *)user_data;
  if (p->struct_size < sizeof(vm_progress)) {
    ++log->bad_size;
    return 0;
  }
  ++log->calls;
  if (p->blend_radius > 0.0) {
    if (log->last_positive > 0.0 && p->blend_radius > log->last_positive) ++log->grew;
    if (log->first == 0.0) log->first = p->blend_radius;
    log->last_positive = p->blend_radius;
  }
  log->last = p->blend_radius;
  return 0;
}

/* Smallest vm_scene_distance over the output poses and 9 samples between consecutive ones. */
static double measured_clearance(const vm_scene *scene, const vm_body *body,
                                 const vm_motion *motion) {
  vm_pose poses[SAMPLES];
  double times[SAMPLES], best = INFINITY, d = 0.0;
  size_t i;
  int k;
  CHECK_OK(vm_motion_poses(motion, poses, SAMPLES));
  CHECK_OK(vm_motion_times(motion, times, SAMPLES));
  for (i = 0; i < SAMPLES; ++i) {
    CHECK_OK(vm_scene_distance(scene, body, &poses[i], &d));
    best = fmin(best, d);
  }
  for (i = 0; i + 1 < SAMPLES; ++i) {
    for (k = 1; k < VM_CLEARANCE_SUBSTEPS; ++k) {
      vm_pose p;
      double u = times[i] + (times[i + 1] - times[i]) * (double)k / VM_CLEARANCE_SUBSTEPS;
      CHECK_OK(vm_motion_sample(motion, u, &p));
      CHECK_OK(vm_scene_distance(scene, body, &p, &d));
      best = fmin(best, d);
    }
  }
  return best;
}

static vm_report report_of(const vm_motion *motion) {
  vm_report r;
  memset(&r, 0, sizeof r);
  r.struct_size = sizeof r;
  CHECK_OK(vm_motion_report(motion, &r));
  CHECK(r.struct_size == sizeof r);
  return r;
}

static void check_solves(const vm_body *body, const vm_scene *scene) {
  vm_pose keys[KEYS], poses[SAMPLES], auto_poses[SAMPLES];
  vm_config *config = NULL;
  vm_motion *ball = NULL, *automatic = NULL, *free_motion = NULL;
  vm_mass_properties props;
  progress_log log;
  vm_report r, ra, rf;
  size_t count = 0, key_index[KEYS];
  double measured;
  int k;

  pillar_keys(keys);
  memset(&props, 0, sizeof props);
  props.struct_size = sizeof props;
  CHECK_OK(vm_body_mass_properties(body, &props));
  memset(&log, 0, sizeof log);

  CHECK_OK(vm_config_new(&config));
  CHECK_OK(vm_config_set_clearance(config, CLEARANCE));
  CHECK_OK(vm_config_set_method(config, VM_METHOD_ENCLOSING_BALL));
  CHECK_OK(vm_config_set_progress(config, log_progress, &log));
  CHECK_OK(vm_solve(body, scene, keys, NULL, KEYS, config, &ball));
  CHECK(ball != NULL);
  if (ball == NULL) {
    vm_config_free(config);
    return;
  }
  CHECK_OK(vm_motion_pose_count(ball, &count));
  CHECK(count == SAMPLES);
  r = report_of(ball);
  CHECK(r.method == VM_METHOD_ENCLOSING_BALL);
  CHECK(r.certified == 1);
  /* The certified bound is the ball's, computed as (barycenter bound - radius): it may fall
   * below the clearance by rounding. */
  CHECK(r.certified_clearance >= CLEARANCE - 1e-12);
  CHECK(r.min_clearance >= CLEARANCE);
  CHECK(r.certified_clearance <= r.min_clearance);
  CHECK(r.energy_unconstrained <= r.energy_final);
  CHECK(r.energy_affine <= r.energy_unconstrained);
  CHECK(r.blend_radius > 0.0);
  CHECK_NEAR(r.enclosing_radius, props.bounding_radius, 1e-12);
  CHECK(r.geodesic_intervals >= 1);
  CHECK(r.start == VM_START_GEODESIC && r.planner_samples == 0);
  CHECK(r.distance_seconds > 0.0 && r.distance_seconds <= r.seconds);
  CHECK(r.keys_interpolated == 1);
  CHECK(r.reserved == 0 && r.reserved2 == 0);

  /* Independently: the clearance at every pose and between the poses. */
  measured = measured_clearance(scene, body, ball);
  CHECK(measured >= CLEARANCE - 1e-9);
  CHECK_NEAR(measured, r.min_clearance, 1e-9);

  /* The keys, reproduced. */
  CHECK_OK(vm_motion_key_indices(ball, key_index, KEYS));
  CHECK_OK(vm_motion_poses(ball, poses, SAMPLES));
  for (k = 0; k < KEYS; ++k) {
    CHECK(vm_test_vec3_dist(poses[key_index[k]].translation, keys[k].translation) <= 1e-12);
    CHECK(vm_test_quat_dist(poses[key_index[k]].rotation, keys[k].rotation) <= 1e-12);
  }

  /* Progress: the blend radius shrinks over the path's rounds, then 0 for the rotations. */
  CHECK(log.bad_size == 0);
  CHECK(log.calls > 0);
  CHECK(log.grew == 0);
  CHECK(log.first > 1e4 * log.last_positive);
  CHECK_NEAR(log.last_positive, r.blend_radius, 1e-12 * log.first);
  CHECK(log.last == 0.0);

  /* The unconstrained VMD motion runs into the pillars and has the reported energy. */
  CHECK_OK(vm_config_set_progress(config, NULL, NULL));
  CHECK_OK(vm_config_set_method(config, VM_METHOD_VMD));
  CHECK_OK(vm_solve(body, NULL, keys, NULL, KEYS, config, &free_motion));
  if (free_motion != NULL) {
    rf = report_of(free_motion);
    CHECK_NEAR(r.energy_unconstrained, rf.energy_final, 1e-9 * rf.energy_final);
    CHECK(measured_clearance(scene, body, free_motion) < 0.0);
    vm_motion_free(free_motion);
  }

  /* Auto: the unconstrained motion collides, so it runs the enclosing ball and refines its
     motion by the full-shape method: certified, clear, and lower in energy. */
  CHECK_OK(vm_config_set_method(config, VM_METHOD_AUTO));
  CHECK_OK(vm_solve(body, scene, keys, NULL, KEYS, config, &automatic));
  if (automatic != NULL) {
    ra = report_of(automatic);
    CHECK(ra.method == VM_METHOD_FULL_SHAPE);
    CHECK(ra.certified == 1);
    CHECK(ra.certified_clearance >= CLEARANCE - 1e-12);
    CHECK(ra.energy_unconstrained <= ra.energy_final);
    CHECK(ra.energy_final < r.energy_final);
    CHECK(ra.blend_radius > 0.0);
    CHECK(ra.enclosing_radius == r.enclosing_radius);
    CHECK_OK(vm_motion_poses(automatic, auto_poses, SAMPLES));
    CHECK(memcmp(poses, auto_poses, sizeof poses) != 0);
    measured = measured_clearance(scene, body, automatic);
    CHECK(measured >= CLEARANCE - 1e-9);
    vm_motion_free(automatic);
  }

  /* A report struct that ends before the obstacle fields: they are left alone. */
  memset(&r, 0, sizeof r);
  r.struct_size = (uint32_t)offsetof(vm_report, energy_unconstrained);
  r.energy_unconstrained = 1234.5;
  r.enclosing_radius = 1234.5;
  CHECK_OK(vm_motion_report(ball, &r));
  CHECK(r.struct_size == offsetof(vm_report, energy_unconstrained));
  CHECK(r.method == VM_METHOD_ENCLOSING_BALL);
  CHECK(r.energy_unconstrained == 1234.5 && r.enclosing_radius == 1234.5);

  vm_motion_free(ball);
  vm_config_free(config);
  printf("solves: enclosing ball and auto among %d pillars\n", PILLARS);
}

static void check_path(const vm_scene *scene) {
  static const double points[3 * 3] = {-3.0, -0.1, 0.0, 0.0, 0.0, 0.2, 3.0, 0.1, 0.0};
  static const double times[3] = {0.0, 2.0, 5.0};
  double xyz[3 * 101 + 1], t[101 + 1], best = INFINITY;
  vm_config *config = NULL;
  vm_path *path = NULL, *straight = NULL;
  vm_plan_report r, rs;
  vm_point_distance pd;
  size_t n = 0, i;
  int k, keys_found = 0;

  CHECK_OK(vm_config_new(&config));
  CHECK_OK(vm_config_set_clearance(config, 0.08));
  CHECK_OK(vm_plan_path(scene, points, 3, times, config, &path));
  CHECK(path != NULL);
  if (path == NULL) {
    vm_config_free(config);
    return;
  }
  CHECK_OK(vm_path_point_count(path, &n));
  CHECK(n == 101);
  if (n != 101) {
    vm_path_free(path);
    vm_config_free(config);
    return;
  }
  /* Buffers one short: nothing written. */
  xyz[0] = 77.0;
  t[0] = 77.0;
  CHECK(vm_path_points(path, xyz, 3 * n - 1) == VM_ERR_BUFFER_TOO_SMALL);
  CHECK(xyz[0] == 77.0);
  CHECK(vm_path_times(path, t, n - 1) == VM_ERR_BUFFER_TOO_SMALL);
  CHECK(t[0] == 77.0);
  xyz[3 * n] = 77.0;
  t[n] = 77.0;
  CHECK_OK(vm_path_points(path, xyz, 3 * n + 1));
  CHECK_OK(vm_path_times(path, t, n + 1));
  CHECK(xyz[3 * n] == 77.0 && t[n] == 77.0); /* only n points written */

  /* Times increase; the keys are reproduced exactly at their times. */
  for (i = 0; i < n; ++i) {
    if (i > 0) CHECK(t[i] > t[i - 1]);
    for (k = 0; k < 3; ++k) {
      if (t[i] == times[k]) {
        CHECK(memcmp(&xyz[3 * i], &points[3 * k], 3 * sizeof(double)) == 0);
        ++keys_found;
      }
    }
    best = fmin(best, pillar_distance(&xyz[3 * i]));
    memset(&pd, 0, sizeof pd);
    pd.struct_size = sizeof pd;
    CHECK_OK(vm_scene_point_distance(scene, &xyz[3 * i], INFINITY, &pd));
    CHECK_NEAR(pd.signed_distance, pillar_distance(&xyz[3 * i]), 1e-12);
  }
  CHECK(keys_found == 3);
  CHECK(best >= 0.08 - 1e-12);

  memset(&r, 0, sizeof r);
  r.struct_size = sizeof r;
  CHECK_OK(vm_path_report(path, &r));
  CHECK(r.struct_size == sizeof r);
  CHECK(r.energy == VM_ENERGY_E2);
  CHECK(r.certified == 1);
  CHECK(r.certified_clearance >= 0.08 - 1e-12);
  CHECK(r.certified_clearance <= best + 1e-12);
  CHECK_NEAR(r.min_distance, best, 1e-12);
  CHECK(r.geodesic_intervals >= 1 && r.rounds >= 1 && r.iterations >= 1);
  CHECK(r.energy_unconstrained <= r.energy_final);
  CHECK(r.blend_radius > 0.0);
  CHECK(r.distance_seconds <= r.seconds);
  CHECK(r.reserved == 0);

  /* The certified spline through the points: it hits every point at its time and keeps
   * the clearance between them (9 samples per interval, distance computed here); open
   * paths reject times outside their range. */
  {
    double p[3], t_start = 0.0, t_end = 0.0, between = INFINITY;
    CHECK_OK(vm_path_time_range(path, &t_start, &t_end));
    for (i = 0; i < n; ++i) {
      CHECK_OK(vm_path_sample(path, t[i], p));
      CHECK(memcmp(p, &xyz[3 * i], 3 * sizeof(double)) == 0);
      if (i + 1 < n) {
        int s;
        for (s = 1; s < 10; ++s) {
          CHECK_OK(vm_path_sample(path, t[i] + (t[i + 1] - t[i]) * s / 10.0, p));
          between = fmin(between, pillar_distance(p));
        }
      }
    }
    CHECK(between >= 0.08 - 1e-9);
    CHECK(between >= r.certified_clearance - 1e-9);
    CHECK(vm_path_sample(path, t_end + 1e-9, p) == VM_ERR_INVALID_ARGUMENT);
    CHECK(vm_path_sample(path, t_start - 1e-9, p) == VM_ERR_INVALID_ARGUMENT);
    CHECK(vm_path_sample(path, NAN, p) == VM_ERR_INVALID_ARGUMENT);
    CHECK(vm_path_sample(NULL, t_start, p) == VM_ERR_NULL);
    CHECK(vm_path_sample(path, t_start, NULL) == VM_ERR_NULL);
  }

  /* The unconstrained spline (no scene) runs through a pillar and has energy_unconstrained. */
  CHECK_OK(vm_plan_path(NULL, points, 3, times, config, &straight));
  if (straight != NULL) {
    double s[3 * 101];
    double worst = INFINITY;
    memset(&rs, 0, sizeof rs);
    rs.struct_size = sizeof rs;
    CHECK_OK(vm_path_report(straight, &rs));
    CHECK(rs.iterations == 0 && rs.geodesic_intervals == 0);
    CHECK(rs.min_distance == INFINITY && rs.certified_clearance == INFINITY);
    CHECK_NEAR(rs.energy_final, r.energy_unconstrained, 1e-9 * rs.energy_final);
    CHECK_OK(vm_path_points(straight, s, 3 * 101));
    for (i = 0; i < 101; ++i) worst = fmin(worst, pillar_distance(&s[3 * i]));
    CHECK(worst < 0.0);
    vm_path_free(straight);
  }

  /* A short report: the first fields only, the rest untouched. */
  memset(&r, 0, sizeof r);
  r.struct_size = (uint32_t)offsetof(vm_plan_report, min_distance);
  r.min_distance = 1234.5;
  r.distance_seconds = 1234.5;
  CHECK_OK(vm_path_report(path, &r));
  CHECK(r.struct_size == offsetof(vm_plan_report, min_distance));
  CHECK(r.certified == 1 && r.energy_final > 0.0);
  CHECK(r.min_distance == 1234.5 && r.distance_seconds == 1234.5);
  r.struct_size = 3;
  CHECK(vm_path_report(path, &r) == VM_ERR_INVALID_ARGUMENT);

  /* NULL arguments. */
  CHECK(vm_path_point_count(NULL, &n) == VM_ERR_NULL);
  CHECK(vm_path_point_count(path, NULL) == VM_ERR_NULL);
  CHECK(vm_path_points(NULL, xyz, 3 * n) == VM_ERR_NULL);
  CHECK(vm_path_times(NULL, t, n) == VM_ERR_NULL);
  CHECK(vm_path_report(path, NULL) == VM_ERR_NULL);
  CHECK(vm_plan_path(scene, points, 3, times, config, NULL) == VM_ERR_NULL);
  CHECK(vm_plan_path(scene, NULL, 3, times, config, &straight) == VM_ERR_NULL);
  CHECK(straight == NULL);
  CHECK(vm_plan_path(scene, points, 3, times, NULL, &straight) == VM_ERR_NULL);
  vm_path_free(NULL);

  vm_path_free(path);
  vm_config_free(config);
  printf("path: %zu points around the pillars, distance >= %.4f\n", n, best);
}

static void check_errors(const vm_body *body, const vm_scene *scene) {
  vm_pose keys[KEYS];
  vm_config *config = NULL;
  vm_motion *motion = NULL;
  vm_path *path = NULL;
  double inside[3 * 3] = {-3.0, -0.1, 0.0, -1.5, 0.0, 0.0, 3.0, 0.1, 0.0};
  double two[3 * 2] = {-3.0, -0.1, 0.0, 3.0, 0.1, 0.0};
  int32_t methods[3] = {VM_METHOD_AUTO, VM_METHOD_ENCLOSING_BALL, VM_METHOD_VMD};
  int m;

  CHECK_OK(vm_config_new(&config));
  CHECK_OK(vm_config_set_clearance(config, CLEARANCE));

  /* A key inside pillar 0: a key collision for every method. */
  pillar_keys(keys);
  keys[1].translation[0] = -1.5;
  keys[1].translation[1] = 0.0;
  keys[1].translation[2] = 0.0;
  for (m = 0; m < 3; ++m) {
    CHECK_OK(vm_config_set_method(config, methods[m]));
    motion = (vm_motion *)config; /* must be reset to NULL */
    CHECK(vm_solve(body, scene, keys, NULL, KEYS, config, &motion) == VM_ERR_KEY_COLLISION);
    CHECK(motion == NULL);
    CHECK(strstr(vm_last_error_message(), "key 1") != NULL);
  }

  /* Explicit VMD and CMD do not avoid obstacles: infeasible, with no motion. */
  pillar_keys(keys);
  CHECK_OK(vm_config_set_method(config, VM_METHOD_VMD));
  CHECK(vm_solve(body, scene, keys, NULL, KEYS, config, &motion) == VM_ERR_INFEASIBLE);
  CHECK(motion == NULL);
  CHECK(strstr(vm_last_error_message(), "obstacle") != NULL);
  CHECK_OK(vm_config_set_method(config, VM_METHOD_CMD));
  CHECK(vm_solve(body, scene, keys, NULL, KEYS, config, &motion) == VM_ERR_INFEASIBLE);
  CHECK(motion == NULL);

  /* The full-shape method is accepted (it is solved in tests/ball.rs: seconds natively, too
     slow for the valgrind twin); an unknown method leaves the configuration unchanged. */
  CHECK_OK(vm_config_set_method(config, VM_METHOD_FULL_SHAPE));
  CHECK_OK(vm_config_set_method(config, VM_METHOD_CMD));
  CHECK(vm_config_set_method(config, 99) == VM_ERR_INVALID_ARGUMENT);
  CHECK(vm_solve(body, scene, keys, NULL, KEYS, config, &motion) == VM_ERR_INFEASIBLE);

  /* Point paths: a point inside a pillar, too few points, the smoothing energy. */
  CHECK(vm_plan_path(scene, inside, 3, NULL, config, &path) == VM_ERR_KEY_COLLISION);
  CHECK(path == NULL);
  CHECK(strstr(vm_last_error_message(), "point 1") != NULL);
  CHECK(vm_plan_path(scene, two, 1, NULL, config, &path) == VM_ERR_INVALID_ARGUMENT);
  CHECK(vm_plan_path(scene, two, 0, NULL, config, &path) == VM_ERR_INVALID_ARGUMENT);
  CHECK_OK(vm_config_set_energy(config, VM_ENERGY_SMOOTHING, 1.0));
  CHECK(vm_plan_path(scene, two, 2, NULL, config, &path) == VM_ERR_INVALID_ARGUMENT);
  CHECK(path == NULL);

  vm_config_free(config);
  printf("errors: key collision, infeasible, unsupported, invalid argument\n");
}

int main(void) {
  double v[3 * VM_BOX_VERTICES];
  uint32_t t[3 * VM_BOX_TRIANGLES];
  const double origin[3] = {0.0, 0.0, 0.0};
  vm_body *body = NULL;
  vm_scene *scene = pillar_scene();

  vm_test_box(0.35, 0.15, 0.1, origin, v, t);
  CHECK_OK(vm_body_from_mesh(v, VM_BOX_VERTICES, t, VM_BOX_TRIANGLES, &body));
  check_solves(body, scene);
  check_path(scene);
  check_errors(body, scene);
  vm_body_free(body);
  vm_scene_free(scene);
  return vm_test_finish("obstacles");
}
