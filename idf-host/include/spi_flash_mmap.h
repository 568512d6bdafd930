/* spi_flash_mmap.h for the host build: sector size and the legacy chip-size query (ESP-IDF 5.x
 * keeps spi_flash_get_chip_size() for old apps; it reports what esp_flash_get_size() does).
 * Memory-mapping flash is not offered. */
#pragma once
#include <stddef.h>
#include <stdint.h>
#include "esp_err.h"

#ifdef __cplusplus
extern "C" {
#endif

#define SPI_FLASH_SEC_SIZE 4096
#define SPI_FLASH_MMU_PAGE_SIZE 0x10000

uint32_t spi_flash_get_chip_size(void);

#ifdef __cplusplus
}
#endif
