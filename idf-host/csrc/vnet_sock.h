/* The rig's sockets (virtual clock), shared by their two files: the BSD calls on them (vnet.c) and
 * what the rig delivers to them and the waits for it — readiness, poll, select (vnet_rx.c).
 * Everything here is under the scheduler's lock. */
#pragma once
#include <netinet/in.h>
#include "hil_drivers.h"
#include "vnet.h"

#define BACKLOG_MAX 8
/* IPv4 multicast groups one socket may join */
#define GROUPS_MAX 8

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
    /* IPv4 multicast, as lwIP keeps it per socket: IP_MULTICAST_TTL (CONFIG_LWIP_IP_DEFAULT_TTL,
     * 64, until set), IP_MULTICAST_IF (any until set), IP_MULTICAST_LOOP (off until set) and the
     * groups joined with IP_ADD_MEMBERSHIP */
    uint8_t mcast_ttl;
    bool mcast_loop;
    struct in_addr mcast_if;
    struct in_addr groups[GROUPS_MAX];
    int group_count;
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
/* Every socket, with or without a descriptor (linked by `next`). */
struct vsock *hil_vnet_all(void);
/* The socket of the rig's id `id`, or NULL. */
struct vsock *hil_vnet_by_id(uint32_t id);
/* A socket without a descriptor yet; NULL (errno ENOMEM) when none can be made. */
struct vsock *hil_vnet_new_sock(int type, uint32_t id);
/* A message to the rig naming only socket `id` (CLOSE). */
void hil_vnet_send_id(uint8_t type, uint32_t id);
/* Queues a datagram from `from` on `s`. */
void hil_vnet_enqueue(struct vsock *s, const struct sockaddr_in *from, const uint8_t *data, size_t len);
/* Queues a datagram to multicast `group` from `from` on every datagram socket bound to the group's
 * port that joined the group. */
void hil_vnet_deliver_group(const struct sockaddr_in *group, const struct sockaddr_in *from, const uint8_t *data,
                            size_t len);
/* The robot's own address in the lab, the source of what its sockets send. */
#define HIL_VNET_OWN_ADDRESS "192.168.50.100"
/* Whether a read of `s` would not block. */
bool hil_vnet_readable(const struct vsock *s);
