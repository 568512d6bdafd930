/* led_strip_rmt.h of espressif/led_strip (3.0.3, the same in 2.x on ESP-IDF 5) for the host
 * build: the RMT backend's configuration. */
#pragma once

#include <stddef.h>
#include <stdint.h>
#include "esp_err.h"
#include "led_strip_types.h"
#include "esp_idf_version.h"
#include "driver/rmt_types.h"

#ifdef __cplusplus
extern "C" {
#endif

/* LED Strip RMT specific configuration */
typedef struct {
    rmt_clock_source_t clk_src; /* RMT clock source */
    uint32_t resolution_hz;     /* RMT tick resolution, if set to zero, a default resolution (10MHz) will be applied */
    size_t mem_block_symbols;   /* How many RMT symbols can one RMT channel hold at one time. Set to 0 will fallback to use the default size. */
    struct led_strip_rmt_extra_config {
        uint32_t with_dma: 1;   /* Use DMA to transmit data */
    } flags;                    /* Extra driver flags */
} led_strip_rmt_config_t;

/* Create LED strip based on RMT TX channel: ESP_OK, or ESP_ERR_INVALID_ARG (a NULL argument, an
 * invalid colour format or a GPIO that cannot drive an output), ESP_ERR_NO_MEM. */
esp_err_t led_strip_new_rmt_device(const led_strip_config_t *led_config, const led_strip_rmt_config_t *rmt_config, led_strip_handle_t *ret_strip);

#ifdef __cplusplus
}
#endif
