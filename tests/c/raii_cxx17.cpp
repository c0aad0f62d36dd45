// C++17 use of the C ABI: RAII ownership with std::unique_ptr and custom deleters, concurrent
// solves sharing one const body and config (allowed by the header's thread-safety rules), and
// the thread-local error message (a failure on one thread is invisible on another).
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "vm_test.h"

namespace {

struct BodyDeleter {
  void operator()(vm_body *p) const noexcept { vm_body_free(p); }
};
struct ConfigDeleter {
  void operator()(vm_config *p) const noexcept { vm_config_free(p); }
};
struct MotionDeleter {
  void operator()(vm_motion *p) const noexcept { vm_motion_free(p); }
};
struct SceneDeleter {
  void operator()(vm_scene *p) const noexcept { vm_scene_free(p); }
};
using Body = std::unique_ptr<vm_body, BodyDeleter>;
using Config = std::unique_ptr<vm_config, ConfigDeleter>;
using Motion = std::unique_ptr<vm_motion, MotionDeleter>;
using Scene = std::unique_ptr<vm_scene, SceneDeleter>;

// Adapts a C out-handle parameter to a unique_ptr: `vm_x_new(OutPtr(p))` resets p on return.
template <typename Ptr>
class OutPtr {
 public:
  explicit OutPtr(Ptr &owner) : owner_(owner) {}
  OutPtr(const OutPtr &) = delete;
  OutPtr &operator=(const OutPtr &) = delete;
  ~OutPtr() { owner_.reset(raw_); }
  operator typename Ptr::pointer *() { return &raw_; }

 private:
  Ptr &owner_;
  typename Ptr::pointer raw_ = nullptr;
};

Body make_body() {
  double v[3 * VM_BOX_VERTICES];
  uint32_t t[3 * VM_BOX_TRIANGLES];
  const double c[3] = {0.0, 0.0, 0.0};
  vm_test_box(0.5, 1.0, 1.5, c, v, t);
  Body body;
  CHECK_OK(vm_body_from_mesh(v, VM_BOX_VERTICES, t, VM_BOX_TRIANGLES, OutPtr<Body>(body)));
  CHECK(body != nullptr);
  return body;
}

std::vector<vm_pose> motion_poses(const vm_motion *m) {
  size_t n = 0;
  CHECK_OK(vm_motion_pose_count(m, &n));
  std::vector<vm_pose> poses(n);
  CHECK_OK(vm_motion_poses(m, poses.data(), poses.size()));
  return poses;
}

}  // namespace

int main() {
  const Body body = make_body();
  vm_pose keys[VM_TEST_KEYS];
  vm_test_keys(keys);
  const double times[VM_TEST_KEYS] = {0.0, 1.0, 2.0, 3.0, 4.0};

  Config config;
  CHECK_OK(vm_config_new(OutPtr<Config>(config)));
  CHECK_OK(vm_config_set_method(config.get(), VM_METHOD_VMD));
  CHECK_OK(vm_config_set_sample_count(config.get(), 41));
  CHECK_OK(vm_config_set_iterations(config.get(), 40, 1e-9));
  if (!body || !config) {
    return vm_test_finish("raii_cxx17");
  }

  // A failed constructor leaves the unique_ptr empty.
  {
    Body bad;
    const double nan_vertices[12] = {NAN, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1};
    const uint32_t tet[12] = {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3};
    CHECK(vm_body_from_mesh(nan_vertices, 4, tet, 4, OutPtr<Body>(bad)) == VM_ERR_INVALID_MESH);
    CHECK(!bad);
  }

  // The reference motion, solved on this thread.
  Motion reference;
  CHECK_OK(vm_solve(body.get(), nullptr, keys, times, VM_TEST_KEYS, config.get(),
                    OutPtr<Motion>(reference)));
  if (!reference) {
    return vm_test_finish("raii_cxx17");
  }
  const std::vector<vm_pose> expected = motion_poses(reference.get());

  // Concurrent solves with the same const body and config give the same motion. Each thread
  // also provokes an error of its own and checks that its message is its own.
  constexpr int kThreads = 3;
  std::atomic<int> mismatches{0}, failures{0}, bad_messages{0};
  std::vector<std::thread> threads;
  for (int i = 0; i < kThreads; ++i) {
    threads.emplace_back([&, i] {
      Motion m;
      // (OutPtr fills m at the end of the full expression, so test m separately.)
      const vm_status status = vm_solve(body.get(), nullptr, keys, times, VM_TEST_KEYS,
                                        config.get(), OutPtr<Motion>(m));
      if (status != VM_OK || !m) {
        ++failures;
        return;
      }
      size_t n = 0;
      vm_motion_pose_count(m.get(), &n);
      std::vector<vm_pose> poses(n);
      if (n != expected.size() || vm_motion_poses(m.get(), poses.data(), n) != VM_OK ||
          std::memcmp(poses.data(), expected.data(), n * sizeof(vm_pose)) != 0) {
        ++mismatches;
      }
      // Thread-local messages: a different bad value on each thread.
      const std::string needle = "clearance = -" + std::to_string(i + 1);
      Config local;
      vm_config_new(OutPtr<Config>(local));
      if (vm_config_set_clearance(local.get(), -(i + 1.0)) != VM_ERR_INVALID_ARGUMENT) {
        ++failures;
      }
      std::this_thread::yield();
      if (std::string(vm_last_error_message()).find(needle) == std::string::npos) {
        ++bad_messages;
      }
    });
  }
  // Meanwhile this thread succeeds: its message stays empty whatever the others do.
  size_t count = 0;
  CHECK_OK(vm_motion_pose_count(reference.get(), &count));
  for (auto &t : threads) {
    t.join();
  }
  CHECK(std::strcmp(vm_last_error_message(), "") == 0);
  CHECK(failures == 0);
  CHECK(mismatches == 0);
  CHECK(bad_messages == 0);
  std::printf("ok   %d concurrent solves on shared const handles: %d mismatches, %d failures, "
              "%d foreign messages\n",
              kThreads, mismatches.load(), failures.load(), bad_messages.load());

  // Handles can be moved between threads: free a motion on another thread.
  {
    Motion m;
    CHECK_OK(vm_solve(body.get(), nullptr, keys, times, VM_TEST_KEYS, config.get(),
                      OutPtr<Motion>(m)));
    std::thread([owned = std::move(m)]() mutable { owned.reset(); }).join();
  }

  // A scene owned by RAII with a far obstacle: the unconstrained motion keeps clear of it,
  // and concurrent distance queries on the shared const scene and body agree.
  {
    Scene scene;
    CHECK_OK(vm_scene_new(OutPtr<Scene>(scene)));
    double v[3 * VM_BOX_VERTICES];
    uint32_t t[3 * VM_BOX_TRIANGLES];
    const double c[3] = {0.0, 20.0, 0.0};
    vm_test_box(1.0, 1.0, 1.0, c, v, t);
    CHECK_OK(vm_scene_add_obstacle(scene.get(), v, VM_BOX_VERTICES, t, VM_BOX_TRIANGLES,
                                   nullptr));
    Motion m;
    CHECK_OK(vm_solve(body.get(), scene.get(), keys, times, VM_TEST_KEYS, config.get(),
                      OutPtr<Motion>(m)));
    CHECK(m != nullptr);
    vm_report report{};
    report.struct_size = sizeof report;
    CHECK_OK(vm_motion_report(m.get(), &report));
    CHECK(report.min_clearance > 10.0 && std::isfinite(report.min_clearance));
    CHECK(report.certified == 1);
    CHECK(report.certified_clearance >= 0.0 && report.certified_clearance <= report.min_clearance);

    std::vector<double> reference_d(VM_TEST_KEYS);
    for (int k = 0; k < VM_TEST_KEYS; ++k) {
      CHECK_OK(vm_scene_distance(scene.get(), body.get(), &keys[k], &reference_d[k]));
    }
    std::atomic<int> differ{0};
    std::vector<std::thread> queries;
    for (int i = 0; i < kThreads; ++i) {
      queries.emplace_back([&] {
        for (int rep = 0; rep < 20; ++rep) {
          for (int k = 0; k < VM_TEST_KEYS; ++k) {
            double d = 0.0;
            if (vm_scene_distance(scene.get(), body.get(), &keys[k], &d) != VM_OK ||
                d != reference_d[k]) {
              ++differ;
            }
          }
        }
      });
    }
    for (auto &q : queries) {
      q.join();
    }
    CHECK(differ == 0);
    std::printf("ok   %d threads querying one const scene: %d differing distances\n", kThreads,
                differ.load());

    // An obstacle across the path between keys 0 and 1 (0.9 from both): VMD, asked for
    // explicitly, does not avoid obstacles.
    const double across[3] = {1.5, 0.5, 0.0};
    vm_test_box(0.1, 0.1, 0.1, across, v, t);
    CHECK_OK(vm_scene_add_obstacle(scene.get(), v, VM_BOX_VERTICES, t, VM_BOX_TRIANGLES,
                                   nullptr));
    Motion blocked;
    const vm_status s = vm_solve(body.get(), scene.get(), keys, times, VM_TEST_KEYS,
                                 config.get(), OutPtr<Motion>(blocked));
    CHECK(s == VM_ERR_INFEASIBLE);
    CHECK(!blocked);
  }
  std::printf("ok   RAII handles: %zu poses in the reference motion\n", expected.size());
  return vm_test_finish("raii_cxx17");
}
