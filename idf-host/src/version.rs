//! Which ESP-IDF version an app is built against (`CONFIG_HIL_IDF_VERSION`): the families the
//! host layer follows (5.0 … 5.5, 6.0, 6.1), and how a build picks one — a `--set-config` value,
//! else the app's `sdkconfig` or `sdkconfig.defaults`, else the `idf:` constraint of the main
//! component's `idf_component.yml` (the family nearest the default that satisfies it), else the
//! exact `platform = espressif32@X.Y.Z` of `platformio.ini` (platform-espressif32's
//! `framework-espidf` of that release), else the default 5.2. The headers select the API
//! differences by it (`ESP_IDF_VERSION_MAJOR`/`MINOR`/`PATCH` from `sdkconfig.h`), CMake gets
//! `IDF_VER` and `IDF_VERSION_*`, and the manifests' `idf:` and `idf_version` rules are checked
//! against it.

use std::fmt;
use std::path::Path;

use yaml_rust2::Yaml;

use crate::app::Tree;
use crate::{BuildOptions, IdfError};

/// The Kconfig option naming the version (a string: `"6.1"`, or with a patch `"5.2.1"`).
pub const OPTION: &str = "CONFIG_HIL_IDF_VERSION";

/// The major.minor families whose API differences the host layer follows, oldest first.
pub const FAMILIES: &[(u64, u64)] = &[
    (5, 0),
    (5, 1),
    (5, 2),
    (5, 3),
    (5, 4),
    (5, 5),
    (6, 0),
    (6, 1),
];

/// The family used when the app declares none (the host layer's behaviour before versions).
const DEFAULT: (u64, u64) = (5, 2);

/// A platform-espressif32 release's major.minor and the ESP-IDF major.minor.patch it ships.
type PlatformRelease = ((u64, u64), (u64, u64, u64));

/// platform-espressif32 releases (their `platform.json`'s `framework-espidf`, read at each tag of
/// github.com/platformio/platform-espressif32).
const PLATFORMIO: &[PlatformRelease] = &[
    ((6, 0), (5, 0, 0)),
    ((6, 1), (5, 0, 1)),
    ((6, 2), (5, 0, 1)),
    ((6, 3), (5, 0, 2)),
    ((6, 4), (5, 1, 1)),
    ((6, 5), (5, 1, 2)),
    ((6, 6), (5, 2, 1)),
    ((6, 7), (5, 2, 1)),
    ((6, 8), (5, 3, 0)),
    ((6, 9), (5, 3, 1)),
    ((6, 10), (5, 4, 0)),
    ((6, 11), (5, 4, 1)),
    ((6, 12), (5, 5, 0)),
    ((6, 13), (5, 5, 3)),
];

/// An ESP-IDF version: a family and, when given, its patch release.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct IdfVersion {
    pub major: u64,
    pub minor: u64,
    pub patch: Option<u64>,
}

impl IdfVersion {
    /// The default, 5.2.
    pub const fn default_version() -> IdfVersion {
        IdfVersion {
            major: DEFAULT.0,
            minor: DEFAULT.1,
            patch: None,
        }
    }

    /// Parses `"6.1"` or `"5.2.1"` (quotes allowed) of a family the host layer follows.
    pub fn parse(text: &str) -> Result<IdfVersion, String> {
        let text = text.trim().trim_matches('"');
        let numbers: Vec<Option<u64>> = text.split('.').map(|n| n.parse().ok()).collect();
        let version = match numbers.as_slice() {
            [Some(major), Some(minor)] => IdfVersion {
                major: *major,
                minor: *minor,
                patch: None,
            },
            [Some(major), Some(minor), Some(patch)] => IdfVersion {
                major: *major,
                minor: *minor,
                patch: Some(*patch),
            },
            _ => {
                return Err(format!(
                    "`{text}` is not a version (MAJOR.MINOR or MAJOR.MINOR.PATCH)"
                ))
            }
        };
        if !FAMILIES.contains(&(version.major, version.minor)) {
            return Err(format!(
                "ESP-IDF {text} is not a version the host layer follows ({})",
                families()
            ));
        }
        Ok(version)
    }

    /// As semver, for `idf:` constraints (a missing patch is 0).
    pub fn semver(&self) -> semver::Version {
        semver::Version::new(self.major, self.minor, self.patch.unwrap_or(0))
    }

    /// ESP-IDF's `IDF_VER` of the host build: `v5.2-hil`, `v5.2.1-hil`.
    pub fn idf_ver(&self) -> String {
        format!("v{self}-hil")
    }
}

impl fmt::Display for IdfVersion {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}.{}", self.major, self.minor)?;
        if let Some(patch) = self.patch {
            write!(f, ".{patch}")?;
        }
        Ok(())
    }
}

fn families() -> String {
    FAMILIES
        .iter()
        .map(|(a, b)| format!("{a}.{b}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The version the app is built against (see the module's doc for the order).
pub fn resolve(
    app_dir: &Path,
    tree: &Tree,
    options: &BuildOptions,
) -> Result<IdfVersion, IdfError> {
    let config_error = |message: String| IdfError::Config {
        app: app_dir.to_path_buf(),
        message,
    };
    if let Some((_, value)) = options.config.iter().rev().find(|(k, _)| k == OPTION) {
        return IdfVersion::parse(value)
            .map_err(|e| config_error(format!("--set-config {OPTION}={value}: {e}")));
    }
    let config_files = tree
        .sdkconfig
        .iter()
        .chain(tree.sdkconfig_defaults.iter().rev());
    for path in config_files {
        let text = std::fs::read_to_string(path).map_err(crate::io_error(path))?;
        let assigned = text
            .lines()
            .enumerate()
            .filter_map(|(n, line)| {
                let (k, v) = line.trim().split_once('=')?;
                (k == OPTION).then_some((n + 1, v.to_string()))
            })
            .last();
        if let Some((line, value)) = assigned {
            let shown = path.strip_prefix(app_dir).unwrap_or(path);
            return IdfVersion::parse(&value)
                .map_err(|e| config_error(format!("{}:{line}: {e}", shown.display())));
        }
    }
    for main in ["main", "src"] {
        let path = app_dir.join(main).join(crate::manifest::MANIFEST);
        if path.is_file() {
            let text = std::fs::read_to_string(&path).map_err(crate::io_error(&path))?;
            let manifest_error = |message: String| IdfError::Manifest {
                path: Path::new(main).join(crate::manifest::MANIFEST),
                message,
            };
            if let Some(spec) = idf_constraint(&text).map_err(manifest_error)? {
                return from_constraint(&spec).map_err(manifest_error);
            }
            break;
        }
    }
    if let Some((_, bytes)) = tree.files.iter().find(|(rel, _)| rel == "platformio.ini") {
        if let Some(version) =
            from_platformio(&String::from_utf8_lossy(bytes)).map_err(|message| {
                IdfError::Manifest {
                    path: "platformio.ini".into(),
                    message,
                }
            })?
        {
            return Ok(version);
        }
    }
    Ok(IdfVersion::default_version())
}

/// The `idf:` version constraint of a manifest's `dependencies:`, if any.
pub fn idf_constraint(text: &str) -> Result<Option<String>, String> {
    let Some(doc) = crate::manifest::load(text)? else {
        return Ok(None);
    };
    let spec = &doc["dependencies"]["idf"];
    Ok(match spec {
        Yaml::Hash(_) => Some(spec["version"].as_str().unwrap_or("*").to_string()),
        Yaml::String(s) => Some(s.clone()),
        _ => None,
    })
}

/// Whether `version` satisfies a constraint (`>=4.1`, `^5`, `~5.1`, `>=5.0,<6`, `*`).
pub fn satisfies(version: &IdfVersion, spec: &str) -> Result<bool, String> {
    let spec = spec.trim().replace("==", "=");
    let req = semver::VersionReq::parse(&spec)
        .map_err(|e| format!("`{spec}` is not a version constraint ({e})"))?;
    Ok(req.matches(&version.semver()))
}

/// The family nearest the default (the newer of two equally near) satisfying `idf: <spec>`.
fn from_constraint(spec: &str) -> Result<IdfVersion, String> {
    let default_at = FAMILIES.iter().position(|f| *f == DEFAULT).unwrap_or(0) as i64;
    let mut candidates: Vec<(i64, i64, IdfVersion)> = Vec::new();
    for (i, (major, minor)) in FAMILIES.iter().enumerate() {
        let version = IdfVersion {
            major: *major,
            minor: *minor,
            patch: None,
        };
        if satisfies(&version, spec)? {
            let distance = (i as i64 - default_at).abs();
            candidates.push((distance, -(i as i64), version));
        }
    }
    candidates.sort_by_key(|(distance, newer_first, _)| (*distance, *newer_first));
    candidates.first().map(|(_, _, v)| *v).ok_or_else(|| {
        format!(
            "`idf: {spec}`: no ESP-IDF version the host layer follows satisfies it ({})",
            families()
        )
    })
}

/// ESP-IDF of `platform = espressif32@X.Y.Z` (also `@ X.Y.Z`, `#vX.Y.Z` of the platform's git
/// repository); `None` without an exact version (plain `espressif32`, a range).
fn from_platformio(text: &str) -> Result<Option<IdfVersion>, String> {
    let Some(value) = text.lines().find_map(|line| {
        let (k, v) = line.split_once('=')?;
        (k.trim() == "platform").then(|| v.trim().to_string())
    }) else {
        return Ok(None);
    };
    let version = match value.split_once('@').or_else(|| value.split_once("#v")) {
        Some((_, v)) => v.trim().to_string(),
        None => return Ok(None),
    };
    let numbers: Vec<Option<u64>> = version.split('.').map(|n| n.parse().ok()).collect();
    let [Some(major), Some(minor), Some(_)] = numbers.as_slice() else {
        return Ok(None);
    };
    match PLATFORMIO.iter().find(|(p, _)| *p == (*major, *minor)) {
        Some((_, (a, b, c))) => Ok(Some(IdfVersion {
            major: *a,
            minor: *b,
            patch: Some(*c),
        })),
        None => Err(format!(
            "`platform = {value}`: which ESP-IDF platform-espressif32 {version} ships is not known \
             here (known: 6.0 … 6.13); set {OPTION} in sdkconfig.defaults"
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_constraint_picks_the_family_nearest_the_default() {
        let v = |s: &str| from_constraint(s).map(|v| v.to_string());
        assert_eq!(v(">=4.1").as_deref(), Ok("5.2"));
        assert_eq!(v(">=6.0").as_deref(), Ok("6.0"));
        assert_eq!(v("<5.2").as_deref(), Ok("5.1"));
        assert_eq!(v("^5.4").as_deref(), Ok("5.4"));
        assert_eq!(v(">=6.1").as_deref(), Ok("6.1"));
        assert!(v(">=7").unwrap_err().contains("no ESP-IDF version"));
    }

    #[test]
    fn platformio_exact_platform_versions_map_to_their_framework() {
        let v = |s: &str| from_platformio(s).map(|v| v.map(|v| v.to_string()));
        assert_eq!(v("[env:a]\nplatform = espressif32\n"), Ok(None));
        assert_eq!(
            v("platform = espressif32@6.6.0\n"),
            Ok(Some("5.2.1".into()))
        );
        assert_eq!(
            v("platform = espressif32 @ 6.9.0\n"),
            Ok(Some("5.3.1".into()))
        );
        assert_eq!(
            v("platform = https://github.com/platformio/platform-espressif32.git#v6.0.1\n"),
            Ok(Some("5.0.0".into()))
        );
        assert_eq!(v("platform = espressif32@^6.6.0\n"), Ok(None));
        assert!(v("platform = espressif32@5.4.0\n")
            .unwrap_err()
            .contains("not known"));
    }

    #[test]
    fn versions_parse_only_for_followed_families() {
        assert_eq!(
            IdfVersion::parse("\"6.1\"").map(|v| v.idf_ver()),
            Ok("v6.1-hil".into())
        );
        assert_eq!(
            IdfVersion::parse("5.2.1").map(|v| v.idf_ver()),
            Ok("v5.2.1-hil".into())
        );
        assert!(IdfVersion::parse("4.4")
            .unwrap_err()
            .contains("not a version the host layer follows"));
        assert!(IdfVersion::parse("six").is_err());
    }
}
