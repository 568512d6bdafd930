/* led_strip_types.h of espressif/led_strip for the host build: 3.0.3's types (led_model_t,
 * led_color_component_format_t and its LED_STRIP_COLOR_COMPONENT_FMT_* macros) plus 2.x's
 * led_pixel_format_t (2.2–2.5.5), so an app written for either builds; led_strip_config_t holds
 * the fields of both. */
#pragma once

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Type of LED strip handle */
typedef struct led_strip_t *led_strip_handle_t;

/* LED strip model: different models have different timing parameters */
typedef enum {
    LED_MODEL_WS2812, /* LED strip model: WS2812 */
    LED_MODEL_SK6812, /* LED strip model: SK6812 */
    LED_MODEL_WS2811, /* LED strip model: WS2811 */
    LED_MODEL_WS2816, /* LED strip model: WS2816 (16-bit colours) */
    LED_MODEL_INVALID /* Invalid LED strip model */
} led_model_t;

/* 2.x: the pixel format (replaced by color_component_format in 3.0) */
typedef enum {
    LED_PIXEL_FORMAT_GRB,    /* Pixel format: GRB */
    LED_PIXEL_FORMAT_GRBW,   /* Pixel format: GRBW */
    LED_PIXEL_FORMAT_INVALID /* Invalid pixel format */
} led_pixel_format_t;

/* The order of the colour components in each pixel, and their number */
typedef union {
    struct format_layout {
        uint32_t r_pos: 2;           /* Position of the red channel in the color order: 0~3 */
        uint32_t g_pos: 2;           /* Position of the green channel in the color order: 0~3 */
        uint32_t b_pos: 2;           /* Position of the blue channel in the color order: 0~3 */
        uint32_t w_pos: 2;           /* Position of the white channel in the color order: 0~3 */
        uint32_t reserved: 19;       /* Reserved */
        uint32_t bytes_per_color: 2; /* Bytes per color component: 1 or 2. If set to 0, it will fallback to 1 */
        uint32_t num_components: 3;  /* Number of color components per pixel: 3 or 4. If set to 0, it will fallback to 3 */
    } format;                        /* Format layout */
    uint32_t format_id;              /* Format ID */
} led_color_component_format_t;

/* Helper macros to set the color component format */
#define LED_STRIP_COLOR_COMPONENT_FMT_GRB (led_color_component_format_t){.format = {.r_pos = 1, .g_pos = 0, .b_pos = 2, .w_pos = 3, .reserved = 0, .bytes_per_color = 1, .num_components = 3}}
#define LED_STRIP_COLOR_COMPONENT_FMT_GRB_16 (led_color_component_format_t){.format = {.r_pos = 1, .g_pos = 0, .b_pos = 2, .w_pos = 3, .reserved = 0, .bytes_per_color = 2, .num_components = 3}}
#define LED_STRIP_COLOR_COMPONENT_FMT_GRBW (led_color_component_format_t){.format = {.r_pos = 1, .g_pos = 0, .b_pos = 2, .w_pos = 3, .reserved = 0, .bytes_per_color = 1, .num_components = 4}}
#define LED_STRIP_COLOR_COMPONENT_FMT_GRBW_16 (led_color_component_format_t){.format = {.r_pos = 1, .g_pos = 0, .b_pos = 2, .w_pos = 3, .reserved = 0, .bytes_per_color = 2, .num_components = 4}}
#define LED_STRIP_COLOR_COMPONENT_FMT_RGB (led_color_component_format_t){.format = {.r_pos = 0, .g_pos = 1, .b_pos = 2, .w_pos = 3, .reserved = 0, .bytes_per_color = 1, .num_components = 3}}
#define LED_STRIP_COLOR_COMPONENT_FMT_RGB_16 (led_color_component_format_t){.format = {.r_pos = 0, .g_pos = 1, .b_pos = 2, .w_pos = 3, .reserved = 0, .bytes_per_color = 2, .num_components = 3}}
#define LED_STRIP_COLOR_COMPONENT_FMT_RGBW (led_color_component_format_t){.format = {.r_pos = 0, .g_pos = 1, .b_pos = 2, .w_pos = 3, .reserved = 0, .bytes_per_color = 1, .num_components = 4}}
#define LED_STRIP_COLOR_COMPONENT_FMT_RGBW_16 (led_color_component_format_t){.format = {.r_pos = 0, .g_pos = 1, .b_pos = 2, .w_pos = 3, .reserved = 0, .bytes_per_color = 2, .num_components = 4}}

/* LED strip common configuration, not specific to a backend peripheral */
typedef struct {
    int strip_gpio_num;                 /* GPIO number that used by LED strip */
    uint32_t max_leds;                  /* Maximum number of LEDs that can be controlled in a single strip */
    led_pixel_format_t led_pixel_format; /* 2.x: LED pixel format (used when color_component_format is 0) */
    led_model_t led_model;              /* Specifies the LED strip model (e.g., WS2812, SK6812) */
    led_color_component_format_t color_component_format; /* 3.x: the order of color components in each pixel */
    struct led_strip_extra_flags {
        uint32_t invert_out: 1; /* Invert output signal */
    } flags;                    /* Extra driver flags */
} led_strip_config_t;

#ifdef __cplusplus
}
#endif
