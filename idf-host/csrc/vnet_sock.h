/* The rig's sockets (virtual clock), shared by their two files: the BSD calls on them (vnet.c) and
 * what the rig delivers to them and the waits for it — readiness, poll, select (vnet_rx.c).
 * Everything here is under the scheduler's lock. */
#pragma once
#include <netinet/in.h>
#include "hil_drivers.h"
#include "vnet.h"

#define BACKLOG_MAX 8

enum vstate { VS_NEW, VS_CONNECTING, VS_CONNECTED, VS_LISTENING, VS_CLOSED };

struct dgram {
    struct sockaddr_in from;
    size_t len;
    struct dgram *next;
    uint8_t data[];
};

struct vsock {
    int fd;
    uint32_t id;
    int type; /* SOCK_STREAM or SOCK_DGRAM */
    enum vstate state;
    bool nonblock, eof, reset, shut_wr;
    int error; /* pending SO_ERROR */
    bool bound;
    uint16_t port;
    struct sockaddr_in peer;
    uint32_t rcvtimeo_ms;
    uint8_t *rx;
    size_t rx_len, rx_cap;
    struct dgram *dq_head, *dq_tail;
    /* a listener's connections not yet accepted (they already receive data) */
    struct vsock *backlog[BACKLOG_MAX];
    int backlog_len;
    struct vsock *next; /* every socket, with or without a descriptor */
};

/* The socket of descriptor `fd`, or NULL. */
struct vsock *hil_vnet_lookup(int fd);
/* The socket of the rig's id `id`, or NULL. */
struct vsock *hil_vnet_by_id(uint32_t id);
/* A socket without a descriptor yet; NULL (errno ENOMEM) when none can be made. */
struct vsock *hil_vnet_new_sock(int type, uint32_t id);
/* A message to the rig naming only socket `id` (CLOSE). */
void hil_vnet_send_id(uint8_t type, uint32_t id);
/* Whether a read of `s` would not block. */
bool hil_vnet_readable(const struct vsock *s);
