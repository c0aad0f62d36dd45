/* Consumer of an installed varmotion: a solve through three keys. */
#include <stdio.h>
#include <varmotion.h>

int main(void) {
  const double pts[] = {0, 0, 0, 1, 0, 0, 0, 0.6, 0, 0, 0, 0.3, 0.2, 0.1, 0.1};
  const vm_pose keys[3] = {{{1, 0, 0, 0}, {0, 0, 0}}, {{0, 1, 0, 0}, {1, 1, 0}}, {{0, 0, 1, 0}, {2, 0, 1}}};
  vm_body *body = NULL;
  vm_config *cfg = NULL;
  vm_motion *motion = NULL;
  vm_report report = {0};
  if (vm_abi_version() != VM_ABI_VERSION || vm_body_from_points(pts, 5, NULL, &body) != VM_OK ||
      vm_config_new(&cfg) != VM_OK || vm_solve(body, NULL, keys, NULL, 3, cfg, &motion) != VM_OK) {
    fprintf(stderr, "consumer: %s\n", vm_last_error_message());
    return 1;
  }
  report.struct_size = sizeof report;
  vm_motion_report(motion, &report);
  printf("consumer: varmotion %s, E2 %.4f -> %.4f, converged %d\n", vm_version(),
         report.energy_initial, report.energy_final, report.converged);
  vm_motion_free(motion);
  vm_config_free(cfg);
  vm_body_free(body);
  return report.converged ? 0 : 1;
}
