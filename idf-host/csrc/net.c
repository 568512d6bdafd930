/* The network boundary of a host-built app. The socket calls are linked with -Wl,--wrap and come
 * here. On the virtual clock every socket lives in the rig (vnet.c). On the real clock they are the
 * host's: HIL_NET_MAP (`LABIP:PORT=HOSTIP:PORT,…`) rewrites lab addresses in connect, sendto and
 * bind (`0.0.0.0:PORT` keys rewrite binds of that port); any other non-loopback destination is
 * refused with ENETUNREACH and a log line, so nothing leaves loopback; HIL_NET_SELF (`127.x.x.x`, the
 * robot's own lab address on loopback) is the source of every IPv4 socket the app connects or sends
 * from without binding it first, as the chip's packets carry its static IP (the rig's monitor tells
 * robots apart by it); and the blocking calls give
 * up the CPU token while they block. The descriptor calls (read, write, fcntl, ioctl, close) hand
 * /dev/uart/N descriptors to the UART VFS (uart_vfs.c); select and poll are select.c's. A build with
 * CONFIG_HIL_NET_DIRECT has no map: every address is used as written, and the app starts only
 * inside a network namespace that `ip netns add` made (a test's, whose interfaces carry the lab
 * addresses), never in the host's. IPv4 multicast never leaves the host either: a socket that
 * sends to a group, joins one or sets a multicast option gets TTL 0, interface 127.0.0.1 and loop
 * on, whatever the app asks; memberships are on loopback. */
#define _GNU_SOURCE
#include <arpa/inet.h>
#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <stdarg.h>
#include <netinet/in.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>
#include "hil_drivers.h"
#include "vnet.h"

#define MAX_MAPPINGS 64
#define NAMED_NETNS_DIR "/run/netns"

struct mapping {
    struct sockaddr_in lab, host;
    bool logged;
};

static struct mapping mappings[MAX_MAPPINGS];
static int mapping_count;

static bool parse_endpoint(const char *text, size_t len, struct sockaddr_in *out) {
    char buf[64];
    if (len == 0 || len >= sizeof buf) return false;
    memcpy(buf, text, len);
    buf[len] = '\0';
    char *colon = strrchr(buf, ':');
    if (!colon) return false;
    *colon = '\0';
    char *end;
    long port = strtol(colon + 1, &end, 10);
    if (*end != '\0' || colon[1] == '\0' || port < 0 || port > 65535) return false;
    memset(out, 0, sizeof *out);
    out->sin_family = AF_INET;
    out->sin_port = htons((uint16_t)port);
    return inet_pton(AF_INET, buf, &out->sin_addr) == 1;
}

#ifdef CONFIG_HIL_NET_DIRECT
static const bool direct = true;
#else
static const bool direct = false;
#endif

/* Whether this process is in a network namespace that `ip netns add` made (one of /run/netns,
 * iproute2's directory of named namespaces); false with `why` said when it is not, or when that
 * cannot be told. */
static bool in_named_netns(char *why, size_t len) {
    struct stat self;
    if (stat("/proc/self/ns/net", &self) != 0) {
        snprintf(why, len, "/proc/self/ns/net: %s", strerror(errno));
        return false;
    }
    DIR *dir = opendir(NAMED_NETNS_DIR);
    if (!dir) {
        snprintf(why, len, "no named network namespaces (%s: %s)", NAMED_NETNS_DIR, strerror(errno));
        return false;
    }
    bool found = false;
    for (struct dirent *e; !found && (e = readdir(dir));) {
        char path[sizeof NAMED_NETNS_DIR + sizeof e->d_name + 1];
        struct stat ns;
        snprintf(path, sizeof path, "%s/%s", NAMED_NETNS_DIR, e->d_name);
        found = e->d_name[0] != '.' && stat(path, &ns) == 0 && ns.st_dev == self.st_dev && ns.st_ino == self.st_ino;
    }
    closedir(dir);
    if (!found) snprintf(why, len, "this one is none of %s (the host's, or an unnamed one)", NAMED_NETNS_DIR);
    return found;
}

/* The robot's own address on loopback (HIL_NET_SELF), when the rig gave one. */
static struct in_addr self_addr;
static bool has_self;

static bool is_loopback(const struct sockaddr_in *a);

/* HIL_NET_SELF: `127.x.x.x`, or unset; false with a message on anything else. */
static bool parse_self(void) {
    const char *text = getenv("HIL_NET_SELF");
    if (!text || !*text) return true;
    struct sockaddr_in a = {.sin_family = AF_INET};
    if (inet_pton(AF_INET, text, &a.sin_addr) != 1 || !is_loopback(&a)) {
        fprintf(stderr, "hil: HIL_NET_SELF=%s: expected a loopback address 127.x.x.x\n", text);
        return false;
    }
    self_addr = a.sin_addr;
    has_self = true;
    return true;
}

bool hil_net_init(void) {
    if (!direct && !parse_self()) return false;
    const char *map = getenv("HIL_NET_MAP");
    if (direct && !hil_virtual) {
        char why[160];
        if (!in_named_netns(why, sizeof why)) {
            fprintf(stderr,
                    "hil: built with CONFIG_HIL_NET_DIRECT (lab addresses used as written): runs only inside a network "
                    "namespace made with `ip netns add` (ip netns exec NAME ...); %s\n",
                    why);
            return false;
        }
        if (map) {
            fprintf(stderr, "hil: HIL_NET_MAP is set, but this build has no address map (CONFIG_HIL_NET_DIRECT)\n");
            return false;
        }
        hil_log('I', "hil-net", "no address map (CONFIG_HIL_NET_DIRECT): addresses as written, in this namespace");
        return true;
    }
    if (!map) return true;
    const char *p = map;
    while (*p) {
        const char *comma = strchr(p, ',');
        size_t len = comma ? (size_t)(comma - p) : strlen(p);
        const char *eq = memchr(p, '=', len);
        if (len > 0) {
            if (mapping_count == MAX_MAPPINGS) {
                fprintf(stderr, "hil: HIL_NET_MAP has more than %d entries\n", MAX_MAPPINGS);
                return false;
            }
            struct mapping *m = &mappings[mapping_count];
            if (!eq || !parse_endpoint(p, (size_t)(eq - p), &m->lab) ||
                !parse_endpoint(eq + 1, len - (size_t)(eq + 1 - p), &m->host)) {
                fprintf(stderr, "hil: bad HIL_NET_MAP entry '%.*s': expected LABIP:PORT=HOSTIP:PORT\n", (int)len, p);
                return false;
            }
            mapping_count++;
        }
        p += len;
        if (*p == ',') p++;
    }
    return true;
}

static bool is_loopback(const struct sockaddr_in *a) { return (ntohl(a->sin_addr.s_addr) >> 24) == 127; }
static bool is_multicast(const struct sockaddr_in *a) { return IN_MULTICAST(ntohl(a->sin_addr.s_addr)); }

static struct mapping *find_mapping(in_addr_t addr, in_port_t port) {
    for (int i = 0; i < mapping_count; i++)
        if (mappings[i].lab.sin_addr.s_addr == addr && mappings[i].lab.sin_port == port) return &mappings[i];
    return NULL;
}

static void format_endpoint(const struct sockaddr_in *a, char *buf, size_t len) {
    char ip[INET_ADDRSTRLEN];
    inet_ntop(AF_INET, &a->sin_addr, ip, sizeof ip);
    snprintf(buf, len, "%s:%u", ip, (unsigned)ntohs(a->sin_port));
}

/* Decides where `addr` really goes. Returns the address to use (`addr` itself or `*scratch`, then
 * with `*len` its size), or NULL with errno set when the call must be refused. */
static const struct sockaddr *route(const char *call, const struct sockaddr *addr, socklen_t *len,
                                    struct sockaddr_in *scratch, bool is_bind) {
    if (!addr || direct) return addr;
    if (addr->sa_family == AF_INET6) {
        const struct sockaddr_in6 *a6 = (const struct sockaddr_in6 *)addr;
        if (*len >= sizeof *a6 && (IN6_IS_ADDR_LOOPBACK(&a6->sin6_addr) || (is_bind && IN6_IS_ADDR_UNSPECIFIED(&a6->sin6_addr))))
            return addr;
        hil_log('E', "hil-net", "%s to an IPv6 address refused: only IPv4 lab addresses are mapped", call);
        errno = is_bind ? EADDRNOTAVAIL : ENETUNREACH;
        return NULL;
    }
    if (addr->sa_family != AF_INET || *len < sizeof(struct sockaddr_in)) return addr;
    const struct sockaddr_in *in = (const struct sockaddr_in *)addr;
    struct mapping *m = find_mapping(in->sin_addr.s_addr, in->sin_port);
    if (!m && is_bind) m = find_mapping(htonl(INADDR_ANY), in->sin_port);
    char from[32], to[32];
    format_endpoint(in, from, sizeof from);
    if (m) {
        *scratch = *in;
        scratch->sin_addr = m->host.sin_addr;
        scratch->sin_port = m->host.sin_port;
        *len = sizeof *scratch; /* apps may pass a larger sockaddr_storage/sockaddr_in6 */
        if (!m->logged) {
            m->logged = true;
            format_endpoint(scratch, to, sizeof to);
            hil_log('I', "hil-net", "%s %s -> %s", call, from, to);
        }
        return (const struct sockaddr *)scratch;
    }
    if (is_loopback(in) || is_multicast(in)) return addr; /* a group's datagrams stay on loopback */
    if (is_bind && in->sin_addr.s_addr == htonl(INADDR_ANY)) {
        /* an unmapped wildcard bind stays on loopback */
        *scratch = *in;
        scratch->sin_addr.s_addr = htonl(INADDR_LOOPBACK);
        *len = sizeof *scratch;
        return (const struct sockaddr *)scratch;
    }
    hil_log('E', "hil-net", "%s %s refused: not in HIL_NET_MAP (nothing leaves loopback)", call, from);
    errno = is_bind ? EADDRNOTAVAIL : ENETUNREACH;
    return NULL;
}

int __real_connect(int fd, const struct sockaddr *addr, socklen_t len);
int __real_bind(int fd, const struct sockaddr *addr, socklen_t len);
ssize_t __real_sendto(int fd, const void *buf, size_t n, int flags, const struct sockaddr *addr, socklen_t len);
int __real_accept(int fd, struct sockaddr *addr, socklen_t *len);
int __real_accept4(int fd, struct sockaddr *addr, socklen_t *len, int flags);
ssize_t __real_recv(int fd, void *buf, size_t n, int flags);
ssize_t __real_recvfrom(int fd, void *buf, size_t n, int flags, struct sockaddr *addr, socklen_t *len);
ssize_t __real_send(int fd, const void *buf, size_t n, int flags);
int __real_socket(int domain, int type, int protocol);
int __real_listen(int fd, int backlog);
int __real_shutdown(int fd, int how);
int __real_setsockopt(int fd, int level, int name, const void *value, socklen_t len);
int __real_getsockopt(int fd, int level, int name, void *value, socklen_t *len);
int __real_getsockname(int fd, struct sockaddr *addr, socklen_t *len);
int __real_getpeername(int fd, struct sockaddr *addr, socklen_t *len);
int __real_fcntl(int fd, int cmd, ...);
int __real_ioctl(int fd, unsigned long request, ...);

/* On the real clock, one byte for the rig: a datagram to the loopback address (`127.x.x.x:PORT`)
 * in the environment variable `var`, when it is set (the rig's Wi-Fi link hears the app's
 * esp_wifi_set_ps this way). Never blocks the app: one non-blocking send, errors ignored. */
void hil_net_tell_rig(const char *var, uint8_t byte) {
    if (hil_virtual) return;
    const char *text = getenv(var);
    if (!text || !*text) return;
    struct sockaddr_in to;
    if (!parse_endpoint(text, strlen(text), &to) || !is_loopback(&to)) {
        hil_log('W', "hil-net", "%s=%s: expected 127.x.x.x:PORT; the rig is not told", var, text);
        return;
    }
    int fd = __real_socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (fd < 0) return;
    (void)__real_sendto(fd, &byte, 1, 0, (const struct sockaddr *)&to, sizeof to);
    __real_close(fd);
}

/* A descriptor of a rig socket (virtual clock). */
static bool rig(int fd) { return hil_virtual && hil_vnet_owns(fd); }

int __wrap_socket(int domain, int type, int protocol) {
    if (hil_virtual && domain != AF_UNIX) return hil_vnet_socket(domain, type, protocol);
    return __real_socket(domain, type, protocol);
}

/* A /dev/uart/N descriptor. */
static bool uart_fd(int fd) { return hil_uart_vfs_port(fd) >= 0; }

int __wrap_close(int fd) {
    if (uart_fd(fd)) return hil_uart_vfs_close(fd);
    return rig(fd) ? hil_vnet_close(fd) : __real_close(fd);
}
int __wrap_listen(int fd, int backlog) { return rig(fd) ? hil_vnet_listen(fd, backlog) : __real_listen(fd, backlog); }
int __wrap_shutdown(int fd, int how) { return rig(fd) ? hil_vnet_shutdown(fd, how) : __real_shutdown(fd, how); }
/* ---- IPv4 multicast on the real clock: it never leaves this host ---- */

/* Sets the multicast options that keep a socket's group datagrams on this host, whatever the app
 * asked: TTL 0 (no router forwards it, the kernel puts nothing on a wire), sent on loopback
 * (127.0.0.1) and looped back to this host's members of the group. -1 (errno set) when the kernel
 * refuses one (not a socket, not IPv4). */
static int keep_multicast_home(int fd) {
    static bool said;
    int ttl = 0, loop = 1;
    struct in_addr lo = {.s_addr = htonl(INADDR_LOOPBACK)};
    if (__real_setsockopt(fd, IPPROTO_IP, IP_MULTICAST_TTL, &ttl, sizeof ttl) != 0 ||
        __real_setsockopt(fd, IPPROTO_IP, IP_MULTICAST_LOOP, &loop, sizeof loop) != 0 ||
        __real_setsockopt(fd, IPPROTO_IP, IP_MULTICAST_IF, &lo, sizeof lo) != 0)
        return -1;
    if (!said) {
        said = true;
        hil_log('I', "hil-net", "multicast stays on this host: TTL 0, interface 127.0.0.1, loop on");
    }
    return 0;
}

/* A datagram socket bound to a loopback address (an app's wildcard bind stays on loopback, see
 * route) hears no group: before it joins `group`, it is rebound to `group` and its port, the
 * kernel's only local address that hears the group and nothing from elsewhere. Its O_NONBLOCK and
 * receive/send timeouts carry over; unicast to the port no longer reaches it. */
static void rebind_to_group(int fd, struct in_addr group) {
    struct sockaddr_in now;
    socklen_t len = sizeof now;
    int type = 0;
    socklen_t tlen = sizeof type;
    if (__real_getsockname(fd, (struct sockaddr *)&now, &len) != 0 || now.sin_family != AF_INET || now.sin_port == 0 ||
        !is_loopback(&now) || __real_getsockopt(fd, SOL_SOCKET, SO_TYPE, &type, &tlen) != 0 || type != SOCK_DGRAM)
        return;
    int fresh = __real_socket(AF_INET, SOCK_DGRAM, 0);
    if (fresh < 0) return;
    int one = 1;
    (void)__real_setsockopt(fresh, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    struct sockaddr_in at = {.sin_family = AF_INET, .sin_port = now.sin_port, .sin_addr = group};
    if (__real_bind(fresh, (const struct sockaddr *)&at, sizeof at) != 0) {
        __real_close(fresh);
        return;
    }
    (void)__real_fcntl(fresh, F_SETFL, __real_fcntl(fd, F_GETFL) & O_NONBLOCK);
    static const int timeouts[] = {SO_RCVTIMEO, SO_SNDTIMEO};
    for (size_t i = 0; i < sizeof timeouts / sizeof timeouts[0]; i++) {
        struct timeval tv;
        socklen_t tvlen = sizeof tv;
        if (__real_getsockopt(fd, SOL_SOCKET, timeouts[i], &tv, &tvlen) == 0)
            (void)__real_setsockopt(fresh, SOL_SOCKET, timeouts[i], &tv, tvlen);
    }
    int fd_flags = __real_fcntl(fd, F_GETFD);
    if (dup2(fresh, fd) == fd) {
        if (fd_flags >= 0) (void)__real_fcntl(fd, F_SETFD, fd_flags);
        char from[32], to[32];
        format_endpoint(&now, from, sizeof from);
        format_endpoint(&at, to, sizeof to);
        hil_log('I', "hil-net", "socket on %s rebound to %s to hear the group", from, to);
    }
    __real_close(fresh);
}

/* The host's setsockopt of a multicast option: TTL, IF and LOOP are those of keep_multicast_home
 * whatever the app gives; a membership's interface is loopback. */
static int host_multicast_option(int fd, int name, const void *value, socklen_t len) {
    if (name == IP_MULTICAST_TTL || name == IP_MULTICAST_LOOP || name == IP_MULTICAST_IF) {
        if (!value || len < 1) {
            errno = EINVAL;
            return -1;
        }
        return keep_multicast_home(fd);
    }
    if (!value || len < (socklen_t)sizeof(struct ip_mreq)) {
        errno = EINVAL;
        return -1;
    }
    struct ip_mreq m = {.imr_multiaddr = ((const struct ip_mreq *)value)->imr_multiaddr,
                        .imr_interface = {.s_addr = htonl(INADDR_LOOPBACK)}};
    if (name == IP_ADD_MEMBERSHIP && IN_MULTICAST(ntohl(m.imr_multiaddr.s_addr))) {
        rebind_to_group(fd, m.imr_multiaddr);
        (void)keep_multicast_home(fd);
    }
    return __real_setsockopt(fd, IPPROTO_IP, name, &m, sizeof m);
}

static bool multicast_option(int level, int name) {
    return level == IPPROTO_IP && (name == IP_MULTICAST_TTL || name == IP_MULTICAST_LOOP || name == IP_MULTICAST_IF ||
                                   name == IP_ADD_MEMBERSHIP || name == IP_DROP_MEMBERSHIP);
}

int __wrap_setsockopt(int fd, int level, int name, const void *value, socklen_t len) {
    if (rig(fd)) return hil_vnet_setsockopt(fd, level, name, value, len);
    if (multicast_option(level, name)) return host_multicast_option(fd, name, value, len);
    return __real_setsockopt(fd, level, name, value, len);
}
int __wrap_getsockopt(int fd, int level, int name, void *value, socklen_t *len) {
    return rig(fd) ? hil_vnet_getsockopt(fd, level, name, value, len) : __real_getsockopt(fd, level, name, value, len);
}
int __wrap_getsockname(int fd, struct sockaddr *addr, socklen_t *len) {
    return rig(fd) ? hil_vnet_getname(fd, addr, len, false) : __real_getsockname(fd, addr, len);
}
int __wrap_getpeername(int fd, struct sockaddr *addr, socklen_t *len) {
    return rig(fd) ? hil_vnet_getname(fd, addr, len, true) : __real_getpeername(fd, addr, len);
}
ssize_t __wrap_write(int fd, const void *buf, size_t n) {
    if (uart_fd(fd)) return hil_uart_vfs_write(fd, buf, n);
    return rig(fd) ? hil_vnet_send(fd, buf, n, 0) : __real_write(fd, buf, n);
}
int __wrap_fcntl(int fd, int cmd, ...) {
    va_list ap;
    va_start(ap, cmd);
    void *arg = va_arg(ap, void *);
    va_end(ap);
    if (uart_fd(fd)) return hil_uart_vfs_fcntl(fd, cmd, (long)arg);
    return rig(fd) ? hil_vnet_fcntl(fd, cmd, (long)arg) : __real_fcntl(fd, cmd, arg);
}
int __wrap_ioctl(int fd, unsigned long request, ...) {
    va_list ap;
    va_start(ap, request);
    void *arg = va_arg(ap, void *);
    va_end(ap);
    if (uart_fd(fd)) { /* the UART VFS has no ioctl */
        errno = ENOSYS;
        return -1;
    }
    return rig(fd) ? hil_vnet_ioctl(fd, request, arg) : __real_ioctl(fd, request, arg);
}

/* Binds an IPv4 socket the app has not bound to the robot's own address (HIL_NET_SELF, any port)
 * before it connects or sends to `to` on loopback; an app's own bind, a socket already bound and any
 * other destination are left alone. */
static void bind_to_self(int fd, const struct sockaddr *to) {
    if (!has_self || !to || to->sa_family != AF_INET || !is_loopback((const struct sockaddr_in *)to)) return;
    struct sockaddr_in now;
    socklen_t len = sizeof now;
    if (__real_getsockname(fd, (struct sockaddr *)&now, &len) != 0 || now.sin_family != AF_INET || now.sin_port != 0)
        return;
    struct sockaddr_in self = {.sin_family = AF_INET, .sin_addr = self_addr};
    (void)__real_bind(fd, (const struct sockaddr *)&self, sizeof self);
}

/* Before a socket connects or sends to `to`: keep_multicast_home when it is a group; false (errno
 * set) when that failed, and nothing must be sent. */
static bool keep_group_home(int fd, const struct sockaddr *to) {
    if (!to || to->sa_family != AF_INET || !is_multicast((const struct sockaddr_in *)to)) return true;
    return keep_multicast_home(fd) == 0;
}

int __wrap_connect(int fd, const struct sockaddr *addr, socklen_t len) {
    if (rig(fd)) return hil_vnet_connect(fd, addr, len);
    struct sockaddr_in scratch;
    const struct sockaddr *to = route("connect", addr, &len, &scratch, false);
    if ((addr && !to) || !keep_group_home(fd, to)) return -1;
    bind_to_self(fd, to);
    OFF_CPU(int, __real_connect(fd, to, len));
}

int __wrap_bind(int fd, const struct sockaddr *addr, socklen_t len) {
    if (rig(fd)) return hil_vnet_bind(fd, addr, len);
    struct sockaddr_in scratch;
    const struct sockaddr *to = route("bind", addr, &len, &scratch, true);
    if (addr && !to) return -1;
    return __real_bind(fd, to, len);
}

ssize_t __wrap_sendto(int fd, const void *buf, size_t n, int flags, const struct sockaddr *addr, socklen_t len) {
    if (rig(fd)) return hil_vnet_sendto(fd, buf, n, flags, addr, len);
    struct sockaddr_in scratch;
    const struct sockaddr *to = route("sendto", addr, &len, &scratch, false);
    if ((addr && !to) || !keep_group_home(fd, to)) return -1;
    bind_to_self(fd, to);
    OFF_CPU(ssize_t, __real_sendto(fd, buf, n, flags, to, len));
}

/* Real clock, off the CPU: waits until `fd` is readable as a blocking read-type call would (none
 * with MSG_DONTWAIT in `flags` or O_NONBLOCK, else up to the socket's SO_RCVTIMEO); false (errno
 * EAGAIN) when that timeout ran out. Then hil_os_returned(), so that the data is still unread
 * while a dispatch may look at it. */
static bool await_readable(int fd, int flags) {
    int fl = __real_fcntl(fd, F_GETFL);
    if ((flags & MSG_DONTWAIT) || (fl >= 0 && (fl & O_NONBLOCK))) {
        hil_os_returned();
        return true;
    }
    int timeout_ms = -1;
    struct timeval tv;
    socklen_t len = sizeof tv;
    if (getsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, &len) == 0 && (tv.tv_sec > 0 || tv.tv_usec > 0))
        timeout_ms = (int)(tv.tv_sec * 1000 + (tv.tv_usec + 999) / 1000);
    struct pollfd pfd = {.fd = fd, .events = POLLIN};
    int r;
    do r = __real_poll(&pfd, 1, timeout_ms);
    while (r < 0 && errno == EINTR);
    hil_os_returned();
    return r != 0;
}

/* OFF_CPU for a call that waits for `fd` to become readable (recv, accept, read): the wait is a
 * poll the scheduler can see, the call itself then does not block. */
#define OFF_CPU_READING(fd, flags, type, call)                             \
    do {                                                                   \
        struct pollfd waits_[1] = {{.fd = (fd), .events = POLLIN}};        \
        bool released_ = hil_os_enter_waiting(waits_, 1);                  \
        if (released_ && !await_readable((fd), (flags))) {                 \
            hil_os_leave(released_);                                       \
            errno = EAGAIN;                                                \
            return (type)-1;                                               \
        }                                                                  \
        type result_ = (call);                                             \
        int errno_ = errno;                                                \
        hil_os_leave(released_);                                           \
        errno = errno_;                                                    \
        return result_;                                                    \
    } while (0)

int __wrap_accept(int fd, struct sockaddr *addr, socklen_t *len) {
    if (rig(fd)) return hil_vnet_accept(fd, addr, len, 0);
    OFF_CPU_READING(fd, 0, int, __real_accept(fd, addr, len));
}
int __wrap_accept4(int fd, struct sockaddr *addr, socklen_t *len, int flags) {
    if (rig(fd)) return hil_vnet_accept(fd, addr, len, flags);
    OFF_CPU_READING(fd, 0, int, __real_accept4(fd, addr, len, flags));
}
ssize_t __wrap_recv(int fd, void *buf, size_t n, int flags) {
    if (rig(fd)) return hil_vnet_recv(fd, buf, n, flags);
    OFF_CPU_READING(fd, flags, ssize_t, __real_recv(fd, buf, n, flags));
}
ssize_t __wrap_recvfrom(int fd, void *buf, size_t n, int flags, struct sockaddr *addr, socklen_t *len) {
    if (rig(fd)) return hil_vnet_recvfrom(fd, buf, n, flags, addr, len);
    OFF_CPU_READING(fd, flags, ssize_t, __real_recvfrom(fd, buf, n, flags, addr, len));
}
ssize_t __wrap_send(int fd, const void *buf, size_t n, int flags) {
    if (rig(fd)) return hil_vnet_send(fd, buf, n, flags);
    OFF_CPU(ssize_t, __real_send(fd, buf, n, flags));
}
ssize_t __wrap_read(int fd, void *buf, size_t n) {
    if (uart_fd(fd)) return hil_uart_vfs_read(fd, buf, n);
    if (rig(fd)) return hil_vnet_recv(fd, buf, n, 0);
    OFF_CPU_READING(fd, 0, ssize_t, __real_read(fd, buf, n));
}
