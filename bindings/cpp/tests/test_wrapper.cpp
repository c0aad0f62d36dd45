// Tests of varmotion.hpp: RAII handles, move semantics, exceptions carrying the status and
// message, and a solve whose keys are interpolated.
#include <varmotion.hpp>

#include <cmath>
#include <cstdio>
#include <type_traits>
#include <utility>
#include <vector>

static int failures = 0;
#define CHECK(cond)                                                   \
  do {                                                                \
    if (!(cond)) {                                                    \
      std::printf("FAIL %s:%d: %s\n", __FILE__, __LINE__, #cond);     \
      ++failures;                                                     \
    }                                                                 \
  } while (0)

static_assert(!std::is_copy_constructible<varmotion::Body>::value, "Body is move-only");
static_assert(std::is_nothrow_move_constructible<varmotion::Motion>::value, "Motion moves");

static void box(std::vector<double>& v, std::vector<std::uint32_t>& f) {
  v.clear();
  for (int i = 0; i < 8; ++i) {
    v.push_back((i & 1) ? 0.5 : -0.5);
    v.push_back((i & 2) ? 0.25 : -0.25);
    v.push_back((i & 4) ? 0.125 : -0.125);
  }
  f = {0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4,
       2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3, 7, 5};
}

int main() {
  std::vector<double> v;
  std::vector<std::uint32_t> f;
  box(v, f);
  varmotion::Body body = varmotion::Body::from_mesh(v, f);
  vm_mass_properties props = body.mass_properties();
  CHECK(std::fabs(props.mass - 0.125) < 1e-12);

  // Errors become exceptions with the status and the library's message.
  std::vector<std::uint32_t> open(f.begin(), f.end() - 3);
  try {
    (void)varmotion::Body::from_mesh(v, open);
    CHECK(false);
  } catch (const varmotion::Error& e) {
    CHECK(e.status() == VM_ERR_INVALID_MESH);
    CHECK(std::string(e.what()).find("open") != std::string::npos);
  }

  varmotion::Config config;
  config.energy(VM_ENERGY_E2).method(VM_METHOD_VMD).sample_count(101);
  try {
    config.energy(99);
    CHECK(false);
  } catch (const varmotion::Error& e) {
    CHECK(e.status() == VM_ERR_INVALID_ARGUMENT);
  }

  const double s = std::sqrt(0.5);
  std::vector<vm_pose> keys = {
      {{1, 0, 0, 0}, {0, 0, 0}},
      {{s, 0, 0, s}, {2, 1, 0}},
      {{0, 1, 0, 0}, {4, 0, 1}},
  };
  varmotion::Motion motion = varmotion::solve(body, keys, config);
  CHECK(motion.size() == 101);
  std::vector<vm_pose> poses = motion.poses();
  std::vector<std::size_t> k = motion.key_indices();
  CHECK(k.size() == 3);
  for (std::size_t i = 0; i < k.size(); ++i) {
    double dot = 0;
    for (int j = 0; j < 4; ++j) dot += poses[k[i]].rotation[j] * keys[i].rotation[j];
    CHECK(std::fabs(std::fabs(dot) - 1.0) < 1e-12);
    for (int j = 0; j < 3; ++j) CHECK(std::fabs(poses[k[i]].translation[j] - keys[i].translation[j]) < 1e-9);
  }
  vm_report r = motion.report();
  CHECK(r.converged == 1 && r.method == VM_METHOD_VMD && r.energy_final < r.energy_initial);
  std::pair<double, double> range = motion.time_range();
  vm_pose mid = motion.sample(0.5 * (range.first + range.second));
  CHECK(std::isfinite(mid.translation[0]));

  // Moving transfers ownership; the moved-from handle is empty and its destructor harmless.
  varmotion::Motion moved = std::move(motion);
  CHECK(moved.size() == 101);

  // Wrong number of times is caught before the C call reads past the array.
  std::vector<double> times = {0.0, 1.0};
  try {
    (void)varmotion::solve(body, keys, config, nullptr, &times);
    CHECK(false);
  } catch (const varmotion::Error& e) {
    CHECK(e.status() == VM_ERR_INVALID_ARGUMENT);
  }
  config.cyclic(true);
  std::vector<double> cyc = {0.0, 1.0, 2.0, 3.0};
  varmotion::Motion loop = varmotion::solve(body, keys, config, nullptr, &cyc);
  CHECK(loop.time_range().second == 3.0);

  // Other schemes and motion smoothing through the wrapper.
  varmotion::Config bs;
  bs.curve_scheme(VM_SCHEME_BSPLINE).bspline(2, VM_KNOTS_UNIFORM).method(VM_METHOD_CMD);
  varmotion::Motion approx = varmotion::solve(body, keys, bs);
  CHECK(approx.report().keys_interpolated == 0);
  std::vector<vm_pose> dense = moved.poses();
  std::vector<bool> fixed(dense.size(), false);
  fixed.front() = fixed.back() = fixed[50] = true;
  varmotion::Config sm;
  varmotion::Motion smooth = varmotion::smooth_motion(body, dense, fixed, sm);
  CHECK(smooth.size() == dense.size());
  std::vector<vm_pose> sp = smooth.poses();
  for (int j = 0; j < 3; ++j) CHECK(sp[50].translation[j] == dense[50].translation[j]);

  varmotion::Scene scene;
  CHECK(scene.add_obstacle(v, f) == 0);
  CHECK(scene.obstacle_count() == 1);
  // The body (a 1 x 0.5 x 0.25 box) 3 units along x from the same box: gap 2.
  vm_pose apart = {{1, 0, 0, 0}, {3, 0, 0}};
  CHECK(std::fabs(scene.distance(body, apart) - 2.0) < 1e-12);
  vm_pose overlap = {{1, 0, 0, 0}, {0.1, 0, 0}};
  CHECK(scene.distance(body, overlap) < 0);

  std::printf("%s (%d failures)\n", failures ? "FAILED" : "all C++ wrapper checks passed", failures);
  return failures ? 1 : 0;
}
