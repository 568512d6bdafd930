/* protocol_examples_common.h for the host build: ESP-IDF 5.x's example connection helper
 * (examples/common_components/protocol_examples_common) over the rig's Wi-Fi stand-in, station
 * only. Its options (CONFIG_EXAMPLE_WIFI_SSID, …) come from the runtime's Kconfig.examples,
 * sourced when an app uses this header or names the component. */
#pragma once
#include "sdkconfig.h"
#include "esp_err.h"
#include "esp_netif.h"

#ifdef __cplusplus
extern "C" {
#endif

#if CONFIG_EXAMPLE_CONNECT_WIFI
#define EXAMPLE_NETIF_DESC_STA "example_netif_sta"
#define EXAMPLE_INTERFACE get_example_netif_from_desc(EXAMPLE_NETIF_DESC_STA)
#define get_example_netif() get_example_netif_from_desc(EXAMPLE_NETIF_DESC_STA)
#endif

/* Starts Wi-Fi as a station, connects to CONFIG_EXAMPLE_WIFI_SSID and waits (up to 10 s) for
 * an IPv4 address; ESP_OK once connected, ESP_FAIL after CONFIG_EXAMPLE_WIFI_CONN_MAX_RETRY
 * failed attempts. The app calls esp_netif_init() and esp_event_loop_create_default() first. */
esp_err_t example_connect(void);
/* Disconnects and stops Wi-Fi. */
esp_err_t example_disconnect(void);
/* stdin/stdout are the host's already: nothing to do. */
esp_err_t example_configure_stdin_stdout(void);
/* The interface example_connect() made, by its description ("example_netif_sta"). */
esp_netif_t *get_example_netif_from_desc(const char *desc);

#ifdef __cplusplus
}
#endif
