/* lwip/sockets.h for the host build: the BSD socket API of the host. The blocking calls (connect,
 * accept, recv, recvfrom, send, sendto, select, poll, read) are redirected at link time to wrappers
 * that give up the FreeRTOS CPU token while they block; connect, sendto and bind rewrite lab
 * addresses through HIL_NET_MAP and refuse unmapped non-loopback ones but multicast groups, whose
 * datagrams the real clock keeps on this host (net.c). */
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

/* lwIP's IPv4 address (lwip/ip4_addr.h): one u32_t in network order, as struct in_addr's s_addr,
 * and its helpers; lwIP's inet_aton/inet_ntoa are macros onto them, so they take a struct in_addr
 * or its s_addr alike (the ESP-IDF examples pass either), and inet_addr_from_ip4addr copies an
 * ip4_addr_t (or esp_ip4_addr_t) into a struct in_addr. */
typedef struct ip4_addr {
    u32_t addr;
} ip4_addr_t;
#define ip4_addr_get_u32(src) ((src)->addr)
#define ip4_addr_set_u32(dest, src) ((dest)->addr = (src))
#define ip4_addr_set_zero(ipaddr) ((ipaddr)->addr = 0)
#define ip4_addr_set_any(ipaddr) ((ipaddr)->addr = IPADDR_ANY)
#define ip4_addr_copy(dest, src) ((dest).addr = (src).addr)
#define ip4_addr_cmp(addr1, addr2) ((addr1)->addr == (addr2)->addr)
#define ip4_addr_eq(addr1, addr2) ip4_addr_cmp(addr1, addr2)
#define ip4_addr_isany_val(addr1) ((addr1).addr == IPADDR_ANY)
#define ip4_addr_isany(addr1) ((addr1) == NULL || ip4_addr_isany_val(*(addr1)))
#define ip4_addr_ismulticast(addr1) (((addr1)->addr & htonl(0xf0000000UL)) == htonl(0xe0000000UL))
#define ip4_addr_isloopback(addr1) (((addr1)->addr & htonl(0xff000000UL)) == htonl(0x7f000000UL))
#ifndef IP4_ADDR /* esp_netif.h's is the same */
#define IP4_ADDR(ipaddr, a, b, c, d)                                                                               \
    ((ipaddr)->addr = htonl(((u32_t)((a) & 0xff) << 24) | ((u32_t)((b) & 0xff) << 16) | ((u32_t)((c) & 0xff) << 8) | \
                            (u32_t)((d) & 0xff)))
#endif
#define ip4_addr1(ipaddr) (((const u8_t *)(&(ipaddr)->addr))[0])
#define ip4_addr2(ipaddr) (((const u8_t *)(&(ipaddr)->addr))[1])
#define ip4_addr3(ipaddr) (((const u8_t *)(&(ipaddr)->addr))[2])
#define ip4_addr4(ipaddr) (((const u8_t *)(&(ipaddr)->addr))[3])
#define ip4_addr1_16(ipaddr) ((u16_t)ip4_addr1(ipaddr))
#define ip4_addr2_16(ipaddr) ((u16_t)ip4_addr2(ipaddr))
#define ip4_addr3_16(ipaddr) ((u16_t)ip4_addr3(ipaddr))
#define ip4_addr4_16(ipaddr) ((u16_t)ip4_addr4(ipaddr))
#ifndef IP_MULTICAST
#define IP_MULTICAST(a) IN_CLASSD(a)
#endif

static inline int ip4addr_aton(const char *cp, ip4_addr_t *addr) {
    struct in_addr a;
    if (!inet_aton(cp, &a)) return 0;
    if (addr) addr->addr = a.s_addr;
    return 1;
}
static inline char *ip4addr_ntoa_r(const ip4_addr_t *addr, char *buf, int buflen) {
    return (char *)inet_ntop(AF_INET, &addr->addr, buf, (socklen_t)buflen);
}
static inline char *ip4addr_ntoa(const ip4_addr_t *addr) {
    static __thread char buf[INET_ADDRSTRLEN];
    return ip4addr_ntoa_r(addr, buf, sizeof buf);
}
u32_t ipaddr_addr(const char *cp); /* esp_netif's (wifi.c) */
#define inet_aton(cp, addr) ip4addr_aton((cp), (ip4_addr_t *)(addr))
#define inet_ntoa(addr) ip4addr_ntoa((const ip4_addr_t *)&(addr))
#define inet_addr_from_ip4addr(target_inaddr, source_ipaddr) ((target_inaddr)->s_addr = ip4_addr_get_u32(source_ipaddr))
#define inet_addr_to_ip4addr(target_ipaddr, source_inaddr) (ip4_addr_set_u32(target_ipaddr, (source_inaddr)->s_addr))
