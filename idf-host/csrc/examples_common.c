/* example_connect() / example_disconnect() of ESP-IDF's protocol_examples_common (5.x), written
 * for the host on the public Wi-Fi, netif, event and semaphore APIs: the same steps and log lines
 * as ESP-IDF's wifi_connect.c, station only, IPv4 only. Weak, so an app's own definitions win.
 * Compiled to nothing unless the app's configuration has CONFIG_EXAMPLE_CONNECT_WIFI. */
#include <stdbool.h>
#include <string.h>
#include "sdkconfig.h"
#include "protocol_examples_common.h"

#if CONFIG_EXAMPLE_CONNECT_WIFI
#include "esp_event.h"
#include "esp_log.h"
#include "esp_wifi.h"
#include "freertos/FreeRTOS.h"
#include "freertos/semphr.h"

#define WEAK __attribute__((weak))

static const char *TAG = "example_connect";
static esp_netif_t *s_sta_netif;
static SemaphoreHandle_t s_got_ip;
static int s_retries;

#if CONFIG_EXAMPLE_WIFI_AUTH_WEP
#define AUTH_THRESHOLD WIFI_AUTH_WEP
#elif CONFIG_EXAMPLE_WIFI_AUTH_WPA_PSK
#define AUTH_THRESHOLD WIFI_AUTH_WPA_PSK
#elif CONFIG_EXAMPLE_WIFI_AUTH_WPA2_PSK
#define AUTH_THRESHOLD WIFI_AUTH_WPA2_PSK
#elif CONFIG_EXAMPLE_WIFI_AUTH_WPA_WPA2_PSK
#define AUTH_THRESHOLD WIFI_AUTH_WPA_WPA2_PSK
#elif CONFIG_EXAMPLE_WIFI_AUTH_WPA3_PSK
#define AUTH_THRESHOLD WIFI_AUTH_WPA3_PSK
#elif CONFIG_EXAMPLE_WIFI_AUTH_WPA2_WPA3_PSK
#define AUTH_THRESHOLD WIFI_AUTH_WPA2_WPA3_PSK
#else
#define AUTH_THRESHOLD WIFI_AUTH_OPEN
#endif

#if CONFIG_EXAMPLE_WIFI_SCAN_METHOD_FAST
#define SCAN_METHOD WIFI_FAST_SCAN
#else
#define SCAN_METHOD WIFI_ALL_CHANNEL_SCAN
#endif

static void on_disconnected(void *arg, esp_event_base_t base, int32_t id, void *data) {
    (void)arg;
    (void)base;
    (void)id;
    (void)data;
    s_retries++;
    if (s_retries > CONFIG_EXAMPLE_WIFI_CONN_MAX_RETRY) {
        ESP_LOGI(TAG, "WiFi Connect failed %d times, stop reconnect.", s_retries);
        if (s_got_ip) xSemaphoreGive(s_got_ip);
        return;
    }
    ESP_LOGI(TAG, "Wi-Fi disconnected, trying to reconnect...");
    esp_err_t err = esp_wifi_connect();
    if (err != ESP_OK && err != ESP_ERR_WIFI_NOT_STARTED) ESP_ERROR_CHECK(err);
}

static void on_got_ip(void *arg, esp_event_base_t base, int32_t id, void *data) {
    (void)arg;
    (void)base;
    (void)id;
    ip_event_got_ip_t *event = data;
    if (event->esp_netif != s_sta_netif) return;
    s_retries = 0;
    ESP_LOGI(TAG, "Got IPv4 event: Interface \"%s\" address: " IPSTR, EXAMPLE_NETIF_DESC_STA,
             IP2STR(&event->ip_info.ip));
    if (s_got_ip) xSemaphoreGive(s_got_ip);
}

WEAK esp_netif_t *get_example_netif_from_desc(const char *desc) {
    if (desc && s_sta_netif && (strcmp(desc, EXAMPLE_NETIF_DESC_STA) == 0 || strcmp(desc, "sta") == 0))
        return s_sta_netif;
    return NULL;
}

WEAK esp_err_t example_configure_stdin_stdout(void) { return ESP_OK; }

WEAK esp_err_t example_connect(void) {
    ESP_LOGI(TAG, "Start example_connect.");
    wifi_init_config_t cfg = WIFI_INIT_CONFIG_DEFAULT();
    ESP_ERROR_CHECK(esp_wifi_init(&cfg));
    s_sta_netif = esp_netif_create_default_wifi_sta();
    ESP_ERROR_CHECK(esp_wifi_set_storage(WIFI_STORAGE_RAM));
    ESP_ERROR_CHECK(esp_wifi_set_mode(WIFI_MODE_STA));
    ESP_ERROR_CHECK(esp_wifi_start());

    s_got_ip = xSemaphoreCreateBinary();
    if (!s_got_ip) return ESP_ERR_NO_MEM;
    s_retries = 0;
    ESP_ERROR_CHECK(esp_event_handler_register(WIFI_EVENT, WIFI_EVENT_STA_DISCONNECTED, on_disconnected, NULL));
    ESP_ERROR_CHECK(esp_event_handler_register(IP_EVENT, IP_EVENT_STA_GOT_IP, on_got_ip, NULL));

    wifi_config_t wifi_config;
    memset(&wifi_config, 0, sizeof wifi_config);
    strncpy((char *)wifi_config.sta.ssid, CONFIG_EXAMPLE_WIFI_SSID, sizeof wifi_config.sta.ssid);
    strncpy((char *)wifi_config.sta.password, CONFIG_EXAMPLE_WIFI_PASSWORD, sizeof wifi_config.sta.password);
    wifi_config.sta.scan_method = SCAN_METHOD;
    wifi_config.sta.sort_method = WIFI_CONNECT_AP_BY_SIGNAL;
    wifi_config.sta.threshold.rssi = CONFIG_EXAMPLE_WIFI_SCAN_RSSI_THRESHOLD;
    wifi_config.sta.threshold.authmode = AUTH_THRESHOLD;
    ESP_LOGI(TAG, "Connecting to %s...", (const char *)wifi_config.sta.ssid);
    ESP_ERROR_CHECK(esp_wifi_set_config(WIFI_IF_STA, &wifi_config));
    esp_err_t ret = esp_wifi_connect();
    if (ret != ESP_OK) {
        ESP_LOGE(TAG, "WiFi connect failed! ret:%x", (unsigned)ret);
        return ret;
    }
    ESP_LOGI(TAG, "Waiting for IP(s)");
    if (xSemaphoreTake(s_got_ip, pdMS_TO_TICKS(10000)) != pdTRUE) ESP_LOGW(TAG, "Gave up waiting for IPv4 address.");
    if (s_retries > CONFIG_EXAMPLE_WIFI_CONN_MAX_RETRY) return ESP_FAIL;

    esp_netif_ip_info_t ip;
    ESP_ERROR_CHECK(esp_netif_get_ip_info(s_sta_netif, &ip));
    ESP_LOGI(TAG, "Connected to %s", EXAMPLE_NETIF_DESC_STA);
    ESP_LOGI(TAG, "- IPv4 address: " IPSTR ",", IP2STR(&ip.ip));
    return ESP_OK;
}

WEAK esp_err_t example_disconnect(void) {
    if (!s_sta_netif) return ESP_ERR_INVALID_STATE;
    esp_event_handler_unregister(WIFI_EVENT, WIFI_EVENT_STA_DISCONNECTED, on_disconnected);
    esp_event_handler_unregister(IP_EVENT, IP_EVENT_STA_GOT_IP, on_got_ip);
    if (s_got_ip) {
        vSemaphoreDelete(s_got_ip);
        s_got_ip = NULL;
    }
    esp_err_t err = esp_wifi_disconnect();
    if (err != ESP_OK) return err;
    err = esp_wifi_stop();
    if (err == ESP_ERR_WIFI_NOT_INIT) return ESP_OK;
    if (err != ESP_OK) return err;
    err = esp_wifi_deinit();
    esp_netif_destroy(s_sta_netif);
    s_sta_netif = NULL;
    return err;
}
#endif /* CONFIG_EXAMPLE_CONNECT_WIFI */
