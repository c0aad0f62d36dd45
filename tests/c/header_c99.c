/*
 * Header compile test (C99, -Wall -Wextra -Werror -pedantic): varmotion.h compiles alone,
 * twice in a row (include guard), and vm_pose has the layout of 7 doubles the ABI promises.
 * C99 has no _Static_assert, so the checks are array types whose size is -1 when they fail.
 */
#include "varmotion.h"
#include "varmotion.h"

#include <stddef.h>
#include <stdio.h>

#define VM_STATIC_ASSERT(cond, name) typedef char vm_static_assert_##name[(cond) ? 1 : -1]

VM_STATIC_ASSERT(sizeof(vm_pose) == 7 * sizeof(double), pose_size);
VM_STATIC_ASSERT(offsetof(vm_pose, rotation) == 0, pose_rotation_offset);
VM_STATIC_ASSERT(offsetof(vm_pose, translation) == 4 * sizeof(double), pose_translation_offset);
VM_STATIC_ASSERT(sizeof(((vm_pose *)0)->rotation) == 4 * sizeof(double), pose_rotation_size);
VM_STATIC_ASSERT(sizeof(((vm_pose *)0)->translation) == 3 * sizeof(double),
                 pose_translation_size);
/* Growing structs start with their uint32_t struct_size. */
VM_STATIC_ASSERT(offsetof(vm_mass_properties, struct_size) == 0, props_struct_size);
VM_STATIC_ASSERT(offsetof(vm_report, struct_size) == 0, report_struct_size);
VM_STATIC_ASSERT(offsetof(vm_progress, struct_size) == 0, progress_struct_size);
VM_STATIC_ASSERT(sizeof(vm_status) == 4, status_size);

/* The offsets of every field of ABI version 1. Growing structs only ever get fields appended
 * (which keeps these offsets); moving or changing a field bumps VM_ABI_VERSION, and then this
 * table must be updated with it. */
#if VM_ABI_VERSION == 1
#define VM_CHECK_OFFSET(type, field, offset) \
  VM_STATIC_ASSERT(offsetof(type, field) == (offset), type##_##field)
VM_CHECK_OFFSET(vm_mass_properties, reserved, 4);
VM_CHECK_OFFSET(vm_mass_properties, mass, 8);
VM_CHECK_OFFSET(vm_mass_properties, barycenter, 16);
VM_CHECK_OFFSET(vm_mass_properties, second_moments, 40);
VM_CHECK_OFFSET(vm_mass_properties, principal_inertia, 64);
VM_CHECK_OFFSET(vm_mass_properties, principal_frame, 88);
VM_CHECK_OFFSET(vm_mass_properties, bounding_radius, 120);
VM_CHECK_OFFSET(vm_mass_properties, metric_weights, 128);
VM_CHECK_OFFSET(vm_progress, iteration, 4);
VM_CHECK_OFFSET(vm_progress, max_iterations, 8);
VM_CHECK_OFFSET(vm_progress, reserved, 12);
VM_CHECK_OFFSET(vm_progress, energy, 16);
VM_CHECK_OFFSET(vm_progress, residual, 24);
VM_CHECK_OFFSET(vm_report, method, 4);
VM_CHECK_OFFSET(vm_report, energy, 8);
VM_CHECK_OFFSET(vm_report, curve_scheme, 12);
VM_CHECK_OFFSET(vm_report, iterations, 16);
VM_CHECK_OFFSET(vm_report, converged, 20);
VM_CHECK_OFFSET(vm_report, energy_initial, 24);
VM_CHECK_OFFSET(vm_report, energy_final, 32);
VM_CHECK_OFFSET(vm_report, energy_affine, 40);
VM_CHECK_OFFSET(vm_report, residual, 48);
VM_CHECK_OFFSET(vm_report, min_clearance, 56);
VM_CHECK_OFFSET(vm_report, certified, 64);
VM_CHECK_OFFSET(vm_report, medial_axis_fallbacks, 68);
VM_CHECK_OFFSET(vm_report, seconds, 72);
VM_CHECK_OFFSET(vm_report, backtracks, 80);
VM_CHECK_OFFSET(vm_report, keys_interpolated, 84);
VM_CHECK_OFFSET(vm_report, residual_floor, 88);
#endif

/* Limits and defaults are usable in constant expressions. */
VM_STATIC_ASSERT(VM_MAX_SAMPLE_COUNT >= 2 && VM_DEFAULT_SAMPLES_PER_INTERVAL >= 2 &&
                     VM_DEFAULT_MAX_ITERATIONS >= 1,
                 limits_and_defaults);
/* The status values are part of the ABI (append-only). */
VM_STATIC_ASSERT(VM_OK == 0 && VM_ERR_NULL == 1 && VM_ERR_INVALID_ARGUMENT == 2 &&
                     VM_ERR_INVALID_MESH == 3 && VM_ERR_KEY_COLLISION == 4 &&
                     VM_ERR_INFEASIBLE == 5 && VM_ERR_CANCELLED == 6 &&
                     VM_ERR_BUFFER_TOO_SMALL == 7 && VM_ERR_UNSUPPORTED == 8 &&
                     VM_ERR_LIMIT == 9 && VM_ERR_INTERNAL == 10,
                 status_values);
VM_STATIC_ASSERT(VM_ENERGY_E1 == 1 && VM_ENERGY_E2 == 2 && VM_ENERGY_TENSION == 3 &&
                     VM_ENERGY_E3 == 4 && VM_ENERGY_SMOOTHING == 5,
                 energy_values);
VM_STATIC_ASSERT(VM_METHOD_AUTO == 0 && VM_METHOD_CMD == 1 && VM_METHOD_VMD == 2 &&
                     VM_METHOD_ENCLOSING_BALL == 3 && VM_METHOD_FULL_SHAPE == 4,
                 method_values);
VM_STATIC_ASSERT(VM_SCHEME_CUBIC == 0, scheme_values);

/* The callback type accepts a plain C function of the documented signature. */
static int32_t never_cancel(void *user_data, const vm_progress *progress) {
  (void)user_data;
  (void)progress;
  return 0;
}

int main(void) {
  vm_progress_fn fn = never_cancel;
  printf("header_c99: varmotion.h compiles as C99 (vm_pose is %u bytes), library %s\n",
         (unsigned)sizeof(vm_pose), vm_version());
  return fn(NULL, NULL) == 0 ? 0 : 1;
}
