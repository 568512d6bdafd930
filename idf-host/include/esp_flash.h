/* esp_flash.h for the host build: the size queries of the default flash chip. The chip is
 * CONFIG_HIL_FLASH_CHIP_SIZE_MB (4 MB); like ESP-IDF, esp_flash_get_size() reports the image
 * header's size (CONFIG_ESPTOOLPY_FLASHSIZE) when that is smaller than the chip. */
#pragma once
#include <stdint.h>
#include "esp_err.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct esp_flash_t esp_flash_t;

/* The default chip; NULL means it too, as in ESP-IDF. */
extern esp_flash_t *esp_flash_default_chip;

esp_err_t esp_flash_get_size(esp_flash_t *chip, uint32_t *out_size);
esp_err_t esp_flash_get_physical_size(esp_flash_t *chip, uint32_t *flash_size);
esp_err_t esp_flash_read_id(esp_flash_t *chip, uint32_t *out_id);

#ifdef __cplusplus
}
#endif
