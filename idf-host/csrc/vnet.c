/* Sockets on the virtual clock: the BSD calls of an app (lwIP's API on the chip) on sockets that
 * live in the rig. Each socket holds a host descriptor on /dev/null for its number, so numbers
 * never clash with files; its state lives here, under the scheduler lock. Connects, sends, listens
 * and closes go to the rig as messages (through the port's link to vlink.c); the rig answers with
 * connections, data, EOF and resets (vnet_rx.c). Addresses are the lab's as the app wrote them:
 * the rig decides what answers there. SO_RCVTIMEO is in milliseconds, waited in whole ticks
 * (ms / portTICK_PERIOD_MS), as in ESP-IDF's lwIP port. IPv4 multicast: the IPPROTO_IP options are
 * kept per socket (getsockopt returns them); a datagram to a group goes to the rig like any other
 * (and, with IP_MULTICAST_LOOP, to the robot's own members of the group); the rig's datagrams to a
 * group reach the sockets bound to its port that joined it. */
#define _GNU_SOURCE
#include <arpa/inet.h>
#include <errno.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/select.h>
#include <sys/socket.h>
#include <unistd.h>
#include "vnet_sock.h"

#define MAX_FD 1024

static struct vsock *by_fd[MAX_FD];
static struct vsock *all;
static uint32_t next_id = 1;
struct vsock *hil_vnet_lookup(int fd) { return fd >= 0 && fd < MAX_FD ? by_fd[fd] : NULL; }

bool hil_vnet_owns(int fd) {
    hil_lock();
    bool owned = hil_vnet_lookup(fd) != NULL;
    hil_unlock();
    return owned;
}

struct vsock *hil_vnet_all(void) { return all; }

struct vsock *hil_vnet_by_id(uint32_t id) {
    for (struct vsock *s = all; s; s = s->next)
        if (s->id == id) return s;
    return NULL;
}

static void put_u16(uint8_t *p, uint16_t v) {
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
}
static void put_u32(uint8_t *p, uint32_t v) {
    for (int i = 0; i < 4; i++) p[i] = (uint8_t)(v >> (8 * i));
}
/* id, then an IPv4 endpoint (address in network order, port little-endian). */
static size_t endpoint_head(uint8_t *head, uint32_t id, const struct sockaddr_in *a) {
    put_u32(head, id);
    memcpy(head + 4, &a->sin_addr.s_addr, 4);
    put_u16(head + 8, ntohs(a->sin_port));
    return 10;
}

void hil_vnet_send_id(uint8_t type, uint32_t id) {
    uint8_t head[4];
    put_u32(head, id);
    hil_link_send_locked(type, head, 4, NULL, 0);
}

/* Gives `s` a descriptor (on /dev/null, so its number is the app's own). */
static bool give_fd(struct vsock *s) {
    int fd = open("/dev/null", O_RDWR | O_CLOEXEC);
    if (fd < 0) return false;
    if (fd >= MAX_FD) {
        __real_close(fd);
        errno = EMFILE;
        return false;
    }
    s->fd = fd;
    by_fd[fd] = s;
    return true;
}

/* A socket without a descriptor yet. */
struct vsock *hil_vnet_new_sock(int type, uint32_t id) {
    struct vsock *s = calloc(1, sizeof *s);
    if (!s) {
        errno = ENOMEM;
        return NULL;
    }
    s->fd = -1;
    s->id = id;
    s->type = type;
    s->mcast_ttl = 64; /* CONFIG_LWIP_IP_DEFAULT_TTL's default */
    s->next = all;
    all = s;
    return s;
}

static void free_vsock(struct vsock *s) {
    for (struct vsock **p = &all; *p; p = &(*p)->next)
        if (*p == s) {
            *p = s->next;
            break;
        }
    if (s->fd >= 0) by_fd[s->fd] = NULL;
    for (struct dgram *d = s->dq_head, *next; d; d = next) {
        next = d->next;
        free(d);
    }
    for (int i = 0; i < s->backlog_len; i++) {
        hil_vnet_send_id(HIL_MSG_CLOSE, s->backlog[i]->id);
        free_vsock(s->backlog[i]);
    }
    free(s->rx);
    free(s);
}

/* Returns -1 with errno = e. */
static int fail(int e) {
    errno = e;
    return -1;
}

/* The socket's own port: the one bound, else an ephemeral one of its id. */
static uint16_t local_port(const struct vsock *s) { return s->bound ? s->port : (uint16_t)(49152 + s->id % 16384); }

/* Wait deadline for a socket timeout of `ms` milliseconds (0: none). */
static uint64_t ms_deadline(uint32_t ms) {
    if (ms == 0) return HIL_FOREVER;
    return hil_ticks_deadline_ns((TickType_t)(ms / portTICK_PERIOD_MS));
}

int hil_vnet_socket(int domain, int type, int protocol) {
    (void)protocol;
    int base = type & ~(SOCK_NONBLOCK | SOCK_CLOEXEC);
    if (domain != AF_INET) return fail(EAFNOSUPPORT);
    if (base != SOCK_STREAM && base != SOCK_DGRAM) return fail(EPROTONOSUPPORT);
    hil_lock();
    struct vsock *s = hil_vnet_new_sock(base, next_id++);
    int fd = -1;
    if (s && give_fd(s)) {
        s->nonblock = (type & SOCK_NONBLOCK) != 0;
        fd = s->fd;
    } else if (s) {
        free_vsock(s);
    }
    hil_unlock();
    return fd;
}

int hil_vnet_close(int fd) {
    hil_lock();
    struct vsock *s = hil_vnet_lookup(fd);
    if (s) {
        if (s->state != VS_NEW && s->state != VS_CLOSED) hil_vnet_send_id(HIL_MSG_CLOSE, s->id);
        else if (s->type == SOCK_DGRAM && s->bound) hil_vnet_send_id(HIL_MSG_CLOSE, s->id);
        free_vsock(s);
    }
    hil_unlock();
    return __real_close(fd);
}

static const struct sockaddr_in *as_in(const struct sockaddr *addr, socklen_t len) {
    if (!addr || len < (socklen_t)sizeof(struct sockaddr_in) || addr->sa_family != AF_INET) return NULL;
    return (const struct sockaddr_in *)addr;
}

int hil_vnet_bind(int fd, const struct sockaddr *addr, socklen_t len) {
    const struct sockaddr_in *in = as_in(addr, len);
    if (!in) return fail(EAFNOSUPPORT);
    hil_lock();
    struct vsock *s = hil_vnet_lookup(fd);
    int rc = 0;
    if (s->bound) {
        rc = fail(EINVAL);
    } else {
        s->bound = true;
        s->port = ntohs(in->sin_port);
        if (s->type == SOCK_DGRAM) {
            uint8_t head[6];
            put_u32(head, s->id);
            put_u16(head + 4, s->port);
            hil_link_send_locked(HIL_MSG_UDP_BIND, head, 6, NULL, 0);
        }
    }
    hil_unlock();
    return rc;
}

int hil_vnet_listen(int fd, int backlog) {
    (void)backlog;
    hil_lock();
    struct vsock *s = hil_vnet_lookup(fd);
    int rc = 0;
    if (s->type != SOCK_STREAM) rc = fail(EOPNOTSUPP);
    else if (!s->bound) rc = fail(EDESTADDRREQ);
    else if (s->state == VS_NEW) {
        s->state = VS_LISTENING;
        uint8_t head[6];
        put_u32(head, s->id);
        put_u16(head + 4, s->port);
        hil_link_send_locked(HIL_MSG_TCP_LISTEN, head, 6, NULL, 0);
    }
    hil_unlock();
    return rc;
}

int hil_vnet_connect(int fd, const struct sockaddr *addr, socklen_t len) {
    const struct sockaddr_in *in = as_in(addr, len);
    if (!in) return fail(EAFNOSUPPORT);
    hil_lock();
    struct vsock *s = hil_vnet_lookup(fd);
    int rc = 0;
    if (s->type == SOCK_DGRAM) {
        s->peer = *in; /* the default destination */
        s->state = VS_CONNECTED;
    } else if (s->state == VS_CONNECTED) {
        rc = fail(EISCONN);
    } else if (s->state == VS_CONNECTING) {
        rc = fail(EALREADY);
    } else if (s->state != VS_NEW) {
        rc = fail(EINVAL);
    } else {
        s->peer = *in;
        s->state = VS_CONNECTING;
        uint8_t head[10];
        endpoint_head(head, s->id, in);
        hil_link_send_locked(HIL_MSG_TCP_CONNECT, head, sizeof head, NULL, 0);
        if (s->nonblock) {
            rc = fail(EINPROGRESS);
        } else {
            while (s->state == VS_CONNECTING) hil_wait_locked(hil_vnet_event(), HIL_FOREVER);
            if (s->state != VS_CONNECTED) {
                rc = fail(s->error ? s->error : ECONNREFUSED);
                s->error = 0;
            }
        }
    }
    hil_unlock();
    return rc;
}

int hil_vnet_accept(int fd, struct sockaddr *addr, socklen_t *len, int flags) {
    hil_lock();
    struct vsock *s = hil_vnet_lookup(fd);
    int rc;
    if (s->state != VS_LISTENING) {
        rc = fail(EINVAL);
    } else {
        uint64_t deadline = ms_deadline(s->rcvtimeo_ms);
        bool timed_out = false;
        while (s->backlog_len == 0 && !s->nonblock && !timed_out) timed_out = !hil_wait_locked(hil_vnet_event(), deadline);
        if (s->backlog_len == 0) {
            rc = fail(EAGAIN);
        } else {
            struct vsock *c = s->backlog[0];
            if (!give_fd(c)) {
                rc = -1;
            } else {
                c->nonblock = (flags & SOCK_NONBLOCK) != 0;
                memmove(&s->backlog[0], &s->backlog[1], sizeof s->backlog[0] * (size_t)(s->backlog_len - 1));
                s->backlog_len--;
                if (addr && len) {
                    socklen_t n = *len < (socklen_t)sizeof c->peer ? *len : (socklen_t)sizeof c->peer;
                    memcpy(addr, &c->peer, n);
                    *len = sizeof c->peer;
                }
                rc = c->fd;
            }
        }
    }
    hil_unlock();
    return rc;
}

ssize_t hil_vnet_send(int fd, const void *buf, size_t n, int flags) {
    (void)flags;
    hil_lock();
    struct vsock *s = hil_vnet_lookup(fd);
    ssize_t rc;
    if (s->type == SOCK_DGRAM) {
        hil_unlock();
        if (s->state != VS_CONNECTED) return fail(EDESTADDRREQ);
        return hil_vnet_sendto(fd, buf, n, flags, (const struct sockaddr *)&s->peer, sizeof s->peer);
    }
    if (s->reset) rc = fail(ECONNRESET);
    else if (s->state != VS_CONNECTED || s->shut_wr) rc = fail(s->state == VS_CONNECTING ? EAGAIN : ENOTCONN);
    else {
        uint8_t head[4];
        put_u32(head, s->id);
        hil_link_send_locked(HIL_MSG_TCP_SEND, head, 4, buf, n);
        rc = (ssize_t)n;
    }
    hil_unlock();
    return rc;
}

ssize_t hil_vnet_sendto(int fd, const void *buf, size_t n, int flags, const struct sockaddr *addr, socklen_t len) {
    hil_lock();
    struct vsock *s = hil_vnet_lookup(fd);
    bool stream = s->type == SOCK_STREAM;
    hil_unlock();
    if (stream) return hil_vnet_send(fd, buf, n, flags);
    const struct sockaddr_in *to = as_in(addr, len);
    if (!to) return fail(addr ? EAFNOSUPPORT : EDESTADDRREQ);
    hil_lock();
    uint8_t head[10];
    endpoint_head(head, s->id, to);
    hil_link_send_locked(HIL_MSG_UDP_SEND, head, sizeof head, buf, n);
    if (IN_MULTICAST(ntohl(to->sin_addr.s_addr)) && s->mcast_loop) {
        /* IP_MULTICAST_LOOP: the robot's own members of the group hear it too, as lwIP loops it
         * back through its netif */
        struct sockaddr_in self = {.sin_family = AF_INET, .sin_port = htons(local_port(s))};
        self.sin_addr.s_addr = inet_addr(HIL_VNET_OWN_ADDRESS);
        hil_vnet_deliver_group(to, &self, buf, n);
        hil_wake_locked(hil_vnet_event());
    }
    hil_unlock();
    return (ssize_t)n;
}

ssize_t hil_vnet_recvfrom(int fd, void *buf, size_t n, int flags, struct sockaddr *addr, socklen_t *len) {
    hil_lock();
    struct vsock *s = hil_vnet_lookup(fd);
    ssize_t rc;
    bool dontwait = s->nonblock || (flags & MSG_DONTWAIT);
    if (s->type == SOCK_STREAM && s->state != VS_CONNECTED && s->state != VS_CLOSED) {
        rc = fail(ENOTCONN);
        goto out;
    }
    uint64_t deadline = ms_deadline(s->rcvtimeo_ms);
    bool timed_out = false;
    while (!hil_vnet_readable(s) && !dontwait && !timed_out) timed_out = !hil_wait_locked(hil_vnet_event(), deadline);
    if (!hil_vnet_readable(s)) {
        rc = fail(EAGAIN);
    } else if (s->type == SOCK_DGRAM) {
        struct dgram *d = s->dq_head;
        size_t take = d->len < n ? d->len : n;
        memcpy(buf, d->data, take);
        if (addr && len) {
            socklen_t m = *len < (socklen_t)sizeof d->from ? *len : (socklen_t)sizeof d->from;
            memcpy(addr, &d->from, m);
            *len = sizeof d->from;
        }
        if (!(flags & MSG_PEEK)) {
            s->dq_head = d->next;
            if (!s->dq_head) s->dq_tail = NULL;
            free(d);
        }
        rc = (ssize_t)take;
    } else if (s->rx_len > 0) {
        size_t take = s->rx_len < n ? s->rx_len : n;
        memcpy(buf, s->rx, take);
        if (!(flags & MSG_PEEK)) {
            memmove(s->rx, s->rx + take, s->rx_len - take);
            s->rx_len -= take;
        }
        if (addr && len) {
            socklen_t m = *len < (socklen_t)sizeof s->peer ? *len : (socklen_t)sizeof s->peer;
            memcpy(addr, &s->peer, m);
            *len = sizeof s->peer;
        }
        rc = (ssize_t)take;
    } else if (s->reset) {
        rc = fail(ECONNRESET);
    } else {
        rc = 0; /* the peer closed: end of stream */
    }
out:
    hil_unlock();
    return rc;
}

ssize_t hil_vnet_recv(int fd, void *buf, size_t n, int flags) { return hil_vnet_recvfrom(fd, buf, n, flags, NULL, NULL); }

int hil_vnet_shutdown(int fd, int how) {
    hil_lock();
    struct vsock *s = hil_vnet_lookup(fd);
    int rc = 0;
    if (s->type != SOCK_STREAM || s->state != VS_CONNECTED) rc = fail(ENOTCONN);
    else if ((how == SHUT_WR || how == SHUT_RDWR) && !s->shut_wr) {
        s->shut_wr = true;
        hil_vnet_send_id(HIL_MSG_CLOSE, s->id);
    }
    hil_unlock();
    return rc;
}

/* IP_ADD_MEMBERSHIP / IP_DROP_MEMBERSHIP of `s` (struct ip_mreq), as lwIP answers them: a group
 * that is not multicast, or a drop of one not joined, is EADDRNOTAVAIL; a second join of a group
 * is a no-op; more than GROUPS_MAX groups is ENOMEM. */
static int membership(struct vsock *s, bool join, const void *value, socklen_t len) {
    if (!value || len < (socklen_t)sizeof(struct ip_mreq)) return fail(EINVAL);
    if (s->type != SOCK_DGRAM) return fail(ENOPROTOOPT);
    const struct ip_mreq *m = value;
    struct in_addr group = m->imr_multiaddr;
    if (!IN_MULTICAST(ntohl(group.s_addr))) return fail(EADDRNOTAVAIL);
    int at = -1;
    for (int i = 0; i < s->group_count; i++)
        if (s->groups[i].s_addr == group.s_addr) at = i;
    if (join) {
        if (at >= 0) return 0;
        if (s->group_count == GROUPS_MAX) return fail(ENOMEM);
        s->groups[s->group_count++] = group;
        return 0;
    }
    if (at < 0) return fail(EADDRNOTAVAIL);
    s->groups[at] = s->groups[--s->group_count];
    return 0;
}

/* The IPPROTO_IP options of `s`: lwIP reads TTL and LOOP as one byte (u8_t), IF as a struct
 * in_addr. */
static int ip_option(struct vsock *s, int name, const void *value, socklen_t len) {
    switch (name) {
    case IP_ADD_MEMBERSHIP:
    case IP_DROP_MEMBERSHIP:
        return membership(s, name == IP_ADD_MEMBERSHIP, value, len);
    case IP_MULTICAST_TTL:
    case IP_MULTICAST_LOOP:
        if (!value || len < 1) return fail(EINVAL);
        if (s->type != SOCK_DGRAM) return fail(ENOPROTOOPT);
        if (name == IP_MULTICAST_TTL) s->mcast_ttl = *(const uint8_t *)value;
        else s->mcast_loop = *(const uint8_t *)value != 0;
        return 0;
    case IP_MULTICAST_IF:
        if (!value || len < (socklen_t)sizeof(struct in_addr)) return fail(EINVAL);
        if (s->type != SOCK_DGRAM) return fail(ENOPROTOOPT);
        memcpy(&s->mcast_if, value, sizeof s->mcast_if);
        return 0;
    }
    return 0; /* IP_TOS, IP_TTL…: no effect here */
}

int hil_vnet_setsockopt(int fd, int level, int name, const void *value, socklen_t len) {
    hil_lock();
    struct vsock *s = hil_vnet_lookup(fd);
    int rc = 0;
    if (level == IPPROTO_IP) {
        rc = ip_option(s, name, value, len);
    } else if (level == SOL_SOCKET && name == SO_RCVTIMEO) {
        if (!value || len < (socklen_t)sizeof(struct timeval)) rc = fail(EINVAL);
        else {
            const struct timeval *tv = value;
            s->rcvtimeo_ms = (uint32_t)(tv->tv_sec * 1000 + tv->tv_usec / 1000);
        }
    }
    /* everything else (SO_REUSEADDR, TCP_NODELAY, SO_SNDTIMEO, keep-alive…) has no effect here */
    hil_unlock();
    return rc;
}

int hil_vnet_getsockopt(int fd, int level, int name, void *value, socklen_t *len) {
    if (level == IPPROTO_IP && (name == IP_MULTICAST_TTL || name == IP_MULTICAST_LOOP || name == IP_MULTICAST_IF)) {
        /* lwIP writes one byte (TTL, LOOP) or a struct in_addr (IF), and leaves *len as it was */
        socklen_t need = name == IP_MULTICAST_IF ? (socklen_t)sizeof(struct in_addr) : 1;
        if (!value || !len || *len < need) return fail(EINVAL);
        hil_lock();
        struct vsock *s = hil_vnet_lookup(fd);
        if (name == IP_MULTICAST_TTL) *(uint8_t *)value = s->mcast_ttl;
        else if (name == IP_MULTICAST_LOOP) *(uint8_t *)value = s->mcast_loop;
        else memcpy(value, &s->mcast_if, sizeof s->mcast_if);
        hil_unlock();
        return 0;
    }
    if (!value || !len || *len < (socklen_t)sizeof(int)) return fail(EINVAL);
    hil_lock();
    struct vsock *s = hil_vnet_lookup(fd);
    int v = 0;
    if (level == SOL_SOCKET && name == SO_ERROR) {
        v = s->error;
        s->error = 0;
    } else if (level == SOL_SOCKET && name == SO_TYPE) {
        v = s->type;
    } else if (level == SOL_SOCKET && name == SO_RCVTIMEO && *len >= (socklen_t)sizeof(struct timeval)) {
        struct timeval tv = {.tv_sec = s->rcvtimeo_ms / 1000, .tv_usec = (s->rcvtimeo_ms % 1000) * 1000};
        memcpy(value, &tv, sizeof tv);
        *len = sizeof tv;
        hil_unlock();
        return 0;
    }
    memcpy(value, &v, sizeof v);
    *len = sizeof v;
    hil_unlock();
    return 0;
}

int hil_vnet_fcntl(int fd, int cmd, long arg) {
    hil_lock();
    struct vsock *s = hil_vnet_lookup(fd);
    int rc = 0;
    if (cmd == F_GETFL) rc = O_RDWR | (s->nonblock ? O_NONBLOCK : 0);
    else if (cmd == F_SETFL) s->nonblock = (arg & O_NONBLOCK) != 0;
    hil_unlock();
    return rc;
}

int hil_vnet_ioctl(int fd, unsigned long request, void *arg) {
    hil_lock();
    struct vsock *s = hil_vnet_lookup(fd);
    int rc = 0;
    if (request == FIONBIO && arg) s->nonblock = *(int *)arg != 0;
    else if (request == FIONREAD && arg) *(int *)arg = (int)(s->type == SOCK_DGRAM ? (s->dq_head ? s->dq_head->len : 0) : s->rx_len);
    else rc = fail(EINVAL);
    hil_unlock();
    return rc;
}

int hil_vnet_getname(int fd, struct sockaddr *addr, socklen_t *len, bool peer) {
    if (!addr || !len) return fail(EINVAL);
    hil_lock();
    struct vsock *s = hil_vnet_lookup(fd);
    struct sockaddr_in a = {.sin_family = AF_INET};
    int rc = 0;
    if (peer) {
        if (s->state == VS_CONNECTED) a = s->peer;
        else rc = fail(ENOTCONN);
    } else {
        a.sin_addr.s_addr = inet_addr(HIL_VNET_OWN_ADDRESS);
        a.sin_port = htons(local_port(s));
    }
    if (rc == 0) {
        socklen_t n = *len < (socklen_t)sizeof a ? *len : (socklen_t)sizeof a;
        memcpy(addr, &a, n);
        *len = sizeof a;
    }
    hil_unlock();
    return rc;
}

