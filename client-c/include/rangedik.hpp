// rangedik.hpp: a header-only C++17 wrapper of the rangedik C ABI (rangedik.h).
//
// - RAII: Client and Session own their handles (move-only); a Session may outlive the Client
//   it came from (the library keeps the connection until its last session closes).
// - Errors: the setup and control calls (Client(), robots(), open_session(), configure(),
//   reset(), and solve()/wait() in their throwing form) throw rangedik::Error, which carries the
//   RDK_E_* code (code()) and the library's message (what()). The tick path also comes in a
//   noexcept form for real-time loops, try_solve_pose() / try_solve() / poll(), which returns
//   the code and never throws or allocates.
// - A goal the daemon rejects is not an exception: it is an answer whose status is
//   RDK_STATUS_REJECTED (Answer::rejected(), Answer::reject_name()).
// - Arrays are passed as views (rangedik::View), built from std::array, std::vector or a C
//   array without copying.
// - Thread safety: as rangedik.h says. A Client and its Sessions are used by one thread at a
//   time.
#ifndef RANGEDIK_HPP
#define RANGEDIK_HPP

#include <array>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "rangedik.h"

namespace rangedik {

/// A failure of the library: the RDK_E_* code and its message.
class Error : public std::runtime_error {
 public:
  Error(int32_t code, const std::string& message)
      : std::runtime_error(std::string(rdk_code_name(code)) + ": " + message), code_(code) {}
  /// The RDK_E_* code.
  int32_t code() const noexcept { return code_; }

 private:
  int32_t code_;
};

/// A non-owning view of contiguous values (a small std::span for C++17).
template <class T>
class View {
 public:
  constexpr View(T* data, std::size_t size) noexcept : data_(data), size_(size) {}
  template <std::size_t N>
  constexpr View(T (&array)[N]) noexcept : data_(array), size_(N) {}
  template <class U, std::size_t N>
  constexpr View(std::array<U, N>& array) noexcept : data_(array.data()), size_(N) {}
  template <class U, std::size_t N>
  constexpr View(const std::array<U, N>& array) noexcept : data_(array.data()), size_(N) {}
  template <class U>
  View(std::vector<U>& vector) noexcept : data_(vector.data()), size_(vector.size()) {}
  template <class U>
  View(const std::vector<U>& vector) noexcept : data_(vector.data()), size_(vector.size()) {}

  constexpr T* data() const noexcept { return data_; }
  constexpr std::size_t size() const noexcept { return size_; }
  constexpr T& operator[](std::size_t i) const noexcept { return data_[i]; }
  constexpr T* begin() const noexcept { return data_; }
  constexpr T* end() const noexcept { return data_ + size_; }

 private:
  T* data_;
  std::size_t size_;
};

namespace detail {
inline void check_size(std::size_t size, std::size_t needed, const char* what) {
  if (size < needed) {
    throw Error(RDK_E_ARGUMENT, std::string(what) + " needs " + std::to_string(needed) + " values");
  }
}
inline uint64_t micros(std::chrono::microseconds timeout) {
  return timeout.count() <= 0 ? 0 : static_cast<uint64_t>(timeout.count());
}
}  // namespace detail

/// An answer: the joint targets and what came with them.
struct Answer {
  std::array<double, RDK_MAX_DOF> joints{};
  rdk_answer_info info{};

  /// The joint targets (the first dof()).
  View<const double> q() const noexcept { return View<const double>(joints.data(), info.dof); }
  uint32_t dof() const noexcept { return info.dof; }
  uint32_t status() const noexcept { return info.status; }
  /// "converged", "iteration_cap", "budget", "rejected", "numerical_failure", ...
  const char* status_name() const noexcept { return rdk_status_name(info.status); }
  bool rejected() const noexcept { return info.status == RDK_STATUS_REJECTED; }
  /// Why the daemon rejected the goal ("none" unless rejected()).
  const char* reject_name() const noexcept { return rdk_reject_name(info.error); }
  std::chrono::nanoseconds solve_time() const noexcept {
    return std::chrono::nanoseconds(info.solve_time_ns);
  }
};

/// A full goal (every chain, ranges with preferred values, joint ranges, look-at).
class Goal {
 public:
  Goal() noexcept { rdk_goal_init(&goal_); }

  /// Chain `chain` at a pose, ± tolerances per DoF in the goal frame (0 exact, INFINITY free).
  Goal& pose(uint32_t chain, const std::array<double, 3>& position,
             const std::array<double, 4>& quaternion_xyzw,
             const std::array<double, 6>& tolerances = {}) {
    check(rdk_goal_set_pose(&goal_, chain, position.data(), quaternion_xyzw.data(),
                            tolerances.data()),
          "pose: a chain >= RDK_MAX_CHAINS or a NaN or negative tolerance");
    return *this;
  }
  /// Chain `chain` at a pose with a range [lower, upper] per DoF and preferred values (NaN:
  /// none).
  Goal& ranges(uint32_t chain, const std::array<double, 3>& position,
               const std::array<double, 4>& quaternion_xyzw, const std::array<double, 6>& lower,
               const std::array<double, 6>& upper, const std::array<double, 6>& preferred) {
    check(rdk_goal_set_ranges(&goal_, chain, position.data(), quaternion_xyzw.data(),
                              lower.data(), upper.data(), preferred.data()),
          "ranges: a chain >= RDK_MAX_CHAINS");
    return *this;
  }
  Goal& free_chain(uint32_t chain) {
    check(rdk_goal_clear_chain(&goal_, chain), "free_chain: a chain >= RDK_MAX_CHAINS");
    return *this;
  }
  /// Joint `joint` in [lower, upper], preferably at `preferred` (NaN: none).
  Goal& joint_range(uint32_t joint, double lower, double upper, double preferred) {
    check(rdk_goal_set_joint_range(&goal_, joint, lower, upper, preferred),
          "joint_range: a joint >= RDK_MAX_DOF");
    return *this;
  }
  Goal& look_at(const std::array<double, 3>& target) {
    check(rdk_goal_set_look_at(&goal_, target.data()), "look_at");
    return *this;
  }
  /// The caller's timestamp (ns, monotonic) for the time step; 0: stamped when sent.
  Goal& timestamp_ns(uint64_t t) noexcept {
    goal_.timestamp_ns = t;
    return *this;
  }
  rdk_goal& raw() noexcept { return goal_; }
  const rdk_goal& raw() const noexcept { return goal_; }

 private:
  static void check(int32_t code, const char* what) {
    if (code != RDK_OK) throw Error(code, what);
  }
  rdk_goal goal_;
};

/// One change of a session's configuration, for Session::configure.
inline rdk_change weight(uint32_t task, double value) noexcept {
  rdk_change c{};
  c.kind = RDK_CHANGE_WEIGHT;
  c.task = task;
  c.value = value;
  return c;
}
inline rdk_change loss(uint32_t task, const rdk_loss& params) noexcept {
  rdk_change c{};
  c.kind = RDK_CHANGE_LOSS;
  c.task = task;
  c.loss = params;
  return c;
}
/// A change of a scalar setting: RDK_CHANGE_BUDGET_US, _NOMINAL_DT, _SOLVER, ...
inline rdk_change setting(uint32_t kind, double value) noexcept {
  rdk_change c{};
  c.kind = kind;
  c.value = value;
  return c;
}

/// An open session. Move-only; closes in the daemon when destroyed.
class Session {
 public:
  explicit Session(rdk_session* handle) noexcept : s_(handle) {}
  Session(Session&& other) noexcept : s_(std::exchange(other.s_, nullptr)) {}
  Session& operator=(Session&& other) noexcept {
    if (this != &other) {
      rdk_session_close(s_);
      s_ = std::exchange(other.s_, nullptr);
    }
    return *this;
  }
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;
  ~Session() { rdk_session_close(s_); }

  uint32_t dof() const noexcept { return rdk_session_dof(s_); }
  uint32_t chains() const noexcept { return rdk_session_chains(s_); }
  uint64_t id() const noexcept { return rdk_session_id(s_); }
  /// The message of the last failure.
  std::string last_error() const { return rdk_session_last_error(s_); }

  /// Lower and upper joint limits and the configured start.
  void joint_limits(std::vector<double>& lower, std::vector<double>& upper,
                    std::vector<double>& q0) const {
    lower.resize(dof());
    upper.resize(dof());
    q0.resize(dof());
    check(rdk_session_joint_limits(s_, lower.data(), upper.data(), q0.data(),
                                   static_cast<uint32_t>(lower.size())));
  }

  /// RDK_WAIT_SPIN, RDK_WAIT_HYBRID (default) or RDK_WAIT_BLOCK.
  void set_wait(uint32_t wait) { check(rdk_session_set_wait(s_, wait)); }

  /// Real-time form: solves a pose goal, writing the joints into `joints`; returns the code.
  int32_t try_solve_pose(uint32_t chain, const std::array<double, 3>& position,
                         const std::array<double, 4>& quaternion_xyzw,
                         const std::array<double, 6>& tolerances, View<double> joints,
                         rdk_answer_info& info,
                         std::chrono::microseconds timeout = std::chrono::microseconds(0)) noexcept {
    return rdk_session_solve_pose(s_, chain, position.data(), quaternion_xyzw.data(),
                                  tolerances.data(), detail::micros(timeout), joints.data(),
                                  static_cast<uint32_t>(joints.size()), &info);
  }
  /// Solves a pose goal (± tolerances per DoF in the goal frame); throws on failure.
  Answer solve_pose(uint32_t chain, const std::array<double, 3>& position,
                    const std::array<double, 4>& quaternion_xyzw,
                    const std::array<double, 6>& tolerances = {},
                    std::chrono::microseconds timeout = std::chrono::microseconds(0)) {
    Answer a;
    check(try_solve_pose(chain, position, quaternion_xyzw, tolerances, View<double>(a.joints),
                         a.info, timeout));
    return a;
  }

  /// Real-time form of solve(): returns the code.
  int32_t try_solve(const Goal& goal, Answer& answer,
                    std::chrono::microseconds timeout = std::chrono::microseconds(0)) noexcept {
    return rdk_session_solve(s_, &goal.raw(), detail::micros(timeout), answer.joints.data(),
                             RDK_MAX_DOF, &answer.info);
  }
  /// Sends a full goal and waits for its answer; throws on failure.
  Answer solve(const Goal& goal,
               std::chrono::microseconds timeout = std::chrono::microseconds(0)) {
    Answer a;
    check(try_solve(goal, a, timeout));
    return a;
  }

  /// Streaming: sends without waiting; returns the sequence number.
  uint64_t send(const Goal& goal) {
    uint64_t sequence = 0;
    check(rdk_session_send(s_, &goal.raw(), &sequence));
    return sequence;
  }
  /// Streaming: RDK_OK with the answer in `answer`, RDK_PENDING if not yet, or an error code.
  int32_t poll(Answer& answer) noexcept {
    return rdk_session_poll(s_, answer.joints.data(), RDK_MAX_DOF, &answer.info);
  }
  /// Streaming: waits for the answer in flight; throws on failure (e.g. timeout).
  Answer wait(std::chrono::microseconds timeout = std::chrono::microseconds(0)) {
    Answer a;
    check(rdk_session_wait(s_, detail::micros(timeout), a.joints.data(), RDK_MAX_DOF, &a.info));
    return a;
  }

  /// Applies the changes together between two ticks, or none (throws RDK_E_REFUSED with the
  /// daemon's message).
  void configure(const std::vector<rdk_change>& changes) {
    check(rdk_session_configure(s_, changes.data(), static_cast<uint32_t>(changes.size())));
  }
  /// Restarts at rest at `q0` (throws RDK_E_REFUSED where a distance is below its limit).
  void reset(View<const double> q0) {
    check(rdk_session_reset(s_, q0.data(), static_cast<uint32_t>(q0.size())));
  }
  /// Restarts at rest at `q0` even where a distance is below its limit: the answers from there
  /// move the pair apart, never closer, with `too_close` set until they are clear.
  void reset_too_close(View<const double> q0) {
    check(rdk_session_reset_too_close(s_, q0.data(), static_cast<uint32_t>(q0.size())));
  }
  /// The newest telemetry sample since the last call; false if none has come.
  bool telemetry(rdk_telemetry& out) {
    int32_t code = rdk_session_telemetry(s_, &out);
    if (code == RDK_PENDING) return false;
    check(code);
    return true;
  }

  rdk_session* raw() const noexcept { return s_; }

 private:
  void check(int32_t code) const {
    if (code < 0) throw Error(code, rdk_session_last_error(s_));
  }
  rdk_session* s_;
};

/// A connection to the daemon. Move-only.
class Client {
 public:
  explicit Client(const std::string& prefix = "rangedik") {
    rdk_error err{};
    c_ = rdk_client_connect(prefix.c_str(), &err);
    if (c_ == nullptr) throw Error(err.code, rdk_error_message(&err));
  }
  Client(Client&& other) noexcept : c_(std::exchange(other.c_, nullptr)) {}
  Client& operator=(Client&& other) noexcept {
    if (this != &other) {
      rdk_client_free(c_);
      c_ = std::exchange(other.c_, nullptr);
    }
    return *this;
  }
  Client(const Client&) = delete;
  Client& operator=(const Client&) = delete;
  ~Client() { rdk_client_free(c_); }

  /// The robots the daemon offers.
  std::vector<std::string> robots() const {
    std::vector<char> buffer(4096);
    rdk_error err{};
    int32_t n = rdk_client_robots(c_, buffer.data(), static_cast<uint32_t>(buffer.size()), &err);
    if (n == RDK_E_ARGUMENT) {
      buffer.resize(1 << 20);
      n = rdk_client_robots(c_, buffer.data(), static_cast<uint32_t>(buffer.size()), &err);
    }
    if (n < 0) throw Error(err.code, rdk_error_message(&err));
    std::vector<std::string> names;
    std::string all(buffer.data());
    std::size_t start = 0;
    while (n > 0 && start <= all.size()) {
      std::size_t end = all.find('\n', start);
      if (end == std::string::npos) end = all.size();
      names.push_back(all.substr(start, end - start));
      start = end + 1;
    }
    return names;
  }

  /// Opens a session on `robot` (throws RDK_E_REFUSED for an unknown robot).
  Session open_session(const std::string& robot) {
    rdk_error err{};
    rdk_session* s = rdk_session_open(c_, robot.c_str(), &err);
    if (s == nullptr) throw Error(err.code, rdk_error_message(&err));
    return Session(s);
  }

  rdk_client* raw() const noexcept { return c_; }

 private:
  rdk_client* c_;
};

}  // namespace rangedik

#endif  // RANGEDIK_HPP
