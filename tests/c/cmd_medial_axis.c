/*
 * Regression test: CMD through neighbouring keys nearly half a turn apart. Key 1 is 120
 * degrees about x and key 2 is 200 degrees about (0, 1, 1), 170 degrees apart (keys 3 and 4
 * are 175 degrees apart). The projection of the affine spline onto the rigid poses used to
 * switch branch between two output nodes: a jump of about 130 degrees between consecutive
 * poses near t = 1.70, energy 64185 against an affine bound of 81.5, and
 * medial_axis_fallbacks = 0. Such intervals must be refined (rotation keys inserted) or fall
 * back to the geodesic, and be counted: no consecutive CMD poses more than 30 degrees apart
 * with 50 poses per key interval, and at least one refinement or fallback reported.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "vm_test.h"

int main(void) {
  static const double axis[5][4] = {
      {1, 0, 0, 0}, {1, 0, 0, 120}, {0, 1, 1, 200}, {1, -1, 0.5, 90}, {0, 0, 1, -150},
  };
  static const double trans[5][3] = {{0, 0, 0}, {3, 1, 0}, {5, -1, 2}, {8, 0.5, 1}, {10, 2, -1}};
  const double times[5] = {0.0, 1.0, 2.5, 3.5, 5.0};
  const double center[3] = {0.3, -0.2, 0.5};
  double v[3 * VM_BOX_VERTICES];
  uint32_t t[3 * VM_BOX_TRIANGLES];
  vm_pose keys[5], poses[201];
  double out_t[201];
  vm_body *body = NULL;
  vm_config *cfg = NULL;
  vm_motion *m = NULL;
  vm_report r;
  double worst = 0.0;
  size_t i, at = 0;

  for (i = 0; i < 5; ++i) {
    vm_test_axis_angle(axis[i][0], axis[i][1], axis[i][2], axis[i][3] * VM_TEST_PI / 180.0,
                       keys[i].rotation);
    memcpy(keys[i].translation, trans[i], sizeof trans[i]);
  }
  vm_test_box(0.4, 0.7, 1.1, center, v, t);
  CHECK_OK(vm_body_from_mesh(v, VM_BOX_VERTICES, t, VM_BOX_TRIANGLES, &body));
  CHECK_OK(vm_config_new(&cfg));
  CHECK_OK(vm_config_set_method(cfg, VM_METHOD_CMD));
  CHECK_OK(vm_solve(body, NULL, keys, times, 5, cfg, &m));
  if (m != NULL) {
    CHECK_OK(vm_motion_poses(m, poses, 201));
    CHECK_OK(vm_motion_times(m, out_t, 201));
    r.struct_size = sizeof r;
    CHECK_OK(vm_motion_report(m, &r));
    for (i = 1; i < 201; ++i) {
      double a = 2.0 * acos(fmin(1.0, vm_test_quat_absdot(poses[i - 1].rotation,
                                                          poses[i].rotation))) * 180.0 / VM_TEST_PI;
      if (a > worst) {
        worst = a;
        at = i;
      }
    }
    printf("CMD: largest step %.1f degrees between poses %zu and %zu (t = %.4f .. %.4f); "
           "energy %.6g, affine bound %.6g, medial_axis_refinements %u, "
           "medial_axis_fallbacks %u\n",
           worst, at - 1, at, out_t[at - 1], out_t[at], r.energy_final, r.energy_affine,
           r.medial_axis_refinements, r.medial_axis_fallbacks);
    CHECK(worst <= 30.0);
    CHECK(r.medial_axis_refinements + r.medial_axis_fallbacks >= 1);
  }
  vm_motion_free(m);
  vm_config_free(cfg);
  vm_body_free(body);
  return vm_test_finish("cmd_medial_axis");
}
