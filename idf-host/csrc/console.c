/* esp_console on the host, after ESP-IDF 5.2's components/console: commands.c (the command list in
 * registration order, a re-registered name moved to the end; hints from the argtable; the help
 * command's output), split_argv.c (spaces, double quotes, backslash escapes) and
 * esp_console_repl.c (the REPL task "console_repl": it waits for esp_console_start_repl, prints
 * ESP-IDF's banner, then reads lines with linenoise and runs them; the prompt is the given one and a
 * space, linenoiseProbe decides dumb mode). linenoise and argtable3 are ESP-IDF's copies,
 * unmodified (vendor/).
 *
 * Every REPL is the console's: stdin and stdout (esp_console_new_repl_uart of another channel says
 * so once, with a warning, and installs no driver on it). linenoise reads stdin through the wrapped
 * read(), so on the real clock a REPL waiting for a line gives the CPU up like any blocking call.
 * stdin a terminal: it is put in raw mode (no echo, no line editing by the tty, as a UART is) when
 * linenoise first reads, and restored at exit(). stdin at its end (EOF: /dev/null, as the rig gives
 * an app on the virtual clock, or a closed pty) ends the REPL task with one log line, where ESP-IDF's
 * loop would read again at once, without end (a UART has no end). */
#define _GNU_SOURCE /* asprintf, open_memstream */
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <termios.h>
#include <unistd.h>
#include "argtable3/argtable3.h"
#include "esp_console.h"
#include "esp_log.h"
#include "freertos/FreeRTOS.h"
#include "freertos/task.h"
#include "linenoise/linenoise.h"

#define CONSOLE_PROMPT_MAX_LEN 32 /* ESP-IDF's console_private.h */
#define ANSI_COLOR_DEFAULT 39

static const char *TAG = "console.repl";

/* ---- commands (commands.c) ---- */

typedef struct cmd_item {
    const char *command;
    const char *help;
    char *hint; /* " <hint>", allocated */
    esp_console_cmd_func_t func;
    esp_console_cmd_func_with_context_t func_w_context;
    void *context;
    void *argtable;
    struct cmd_item *next;
} cmd_item_t;

static cmd_item_t *commands; /* in registration order */
static esp_console_config_t config = {.heap_alloc_caps = MALLOC_CAP_DEFAULT};
static char *line_buf; /* esp_console_run's copy of the line; non-NULL once initialised */

static cmd_item_t *find_command(const char *name) {
    for (cmd_item_t *it = commands; it; it = it->next)
        if (strcmp(name, it->command) == 0) return it;
    return NULL;
}

static void unlink_command(cmd_item_t *item) {
    for (cmd_item_t **p = &commands; *p; p = &(*p)->next) {
        if (*p == item) {
            *p = item->next;
            return;
        }
    }
}

esp_err_t esp_console_init(const esp_console_config_t *cfg) {
    if (!cfg) return ESP_ERR_INVALID_ARG;
    if (line_buf) return ESP_ERR_INVALID_STATE;
    config = *cfg;
    if (config.hint_color == 0) config.hint_color = ANSI_COLOR_DEFAULT;
    if (config.heap_alloc_caps == 0) config.heap_alloc_caps = MALLOC_CAP_DEFAULT;
    line_buf = calloc(1, cfg->max_cmdline_length);
    return line_buf ? ESP_OK : ESP_ERR_NO_MEM;
}

esp_err_t esp_console_deinit(void) {
    if (!line_buf) return ESP_ERR_INVALID_STATE;
    free(line_buf);
    line_buf = NULL;
    while (commands) {
        cmd_item_t *it = commands;
        commands = it->next;
        free(it->hint);
        free(it);
    }
    return ESP_OK;
}

esp_err_t esp_console_cmd_register(const esp_console_cmd_t *cmd) {
    if (!cmd || !cmd->command || strchr(cmd->command, ' ')) return ESP_ERR_INVALID_ARG;
    if ((cmd->func == NULL) == (cmd->func_w_context == NULL)) return ESP_ERR_INVALID_ARG;
    cmd_item_t *item = find_command(cmd->command);
    if (item) {
        unlink_command(item);
        free(item->hint);
        item->hint = NULL;
    } else {
        item = calloc(1, sizeof *item);
        if (!item) return ESP_ERR_NO_MEM;
    }
    item->command = cmd->command;
    item->help = cmd->help;
    if (cmd->hint) {
        /* a space separates the command and its hint, as arg_print_syntax's output begins */
        if (asprintf(&item->hint, " %s", cmd->hint) < 0) item->hint = NULL;
    } else if (cmd->argtable) {
        size_t size = 0;
        FILE *f = open_memstream(&item->hint, &size);
        if (f) {
            arg_print_syntax(f, cmd->argtable, NULL);
            fclose(f);
        }
    }
    item->argtable = cmd->argtable;
    item->func = cmd->func;
    item->func_w_context = cmd->func_w_context;
    item->context = cmd->context;
    item->next = NULL;
    cmd_item_t **end = &commands;
    while (*end) end = &(*end)->next;
    *end = item;
    return ESP_OK;
}

esp_err_t esp_console_cmd_deregister(const char *cmd_name) {
    if (!cmd_name) return ESP_ERR_INVALID_ARG;
    cmd_item_t *item = find_command(cmd_name);
    if (!item) return ESP_ERR_NOT_FOUND;
    unlink_command(item);
    free(item->hint);
    free(item);
    return ESP_OK;
}

void esp_console_get_completion(const char *buf, linenoiseCompletions *lc) {
    size_t len = strlen(buf);
    if (len == 0) return;
    for (cmd_item_t *it = commands; it; it = it->next)
        if (strncmp(buf, it->command, len) == 0) linenoiseAddCompletion(lc, it->command);
}

const char *esp_console_get_hint(const char *buf, int *color, int *bold) {
    cmd_item_t *it = find_command(buf);
    if (!it) return NULL;
    *color = config.hint_color;
    *bold = config.hint_bold;
    return it->hint;
}

/* split_argv.c's states */
enum { SS_SPACE, SS_ARG, SS_QUOTED_ARG, SS_FLAG_ESCAPE = 8 };

size_t esp_console_split_argv(char *line, char **argv, size_t argv_size) {
    int state = SS_SPACE;
    size_t argc = 0;
    char *arg_start = line, *out = line;
    for (char *in = line; argc < argv_size - 1 && *in; ++in) {
        int c = (unsigned char)*in, emit = -1;
        switch (state) {
        case SS_SPACE:
            if (c == ' ') break;
            arg_start = out;
            if (c == '"') {
                state = SS_QUOTED_ARG;
            } else if (c == '\\') {
                state = SS_ARG | SS_FLAG_ESCAPE;
            } else {
                state = SS_ARG;
                emit = c;
            }
            break;
        case SS_QUOTED_ARG:
        case SS_ARG:
            if ((state == SS_QUOTED_ARG && c == '"') || (state == SS_ARG && c == ' ')) {
                emit = 0;
                argv[argc++] = arg_start;
                state = SS_SPACE;
            } else if (c == '\\') {
                state |= SS_FLAG_ESCAPE;
            } else {
                emit = c;
            }
            break;
        default: /* an escape: \\, \" and "\ " stand for themselves, others are dropped */
            if (c == '\\' || c == '"' || c == ' ') emit = c;
            state &= ~SS_FLAG_ESCAPE;
            break;
        }
        if (emit >= 0) *out++ = (char)emit;
    }
    *out = 0;
    if (state != SS_SPACE && argc < argv_size - 1) argv[argc++] = arg_start;
    argv[argc] = NULL;
    return argc;
}

esp_err_t esp_console_run(const char *cmdline, int *cmd_ret) {
    if (!line_buf) return ESP_ERR_INVALID_STATE;
    char **argv = calloc(config.max_cmdline_args, sizeof *argv);
    if (!argv) return ESP_ERR_NO_MEM;
    snprintf(line_buf, config.max_cmdline_length, "%s", cmdline);
    size_t argc = esp_console_split_argv(line_buf, argv, config.max_cmdline_args);
    if (argc == 0) {
        free(argv);
        return ESP_ERR_INVALID_ARG;
    }
    const cmd_item_t *cmd = find_command(argv[0]);
    if (!cmd) {
        free(argv);
        return ESP_ERR_NOT_FOUND;
    }
    *cmd_ret = cmd->func ? cmd->func((int)argc, argv) : cmd->func_w_context(cmd->context, (int)argc, argv);
    free(argv);
    return ESP_OK;
}

static struct {
    struct arg_str *help_cmd;
    struct arg_end *end;
} help_args;

static void print_arg_help(const cmd_item_t *it) {
    printf("%-s %s\n", it->command, it->hint ? it->hint : "");
    printf("  "); /* arg_print_formatted does not indent the first line */
    arg_print_formatted(stdout, 2, 78, it->help);
    if (it->argtable) arg_print_glossary(stdout, (void **)it->argtable, "  %12s  %s\n");
    printf("\n");
}

static int help_command(int argc, char **argv) {
    if (arg_parse(argc, argv, (void **)&help_args) != 0) {
        arg_print_errors(stderr, help_args.end, argv[0]);
        return 1;
    }
    if (help_args.help_cmd->count == 0) {
        for (cmd_item_t *it = commands; it; it = it->next)
            if (it->help) print_arg_help(it);
        return 0;
    }
    for (cmd_item_t *it = commands; it; it = it->next) {
        if (it->help && strcmp(help_args.help_cmd->sval[0], it->command) == 0) {
            print_arg_help(it);
            return 0;
        }
    }
    printf("help: Unrecognized option '%s'. Please use correct command as argument "
           "or type 'help' only to print help for all commands\n",
           help_args.help_cmd->sval[0]);
    return 1;
}

esp_err_t esp_console_register_help_command(void) {
    help_args.help_cmd = arg_str0(NULL, NULL, "<string>", "Name of command");
    help_args.end = arg_end(1);
    esp_console_cmd_t command = {
        .command = "help",
        .help = "Print the summary of all registered commands if no arguments "
                "are given, otherwise print summary of given command.",
        .func = &help_command,
        .argtable = &help_args,
    };
    return esp_console_cmd_register(&command);
}

esp_err_t esp_console_deregister_help_command(void) {
    arg_freetable((void **)&help_args, sizeof help_args / sizeof(void *));
    return esp_console_cmd_deregister("help");
}

/* ---- the console's input (linenoise's read function) ---- */

static bool stdin_ended; /* EOF or a read error other than EAGAIN/EINTR */
static bool termios_saved;
static struct termios saved_termios;

static void restore_terminal(void) { tcsetattr(STDIN_FILENO, TCSANOW, &saved_termios); }

/* A terminal on stdin becomes a UART's line: bytes as typed, echoed by linenoise only. */
static void raw_terminal(int fd) {
    if (termios_saved || !isatty(fd) || tcgetattr(fd, &saved_termios) != 0) return;
    termios_saved = true;
    struct termios raw = saved_termios;
    raw.c_lflag &= ~(tcflag_t)(ICANON | ECHO);
    raw.c_cc[VMIN] = 1;
    raw.c_cc[VTIME] = 0;
    if (tcsetattr(fd, TCSANOW, &raw) == 0) atexit(restore_terminal);
}

/* linenoise's read: the wrapped read(); EOF (0) and errors end the input (-1). A non-blocking
 * descriptor with nothing to read waits in poll() (on the virtual clock, which cannot wait on a
 * host descriptor, a tick at a time). */
static ssize_t console_read(int fd, void *buf, size_t n) {
    for (;;) {
        ssize_t got = read(fd, buf, n);
        if (got > 0) return got;
        if (got < 0 && errno == EINTR) continue;
        if (got < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
            struct pollfd readable = {.fd = fd, .events = POLLIN};
            if (poll(&readable, 1, -1) <= 0) vTaskDelay(1);
            continue;
        }
        stdin_ended = true;
        return -1;
    }
}

/* Replaces linenoise's weak default (blocking reads through read()), as ESP-IDF's own REPL back
 * ends do. */
void linenoiseSetReadCharacteristics(void) {
    int fd = fileno(stdin);
    int flags = fcntl(fd, F_GETFL);
    if (flags >= 0) fcntl(fd, F_SETFL, flags & ~O_NONBLOCK);
    raw_terminal(fd);
    linenoiseSetReadFunction(console_read);
}

/* ---- the REPL (esp_console_repl.c) ---- */

typedef struct {
    esp_console_repl_t repl_core; /* first: the handle apps hold */
    char prompt[CONSOLE_PROMPT_MAX_LEN];
    const char *history_save_path;
    size_t max_cmdline_length;
    TaskHandle_t task;
    enum { REPL_INIT, REPL_START, REPL_DEINIT } state;
} repl_t;

static void repl_task(void *arg) {
    repl_t *r = arg;
    ulTaskNotifyTake(pdTRUE, portMAX_DELAY); /* esp_console_start_repl */
    printf("\r\n"
           "Type 'help' to get the list of commands.\r\n"
           "Use UP/DOWN arrows to navigate through command history.\r\n"
           "Press TAB when typing command name to auto-complete.\r\n");
    if (linenoiseIsDumbMode()) {
        printf("\r\n"
               "Your terminal application does not support escape sequences.\n\n"
               "Line editing and history features are disabled.\n\n"
               "On Windows, try using Putty instead.\r\n");
    }
    linenoiseSetMaxLineLen(r->max_cmdline_length);
    while (r->state == REPL_START) {
        char *line = linenoise(r->prompt);
        if (line && *line) {
            linenoiseHistoryAdd(line);
            if (r->history_save_path) linenoiseHistorySave(r->history_save_path);
            int ret;
            esp_err_t err = esp_console_run(line, &ret);
            if (err == ESP_ERR_NOT_FOUND) {
                printf("Unrecognized command\n");
            } else if (err == ESP_ERR_INVALID_ARG) {
                /* an empty command */
            } else if (err == ESP_OK && ret != ESP_OK) {
                printf("Command returned non-zero error code: 0x%x (%s)\n", ret, esp_err_to_name(ret));
            } else if (err != ESP_OK) {
                printf("Internal error: %s\n", esp_err_to_name(err));
            }
        }
        linenoiseFree(line);
        if (stdin_ended) {
            fflush(stdout);
            ESP_LOGI(TAG, "stdin ended (EOF): the REPL task ends");
            break;
        }
    }
    r->task = NULL;
    vTaskDelete(NULL);
}

static esp_err_t repl_delete(esp_console_repl_t *repl) {
    repl_t *r = (repl_t *)repl;
    if (r->state == REPL_DEINIT) {
        ESP_LOGE(TAG, "already de-initialized");
        return ESP_ERR_INVALID_STATE;
    }
    r->state = REPL_DEINIT;
    esp_console_deinit();
    if (r->task) vTaskDelete(r->task);
    free(r);
    return ESP_OK;
}

/* esp_console_common_init, _setup_history, _setup_prompt and the task, for every kind of REPL. */
static esp_err_t new_repl(const esp_console_repl_config_t *cfg, esp_console_repl_t **ret_repl) {
    repl_t *r = calloc(1, sizeof *r);
    if (!r) return ESP_ERR_NO_MEM;
    fflush(stdout);
    esp_console_config_t console_config = ESP_CONSOLE_CONFIG_DEFAULT();
    if (cfg->max_cmdline_length) console_config.max_cmdline_length = cfg->max_cmdline_length;
    if (cfg->max_cmdline_args) console_config.max_cmdline_args = cfg->max_cmdline_args;
    r->max_cmdline_length = console_config.max_cmdline_length;
    console_config.hint_color = -1; /* CONFIG_LOG_COLORS is off on the host */
    esp_err_t err = esp_console_init(&console_config);
    if (err == ESP_OK) err = esp_console_register_help_command();
    if (err != ESP_OK) goto fail;
    linenoiseSetMultiLine(1);
    linenoiseSetCompletionCallback(&esp_console_get_completion);
    linenoiseSetHintsCallback((linenoiseHintsCallback *)&esp_console_get_hint);

    r->history_save_path = cfg->history_save_path;
    if (cfg->history_save_path) linenoiseHistoryLoad(cfg->history_save_path);
    if (linenoiseHistorySetMaxLen((int)cfg->max_history_len) != 1) {
        ESP_LOGE(TAG, "set max history length to %u failed", (unsigned)cfg->max_history_len);
        err = ESP_FAIL;
        goto fail;
    }

    /* the prompt and a space; a terminal that does not answer the probe makes linenoise dumb
     * (colours, which ESP-IDF drops then, are off on the host anyway) */
    snprintf(r->prompt, CONSOLE_PROMPT_MAX_LEN - 1, "%s ", cfg->prompt ? cfg->prompt : "esp>");
    if (linenoiseProbe() != 0) linenoiseSetDumbMode(1);

    r->state = REPL_INIT;
    r->repl_core.del = repl_delete;
    if (xTaskCreatePinnedToCore(repl_task, "console_repl", cfg->task_stack_size, r, cfg->task_priority, &r->task,
                                0) != pdPASS) {
        err = ESP_FAIL;
        goto fail;
    }
    *ret_repl = &r->repl_core;
    return ESP_OK;
fail:
    esp_console_deinit();
    free(r);
    *ret_repl = NULL;
    return err;
}

esp_err_t esp_console_new_repl_uart(const esp_console_dev_uart_config_t *dev_config,
                                    const esp_console_repl_config_t *repl_config, esp_console_repl_t **ret_repl) {
    if (!dev_config || !repl_config || !ret_repl) return ESP_ERR_INVALID_ARG;
    if (dev_config->channel != CONFIG_ESP_CONSOLE_UART_NUM)
        ESP_LOGW(TAG, "REPL asked on UART%d: the host's console (stdin/stdout) serves it", dev_config->channel);
    return new_repl(repl_config, ret_repl);
}

esp_err_t esp_console_new_repl_usb_cdc(const esp_console_dev_usb_cdc_config_t *dev_config,
                                       const esp_console_repl_config_t *repl_config, esp_console_repl_t **ret_repl) {
    if (!dev_config || !repl_config || !ret_repl) return ESP_ERR_INVALID_ARG;
    return new_repl(repl_config, ret_repl);
}

esp_err_t esp_console_new_repl_usb_serial_jtag(const esp_console_dev_usb_serial_jtag_config_t *dev_config,
                                               const esp_console_repl_config_t *repl_config,
                                               esp_console_repl_t **ret_repl) {
    if (!dev_config || !repl_config || !ret_repl) return ESP_ERR_INVALID_ARG;
    return new_repl(repl_config, ret_repl);
}

esp_err_t esp_console_new_repl_stdio(const esp_console_repl_config_t *repl_config, esp_console_repl_t **ret_repl) {
    if (!repl_config || !ret_repl) return ESP_ERR_INVALID_ARG;
    return new_repl(repl_config, ret_repl);
}

esp_err_t esp_console_start_repl(esp_console_repl_t *repl) {
    repl_t *r = (repl_t *)repl;
    if (!r || r->state != REPL_INIT) return ESP_ERR_INVALID_STATE;
    r->state = REPL_START;
    xTaskNotifyGive(r->task);
    return ESP_OK;
}
