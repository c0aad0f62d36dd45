// C++ consumer of an installed varmotion through the RAII wrapper.
#include <cstdio>
#include <varmotion.hpp>

int main() {
  try {
    auto body = varmotion::Body::from_points({0, 0, 0, 1, 0, 0, 0, 0.6, 0, 0, 0, 0.3, 0.2, 0.1, 0.1});
    varmotion::Config config;
    auto motion = varmotion::solve(body, {{{1, 0, 0, 0}, {0, 0, 0}}, {{0, 1, 0, 0}, {1, 1, 0}}}, config);
    std::printf("consumer_cpp: %zu poses, converged %d\n", motion.size(), motion.report().converged);
    return motion.report().converged ? 0 : 1;
  } catch (const varmotion::Error& e) {
    std::fprintf(stderr, "consumer_cpp: %s\n", e.what());
    return 1;
  }
}
