"""Generates sdkconfig.h for the host build of an ESP-IDF app, like idf.py's confgen: the
Kconfig tree (the runtime's options, the app's Kconfig.projbuild files, its components' Kconfig
files) read by kconfiglib, its defaults, then each --defaults file (sdkconfig.defaults), then
--config (sdkconfig), then each --set NAME=VALUE. Assignments to symbols no Kconfig file defines
pass through to the header as they are (y -> 1, n -> left out), as the host build always did.

Exit status: 0 written; 1 a Kconfig or value error (message on stderr); 3 kconfiglib missing.
"""
import argparse
import os
import re
import sys

try:
    import kconfiglib
except ImportError:
    sys.stderr.write("kconfiglib is not installed for %s: run scripts/setup (pip install kconfiglib)\n"
                     % sys.executable)
    sys.exit(3)

ASSIGN = re.compile(r"^(CONFIG_[A-Za-z0-9_]+)=(.*)$")
UNSET = re.compile(r"^# (CONFIG_[A-Za-z0-9_]+) is not set$")


def quote(path):
    return '"' + path.replace("\\", "\\\\").replace('"', '\\"') + '"'


def assignments(path):
    """(line number, name, raw value or None for 'is not set') of a config file."""
    out = []
    with open(path, encoding="utf-8") as f:
        for n, line in enumerate(f, 1):
            line = line.strip()
            m = ASSIGN.match(line)
            if m:
                out.append((n, m.group(1), m.group(2)))
                continue
            m = UNSET.match(line)
            if m:
                out.append((n, m.group(1), None))
    return out


def unquote(value):
    if len(value) >= 2 and value[0] == '"' and value[-1] == '"':
        return re.sub(r'\\(.)', r'\1', value[1:-1])
    return value


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--app", required=True)
    p.add_argument("--kconfig", action="append", default=[], help="runtime Kconfig, first")
    p.add_argument("--projbuild", action="append", default=[])
    p.add_argument("--component", action="append", default=[])
    p.add_argument("--late", action="append", default=[], help="sourced after the app's")
    p.add_argument("--defaults", action="append", default=[])
    p.add_argument("--config")
    p.add_argument("--set", action="append", default=[])
    p.add_argument("--top", required=True)
    p.add_argument("--header", required=True)
    p.add_argument("--sdkconfig", required=True)
    p.add_argument("--cmake", help="sdkconfig.cmake: set(CONFIG_X value) for CMake, as ESP-IDF's")
    a = p.parse_args()
    app = os.path.abspath(a.app) + os.sep

    def rel(text):
        return text.replace(app, "")

    lines = ['mainmenu "ESP-IDF host build configuration"']
    lines += ["source " + quote(k) for k in a.kconfig]
    lines += ["source " + quote(k) for k in a.projbuild]
    lines += ["source " + quote(k) for k in a.late]
    if a.component:
        lines.append('menu "Component config"')
        lines += ["source " + quote(k) for k in a.component]
        lines.append("endmenu")
    with open(a.top, "w", encoding="utf-8") as f:
        f.write("\n".join(lines) + "\n")

    os.environ.setdefault("srctree", os.path.dirname(a.top))
    try:
        kconf = kconfiglib.Kconfig(a.top, warn_to_stderr=False)
    except kconfiglib.KconfigError as e:
        sys.stderr.write(rel(str(e)).strip() + "\n")
        return 1
    except OSError as e:
        sys.stderr.write(rel(str(e)) + "\n")
        return 1

    passthrough = {}  # name -> raw value (None: not set), symbols no Kconfig defines
    errors = []
    files = list(a.defaults) + ([a.config] if a.config else [])
    for path in files:
        kconf.load_config(path, replace=False)
        for _, name, value in assignments(path):
            if name[len("CONFIG_"):] not in kconf.syms or not kconf.syms[name[7:]].nodes:
                passthrough[name] = value
    for item in a.set:
        if "=" not in item:
            errors.append("--set-config %s: expected CONFIG_NAME=VALUE" % item)
            continue
        name, value = item.split("=", 1)
        if not name.startswith("CONFIG_"):
            name = "CONFIG_" + name
        sym = kconf.syms.get(name[7:])
        if sym is None or not sym.nodes:
            passthrough[name] = value
            continue
        want = unquote(value) if sym.orig_type == kconfiglib.STRING else value
        if sym.orig_type in (kconfiglib.BOOL, kconfiglib.TRISTATE) and want not in ("y", "n"):
            errors.append("--set-config %s=%s: %s is a bool (y or n)" % (name, value, name))
            continue
        if not sym.set_value(want) or sym.str_value != want:
            where = ", ".join("%s:%d" % (rel(n.filename), n.linenr) for n in sym.nodes)
            why = ""
            if not sym.visibility:
                why = " (it has no prompt, or its dependencies are not met: %s)" % \
                    kconfiglib.expr_str(sym.direct_dep)
            elif sym.ranges:
                why = " (out of its range, or not a valid %s)" % kconfiglib.TYPE_TO_STR[sym.orig_type]
            errors.append("--set-config %s=%s not applied: %s (defined at %s) is %s%s"
                          % (name, value, name, where, sym.str_value or '""', why))
    for w in kconf.warnings:
        sys.stderr.write("warning: " + rel(w) + "\n")
    if errors:
        sys.stderr.write("\n".join(errors) + "\n")
        return 1

    kconf.write_config(a.sdkconfig, header="# sdkconfig of the host build (idf-host)\n")
    kconf.write_autoconf(a.header, header="/* sdkconfig.h generated by idf-host from the app's "
                         "Kconfig, sdkconfig.defaults and sdkconfig: do not edit. */\n#pragma once\n")
    if passthrough:
        with open(a.header, "a", encoding="utf-8") as f:
            f.write("/* values for options no Kconfig file defines, as given */\n")
            for name, value in passthrough.items():
                if value is None or value == "n":
                    continue
                f.write("#define %s %s\n" % (name, "1" if value == "y" else value))
    if a.cmake:
        write_cmake(a.cmake, kconf, passthrough)
    return 0


def cmake_quote(value):
    return '"' + value.replace("\\", "\\\\").replace('"', '\\"').replace("$", "\\$") + '"'


def write_cmake(path, kconf, passthrough):
    """sdkconfig.cmake as ESP-IDF's kconfgen writes it: every option with a value, bools as
    "y" or "", then the pass-through values."""
    lines = ["# sdkconfig.cmake generated by idf-host: do not edit."]
    for sym in kconf.unique_defined_syms:
        if not sym.config_string:
            continue
        value = sym.str_value
        if sym.orig_type in (kconfiglib.BOOL, kconfiglib.TRISTATE) and value == "n":
            value = ""
        lines.append("set(CONFIG_%s %s)" % (sym.name, cmake_quote(value)))
    for name, value in passthrough.items():
        if value is not None and value != "n":
            lines.append("set(%s %s)" % (name, cmake_quote(unquote(value))))
    with open(path, "w", encoding="utf-8") as f:
        f.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    sys.exit(main())
