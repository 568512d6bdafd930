/* A hello_world-style report (chip, flash, MAC), the log buffer macros, and lwIP's in6_addr
 * field names. */
#include <inttypes.h>
#include <stdio.h>
#include <string.h>
#include "esp_chip_info.h"
#include "esp_flash.h"
#include "esp_log.h"
#include "esp_mac.h"
#include "esp_system.h"
#include "spi_flash_mmap.h"
#include "lwip/sockets.h"

static const char *TAG = "chip";

void app_main(void) {
    esp_chip_info_t info;
    esp_chip_info(&info);
    printf("This is %s chip with %d CPU core(s), %s%s%s%s, ", CONFIG_IDF_TARGET, info.cores,
           (info.features & CHIP_FEATURE_WIFI_BGN) ? "WiFi/" : "", (info.features & CHIP_FEATURE_BT) ? "BT" : "",
           (info.features & CHIP_FEATURE_BLE) ? "BLE" : "",
           (info.features & CHIP_FEATURE_IEEE802154) ? ", 802.15.4 (Zigbee/Thread)" : "");
    printf("silicon revision v%d.%d, ", info.revision / 100, info.revision % 100);
    uint32_t size = 0, physical = 0;
    if (esp_flash_get_size(NULL, &size) != ESP_OK) return;
    esp_flash_get_physical_size(NULL, &physical);
    printf("%" PRIu32 "MB %s flash\n", size / (uint32_t)(1024 * 1024),
           (info.features & CHIP_FEATURE_EMB_FLASH) ? "embedded" : "external");
    printf("model=%d physical=%" PRIu32 "MB legacy=%" PRIu32 "MB\n", (int)info.model, physical / (1024 * 1024),
           spi_flash_get_chip_size() / (1024 * 1024));
    uint8_t mac[6];
    ESP_ERROR_CHECK(esp_efuse_mac_get_default(mac));
    printf("base mac " MACSTR "\n", MAC2STR(mac));
    ESP_ERROR_CHECK(esp_read_mac(mac, ESP_MAC_WIFI_SOFTAP));
    printf("softap mac " MACSTR "\n", MAC2STR(mac));

    static const char text[] = "Robotat agent 7\n\tpose?";
    printf("buffer at %p\n", (const void *)text);
    ESP_LOG_BUFFER_HEX(TAG, text, 20);
    ESP_LOG_BUFFER_CHAR(TAG, text, 15);
    ESP_LOG_BUFFER_HEXDUMP(TAG, text, sizeof text, ESP_LOG_INFO);
    ESP_LOG_BUFFER_HEX_LEVEL(TAG, text, 4, ESP_LOG_DEBUG); /* below the default level: nothing */
    ESP_LOG_BUFFER_CHAR_LEVEL(TAG, text, 7, ESP_LOG_WARN);

    struct sockaddr_in6 sa;
    memset(&sa, 0, sizeof sa);
    sa.sin6_family = AF_INET6;
    sa.sin6_addr.un.u32_addr[3] = htonl(1);
    printf("in6 ::1 by u32_addr: %s, u8_addr[15]=%d, s6_addr[15]=%d, sizeof=%d\n", inet6_ntoa(sa.sin6_addr),
           sa.sin6_addr.un.u8_addr[15], sa.sin6_addr.s6_addr[15], (int)sizeof sa.sin6_addr.un);
    struct in6_addr parsed;
    inet6_aton("fe80::1:2", &parsed);
    struct { uint32_t addr[4]; uint8_t zone; } ip6;
    inet6_addr_to_ip6addr(&ip6, &parsed);
    char buf[64];
    memset(&sa.sin6_addr, 0, sizeof sa.sin6_addr);
    inet6_addr_from_ip6addr(&sa.sin6_addr, &ip6);
    printf("in6 round trip: %s\n", inet6_ntoa_r(sa.sin6_addr, buf, sizeof buf));
}
