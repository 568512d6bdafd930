# Espressif-style tests of a console REPL (esp_console, linenoise in dumb mode: the service's
# pty does not answer linenoise's probe): typed lines run as commands.
from pytest_embedded import Dut


def test_repl_runs_commands(dut: Dut) -> None:
    dut.expect_exact('repl: commands registered')
    dut.expect_exact('Your terminal application does not support escape sequences.')
    dut.expect_exact('esp32> ')
    dut.write('sum 1 2 39')
    dut.expect_exact('sum 42')
    dut.expect_exact('esp32> ')
    dut.write('led 1')
    dut.expect_exact('GPIO2 level 1')
    dut.write('sum x')
    dut.expect_exact('sum: invalid argument "x" to option <n>')
    dut.expect_exact('Command returned non-zero error code: 0x1')
    dut.write('bogus')
    dut.expect_exact('Unrecognized command')


def test_repl_help_lists_the_commands(dut: Dut) -> None:
    dut.expect_exact('esp32> ')
    dut.write('help sum')
    dut.expect(r'sum\s+<n> \[<n>\]\.\.\.\s+Add numbers\s+<n>\s+numbers to add')
    dut.write('help')
    dut.expect(r'help\s+\[<string>\]')
    dut.expect(r'sum\s+<n>')
    dut.expect(r'led\s+<0\|1>\s+Set GPIO2')
