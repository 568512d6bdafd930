/* ezwifi: connect the ESP32 to the lab's WiFi as a station with a static IP and wait until it
 * has the address (event-group bits set by the WiFi and IP event handlers). */
#pragma once
#include "esp_err.h"

esp_err_t ezwifi_connect_static(const char *ssid, const char *password, const char *ip, const char *gateway,
                                const char *netmask);
