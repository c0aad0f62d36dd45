/*
 * Shared helpers of the C smoke tests: check macros that count failures, a closed box mesh
 * built in code, and key poses with large rotations. Header-only (static functions) so that
 * every test stays a single translation unit; valid C99 and C++17.
 */
#ifndef VM_TEST_H
#define VM_TEST_H

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "varmotion.h"

static int vm_test_failures = 0;
static int vm_test_checks = 0;

/* Records one check; prints only failures (the callers print a line per case). */
#define CHECK(cond)                                                                 \
  do {                                                                              \
    ++vm_test_checks;                                                               \
    if (!(cond)) {                                                                  \
      ++vm_test_failures;                                                           \
      fprintf(stderr, "%s:%d: check failed: %s\n", __FILE__, __LINE__, #cond);      \
    }                                                                               \
  } while (0)

/* Like CHECK for |a - b| <= tol, printing both values on failure. */
#define CHECK_NEAR(a, b, tol)                                                       \
  do {                                                                              \
    double vm_a_ = (a), vm_b_ = (b), vm_t_ = (tol);                                 \
    ++vm_test_checks;                                                               \
    if (!(fabs(vm_a_ - vm_b_) <= vm_t_)) {                                          \
      ++vm_test_failures;                                                           \
      fprintf(stderr, "%s:%d: %s = %.17g, %s = %.17g, differ by %.3g > %.3g\n",     \
              __FILE__, __LINE__, #a, vm_a_, #b, vm_b_, fabs(vm_a_ - vm_b_), vm_t_); \
    }                                                                               \
  } while (0)

/* Runs a vm_ call that must succeed; on failure prints the status and message. */
#define CHECK_OK(call)                                                              \
  do {                                                                              \
    vm_status vm_s_ = (call);                                                       \
    ++vm_test_checks;                                                               \
    if (vm_s_ != VM_OK) {                                                           \
      ++vm_test_failures;                                                           \
      fprintf(stderr, "%s:%d: %s returned %s: %s\n", __FILE__, __LINE__, #call,     \
              vm_status_name(vm_s_), vm_last_error_message());                      \
    }                                                                               \
  } while (0)

/* Prints the summary line and returns the process exit status. */
static inline int vm_test_finish(const char *name) {
  printf("%s: %d checks, %d failed\n", name, vm_test_checks, vm_test_failures);
  return vm_test_failures == 0 ? 0 : 1;
}

/*
 * An axis-aligned box with half-extents (a, b, c) centred at `center`: 8 vertices (vertex
 * i = x + 2y + 4z for the corner bits x, y, z) and 12 outward-oriented triangles.
 */
#define VM_BOX_VERTICES 8
#define VM_BOX_TRIANGLES 12

static inline void vm_test_box(double a, double b, double c, const double center[3],
                        double vertices[3 * VM_BOX_VERTICES],
                        uint32_t triangles[3 * VM_BOX_TRIANGLES]) {
  static const uint32_t tri[3 * VM_BOX_TRIANGLES] = {
      0, 4, 6, 0, 6, 2, /* -x */
      1, 3, 7, 1, 7, 5, /* +x */
      0, 1, 5, 0, 5, 4, /* -y */
      2, 6, 7, 2, 7, 3, /* +y */
      0, 2, 3, 0, 3, 1, /* -z */
      4, 5, 7, 4, 7, 6, /* +z */
  };
  int i;
  for (i = 0; i < VM_BOX_VERTICES; ++i) {
    vertices[3 * i + 0] = center[0] + ((i & 1) ? a : -a);
    vertices[3 * i + 1] = center[1] + ((i & 2) ? b : -b);
    vertices[3 * i + 2] = center[2] + ((i & 4) ? c : -c);
  }
  memcpy(triangles, tri, sizeof tri);
}

/* Signed volume of a triangle mesh (positive for outward orientation). */
static inline double vm_test_mesh_volume(const double *v, const uint32_t *t, size_t triangle_count) {
  double vol = 0.0;
  size_t k;
  for (k = 0; k < triangle_count; ++k) {
    const double *p = v + 3 * t[3 * k], *q = v + 3 * t[3 * k + 1], *r = v + 3 * t[3 * k + 2];
    vol += p[0] * (q[1] * r[2] - q[2] * r[1]) - p[1] * (q[0] * r[2] - q[2] * r[0]) +
           p[2] * (q[0] * r[1] - q[1] * r[0]);
  }
  return vol / 6.0;
}

/* Unit quaternion (w, x, y, z) of the rotation by `angle` about the axis (x, y, z). */
static inline void vm_test_axis_angle(double x, double y, double z, double angle, double q[4]) {
  double n = sqrt(x * x + y * y + z * z);
  double s = sin(0.5 * angle) / n;
  q[0] = cos(0.5 * angle);
  q[1] = x * s;
  q[2] = y * s;
  q[3] = z * s;
}

#define VM_TEST_PI 3.14159265358979323846

/* Quaternion product a * b (w, x, y, z): the rotation b followed by a. */
static inline void vm_test_quat_mul(const double a[4], const double b[4], double out[4]) {
  double r[4];
  r[0] = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
  r[1] = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
  r[2] = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
  r[3] = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
  memcpy(out, r, sizeof r);
}

/*
 * Five key poses with large rotations: each key is the previous one rotated by 110-130
 * degrees about a different axis (up to 156 degrees from the first key; 142 degrees from
 * the last key back to the first), and translations of a few body sizes. Neighbouring keys
 * stay clear of 180 degrees, where the closest rotation to an affine map becomes ambiguous
 * (the medial axis, where CMD is not defined).
 */
#define VM_TEST_KEYS 5
static inline void vm_test_keys(vm_pose keys[VM_TEST_KEYS]) {
  static const double step[VM_TEST_KEYS - 1][4] = {
      /* axis x, y, z and angle in degrees of the rotation from key k to key k + 1 */
      {1.0, 0.0, 0.0, 120.0},
      {0.0, 1.0, 0.0, 130.0},
      {0.0, 0.0, 1.0, 110.0},
      {1.0, 1.0, 1.0, 120.0},
  };
  static const double trans[VM_TEST_KEYS][3] = {
      {0.0, 0.0, 0.0}, {3.0, 1.0, 0.0}, {5.0, -1.0, 2.0}, {8.0, 0.5, 1.0}, {10.0, 2.0, -1.0},
  };
  int k;
  keys[0].rotation[0] = 1.0;
  keys[0].rotation[1] = keys[0].rotation[2] = keys[0].rotation[3] = 0.0;
  for (k = 0; k < VM_TEST_KEYS; ++k) {
    if (k > 0) {
      double r[4];
      vm_test_axis_angle(step[k - 1][0], step[k - 1][1], step[k - 1][2],
                         step[k - 1][3] * VM_TEST_PI / 180.0, r);
      vm_test_quat_mul(r, keys[k - 1].rotation, keys[k].rotation);
    }
    memcpy(keys[k].translation, trans[k], sizeof trans[k]);
  }
}

/* |q1 · q2| for comparing rotations up to the sign of the quaternion. */
static inline double vm_test_quat_absdot(const double a[4], const double b[4]) {
  return fabs(a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]);
}

/* Largest component difference of two quaternions, taking q and -q as equal. */
static inline double vm_test_quat_dist(const double a[4], const double b[4]) {
  double dp = 0.0, dm = 0.0;
  int j;
  for (j = 0; j < 4; ++j) {
    dp = fmax(dp, fabs(a[j] - b[j]));
    dm = fmax(dm, fabs(a[j] + b[j]));
  }
  return fmin(dp, dm);
}

static inline double vm_test_vec3_dist(const double a[3], const double b[3]) {
  return fmax(fabs(a[0] - b[0]), fmax(fabs(a[1] - b[1]), fabs(a[2] - b[2])));
}

#endif /* VM_TEST_H */
