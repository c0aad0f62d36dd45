/*
 * Solves a JSON scene file (docs/scene-format.md) from C, like the Rust `solve` example:
 * loads it, prints its settings and keys, solves it with the file's settings plus a progress
 * callback, prints the report and optionally writes the motion as a glTF animation.
 *
 *   scene_file SCENE.json [motion.glb]
 *
 * Build and run with the rest of the C tests:
 *   cmake -S . -B build && cmake --build build &&
 *   ./build/examples/c/scene_file examples/scenes/pillars.json motion.glb
 */
#include <stdio.h>
#include <stdlib.h>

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

/* Counts the optimiser's iterates; returning non-zero would cancel the solve. */
static int32_t progress(void *user_data, const vm_progress *p) {
  (void)p;
  ++*(unsigned *)user_data;
  return 0;
}

static const char *method_name(int32_t method) {
  switch (method) {
    case VM_METHOD_AUTO: return "auto";
    case VM_METHOD_CMD: return "CMD";
    case VM_METHOD_VMD: return "VMD";
    case VM_METHOD_ENCLOSING_BALL: return "enclosing ball";
    case VM_METHOD_FULL_SHAPE: return "full shape";
    default: return "?";
  }
}

int main(int argc, char **argv) {
  vm_scene_file *file = NULL;
  vm_config *config = NULL;
  vm_motion *motion = NULL;
  vm_scene *scene = NULL;
  vm_pose *keys = NULL;
  double *times = NULL;
  size_t key_count = 0, time_count = 0, i;
  unsigned iterates = 0;
  int ok = 0;
  vm_solve_settings settings = {.struct_size = sizeof(vm_solve_settings)};
  vm_report report = {.struct_size = sizeof(vm_report)};

  if (argc < 2 || argc > 3) {
    fprintf(stderr, "usage: scene_file SCENE.json [motion.glb]\n");
    return 2;
  }
  TRY(vm_scene_file_load(argv[1], &file));
  TRY(vm_scene_file_settings(file, &settings));
  TRY(vm_scene_file_key_count(file, &key_count));
  TRY(vm_scene_file_time_count(file, &time_count));
  keys = (vm_pose *)malloc(key_count * sizeof *keys);
  times = (double *)malloc((time_count > 0 ? time_count : 1) * sizeof *times);
  if (keys == NULL || times == NULL) {
    fprintf(stderr, "out of memory\n");
    goto done;
  }
  TRY(vm_scene_file_keys(file, keys, key_count));
  TRY(vm_scene_file_key_times(file, times, time_count));
  printf("%s: %zu keys, %u obstacles, method %s, energy %d, %s, clearance %g, %s\n", argv[1],
         key_count, settings.obstacle_count, method_name(settings.method), settings.energy,
         settings.cyclic ? "cyclic" : "open", settings.clearance,
         settings.has_times ? "key times given" : "chord-length times");
  for (i = 0; i < key_count; ++i) {
    printf("  key %zu: q = (%.4f, %.4f, %.4f, %.4f), t = (%g, %g, %g)", i, keys[i].rotation[0],
           keys[i].rotation[1], keys[i].rotation[2], keys[i].rotation[3],
           keys[i].translation[0], keys[i].translation[1], keys[i].translation[2]);
    if (time_count > 0) {
      printf(", time %g", times[i]);
    }
    printf("\n");
  }
  if (settings.cyclic && time_count > key_count) {
    printf("  back at key 0 at time %g\n", times[key_count]);
  }

  /* The file's settings with a progress callback; vm_scene_file_solve(file, NULL, ...) would
   * use the settings alone. The keys, times, body (vm_scene_file_body) and scene could equally
   * go to vm_solve. */
  TRY(vm_scene_file_config(file, &config));
  TRY(vm_config_set_progress(config, progress, &iterates));
  TRY(vm_scene_file_solve(file, config, &motion));
  TRY(vm_motion_report(motion, &report));
  printf("solved by %s: energy %.6g, %u iterations (%u progress reports), "
         "min clearance %.4f, certified %d (>= %.4f), %.3f s\n",
         method_name(report.method), report.energy_final, report.iterations, iterates, report.min_clearance,
         report.certified, report.certified_clearance, report.seconds);
  if (argc == 3) {
    TRY(vm_scene_file_scene(file, &scene));
    TRY(vm_motion_write_gltf(motion, scene, argv[2], VM_GLTF_GHOST_KEYS));
    printf("wrote %s\n", argv[2]);
  }
  ok = 1;
done:
  free(times);
  free(keys);
  vm_scene_free(scene);
  vm_motion_free(motion);
  vm_config_free(config);
  vm_scene_file_free(file);
  return ok ? 0 : 1;
}
