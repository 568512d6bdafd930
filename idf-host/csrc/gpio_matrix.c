/* The GPIO matrix's routing calls (esp_rom_gpio.h, hal/gpio_hal.h) and the UARTs' signal table
 * (hal/uart_periph.h, ESP-IDF's esp32/uart_periph.c) on the host: each connection is recorded —
 * which signal drives a GPIO, which GPIO feeds an input signal (read back by
 * gpio_hal_get_in_signal_connected_io) — and routes nothing: a UART's bytes stay on its own device
 * (HIL_UART_<n>, the console, the rig's wire), so an app that crosses two UARTs through the matrix
 * (ESP-IDF's uart_repl example) does not hear one with the other. The pad calls (pull-ups, drive
 * strength, hold) are accepted and do nothing. */
#include <stdint.h>
#include "hal/gpio_hal.h"
#include "hal/uart_periph.h"
#include "hil_kernel.h"

#define GPIO_COUNT 40       /* SOC_GPIO_PIN_COUNT of the ESP32 */
#define IN_SIGNAL_COUNT 256 /* the input signals of the ESP32's matrix */

/* ESP-IDF's esp32/uart_periph.c: IO_MUX pins (U0: 1/3/22/19, U1: 10/9/11/6, U2: 17/16/7/8),
 * functions and signals; UART1 and 2 have no DTR/DSR signal (UINT8_MAX), UART2 none at all. */
#define PIN(gpio, func, in, sig) {.default_gpio = (gpio), .iomux_func = (func), .input = (in), .signal = (sig)}
const uart_signal_conn_t uart_periph_signal[SOC_UART_NUM] = {
    {.pins = {PIN(1, 0, 0, U0TXD_OUT_IDX), PIN(3, 0, 1, U0RXD_IN_IDX), PIN(22, 5, 0, U0RTS_OUT_IDX),
              PIN(19, 5, 1, U0CTS_IN_IDX), PIN(-1, 0, 0, U0DTR_OUT_IDX), PIN(-1, 0, 1, U0DSR_IN_IDX)},
     .irq = 34},
    {.pins = {PIN(10, 4, 0, U1TXD_OUT_IDX), PIN(9, 4, 1, U1RXD_IN_IDX), PIN(11, 4, 0, U1RTS_OUT_IDX),
              PIN(6, 4, 1, U1CTS_IN_IDX), PIN(-1, 0, 0, UINT8_MAX), PIN(-1, 0, 1, UINT8_MAX)},
     .irq = 35},
    {.pins = {PIN(17, 4, 0, U2TXD_OUT_IDX), PIN(16, 4, 1, U2RXD_IN_IDX), PIN(7, 4, 0, U2RTS_OUT_IDX),
              PIN(8, 4, 1, U2CTS_IN_IDX), PIN(-1, 0, 0, UINT8_MAX), PIN(-1, 0, 1, UINT8_MAX)},
     .irq = 36},
};

static int in_signal_io[IN_SIGNAL_COUNT]; /* GPIO + 1 feeding each input signal, 0: not routed */
static uint32_t out_signal[GPIO_COUNT];   /* signal + 1 driving each GPIO, 0: its own level */

void esp_rom_gpio_connect_in_signal(uint32_t gpio_num, uint32_t signal_idx, bool inv) {
    (void)inv;
    if (signal_idx >= IN_SIGNAL_COUNT) return;
    hil_lock();
    in_signal_io[signal_idx] = (int)gpio_num + 1;
    hil_unlock();
}

void esp_rom_gpio_connect_out_signal(uint32_t gpio_num, uint32_t signal_idx, bool out_inv, bool oen_inv) {
    (void)out_inv;
    (void)oen_inv;
    if (gpio_num >= GPIO_COUNT) return;
    hil_lock();
    out_signal[gpio_num] = signal_idx == SIG_GPIO_OUT_IDX ? 0 : signal_idx + 1;
    hil_unlock();
}

int hil_gpio_in_signal_io(uint32_t in_sig_idx) {
    if (in_sig_idx >= IN_SIGNAL_COUNT) return -1;
    hil_lock();
    int io = in_signal_io[in_sig_idx] - 1;
    hil_unlock();
    return io;
}

uint32_t hil_gpio_out_signal(uint32_t gpio_num) {
    if (gpio_num >= GPIO_COUNT) return SIG_GPIO_OUT_IDX;
    hil_lock();
    uint32_t signal = out_signal[gpio_num];
    hil_unlock();
    return signal ? signal - 1 : SIG_GPIO_OUT_IDX;
}

void esp_rom_gpio_pad_select_gpio(uint32_t iopad_num) { (void)iopad_num; }
void esp_rom_gpio_pad_pullup_only(uint32_t iopad_num) { (void)iopad_num; }
void esp_rom_gpio_pad_unhold(uint32_t gpio_num) { (void)gpio_num; }
void esp_rom_gpio_pad_set_drv(uint32_t iopad_num, uint32_t drv) {
    (void)iopad_num;
    (void)drv;
}
