/* esp_console (ESP-IDF 5.2's components/console/esp_console.h, with master's additions
 * func_w_context, cmd_deregister, max_cmdline_args, task_core_id, new_repl_stdio): commands with
 * argtable3 argument tables, esp_console_run, the help command and a REPL task. On the host every
 * REPL (UART, USB CDC, USB Serial/JTAG, stdio) is served by the console: stdin and stdout. */
#pragma once

#include <stddef.h>
#include <stdint.h>
#include "esp_err.h"
#include "freertos/FreeRTOS.h"
#include "freertos/task.h"

#ifdef __cplusplus
extern "C" {
#endif

#ifndef MALLOC_CAP_DEFAULT
#define MALLOC_CAP_DEFAULT (1 << 12)
#endif

/* Forward declaration; defined in linenoise/linenoise.h. */
typedef struct linenoiseCompletions linenoiseCompletions;

typedef struct {
    size_t max_cmdline_length; /* length of the command line buffer, in bytes */
    size_t max_cmdline_args;   /* most arguments parsed from a line */
    uint32_t heap_alloc_caps;  /* accepted (one heap on the host) */
    int hint_color;            /* ANSI colour code of hints */
    int hint_bold;             /* 1: hints in bold */
} esp_console_config_t;

#define ESP_CONSOLE_CONFIG_DEFAULT()                                                                \
    {                                                                                              \
        .max_cmdline_length = 256, .max_cmdline_args = 32, .heap_alloc_caps = MALLOC_CAP_DEFAULT, \
        .hint_color = 39, .hint_bold = 0                                                           \
    }

typedef struct {
    uint32_t max_history_len;      /* most lines of history */
    const char *history_save_path; /* file of the history, NULL: not saved */
    uint32_t task_stack_size;      /* REPL task stack size */
    uint32_t task_priority;        /* REPL task priority */
    BaseType_t task_core_id;       /* REPL task affinity (one core on the host) */
    const char *prompt;            /* NULL: "esp>" */
    size_t max_cmdline_length;     /* 0: the default (256) */
    size_t max_cmdline_args;       /* 0: the default (32) */
} esp_console_repl_config_t;

#define ESP_CONSOLE_REPL_CONFIG_DEFAULT()                                                          \
    {                                                                                             \
        .max_history_len = 32, .history_save_path = NULL, .task_stack_size = 4096, .task_priority = 2, \
        .task_core_id = tskNO_AFFINITY, .prompt = NULL, .max_cmdline_length = 0, .max_cmdline_args = 0, \
    }

typedef struct {
    int channel;     /* UART number */
    int baud_rate;   /* baud rate */
    int tx_gpio_num; /* TX GPIO, -1: the default */
    int rx_gpio_num; /* RX GPIO, -1: the default */
} esp_console_dev_uart_config_t;

#define ESP_CONSOLE_DEV_UART_CONFIG_DEFAULT()                                                   \
    {                                                                                          \
        .channel = CONFIG_ESP_CONSOLE_UART_NUM, .baud_rate = CONFIG_ESP_CONSOLE_UART_BAUDRATE, \
        .tx_gpio_num = -1, .rx_gpio_num = -1,                                                  \
    }

typedef struct {
} esp_console_dev_usb_cdc_config_t;
#define ESP_CONSOLE_DEV_CDC_CONFIG_DEFAULT() {}

typedef struct {
} esp_console_dev_usb_serial_jtag_config_t;
#define ESP_CONSOLE_DEV_USB_SERIAL_JTAG_CONFIG_DEFAULT() {}

esp_err_t esp_console_init(const esp_console_config_t *config);
esp_err_t esp_console_deinit(void);

typedef int (*esp_console_cmd_func_t)(int argc, char **argv);
typedef int (*esp_console_cmd_func_with_context_t)(void *context, int argc, char **argv);

typedef struct {
    const char *command; /* name: not NULL, no spaces; valid until esp_console_deinit */
    const char *help;    /* help text; NULL: not listed by help */
    const char *hint;    /* argument hint; NULL: made from argtable */
    esp_console_cmd_func_t func;
    void *argtable; /* arg_xxx pointers ending with an arg_end, or NULL */
    esp_console_cmd_func_with_context_t func_w_context;
    void *context;
} esp_console_cmd_t;

esp_err_t esp_console_cmd_register(const esp_console_cmd_t *cmd);
esp_err_t esp_console_cmd_deregister(const char *cmd_name);
esp_err_t esp_console_run(const char *cmdline, int *cmd_ret);
size_t esp_console_split_argv(char *line, char **argv, size_t argv_size);
void esp_console_get_completion(const char *buf, linenoiseCompletions *lc);
const char *esp_console_get_hint(const char *buf, int *color, int *bold);
esp_err_t esp_console_register_help_command(void);
esp_err_t esp_console_deregister_help_command(void);

typedef struct esp_console_repl_s esp_console_repl_t;
struct esp_console_repl_s {
    esp_err_t (*del)(esp_console_repl_t *repl);
};

esp_err_t esp_console_new_repl_uart(const esp_console_dev_uart_config_t *dev_config,
                                    const esp_console_repl_config_t *repl_config, esp_console_repl_t **ret_repl);
esp_err_t esp_console_new_repl_usb_cdc(const esp_console_dev_usb_cdc_config_t *dev_config,
                                       const esp_console_repl_config_t *repl_config, esp_console_repl_t **ret_repl);
esp_err_t esp_console_new_repl_usb_serial_jtag(const esp_console_dev_usb_serial_jtag_config_t *dev_config,
                                               const esp_console_repl_config_t *repl_config,
                                               esp_console_repl_t **ret_repl);
esp_err_t esp_console_new_repl_stdio(const esp_console_repl_config_t *repl_config, esp_console_repl_t **ret_repl);
esp_err_t esp_console_start_repl(esp_console_repl_t *repl);

#ifdef __cplusplus
}
#endif
