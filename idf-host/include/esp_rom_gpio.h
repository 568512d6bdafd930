/* The ROM's GPIO-matrix calls (ESP-IDF's components/esp_rom/include/esp_rom_gpio.h). On the host
 * they are recorded (gpio_hal_get_in_signal_connected_io reads the input side back) and route
 * nothing: a UART's bytes stay on its own device whatever the matrix says. */
#pragma once

#include <stdbool.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* the ESP32's constant inputs (soc/gpio_pins.h) and "the GPIO's own level" output (gpio_sig_map.h) */
#define GPIO_MATRIX_CONST_ONE_INPUT (0x38)
#define GPIO_MATRIX_CONST_ZERO_INPUT (0x30)
#define SIG_GPIO_OUT_IDX 256

void esp_rom_gpio_pad_select_gpio(uint32_t iopad_num);
void esp_rom_gpio_pad_pullup_only(uint32_t iopad_num);
void esp_rom_gpio_pad_unhold(uint32_t gpio_num);
void esp_rom_gpio_pad_set_drv(uint32_t iopad_num, uint32_t drv);
void esp_rom_gpio_connect_in_signal(uint32_t gpio_num, uint32_t signal_idx, bool inv);
void esp_rom_gpio_connect_out_signal(uint32_t gpio_num, uint32_t signal_idx, bool out_inv, bool oen_inv);

#ifdef __cplusplus
}
#endif
