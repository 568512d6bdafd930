/* A protocol example's start: NVS, netif, event loop, example_connect(), then a UDP datagram
 * to a lab address (mapped to loopback by the rig), then example_disconnect(). */
#include <stdio.h>
#include <string.h>
#include "esp_event.h"
#include "esp_log.h"
#include "esp_netif.h"
#include "esp_wifi.h"
#include "nvs_flash.h"
#include "protocol_examples_common.h"
#include "lwip/sockets.h"

static const char *TAG = "connect_app";

static void on_wifi(void *arg, esp_event_base_t base, int32_t id, void *data) {
    (void)arg;
    (void)base;
    (void)data;
    if (id == WIFI_EVENT_STA_CONNECTED) ESP_LOGI(TAG, "event: connected");
    if (id == WIFI_EVENT_STA_DISCONNECTED) ESP_LOGI(TAG, "event: disconnected");
}

void app_main(void) {
    ESP_ERROR_CHECK(nvs_flash_init());
    ESP_ERROR_CHECK(esp_netif_init());
    ESP_ERROR_CHECK(esp_event_loop_create_default());
    ESP_ERROR_CHECK(esp_event_handler_register(WIFI_EVENT, ESP_EVENT_ANY_ID, on_wifi, NULL));
    ESP_ERROR_CHECK(example_connect());

    wifi_config_t conf;
    ESP_ERROR_CHECK(esp_wifi_get_config(WIFI_IF_STA, &conf));
    ESP_LOGI(TAG, "ssid=%s password=%s", (const char *)conf.sta.ssid, (const char *)conf.sta.password);
    esp_netif_ip_info_t ip;
    ESP_ERROR_CHECK(esp_netif_get_ip_info(EXAMPLE_INTERFACE, &ip));
    ESP_LOGI(TAG, "ip=" IPSTR, IP2STR(&ip.ip));

    int s = socket(AF_INET, SOCK_DGRAM, IPPROTO_IP);
    struct sockaddr_in dest = {.sin_family = AF_INET, .sin_port = htons(CONFIG_APP_TELEMETRY_PORT)};
    dest.sin_addr.s_addr = inet_addr("192.168.50.116");
    const char msg[] = "hello from example_connect";
    int sent = sendto(s, msg, strlen(msg), 0, (struct sockaddr *)&dest, sizeof dest);
    ESP_LOGI(TAG, "sent %d", sent);
    close(s);

    ESP_ERROR_CHECK(example_disconnect());
    ESP_LOGI(TAG, "done");
}
