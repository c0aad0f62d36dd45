/*
 * Distance queries through the C ABI on boxes whose distances are known in closed form:
 * apart (distance, closest points, contact normal), overlapping (minus the depth of the
 * deepest witness), the body inside an obstacle and an obstacle inside the body, the
 * early-stopping bound, point distances with gradients, and a solve whose keys and motion
 * keep a clearance.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "vm_test.h"

static vm_scene *box_scene(double a, double b, double c, double cx, double cy, double cz) {
  double v[3 * VM_BOX_VERTICES];
  uint32_t t[3 * VM_BOX_TRIANGLES];
  const double center[3] = {cx, cy, cz};
  vm_scene *scene = NULL;
  vm_test_box(a, b, c, center, v, t);
  CHECK_OK(vm_scene_new(&scene));
  CHECK_OK(vm_scene_add_obstacle(scene, v, VM_BOX_VERTICES, t, VM_BOX_TRIANGLES, NULL));
  return scene;
}

static vm_distance_result query(const vm_scene *scene, const vm_body *body, const vm_pose *pose) {
  vm_distance_result r;
  memset(&r, 0, sizeof r);
  r.struct_size = sizeof r;
  CHECK_OK(vm_scene_distance_ex(scene, body, pose, INFINITY, &r));
  CHECK(r.struct_size == sizeof r);
  CHECK(r.exact == 1);
  return r;
}

int main(void) {
  double v[3 * VM_BOX_VERTICES];
  uint32_t t[3 * VM_BOX_TRIANGLES];
  const double origin[3] = {0.0, 0.0, 0.0};
  vm_body *body = NULL;
  vm_pose pose = {{1.0, 0.0, 0.0, 0.0}, {0.0, 0.0, 0.0}};
  vm_distance_result r;
  vm_scene *scene;
  double d = 0.0;

  /* The body: the box [-0.5, 0.5] x [-1, 1] x [-1.5, 1.5]. */
  vm_test_box(0.5, 1.0, 1.5, origin, v, t);
  CHECK_OK(vm_body_from_mesh(v, VM_BOX_VERTICES, t, VM_BOX_TRIANGLES, &body));

  /* Apart: obstacle [2, 4] x [-1, 1] x [-1, 1], 1.5 away along x. */
  scene = box_scene(1.0, 1.0, 1.0, 3.0, 0.0, 0.0);
  CHECK_OK(vm_scene_distance(scene, body, &pose, &d));
  CHECK_NEAR(d, 1.5, 1e-12);
  r = query(scene, body, &pose);
  CHECK_NEAR(r.signed_distance, 1.5, 1e-12);
  CHECK(r.obstacle == 0);
  CHECK_NEAR(r.point_on_body[0], 0.5, 1e-12);
  CHECK_NEAR(r.point_on_obstacle[0], 2.0, 1e-12);
  CHECK_NEAR(r.normal[0], -1.0, 1e-12); /* moving the body along -x moves it away */
  CHECK_NEAR(r.normal[1], 0.0, 1e-12);
  CHECK_NEAR(r.normal[2], 0.0, 1e-12);
  /* A quarter turn about z puts the body's y half-width (1) along x: 1.0 away. */
  vm_test_axis_angle(0.0, 0.0, 1.0, 0.5 * VM_TEST_PI, pose.rotation);
  CHECK_OK(vm_scene_distance(scene, body, &pose, &d));
  CHECK_NEAR(d, 1.0, 1e-12);
  /* Early stop: the distance is at least 0.25; the library may say just that. */
  memset(&r, 0, sizeof r);
  r.struct_size = sizeof r;
  CHECK_OK(vm_scene_distance_ex(scene, body, &pose, 0.25, &r));
  CHECK(r.signed_distance >= 0.25 && r.signed_distance <= 1.0 + 1e-12);
  CHECK(r.exact == 1 || r.obstacle == VM_NO_OBSTACLE);
  vm_scene_free(scene);
  pose.rotation[0] = 1.0;
  pose.rotation[1] = pose.rotation[2] = pose.rotation[3] = 0.0;

  /*
   * Overlapping: obstacle [0.2, 2.2] x [-0.7, 0.7] x [-0.8, 0.8]. Its corners at x = 0.2 lie
   * 0.3 inside the body, the body's face x = 0.5 pokes 0.3 into it: the shortest separating
   * translation is 0.3 along -x, and the deepest witnesses are 0.3 deep.
   */
  scene = box_scene(1.0, 0.7, 0.8, 1.2, 0.0, 0.0);
  r = query(scene, body, &pose);
  CHECK_NEAR(r.signed_distance, -0.3, 1e-12);
  CHECK_NEAR(fabs(r.normal[0]), 1.0, 1e-12);
  CHECK_NEAR(vm_test_vec3_dist(r.point_on_body, r.point_on_obstacle), 0.3, 1e-12);
  /* Pushed out along -x by more than 0.3 it is apart. */
  pose.translation[0] = -0.31;
  CHECK_OK(vm_scene_distance(scene, body, &pose, &d));
  CHECK_NEAR(d, 0.01, 1e-12);
  pose.translation[0] = 0.0;
  vm_scene_free(scene);

  /* The body inside a big obstacle: its barycenter lies 5 deep. */
  scene = box_scene(5.0, 5.0, 5.0, 0.0, 0.0, 0.0);
  CHECK_OK(vm_scene_distance(scene, body, &pose, &d));
  CHECK_NEAR(d, -5.0, 1e-12);
  vm_scene_free(scene);

  /* An obstacle inside the body: its corners at x = 0 lie 0.5 deep. */
  scene = box_scene(0.1, 0.1, 0.1, 0.1, 0.2, 0.3);
  CHECK_OK(vm_scene_distance(scene, body, &pose, &d));
  CHECK_NEAR(d, -0.5, 1e-12);
  vm_scene_free(scene);

  /* Points: outside (distance 2, gradient +x) and inside (-0.5, gradient +x). */
  scene = box_scene(1.0, 1.0, 1.0, 0.0, 0.0, 0.0);
  {
    vm_point_distance p;
    const double out[3] = {3.0, 0.0, 0.0};
    const double in[3] = {0.5, 0.0, 0.0};
    memset(&p, 0, sizeof p);
    p.struct_size = sizeof p;
    CHECK_OK(vm_scene_point_distance(scene, out, INFINITY, &p));
    CHECK_NEAR(p.signed_distance, 2.0, 1e-12);
    CHECK_NEAR(p.gradient[0], 1.0, 1e-12);
    CHECK_NEAR(p.closest_point[0], 1.0, 1e-12);
    CHECK(p.obstacle == 0 && p.exact == 1);
    CHECK_OK(vm_scene_point_distance(scene, in, INFINITY, &p));
    CHECK_NEAR(p.signed_distance, -0.5, 1e-12);
    CHECK_NEAR(p.gradient[0], 1.0, 1e-12);
    CHECK_NEAR(p.closest_point[0], 1.0, 1e-12);
  }
  vm_scene_free(scene);

  /* A solve beside a wall: keys and motion keep the clearance; the report says how much. */
  scene = box_scene(10.0, 0.5, 10.0, 0.0, 4.0, 0.0);
  {
    vm_config *cfg = NULL;
    vm_motion *m = NULL;
    vm_report rep;
    vm_pose keys[3] = {
        {{1.0, 0.0, 0.0, 0.0}, {-3.0, 0.0, 0.0}},
        {{1.0, 0.0, 0.0, 0.0}, {0.0, 0.5, 0.0}},
        {{1.0, 0.0, 0.0, 0.0}, {3.0, 0.0, 0.0}},
    };
    CHECK_OK(vm_config_new(&cfg));
    CHECK_OK(vm_config_set_method(cfg, VM_METHOD_VMD));
    CHECK_OK(vm_config_set_clearance(cfg, 1.0));
    CHECK_OK(vm_solve(body, scene, keys, NULL, 3, cfg, &m));
    memset(&rep, 0, sizeof rep);
    rep.struct_size = sizeof rep;
    CHECK_OK(vm_motion_report(m, &rep));
    /* The wall's face is y = 3.5; the body reaches y = 1 + 0.5 at key 1: 2.0 away there. */
    CHECK_NEAR(rep.min_clearance, 2.0, 1e-9);
    /* Certified between the poses too, with a bound between the clearance and the minimum. */
    CHECK(rep.certified == 1);
    CHECK(rep.certified_clearance >= 1.0 && rep.certified_clearance <= rep.min_clearance);
    CHECK(rep.method == VM_METHOD_VMD);
    vm_motion_free(m);
    /* A clearance of 2.25 is violated by key 1 (2.0 away), not by keys 0 and 2 (2.5). */
    CHECK_OK(vm_config_set_clearance(cfg, 2.25));
    CHECK(vm_solve(body, scene, keys, NULL, 3, cfg, &m) == VM_ERR_KEY_COLLISION);
    CHECK(strstr(vm_last_error_message(), "key 1") != NULL);
    CHECK(strstr(vm_last_error_message(), "obstacle 0") != NULL);
    CHECK(m == NULL);
    vm_config_free(cfg);
  }
  vm_scene_free(scene);

  vm_body_free(body);
  return vm_test_finish("scene");
}
