/*
 * Curves on surfaces through the C ABI: an E1 curve on a sphere is the great-circle arc at
 * constant speed; an E2 curve on a box mesh stays on the box; an implicit torus given by a
 * callback (with user_data) gives points with |F| <= 1e-10; a failing callback, points off
 * the surface, NaN, too few points and an open mesh are clear errors; smoothing keeps the
 * fixed points.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "vm_test.h"

typedef struct {
  double big, small;
  long calls;
  long fail_after; /* < 0: never fail */
} torus_data;

static double torus_f(const torus_data *d, const double *p, double *g) {
  double s = p[0] * p[0] + p[1] * p[1] + p[2] * p[2] + d->big * d->big - d->small * d->small;
  if (g != NULL) {
    g[0] = 4.0 * s * p[0] - 8.0 * d->big * d->big * p[0];
    g[1] = 4.0 * s * p[1] - 8.0 * d->big * d->big * p[1];
    g[2] = 4.0 * s * p[2];
  }
  return s * s - 4.0 * d->big * d->big * (p[0] * p[0] + p[1] * p[1]);
}

static int32_t torus_cb(void *user_data, const double *point, double *out_value,
                        double *out_gradient) {
  torus_data *d = (torus_data *)user_data;
  d->calls += 1;
  if (d->fail_after >= 0 && d->calls > d->fail_after) {
    return 3;
  }
  *out_value = torus_f(d, point, out_gradient);
  return 0;
}

static void torus_point(const torus_data *d, double theta, double phi, double *p) {
  double w = d->big + d->small * cos(phi);
  p[0] = w * cos(theta);
  p[1] = w * sin(theta);
  p[2] = d->small * sin(phi);
}

static vm_curve *curve_of(const vm_surface *s, const double *pts, size_t n, int32_t energy,
                          size_t samples) {
  vm_config *cfg = NULL;
  vm_curve *curve = NULL;
  CHECK_OK(vm_config_new(&cfg));
  CHECK_OK(vm_config_set_energy(cfg, energy, 0.0));
  CHECK_OK(vm_config_set_sample_count(cfg, samples));
  CHECK_OK(vm_config_set_iterations(cfg, 2000, 1e-10));
  CHECK_OK(vm_surface_curve(s, pts, n, NULL, VM_INITIAL_AUTO, cfg, &curve));
  vm_config_free(cfg);
  return curve;
}

static void sphere_great_circle(void) {
  const double c[3] = {0.5, -0.25, 1.0};
  const double r = 2.0;
  const double a[3] = {c[0] + r, c[1], c[2]};
  const double b[3] = {c[0], c[1] + r * cos(1.2), c[2] + r * sin(1.2)};
  double pts[6];
  double out[3 * 200];
  double params[200];
  vm_surface *s = NULL;
  vm_curve *curve = NULL;
  vm_surface_report rep;
  size_t n = 0, i, k;
  double worst = 0.0;
  memcpy(pts, a, sizeof a);
  memcpy(pts + 3, b, sizeof b);
  CHECK_OK(vm_surface_new_sphere(c, r, &s));
  curve = curve_of(s, pts, 2, VM_ENERGY_E1, 200);
  CHECK(curve != NULL);
  if (curve == NULL) {
    vm_surface_free(s);
    return;
  }
  CHECK_OK(vm_curve_point_count(curve, &n));
  CHECK(n == 200);
  CHECK(vm_curve_points(curve, out, 3 * n - 1) == VM_ERR_BUFFER_TOO_SMALL);
  CHECK_OK(vm_curve_points(curve, out, 3 * n));
  CHECK_OK(vm_curve_params(curve, params, n));
  CHECK(params[0] == 0.0);
  memset(&rep, 0, sizeof rep);
  rep.struct_size = sizeof rep;
  CHECK_OK(vm_curve_report(curve, &rep));
  CHECK(rep.struct_size == sizeof rep);
  CHECK(rep.converged == 1);
  CHECK(rep.energy == VM_ENERGY_E1);
  CHECK(rep.initial_curve == VM_INITIAL_PROJECTED);
  CHECK(rep.energy_final <= rep.energy_initial);
  /* a = c + r e_x and b = c + r (0, cos 1.2, sin 1.2) are pi/2 apart: node i of the
     great-circle arc at constant speed is at angle (pi/2) i / (n-1) in their plane. */
  for (i = 0; i < n; ++i) {
    double t = (VM_TEST_PI / 2.0) * (double)i / (double)(n - 1);
    double q[3];
    double d = 0.0;
    q[0] = c[0] + r * cos(t);
    q[1] = c[1] + r * sin(t) * cos(1.2);
    q[2] = c[2] + r * sin(t) * sin(1.2);
    for (k = 0; k < 3; ++k) {
      d += (out[3 * i + k] - q[k]) * (out[3 * i + k] - q[k]);
    }
    if (sqrt(d) > worst) {
      worst = sqrt(d);
    }
  }
  CHECK(worst <= 1e-4 * r);
  vm_curve_free(curve);
  vm_surface_free(s);
}

static void box_mesh_curve(void) {
  double v[3 * VM_BOX_VERTICES];
  uint32_t t[3 * VM_BOX_TRIANGLES];
  const double center[3] = {0.0, 0.0, 0.0};
  /* On the +x face and on the +y face of the box with half-extents (1, 2, 3). */
  const double pts[9] = {1.0, -1.0, 0.5, 0.2, 2.0, 2.0, -0.5, 1.0, 3.0};
  double out[3 * 121];
  vm_surface *s = NULL;
  vm_curve *curve = NULL;
  size_t n = 0, i, keys = 0, idx[3];
  vm_test_box(1.0, 2.0, 3.0, center, v, t);
  CHECK_OK(vm_surface_new_mesh(v, VM_BOX_VERTICES, t, VM_BOX_TRIANGLES, &s));
  curve = curve_of(s, pts, 3, VM_ENERGY_E2, 121);
  CHECK(curve != NULL);
  if (curve == NULL) {
    vm_surface_free(s);
    return;
  }
  CHECK_OK(vm_curve_point_count(curve, &n));
  CHECK(n == 121);
  CHECK_OK(vm_curve_points(curve, out, 3 * n));
  CHECK_OK(vm_curve_key_count(curve, &keys));
  CHECK(keys == 3);
  CHECK_OK(vm_curve_key_indices(curve, idx, 3));
  CHECK(idx[0] == 0 && idx[2] == n - 1);
  for (i = 0; i < n; ++i) {
    /* On the box surface: the largest of |x|/1, |y|/2, |z|/3 is 1 and none exceeds it. */
    double m = fabs(out[3 * i]);
    if (fabs(out[3 * i + 1]) / 2.0 > m) m = fabs(out[3 * i + 1]) / 2.0;
    if (fabs(out[3 * i + 2]) / 3.0 > m) m = fabs(out[3 * i + 2]) / 3.0;
    CHECK_NEAR(m, 1.0, 1e-9);
  }
  CHECK_NEAR(out[3 * idx[1] + 0], 0.2, 1e-12);
  CHECK_NEAR(out[3 * idx[1] + 2], 2.0, 1e-12);
  vm_curve_free(curve);
  vm_surface_free(s);
  /* An open mesh (one triangle removed) is invalid. */
  s = (vm_surface *)&s; /* must be reset to NULL on failure */
  CHECK(vm_surface_new_mesh(v, VM_BOX_VERTICES, t + 3, VM_BOX_TRIANGLES - 1, &s) ==
        VM_ERR_INVALID_MESH);
  CHECK(s == NULL);
}

static void implicit_torus(void) {
  torus_data d = {2.0, 0.6, 0, -1};
  double pts[12];
  double out[3 * 151];
  vm_surface *s = NULL;
  vm_curve *curve = NULL;
  vm_config *cfg = NULL;
  size_t n = 0, i;
  double worst = 0.0;
  torus_point(&d, 0.0, 0.3, pts);
  torus_point(&d, 0.8, 1.7, pts + 3);
  torus_point(&d, 1.6, 3.0, pts + 6);
  torus_point(&d, 2.4, 4.4, pts + 9);
  CHECK(vm_surface_new_implicit(NULL, &d, 2.6, &s) == VM_ERR_NULL);
  CHECK(vm_surface_new_implicit(torus_cb, &d, -1.0, &s) == VM_ERR_INVALID_ARGUMENT);
  CHECK_OK(vm_surface_new_implicit(torus_cb, &d, 2.6, &s));
  curve = curve_of(s, pts, 4, VM_ENERGY_E2, 151);
  CHECK(curve != NULL);
  CHECK(d.calls > 0);
  if (curve != NULL) {
    CHECK_OK(vm_curve_point_count(curve, &n));
    CHECK_OK(vm_curve_points(curve, out, 3 * n));
    for (i = 0; i < n; ++i) {
      double f = fabs(torus_f(&d, out + 3 * i, NULL));
      if (f > worst) worst = f;
    }
    CHECK(worst <= 1e-10);
    vm_curve_free(curve);
  }
  /* A geodesic start is not available on implicit surfaces. */
  CHECK_OK(vm_config_new(&cfg));
  curve = (vm_curve *)&curve;
  CHECK(vm_surface_curve(s, pts, 4, NULL, VM_INITIAL_GEODESIC, cfg, &curve) ==
        VM_ERR_UNSUPPORTED);
  CHECK(curve == NULL);
  /* A callback failing inside the optimiser aborts with VM_ERR_CANCELLED. */
  d.calls = 0;
  d.fail_after = 500;
  CHECK(vm_surface_curve(s, pts, 4, NULL, VM_INITIAL_AUTO, cfg, &curve) == VM_ERR_CANCELLED);
  CHECK(strstr(vm_last_error_message(), "returned 3") != NULL);
  CHECK(curve == NULL);
  vm_config_free(cfg);
  vm_surface_free(s);
}

static void errors_and_smoothing(void) {
  const double c[3] = {0.0, 0.0, 0.0};
  double pts[3 * 40];
  uint8_t mask[40];
  double out[3 * 40];
  vm_surface *s = NULL;
  vm_config *cfg = NULL;
  vm_curve *curve = NULL;
  vm_surface_report rep;
  size_t i;
  double proj[3];
  const double off[6] = {1.0, 0.0, 0.0, 0.0, 1.001, 0.0};
  const double nan_pts[6] = {1.0, 0.0, 0.0, NAN, 0.0, 0.0};
  CHECK_OK(vm_surface_new_sphere(c, 1.0, &s));
  CHECK_OK(vm_config_new(&cfg));
  CHECK(vm_surface_curve(s, off, 2, NULL, VM_INITIAL_AUTO, cfg, &curve) ==
        VM_ERR_INVALID_ARGUMENT);
  CHECK(strstr(vm_last_error_message(), "from the surface") != NULL);
  CHECK(vm_surface_curve(s, nan_pts, 2, NULL, VM_INITIAL_AUTO, cfg, &curve) ==
        VM_ERR_INVALID_ARGUMENT);
  CHECK(vm_surface_curve(s, off, 1, NULL, VM_INITIAL_AUTO, cfg, &curve) ==
        VM_ERR_INVALID_ARGUMENT);
  CHECK(vm_surface_curve(s, off, 2, NULL, 7, cfg, &curve) == VM_ERR_INVALID_ARGUMENT);
  CHECK(vm_surface_curve(NULL, off, 2, NULL, VM_INITIAL_AUTO, cfg, &curve) == VM_ERR_NULL);
  CHECK_OK(vm_config_set_energy(cfg, VM_ENERGY_SMOOTHING, 1.0));
  CHECK(vm_surface_curve(s, off, 2, NULL, VM_INITIAL_AUTO, cfg, &curve) == VM_ERR_UNSUPPORTED);
  CHECK_OK(vm_config_set_energy(cfg, VM_ENERGY_E2, 0.0));
  CHECK_OK(vm_surface_project(s, off + 3, proj));
  CHECK_NEAR(proj[1], 1.0, 1e-15);
  CHECK(vm_surface_project(s, c, proj) == VM_ERR_INVALID_ARGUMENT);
  /* Smoothing a zig-zag on the sphere with every 13th point held. */
  for (i = 0; i < 40; ++i) {
    double a = 1.5 * (double)i / 39.0;
    double z = (i % 2 == 0) ? 0.05 : -0.05;
    double l;
    if (i % 13 == 0 || i == 39) z = 0.0;
    l = sqrt(1.0 + z * z);
    pts[3 * i] = cos(a) / l;
    pts[3 * i + 1] = sin(a) / l;
    pts[3 * i + 2] = z / l;
    mask[i] = (uint8_t)((i % 13 == 0 || i == 39) ? 1 : 0);
  }
  CHECK_OK(vm_config_set_iterations(cfg, 3, 1e-9));
  CHECK(vm_surface_smooth_curve(s, pts, 40, NULL, mask, 39, cfg, &curve) ==
        VM_ERR_INVALID_ARGUMENT);
  CHECK_OK(vm_surface_smooth_curve(s, pts, 40, NULL, mask, 40, cfg, &curve));
  if (curve != NULL) {
    CHECK_OK(vm_curve_points(curve, out, 3 * 40));
    memset(&rep, 0, sizeof rep);
    rep.struct_size = sizeof rep;
    CHECK_OK(vm_curve_report(curve, &rep));
    CHECK(rep.initial_curve == -1);
    CHECK(rep.iterations <= 3);
    CHECK(rep.energy_final < 0.5 * rep.energy_initial);
    for (i = 0; i < 40; ++i) {
      double l = sqrt(out[3 * i] * out[3 * i] + out[3 * i + 1] * out[3 * i + 1] +
                      out[3 * i + 2] * out[3 * i + 2]);
      CHECK_NEAR(l, 1.0, 1e-12);
      if (mask[i]) {
        CHECK_NEAR(out[3 * i + 2], pts[3 * i + 2], 1e-15);
      }
    }
    vm_curve_free(curve);
  }
  vm_config_free(cfg);
  vm_surface_free(s);
  vm_surface_free(NULL);
  vm_curve_free(NULL);
}

int main(void) {
  sphere_great_circle();
  box_mesh_curve();
  implicit_torus();
  errors_and_smoothing();
  return vm_test_finish("surface");
}
