/* esp_console with a REPL on the console: commands with argtable3 argument tables, one with a
 * context, esp_console_run and esp_console_split_argv called directly, the help command, the
 * GPIO-matrix calls recorded (hal/gpio_hal.h reads them back), then ESP-IDF's UART REPL config:
 * stdin's lines run as commands until stdin ends. */
#include <stdio.h>
#include <string.h>
#include "argtable3/argtable3.h"
#include "driver/gpio.h"
#include "esp_console.h"
#include "esp_rom_gpio.h"
#include "hal/gpio_hal.h"
#include "hal/uart_periph.h"
#include "linenoise/linenoise.h"

static struct {
    struct arg_int *a;
    struct arg_int *b;
    struct arg_end *end;
} add_args;

static int add(int argc, char **argv) {
    if (arg_parse(argc, argv, (void **)&add_args) != 0) {
        arg_print_errors(stdout, add_args.end, argv[0]);
        return 1;
    }
    printf("sum %d\n", add_args.a->ival[0] + add_args.b->ival[0]);
    return 0;
}

static struct {
    struct arg_str *words;
    struct arg_lit *upper;
    struct arg_end *end;
} echo_args;

static int echo(int argc, char **argv) {
    if (arg_parse(argc, argv, (void **)&echo_args) != 0) {
        arg_print_errors(stdout, echo_args.end, argv[0]);
        return 1;
    }
    for (int i = 0; i < echo_args.words->count; i++) {
        const char *w = echo_args.words->sval[i];
        for (const char *c = w; *c; c++) putchar(echo_args.upper->count && *c >= 'a' && *c <= 'z' ? *c - 32 : *c);
        putchar(i + 1 < echo_args.words->count ? ' ' : '\n');
    }
    return 0;
}

static int counted(void *context, int argc, char **argv) {
    (void)argc;
    (void)argv;
    int *calls = context;
    printf("context calls %d\n", ++*calls);
    return 0;
}

static int fails(int argc, char **argv) {
    (void)argc;
    (void)argv;
    return ESP_ERR_INVALID_SIZE;
}

void app_main(void) {
    static int calls;
    esp_console_repl_t *repl = NULL;
    esp_console_repl_config_t repl_config = ESP_CONSOLE_REPL_CONFIG_DEFAULT();
    esp_console_dev_uart_config_t uart_config = ESP_CONSOLE_DEV_UART_CONFIG_DEFAULT();
    ESP_ERROR_CHECK(esp_console_new_repl_uart(&uart_config, &repl_config, &repl));

    add_args.a = arg_int1(NULL, NULL, "<a>", "first addend");
    add_args.b = arg_int1(NULL, NULL, "<b>", "second addend");
    add_args.end = arg_end(2);
    echo_args.words = arg_strn(NULL, NULL, "<word>", 1, 8, "words to print");
    echo_args.upper = arg_lit0("u", "upper", "in capitals");
    echo_args.end = arg_end(2);
    const esp_console_cmd_t commands[] = {
        {.command = "add", .help = "Add two integers", .func = add, .argtable = &add_args},
        {.command = "echo", .help = "Print the words", .func = echo, .argtable = &echo_args},
        {.command = "counted", .help = "Count the calls", .hint = "(no arguments)", .func_w_context = counted,
         .context = &calls},
        {.command = "fails", .func = fails},
    };
    for (size_t i = 0; i < sizeof commands / sizeof commands[0]; i++) ESP_ERROR_CHECK(esp_console_cmd_register(&commands[i]));
    esp_console_cmd_t bad = {.command = "two words", .func = fails};
    printf("register with a space: %s\n", esp_err_to_name(esp_console_cmd_register(&bad)));

    char line[] = "say \"hello world\" a\\ b \\\"q";
    char *argv[8];
    size_t argc = esp_console_split_argv(line, argv, 8);
    printf("split %d:", (int)argc);
    for (size_t i = 0; i < argc; i++) printf(" [%s]", argv[i]);
    printf("\n");

    int ret = -1;
    esp_err_t err = esp_console_run("add 2 40", &ret);
    printf("run add: %s ret %d\n", esp_err_to_name(err), ret);
    printf("run nonesuch: %s\n", esp_err_to_name(esp_console_run("nonesuch 1", &ret)));
    printf("run empty: %s\n", esp_err_to_name(esp_console_run("   ", &ret)));
    printf("hint of add:%s\n", esp_console_get_hint("add", &(int){0}, &(int){0}));

    esp_rom_gpio_connect_out_signal(5, UART_PERIPH_SIGNAL(1, SOC_UART_PERIPH_SIGNAL_TX), false, false);
    esp_rom_gpio_connect_in_signal(4, UART_PERIPH_SIGNAL(1, SOC_UART_PERIPH_SIGNAL_RX), false);
    printf("matrix: GPIO5 driven by signal %u, U1RXD from GPIO%d, U2RXD from GPIO%d\n",
           (unsigned)hil_gpio_out_signal(5), gpio_hal_get_in_signal_connected_io(NULL, U1RXD_IN_IDX),
           gpio_hal_get_in_signal_connected_io(NULL, U2RXD_IN_IDX));

    ESP_ERROR_CHECK(esp_console_start_repl(repl));
    printf("start again: %s\n", esp_err_to_name(esp_console_start_repl(repl)));
}
