# The service seen from outside: pytest runs of their own (pytester, in a subprocess each) for
# what a test cannot check about itself: a build error is a pytest error with the compiler's
# message, no app process outlives a failing test, --target picks the esp32 case of an
# Espressif-style parametrized file, and the service refuses services it replaces; and, read directly, how CI configurations and
# sdkconfig files are read.
import os
import re
from pathlib import Path

import pytest

APPS = Path(__file__).parent / 'apps'


def run_inner(pytester, test_source: str, *args: str):
    pytester.makepyfile(test_inner=test_source)
    return pytester.runpytest_subprocess('-p', 'no:cacheprovider', *args, timeout=120)


def test_a_build_error_is_a_pytest_error_with_the_compilers_message(pytester) -> None:
    result = run_inner(
        pytester,
        'def test_greeting(dut):\n    dut.expect_exact("never built")\n',
        '--embedded-services',
        'hil',
        '--app-path',
        str(APPS / 'broken'),
    )
    result.assert_outcomes(errors=1)
    output = result.stdout.str()
    assert 'HilBuildError' in output
    assert re.search(r"broken\.c:5:\d+: error: .undeclared_counter. undeclared", output), output


def test_no_app_process_outlives_a_failing_test(pytester, tmp_path) -> None:
    pid_file = tmp_path / 'pid'
    result = run_inner(
        pytester,
        'def test_fails(dut):\n'
        '    dut.expect_exact("Hello world!")\n'
        f'    open({str(pid_file)!r}, "w").write(str(dut.serial.pid))\n'
        '    assert False, "failing on purpose"\n',
        '--embedded-services',
        'hil',
        '--app-path',
        str(APPS / 'hello'),
    )
    result.assert_outcomes(failed=1)
    result.stdout.fnmatch_lines(['*failing on purpose*'])
    pid = int(pid_file.read_text())
    assert not Path(f'/proc/{pid}').exists(), f'the app (pid {pid}) is still there after its test failed'


def test_target_selects_the_esp32_case_of_an_idf_parametrized_file(pytester, monkeypatch) -> None:
    # Without an ESP-IDF checkout (IDF_PATH) 'supported_targets' is the host's esp32 alone.
    monkeypatch.delenv('IDF_PATH', raising=False)
    result = run_inner(
        pytester,
        'import pytest\n'
        'from pytest_embedded_idf.utils import idf_parametrize\n'
        '@pytest.mark.generic\n'
        "@idf_parametrize('target', ['supported_targets', 'esp32s3', 'linux'], indirect=['target'])\n"
        'def test_hello(dut):\n'
        "    assert dut.app.target == 'esp32'\n"
        "    dut.expect_exact('Hello world!')\n",
        '--embedded-services',
        'idf,hil',
        '--target',
        'esp32',
        '--app-path',
        str(APPS / 'hello'),
    )
    result.assert_outcomes(passed=1, deselected=2)


def test_services_the_hil_service_replaces_are_refused(pytester) -> None:
    result = run_inner(
        pytester,
        'def test_hello(dut):\n    pass\n',
        '--embedded-services',
        'serial,hil',
        '--app-path',
        str(APPS / 'hello'),
    )
    assert result.ret == pytest.ExitCode.USAGE_ERROR
    result.stderr.fnmatch_lines(['*the hil service runs the app itself: it cannot be combined with serial*'])


def test_a_missing_hil_runner_is_named(pytester) -> None:
    result = run_inner(
        pytester,
        'def test_hello(dut):\n    pass\n',
        '--embedded-services',
        'hil',
        '--hil-runner',
        os.path.join(str(pytester.path), 'no-such-runner'),
        '--app-path',
        str(APPS / 'hello'),
    )
    result.assert_outcomes(errors=1)
    result.stdout.fnmatch_lines(['*--hil-runner *no-such-runner: not an executable file*'])


def test_ci_configurations_and_sdkconfig_files_read_as_esp_idf_writes_them(tmp_path) -> None:
    from pytest_embedded_hil.app import HilBuildError, ci_settings, read_sdkconfig

    (tmp_path / 'sdkconfig.ci').write_text('# default\nCONFIG_A=y\n')
    (tmp_path / 'sdkconfig.ci.off').write_text('# CONFIG_A is not set\nCONFIG_N=0x10\n')
    assert ci_settings(str(tmp_path), 'default') == ['CONFIG_A=y']
    assert ci_settings(str(tmp_path), 'off') == ['CONFIG_A=n', 'CONFIG_N=0x10']
    with pytest.raises(HilBuildError, match=r"CI configuration 'rtc'.*sdkconfig\.ci\.rtc"):
        ci_settings(str(tmp_path), 'rtc')
    assert ci_settings(str(tmp_path / 'none'), 'default') == []
    (tmp_path / 'sdkconfig').write_text(
        'CONFIG_A=y\n# CONFIG_B is not set\nCONFIG_N=0x10\nCONFIG_M=-3\nCONFIG_S="a \\"q\\" \\\\ b"\nCONFIG_T=text\n'
    )
    assert read_sdkconfig(str(tmp_path / 'sdkconfig')) == {
        'A': True,
        'B': False,
        'N': 16,
        'M': -3,
        'S': 'a "q" \\ b',
        'T': 'text',
    }
    assert read_sdkconfig(str(tmp_path / 'missing')) == {}
