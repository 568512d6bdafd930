/* LED strips: what the host tree's espressif/led_strip component shows at each refresh (and
 * clear). One log line per refresh, "I (ms) led_strip: GPIO8: #ff0000, #000000" (a pixel's red,
 * green, blue and, for RGBW strips, white, in hex: two digits each, four for 16-bit strips), and
 * on the virtual clock a LED_STRIP message to the rig, whose trace records the colours at that
 * instant. */
#include <stdio.h>
#include <stdlib.h>
#include "hil_drivers.h"
#include "esp_log.h"

static const char *TAG = "led_strip";

static void log_colors(int gpio, size_t pixel_bytes, const uint8_t *colors, size_t pixels) {
    if (esp_log_level_get(TAG) < ESP_LOG_INFO) return;
    size_t cap = 64 + pixels * (2 * pixel_bytes + 3);
    char *line = malloc(cap);
    if (!line) return;
    size_t at = (size_t)snprintf(line, cap, "I (%u) %s: GPIO%d:", (unsigned)esp_log_timestamp(), TAG, gpio);
    for (size_t p = 0; p < pixels; p++) {
        at += (size_t)snprintf(line + at, cap - at, "%s#", p ? ", " : " ");
        for (size_t b = 0; b < pixel_bytes; b++)
            at += (size_t)snprintf(line + at, cap - at, "%02x", colors[p * pixel_bytes + b]);
    }
    snprintf(line + at, cap - at, "\n");
    fputs(line, stdout);
    free(line);
}

void hil_led_strip_show(int gpio, unsigned components, unsigned bytes_per_color, const uint8_t *colors, size_t pixels) {
    size_t pixel_bytes = (size_t)components * bytes_per_color;
    log_colors(gpio, pixel_bytes, colors, pixels);
    if (!hil_virtual) return;
    uint8_t head[3] = {(uint8_t)gpio, (uint8_t)components, (uint8_t)bytes_per_color};
    hil_lock();
    hil_link_send_locked(HIL_MSG_LED_STRIP, head, sizeof head, colors, pixels * pixel_bytes);
    hil_unlock();
}
