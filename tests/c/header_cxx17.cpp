// Header compile test (C++17, -Wall -Wextra -Werror -pedantic): varmotion.h compiles alone
// in C++, twice in a row, with C linkage, and vm_pose has the layout of 7 doubles.
#include "varmotion.h"
#include "varmotion.h"

#include <cstddef>
#include <cstdio>
#include <type_traits>

static_assert(sizeof(vm_pose) == 7 * sizeof(double), "vm_pose is 7 doubles");
static_assert(offsetof(vm_pose, rotation) == 0, "rotation comes first");
static_assert(offsetof(vm_pose, translation) == 4 * sizeof(double), "then translation");
static_assert(sizeof(vm_pose::rotation) == 4 * sizeof(double), "rotation is w, x, y, z");
static_assert(sizeof(vm_pose::translation) == 3 * sizeof(double), "translation is x, y, z");
static_assert(std::is_standard_layout<vm_pose>::value && std::is_trivial<vm_pose>::value,
              "vm_pose is a plain C struct");
static_assert(std::is_trivial<vm_report>::value && std::is_trivial<vm_mass_properties>::value &&
                  std::is_trivial<vm_progress>::value,
              "growing structs are plain C structs");
static_assert(offsetof(vm_report, struct_size) == 0, "growing structs start with struct_size");
static_assert(offsetof(vm_mass_properties, struct_size) == 0, "");
static_assert(offsetof(vm_progress, struct_size) == 0, "");
static_assert(std::is_same<vm_status, int32_t>::value, "vm_status is int32_t");
static_assert(std::is_same<decltype(&vm_solve),
                           vm_status (*)(const vm_body *, const vm_scene *, const vm_pose *,
                                         const double *, size_t, const vm_config *,
                                         vm_motion **)>::value,
              "vm_solve signature");

// A capture-less lambda converts to the C callback type.
static const vm_progress_fn kCallback = [](void *, const vm_progress *) -> int32_t { return 0; };

int main() {
  std::printf("header_cxx17: varmotion.h compiles as C++17, library %s\n", vm_version());
  return kCallback(nullptr, nullptr);
}
