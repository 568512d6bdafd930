/* espressif/led_strip on the host: the calls of led_strip.h as the component's 3.0.3 sources
 * (led_strip_api.c, led_strip_rmt_dev.c, led_strip_spi_dev.c) make them — the colour format and
 * its checks, the pixel index checks, the HSV conversion, clear as zeroed pixels refreshed — with
 * the RMT channel or SPI bus replaced by the runtime's hil_led_strip_show at each refresh (the log
 * line, and the rig on the virtual clock). Errors log as ESP-IDF's ESP_RETURN_ON_FALSE does,
 * "E (ms) led_strip_rmt: led_strip_rmt_set_pixel(40): index out of maximum number of LEDs", with
 * the function and line of the component's (and the driver's) source. */
#include <stdbool.h>
#include <stdlib.h>
#include <string.h>
#include "esp_log.h"
#include "led_strip.h"
#include "hil_drivers.h"

/* ESP_RETURN_ON_FALSE's log line, at the line of ESP-IDF's source. */
#define FAILED(tag, func, line, ...) ESP_LOGE(tag, func "(" #line "): " __VA_ARGS__)

static const char *TAG = "led_strip";
static const char *RMT_TAG = "led_strip_rmt";
static const char *SPI_TAG = "led_strip_spi";

struct led_strip_t {
    const char *tag; /* the backend's: led_strip_rmt or led_strip_spi */
    int gpio;
    int spi_bus;     /* -1 for RMT */
    uint32_t len;
    led_color_component_format_t format;
    uint16_t colors[]; /* len × num_components: red, green, blue (white) of each pixel */
};

static bool spi_bus_taken[SPI_HOST_MAX];

/* GPIO_IS_VALID_OUTPUT_GPIO on an ESP32 (SOC_GPIO_VALID_OUTPUT_GPIO_MASK): 0–33 but 24, 28–31. */
static bool valid_output_gpio(int gpio) {
    return gpio >= 0 && gpio <= 33 && gpio != 24 && !(gpio >= 28 && gpio <= 31);
}

/* The strip's colour format as led_strip_new_rmt_device/_spi_device settle it: 3.x's
 * color_component_format, else 2.x's led_pixel_format, else GRB; 16-bit for a WS2816. */
static led_color_component_format_t settle_format(const led_strip_config_t *config) {
    led_color_component_format_t format = config->color_component_format;
    if (format.format_id == 0)
        format = config->led_pixel_format == LED_PIXEL_FORMAT_GRBW ? LED_STRIP_COLOR_COMPONENT_FMT_GRBW
                                                                   : LED_STRIP_COLOR_COMPONENT_FMT_GRB;
    if (config->led_model == LED_MODEL_WS2816) format.format.bytes_per_color = 2;
    if (format.format.bytes_per_color == 0) format.format.bytes_per_color = 1;
    return format;
}

/* The format's positions cover its components exactly once; ESP_ERR_INVALID_ARG else. */
static esp_err_t check_format(led_color_component_format_t f, bool rmt) {
    const char *tag = rmt ? RMT_TAG : SPI_TAG;
    unsigned mask = 1u << f.format.r_pos | 1u << f.format.g_pos | 1u << f.format.b_pos;
    if (f.format.num_components == 3) {
        if (mask == 0x07) return ESP_OK;
        if (rmt) FAILED(tag, "led_strip_new_rmt_device", 133, "invalid order argument");
        else FAILED(tag, "led_strip_new_spi_device", 156, "invalid order argument");
        return ESP_ERR_INVALID_ARG;
    }
    if (f.format.num_components == 4) {
        if ((mask | 1u << f.format.w_pos) == 0x0F) return ESP_OK;
        if (rmt) FAILED(tag, "led_strip_new_rmt_device", 137, "invalid order argument");
        else FAILED(tag, "led_strip_new_spi_device", 160, "invalid order argument");
        return ESP_ERR_INVALID_ARG;
    }
    if (rmt) FAILED(tag, "led_strip_new_rmt_device", 139, "invalid number of color components: %d", f.format.num_components);
    else FAILED(tag, "led_strip_new_spi_device", 162, "invalid number of color components: %d", f.format.num_components);
    return ESP_ERR_INVALID_ARG;
}

static esp_err_t new_strip(const led_strip_config_t *config, bool rmt, int spi_bus, led_strip_handle_t *ret) {
    led_color_component_format_t format = settle_format(config);
    esp_err_t err = check_format(format, rmt);
    if (err != ESP_OK) return err;
    struct led_strip_t *strip =
        calloc(1, sizeof *strip + (size_t)config->max_leds * format.format.num_components * sizeof(uint16_t));
    if (!strip) {
        if (rmt) FAILED(RMT_TAG, "led_strip_new_rmt_device", 146, "no mem for rmt strip");
        else FAILED(SPI_TAG, "led_strip_new_spi_device", 175, "no mem for spi strip");
        return ESP_ERR_NO_MEM;
    }
    strip->tag = rmt ? RMT_TAG : SPI_TAG;
    strip->gpio = config->strip_gpio_num;
    strip->spi_bus = spi_bus;
    strip->len = config->max_leds;
    strip->format = format;
    *ret = strip;
    return ESP_OK;
}

esp_err_t led_strip_new_rmt_device(const led_strip_config_t *led_config, const led_strip_rmt_config_t *rmt_config,
                                   led_strip_handle_t *ret_strip) {
    if (!led_config || !rmt_config || !ret_strip) {
        FAILED(RMT_TAG, "led_strip_new_rmt_device", 116, "invalid argument");
        return ESP_ERR_INVALID_ARG;
    }
    if (!valid_output_gpio(led_config->strip_gpio_num)) {
        /* rmt_new_tx_channel's check (esp_driver_rmt/src/rmt_tx.c) */
        FAILED("rmt", "rmt_new_tx_channel", 261, "invalid GPIO number %d", led_config->strip_gpio_num);
        FAILED(RMT_TAG, "led_strip_new_rmt_device", 168, "create RMT TX channel failed");
        return ESP_ERR_INVALID_ARG;
    }
    return new_strip(led_config, true, -1, ret_strip);
}

esp_err_t led_strip_new_spi_device(const led_strip_config_t *led_config, const led_strip_spi_config_t *spi_config,
                                   led_strip_handle_t *ret_strip) {
    if (!led_config || !spi_config || !ret_strip) {
        FAILED(SPI_TAG, "led_strip_new_spi_device", 140, "invalid argument");
        return ESP_ERR_INVALID_ARG;
    }
    int bus = (int)spi_config->spi_bus;
    /* spi_bus_initialize's checks (esp_driver_spi/src/gpspi/spi_common.c): SPI1 is the flash's */
    if (bus != SPI2_HOST && bus != SPI3_HOST) {
        FAILED("spi_common", "spi_bus_initialize", 906, "invalid host_id");
        FAILED(SPI_TAG, "led_strip_new_spi_device", 193, "create SPI bus failed");
        return ESP_ERR_INVALID_ARG;
    }
    if (spi_bus_taken[bus]) {
        FAILED("spi_common", "spi_bus_initialize", 907, "SPI bus already initialized.");
        FAILED(SPI_TAG, "led_strip_new_spi_device", 193, "create SPI bus failed");
        return ESP_ERR_INVALID_STATE;
    }
    if (!valid_output_gpio(led_config->strip_gpio_num)) {
        FAILED(SPI_TAG, "led_strip_new_spi_device", 193, "create SPI bus failed");
        return ESP_ERR_INVALID_ARG;
    }
    esp_err_t err = new_strip(led_config, false, bus, ret_strip);
    if (err == ESP_OK) spi_bus_taken[bus] = true;
    return err;
}

static esp_err_t set(led_strip_handle_t strip, uint32_t index, uint32_t red, uint32_t green, uint32_t blue,
                     uint32_t white) {
    unsigned n = strip->format.format.num_components;
    uint16_t *px = strip->colors + (size_t)index * n;
    /* the bytes the strip's buffer keeps of each value: the low 8 or 16 bits */
    uint32_t keep = strip->format.format.bytes_per_color == 2 ? 0xffff : 0xff;
    px[0] = (uint16_t)(red & keep);
    px[1] = (uint16_t)(green & keep);
    px[2] = (uint16_t)(blue & keep);
    if (n == 4) px[3] = (uint16_t)(white & keep);
    return ESP_OK;
}

static bool index_ok(led_strip_handle_t strip, uint32_t index, bool rgbw) {
    if (index < strip->len) return true;
    bool rmt = strip->spi_bus < 0;
    if (rgbw) {
        if (rmt) FAILED(RMT_TAG, "led_strip_rmt_set_pixel_rgbw", 63, "index out of maximum number of LEDs");
        else FAILED(SPI_TAG, "led_strip_spi_set_pixel_rgbw", 78, "index out of maximum number of LEDs");
    } else {
        if (rmt) FAILED(RMT_TAG, "led_strip_rmt_set_pixel", 40, "index out of maximum number of LEDs");
        else FAILED(SPI_TAG, "led_strip_spi_set_pixel", 54, "index out of maximum number of LEDs");
    }
    return false;
}

esp_err_t led_strip_set_pixel(led_strip_handle_t strip, uint32_t index, uint32_t red, uint32_t green, uint32_t blue) {
    if (!strip) {
        FAILED(TAG, "led_strip_set_pixel", 15, "invalid argument");
        return ESP_ERR_INVALID_ARG;
    }
    if (!index_ok(strip, index, false)) return ESP_ERR_INVALID_ARG;
    return set(strip, index, red, green, blue, 0);
}

esp_err_t led_strip_set_pixel_rgbw(led_strip_handle_t strip, uint32_t index, uint32_t red, uint32_t green,
                                   uint32_t blue, uint32_t white) {
    if (!strip) {
        FAILED(TAG, "led_strip_set_pixel_rgbw", 127, "invalid argument");
        return ESP_ERR_INVALID_ARG;
    }
    if (!index_ok(strip, index, true)) return ESP_ERR_INVALID_ARG;
    if (strip->format.format.num_components != 4) {
        if (strip->spi_bus < 0) FAILED(RMT_TAG, "led_strip_rmt_set_pixel_rgbw", 64, "led doesn't have 4 components");
        else FAILED(SPI_TAG, "led_strip_spi_set_pixel_rgbw", 79, "led doesn't have 4 components");
        return ESP_ERR_INVALID_ARG;
    }
    return set(strip, index, red, green, blue, white);
}

/* led_strip_api.c's HSV to RGB, with `full` the largest value (255, or 65535 for _hsv_16). */
static void hsv_to_rgb(uint32_t hue, uint32_t saturation, uint32_t value, uint32_t full, uint32_t rgb[3]) {
    uint32_t rgb_max = value;
    uint32_t rgb_min = rgb_max * (full - saturation) / full;
    uint32_t i = hue / 60;
    uint32_t diff = hue % 60;
    uint32_t rgb_adj = (rgb_max - rgb_min) * diff / 60;
    switch (i) {
    case 0: rgb[0] = rgb_max, rgb[1] = rgb_min + rgb_adj, rgb[2] = rgb_min; break;
    case 1: rgb[0] = rgb_max - rgb_adj, rgb[1] = rgb_max, rgb[2] = rgb_min; break;
    case 2: rgb[0] = rgb_min, rgb[1] = rgb_max, rgb[2] = rgb_min + rgb_adj; break;
    case 3: rgb[0] = rgb_min, rgb[1] = rgb_max - rgb_adj, rgb[2] = rgb_max; break;
    case 4: rgb[0] = rgb_min + rgb_adj, rgb[1] = rgb_min, rgb[2] = rgb_max; break;
    default: rgb[0] = rgb_max, rgb[1] = rgb_min, rgb[2] = rgb_max - rgb_adj; break;
    }
}

esp_err_t led_strip_set_pixel_hsv(led_strip_handle_t strip, uint32_t index, uint16_t hue, uint8_t saturation,
                                  uint8_t value) {
    if (!strip) {
        FAILED(TAG, "led_strip_set_pixel_hsv", 21, "invalid argument");
        return ESP_ERR_INVALID_ARG;
    }
    uint32_t rgb[3];
    hsv_to_rgb(hue, saturation, value, 255, rgb);
    return led_strip_set_pixel(strip, index, rgb[0], rgb[1], rgb[2]);
}

esp_err_t led_strip_set_pixel_hsv_16(led_strip_handle_t strip, uint32_t index, uint16_t hue, uint16_t saturation,
                                     uint16_t value) {
    if (!strip) {
        FAILED(TAG, "led_strip_set_pixel_hsv_16", 74, "invalid argument");
        return ESP_ERR_INVALID_ARG;
    }
    uint32_t rgb[3];
    hsv_to_rgb(hue, saturation, value, 65535, rgb);
    return led_strip_set_pixel(strip, index, rgb[0], rgb[1], rgb[2]);
}

esp_err_t led_strip_refresh(led_strip_handle_t strip) {
    if (!strip) {
        FAILED(TAG, "led_strip_refresh", 133, "invalid argument");
        return ESP_ERR_INVALID_ARG;
    }
    unsigned n = strip->format.format.num_components;
    unsigned bytes = strip->format.format.bytes_per_color;
    size_t values = (size_t)strip->len * n;
    uint8_t *colors = malloc(values * bytes + 1);
    if (!colors) return ESP_ERR_NO_MEM;
    for (size_t v = 0; v < values; v++) {
        if (bytes == 2) {
            colors[2 * v] = (uint8_t)(strip->colors[v] >> 8);
            colors[2 * v + 1] = (uint8_t)strip->colors[v];
        } else {
            colors[v] = (uint8_t)strip->colors[v];
        }
    }
    hil_led_strip_show(strip->gpio, n, bytes, colors, strip->len);
    free(colors);
    return ESP_OK;
}

esp_err_t led_strip_clear(led_strip_handle_t strip) {
    if (!strip) {
        FAILED(TAG, "led_strip_clear", 139, "invalid argument");
        return ESP_ERR_INVALID_ARG;
    }
    memset(strip->colors, 0, (size_t)strip->len * strip->format.format.num_components * sizeof(uint16_t));
    return led_strip_refresh(strip);
}

esp_err_t led_strip_del(led_strip_handle_t strip) {
    if (!strip) {
        FAILED(TAG, "led_strip_del", 145, "invalid argument");
        return ESP_ERR_INVALID_ARG;
    }
    if (strip->spi_bus >= 0) spi_bus_taken[strip->spi_bus] = false;
    free(strip);
    return ESP_OK;
}
