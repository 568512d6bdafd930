/* led_strip_spi.h of espressif/led_strip (3.0.3; 2.4 and later) for the host build: the SPI
 * backend's configuration. */
#pragma once

#include <stdint.h>
#include "esp_err.h"
#include "driver/spi_master.h"
#include "led_strip_types.h"

#ifdef __cplusplus
extern "C" {
#endif

/* LED Strip SPI specific configuration */
typedef struct {
    spi_clock_source_t clk_src; /* SPI clock source */
    spi_host_device_t spi_bus;  /* SPI bus ID (SPI2_HOST or SPI3_HOST on an ESP32) */
    struct {
        uint32_t with_dma: 1;   /* Use DMA to transmit data */
    } flags;                    /* Extra driver flags */
} led_strip_spi_config_t;

/* Create LED strip based on SPI MOSI channel: ESP_OK, or ESP_ERR_INVALID_ARG (a NULL argument,
 * an invalid colour format or bus, a GPIO that cannot drive an output), ESP_ERR_NO_MEM. */
esp_err_t led_strip_new_spi_device(const led_strip_config_t *led_config, const led_strip_spi_config_t *spi_config, led_strip_handle_t *ret_strip);

#ifdef __cplusplus
}
#endif
