/* The virtual clock's control channel: one stream socket to the rig, inherited as the descriptor
 * named by HIL_VCLOCK_FD. Every UART byte and socket operation of the app goes to the rig as a
 * message on it, in order, and when every task is blocked the app says so (IDLE, with its next
 * timeout); the rig then delivers what happens next and moves the clock (RESUME). So nothing the
 * app sent is still in flight when time moves, and everything the rig delivers at an instant is
 * there for the app at that instant.
 *
 * The layer on top of the runtime: it gives the port its idle exchange and its sender
 * (hil_port_use_virtual_clock), and applies what the rig delivers through the handlers the drivers
 * registered with the port (hil_link_on), so nothing below calls up into it.
 *
 * Frames both ways: u32 length (little-endian, of what follows), u8 type, payload. Integers are
 * little-endian, IPv4 addresses four bytes in network order. idf_host::vclock is the other end. */
#define _GNU_SOURCE
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include "hil_vlink.h"

#define OUT_CAP (64 * 1024)
#define MAX_FRAME (16u * 1024 * 1024)

static int link_fd = -1;
static uint8_t out[OUT_CAP];
static size_t out_len;
static uint8_t *in;
static size_t in_len, in_cap;

int hil_vlink_fd_from_env(void) {
    const char *text = getenv("HIL_VCLOCK_FD");
    if (!text || !*text) return -1;
    char *end;
    long fd = strtol(text, &end, 10);
    if (*end != '\0' || fd < 0 || fd > 1024) {
        fprintf(stderr, "hil: bad HIL_VCLOCK_FD '%s': expected a descriptor number\n", text);
        exit(2);
    }
    return (int)fd;
}

/* The rig is gone: nothing can move the clock any more. */
static void rig_gone(const char *what) __attribute__((noreturn));
static void rig_gone(const char *what) {
    fprintf(stderr, "hil: the rig's control channel %s; stopping\n", what);
    fflush(stdout);
    _exit(0);
}

static void write_all(const uint8_t *p, size_t n) {
    while (n > 0) {
        ssize_t w = __real_write(link_fd, p, n);
        if (w < 0 && errno == EINTR) continue;
        if (w <= 0) rig_gone("closed");
        p += w;
        n -= (size_t)w;
    }
}

static void flush(void) {
    write_all(out, out_len);
    out_len = 0;
}

static void put_u32(uint8_t *p, uint32_t v) {
    for (int i = 0; i < 4; i++) p[i] = (uint8_t)(v >> (8 * i));
}

static void send_locked(uint8_t type, const void *head, size_t head_len, const void *body, size_t body_len) {
    size_t frame = 5 + head_len + body_len;
    if (out_len + frame > OUT_CAP) flush();
    uint8_t header[5];
    put_u32(header, (uint32_t)(1 + head_len + body_len));
    header[4] = type;
    if (frame > OUT_CAP) { /* too large to queue: straight out, in order */
        write_all(header, 5);
        write_all(head, head_len);
        write_all(body, body_len);
        return;
    }
    memcpy(out + out_len, header, 5);
    if (head_len) memcpy(out + out_len + 5, head, head_len);
    if (body_len) memcpy(out + out_len + 5 + head_len, body, body_len);
    out_len += frame;
}

/* What the app said last, before it exits. */
static void flush_at_exit(void) {
    if (out_len > 0) write_all(out, out_len);
    out_len = 0;
}


/* Reads until `in` holds `n` bytes. */
static void fill(size_t n) {
    if (n > in_cap) {
        size_t cap = in_cap ? in_cap : 4096;
        while (cap < n) cap *= 2;
        uint8_t *grown = realloc(in, cap);
        if (!grown) rig_gone("sent a frame too large to hold");
        in = grown;
        in_cap = cap;
    }
    while (in_len < n) {
        ssize_t r = __real_read(link_fd, in + in_len, in_cap - in_len);
        if (r < 0 && errno == EINTR) continue;
        if (r <= 0) rig_gone("closed");
        in_len += (size_t)r;
    }
}

static uint32_t get_u32(const uint8_t *p) {
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

static uint64_t get_u64(const uint8_t *p) {
    uint64_t v = 0;
    for (int i = 7; i >= 0; i--) v = (v << 8) | p[i];
    return v;
}

/* Applies the frames in in[0..end) in order, as of run time `at_ns`. */
static void apply(size_t end, uint64_t at_ns) {
    for (size_t at = 0; at < end;) {
        uint32_t len = get_u32(in + at);
        uint8_t type = in[at + 4];
        const uint8_t *payload = in + at + 5;
        size_t n = len - 1;
        hil_link_handler handler = hil_link_handler_of(type);
        if (handler) handler(type, payload, n, at_ns);
        else if (type != HIL_MSG_RESUME) hil_log('E', "hil", "unknown message 0x%02x from the rig", type);
        at += 4 + (size_t)len;
    }
}

static uint64_t idle_locked(uint64_t next_timeout_ns) {
    uint8_t next[8];
    for (int i = 0; i < 8; i++) next[i] = (uint8_t)(next_timeout_ns >> (8 * i));
    send_locked(HIL_MSG_IDLE, next, 8, NULL, 0);
    flush();
    /* every frame up to RESUME first: what the rig delivers happens at the instant RESUME names */
    size_t end = 0;
    for (;;) {
        fill(end + 4);
        uint32_t len = get_u32(in + end);
        if (len == 0 || len > MAX_FRAME) rig_gone("sent a malformed frame");
        fill(end + 4 + (size_t)len);
        uint8_t type = in[end + 4];
        size_t n = len - 1;
        if (type == HIL_MSG_STOP) {
            apply(end, hil_now_ns());
            fflush(stdout);
            _exit(0);
        }
        if (type == HIL_MSG_UART_RX && n < 1) rig_gone("sent a malformed UART_RX");
        if (type == HIL_MSG_RESUME && n != 8) rig_gone("sent a malformed RESUME");
        end += 4 + (size_t)len;
        if (type == HIL_MSG_RESUME) break;
    }
    uint64_t resume_at = get_u64(in + end - 8);
    apply(end, resume_at);
    memmove(in, in + end, in_len - end);
    in_len -= end;
    return resume_at;
}

static const struct hil_virtual_link rig_link = {.idle_locked = idle_locked, .send_locked = send_locked};

void hil_vlink_init(int fd) {
    link_fd = fd;
    hil_port_use_virtual_clock(&rig_link);
    atexit(flush_at_exit);
    uint8_t version[4];
    put_u32(version, HIL_VLINK_VERSION);
    send_locked(HIL_MSG_HELLO, version, 4, NULL, 0);
}
