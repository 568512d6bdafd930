/* ESP-IDF calls the host layer lacked: esp_types.h; fcntl with F_GETFL/F_SETFL/O_NONBLOCK from
 * lwIP's sys/socket.h (no <fcntl.h> included here, as in ESP-IDF's non_blocking example);
 * esp_iface_mac_addr_set; an unconnected UART (a quiet line); uart_set_loop_back; and the
 * main_task line when app_main returns. Times in ticks. */
#include <errno.h>
#include <stdio.h>
#include <string.h>
#include "esp_types.h"
#include "sys/socket.h"
#include "netdb.h"
#include "driver/uart.h"
#include "esp_err.h"
#include "esp_mac.h"
#include "freertos/FreeRTOS.h"
#include "freertos/task.h"

static void print_mac(const char *what, esp_mac_type_t type) {
    uint8_t mac[6] = {0};
    esp_err_t err = esp_read_mac(mac, type);
    printf("%s %s " MACSTR "\n", what, esp_err_to_name(err), MAC2STR(mac));
}

void app_main(void) {
    /* esp_types.h alone brings the fixed-width, bool and size types */
    uint32_t word = 7;
    bool yes = true;
    size_t size = sizeof word;
    printf("esp_types: %u %d %zu\n", (unsigned)word, yes, size);

    int s = socket(AF_INET, SOCK_DGRAM, 0);
    int flags = fcntl(s, F_GETFL);
    int set = fcntl(s, F_SETFL, flags | O_NONBLOCK);
    printf("fcntl: nonblocking before %d, F_SETFL %d, after %d\n", (flags & O_NONBLOCK) != 0, set,
           (fcntl(s, F_GETFL) & O_NONBLOCK) != 0);
    char buf[16];
    int r = recv(s, buf, sizeof buf, 0);
    printf("recv on a nonblocking socket: %d, %s\n", r, errno == EAGAIN || errno == EWOULDBLOCK ? "EAGAIN" : "other");
    close(s);
    struct in_addr lab = {.s_addr = inet_addr("192.168.50.200")};
    char text[16];
    printf("inet_ntoa_r: %s\n", inet_ntoa_r(lab, text, sizeof text));

    print_mac("sta", ESP_MAC_WIFI_STA);
    const uint8_t base[6] = {0x24, 0x0a, 0xc4, 0x12, 0x34, 0x50};
    printf("set base: %s\n", esp_err_to_name(esp_iface_mac_addr_set(base, ESP_MAC_BASE)));
    print_mac("sta (read before: kept)", ESP_MAC_WIFI_STA);
    print_mac("eth (from the new base)", ESP_MAC_ETH);
    const uint8_t eth[6] = {0x02, 0x00, 0x00, 0x00, 0x00, 0x01};
    printf("set eth: %s\n", esp_err_to_name(esp_iface_mac_addr_set(eth, ESP_MAC_ETH)));
    print_mac("eth", ESP_MAC_ETH);
    const uint8_t multicast[6] = {0x01, 0x00, 0x5e, 0x00, 0x00, 0x01};
    printf("set multicast base: %s\n", esp_err_to_name(esp_iface_mac_addr_set(multicast, ESP_MAC_BASE)));
    printf("set factory: %s\n", esp_err_to_name(esp_iface_mac_addr_set(eth, ESP_MAC_EFUSE_FACTORY)));
    printf("set 802.15.4: %s\n", esp_err_to_name(esp_iface_mac_addr_set(eth, ESP_MAC_IEEE802154)));
    printf("set NULL: %s\n", esp_err_to_name(esp_iface_mac_addr_set(NULL, ESP_MAC_BASE)));
    fflush(stdout);

    /* UART 1: no device on the real clock (a quiet line), the rig's wire on the virtual clock */
    printf("uart1 install: %s\n", esp_err_to_name(uart_driver_install(UART_NUM_1, 256, 0, 0, NULL, 0)));
    TickType_t t0 = xTaskGetTickCount();
    int got = uart_read_bytes(UART_NUM_1, buf, sizeof buf, 5);
    printf("uart1 read: %d bytes after %u ticks, write: %d\n", got, (unsigned)(xTaskGetTickCount() - t0),
           uart_write_bytes(UART_NUM_1, "to nobody", 9));

    /* loop back: what UART 1 sends it receives, at once */
    printf("loop back: %s\n", esp_err_to_name(uart_set_loop_back(UART_NUM_1, true)));
    uart_write_bytes(UART_NUM_1, "looped", 6);
    t0 = xTaskGetTickCount();
    memset(buf, 0, sizeof buf);
    got = uart_read_bytes(UART_NUM_1, buf, 6, 10);
    printf("looped read: %d bytes \"%s\" after %u ticks\n", got, buf, (unsigned)(xTaskGetTickCount() - t0));
    uart_set_loop_back(UART_NUM_1, false);
    uart_write_bytes(UART_NUM_1, "out", 3);
    t0 = xTaskGetTickCount();
    got = uart_read_bytes(UART_NUM_1, buf, 3, 5);
    printf("loop back off: %d bytes after %u ticks\n", got, (unsigned)(xTaskGetTickCount() - t0));
    printf("loop back of UART 3: %s\n", esp_err_to_name(uart_set_loop_back(3, true)));
    fflush(stdout);
}
