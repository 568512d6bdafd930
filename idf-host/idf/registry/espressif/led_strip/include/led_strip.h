/* led_strip.h of espressif/led_strip (3.0.3; 2.x's calls are the same) for the host build. There
 * is no strip: led_strip_refresh (and led_strip_clear, which refreshes) logs the colours every
 * pixel shows from then on, "I (ms) led_strip: GPIO8: #ff0000, #000000", and on the virtual
 * clock tells the rig, whose trace records them ("firmware: LED strip GPIO8: #ff0000, #000000"). */
#pragma once

#include <stdint.h>
#include "esp_err.h"
#include "led_strip_rmt.h"
#include "led_strip_spi.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Set RGB for a specific pixel (0–255 each; 0–65535 on 16-bit strips) */
esp_err_t led_strip_set_pixel(led_strip_handle_t strip, uint32_t index, uint32_t red, uint32_t green, uint32_t blue);

/* Set RGBW for a specific pixel: only for strips with a white component (ESP_ERR_INVALID_ARG else) */
esp_err_t led_strip_set_pixel_rgbw(led_strip_handle_t strip, uint32_t index, uint32_t red, uint32_t green, uint32_t blue, uint32_t white);

/* Set HSV for a specific pixel: hue 0–360, saturation and value 0–255 */
esp_err_t led_strip_set_pixel_hsv(led_strip_handle_t strip, uint32_t index, uint16_t hue, uint8_t saturation, uint8_t value);

/* Set HSV for a specific pixel in 16-bit resolution: hue 0–360, saturation and value 0–65535 */
esp_err_t led_strip_set_pixel_hsv_16(led_strip_handle_t strip, uint32_t index, uint16_t hue, uint16_t saturation, uint16_t value);

/* Refresh memory colors to LEDs */
esp_err_t led_strip_refresh(led_strip_handle_t strip);

/* Clear LED strip (turn off all LEDs): the pixels are zeroed and refreshed */
esp_err_t led_strip_clear(led_strip_handle_t strip);

/* Free LED strip resources */
esp_err_t led_strip_del(led_strip_handle_t strip);

#ifdef __cplusplus
}
#endif
