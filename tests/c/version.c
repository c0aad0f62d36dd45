/*
 * Version test: the header's VM_ABI_VERSION and VM_VERSION_* macros agree with what the
 * library reports at run time and with Cargo.toml's version (passed in by CMake as
 * VM_TEST_CARGO_VERSION). Linked once against the shared and once against the static library.
 */
#include <stdio.h>
#include <string.h>

#include "vm_test.h"

#ifndef VM_TEST_CARGO_VERSION
#error "VM_TEST_CARGO_VERSION must be defined by the build"
#endif

int main(void) {
  const char *runtime = vm_version();
  char expected[64];
  unsigned major = 0, minor = 0, patch = 0;
  int n = 0;

  CHECK(runtime != NULL);
  if (runtime == NULL) {
    return vm_test_finish("version");
  }
  printf("header: ABI %d, version %d.%d.%d (number %d)\n", VM_ABI_VERSION, VM_VERSION_MAJOR,
         VM_VERSION_MINOR, VM_VERSION_PATCH, VM_VERSION_NUMBER);
  printf("library: ABI %u, version \"%s\"; Cargo.toml: \"%s\"\n", (unsigned)vm_abi_version(),
         runtime, VM_TEST_CARGO_VERSION);

  CHECK(vm_abi_version() == VM_ABI_VERSION);
  CHECK(sscanf(runtime, "%u.%u.%u%n", &major, &minor, &patch, &n) == 3);
  CHECK(major == VM_VERSION_MAJOR);
  CHECK(minor == VM_VERSION_MINOR);
  CHECK(patch == VM_VERSION_PATCH);
  CHECK(VM_VERSION_NUMBER == VM_VERSION_MAJOR * 10000 + VM_VERSION_MINOR * 100 + VM_VERSION_PATCH);
  /* The run-time string is exactly MAJOR.MINOR.PATCH (plus an optional pre-release tag). */
  snprintf(expected, sizeof expected, "%d.%d.%d", VM_VERSION_MAJOR, VM_VERSION_MINOR,
           VM_VERSION_PATCH);
  CHECK(strncmp(runtime, expected, strlen(expected)) == 0);
  CHECK(runtime[n] == '\0' || runtime[n] == '-');
  CHECK(strcmp(runtime, VM_TEST_CARGO_VERSION) == 0);
  return vm_test_finish("version");
}
