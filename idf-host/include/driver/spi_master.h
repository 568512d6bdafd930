/* driver/spi_master.h for the host build: the SPI hosts and clock sources of an ESP32
 * (hal/spi_types.h, soc/clk_tree_defs.h), the types led_strip's SPI backend configuration names.
 * The SPI master driver itself is not modelled. */
#pragma once

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
    SPI1_HOST = 0, /* SPI1: the flash's */
    SPI2_HOST = 1, /* SPI2 (HSPI) */
    SPI3_HOST = 2, /* SPI3 (VSPI) */
    SPI_HOST_MAX,
} spi_host_device_t;
#define HSPI_HOST SPI2_HOST
#define VSPI_HOST SPI3_HOST

typedef enum {
    SPI_CLK_SRC_DEFAULT = 4, /* SOC_MOD_CLK_APB */
    SPI_CLK_SRC_APB = 4,
} soc_periph_spi_clk_src_t;
typedef soc_periph_spi_clk_src_t spi_clock_source_t;

#ifdef __cplusplus
}
#endif
