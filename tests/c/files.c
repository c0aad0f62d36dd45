/*
 * Mesh files and glTF export from C: a box written as an OBJ with quad faces becomes a body
 * with the box's exact mass properties, a binary STL becomes an obstacle, the documented
 * errors name the file, and a solved motion is written as a .glb whose container header,
 * JSON chunk and binary chunk are checked here.
 *
 *   files <directory for temporary files>
 */
#define _POSIX_C_SOURCE 200112L

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "vm_test.h"

static char dir[1024];

/* dir/files_<pid>_<name> (the memcheck twin runs concurrently in the same directory). */
static void temp_path(char *out, size_t size, const char *name) {
  snprintf(out, size, "%s/files_%ld_%s", dir, (long)getpid(), name);
}

/* Box [0, 2] x [0, 3] x [0, 1] with quad faces, outward. */
static const double box_v[8][3] = {{0, 0, 0}, {2, 0, 0}, {2, 3, 0}, {0, 3, 0},
                                   {0, 0, 1}, {2, 0, 1}, {2, 3, 1}, {0, 3, 1}};
static const int box_quads[6][4] = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4},
                                    {2, 3, 7, 6}, {1, 2, 6, 5}, {0, 4, 7, 3}};

static int write_obj(const char *path, int faces) {
  FILE *f = fopen(path, "w");
  int i;
  if (f == NULL) {
    return 0;
  }
  fprintf(f, "# a box with quad faces\n");
  for (i = 0; i < 8; ++i) {
    fprintf(f, "v %g %g %g\n", box_v[i][0], box_v[i][1], box_v[i][2]);
  }
  for (i = 0; i < faces; ++i) {
    fprintf(f, "f %d %d %d %d\n", box_quads[i][0] + 1, box_quads[i][1] + 1, box_quads[i][2] + 1,
            box_quads[i][3] + 1);
  }
  return fclose(f) == 0;
}

static void put_u32(unsigned char *p, uint32_t v) {
  p[0] = (unsigned char)(v & 0xff);
  p[1] = (unsigned char)((v >> 8) & 0xff);
  p[2] = (unsigned char)((v >> 16) & 0xff);
  p[3] = (unsigned char)((v >> 24) & 0xff);
}

static uint32_t get_u32(const unsigned char *p) {
  return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

/* A binary STL of a box (half-extents 1, 1, 0.5) centred at (4, 8, 0): far from the keys. */
static int write_stl(const char *path) {
  double v[3 * VM_BOX_VERTICES];
  uint32_t t[3 * VM_BOX_TRIANGLES];
  const double center[3] = {4.0, 8.0, 0.0};
  unsigned char rec[50];
  unsigned char header[84];
  FILE *f = fopen(path, "wb");
  int k, c, j;
  if (f == NULL) {
    return 0;
  }
  vm_test_box(1.0, 1.0, 0.5, center, v, t);
  memset(header, 0, sizeof header);
  put_u32(header + 80, VM_BOX_TRIANGLES);
  fwrite(header, 1, sizeof header, f);
  for (k = 0; k < VM_BOX_TRIANGLES; ++k) {
    memset(rec, 0, sizeof rec); /* normal left 0: readers recompute it */
    for (c = 0; c < 3; ++c) {
      for (j = 0; j < 3; ++j) {
        float x = (float)v[3 * t[3 * k + c] + j];
        uint32_t bits;
        memcpy(&bits, &x, sizeof bits);
        put_u32(rec + 12 + 12 * c + 4 * j, bits);
      }
    }
    fwrite(rec, 1, sizeof rec, f);
  }
  return fclose(f) == 0;
}

static void check_error(vm_status got, vm_status expected, const char *needle) {
  const char *msg = vm_last_error_message();
  CHECK(got == expected);
  if (needle != NULL && strstr(msg, needle) == NULL) {
    fprintf(stderr, "message \"%s\" lacks \"%s\"\n", msg, needle);
    CHECK(0);
  }
}

int main(int argc, char **argv) {
  char obj[1100], open_obj[1100], stl[1100], glb[1100], missing[1100], unknown[1100];
  vm_body *body = NULL;
  vm_scene *scene = NULL;
  vm_config *cfg = NULL;
  vm_motion *motion = NULL;
  vm_mass_properties props;
  uint32_t id = 99;
  vm_pose keys[VM_TEST_KEYS];
  size_t pose_count = 0, key_count = 0;
  int k;

  snprintf(dir, sizeof dir, "%s", argc > 1 ? argv[1] : ".");
  temp_path(obj, sizeof obj, "box.obj");
  temp_path(open_obj, sizeof open_obj, "open_box.obj");
  temp_path(stl, sizeof stl, "obstacle.stl");
  temp_path(glb, sizeof glb, "motion.glb");
  temp_path(missing, sizeof missing, "missing.ply");
  temp_path(unknown, sizeof unknown, "box.off");
  CHECK(write_obj(obj, 6));
  CHECK(write_obj(open_obj, 5));
  CHECK(write_stl(stl));

  /* Body from an OBJ with quads: volume 6, barycenter (1, 1.5, 0.5). */
  CHECK_OK(vm_body_from_file(obj, &body));
  memset(&props, 0, sizeof props);
  props.struct_size = sizeof props;
  CHECK_OK(vm_body_mass_properties(body, &props));
  CHECK_NEAR(props.mass, 6.0, 1e-12);
  CHECK_NEAR(props.barycenter[0], 1.0, 1e-12);
  CHECK_NEAR(props.barycenter[1], 1.5, 1e-12);
  CHECK_NEAR(props.barycenter[2], 0.5, 1e-12);
  /* λ = m·(extent²)/12 per axis, ascending: 6·1/12, 6·4/12, 6·9/12. */
  CHECK_NEAR(props.second_moments[0], 0.5, 1e-12);
  CHECK_NEAR(props.second_moments[1], 2.0, 1e-12);
  CHECK_NEAR(props.second_moments[2], 4.5, 1e-12);

  /* Obstacle from a binary STL. */
  CHECK_OK(vm_scene_new(&scene));
  CHECK_OK(vm_scene_add_obstacle_file(scene, stl, &id));
  CHECK(id == 0);

  /* Errors. */
  {
    vm_body *b = (vm_body *)&id; /* must be reset to NULL */
    check_error(vm_body_from_file(NULL, &b), VM_ERR_NULL, "path");
    CHECK(b == NULL);
    check_error(vm_body_from_file(obj, NULL), VM_ERR_NULL, "out_body");
    check_error(vm_body_from_file(missing, &b), VM_ERR_INVALID_ARGUMENT, "missing.ply");
    check_error(vm_body_from_file(unknown, &b), VM_ERR_INVALID_ARGUMENT, ".off");
    check_error(vm_body_from_file(open_obj, &b), VM_ERR_INVALID_MESH, "open_box.obj");
    check_error(vm_body_from_file("\xff\xfe.obj", &b), VM_ERR_INVALID_ARGUMENT, "UTF-8");
    CHECK(b == NULL);
    check_error(vm_scene_add_obstacle_file(NULL, stl, NULL), VM_ERR_NULL, "scene");
    check_error(vm_scene_add_obstacle_file(scene, NULL, NULL), VM_ERR_NULL, "path");
    check_error(vm_scene_add_obstacle_file(scene, open_obj, NULL), VM_ERR_INVALID_MESH,
                "obstacle 1");
  }
  {
    size_t n = 0;
    CHECK_OK(vm_scene_obstacle_count(scene, &n));
    CHECK(n == 1);
  }

  /* Solve next to the obstacle and write the motion. */
  vm_test_keys(keys);
  CHECK_OK(vm_config_new(&cfg));
  CHECK_OK(vm_solve(body, scene, keys, NULL, VM_TEST_KEYS, cfg, &motion));
  CHECK_OK(vm_motion_pose_count(motion, &pose_count));
  CHECK_OK(vm_motion_key_count(motion, &key_count));
  CHECK(key_count == VM_TEST_KEYS);
  check_error(vm_motion_write_gltf(NULL, scene, glb, 0), VM_ERR_NULL, "motion");
  check_error(vm_motion_write_gltf(motion, scene, NULL, 0), VM_ERR_NULL, "path");
  check_error(vm_motion_write_gltf(motion, scene, glb, 6u), VM_ERR_INVALID_ARGUMENT, "flags");
  {
    char bad[1200];
    snprintf(bad, sizeof bad, "%s/no-such-dir/x.glb", dir);
    check_error(vm_motion_write_gltf(motion, NULL, bad, 0), VM_ERR_INVALID_ARGUMENT,
                "no-such-dir");
  }
  CHECK_OK(vm_motion_write_gltf(motion, scene, glb, VM_GLTF_GHOST_KEYS));

  /* The .glb container: magic, version 2, total length, a JSON chunk, then a BIN chunk. */
  {
    FILE *f = fopen(glb, "rb");
    unsigned char *bytes = NULL;
    long size = 0;
    CHECK(f != NULL);
    if (f != NULL) {
      fseek(f, 0, SEEK_END);
      size = ftell(f);
      fseek(f, 0, SEEK_SET);
      bytes = (unsigned char *)malloc((size_t)size + 1);
      CHECK(bytes != NULL && fread(bytes, 1, (size_t)size, f) == (size_t)size);
      fclose(f);
    }
    if (bytes != NULL && size > 28) {
      uint32_t json_len = get_u32(bytes + 12);
      CHECK(memcmp(bytes, "glTF", 4) == 0);
      CHECK(get_u32(bytes + 4) == 2);
      CHECK(get_u32(bytes + 8) == (uint32_t)size);
      CHECK(memcmp(bytes + 16, "JSON", 4) == 0);
      CHECK(json_len % 4 == 0 && 20 + json_len + 8 <= (uint32_t)size);
      if (20 + json_len + 8 <= (uint32_t)size) {
        char *json = (char *)malloc(json_len + 1);
        uint32_t bin_len = get_u32(bytes + 20 + json_len);
        CHECK(memcmp(bytes + 24 + json_len, "BIN\0", 4) == 0);
        CHECK(20 + json_len + 8 + bin_len == (uint32_t)size);
        if (json != NULL) {
          memcpy(json, bytes + 20, json_len);
          json[json_len] = '\0';
          CHECK(strstr(json, "\"animations\"") != NULL);
          CHECK(strstr(json, "\"rotation\"") != NULL);
          CHECK(strstr(json, "\"obstacle 0\"") != NULL);
          for (k = 0; k < VM_TEST_KEYS; ++k) {
            char name[32];
            snprintf(name, sizeof name, "\"key %d\"", k);
            CHECK(strstr(json, name) != NULL);
          }
          /* The animation input accessor holds one time per output pose. */
          {
            char count[64];
            snprintf(count, sizeof count, "\"count\":%lu", (unsigned long)pose_count);
            CHECK(strstr(json, count) != NULL);
          }
          free(json);
        }
      }
    }
    free(bytes);
  }

  vm_motion_free(motion);
  vm_config_free(cfg);
  vm_scene_free(scene);
  vm_body_free(body);
  remove(obj);
  remove(open_obj);
  remove(stl);
  remove(glb);
  printf("poses %lu\n", (unsigned long)pose_count);
  return vm_test_finish("files");
}
