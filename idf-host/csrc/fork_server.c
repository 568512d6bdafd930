/* The fork server: with HIL_FORK_SERVER_FD set, the app's process starts once — dynamic linking,
 * the C library, the app's constructors, the drivers' registrations with the port — and then,
 * where a run would go on into app_main, waits on that descriptor (a SOCK_SEQPACKET socket to the
 * rig) for fork requests. Each request carries one run's descriptors and settings; the server
 * forks, and the child takes them over and goes on with main's start-up exactly as a process the
 * rig had started itself would: its own process group, its cgroup (entered before it runs a line
 * of the app; the reply waits for it), its CPUs, working directory and environment, the console on the run's pipes and
 * the control channel as descriptor 3. The server reaps its children and writes each one's wait
 * status into the status pipe its request gave; when the rig closes the socket it kills the
 * children left and exits. It writes nothing on its own console: what it has to say goes in its
 * replies (and a fork server whose start-up printed anything is not used: that output belongs
 * to every run).
 *
 * Messages, integers little-endian:
 * - ready (server → rig, once): u32 HIL_FORK_VERSION.
 * - request (rig → server): u32 length + CPU mask bytes (0: keep the server's), u32 length +
 *   working directory, u32 length + cgroup.procs path (0: none), u32 count, then count times
 *   u32 length + "KEY=VALUE" (the whole environment); SCM_RIGHTS: control, stdout, stderr,
 *   status, in that order.
 * - reply (server → rig): i32 child pid (or -errno: no child), i32 errno of entering the
 *   cgroup (0: entered, or none asked), then a message in words when something failed.
 * idf_host::fork_server is the other end. */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <sched.h>
#include <signal.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/prctl.h>
#include <sys/signalfd.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>
#include "hil_fork_server.h"
#include "hil_port.h"

#define HIL_FORK_VERSION 1u
#define REQUEST_CAP (1024 * 1024)
#define REQUEST_FDS 4
/* the control channel's descriptor in a run (idf_host::vclock::CHILD_FD) */
#define CONTROL_FD 3

int __real_open(const char *path, int flags, ...);

extern char **environ;

struct child {
    pid_t pid;
    int status_fd;
};

static struct child *children;
static size_t child_count, child_cap;

int hil_fork_server_fd_from_env(void) {
    const char *text = getenv("HIL_FORK_SERVER_FD");
    if (!text || !*text) return -1;
    char *end;
    long fd = strtol(text, &end, 10);
    if (*end != '\0' || fd < 3 || fd > 1024) {
        fprintf(stderr, "hil: bad HIL_FORK_SERVER_FD '%s': expected a descriptor number\n", text);
        exit(2);
    }
    return (int)fd;
}

static void put_u32(uint8_t *p, uint32_t v) {
    for (int i = 0; i < 4; i++) p[i] = (uint8_t)(v >> (8 * i));
}

static void send_all(int fd, const uint8_t *p, size_t n) {
    while (send(fd, p, n, MSG_NOSIGNAL) < 0 && errno == EINTR) {
    }
}

/* The reply to one request: pid or -errno, the cgroup's errno, words. */
static void reply(int server, int32_t pid, int32_t cgroup_errno, const char *words) {
    uint8_t msg[512];
    size_t len = strlen(words);
    if (len > sizeof msg - 8) len = sizeof msg - 8;
    put_u32(msg, (uint32_t)pid);
    put_u32(msg + 4, (uint32_t)cgroup_errno);
    memcpy(msg + 8, words, len);
    send_all(server, msg, 8 + len);
}

/* A request's fields, pointing into its message. */
struct request {
    const uint8_t *cpus;
    uint32_t cpus_len;
    const char *cwd;
    const char *cgroup_procs;
    char **env;
    int fds[REQUEST_FDS];
};

/* Reads a field at *at: a u32 length and that many bytes. False when the message ends early. */
static bool take(const uint8_t *msg, size_t len, size_t *at, const uint8_t **field, uint32_t *field_len) {
    if (len - *at < 4) return false;
    uint32_t n = (uint32_t)msg[*at] | (uint32_t)msg[*at + 1] << 8 | (uint32_t)msg[*at + 2] << 16 |
                 (uint32_t)msg[*at + 3] << 24;
    *at += 4;
    if (len - *at < n) return false;
    *field = msg + *at;
    *field_len = n;
    *at += n;
    return true;
}

static char *copy_string(const uint8_t *p, uint32_t n) {
    char *s = malloc((size_t)n + 1);
    if (!s) return NULL;
    memcpy(s, p, n);
    s[n] = '\0';
    return s;
}

static void free_request(struct request *r) {
    free((void *)r->cwd);
    free((void *)r->cgroup_procs);
    if (r->env)
        for (char **e = r->env; *e; e++) free(*e);
    free(r->env);
    memset(r, 0, sizeof *r);
}

/* Parses a request message; false with `why` set when it is malformed. */
static bool parse(const uint8_t *msg, size_t len, struct request *r, const char **why) {
    size_t at = 0;
    const uint8_t *field;
    uint32_t n;
    *why = "a truncated request";
    if (!take(msg, len, &at, &r->cpus, &r->cpus_len)) return false;
    if (!take(msg, len, &at, &field, &n)) return false;
    r->cwd = copy_string(field, n);
    if (!take(msg, len, &at, &field, &n)) return false;
    r->cgroup_procs = n ? copy_string(field, n) : NULL;
    if (len - at < 4) return false;
    uint32_t count = (uint32_t)msg[at] | (uint32_t)msg[at + 1] << 8 | (uint32_t)msg[at + 2] << 16 |
                     (uint32_t)msg[at + 3] << 24;
    at += 4;
    if (count > len / 4) return false;
    r->env = calloc((size_t)count + 1, sizeof *r->env);
    if (!r->env || !r->cwd) {
        *why = "out of memory";
        return false;
    }
    for (uint32_t i = 0; i < count; i++) {
        if (!take(msg, len, &at, &field, &n)) return false;
        if (!memchr(field, '=', n)) {
            *why = "an environment entry without '='";
            return false;
        }
        r->env[i] = copy_string(field, n);
        if (!r->env[i]) {
            *why = "out of memory";
            return false;
        }
    }
    if (at != len) {
        *why = "bytes after the environment";
        return false;
    }
    return true;
}

/* Enters the cgroup whose cgroup.procs is `procs` (the writer itself, as a fresh process's
 * launcher does before exec: far cheaper than moving another process); 0 or the errno. */
static int enter_cgroup(const char *procs) {
    int fd = __real_open(procs, O_WRONLY | O_CLOEXEC);
    if (fd < 0) return errno;
    int err = __real_write(fd, "0", 1) == 1 ? 0 : errno;
    __real_close(fd);
    return err;
}

/* In the child: takes the run's descriptors and settings over; returns to main's start-up.
 * `entered`: where it says whether it entered the run's cgroup (-1: none asked). */
static void become_run(const sigset_t *mask, struct request *r, int entered) {
    pid_t server_pid = getppid();
    /* a child outlives neither the server nor, through it, the rig */
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (getppid() != server_pid) _exit(137);
    setpgid(0, 0);
    if (entered >= 0) {
        /* before a line of the app runs: everything it starts is in the run's cgroup */
        uint8_t word[4];
        put_u32(word, (uint32_t)enter_cgroup(r->cgroup_procs));
        while (__real_write(entered, word, 4) < 0 && errno == EINTR) {
        }
    }
    if (r->cpus_len > 0) sched_setaffinity(0, r->cpus_len, (const cpu_set_t *)r->cpus);
    dup2(r->fds[1], 1);
    dup2(r->fds[2], 2);
    dup2(r->fds[0], CONTROL_FD);
    /* the server's socket, its signal descriptor, the other runs' status pipes, the originals */
    closefrom(CONTROL_FD + 1);
    if (r->cwd[0] && chdir(r->cwd) != 0) {
        fprintf(stderr, "hil: cannot enter the run's directory %s: %s\n", r->cwd, strerror(errno));
        _exit(2);
    }
    environ = r->env; /* the run's whole environment, kept for the process's life */
    r->env = NULL;
    free_request(r);
    free(children);
    children = NULL;
    child_count = child_cap = 0;
    sigprocmask(SIG_SETMASK, mask, NULL);
}

static void remember(pid_t pid, int status_fd) {
    if (child_count == child_cap) {
        size_t cap = child_cap ? child_cap * 2 : 8;
        struct child *grown = realloc(children, cap * sizeof *grown);
        if (!grown) {
            __real_close(status_fd);
            return;
        }
        children = grown;
        child_cap = cap;
    }
    children[child_count++] = (struct child){pid, status_fd};
}

/* Reaps every child that has ended and hands its wait status to its run. */
static void reap(void) {
    int status;
    pid_t pid;
    while ((pid = waitpid(-1, &status, WNOHANG)) > 0) {
        for (size_t i = 0; i < child_count; i++) {
            if (children[i].pid != pid) continue;
            uint8_t word[4];
            put_u32(word, (uint32_t)status);
            while (__real_write(children[i].status_fd, word, 4) < 0 && errno == EINTR) {
            }
            __real_close(children[i].status_fd);
            children[i] = children[--child_count];
            break;
        }
    }
}

/* One request: forks its run. True in the child, set up as the run's process. */
static bool serve_request(int server, const sigset_t *mask, const uint8_t *msg, ssize_t len, struct msghdr *hdr) {
    struct request r;
    memset(&r, 0, sizeof r);
    for (int i = 0; i < REQUEST_FDS; i++) r.fds[i] = -1;
    int received = 0;
    for (struct cmsghdr *c = CMSG_FIRSTHDR(hdr); c; c = CMSG_NXTHDR(hdr, c)) {
        if (c->cmsg_level != SOL_SOCKET || c->cmsg_type != SCM_RIGHTS) continue;
        size_t n = (c->cmsg_len - CMSG_LEN(0)) / sizeof(int);
        int *fds = (int *)CMSG_DATA(c);
        for (size_t i = 0; i < n; i++) {
            if (received < REQUEST_FDS) r.fds[received] = fds[i];
            else __real_close(fds[i]);
            received++;
        }
    }
    const char *why = NULL;
    if (hdr->msg_flags & (MSG_TRUNC | MSG_CTRUNC)) why = "a request larger than the server takes";
    else if (received != REQUEST_FDS) why = "a request without its four descriptors";
    else if (parse(msg, (size_t)len, &r, &why)) why = NULL;
    int entered[2] = {-1, -1};
    if (!why && r.cgroup_procs && pipe2(entered, O_CLOEXEC) != 0) why = "no pipe for the cgroup's answer";
    pid_t pid = why ? -1 : fork();
    if (pid == 0) {
        if (entered[0] >= 0) __real_close(entered[0]);
        become_run(mask, &r, entered[1]);
        return true;
    }
    int fork_errno = errno;
    int cgroup_errno = 0;
    if (pid > 0) {
        if (r.cgroup_procs) {
            /* the reply waits for the child's word, as a launcher waits for its child's exec */
            __real_close(entered[1]);
            entered[1] = -1;
            uint8_t word[4];
            size_t got = 0;
            while (got < 4) {
                ssize_t n = __real_read(entered[0], word + got, 4 - got);
                if (n < 0 && errno == EINTR) continue;
                if (n <= 0) break;
                got += (size_t)n;
            }
            cgroup_errno = got == 4 ? (int)((uint32_t)word[0] | (uint32_t)word[1] << 8 | (uint32_t)word[2] << 16 |
                                            (uint32_t)word[3] << 24)
                                    : ECHILD;
        }
        remember(pid, r.fds[3]);
        r.fds[3] = -1;
    }
    for (int i = 0; i < 2; i++)
        if (entered[i] >= 0) __real_close(entered[i]);
    for (int i = 0; i < REQUEST_FDS; i++)
        if (r.fds[i] >= 0) __real_close(r.fds[i]);
    if (pid > 0) {
        reply(server, pid, cgroup_errno, cgroup_errno ? "the run's cgroup could not be entered" : "");
    } else if (why) {
        reply(server, -EINVAL, 0, why);
    } else {
        char words[96];
        snprintf(words, sizeof words, "fork: %s", strerror(fork_errno));
        reply(server, -fork_errno, 0, words);
    }
    free_request(&r);
    return false;
}

/* The rig is gone: no child outlives it. */
static void stop_children(void) __attribute__((noreturn));
static void stop_children(void) {
    for (size_t i = 0; i < child_count; i++) {
        kill(-children[i].pid, SIGKILL);
        kill(children[i].pid, SIGKILL);
    }
    for (size_t i = 0; i < child_count; i++) waitpid(children[i].pid, NULL, 0);
    _exit(0);
}

void hil_fork_serve(int server) {
    if (server > 3) close_range(3, (unsigned)server - 1, 0);
    closefrom(server + 1);
    sigset_t mask, with_chld;
    sigprocmask(SIG_SETMASK, NULL, &mask);
    with_chld = mask;
    sigaddset(&with_chld, SIGCHLD);
    sigprocmask(SIG_SETMASK, &with_chld, NULL);
    sigset_t only_chld;
    sigemptyset(&only_chld);
    sigaddset(&only_chld, SIGCHLD);
    int signals = signalfd(-1, &only_chld, SFD_CLOEXEC | SFD_NONBLOCK);
    uint8_t *msg = malloc(REQUEST_CAP);
    if (signals < 0 || !msg) {
        /* nothing to serve with: the rig sees the socket close and starts its runs itself */
        _exit(3);
    }
    fflush(NULL);
    uint8_t ready[4];
    put_u32(ready, HIL_FORK_VERSION);
    send_all(server, ready, 4);
    for (;;) {
        struct pollfd fds[2] = {{.fd = server, .events = POLLIN}, {.fd = signals, .events = POLLIN}};
        if (__real_poll(fds, 2, -1) < 0) {
            if (errno == EINTR) continue;
            stop_children();
        }
        if (fds[1].revents & POLLIN) {
            struct signalfd_siginfo info;
            while (__real_read(signals, &info, sizeof info) > 0) {
            }
            reap();
        }
        if (!(fds[0].revents & (POLLIN | POLLHUP | POLLERR))) continue;
        union {
            char buf[CMSG_SPACE(sizeof(int) * (REQUEST_FDS + 4))];
            struct cmsghdr align;
        } control;
        struct iovec iov = {.iov_base = msg, .iov_len = REQUEST_CAP};
        struct msghdr hdr = {.msg_iov = &iov, .msg_iovlen = 1, .msg_control = control.buf,
                             .msg_controllen = sizeof control.buf};
        ssize_t len = recvmsg(server, &hdr, MSG_CMSG_CLOEXEC);
        if (len < 0 && errno == EINTR) continue;
        if (len <= 0) stop_children(); /* the rig closed its end */
        if (serve_request(server, &mask, msg, len, &hdr)) {
            free(msg);
            return;
        }
    }
}
