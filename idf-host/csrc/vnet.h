/* Sockets on the virtual clock (vnet.c, vnet_rx.c), in the drivers' layer: the calls net.c's
 * wrappers hand over for descriptors the rig owns, and lwIP's select the select layer uses. Not
 * seen by apps. */
#pragma once
#include <poll.h>
#include <stdbool.h>
#include <sys/select.h>
#include <sys/socket.h>

/* Start-up: registers the handlers of the rig's TCP_* and UDP_DATA messages with the port. */
void hil_vnet_init(void);
/* Whether `fd` is a socket of the rig's (virtual clock only). */
bool hil_vnet_owns(int fd);

int hil_vnet_socket(int domain, int type, int protocol);
int hil_vnet_close(int fd);
int hil_vnet_bind(int fd, const struct sockaddr *addr, socklen_t len);
int hil_vnet_listen(int fd, int backlog);
int hil_vnet_connect(int fd, const struct sockaddr *addr, socklen_t len);
int hil_vnet_accept(int fd, struct sockaddr *addr, socklen_t *len, int flags);
ssize_t hil_vnet_send(int fd, const void *buf, size_t n, int flags);
ssize_t hil_vnet_sendto(int fd, const void *buf, size_t n, int flags, const struct sockaddr *addr, socklen_t len);
ssize_t hil_vnet_recv(int fd, void *buf, size_t n, int flags);
ssize_t hil_vnet_recvfrom(int fd, void *buf, size_t n, int flags, struct sockaddr *addr, socklen_t *len);
int hil_vnet_shutdown(int fd, int how);
int hil_vnet_setsockopt(int fd, int level, int name, const void *value, socklen_t len);
int hil_vnet_getsockopt(int fd, int level, int name, void *value, socklen_t *len);
int hil_vnet_fcntl(int fd, int cmd, long arg);
int hil_vnet_ioctl(int fd, unsigned long request, void *arg);
int hil_vnet_getname(int fd, struct sockaddr *addr, socklen_t *len, bool peer);
int hil_vnet_poll(struct pollfd *fds, nfds_t nfds, int timeout_ms);
/* lwIP's select on the rig's sockets; returns early (after one look at the sockets) once `*stop`
 * is true, for esp_vfs_select when other drivers' descriptors are in the sets too (NULL: never). */
int hil_vnet_select(int nfds, fd_set *r, fd_set *w, fd_set *e, struct timeval *timeout, const bool *stop);
/* What every socket wait blocks on; woken by each delivery from the rig. */
const void *hil_vnet_event(void);
