/* lwip/sockets.h for the host build: the BSD socket API of the host. The blocking calls (connect,
 * accept, recv, recvfrom, send, sendto, select, poll, read) are redirected at link time to wrappers
 * that give up the FreeRTOS CPU token while they block; connect, sendto and bind rewrite lab
 * addresses through HIL_NET_MAP and refuse unmapped non-loopback ones. */
#pragma once
#include <arpa/inet.h>
#include <errno.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/select.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <sys/types.h>
#include <unistd.h>
#include "lwip/err.h"

#define lwip_socket socket
#define lwip_bind bind
#define lwip_listen listen
#define lwip_accept accept
#define lwip_connect connect
#define lwip_send send
#define lwip_sendto sendto
#define lwip_recv recv
#define lwip_recvfrom recvfrom
#define lwip_read read
#define lwip_write write
#define lwip_close close
#define lwip_shutdown shutdown
#define lwip_select select
#define lwip_poll poll
#define lwip_fcntl fcntl
#define lwip_ioctl ioctl
#define lwip_setsockopt setsockopt
#define lwip_getsockopt getsockopt
#define lwip_getpeername getpeername
#define lwip_getsockname getsockname
#define closesocket(s) close(s)
#define ioctlsocket(s, cmd, argp) ioctl((s), (cmd), (argp))

#ifndef IPADDR_ANY
#define IPADDR_ANY ((u32_t)0x00000000UL)
#endif
#ifndef IPADDR_NONE
#define IPADDR_NONE ((u32_t)0xffffffffUL)
#endif
#ifndef IPADDR_LOOPBACK
#define IPADDR_LOOPBACK ((u32_t)0x7f000001UL)
#endif

static inline char *hil_inet_ntoa_r(const struct in_addr *addr, char *buf, int buflen) {
    return (char *)inet_ntop(AF_INET, addr, buf, (socklen_t)buflen);
}
#define inet_ntoa_r(addr, buf, buflen) hil_inet_ntoa_r(&(addr), (buf), (buflen))
#define inet6_ntoa_r(addr, buf, buflen) ((char *)inet_ntop(AF_INET6, &(addr), (buf), (buflen)))
#define inet6_aton(cp, addr) inet_pton(AF_INET6, (cp), (addr))

/* lwIP's struct in6_addr is { union { u32_t u32_addr[4]; u8_t u8_addr[16]; } un; }. The host's
 * <netinet/in.h> already defines struct in6_addr (same 16 bytes, union __in6_u of __u6_addr8/16/32),
 * and the kernel's socket calls take it, so lwIP's field names are offered as macros onto the
 * host's: addr.un.u32_addr[i] is addr.__in6_u.__u6_addr32[i], addr.un.u8_addr[i] is
 * addr.__in6_u.__u6_addr8[i]; s6_addr is the host's own. (The names un, u32_addr and u8_addr are
 * therefore macros in files that include this header.) */
#define un __in6_u
#define u32_addr __u6_addr32
#define u8_addr __u6_addr8

static inline char *hil_inet6_ntoa(const struct in6_addr *addr) {
    static __thread char buf[INET6_ADDRSTRLEN];
    return (char *)inet_ntop(AF_INET6, addr, buf, sizeof buf);
}
#define inet6_ntoa(addr) hil_inet6_ntoa(&(addr))
/* lwIP's conversions between struct in6_addr and ip6_addr_t (any struct with u32_t addr[4]) */
#define inet6_addr_from_ip6addr(target_in6addr, source_ip6addr)                                 \
    do {                                                                                        \
        for (int hil_i_ = 0; hil_i_ < 4; hil_i_++)                                              \
            (target_in6addr)->__in6_u.__u6_addr32[hil_i_] = (source_ip6addr)->addr[hil_i_];     \
    } while (0)
#define inet6_addr_to_ip6addr(target_ip6addr, source_in6addr)                                   \
    do {                                                                                        \
        for (int hil_i_ = 0; hil_i_ < 4; hil_i_++)                                              \
            (target_ip6addr)->addr[hil_i_] = (source_in6addr)->__in6_u.__u6_addr32[hil_i_];     \
    } while (0)
