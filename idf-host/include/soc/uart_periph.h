/* ESP-IDF 5.x's place of the UARTs' signals (master: hal/uart_periph.h). */
#pragma once
#include "hal/uart_periph.h"
