/* The fork server (fork_server.c): what the start-up (main.c) calls. Not seen by apps. */
#pragma once

/* HIL_FORK_SERVER_FD's descriptor, or -1 when the process is a run of its own; exits 2 on a bad
 * value. */
int hil_fork_server_fd_from_env(void);
/* Serves fork requests on `fd` until the rig closes it (then exits); returns in each forked child,
 * which is then set up as the run's process: its descriptors, cgroup, CPUs, directory and
 * environment the run's. */
void hil_fork_serve(int fd);
