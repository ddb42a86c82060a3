/* abi_test: the C ABI from C, against a running daemon (built with AddressSanitizer by the
 * CMake option RANGEDIK_ASAN). Every call with a bad argument must give its error code and a
 * message; a real solve must converge inside the joint limits.
 *
 *   abi_test PREFIX
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "rangedik.h"

static int failures = 0;

#define CHECK(cond)                                                  \
  do {                                                               \
    if (!(cond)) {                                                   \
      fprintf(stderr, "%s:%d: check failed: %s\n", __FILE__, __LINE__, #cond); \
      ++failures;                                                    \
    }                                                                \
  } while (0)

int main(int argc, char **argv) {
  if (argc != 2) {
    fprintf(stderr, "usage: abi_test PREFIX\n");
    return 2;
  }
  const double start[3] = {0.4869, 0.10915, 0.431859};
  const double down[4] = {-0.70710678118654752, 0.70710678118654752, 0.0, 0.0};
  const double spin_free[6] = {0, 0, 0, 0, 0, INFINITY};
  double joints[RDK_MAX_DOF];
  rdk_answer_info info;
  rdk_error err;

  /* Names are static strings. */
  CHECK(strcmp(rdk_status_name(RDK_STATUS_CONVERGED), "converged") == 0);
  CHECK(strcmp(rdk_status_name(RDK_STATUS_NUMERICAL_FAILURE), "numerical_failure") == 0);
  CHECK(strcmp(rdk_status_name(12345), "unknown") == 0);
  CHECK(strcmp(rdk_code_name(RDK_E_TIMEOUT), "timeout") == 0);
  CHECK(strcmp(rdk_error_message(NULL), "(null rdk_error)") == 0);

  /* NULLs and an absent daemon. */
  CHECK(rdk_client_connect(NULL, &err) == NULL && err.code == RDK_E_NULL);
  CHECK(rdk_client_connect("rdk_abi_test_nobody_here", &err) == NULL);
  CHECK(err.code == RDK_E_NOT_SERVING && strlen(rdk_error_message(&err)) > 0);
  CHECK(rdk_session_open(NULL, "ur5", &err) == NULL && err.code == RDK_E_NULL);
  CHECK(rdk_session_dof(NULL) == 0);
  CHECK(rdk_session_solve_pose(NULL, 0, start, down, NULL, 0, joints, RDK_MAX_DOF, &info) ==
        RDK_E_NULL);
  rdk_session_close(NULL);
  rdk_client_free(NULL);

  rdk_client *client = rdk_client_connect(argv[1], &err);
  if (client == NULL) {
    fprintf(stderr, "connect: %s\n", rdk_error_message(&err));
    return 1;
  }
  CHECK(err.code == RDK_OK && strcmp(rdk_error_message(&err), "no error") == 0);

  char names[256];
  CHECK(rdk_client_robots(client, names, 2, &err) == RDK_E_ARGUMENT);
  int robots = rdk_client_robots(client, names, sizeof names, &err);
  CHECK(robots >= 1 && strstr(names, "ur5") != NULL);

  CHECK(rdk_session_open(client, "no_such_robot", &err) == NULL);
  CHECK(err.code == RDK_E_REFUSED && strstr(rdk_error_message(&err), "no_such_robot") != NULL);

  rdk_session *session = rdk_session_open(client, "ur5", &err);
  if (session == NULL) {
    fprintf(stderr, "open: %s\n", rdk_error_message(&err));
    return 1;
  }
  const uint32_t dof = rdk_session_dof(session);
  CHECK(dof == 6);
  double lower[RDK_MAX_DOF], upper[RDK_MAX_DOF];
  CHECK(rdk_session_joint_limits(session, lower, upper, NULL, 3) == RDK_E_ARGUMENT);
  CHECK(rdk_session_joint_limits(session, lower, upper, NULL, RDK_MAX_DOF) == RDK_OK);

  /* Bad arguments: nothing is sent, a message says why. */
  const double nan_position[3] = {NAN, 0.1, 0.4};
  CHECK(rdk_session_solve_pose(session, 0, nan_position, down, NULL, 0, joints, RDK_MAX_DOF,
                               &info) == RDK_E_ARGUMENT);
  CHECK(strstr(rdk_session_last_error(session), "NaN") != NULL);
  CHECK(rdk_session_solve_pose(session, 0, start, down, NULL, 0, joints, dof - 1, &info) ==
        RDK_E_ARGUMENT);
  CHECK(rdk_session_solve_pose(session, 0, start, down, NULL, 0, NULL, dof, &info) == RDK_E_NULL);
  CHECK(rdk_session_solve_pose(session, RDK_MAX_CHAINS, start, down, NULL, 0, joints, dof,
                               &info) == RDK_E_ARGUMENT);
  CHECK(rdk_session_wait(session, 1000, joints, dof, &info) == RDK_E_NOTHING_IN_FLIGHT);

  /* The daemon rejects a non-unit quaternion: an answer with the status and the reason. */
  const double long_quaternion[4] = {0, 0, 0, 2};
  CHECK(rdk_session_solve_pose(session, 0, start, long_quaternion, NULL, 0, joints, dof, &info) ==
        RDK_OK);
  CHECK(info.status == RDK_STATUS_REJECTED);
  CHECK(strcmp(rdk_reject_name(info.error), "non_unit_quaternion") == 0);

  /* A real track: 2 cm up, converged to well under a millimetre, inside the limits. */
  const double up[3] = {start[0], start[1], start[2] + 0.02};
  int code = RDK_OK;
  for (int k = 0; k < 200 && code == RDK_OK; ++k) {
    code = rdk_session_solve_pose(session, 0, up, down, spin_free, 1000000, joints, dof, &info);
  }
  CHECK(code == RDK_OK);
  CHECK(info.status == RDK_STATUS_CONVERGED);
  double error = 0.0;
  for (int i = 0; i < 3; ++i) error += info.pose_errors[0][i] * info.pose_errors[0][i];
  CHECK(sqrt(error) < 1e-4);
  for (uint32_t j = 0; j < dof; ++j) CHECK(joints[j] >= lower[j] && joints[j] <= upper[j]);

  /* A full goal, streamed. */
  rdk_goal goal;
  CHECK(rdk_goal_init(&goal) == RDK_OK);
  CHECK(rdk_goal_set_pose(&goal, 0, up, down, spin_free) == RDK_OK);
  CHECK(rdk_goal_set_joint_range(&goal, 0, -3.0, 3.0, NAN) == RDK_OK);
  uint64_t sequence = 0;
  CHECK(rdk_session_send(session, &goal, &sequence) == RDK_OK);
  CHECK(rdk_session_send(session, &goal, NULL) == RDK_E_BUSY);
  CHECK(rdk_session_wait(session, 1000000, joints, dof, &info) == RDK_OK);
  CHECK(info.sequence == sequence);

  /* Configure: refused with the daemon's message; accepted. */
  rdk_change change;
  memset(&change, 0, sizeof change);
  change.kind = RDK_CHANGE_BUDGET_US;
  change.value = -5.0;
  CHECK(rdk_session_configure(session, &change, 1) == RDK_E_REFUSED);
  CHECK(strlen(rdk_session_last_error(session)) > 0);
  change.value = 500.0;
  CHECK(rdk_session_configure(session, &change, 1) == RDK_OK);

  rdk_client_free(client); /* the session keeps the connection */
  CHECK(rdk_session_solve_pose(session, 0, up, down, spin_free, 1000000, joints, dof, &info) ==
        RDK_OK);
  rdk_session_close(session);

  if (failures != 0) {
    fprintf(stderr, "abi_test: %d checks failed\n", failures);
    return 1;
  }
  printf("abi_test: all checks passed\n");
  return 0;
}
