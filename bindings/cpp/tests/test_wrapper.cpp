// Tests of varmotion.hpp: RAII handles, move semantics, exceptions carrying the status and
// message, a solve whose keys are interpolated, a point path around a box (its certified
// spline sampled and checked against a point-box distance computed here) and scene files
// (an in-memory document solved by the enclosing ball, its errors; argv[1]: the shipped
// scenes directory, whose pillars.json is loaded), and curves on the unit sphere (E1: the
// great-circle arc at constant speed; smoothing keeps its fixed points).
#include <varmotion.hpp>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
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

// Signed distance from p to the axis-aligned box with half extents h about c.
static double box_distance(const double* p, const double* h, const double* c) {
  double outside = 0.0, inside = -1e300;
  for (int j = 0; j < 3; ++j) {
    double q = std::fabs(p[j] - c[j]) - h[j];
    if (q > 0) outside += q * q;
    inside = std::fmax(inside, q);
  }
  return std::sqrt(outside) + std::fmin(inside, 0.0);
}

static void check_path(const varmotion::Scene& scene, const double* half, const double* center) {
  // Key points on both sides of the box (at the origin): the straight path runs through it.
  const std::vector<double> keys = {-2, 0, 0, 2, 0.05, 0};
  varmotion::Config config;
  config.clearance(0.1).sample_count(61);
  varmotion::Path path = varmotion::plan_path(keys, config, &scene);
  CHECK(path.size() == 61);
  const std::vector<double> pts = path.points();
  const std::vector<double> t = path.times();
  const std::vector<std::size_t> k = path.key_indices();
  CHECK(k.size() == 2 && k.front() == 0 && k.back() == 60);
  for (std::size_t i = 0; i < k.size(); ++i) {
    for (int j = 0; j < 3; ++j) CHECK(pts[3 * k[i] + j] == keys[3 * i + j]);
  }
  const vm_plan_report r = path.report();
  CHECK(r.certified == 1 && r.certified_clearance >= 0.1 - 1e-12);
  CHECK(r.geodesic_intervals == 1 && r.iterations > 0);  // the box was in the way
  // The certified spline: the points at their times, the clearance between them.
  double worst = 1e300;
  for (std::size_t i = 0; i + 1 < t.size(); ++i) {
    const std::array<double, 3> at = path.sample(t[i]);
    for (int j = 0; j < 3; ++j) CHECK(at[j] == pts[3 * i + j]);
    for (int s = 1; s < 10; ++s) {
      const std::array<double, 3> p = path.sample(t[i] + (t[i + 1] - t[i]) * s / 10.0);
      worst = std::fmin(worst, box_distance(p.data(), half, center));
    }
  }
  CHECK(worst >= 0.1 - 1e-9);
  try {
    (void)path.sample(path.time_range().second + 1.0);
    CHECK(false);
  } catch (const varmotion::Error& e) {
    CHECK(e.status() == VM_ERR_INVALID_ARGUMENT);
  }
  // Wrong counts are caught before the C call reads past the arrays.
  try {
    (void)varmotion::plan_path({0, 0, 0, 1, 1}, config, &scene);
    CHECK(false);
  } catch (const varmotion::Error& e) {
    CHECK(e.status() == VM_ERR_INVALID_ARGUMENT);
  }
  std::vector<double> three = {0.0, 1.0, 2.0};
  try {
    (void)varmotion::plan_path(keys, config, &scene, &three);
    CHECK(false);
  } catch (const varmotion::Error& e) {
    CHECK(e.status() == VM_ERR_INVALID_ARGUMENT);
  }
}

static void check_scene_file(const char* scenes) {
  // A plank between two keys on both sides of a pillar, solved by the enclosing ball.
  const std::string doc = R"({
    "version": 1,
    "body": {"box": {"size": [1.0, 0.2, 0.2]}},
    "obstacles": [{"box": {"size": [0.4, 0.4, 2.0], "center": [0, 0, 0]}}],
    "keys": [{"translation": [-2, 0, 0]}, {"translation": [2, 0.1, 0]}],
    "method": "enclosing_ball",
    "clearance": 0.05,
    "samples": 41
  })";
  varmotion::SceneFile file = varmotion::SceneFile::parse(doc, "plank.json");
  const vm_solve_settings st = file.settings();
  CHECK(st.method == VM_METHOD_ENCLOSING_BALL && st.energy == VM_ENERGY_E2);
  CHECK(st.clearance == 0.05 && st.sample_count == 41 && st.obstacle_count == 1);
  CHECK(st.cyclic == 0 && st.has_times == 0 && file.key_times().empty());
  const std::vector<vm_pose> keys = file.keys();
  CHECK(keys.size() == 2 && keys[1].translation[1] == 0.1 && keys[0].rotation[0] == 1.0);
  varmotion::Motion motion = file.solve();
  const vm_report r = motion.report();
  CHECK(r.method == VM_METHOD_ENCLOSING_BALL && r.certified == 1);
  CHECK(r.certified_clearance >= 0.05 - 1e-12 && motion.size() == 41);
  // The same through the handles it gives: body, obstacles, config, keys.
  varmotion::Body body = file.body();
  varmotion::Scene scene = file.scene();
  varmotion::Config config = file.config();
  varmotion::Motion again = varmotion::solve(body, keys, config, &scene);
  const std::vector<vm_pose> a = motion.poses(), b = again.poses();
  CHECK(a.size() == b.size());
  for (std::size_t i = 0; i < a.size() && i < b.size(); ++i) {
    for (int j = 0; j < 3; ++j) CHECK(a[i].translation[j] == b[i].translation[j]);
  }
  for (const vm_pose& p : a) CHECK(scene.distance(body, p) >= 0.05 - 1e-9);
  // Errors carry the reader's message: the JSON path of a bad value.
  try {
    (void)varmotion::SceneFile::parse(R"({"version": 1, "body": {"box": {"size": [1, -1, 1]}},
      "keys": [{"translation": [0, 0, 0]}, {"translation": [1, 0, 0]}]})",
                                      "bad.json");
    CHECK(false);
  } catch (const varmotion::Error& e) {
    CHECK(e.status() == VM_ERR_INVALID_ARGUMENT);
    CHECK(std::string(e.what()).find("body.box.size") != std::string::npos);
  }
  try {
    (void)varmotion::SceneFile::load("/nonexistent/scene.json");
    CHECK(false);
  } catch (const varmotion::Error& e) {
    CHECK(e.status() == VM_ERR_INVALID_ARGUMENT);
  }
  if (scenes != nullptr) {
    varmotion::SceneFile pillars = varmotion::SceneFile::load(std::string(scenes) + "/pillars.json");
    CHECK(pillars.settings().obstacle_count == 5 && pillars.keys().size() == 2);
    CHECK(pillars.scene().obstacle_count() == 5);
  }
}

static void check_surface_curve() {
  // E1 on the unit sphere through two points: the great-circle arc at constant speed.
  varmotion::Surface sphere = varmotion::Surface::sphere({0, 0, 0}, 1.0);
  const std::array<double, 3> p = sphere.project({0, 0, 3});
  CHECK(p[0] == 0 && p[1] == 0 && std::fabs(p[2] - 1.0) < 1e-15);
  varmotion::Config config;
  config.energy(VM_ENERGY_E1).sample_count(21).iterations(500, 1e-12);
  const double c = std::sqrt(0.5);
  const std::vector<double> ends = {1, 0, 0, c, c, 0};
  varmotion::Curve arc = varmotion::curve_on_surface(sphere, ends, config);
  CHECK(arc.size() == 21 && arc.report().converged == 1);
  const std::vector<double> pts = arc.points();
  const std::vector<std::size_t> k = arc.key_indices();
  CHECK(k.size() == 2 && k[0] == 0 && k[1] == 20);
  for (std::size_t i = 0; i < arc.size(); ++i) {
    const double* x = &pts[3 * i];
    const double angle = std::atan2(x[1], x[0]);  // along the equator, evenly (pi/4 / 20)
    CHECK(std::fabs(std::sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]) - 1.0) < 1e-12);
    CHECK(std::fabs(x[2]) < 1e-9 && std::fabs(angle - 0.7853981633974483 * i / 20.0) < 1e-6);
  }
  // Smoothing keeps the fixed points and stays on the surface.
  std::vector<bool> fixed(arc.size(), false);
  fixed.front() = fixed.back() = true;
  varmotion::Config sm;
  sm.energy(VM_ENERGY_E2).iterations(3, 0.0);
  varmotion::Curve smooth = varmotion::smooth_curve(sphere, pts, fixed, sm);
  const std::vector<double> sp = smooth.points();
  for (int j = 0; j < 3; ++j) CHECK(sp[j] == pts[j] && sp[60 + j] == pts[60 + j]);
  try {
    (void)varmotion::curve_on_surface(sphere, {1, 0, 0, 0, 0, 2}, config);  // off the sphere
    CHECK(false);
  } catch (const varmotion::Error& e) {
    CHECK(e.status() == VM_ERR_INVALID_ARGUMENT);
  }
}

int main(int argc, char** argv) {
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

  // glTF export: a binary glTF file (magic "glTF", version 2).
  motion.write_gltf("cpp_wrapper_motion.glb", nullptr, VM_GLTF_GHOST_KEYS);
  if (std::FILE* glb = std::fopen("cpp_wrapper_motion.glb", "rb")) {
    unsigned char head[8] = {0};
    CHECK(std::fread(head, 1, 8, glb) == 8);
    std::fclose(glb);
    CHECK(std::memcmp(head, "glTF", 4) == 0 && head[4] == 2);
    std::remove("cpp_wrapper_motion.glb");
  } else {
    CHECK(false);
  }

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

  // The closest points and normal, a point distance, both against the box computed here.
  const vm_distance_result info = scene.distance_info(body, apart);
  CHECK(info.exact == 1 && info.obstacle == 0 && std::fabs(info.signed_distance - 2.0) < 1e-12);
  CHECK(std::fabs(info.normal[0] - 1.0) < 1e-12);
  CHECK(std::fabs(info.point_on_body[0] - 2.5) < 1e-12 && std::fabs(info.point_on_obstacle[0] - 0.5) < 1e-12);
  const vm_distance_result early = scene.distance_info(body, apart, 1.0);
  CHECK(early.exact == 0 && early.signed_distance >= 1.0);
  const vm_point_distance pd = scene.point_distance({0, 1.25, 0});
  CHECK(std::fabs(pd.signed_distance - 1.0) < 1e-12 && std::fabs(pd.gradient[1] - 1.0) < 1e-12);

  const double half[3] = {0.5, 0.25, 0.125}, center[3] = {0, 0, 0};
  check_path(scene, half, center);
  check_scene_file(argc > 1 ? argv[1] : nullptr);
  check_surface_curve();

  std::printf("%s (%d failures)\n", failures ? "FAILED" : "all C++ wrapper checks passed", failures);
  return failures ? 1 : 0;
}
