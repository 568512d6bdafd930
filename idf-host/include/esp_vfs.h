/* esp_vfs.h for the host build: what an app that selects on /dev/uart/N and sockets includes.
 * The VFS's own paths are built in (/dev/uart/N, see driver/uart_vfs.h); there is no
 * esp_vfs_register for filesystems of the app's own. */
#pragma once
#include <sys/poll.h>
#include <sys/select.h>
#include <sys/stat.h>
#include <sys/time.h>
#include <sys/types.h>
#include "esp_err.h"
#include "esp_vfs_common.h"

#ifdef __cplusplus
extern "C" {
#endif

/* select() as ESP-IDF's VFS does it (the runtime's select). */
int esp_vfs_select(int nfds, fd_set *readfds, fd_set *writefds, fd_set *errorfds, struct timeval *timeout);

#ifdef __cplusplus
}
#endif
