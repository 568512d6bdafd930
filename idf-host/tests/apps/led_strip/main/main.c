/* espressif/led_strip from the host tree (main/idf_component.yml: a registry dependency): an RMT
 * strip of 3 pixels on GPIO 8 and an SPI RGBW strip of 2 on GPIO 18 refreshed at 0, 100, 250 and
 * 350 ms, 2.x's pixel format and a WS2816's 16-bit colours, and the component's argument checks
 * (tests/led_strip.rs, on both clocks; hil-runner's tests/led_strip.rs reads the trace). */
#include <stdio.h>
#include "esp_err.h"
#include "freertos/FreeRTOS.h"
#include "freertos/task.h"
#include "led_strip.h"

static void report(const char *what, esp_err_t err) { printf("%s: %s\n", what, esp_err_to_name(err)); }

void app_main(void) {
    led_strip_handle_t rgb, grbw, old, wide, bad;
    led_strip_config_t config = {.strip_gpio_num = 8, .max_leds = 3};
    led_strip_rmt_config_t rmt = {.resolution_hz = 10 * 1000 * 1000, .flags.with_dma = false};
    report("rmt", led_strip_new_rmt_device(&config, &rmt, &rgb));
    report("clear", led_strip_clear(rgb));
    led_strip_set_pixel(rgb, 0, 255, 0, 0);
    led_strip_set_pixel_hsv(rgb, 1, 120, 255, 255);
    led_strip_set_pixel(rgb, 2, 0x110, 0x20, 0x30); /* the low byte is kept */
    report("pixel 3 of 3", led_strip_set_pixel(rgb, 3, 1, 1, 1));
    report("rgbw on rgb", led_strip_set_pixel_rgbw(rgb, 0, 1, 2, 3, 4));
    vTaskDelay(pdMS_TO_TICKS(100));
    report("refresh", led_strip_refresh(rgb));

    led_strip_config_t rgbw_config = {
        .strip_gpio_num = 18,
        .max_leds = 2,
        .led_model = LED_MODEL_SK6812,
        .color_component_format = LED_STRIP_COLOR_COMPONENT_FMT_GRBW,
    };
    led_strip_spi_config_t spi = {.spi_bus = SPI2_HOST, .flags.with_dma = true};
    report("spi", led_strip_new_spi_device(&rgbw_config, &spi, &grbw));
    report("spi bus again", led_strip_new_spi_device(&rgbw_config, &spi, &bad));
    led_strip_set_pixel_rgbw(grbw, 0, 1, 2, 3, 4);
    led_strip_set_pixel(grbw, 1, 5, 6, 7);
    vTaskDelay(pdMS_TO_TICKS(150));
    report("refresh rgbw", led_strip_refresh(grbw));

    /* 2.x's pixel format; a WS2816 has 16-bit colours */
    led_strip_config_t v2 = {.strip_gpio_num = 19, .max_leds = 1, .led_pixel_format = LED_PIXEL_FORMAT_GRBW};
    report("2.x GRBW", led_strip_new_rmt_device(&v2, &rmt, &old));
    report("2.x rgbw", led_strip_set_pixel_rgbw(old, 0, 9, 8, 7, 6));
    led_strip_refresh(old);
    led_strip_config_t ws2816 = {.strip_gpio_num = 21, .max_leds = 1, .led_model = LED_MODEL_WS2816};
    report("ws2816", led_strip_new_rmt_device(&ws2816, &rmt, &wide));
    led_strip_set_pixel_hsv_16(wide, 0, 240, 65535, 65535);
    led_strip_refresh(wide);

    /* what the chip refuses */
    config.strip_gpio_num = 34; /* input only */
    report("gpio 34", led_strip_new_rmt_device(&config, &rmt, &bad));
    led_strip_config_t order = {
        .strip_gpio_num = 4,
        .max_leds = 1,
        .color_component_format = {.format = {.r_pos = 0, .g_pos = 0, .b_pos = 2, .num_components = 3}},
    };
    report("bad order", led_strip_new_rmt_device(&order, &rmt, &bad));
    led_strip_spi_config_t flash_bus = {.spi_bus = SPI1_HOST};
    report("spi1", led_strip_new_spi_device(&rgbw_config, &flash_bus, &bad));
    report("NULL", led_strip_refresh(NULL));

    vTaskDelay(pdMS_TO_TICKS(100));
    report("clear", led_strip_clear(rgb));
    report("del", led_strip_del(rgb));
    report("del spi", led_strip_del(grbw));
    report("spi after del", led_strip_new_spi_device(&rgbw_config, &spi, &grbw));
}
