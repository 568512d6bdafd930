/* WiFi station with a static IP: events in order, event-group wait, get_ip_info, logging. */
#include <stdio.h>
#include <string.h>
#include "esp_event.h"
#include "esp_log.h"
#include "esp_netif.h"
#include "esp_system.h"
#include "esp_wifi.h"
#include "freertos/FreeRTOS.h"
#include "freertos/event_groups.h"
#include "nvs_flash.h"

static const char *TAG = "wifi-test";
static EventGroupHandle_t events;

static void on_event(void *arg, esp_event_base_t base, int32_t id, void *data) {
    printf("event %s %d arg %s\n", base, (int)id, (const char *)arg);
    if (base == WIFI_EVENT && id == WIFI_EVENT_STA_START) esp_wifi_connect();
    if (base == WIFI_EVENT && id == WIFI_EVENT_STA_CONNECTED) {
        wifi_event_sta_connected_t *c = data;
        printf("connected to %.*s\n", c->ssid_len, (const char *)c->ssid);
    }
    if (base == IP_EVENT && id == IP_EVENT_STA_GOT_IP) {
        ip_event_got_ip_t *e = data;
        printf("got ip " IPSTR "\n", IP2STR(&e->ip_info.ip));
        xEventGroupSetBits(events, BIT0);
    }
}

void app_main(void) {
    ESP_ERROR_CHECK(nvs_flash_init());
    events = xEventGroupCreate();
    ESP_ERROR_CHECK(esp_netif_init());
    ESP_ERROR_CHECK(esp_event_loop_create_default());
    printf("second loop: %s\n", esp_err_to_name(esp_event_loop_create_default()));
    esp_netif_t *netif = esp_netif_create_default_wifi_sta();
    printf("handle from ifkey: %d\n", esp_netif_get_handle_from_ifkey("WIFI_STA_DEF") == netif);
    ESP_ERROR_CHECK(esp_netif_dhcpc_stop(netif));
    esp_netif_ip_info_t ip = {0};
    IP4_ADDR(&ip.ip, 192, 168, 50, 42);
    ip.gw.addr = ipaddr_addr("192.168.50.1");
    esp_netif_set_ip4_addr(&ip.netmask, 255, 255, 255, 0);
    ESP_ERROR_CHECK(esp_netif_set_ip_info(netif, &ip));
    wifi_init_config_t cfg = WIFI_INIT_CONFIG_DEFAULT();
    ESP_ERROR_CHECK(esp_wifi_init(&cfg));
    esp_event_handler_instance_t h1, h2;
    ESP_ERROR_CHECK(esp_event_handler_instance_register(WIFI_EVENT, ESP_EVENT_ANY_ID, on_event, "wifi", &h1));
    ESP_ERROR_CHECK(esp_event_handler_instance_register(IP_EVENT, IP_EVENT_STA_GOT_IP, on_event, "ip", &h2));
    wifi_config_t wc = {.sta = {.ssid = "lab", .password = "secret", .threshold.authmode = WIFI_AUTH_WPA2_PSK}};
    ESP_ERROR_CHECK(esp_wifi_set_mode(WIFI_MODE_STA));
    ESP_ERROR_CHECK(esp_wifi_set_config(WIFI_IF_STA, &wc));
    ESP_ERROR_CHECK(esp_wifi_start());
    printf("started\n");
    EventBits_t bits = xEventGroupWaitBits(events, BIT0, pdFALSE, pdTRUE, pdMS_TO_TICKS(1000));
    printf("bits 0x%x\n", (unsigned)bits);
    esp_netif_ip_info_t got;
    ESP_ERROR_CHECK(esp_netif_get_ip_info(netif, &got));
    char a[16], g[16], m[16];
    printf("ip_info %s gw %s mask %s\n", esp_ip4addr_ntoa(&got.ip, a, sizeof a), esp_ip4addr_ntoa(&got.gw, g, sizeof g),
           esp_ip4addr_ntoa(&got.netmask, m, sizeof m));
    printf("name %s\n", esp_err_to_name(ESP_ERR_NVS_NO_FREE_PAGES));
    ESP_LOGI(TAG, "info %d", 1);
    ESP_LOGD(TAG, "debug hidden");
    esp_log_level_set(TAG, ESP_LOG_DEBUG);
    ESP_LOGD(TAG, "debug shown");
    printf("done\n");
}
