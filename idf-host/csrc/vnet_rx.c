/* The rig's sockets (virtual clock), the receiving side: what the rig delivers — connections,
 * data, EOF, resets, datagrams (to a socket, or to a multicast group's members), through the handlers hil_vnet_init registers with the port — and
 * the waits for it: readiness, lwIP's poll and select on the rig's sockets. Timeouts follow
 * ESP-IDF's lwIP port: select/poll in milliseconds, waited in whole ticks (ms / portTICK_PERIOD_MS). */
#define _GNU_SOURCE
#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include "vnet_sock.h"

#define RX_MAX (1024 * 1024)

/* every socket wait blocks on this and re-checks its condition when woken */
static const char net_event = 0;

const void *hil_vnet_event(void) { return &net_event; }

static uint16_t get_u16(const uint8_t *p) { return (uint16_t)(p[0] | p[1] << 8); }
static uint32_t get_u32(const uint8_t *p) {
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

static void read_endpoint(const uint8_t *p, struct sockaddr_in *a) {
    memset(a, 0, sizeof *a);
    a->sin_family = AF_INET;
    memcpy(&a->sin_addr.s_addr, p, 4);
    a->sin_port = htons(get_u16(p + 4));
}

bool hil_vnet_readable(const struct vsock *s) {
    if (s->state == VS_LISTENING) return s->backlog_len > 0;
    if (s->type == SOCK_DGRAM) return s->dq_head != NULL;
    return s->rx_len > 0 || s->eof || s->reset || (s->state == VS_CLOSED && s->error);
}

static bool writable(const struct vsock *s) {
    if (s->type == SOCK_DGRAM) return true;
    return s->state == VS_CONNECTED || s->reset || (s->state == VS_CLOSED && s->error);
}

/* ms of a select/poll timeout as lwIP counts it; -1 for none. */
static uint64_t wait_deadline(long ms) {
    if (ms < 0) return HIL_FOREVER;
    return hil_ticks_deadline_ns((TickType_t)((unsigned long)ms / portTICK_PERIOD_MS));
}

/* Readiness of one descriptor (a rig socket, or a host one polled without waiting). */
static short ready_events(int fd, short want) {
    struct vsock *s = hil_vnet_lookup(fd);
    if (!s) {
        struct pollfd p = {.fd = fd, .events = want};
        return __real_poll(&p, 1, 0) > 0 ? p.revents : 0;
    }
    short got = 0;
    if ((want & POLLIN) && hil_vnet_readable(s)) got |= POLLIN;
    if ((want & POLLOUT) && writable(s)) got |= POLLOUT;
    if (s->reset || (s->state == VS_CLOSED && s->error)) got |= POLLERR;
    if (s->eof) got |= POLLHUP;
    return got;
}

int hil_vnet_poll(struct pollfd *fds, nfds_t nfds, int timeout_ms) {
    hil_lock();
    uint64_t deadline = timeout_ms == 0 ? 0 : wait_deadline(timeout_ms);
    int ready;
    for (;;) {
        ready = 0;
        for (nfds_t i = 0; i < nfds; i++) {
            fds[i].revents = fds[i].fd < 0 ? 0 : ready_events(fds[i].fd, fds[i].events);
            if (fds[i].revents) ready++;
        }
        if (ready || timeout_ms == 0 || !hil_wait_locked(&net_event, deadline)) break;
    }
    if (!ready) /* woken by the timeout: one last look */
        for (nfds_t i = 0; i < nfds; i++) {
            fds[i].revents = fds[i].fd < 0 ? 0 : ready_events(fds[i].fd, fds[i].events);
            if (fds[i].revents) ready++;
        }
    hil_unlock();
    return ready;
}


int hil_vnet_select(int nfds, fd_set *r, fd_set *w, fd_set *e, struct timeval *timeout, const bool *stop) {
    if (nfds < 0 || nfds > FD_SETSIZE) {
        errno = EINVAL;
        return -1;
    }
    fd_set in_r, in_w, in_e;
    FD_ZERO(&in_r);
    FD_ZERO(&in_w);
    FD_ZERO(&in_e);
    if (r) in_r = *r;
    if (w) in_w = *w;
    if (e) in_e = *e;
    bool poll_only = timeout && timeout->tv_sec == 0 && timeout->tv_usec == 0;
    long ms = -1;
    if (timeout && !poll_only) {
        ms = (long)timeout->tv_sec * 1000 + ((long)timeout->tv_usec + 500) / 1000;
        if (ms <= 0) ms = 1;
    }
    hil_lock();
    uint64_t deadline = poll_only ? 0 : wait_deadline(ms);
    int ready;
    bool last_look = false;
    for (;;) {
        ready = 0;
        if (r) FD_ZERO(r);
        if (w) FD_ZERO(w);
        if (e) FD_ZERO(e);
        for (int fd = 0; fd < nfds; fd++) {
            short want = (FD_ISSET(fd, &in_r) ? POLLIN : 0) | (FD_ISSET(fd, &in_w) ? POLLOUT : 0);
            if (!want && !FD_ISSET(fd, &in_e)) continue;
            short got = ready_events(fd, want);
            if (r && FD_ISSET(fd, &in_r) && (got & (POLLIN | POLLHUP | POLLERR))) FD_SET(fd, r), ready++;
            if (w && FD_ISSET(fd, &in_w) && (got & (POLLOUT | POLLERR))) FD_SET(fd, w), ready++;
            if (e && FD_ISSET(fd, &in_e) && (got & POLLERR)) FD_SET(fd, e), ready++;
        }
        if (ready || poll_only || last_look || (stop && *stop)) break;
        last_look = !hil_wait_locked(&net_event, deadline);
    }
    hil_unlock();
    return ready;
}

/* ---- deliveries from the rig ---- */

static void rx_append(struct vsock *s, const uint8_t *p, size_t n) {
    if (s->rx_len + n > RX_MAX) {
        hil_log('W', "hil-net", "socket %d: receive buffer full, %zu bytes dropped", s->fd, n);
        return;
    }
    if (s->rx_len + n > s->rx_cap) {
        size_t cap = s->rx_cap ? s->rx_cap : 1024;
        while (cap < s->rx_len + n) cap *= 2;
        uint8_t *grown = realloc(s->rx, cap);
        if (!grown) return;
        s->rx = grown;
        s->rx_cap = cap;
    }
    memcpy(s->rx + s->rx_len, p, n);
    s->rx_len += n;
}

/* A delivery of the rig's (TCP_* or UDP_DATA: u32 socket id first), through the handler table. */
static void deliver(uint8_t type, const uint8_t *p, size_t n, uint64_t at_ns) {
    (void)at_ns;
    if (n < 4) return;
    struct vsock *s = hil_vnet_by_id(get_u32(p));
    switch (type) {
    case HIL_MSG_TCP_CONNECTED:
        if (s && s->state == VS_CONNECTING) s->state = VS_CONNECTED;
        break;
    case HIL_MSG_TCP_REFUSED:
        if (s && s->state == VS_CONNECTING && n >= 8) {
            s->state = VS_CLOSED;
            s->error = (int)get_u32(p + 4);
        }
        break;
    case HIL_MSG_TCP_ACCEPTED:
        if (n < 14) return;
        struct vsock *c = s && s->state == VS_LISTENING && s->backlog_len < BACKLOG_MAX
                              ? hil_vnet_new_sock(SOCK_STREAM, get_u32(p + 4))
                              : NULL;
        if (c) {
            c->state = VS_CONNECTED;
            read_endpoint(p + 8, &c->peer);
            s->backlog[s->backlog_len++] = c;
        } else {
            hil_vnet_send_id(HIL_MSG_CLOSE, get_u32(p + 4)); /* nobody listens (or the backlog is full) */
        }
        break;
    case HIL_MSG_TCP_DATA:
        if (s && s->type == SOCK_STREAM) rx_append(s, p + 4, n - 4);
        break;
    case HIL_MSG_TCP_EOF:
        if (s) s->eof = true;
        break;
    case HIL_MSG_TCP_RESET:
        if (s) {
            s->reset = true;
            if (s->state == VS_CONNECTING) {
                s->state = VS_CLOSED;
                s->error = ECONNREFUSED;
            }
        }
        break;
    case HIL_MSG_UDP_DATA:
        if (s && s->type == SOCK_DGRAM && n >= 10) {
            struct sockaddr_in from;
            read_endpoint(p + 4, &from);
            hil_vnet_enqueue(s, &from, p + 10, n - 10);
        }
        break;
    }
    hil_wake_locked(&net_event);
}

/* A datagram to a multicast group (UDP_MULTICAST: group endpoint, from endpoint, data). */
static void deliver_group(uint8_t type, const uint8_t *p, size_t n, uint64_t at_ns) {
    (void)type;
    (void)at_ns;
    if (n < 12) return;
    struct sockaddr_in group, from;
    read_endpoint(p, &group);
    read_endpoint(p + 6, &from);
    hil_vnet_deliver_group(&group, &from, p + 12, n - 12);
    hil_wake_locked(&net_event);
}

void hil_vnet_enqueue(struct vsock *s, const struct sockaddr_in *from, const uint8_t *data, size_t len) {
    struct dgram *d = malloc(sizeof *d + len);
    if (!d) return;
    d->from = *from;
    d->len = len;
    memcpy(d->data, data, len);
    d->next = NULL;
    if (s->dq_tail) s->dq_tail->next = d;
    else s->dq_head = d;
    s->dq_tail = d;
}

static bool joined(const struct vsock *s, struct in_addr group) {
    for (int i = 0; i < s->group_count; i++)
        if (s->groups[i].s_addr == group.s_addr) return true;
    return false;
}

void hil_vnet_deliver_group(const struct sockaddr_in *group, const struct sockaddr_in *from, const uint8_t *data,
                            size_t len) {
    for (struct vsock *s = hil_vnet_all(); s; s = s->next)
        if (s->type == SOCK_DGRAM && s->fd >= 0 && s->bound && s->port == ntohs(group->sin_port) &&
            joined(s, group->sin_addr))
            hil_vnet_enqueue(s, from, data, len);
}

void hil_vnet_init(void) {
    static const uint8_t types[] = {HIL_MSG_TCP_CONNECTED, HIL_MSG_TCP_REFUSED, HIL_MSG_TCP_ACCEPTED, HIL_MSG_TCP_DATA,
                                    HIL_MSG_TCP_EOF,       HIL_MSG_TCP_RESET,   HIL_MSG_UDP_DATA};
    for (size_t i = 0; i < sizeof types; i++) hil_link_on(types[i], deliver);
    hil_link_on(HIL_MSG_UDP_MULTICAST, deliver_group);
}
