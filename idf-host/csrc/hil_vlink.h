/* The virtual link's layer (vlink.c), the top of the runtime: what the start-up (main.c) calls.
 * Not seen by apps. */
#pragma once
#include "hil_port.h"

/* HIL_VCLOCK_FD's descriptor, or -1 when the app runs on the real clock; exits 2 on a bad value. */
int hil_vlink_fd_from_env(void);
/* Starts the channel on `fd` and switches the runtime to the virtual clock. */
void hil_vlink_init(int fd);
