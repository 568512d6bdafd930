/* Soft-AP as ESP-IDF's wifi/getting_started/softAP sets it up, then the same AP with a station
 * (APSTA): the events, the AP's log lines, its address, the configuration kept, ESP-IDF's struct
 * layouts, what esp_wifi_set_config refuses; no station ever joins on the host (tests/softap.rs,
 * on both clocks). */
#include <stddef.h>
#include <stdio.h>
#include <string.h>
#include "esp_event.h"
#include "esp_log.h"
#include "esp_netif.h"
#include "esp_wifi.h"
#include "freertos/FreeRTOS.h"
#include "freertos/task.h"
#include "nvs_flash.h"

static const char *const names[] = {
    [WIFI_EVENT_STA_START] = "STA_START",
    [WIFI_EVENT_STA_STOP] = "STA_STOP",
    [WIFI_EVENT_STA_CONNECTED] = "STA_CONNECTED",
    [WIFI_EVENT_STA_DISCONNECTED] = "STA_DISCONNECTED",
    [WIFI_EVENT_AP_START] = "AP_START",
    [WIFI_EVENT_AP_STOP] = "AP_STOP",
    [WIFI_EVENT_AP_STACONNECTED] = "AP_STACONNECTED",
    [WIFI_EVENT_AP_STADISCONNECTED] = "AP_STADISCONNECTED",
};

static void on_wifi(void *arg, esp_event_base_t base, int32_t id, void *data) {
    (void)arg;
    (void)base;
    (void)data;
    const char *name = id >= 0 && id < (int32_t)(sizeof names / sizeof names[0]) ? names[id] : NULL;
    printf("%u event %s\n", (unsigned)xTaskGetTickCount(), name ? name : "other");
}

static void report(const char *what, esp_err_t err) { printf("%s: %s\n", what, esp_err_to_name(err)); }

void app_main(void) {
    ESP_ERROR_CHECK(nvs_flash_init());
    ESP_ERROR_CHECK(esp_netif_init());
    ESP_ERROR_CHECK(esp_event_loop_create_default());
    esp_netif_t *ap = esp_netif_create_default_wifi_ap();
    wifi_init_config_t cfg = WIFI_INIT_CONFIG_DEFAULT();
    ESP_ERROR_CHECK(esp_wifi_init(&cfg));
    ESP_ERROR_CHECK(esp_event_handler_instance_register(WIFI_EVENT, ESP_EVENT_ANY_ID, &on_wifi, NULL, NULL));

    printf("layout: staconnected %zu (aid at %zu), stadisconnected %zu (reason at %zu)\n",
           sizeof(wifi_event_ap_staconnected_t), offsetof(wifi_event_ap_staconnected_t, aid),
           sizeof(wifi_event_ap_stadisconnected_t), offsetof(wifi_event_ap_stadisconnected_t, reason));

    wifi_config_t config = {
        .ap = {
            .ssid = "robotat-ap",
            .ssid_len = strlen("robotat-ap"),
            .channel = 6,
            .password = "short",
            .max_connection = 4,
            .authmode = WIFI_AUTH_WPA2_PSK,
            .pmf_cfg = {.required = true},
            .bss_max_idle_cfg = {.period = WIFI_AP_DEFAULT_MAX_IDLE_PERIOD, .protected_keep_alive = 1},
            .gtk_rekey_interval = 600,
        },
    };
    ESP_ERROR_CHECK(esp_wifi_set_mode(WIFI_MODE_AP));
    report("password of 5", esp_wifi_set_config(WIFI_IF_AP, &config));
    strcpy((char *)config.ap.password, "robotat-lab");
    config.ap.channel = 14;
    report("channel 14", esp_wifi_set_config(WIFI_IF_AP, &config));
    config.ap.channel = 6;
    report("set config", esp_wifi_set_config(WIFI_IF_AP, &config));
    report("start", esp_wifi_start());

    esp_netif_ip_info_t ip;
    esp_netif_get_ip_info(ap, &ip);
    printf("ap ip " IPSTR " gw " IPSTR " mask " IPSTR "\n", IP2STR(&ip.ip), IP2STR(&ip.gw), IP2STR(&ip.netmask));
    wifi_config_t kept;
    esp_wifi_get_config(WIFI_IF_AP, &kept);
    printf("ssid %s channel %d max %d idle %d\n", (const char *)kept.ap.ssid, kept.ap.channel,
           kept.ap.max_connection, kept.ap.bss_max_idle_cfg.period);
    report("connect in AP mode", esp_wifi_connect());

    vTaskDelay(pdMS_TO_TICKS(1000)); /* nobody joins */
    wifi_sta_list_t stations;
    report("sta list", esp_wifi_ap_get_sta_list(&stations));
    printf("%u stations: %d\n", (unsigned)xTaskGetTickCount(), stations.num);
    report("stop", esp_wifi_stop());

    ESP_ERROR_CHECK(esp_wifi_set_mode(WIFI_MODE_APSTA));
    esp_netif_create_default_wifi_sta();
    wifi_config_t sta = {.sta = {.ssid = "lab", .password = "robotat-lab"}};
    report("sta config", esp_wifi_set_config(WIFI_IF_STA, &sta));
    report("start apsta", esp_wifi_start());
    report("connect", esp_wifi_connect());
    vTaskDelay(pdMS_TO_TICKS(100));
    report("stop apsta", esp_wifi_stop());
}
