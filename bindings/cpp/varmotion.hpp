// varmotion.hpp — header-only C++17 RAII wrapper of the varmotion C ABI (varmotion.h).
//
//   #include <varmotion.hpp>
//   auto body = varmotion::Body::from_mesh(vertices, triangles);   // std::vector<double/uint32_t>
//   varmotion::Config config;
//   config.energy(VM_ENERGY_E2).method(VM_METHOD_VMD);
//   varmotion::Motion motion = varmotion::solve(body, keys, config);
//   for (const vm_pose& p : motion.poses()) { ... }
//   auto file = varmotion::SceneFile::load("examples/scenes/pillars.json");
//   varmotion::Motion solved = file.solve();                          // the file's settings
//   varmotion::Path path = varmotion::plan_path({-2, 0, 0, 2, 0, 0}, config, &scene);
//
// Handles are move-only and released by their destructors. Every failing call throws
// varmotion::Error, which carries the vm_status and the library's message. The wrapper adds no
// state of its own: the thread-safety rules of varmotion.h apply unchanged (const objects may
// be shared by concurrent solves).
#ifndef VARMOTION_HPP
#define VARMOTION_HPP

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "varmotion.h"

namespace varmotion {

/// A failed varmotion call: status() is the vm_status, what() the library's message.
class Error : public std::runtime_error {
 public:
  Error(vm_status status, const std::string& message)
      : std::runtime_error(std::string(vm_status_name(status)) + ": " + message), status_(status) {}
  vm_status status() const noexcept { return status_; }

 private:
  vm_status status_;
};

namespace detail {
/// Throws Error for a non-OK status, with the thread's last error message.
inline void check(vm_status status) {
  if (status != VM_OK) {
    throw Error(status, vm_last_error_message());
  }
}
/// Throws for `values` (times or parameters; nullptr: none given) whose count is not
/// `count`, or `count + 1` when `cyclic` (the closing value), before a C call reads them.
inline void check_count(const std::vector<double>* values, std::size_t count, bool cyclic,
                        const char* what, const char* of) {
  if (values && values->size() != count + (cyclic ? 1 : 0)) {
    throw Error(VM_ERR_INVALID_ARGUMENT,
                std::to_string(values->size()) + " " + what + " for " + std::to_string(count) +
                    " " + of + (cyclic ? " of a closed motion or curve (needs one more)" : ""));
  }
}
struct BodyDeleter {
  void operator()(vm_body* p) const noexcept { vm_body_free(p); }
};
struct SceneDeleter {
  void operator()(vm_scene* p) const noexcept { vm_scene_free(p); }
};
struct ConfigDeleter {
  void operator()(vm_config* p) const noexcept { vm_config_free(p); }
};
struct MotionDeleter {
  void operator()(vm_motion* p) const noexcept { vm_motion_free(p); }
};
struct PathDeleter {
  void operator()(vm_path* p) const noexcept { vm_path_free(p); }
};
struct SceneFileDeleter {
  void operator()(vm_scene_file* p) const noexcept { vm_scene_file_free(p); }
};
struct SurfaceDeleter {
  void operator()(vm_surface* p) const noexcept { vm_surface_free(p); }
};
struct CurveDeleter {
  void operator()(vm_curve* p) const noexcept { vm_curve_free(p); }
};
}  // namespace detail

class SceneFile;

/// A rigid body (vm_body): its mass distribution and the metric it induces.
class Body {
 public:
  /// From a closed triangle mesh: 3 doubles per vertex, 3 indices per triangle.
  static Body from_mesh(const std::vector<double>& vertices, const std::vector<std::uint32_t>& triangles) {
    if (vertices.size() % 3 != 0 || triangles.size() % 3 != 0) {
      throw Error(VM_ERR_INVALID_ARGUMENT, "vertices and triangles must hold multiples of 3 numbers");
    }
    vm_body* raw = nullptr;
    detail::check(vm_body_from_mesh(vertices.data(), vertices.size() / 3, triangles.data(),
                                    triangles.size() / 3, &raw));
    return Body(raw);
  }
  /// From a mesh file (OBJ, STL or PLY; vm_body_from_file).
  static Body from_file(const std::string& path) {
    vm_body* raw = nullptr;
    detail::check(vm_body_from_file(path.c_str(), &raw));
    return Body(raw);
  }
  /// From weighted sample points (3 doubles each); empty weights mean unit weights.
  static Body from_points(const std::vector<double>& points, const std::vector<double>& weights = {}) {
    if (points.size() % 3 != 0 || (!weights.empty() && weights.size() != points.size() / 3)) {
      throw Error(VM_ERR_INVALID_ARGUMENT, "points must hold 3 numbers per point and weights one per point");
    }
    vm_body* raw = nullptr;
    detail::check(vm_body_from_points(points.data(), points.size() / 3,
                                      weights.empty() ? nullptr : weights.data(), &raw));
    return Body(raw);
  }
  vm_mass_properties mass_properties() const {
    vm_mass_properties props{};
    props.struct_size = sizeof props;
    detail::check(vm_body_mass_properties(handle_.get(), &props));
    return props;
  }
  /// The closest rigid pose to an affine map (12 doubles: translation, then A column-major).
  vm_pose project(const double (&affine)[12], double* margin = nullptr) const {
    vm_pose pose{};
    detail::check(vm_body_project(handle_.get(), affine, &pose, margin));
    return pose;
  }
  const vm_body* get() const noexcept { return handle_.get(); }

 private:
  friend class SceneFile;
  explicit Body(vm_body* raw) : handle_(raw) {}
  std::unique_ptr<vm_body, detail::BodyDeleter> handle_;
};

/// A set of obstacles (vm_scene).
class Scene {
 public:
  Scene() {
    vm_scene* raw = nullptr;
    detail::check(vm_scene_new(&raw));
    handle_.reset(raw);
  }
  /// Adds a closed obstacle mesh and returns its id.
  std::uint32_t add_obstacle(const std::vector<double>& vertices, const std::vector<std::uint32_t>& triangles) {
    if (vertices.size() % 3 != 0 || triangles.size() % 3 != 0) {
      throw Error(VM_ERR_INVALID_ARGUMENT, "vertices and triangles must hold multiples of 3 numbers");
    }
    std::uint32_t id = 0;
    detail::check(vm_scene_add_obstacle(handle_.get(), vertices.data(), vertices.size() / 3,
                                        triangles.data(), triangles.size() / 3, &id));
    return id;
  }
  /// Signed distance between the body at `pose` and the obstacles (vm_scene_distance):
  /// positive apart, 0 touching, negative overlapping (a lower bound on the depth).
  double distance(const Body& body, const vm_pose& pose) const {
    double d = 0;
    detail::check(vm_scene_distance(handle_.get(), body.get(), &pose, &d));
    return d;
  }
  /// Adds an obstacle from a mesh file (OBJ, STL or PLY) and returns its id.
  std::uint32_t add_obstacle_file(const std::string& path) {
    std::uint32_t id = 0;
    detail::check(vm_scene_add_obstacle_file(handle_.get(), path.c_str(), &id));
    return id;
  }
  /// The distance with the closest points, normal and obstacle (vm_scene_distance_ex); the
  /// query may stop early at `max_distance` (then `exact` is 0).
  vm_distance_result distance_info(const Body& body, const vm_pose& pose,
                                   double max_distance = HUGE_VAL) const {
    vm_distance_result r{};
    r.struct_size = sizeof r;
    detail::check(vm_scene_distance_ex(handle_.get(), body.get(), &pose, max_distance, &r));
    return r;
  }
  /// Signed distance from a point, with the closest point and gradient (vm_scene_point_distance).
  vm_point_distance point_distance(const std::array<double, 3>& point,
                                   double max_distance = HUGE_VAL) const {
    vm_point_distance r{};
    r.struct_size = sizeof r;
    detail::check(vm_scene_point_distance(handle_.get(), point.data(), max_distance, &r));
    return r;
  }
  std::size_t obstacle_count() const {
    std::size_t n = 0;
    detail::check(vm_scene_obstacle_count(handle_.get(), &n));
    return n;
  }
  const vm_scene* get() const noexcept { return handle_.get(); }

 private:
  friend class SceneFile;
  explicit Scene(vm_scene* raw) : handle_(raw) {}
  std::unique_ptr<vm_scene, detail::SceneDeleter> handle_;
};

/// Solver settings (vm_config); setters return *this for chaining.
class Config {
 public:
  Config() {
    vm_config* raw = nullptr;
    detail::check(vm_config_new(&raw));
    handle_.reset(raw);
  }
  Config& energy(std::int32_t energy, double tension_weight = 0.0) {
    detail::check(vm_config_set_energy(handle_.get(), energy, tension_weight));
    return *this;
  }
  Config& cyclic(bool on) {
    detail::check(vm_config_set_cyclic(handle_.get(), on ? 1 : 0));
    cyclic_ = on;
    return *this;
  }
  bool is_cyclic() const noexcept { return cyclic_; }
  Config& method(std::int32_t method) {
    detail::check(vm_config_set_method(handle_.get(), method));
    return *this;
  }
  Config& curve_scheme(std::int32_t scheme) {
    detail::check(vm_config_set_curve_scheme(handle_.get(), scheme));
    return *this;
  }
  /// VM_SCHEME_BSPLINE parameters: degree 1–4, knots VM_KNOTS_UNIFORM or VM_KNOTS_CHORD_LENGTH.
  Config& bspline(std::int32_t degree, std::int32_t knots) {
    detail::check(vm_config_set_bspline(handle_.get(), degree, knots));
    return *this;
  }
  /// VM_SCHEME_TENSION's σ ≥ 0 (1/time).
  Config& spline_tension(double tension) {
    detail::check(vm_config_set_spline_tension(handle_.get(), tension));
    return *this;
  }
  /// VM_SCHEME_NU_SPLINE's ν values: none, one for all keys, or one per key.
  Config& nu(const std::vector<double>& nu) {
    detail::check(vm_config_set_nu(handle_.get(), nu.empty() ? nullptr : nu.data(), nu.size()));
    return *this;
  }
  /// VM_SCHEME_SUBDIVISION's number of rounds.
  Config& subdivision_rounds(std::uint32_t rounds) {
    detail::check(vm_config_set_subdivision_rounds(handle_.get(), rounds));
    return *this;
  }
  Config& sample_count(std::size_t count) {
    detail::check(vm_config_set_sample_count(handle_.get(), count));
    return *this;
  }
  Config& clearance(double clearance) {
    detail::check(vm_config_set_clearance(handle_.get(), clearance));
    return *this;
  }
  Config& iterations(std::uint32_t max_iterations, double tolerance) {
    detail::check(vm_config_set_iterations(handle_.get(), max_iterations, tolerance));
    return *this;
  }
  Config& step_rule(std::int32_t rule) {
    detail::check(vm_config_set_step_rule(handle_.get(), rule));
    return *this;
  }
  /// A C progress callback (see vm_progress_fn); user_data is passed through untouched.
  Config& progress(vm_progress_fn callback, void* user_data) {
    detail::check(vm_config_set_progress(handle_.get(), callback, user_data));
    return *this;
  }
  const vm_config* get() const noexcept { return handle_.get(); }

 private:
  friend class SceneFile;
  Config(vm_config* raw, bool cyclic) : handle_(raw), cyclic_(cyclic) {}
  std::unique_ptr<vm_config, detail::ConfigDeleter> handle_;
  bool cyclic_ = false;
};

/// A computed motion (vm_motion).
class Motion {
 public:
  std::size_t size() const {
    std::size_t n = 0;
    detail::check(vm_motion_pose_count(handle_.get(), &n));
    return n;
  }
  std::vector<vm_pose> poses() const {
    std::vector<vm_pose> out(size());
    detail::check(vm_motion_poses(handle_.get(), out.data(), out.size()));
    return out;
  }
  std::vector<double> times() const {
    std::vector<double> out(size());
    detail::check(vm_motion_times(handle_.get(), out.data(), out.size()));
    return out;
  }
  std::vector<std::size_t> key_indices() const {
    std::size_t n = 0;
    detail::check(vm_motion_key_count(handle_.get(), &n));
    std::vector<std::size_t> out(n);
    detail::check(vm_motion_key_indices(handle_.get(), out.data(), out.size()));
    return out;
  }
  /// First time and last time (cyclic: the end of the period).
  std::pair<double, double> time_range() const {
    std::pair<double, double> r{};
    detail::check(vm_motion_time_range(handle_.get(), &r.first, &r.second));
    return r;
  }
  /// The C² interpolant through the output poses at time t.
  vm_pose sample(double t) const {
    vm_pose pose{};
    detail::check(vm_motion_sample(handle_.get(), t, &pose));
    return pose;
  }
  vm_report report() const {
    vm_report r{};
    r.struct_size = sizeof r;
    detail::check(vm_motion_report(handle_.get(), &r));
    return r;
  }
  /// Writes the motion as a glTF 2.0 binary file (vm_motion_write_gltf); `scene` may be
  /// nullptr; `flags`: VM_GLTF_GHOST_KEYS or 0.
  void write_gltf(const std::string& path, const Scene* scene = nullptr, std::uint32_t flags = 0) const {
    detail::check(vm_motion_write_gltf(handle_.get(), scene ? scene->get() : nullptr, path.c_str(), flags));
  }
  const vm_motion* get() const noexcept { return handle_.get(); }

 private:
  friend Motion solve(const Body&, const std::vector<vm_pose>&, const Config&, const Scene*,
                      const std::vector<double>*);
  friend Motion smooth_motion(const Body&, const std::vector<vm_pose>&, const std::vector<bool>&,
                              const Config&, const std::vector<double>*);
  friend class SceneFile;
  explicit Motion(vm_motion* raw) : handle_(raw) {}
  std::unique_ptr<vm_motion, detail::MotionDeleter> handle_;
};

/// Designs a motion through `keys` (vm_solve). `times`: nullptr for chord-length times, else
/// keys.size() times (open) or keys.size() + 1 (cyclic). `scene` may be nullptr.
inline Motion solve(const Body& body, const std::vector<vm_pose>& keys, const Config& config,
                    const Scene* scene = nullptr, const std::vector<double>* times = nullptr) {
  detail::check_count(times, keys.size(), config.is_cyclic(), "times", "keys");
  vm_motion* raw = nullptr;
  detail::check(vm_solve(body.get(), scene ? scene->get() : nullptr, keys.data(),
                         times ? times->data() : nullptr, keys.size(), config.get(), &raw));
  return Motion(raw);
}

/// Smooths a dense motion (vm_smooth_motion): poses with `fixed[i]` stay exactly in place.
/// `times`: nullptr for chord-length times, else poses.size() (+1 for cyclic) times.
inline Motion smooth_motion(const Body& body, const std::vector<vm_pose>& poses,
                            const std::vector<bool>& fixed, const Config& config,
                            const std::vector<double>* times = nullptr) {
  detail::check_count(times, poses.size(), config.is_cyclic(), "times", "poses");
  std::vector<std::uint8_t> mask(fixed.begin(), fixed.end());
  vm_motion* raw = nullptr;
  detail::check(vm_smooth_motion(body.get(), poses.data(), times ? times->data() : nullptr,
                                 poses.size(), mask.data(), mask.size(), config.get(), &raw));
  return Motion(raw);
}

/// A point path among obstacles (vm_path, from plan_path).
class Path {
 public:
  std::size_t size() const {
    std::size_t n = 0;
    detail::check(vm_path_point_count(handle_.get(), &n));
    return n;
  }
  /// x, y, z per point; the key points exactly as given.
  std::vector<double> points() const {
    std::vector<double> out(3 * size());
    detail::check(vm_path_points(handle_.get(), out.data(), out.size()));
    return out;
  }
  std::vector<double> times() const {
    std::vector<double> out(size());
    detail::check(vm_path_times(handle_.get(), out.data(), out.size()));
    return out;
  }
  /// Index of every key point among the points (as many as the keys given to plan_path).
  std::vector<std::size_t> key_indices() const {
    std::vector<std::size_t> out(key_count_);
    detail::check(vm_path_key_indices(handle_.get(), out.data(), out.size()));
    return out;
  }
  /// First time and last time (cyclic: the end of the period).
  std::pair<double, double> time_range() const {
    std::pair<double, double> r{};
    detail::check(vm_path_time_range(handle_.get(), &r.first, &r.second));
    return r;
  }
  /// The certified C² spline through the points at time t (vm_path_sample): x, y, z.
  std::array<double, 3> sample(double t) const {
    std::array<double, 3> p{};
    detail::check(vm_path_sample(handle_.get(), t, p.data()));
    return p;
  }
  vm_plan_report report() const {
    vm_plan_report r{};
    r.struct_size = sizeof r;
    detail::check(vm_path_report(handle_.get(), &r));
    return r;
  }
  const vm_path* get() const noexcept { return handle_.get(); }

 private:
  friend Path plan_path(const std::vector<double>&, const Config&, const Scene*,
                        const std::vector<double>*);
  Path(vm_path* raw, std::size_t key_count) : handle_(raw), key_count_(key_count) {}
  std::unique_ptr<vm_path, detail::PathDeleter> handle_;
  std::size_t key_count_;
};

/// Designs a point path through key points (vm_plan_path, VCDPO): `points` holds x, y, z per
/// key point; `times`: nullptr for chord-length times, else one per point (+1 for cyclic).
/// `scene` may be nullptr (then the unconstrained spline).
inline Path plan_path(const std::vector<double>& points, const Config& config,
                      const Scene* scene = nullptr, const std::vector<double>* times = nullptr) {
  if (points.size() % 3 != 0) {
    throw Error(VM_ERR_INVALID_ARGUMENT, "points must hold 3 numbers per point");
  }
  const std::size_t n = points.size() / 3;
  detail::check_count(times, n, config.is_cyclic(), "times", "points");
  vm_path* raw = nullptr;
  detail::check(vm_plan_path(scene ? scene->get() : nullptr, points.data(), n,
                             times ? times->data() : nullptr, config.get(), &raw));
  return Path(raw, n);
}

/// A JSON scene file (vm_scene_file; docs/scene-format.md): its body, obstacles, keys and
/// solver settings, read and checked by the library's reader.
class SceneFile {
 public:
  /// Reads `path` (mesh files it names are read later, by body(), scene() and solve()).
  static SceneFile load(const std::string& path) {
    vm_scene_file* raw = nullptr;
    detail::check(vm_scene_file_load(path.c_str(), &raw));
    return SceneFile(raw);
  }
  /// A scene document held in memory; `name` appears in messages and resolves mesh files.
  static SceneFile parse(const std::string& json, const std::string& name = "") {
    vm_scene_file* raw = nullptr;
    detail::check(vm_scene_file_parse(json.c_str(), name.empty() ? nullptr : name.c_str(), &raw));
    return SceneFile(raw);
  }
  vm_solve_settings settings() const {
    vm_solve_settings s{};
    s.struct_size = sizeof s;
    detail::check(vm_scene_file_settings(handle_.get(), &s));
    return s;
  }
  std::vector<vm_pose> keys() const {
    std::size_t n = 0;
    detail::check(vm_scene_file_key_count(handle_.get(), &n));
    std::vector<vm_pose> out(n);
    detail::check(vm_scene_file_keys(handle_.get(), out.data(), out.size()));
    return out;
  }
  /// The key times as solve() takes them: empty (chord-length times), one per key, or one
  /// more for cyclic motions (the period's end).
  std::vector<double> key_times() const {
    std::size_t n = 0;
    detail::check(vm_scene_file_time_count(handle_.get(), &n));
    std::vector<double> out(n);
    detail::check(vm_scene_file_key_times(handle_.get(), n ? out.data() : nullptr, out.size()));
    return out;
  }
  Body body() const {
    vm_body* raw = nullptr;
    detail::check(vm_scene_file_body(handle_.get(), &raw));
    return Body(raw);
  }
  Scene scene() const {
    vm_scene* raw = nullptr;
    detail::check(vm_scene_file_scene(handle_.get(), &raw));
    return Scene(raw);
  }
  /// A configuration with the file's settings, to adjust before solve(config).
  Config config() const {
    vm_config* raw = nullptr;
    detail::check(vm_scene_file_config(handle_.get(), &raw));
    return Config(raw, settings().cyclic != 0);
  }
  /// Builds the body and obstacles and solves with the file's settings (vm_scene_file_solve).
  Motion solve() const {
    vm_motion* raw = nullptr;
    detail::check(vm_scene_file_solve(handle_.get(), nullptr, &raw));
    return Motion(raw);
  }
  /// The same with `config` (e.g. from config() with a progress callback or another method).
  Motion solve(const Config& config) const {
    vm_motion* raw = nullptr;
    detail::check(vm_scene_file_solve(handle_.get(), config.get(), &raw));
    return Motion(raw);
  }
  const vm_scene_file* get() const noexcept { return handle_.get(); }

 private:
  explicit SceneFile(vm_scene_file* raw) : handle_(raw) {}
  std::unique_ptr<vm_scene_file, detail::SceneFileDeleter> handle_;
};

/// A 2-surface for curves on surfaces (vm_surface): a sphere, a closed triangle mesh or an
/// implicit surface F(x) = 0 given by a C callback.
class Surface {
 public:
  static Surface sphere(const std::array<double, 3>& center, double radius) {
    vm_surface* raw = nullptr;
    detail::check(vm_surface_new_sphere(center.data(), radius, &raw));
    return Surface(raw);
  }
  static Surface mesh(const std::vector<double>& vertices, const std::vector<std::uint32_t>& triangles) {
    if (vertices.size() % 3 != 0 || triangles.size() % 3 != 0) {
      throw Error(VM_ERR_INVALID_ARGUMENT, "vertices and triangles must hold multiples of 3 numbers");
    }
    vm_surface* raw = nullptr;
    detail::check(vm_surface_new_mesh(vertices.data(), vertices.size() / 3, triangles.data(),
                                      triangles.size() / 3, &raw));
    return Surface(raw);
  }
  /// `function` and `user_data` must outlive the surface (see vm_implicit_fn).
  static Surface implicit(vm_implicit_fn function, void* user_data, double scale) {
    vm_surface* raw = nullptr;
    detail::check(vm_surface_new_implicit(function, user_data, scale, &raw));
    return Surface(raw);
  }
  /// The closest point of the surface.
  std::array<double, 3> project(const std::array<double, 3>& point) const {
    std::array<double, 3> out{};
    detail::check(vm_surface_project(handle_.get(), point.data(), out.data()));
    return out;
  }
  const vm_surface* get() const noexcept { return handle_.get(); }

 private:
  explicit Surface(vm_surface* raw) : handle_(raw) {}
  std::unique_ptr<vm_surface, detail::SurfaceDeleter> handle_;
};

/// A polygon on a surface (vm_curve, from curve_on_surface or smooth_curve).
class Curve {
 public:
  std::size_t size() const {
    std::size_t n = 0;
    detail::check(vm_curve_point_count(handle_.get(), &n));
    return n;
  }
  /// x, y, z per node (closed curves: without the closing node).
  std::vector<double> points() const {
    std::vector<double> out(3 * size());
    detail::check(vm_curve_points(handle_.get(), out.data(), out.size()));
    return out;
  }
  std::vector<double> params() const {
    std::vector<double> out(size());
    detail::check(vm_curve_params(handle_.get(), out.data(), out.size()));
    return out;
  }
  std::pair<double, double> param_range() const {
    std::pair<double, double> r{};
    detail::check(vm_curve_param_range(handle_.get(), &r.first, &r.second));
    return r;
  }
  std::vector<std::size_t> key_indices() const {
    std::size_t n = 0;
    detail::check(vm_curve_key_count(handle_.get(), &n));
    std::vector<std::size_t> out(n);
    detail::check(vm_curve_key_indices(handle_.get(), out.data(), out.size()));
    return out;
  }
  vm_surface_report report() const {
    vm_surface_report r{};
    r.struct_size = sizeof r;
    detail::check(vm_curve_report(handle_.get(), &r));
    return r;
  }
  const vm_curve* get() const noexcept { return handle_.get(); }

 private:
  friend Curve curve_on_surface(const Surface&, const std::vector<double>&, const Config&,
                                std::int32_t, const std::vector<double>*);
  friend Curve smooth_curve(const Surface&, const std::vector<double>&, const std::vector<bool>&,
                            const Config&, const std::vector<double>*);
  explicit Curve(vm_curve* raw) : handle_(raw) {}
  std::unique_ptr<vm_curve, detail::CurveDeleter> handle_;
};

/// The energy-minimizing polygon on `surface` through `points` (x, y, z each; vm_surface_curve).
/// `initial`: VM_INITIAL_AUTO, VM_INITIAL_PROJECTED or VM_INITIAL_GEODESIC; `params`: nullptr
/// for chord-length parameters, else one per point (+1 for closed curves).
inline Curve curve_on_surface(const Surface& surface, const std::vector<double>& points,
                              const Config& config, std::int32_t initial = VM_INITIAL_AUTO,
                              const std::vector<double>* params = nullptr) {
  if (points.size() % 3 != 0) {
    throw Error(VM_ERR_INVALID_ARGUMENT, "points must hold 3 numbers per point");
  }
  detail::check_count(params, points.size() / 3, config.is_cyclic(), "parameters", "points");
  vm_curve* raw = nullptr;
  detail::check(vm_surface_curve(surface.get(), points.data(), points.size() / 3,
                                 params ? params->data() : nullptr, initial, config.get(), &raw));
  return Curve(raw);
}

/// Smooths a polygon on `surface` (vm_surface_smooth_curve): points with `fixed[i]` stay put.
inline Curve smooth_curve(const Surface& surface, const std::vector<double>& points,
                          const std::vector<bool>& fixed, const Config& config,
                          const std::vector<double>* params = nullptr) {
  if (points.size() % 3 != 0 || fixed.size() != points.size() / 3) {
    throw Error(VM_ERR_INVALID_ARGUMENT, "points must hold 3 numbers per point and fixed one per point");
  }
  detail::check_count(params, points.size() / 3, config.is_cyclic(), "parameters", "points");
  std::vector<std::uint8_t> mask(fixed.begin(), fixed.end());
  vm_curve* raw = nullptr;
  detail::check(vm_surface_smooth_curve(surface.get(), points.data(), points.size() / 3,
                                        params ? params->data() : nullptr, mask.data(),
                                        mask.size(), config.get(), &raw));
  return Curve(raw);
}

}  // namespace varmotion

#endif  // VARMOTION_HPP
