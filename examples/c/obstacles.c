/*
 * varmotion among obstacles: a small box moves past a row of four pillars. The unconstrained
 * VMD motion through the keys runs into them; the enclosing-ball method (VMDPO I) keeps the
 * body's bounding ball about its barycenter a clearance away, certified along the whole
 * motion. Prints E2 of both, the clearance measured and certified, and the time split.
 *
 * Build and run with the rest of the C tests:
 *   cmake -S . -B build && cmake --build build && ./build/examples/c/obstacles
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "varmotion.h"

#define TRY(call)                                                                   \
  do {                                                                              \
    vm_status status_ = (call);                                                     \
    if (status_ != VM_OK) {                                                         \
      fprintf(stderr, "%s failed: %s: %s\n", #call, vm_status_name(status_),        \
              vm_last_error_message());                                             \
      goto done;                                                                    \
    }                                                                               \
  } while (0)

/* A box with half-extents h about c: vertex i has the signs of bits 0, 1, 2 of i. */
static void box(const double c[3], const double h[3], double v[24], uint32_t t[36]) {
  static const uint32_t faces[36] = {0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4,
                                     2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3, 7, 5};
  int i, j;
  for (i = 0; i < 8; ++i) {
    for (j = 0; j < 3; ++j) v[3 * i + j] = c[j] + ((i >> j) & 1 ? h[j] : -h[j]);
  }
  memcpy(t, faces, sizeof faces);
}

/* The pose with rotation `angle` about `axis` and translation `t`. */
static vm_pose pose(double x, double y, double z, double angle, const double t[3]) {
  double n = sqrt(x * x + y * y + z * z), s = sin(0.5 * angle) / n;
  vm_pose p;
  p.rotation[0] = cos(0.5 * angle);
  p.rotation[1] = x * s;
  p.rotation[2] = y * s;
  p.rotation[3] = z * s;
  memcpy(p.translation, t, sizeof p.translation);
  return p;
}

int main(void) {
  const double clearance = 0.05;
  const double body_half[3] = {0.35, 0.15, 0.1}, pillar_half[3] = {0.2, 0.2, 1.5};
  const double origin[3] = {0.0, 0.0, 0.0};
  static const double t[4][3] = {
      {-3.0, -1.2, 0.0}, {-0.5, 1.4, 0.3}, {1.0, -1.3, -0.2}, {3.0, 1.0, 0.0}};
  vm_pose keys[4];
  double v[24];
  uint32_t tri[36];
  vm_body *body = NULL;
  vm_scene *scene = NULL;
  vm_config *config = NULL;
  vm_motion *free_motion = NULL, *motion = NULL;
  vm_report free_report, r;
  vm_status s;
  int k, exit_code = 1;

  keys[0] = pose(0.0, 0.0, 1.0, 0.0, t[0]);
  keys[1] = pose(0.3, 1.0, 0.2, 1.2, t[1]);
  keys[2] = pose(1.0, 0.0, 0.0, 2.0, t[2]);
  keys[3] = pose(0.0, 0.0, 1.0, -0.5, t[3]);

  box(origin, body_half, v, tri);
  TRY(vm_body_from_mesh(v, 8, tri, 12, &body));
  TRY(vm_scene_new(&scene));
  for (k = 0; k < 4; ++k) {
    const double c[3] = {-1.5 + k, 0.1 * (k % 2), 0.0};
    box(c, pillar_half, v, tri);
    TRY(vm_scene_add_obstacle(scene, v, 8, tri, 12, NULL));
  }
  TRY(vm_config_new(&config));
  TRY(vm_config_set_clearance(config, clearance));

  /* VMD asked for explicitly does not avoid obstacles: in the scene it is infeasible. */
  TRY(vm_config_set_method(config, VM_METHOD_VMD));
  s = vm_solve(body, scene, keys, NULL, 4, config, &motion);
  printf("VMD in the scene: %s (%s)\n", vm_status_name(s), vm_last_error_message());
  TRY(vm_solve(body, NULL, keys, NULL, 4, config, &free_motion));
  free_report.struct_size = sizeof free_report;
  TRY(vm_motion_report(free_motion, &free_report));

  TRY(vm_config_set_method(config, VM_METHOD_ENCLOSING_BALL));
  TRY(vm_solve(body, scene, keys, NULL, 4, config, &motion));
  r.struct_size = sizeof r;
  TRY(vm_motion_report(motion, &r));
  printf("E2: unconstrained VMD %.6g, enclosing ball %.6g (report: unconstrained %.6g)\n",
         free_report.energy_final, r.energy_final, r.energy_unconstrained);
  printf("clearance %.3g: measured %.4f at the checked poses, %s >= %.4f everywhere "
         "(the ball of radius %.3f about the barycenter)\n",
         clearance, r.min_clearance, r.certified ? "certified" : "NOT certified",
         r.certified_clearance, r.enclosing_radius);
  printf("time: %.3f s, of which %.3f s distance work; %u iterations, %u key intervals from a "
         "geodesic, last blend radius %.2g\n",
         r.seconds, r.distance_seconds, r.iterations, r.geodesic_intervals, r.blend_radius);
  exit_code = r.certified && r.min_clearance >= clearance ? 0 : 1;

done:
  vm_motion_free(motion);
  vm_motion_free(free_motion);
  vm_config_free(config);
  vm_scene_free(scene);
  vm_body_free(body);
  return exit_code;
}
