// The C++ snippet of README.md as a program: one UR5 pose, the tool free to spin about its
// axis, solved once against a daemon on the default prefix. Each line of the snippet is here, in
// order (tools/doc_blocks.py checks it and runs this); a failure throws, exit status 1.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <rangedik.hpp>

int main() {
  try {
    rangedik::Client client("rangedik");
    rangedik::Session session = client.open_session("ur5");
    rangedik::Answer a = session.solve_pose(0, {0.45, 0.11, 0.45}, {-0.7071068, 0.7071068, 0, 0},
                                            {0, 0, 0, 0, 0, INFINITY}, std::chrono::milliseconds(10));
    std::printf("%s in %lld ns\n", a.status_name(), static_cast<long long>(a.solve_time().count()));
  } catch (const rangedik::Error &e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
  return 0;
}
