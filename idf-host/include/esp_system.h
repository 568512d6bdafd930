/* esp_system.h for the host build: restart (ends the process), heap figures, reset reason. */
#pragma once
#include <stdint.h>
#include "esp_err.h"
/* ESP-IDF 4.x declared these here; 5.x apps include them themselves */
#include "esp_chip_info.h"
#include "esp_idf_version.h"
#include "esp_mac.h"
#include "esp_random.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
    ESP_RST_UNKNOWN,
    ESP_RST_POWERON,
    ESP_RST_EXT,
    ESP_RST_SW,
    ESP_RST_PANIC,
    ESP_RST_INT_WDT,
    ESP_RST_TASK_WDT,
    ESP_RST_WDT,
    ESP_RST_DEEPSLEEP,
    ESP_RST_BROWNOUT,
    ESP_RST_SDIO,
} esp_reset_reason_t;

/* On the chip this reboots; the host build logs it and exits with status 1. */
void esp_restart(void) __attribute__((noreturn));
uint32_t esp_get_free_heap_size(void);
uint32_t esp_get_minimum_free_heap_size(void);
esp_reset_reason_t esp_reset_reason(void);

#ifdef __cplusplus
}
#endif
