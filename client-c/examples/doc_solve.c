/* The C snippet of README.md and docs/clients.md as a program: one UR5 pose, the tool free to
 * spin about its axis, solved once against a daemon on the default prefix. Each line of the
 * snippets is here, in order (tools/doc_blocks.py checks it and runs this); exit status 1 when
 * something failed. */
#include <math.h>
#include <stdio.h>
#include <rangedik.h>

int main(void) {
  rdk_error err;
  rdk_client *client = rdk_client_connect("rangedik", &err);      /* NULL: rdk_error_message(&err) */
  if (client == NULL) {
    fprintf(stderr, "%s\n", rdk_error_message(&err));
    return 1;
  }
  rdk_session *session = rdk_session_open(client, "ur5", &err);
  if (session == NULL) {
    fprintf(stderr, "%s\n", rdk_error_message(&err));
    rdk_client_free(client);
    return 1;
  }
  const double p[3] = {0.45, 0.11, 0.45}, q[4] = {-0.7071068, 0.7071068, 0, 0};
  const double tol[6] = {0, 0, 0, 0, 0, INFINITY};                 /* ± per DoF in the goal frame */
  double joints[RDK_MAX_DOF];
  joints[0] = NAN; /* stays NaN unless an answer came */
  rdk_answer_info info;
  if (rdk_session_solve_pose(session, 0, p, q, tol, 10000, joints, RDK_MAX_DOF, &info) == RDK_OK)
    printf("%s in %llu ns\n", rdk_status_name(info.status), (unsigned long long)info.solve_time_ns);
  else
    fprintf(stderr, "%s\n", rdk_session_last_error(session));
  rdk_session_close(session);
  rdk_client_free(client);
  return isfinite(joints[0]) ? 0 : 1;
}
