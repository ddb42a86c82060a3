// servo_loop: a 1 kHz control loop shaped like a ros2_control hardware interface
// (on_init / on_activate, then read -> update -> write each period), driving a UR5 along a 5 cm
// circle through the rangedik daemon. Prints the round trip (send to answer) p50/p99/p99.9/max
// and the deadline misses (round trips longer than a period), and exits non-zero on any error or
// rejected goal.
//
//   servo_loop [--prefix P] [--robot R] [--rate HZ] [--seconds S] [--wait spin|hybrid|block]
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "rangedik.hpp"

namespace {

using Clock = std::chrono::steady_clock;

struct Options {
  std::string prefix = "rangedik";
  std::string robot = "ur5";
  double rate_hz = 1000.0;
  double seconds = 5.0;
  uint32_t wait = RDK_WAIT_HYBRID;
};

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    std::string flag = argv[i];
    if (i + 1 >= argc) {
      std::fprintf(stderr, "%s needs a value\n", flag.c_str());
      std::exit(2);
    }
    std::string value = argv[++i];
    if (flag == "--prefix") {
      o.prefix = value;
    } else if (flag == "--robot") {
      o.robot = value;
    } else if (flag == "--rate") {
      o.rate_hz = std::atof(value.c_str());
    } else if (flag == "--seconds") {
      o.seconds = std::atof(value.c_str());
    } else if (flag == "--wait") {
      o.wait = value == "spin" ? RDK_WAIT_SPIN : value == "block" ? RDK_WAIT_BLOCK : RDK_WAIT_HYBRID;
    } else {
      std::fprintf(stderr, "unknown flag %s\n", flag.c_str());
      std::exit(2);
    }
  }
  if (!(o.rate_hz > 0.0) || !(o.seconds > 0.0)) {
    std::fprintf(stderr, "--rate and --seconds must be positive\n");
    std::exit(2);
  }
  return o;
}

// The shape of a ros2_control SystemInterface: state and command interfaces as plain arrays,
// read() fills the state, write() sends the command. Here the "hardware" is ideal: it reaches
// each commanded position by the next read.
class RangedikSystem {
 public:
  explicit RangedikSystem(const Options& o) : options_(o) {}

  // on_init: connect and open the session (allocates; not on the real-time path).
  void on_init() {
    client_ = std::make_unique<rangedik::Client>(options_.prefix);
    session_ = std::make_unique<rangedik::Session>(client_->open_session(options_.robot));
    session_->set_wait(options_.wait);
    std::vector<double> lower, upper, q0;
    session_->joint_limits(lower, upper, q0);
    lower_ = lower;
    upper_ = upper;
    state_ = q0;
    command_ = q0;
    std::printf("session %llu on %s: %u joints\n",
                static_cast<unsigned long long>(session_->id()), options_.robot.c_str(),
                session_->dof());
  }

  // read: the joint positions the hardware reports.
  void read() { state_ = command_; }

  // update: the controller's goal for this tick (a circle, the tool pointing down, free to
  // spin about its axis), solved by the daemon into joint targets.
  bool update(double t) {
    const double theta = 2.0 * M_PI * 0.5 * t;
    const std::array<double, 3> position = {0.4869, 0.10915 + 0.05 * (std::cos(theta) - 1.0),
                                            0.431859 + 0.05 * std::sin(theta)};
    const std::array<double, 4> down = {-M_SQRT1_2, M_SQRT1_2, 0.0, 0.0};
    const std::array<double, 6> tolerances = {0, 0, 0, 0, 0, INFINITY};
    const int32_t code = session_->try_solve_pose(0, position, down, tolerances,
                                                  rangedik::View<double>(joints_), info_,
                                                  std::chrono::microseconds(100000));
    if (code != RDK_OK) {
      std::fprintf(stderr, "solve failed: %s: %s\n", rdk_code_name(code),
                   session_->last_error().c_str());
      return false;
    }
    if (info_.status == RDK_STATUS_REJECTED) {
      std::fprintf(stderr, "goal rejected: %s\n", rdk_reject_name(info_.error));
      return false;
    }
    for (uint32_t j = 0; j < info_.dof; ++j) {
      if (!std::isfinite(joints_[j]) || joints_[j] < lower_[j] || joints_[j] > upper_[j]) {
        std::fprintf(stderr, "joint %u target %f outside [%f, %f]\n", j, joints_[j], lower_[j],
                     upper_[j]);
        return false;
      }
    }
    return true;
  }

  // write: the command interfaces take the joint targets.
  void write() { std::copy(joints_.begin(), joints_.begin() + info_.dof, command_.begin()); }

  const rdk_answer_info& info() const { return info_; }

 private:
  Options options_;
  std::unique_ptr<rangedik::Client> client_;
  std::unique_ptr<rangedik::Session> session_;
  std::vector<double> lower_, upper_, state_, command_;
  std::array<double, RDK_MAX_DOF> joints_{};
  rdk_answer_info info_{};
};

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const std::size_t i = std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size() - 1) + 0.5));
  return v[i];
}

}  // namespace

int main(int argc, char** argv) {
  const Options options = parse(argc, argv);
  RangedikSystem system(options);
  try {
    system.on_init();
  } catch (const rangedik::Error& e) {
    std::fprintf(stderr, "on_init: %s\n", e.what());
    return 1;
  }

  const auto period = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(1.0 / options.rate_hz));
  const std::size_t ticks = static_cast<std::size_t>(options.seconds * options.rate_hz);
  std::vector<double> round_trips_us;
  round_trips_us.reserve(ticks);
  std::size_t misses = 0;
  const auto start = Clock::now();
  auto deadline = start;
  for (std::size_t k = 0; k < ticks; ++k) {
    deadline += period;
    system.read();
    const auto sent = Clock::now();
    if (!system.update(std::chrono::duration<double>(sent - start).count())) return 1;
    const auto answered = Clock::now();
    system.write();
    round_trips_us.push_back(std::chrono::duration<double, std::micro>(answered - sent).count());
    if (answered - sent > period) ++misses;  // the answer took longer than a period
    if (answered > deadline) deadline = answered;  // behind: no catching up with a burst
    std::this_thread::sleep_until(deadline);
  }
  std::printf(
      "servo_loop: %zu ticks at %.0f Hz, round trip p50 %.1f us, p99 %.1f us, p99.9 %.1f us, "
      "max %.1f us, deadline misses %zu, last status %s\n",
      ticks, options.rate_hz, percentile(round_trips_us, 0.5), percentile(round_trips_us, 0.99),
      percentile(round_trips_us, 0.999), percentile(round_trips_us, 1.0), misses,
      rdk_status_name(system.info().status));
  std::printf(
      "{\"client\": \"cpp\", \"ticks\": %zu, \"rate_hz\": %.0f, \"p50_us\": %.2f, \"p99_us\": %.2f, "
      "\"p999_us\": %.2f, \"max_us\": %.2f, \"deadline_misses\": %zu}\n",
      ticks, options.rate_hz, percentile(round_trips_us, 0.5), percentile(round_trips_us, 0.99),
      percentile(round_trips_us, 0.999), percentile(round_trips_us, 1.0), misses);
  return 0;
}
