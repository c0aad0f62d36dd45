/*
 * varmotion quickstart: design the motion of an L-shaped body through five key poses with
 * large rotations, once with CMD (the cubic spline of the keys' affine maps, projected onto
 * rigid poses) and once with VMD (CMD refined by minimising the energy E2 over rigid
 * motions), print both reports and a few poses sampled from the VMD motion.
 *
 * Build and run with the rest of the C tests:
 *   cmake -S . -B build && cmake --build build && ./build/examples/c/quickstart
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "varmotion.h"

/* Returns from main with a message when a call fails; every status is checked. */
#define TRY(call)                                                                   \
  do {                                                                              \
    vm_status status_ = (call);                                                     \
    if (status_ != VM_OK) {                                                         \
      fprintf(stderr, "%s failed: %s: %s\n", #call, vm_status_name(status_),        \
              vm_last_error_message());                                             \
      goto done;                                                                    \
    }                                                                               \
  } while (0)

#define PI 3.14159265358979323846

/*
 * An L-shaped prism: the L (a 3 x 1 foot and a 1 x 3 leg) in the xy-plane, extruded from
 * z = 0 to z = 0.5. The profile has 6 corners; vertex i is corner i at the bottom, vertex
 * i + 6 the same corner at the top. Faces are oriented outward (counter-clockwise seen from
 * outside): the top and bottom are triangulated as fans, the six sides as two triangles each.
 */
static const double profile[6][2] = {{0, 0}, {3, 0}, {3, 1}, {1, 1}, {1, 3}, {0, 3}};

static void make_l_shape(double vertices[36], uint32_t triangles[60]) {
  /* Bottom (z = 0, facing -z) and top (z = 0.5, facing +z): the L split into 4 triangles
   * that only use the corners (0 1 2 3 4 5 counter-clockwise seen from +z). */
  static const uint32_t cap[4][3] = {{0, 1, 2}, {0, 2, 3}, {0, 3, 4}, {0, 4, 5}};
  int i, n = 0;
  for (i = 0; i < 6; ++i) {
    vertices[3 * i + 0] = vertices[3 * (i + 6) + 0] = profile[i][0];
    vertices[3 * i + 1] = vertices[3 * (i + 6) + 1] = profile[i][1];
    vertices[3 * i + 2] = 0.0;
    vertices[3 * (i + 6) + 2] = 0.5;
  }
  for (i = 0; i < 4; ++i) {
    /* bottom: reversed so that it faces down */
    triangles[n++] = cap[i][0];
    triangles[n++] = cap[i][2];
    triangles[n++] = cap[i][1];
    /* top */
    triangles[n++] = cap[i][0] + 6;
    triangles[n++] = cap[i][1] + 6;
    triangles[n++] = cap[i][2] + 6;
  }
  for (i = 0; i < 6; ++i) {
    uint32_t a = (uint32_t)i, b = (uint32_t)((i + 1) % 6);
    /* side quad a, b, b + 6, a + 6 seen from outside */
    triangles[n++] = a;
    triangles[n++] = b;
    triangles[n++] = b + 6;
    triangles[n++] = a;
    triangles[n++] = b + 6;
    triangles[n++] = a + 6;
  }
}

/* Key pose: rotation by `degrees` about the axis (x, y, z), then translation t. */
static vm_pose key(double x, double y, double z, double degrees, double tx, double ty,
                   double tz) {
  vm_pose p;
  double n = sqrt(x * x + y * y + z * z), h = 0.5 * degrees * PI / 180.0;
  p.rotation[0] = cos(h);
  p.rotation[1] = sin(h) * x / n;
  p.rotation[2] = sin(h) * y / n;
  p.rotation[3] = sin(h) * z / n;
  p.translation[0] = tx;
  p.translation[1] = ty;
  p.translation[2] = tz;
  return p;
}

static const char *method_name(int32_t method) {
  switch (method) {
    case VM_METHOD_CMD:
      return "CMD";
    case VM_METHOD_VMD:
      return "VMD";
    default:
      return "?";
  }
}

static void print_report(const vm_report *r, size_t poses) {
  printf("  method            %s\n", method_name(r->method));
  printf("  energy E2         %.6g -> %.6g (CMD start -> result; affine lower bound %.6g)\n",
         r->energy_initial, r->energy_final, r->energy_affine);
  printf("  iterations        %u (converged: %s, residual %.3g)\n", r->iterations,
         r->converged ? "yes" : "no", r->residual);
  printf("  poses             %zu\n", poses);
  printf("  seconds           %.4f\n", r->seconds);
}

/* Solves with `method` and prints the report; returns the motion (NULL on failure). */
static vm_motion *solve(const vm_body *body, const vm_pose *keys, const double *times,
                        size_t key_count, int32_t method) {
  vm_config *config = NULL;
  vm_motion *motion = NULL;
  vm_report report;
  size_t poses = 0;

  TRY(vm_config_new(&config));
  TRY(vm_config_set_method(config, method));
  TRY(vm_solve(body, NULL, keys, times, key_count, config, &motion));
  report.struct_size = sizeof report;
  TRY(vm_motion_report(motion, &report));
  TRY(vm_motion_pose_count(motion, &poses));
  printf("%s:\n", method_name(method));
  print_report(&report, poses);
  vm_config_free(config);
  return motion;
done:
  vm_motion_free(motion);
  vm_config_free(config);
  return NULL;
}

int main(void) {
  double vertices[36];
  uint32_t triangles[60];
  vm_body *body = NULL;
  vm_motion *cmd = NULL, *vmd = NULL;
  vm_mass_properties props;
  /* Up to 170 degrees from the first key; 98-132 degrees between neighbouring keys (CMD,
   * and so the start of VMD, needs neighbours clearly less than 180 degrees apart). */
  const vm_pose keys[5] = {
      key(1, 0, 0, 0, 0, 0, 0),       key(0, 0, 1, 120, 4, 1, 0), key(1, 0, 1, 170, 8, 0, 2),
      key(1, 0, 0, -120, 12, -1, 1), key(1, -1, 1, 160, 16, 0, 0),
  };
  const double times[5] = {0.0, 1.0, 2.0, 3.0, 4.0};
  double t0, t1;
  int exit_code = EXIT_FAILURE, i;

  printf("varmotion %s (ABI %u)\n", vm_version(), (unsigned)vm_abi_version());
  make_l_shape(vertices, triangles);
  TRY(vm_body_from_mesh(vertices, 12, triangles, 20, &body));
  props.struct_size = sizeof props;
  TRY(vm_body_mass_properties(body, &props));
  printf("L-shaped body: mass %.4g, barycenter (%.4g, %.4g, %.4g), second moments %.4g %.4g "
         "%.4g\n\n",
         props.mass, props.barycenter[0], props.barycenter[1], props.barycenter[2],
         props.second_moments[0], props.second_moments[1], props.second_moments[2]);

  cmd = solve(body, keys, times, 5, VM_METHOD_CMD);
  vmd = solve(body, keys, times, 5, VM_METHOD_VMD);
  if (cmd == NULL || vmd == NULL) {
    goto done;
  }

  /* Sample the VMD motion: any time in its range, not only at the output poses. */
  TRY(vm_motion_time_range(vmd, &t0, &t1));
  printf("\nVMD motion sampled over [%g, %g]:\n", t0, t1);
  for (i = 0; i <= 8; ++i) {
    vm_pose p;
    double t = t0 + (t1 - t0) * i / 8.0;
    TRY(vm_motion_sample(vmd, t, &p));
    printf("  t = %5.2f  q = (%+.4f, %+.4f, %+.4f, %+.4f)  x = (%+7.3f, %+7.3f, %+7.3f)\n", t,
           p.rotation[0], p.rotation[1], p.rotation[2], p.rotation[3], p.translation[0],
           p.translation[1], p.translation[2]);
  }
  exit_code = EXIT_SUCCESS;
done:
  vm_motion_free(cmd);
  vm_motion_free(vmd);
  vm_body_free(body);
  return exit_code;
}
