/*
 * JSON scene files from C: the shipped pillars scene is loaded, its settings and keys are
 * read back and compared with what the file says, it is solved with vm_solve from the
 * handles the file builds (enclosing-ball method: the file's auto is slower) and with
 * vm_scene_file_solve (the same motion), and the motion is checked: it passes through the
 * file's keys, keeps the file's clearance at its poses and between them (independent
 * distance queries), and the report's certificate meets the clearance. The cyclic scene
 * checks key times with the period's end and a solve with the file's own settings. Errors:
 * NULL arguments, a missing file, a malformed document (invalid JSON, a bad field, an unknown
 * key) and a missing mesh file give the documented status and a message naming the problem.
 *
 *   scene_file <directory of examples/scenes> <directory for temporary files>
 */
#define _POSIX_C_SOURCE 200112L

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "vm_test.h"

static char scenes[1024];
static char dir[1024];

/* dir/scene_file_<pid>_<name> (the memcheck twin runs concurrently in the same directory). */
static void temp_path(char *out, size_t size, const char *name) {
  snprintf(out, size, "%s/scene_file_%ld_%s", dir, (long)getpid(), name);
}

static int write_text(const char *path, const char *text) {
  FILE *f = fopen(path, "w");
  if (f == NULL) {
    return 0;
  }
  fputs(text, f);
  return fclose(f) == 0;
}

static int message_has(const char *needle) {
  const char *m = vm_last_error_message();
  if (strstr(m, needle) == NULL) {
    fprintf(stderr, "message \"%s\" does not contain \"%s\"\n", m, needle);
    return 0;
  }
  return 1;
}

/* Cancels at the first progress report and counts the calls. */
static int32_t cancel_at_once(void *user_data, const vm_progress *p) {
  (void)p;
  ++*(int *)user_data;
  return 1;
}

/* The motion passes through the keys at the key output poses' times. */
static void check_keys_interpolated(const vm_motion *m, const vm_pose *keys, size_t key_count,
                                    const double *key_times) {
  size_t nk = 0, np = 0, i;
  size_t idx[16];
  double *times;
  CHECK_OK(vm_motion_key_count(m, &nk));
  CHECK(nk == key_count && nk <= 16);
  CHECK_OK(vm_motion_pose_count(m, &np));
  times = (double *)malloc(np * sizeof *times);
  CHECK(times != NULL);
  if (times == NULL || nk != key_count || nk > 16) {
    free(times);
    return;
  }
  CHECK_OK(vm_motion_key_indices(m, idx, 16));
  CHECK_OK(vm_motion_times(m, times, np));
  for (i = 0; i < nk; ++i) {
    vm_pose p;
    CHECK(idx[i] < np);
    if (key_times != NULL) {
      CHECK_NEAR(times[idx[i]], key_times[i], 1e-12);
    }
    CHECK_OK(vm_motion_sample(m, times[idx[i]], &p));
    CHECK(vm_test_quat_dist(p.rotation, keys[i].rotation) <= 1e-9);
    CHECK(vm_test_vec3_dist(p.translation, keys[i].translation) <= 1e-9);
  }
  free(times);
}

/* Smallest signed distance over `n` evenly spaced samples of the motion's time range. */
static double sampled_clearance(const vm_motion *m, const vm_scene *s, const vm_body *b, int n) {
  double t0 = 0, t1 = 0, dmin = INFINITY;
  int i;
  CHECK_OK(vm_motion_time_range(m, &t0, &t1));
  for (i = 0; i <= n; ++i) {
    vm_pose p;
    double d = -INFINITY;
    CHECK_OK(vm_motion_sample(m, t0 + (t1 - t0) * i / n, &p));
    CHECK_OK(vm_scene_distance(s, b, &p, &d));
    dmin = fmin(dmin, d);
  }
  return dmin;
}

static void test_pillars(void) {
  char path[1200];
  vm_scene_file *f = NULL;
  vm_body *body = NULL;
  vm_scene *scene = NULL;
  vm_config *cfg = NULL;
  vm_motion *m = NULL, *m2 = NULL;
  vm_solve_settings st;
  vm_mass_properties mp;
  vm_report r;
  vm_pose keys[2], small[1];
  size_t nk = 0, nt = 99, no = 0, np = 0, np2 = 0, i;
  const double c45 = sqrt(0.5);
  int calls = 0;

  memset(&r, 0, sizeof r);
  snprintf(path, sizeof path, "%s/pillars.json", scenes);
  CHECK_OK(vm_scene_file_load(path, &f));
  if (f == NULL) {
    return;
  }

  /* The file's settings: method auto, E2, open, clearance 0.05, 101 poses, 5 pillars. */
  memset(&st, 0xff, sizeof st);
  st.struct_size = sizeof st;
  CHECK_OK(vm_scene_file_settings(f, &st));
  CHECK(st.struct_size == sizeof st);
  CHECK(st.method == VM_METHOD_AUTO);
  CHECK(st.energy == VM_ENERGY_E2);
  CHECK(st.cyclic == 0);
  CHECK(st.tension_weight == 0.0);
  CHECK(st.clearance == 0.05);
  CHECK(st.sample_count == 101);
  CHECK(st.obstacle_count == 5);
  CHECK(st.has_times == 0);
  /* Growing struct: a caller that knows only the first field gets only that field. */
  {
    vm_solve_settings old;
    memset(&old, 0, sizeof old);
    old.struct_size = 8;
    CHECK_OK(vm_scene_file_settings(f, &old));
    CHECK(old.struct_size == 8 && old.method == VM_METHOD_AUTO && old.energy == 0);
  }

  /* The keys: (-4, 0, 0) and (4, 0, 0), both 90 degrees about z; no times. */
  CHECK_OK(vm_scene_file_key_count(f, &nk));
  CHECK(nk == 2);
  CHECK(vm_scene_file_keys(f, small, 1) == VM_ERR_BUFFER_TOO_SMALL);
  CHECK(message_has("capacity 1"));
  CHECK(vm_scene_file_keys(f, NULL, 2) == VM_ERR_NULL);
  CHECK_OK(vm_scene_file_keys(f, keys, 2));
  for (i = 0; i < 2; ++i) {
    CHECK_NEAR(keys[i].rotation[0], c45, 1e-15);
    CHECK_NEAR(keys[i].rotation[1], 0.0, 1e-15);
    CHECK_NEAR(keys[i].rotation[2], 0.0, 1e-15);
    CHECK_NEAR(keys[i].rotation[3], c45, 1e-15);
    CHECK(keys[i].translation[0] == (i == 0 ? -4.0 : 4.0));
    CHECK(keys[i].translation[1] == 0.0 && keys[i].translation[2] == 0.0);
  }
  CHECK_OK(vm_scene_file_time_count(f, &nt));
  CHECK(nt == 0);
  CHECK_OK(vm_scene_file_key_times(f, NULL, 0));

  /* Body: the 2 x 0.5 x 0.25 plank; scene: the five pillars. */
  CHECK_OK(vm_scene_file_body(f, &body));
  CHECK_OK(vm_scene_file_scene(f, &scene));
  CHECK_OK(vm_scene_file_config(f, &cfg));
  if (body == NULL || scene == NULL || cfg == NULL) {
    goto done;
  }
  memset(&mp, 0, sizeof mp);
  mp.struct_size = sizeof mp;
  CHECK_OK(vm_body_mass_properties(body, &mp));
  CHECK_NEAR(mp.mass, 2.0 * 0.5 * 0.25, 1e-12);
  CHECK_OK(vm_scene_obstacle_count(scene, &no));
  CHECK(no == 5);

  /* The straight line between the keys runs through the middle pillar: what the file's
   * scene asks of the solver is real. */
  {
    vm_pose mid = keys[0];
    double d = 1.0;
    mid.translation[0] = 0.0;
    CHECK_OK(vm_scene_distance(scene, body, &mid, &d));
    CHECK(d < 0.0);
  }

  /* Solve with the file's settings but the (faster) enclosing-ball method. */
  CHECK_OK(vm_config_set_method(cfg, VM_METHOD_ENCLOSING_BALL));
  CHECK_OK(vm_solve(body, scene, keys, NULL, nk, cfg, &m));
  if (m == NULL) {
    goto done;
  }
  CHECK_OK(vm_motion_pose_count(m, &np));
  CHECK(np == st.sample_count);
  memset(&r, 0, sizeof r);
  r.struct_size = sizeof r;
  CHECK_OK(vm_motion_report(m, &r));
  CHECK(r.method == VM_METHOD_ENCLOSING_BALL);
  CHECK(r.energy == VM_ENERGY_E2);
  CHECK(r.certified == 1);
  CHECK(r.keys_interpolated == 1);
  /* The certificate is the ball's bound; it "may fall below the clearance by rounding". */
  CHECK(r.certified_clearance >= st.clearance - 1e-9);
  CHECK(r.min_clearance >= st.clearance);
  check_keys_interpolated(m, keys, nk, NULL);
  /* Independently of the report: dense samples of the motion keep the clearance. */
  CHECK(sampled_clearance(m, scene, body, 400) >= st.clearance - 1e-9);

  /* vm_scene_file_solve with the same config builds the same inputs: the same motion. */
  CHECK_OK(vm_scene_file_solve(f, cfg, &m2));
  if (m2 != NULL) {
    vm_pose *a, *b;
    CHECK_OK(vm_motion_pose_count(m2, &np2));
    CHECK(np2 == np);
    a = (vm_pose *)malloc(np * sizeof *a);
    b = (vm_pose *)malloc(np * sizeof *b);
    if (a != NULL && b != NULL && np2 == np) {
      CHECK_OK(vm_motion_poses(m, a, np));
      CHECK_OK(vm_motion_poses(m2, b, np));
      CHECK(memcmp(a, b, np * sizeof *a) == 0);
    }
    free(a);
    free(b);
    vm_motion_free(m2);
    m2 = NULL;
  }

  /* The progress callback on the config cancels the solve. */
  CHECK_OK(vm_config_set_progress(cfg, cancel_at_once, &calls));
  m2 = (vm_motion *)&calls; /* not NULL: the call must clear it */
  CHECK(vm_scene_file_solve(f, cfg, &m2) == VM_ERR_CANCELLED);
  CHECK(m2 == NULL);
  CHECK(calls == 1);
  CHECK_OK(vm_config_set_progress(cfg, NULL, NULL));

  /* A config whose cyclic flag is not the file's is refused. */
  CHECK_OK(vm_config_set_cyclic(cfg, 1));
  CHECK(vm_scene_file_solve(f, cfg, &m2) == VM_ERR_INVALID_ARGUMENT);
  CHECK(m2 == NULL);
  CHECK(message_has("cyclic") && message_has("pillars.json"));

done:
  vm_motion_free(m);
  vm_config_free(cfg);
  vm_scene_free(scene);
  vm_body_free(body);
  vm_scene_file_free(f);
  printf("pillars: %zu poses, E2 %.4f, min clearance %.4f, certified >= %.4f\n", np,
         r.energy_final, r.min_clearance, r.certified_clearance);
}

static void test_cyclic(void) {
  char path[1200];
  vm_scene_file *f = NULL;
  vm_motion *m = NULL;
  vm_body *body = NULL;
  vm_scene *scene = NULL;
  vm_solve_settings st;
  vm_report r;
  vm_pose keys[4];
  double times[5], small[4], t0 = -1, t1 = -1;
  size_t nk = 0, nt = 0;
  int i;

  snprintf(path, sizeof path, "%s/cyclic.json", scenes);
  CHECK_OK(vm_scene_file_load(path, &f));
  if (f == NULL) {
    return;
  }
  memset(&st, 0, sizeof st);
  st.struct_size = sizeof st;
  CHECK_OK(vm_scene_file_settings(f, &st));
  CHECK(st.method == VM_METHOD_VMD && st.cyclic == 1 && st.has_times == 1);
  CHECK(st.clearance == 0.1 && st.sample_count == 160 && st.obstacle_count == 1);
  CHECK_OK(vm_scene_file_key_count(f, &nk));
  CHECK(nk == 4);
  /* Cyclic: one time per key plus the period's end, as vm_solve takes them. */
  CHECK_OK(vm_scene_file_time_count(f, &nt));
  CHECK(nt == 5);
  CHECK(vm_scene_file_key_times(f, small, 4) == VM_ERR_BUFFER_TOO_SMALL);
  CHECK(vm_scene_file_key_times(f, NULL, 5) == VM_ERR_NULL);
  CHECK_OK(vm_scene_file_key_times(f, times, 5));
  for (i = 0; i < 5; ++i) {
    CHECK(times[i] == 2.0 * i);
  }
  CHECK_OK(vm_scene_file_keys(f, keys, 4));
  /* Key 1: 180 degrees about z; key 3: 60 degrees about x. */
  CHECK_NEAR(vm_test_quat_absdot(keys[1].rotation, (const double[4]){0, 0, 0, 1}), 1.0, 1e-15);
  CHECK_NEAR(keys[3].rotation[0], cos(VM_TEST_PI / 6), 1e-15);
  CHECK_NEAR(keys[3].rotation[1], sin(VM_TEST_PI / 6), 1e-15);
  CHECK(keys[3].translation[1] == -3.0);

  /* The file's own settings (config NULL): VMD, 160 poses, closed at t = 8. */
  CHECK_OK(vm_scene_file_solve(f, NULL, &m));
  if (m != NULL) {
    size_t np = 0;
    CHECK_OK(vm_motion_pose_count(m, &np));
    CHECK(np == 160);
    CHECK_OK(vm_motion_time_range(m, &t0, &t1));
    CHECK(t0 == 0.0 && t1 == 8.0);
    memset(&r, 0, sizeof r);
    r.struct_size = sizeof r;
    CHECK_OK(vm_motion_report(m, &r));
    CHECK(r.method == VM_METHOD_VMD && r.certified == 1);
    CHECK(r.certified_clearance >= st.clearance);
    check_keys_interpolated(m, keys, nk, times);
    /* Handles built from the file own their contents: they outlive it. */
    CHECK_OK(vm_scene_file_body(f, &body));
    CHECK_OK(vm_scene_file_scene(f, &scene));
    vm_scene_file_free(f);
    f = NULL;
    if (body != NULL && scene != NULL) {
      CHECK(sampled_clearance(m, scene, body, 200) >= st.clearance);
    }
    printf("cyclic: %zu poses, E2 %.3f, certified >= %.3f\n", np, r.energy_final,
           r.certified_clearance);
  }
  vm_scene_free(scene);
  vm_body_free(body);
  vm_motion_free(m);
  vm_scene_file_free(f);
}

static void test_errors(void) {
  char path[1200], bad[1200];
  vm_scene_file *f = NULL;
  vm_body *body = NULL;
  vm_solve_settings st;
  size_t n = 0;
  const char *two_keys = "\"keys\": [{}, {\"translation\": [1, 0, 0]}]";
  char text[512];

  /* NULL arguments. */
  CHECK(vm_scene_file_load(NULL, &f) == VM_ERR_NULL);
  CHECK(message_has("path"));
  CHECK(vm_scene_file_load("x.json", NULL) == VM_ERR_NULL);
  CHECK(message_has("out_file"));
  CHECK(vm_scene_file_parse(NULL, NULL, &f) == VM_ERR_NULL);
  CHECK(vm_scene_file_key_count(NULL, &n) == VM_ERR_NULL);
  CHECK(message_has("file"));
  memset(&st, 0, sizeof st);
  st.struct_size = sizeof st;
  CHECK(vm_scene_file_settings(NULL, &st) == VM_ERR_NULL);
  CHECK(vm_scene_file_body(NULL, &body) == VM_ERR_NULL);
  CHECK(vm_scene_file_solve(NULL, NULL, NULL) == VM_ERR_NULL);
  vm_scene_file_free(NULL);

  /* A missing file: the path and what went wrong; the out-handle is cleared. */
  snprintf(path, sizeof path, "%s/no_such_scene.json", scenes);
  f = (vm_scene_file *)&n;
  CHECK(vm_scene_file_load(path, &f) == VM_ERR_INVALID_ARGUMENT);
  CHECK(f == NULL);
  CHECK(message_has(path) && message_has("cannot read the file"));

  /* Invalid JSON: the line where it breaks (a comma missing after line 3 is found on 4). */
  temp_path(bad, sizeof bad, "broken.json");
  CHECK(write_text(bad, "{\n  \"version\": 1,\n  \"body\": {\"box\": {\"size\": [1, 1, 1]}}\n"
                        "  \"keys\": []\n}\n"));
  CHECK(vm_scene_file_load(bad, &f) == VM_ERR_INVALID_ARGUMENT);
  CHECK(f == NULL);
  CHECK(message_has(bad) && message_has("line 4") && message_has("invalid JSON"));

  /* A bad field: a 3-number rotation, named by its JSON path. */
  CHECK(write_text(bad, "{\"body\": {\"box\": {\"size\": [1, 1, 1]}}, \"keys\": [{}, "
                        "{\"rotation\": [1, 0, 0]}]}"));
  CHECK(vm_scene_file_load(bad, &f) == VM_ERR_INVALID_ARGUMENT);
  CHECK(message_has(bad) && message_has("keys[1].rotation"));
  remove(bad);

  /* From memory: an unknown (misspelt) key, named with the document's name. */
  snprintf(text, sizeof text, "{\"body\": {\"box\": {\"size\": [1, 1, 1]}}, %s, \"metod\": \"vmd\"}",
           two_keys);
  CHECK(vm_scene_file_parse(text, "mine.json", &f) == VM_ERR_INVALID_ARGUMENT);
  CHECK(message_has("mine.json") && message_has("unknown key \"metod\""));
  snprintf(text, sizeof text, "{\"body\": {\"box\": {\"size\": [1, 0, 1]}}, %s}", two_keys);
  CHECK(vm_scene_file_parse(text, NULL, &f) == VM_ERR_INVALID_ARGUMENT);
  CHECK(message_has("(scene)") && message_has("body.box.size[1]"));

  /* A body mesh file that does not exist: the document is fine, building the body fails
   * naming the scene, "body" and the mesh path (relative to the scene's directory). */
  snprintf(path, sizeof path, "%s/meshes/scene.json", dir);
  snprintf(text, sizeof text, "{\"body\": {\"mesh\": \"parts/missing_rod.stl\"}, %s}", two_keys);
  CHECK_OK(vm_scene_file_parse(text, path, &f));
  if (f != NULL) {
    vm_motion *m = NULL;
    body = (vm_body *)&n;
    CHECK(vm_scene_file_body(f, &body) == VM_ERR_INVALID_ARGUMENT);
    CHECK(body == NULL);
    CHECK(message_has("body:") && message_has("meshes/parts/missing_rod.stl"));
    CHECK(vm_scene_file_solve(f, NULL, &m) == VM_ERR_INVALID_ARGUMENT);
    CHECK(m == NULL && message_has("missing_rod.stl"));
    vm_scene_file_free(f);
  }

  /* An endless scene file (a link to /dev/zero) is read up to VM_MAX_SCENE_FILE_BYTES + 1
   * bytes and refused with VM_ERR_LIMIT naming the path and the limit. */
  if (access("/dev/zero", R_OK) == 0) {
    char limit[32];
    temp_path(bad, sizeof bad, "zero.json");
    remove(bad);
    CHECK(symlink("/dev/zero", bad) == 0);
    f = (vm_scene_file *)&n;
    CHECK(vm_scene_file_load(bad, &f) == VM_ERR_LIMIT);
    CHECK(f == NULL);
    snprintf(limit, sizeof limit, "%llu", (unsigned long long)VM_MAX_SCENE_FILE_BYTES);
    CHECK(message_has(bad) && message_has(limit));
    remove(bad);
  } else {
    printf("SKIP endless scene file: no /dev/zero\n");
  }
}

/* Writes a closed box as an OBJ file. */
static int write_box_obj(const char *path) {
  static const double origin[3] = {0.0, 0.0, 0.0};
  double v[3 * VM_BOX_VERTICES];
  uint32_t t[3 * VM_BOX_TRIANGLES];
  FILE *f = fopen(path, "w");
  int i;
  if (f == NULL) {
    return 0;
  }
  vm_test_box(0.5, 0.3, 0.2, origin, v, t);
  for (i = 0; i < VM_BOX_VERTICES; ++i) {
    fprintf(f, "v %.17g %.17g %.17g\n", v[3 * i], v[3 * i + 1], v[3 * i + 2]);
  }
  for (i = 0; i < VM_BOX_TRIANGLES; ++i) {
    fprintf(f, "f %u %u %u\n", (unsigned)t[3 * i] + 1, (unsigned)t[3 * i + 1] + 1,
            (unsigned)t[3 * i + 2] + 1);
  }
  return fclose(f) == 0;
}

/* VM_SCENE_FILE_CONFINE_MESHES: absolute paths, `..` and a link leaving the scene's directory
 * are refused naming the JSON path and the mesh path; a relative path into a subdirectory is
 * read; without the flag every path is read. */
static void test_confined_meshes(void) {
  char root[1200], sub[1300], part[1400], outside[1300], link[1300], scene[1300], up[1400];
  char text[2048];
  const char *keys = "\"keys\": [{\"translation\": [0, -5, 0]}, {\"translation\": [2, -5, 0]}]";
  struct {
    const char *mesh;
    const char *needle;
  } refused[3];
  vm_scene_file *f = NULL;
  vm_body *body = NULL;
  int i;

  temp_path(root, sizeof root, "confine");
  snprintf(sub, sizeof sub, "%s/sub", root);
  snprintf(part, sizeof part, "%s/part.obj", sub);
  snprintf(outside, sizeof outside, "%s_outside.obj", root);
  snprintf(link, sizeof link, "%s/escape.obj", root);
  snprintf(scene, sizeof scene, "%s/scene.json", root);
  CHECK(mkdir(root, 0700) == 0 && mkdir(sub, 0700) == 0);
  CHECK(write_box_obj(part) && write_box_obj(outside));
  CHECK(symlink(outside, link) == 0);

  refused[0].mesh = part; /* absolute, although inside */
  refused[0].needle = "is absolute";
  snprintf(up, sizeof up, "../%s", strrchr(outside, '/') + 1);
  refused[1].mesh = up;
  refused[1].needle = "has a \"..\" component";
  refused[2].mesh = "escape.obj";
  refused[2].needle = "outside the scene file's directory";
  for (i = 0; i < 3; ++i) {
    char name[1500];
    snprintf(text, sizeof text, "{\"body\": {\"mesh\": \"%s\"}, %s}", refused[i].mesh, keys);
    CHECK(write_text(scene, text));
    f = (vm_scene_file *)&i;
    CHECK(vm_scene_file_load_ex(scene, VM_SCENE_FILE_CONFINE_MESHES, &f) ==
          VM_ERR_INVALID_ARGUMENT);
    CHECK(f == NULL);
    snprintf(name, sizeof name, "%s: body.mesh: ", scene);
    CHECK(message_has(name) && message_has(refused[i].needle));
    CHECK(message_has(refused[i].mesh));
    /* From memory, named by the same path: the same rules. */
    CHECK(vm_scene_file_parse_ex(text, scene, VM_SCENE_FILE_CONFINE_MESHES, &f) ==
          VM_ERR_INVALID_ARGUMENT);
    CHECK(f == NULL && message_has(refused[i].needle));
    /* Without the flag the mesh is read. */
    CHECK_OK(vm_scene_file_load_ex(scene, 0, &f));
    CHECK_OK(vm_scene_file_body(f, &body));
    vm_body_free(body);
    body = NULL;
    vm_scene_file_free(f);
    f = NULL;
  }
  /* The escaping link's message names where it leads. */
  CHECK(vm_scene_file_load_ex(scene, VM_SCENE_FILE_CONFINE_MESHES, &f) == VM_ERR_INVALID_ARGUMENT);
  CHECK(message_has("confine_outside.obj"));
  /* Allowed: a relative path into a subdirectory. */
  snprintf(text, sizeof text, "{\"body\": {\"mesh\": \"sub/part.obj\"}, %s}", keys);
  CHECK(write_text(scene, text));
  CHECK_OK(vm_scene_file_load_ex(scene, VM_SCENE_FILE_CONFINE_MESHES, &f));
  if (f != NULL) {
    vm_motion *m = NULL;
    vm_mass_properties props;
    CHECK_OK(vm_scene_file_body(f, &body));
    memset(&props, 0, sizeof props);
    props.struct_size = sizeof props;
    CHECK_OK(vm_body_mass_properties(body, &props));
    CHECK_NEAR(props.mass, 0.24, 1e-12);
    CHECK_OK(vm_scene_file_solve(f, NULL, &m));
    vm_motion_free(m);
    vm_body_free(body);
    vm_scene_file_free(f);
  }
  /* An unknown flag bit. */
  f = (vm_scene_file *)&i;
  CHECK(vm_scene_file_load_ex(scene, 2, &f) == VM_ERR_INVALID_ARGUMENT);
  CHECK(f == NULL && message_has("flags"));
  remove(scene);
  remove(link);
  remove(part);
  remove(outside);
  rmdir(sub);
  rmdir(root);
}

int main(int argc, char **argv) {
  if (argc != 3) {
    fprintf(stderr, "usage: scene_file <examples/scenes directory> <temporary directory>\n");
    return 2;
  }
  snprintf(scenes, sizeof scenes, "%s", argv[1]);
  snprintf(dir, sizeof dir, "%s", argv[2]);
  test_pillars();
  test_cyclic();
  test_errors();
  test_confined_meshes();
  return vm_test_finish("scene_file");
}
