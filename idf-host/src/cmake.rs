//! A small, strict reader of ESP-IDF component `CMakeLists.txt` files: the one call
//! `idf_component_register(SRCS … SRC_DIRS … EXCLUDE_SRCS … INCLUDE_DIRS … PRIV_INCLUDE_DIRS …
//! REQUIRES … PRIV_REQUIRES … KCONFIG … KCONFIG_PROJBUILD … LDFRAGMENTS … REQUIRED_IDF_TARGETS …
//! WHOLE_ARCHIVE)`, with quoted and unquoted arguments, `;`-separated lists, comments and the
//! variables `${COMPONENT_DIR}` / `${CMAKE_CURRENT_LIST_DIR}`. Anything else (other commands,
//! other variables, bracket arguments, embedded files) is an error naming file:line, so an app
//! is never built from a half-understood description.

use std::path::{Path, PathBuf};

/// What a component's `idf_component_register` call says, paths relative to the component.
#[derive(Debug, Default, PartialEq, Eq)]
pub struct Register {
    pub srcs: Vec<String>,
    pub src_dirs: Vec<String>,
    pub exclude_srcs: Vec<String>,
    pub include_dirs: Vec<String>,
    pub priv_include_dirs: Vec<String>,
    pub requires: Vec<String>,
    pub priv_requires: Vec<String>,
    pub kconfig: Option<String>,
    pub kconfig_projbuild: Option<String>,
    /// Line of the call, for errors about its arguments.
    pub line: usize,
}

/// A reading error: line (1-based) and message.
#[derive(Debug, PartialEq, Eq)]
pub struct CmakeError {
    pub line: usize,
    pub message: String,
}

const SUPPORTED: &str = "the host build reads only idf_component_register(SRCS … SRC_DIRS … \
EXCLUDE_SRCS … INCLUDE_DIRS … PRIV_INCLUDE_DIRS … REQUIRES … PRIV_REQUIRES … KCONFIG … \
KCONFIG_PROJBUILD …) in a component's CMakeLists.txt";

fn err(line: usize, message: impl Into<String>) -> CmakeError {
    CmakeError {
        line,
        message: message.into(),
    }
}

/// One argument: its text and line.
struct Arg {
    text: String,
    line: usize,
}

/// Reads the text of a component CMakeLists.txt in `component_dir`.
pub fn read(text: &str, component_dir: &Path) -> Result<Register, CmakeError> {
    let calls = tokenize(text)?;
    let mut found: Option<Register> = None;
    for (name, line, args) in calls {
        if !name.eq_ignore_ascii_case("idf_component_register") {
            return Err(err(
                line,
                format!("`{name}(…)` is not supported: {SUPPORTED}"),
            ));
        }
        if found.is_some() {
            return Err(err(line, "a second idf_component_register call"));
        }
        found = Some(register(args, line, component_dir)?);
    }
    found.ok_or_else(|| err(1, format!("no idf_component_register call: {SUPPORTED}")))
}

fn register(args: Vec<Arg>, line: usize, dir: &Path) -> Result<Register, CmakeError> {
    let mut r = Register {
        line,
        ..Register::default()
    };
    let mut current: Option<&'static str> = None;
    let mut targets: Vec<String> = Vec::new();
    for arg in args {
        let text = substitute(&arg, dir)?;
        const KEYWORDS: &[&str] = &[
            "SRCS",
            "SRC_DIRS",
            "EXCLUDE_SRCS",
            "INCLUDE_DIRS",
            "PRIV_INCLUDE_DIRS",
            "REQUIRES",
            "PRIV_REQUIRES",
            "KCONFIG",
            "KCONFIG_PROJBUILD",
            "LDFRAGMENTS",
            "REQUIRED_IDF_TARGETS",
        ];
        if let Some(k) = KEYWORDS.iter().find(|k| **k == text) {
            current = Some(k);
            continue;
        }
        match text.as_str() {
            "WHOLE_ARCHIVE" => {
                current = None;
                continue;
            }
            "EMBED_FILES" | "EMBED_TXTFILES" => {
                return Err(err(
                    arg.line,
                    format!("{text} is not supported by the host build (no embedded binary data)"),
                ))
            }
            _ => {}
        }
        let Some(kw) = current else {
            return Err(err(
                arg.line,
                format!("`{text}`: expected a keyword (SRCS, INCLUDE_DIRS, REQUIRES, …)"),
            ));
        };
        for item in text.split(';').filter(|s| !s.is_empty()) {
            let item = item.to_string();
            match kw {
                "SRCS" => r.srcs.push(item),
                "SRC_DIRS" => r.src_dirs.push(item),
                "EXCLUDE_SRCS" => r.exclude_srcs.push(item),
                "INCLUDE_DIRS" => r.include_dirs.push(item),
                "PRIV_INCLUDE_DIRS" => r.priv_include_dirs.push(item),
                "REQUIRES" => r.requires.push(item),
                "PRIV_REQUIRES" => r.priv_requires.push(item),
                "KCONFIG" => r.kconfig = Some(item),
                "KCONFIG_PROJBUILD" => r.kconfig_projbuild = Some(item),
                "REQUIRED_IDF_TARGETS" => targets.push(item),
                _ => {} // LDFRAGMENTS: placement of code in IRAM or flash, nothing on the host
            }
        }
    }
    if !targets.is_empty() && !targets.iter().any(|t| t == "esp32") {
        return Err(err(
            line,
            format!(
                "REQUIRED_IDF_TARGETS {} does not include esp32 (the host build stands in for an esp32)",
                targets.join(" ")
            ),
        ));
    }
    Ok(r)
}

/// Replaces the variables the reader knows; any other `${…}` or `$ENV{…}` is an error.
fn substitute(arg: &Arg, dir: &Path) -> Result<String, CmakeError> {
    let mut out = String::new();
    let mut rest = arg.text.as_str();
    while let Some(i) = rest.find('$') {
        out.push_str(&rest[..i]);
        let tail = &rest[i..];
        let name_start = if tail.starts_with("${") {
            2
        } else if tail.starts_with("$ENV{") || tail.starts_with("$CACHE{") {
            return Err(err(
                arg.line,
                format!(
                    "`{}`: environment and cache variables are not supported ({SUPPORTED})",
                    arg.text
                ),
            ));
        } else {
            out.push('$');
            rest = &tail[1..];
            continue;
        };
        let Some(end) = tail.find('}') else {
            return Err(err(arg.line, format!("`{}`: unterminated ${{", arg.text)));
        };
        let name = &tail[name_start..end];
        match name {
            "COMPONENT_DIR" | "CMAKE_CURRENT_LIST_DIR" | "CMAKE_CURRENT_SOURCE_DIR" => {
                out.push_str(&dir.to_string_lossy())
            }
            _ => {
                return Err(err(
                    arg.line,
                    format!(
                    "the CMake variable ${{{name}}} is not supported (known: ${{COMPONENT_DIR}}, \
                         ${{CMAKE_CURRENT_LIST_DIR}}); list the files in idf_component_register"
                ),
                ))
            }
        }
        rest = &tail[end + 1..];
    }
    out.push_str(rest);
    Ok(out)
}

/// The command invocations of a CMake file: (name, line, arguments).
fn tokenize(text: &str) -> Result<Vec<(String, usize, Vec<Arg>)>, CmakeError> {
    let chars: Vec<char> = text.chars().collect();
    let mut i = 0;
    let mut line = 1;
    let mut calls = Vec::new();
    let skip_space = |i: &mut usize, line: &mut usize| -> Result<(), CmakeError> {
        while *i < chars.len() {
            match chars[*i] {
                '\n' => {
                    *line += 1;
                    *i += 1;
                }
                c if c.is_whitespace() => *i += 1,
                '#' => {
                    if chars.get(*i + 1) == Some(&'[') {
                        return Err(err(*line, "bracket comments #[[…]] are not supported"));
                    }
                    while *i < chars.len() && chars[*i] != '\n' {
                        *i += 1;
                    }
                }
                _ => break,
            }
        }
        Ok(())
    };
    loop {
        skip_space(&mut i, &mut line)?;
        if i >= chars.len() {
            return Ok(calls);
        }
        let start_line = line;
        let start = i;
        while i < chars.len() && (chars[i].is_ascii_alphanumeric() || chars[i] == '_') {
            i += 1;
        }
        let name: String = chars[start..i].iter().collect();
        if name.is_empty() || !(chars[start].is_ascii_alphabetic() || chars[start] == '_') {
            return Err(err(
                start_line,
                format!("unexpected `{}`: expected a command", chars[start]),
            ));
        }
        while i < chars.len() && (chars[i] == ' ' || chars[i] == '\t') {
            i += 1;
        }
        if chars.get(i) != Some(&'(') {
            return Err(err(start_line, format!("`{name}`: expected `(`")));
        }
        i += 1;
        let mut args = Vec::new();
        loop {
            skip_space(&mut i, &mut line)?;
            match chars.get(i) {
                None => return Err(err(start_line, format!("`{name}(`: no closing `)`"))),
                Some(')') => {
                    i += 1;
                    break;
                }
                Some('(') => {
                    return Err(err(
                        line,
                        format!("`{name}`: nested parentheses are not supported"),
                    ))
                }
                Some('"') => {
                    let arg_line = line;
                    i += 1;
                    let mut s = String::new();
                    loop {
                        match chars.get(i) {
                            None => return Err(err(arg_line, "unterminated quoted argument")),
                            Some('"') => {
                                i += 1;
                                break;
                            }
                            Some('\\') => {
                                let c = chars.get(i + 1).copied().unwrap_or('\\');
                                s.push(match c {
                                    'n' => '\n',
                                    't' => '\t',
                                    c => c,
                                });
                                i += 2;
                            }
                            Some(&c) => {
                                if c == '\n' {
                                    line += 1;
                                }
                                s.push(c);
                                i += 1;
                            }
                        }
                    }
                    args.push(Arg {
                        text: s,
                        line: arg_line,
                    });
                }
                Some('[') if matches!(chars.get(i + 1), Some('[') | Some('=')) => {
                    return Err(err(line, "bracket arguments [[…]] are not supported"));
                }
                Some(_) => {
                    let s0 = i;
                    while i < chars.len()
                        && !chars[i].is_whitespace()
                        && !matches!(chars[i], '(' | ')' | '"' | '#')
                    {
                        i += 1;
                    }
                    args.push(Arg {
                        text: chars[s0..i].iter().collect(),
                        line,
                    });
                }
            }
        }
        calls.push((name, start_line, args));
    }
}

/// `path` relative to `dir` unless absolute.
pub fn resolve(dir: &Path, path: &str) -> PathBuf {
    let p = Path::new(path);
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        dir.join(p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_the_register_call() {
        let text = "# main component\nidf_component_register(SRCS \"main.c\" \"wifi.c;extra.c\"\n    SRC_DIRS drivers\n    INCLUDE_DIRS \".\" include # public\n    PRIV_REQUIRES esp_wifi nvs_flash\n    REQUIRES agent WHOLE_ARCHIVE LDFRAGMENTS linker.lf)\n";
        let r = read(text, Path::new("/app/main")).unwrap();
        assert_eq!(r.srcs, ["main.c", "wifi.c", "extra.c"]);
        assert_eq!(r.src_dirs, ["drivers"]);
        assert_eq!(r.include_dirs, [".", "include"]);
        assert_eq!(r.priv_requires, ["esp_wifi", "nvs_flash"]);
        assert_eq!(r.requires, ["agent"]);
        assert_eq!(r.line, 2);
        let r = read(
            "idf_component_register(SRCS ${COMPONENT_DIR}/a.c)",
            Path::new("/c"),
        )
        .unwrap();
        assert_eq!(r.srcs, ["/c/a.c"]);
    }

    #[test]
    fn anything_else_is_an_error_with_its_line() {
        let e = read(
            "set(srcs \"a.c\")\nidf_component_register(SRCS ${srcs})\n",
            Path::new("/c"),
        )
        .unwrap_err();
        assert_eq!(e.line, 1);
        assert!(e.message.contains("`set(…)` is not supported"), "{e:?}");
        let e = read(
            "idf_component_register(\n  SRCS ${srcs})\n",
            Path::new("/c"),
        )
        .unwrap_err();
        assert_eq!(e.line, 2);
        assert!(e.message.contains("${srcs} is not supported"), "{e:?}");
        let e = read(
            "idf_component_register(SRCS a.c EMBED_FILES x.bin)",
            Path::new("/c"),
        )
        .unwrap_err();
        assert!(e.message.contains("EMBED_FILES"), "{e:?}");
        let e = read("idf_component_register(a.c)", Path::new("/c")).unwrap_err();
        assert!(e.message.contains("expected a keyword"), "{e:?}");
        let e = read(
            "idf_component_register(SRCS a.c REQUIRED_IDF_TARGETS esp32s3)",
            Path::new("/c"),
        )
        .unwrap_err();
        assert!(e.message.contains("esp32s3"), "{e:?}");
        assert!(read(
            "idf_component_register(SRCS a.c REQUIRED_IDF_TARGETS esp32 esp32s3)",
            Path::new("/c")
        )
        .is_ok());
        let e = read("idf_component_register(SRCS \"a.c)\n", Path::new("/c")).unwrap_err();
        assert!(e.message.contains("unterminated"), "{e:?}");
    }
}
