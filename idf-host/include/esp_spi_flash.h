/* esp_spi_flash.h: ESP-IDF 4.x's name for the legacy flash header. */
#pragma once
#include "spi_flash_mmap.h"
#include "esp_flash.h"
