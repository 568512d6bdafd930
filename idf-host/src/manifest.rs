//! ESP-IDF's component manifests (`idf_component.yml`, read with yaml-rust2): the `dependencies:`
//! of every component, as the IDF Component Manager resolves them, for a host without the
//! registry. Local ones (`path:`, `override_path:`; `${IDF_PATH}` is the host's tree, whose
//! `examples/common_components/` holds `protocol_examples_common` and `env_caps`) become
//! components of the build, transitively; `rules:` (`if: "target in [esp32, …]"`,
//! `if: "idf_version >=5.0"`) are evaluated for an esp32 on the ESP-IDF version of the build
//! (`version.rs`); `idf:` is a version constraint checked against it; a registry dependency on a
//! component the host tree provides (`espressif/led_strip`, [`HOSTED`]) resolves to the host's
//! copy when its version constraint allows; other registry and git dependencies cannot be fetched
//! and are an error naming the dependency and how to use a local copy.

use std::fs;
use std::path::{Path, PathBuf};

use yaml_rust2::{Yaml, YamlLoader};

use crate::version::{satisfies, IdfVersion};
use crate::{io_error, IdfError};

/// The manifest's file name in a component directory.
pub const MANIFEST: &str = "idf_component.yml";

/// Registry components the host tree provides (`idf/registry/`): (name, directory under the
/// host `IDF_PATH`, the releases whose API it follows). A registry dependency on one of them
/// whose version constraint one of the releases meets resolves to the host's copy.
const HOSTED: &[(&str, &str, &[&str])] = &[(
    "espressif/led_strip",
    "registry/espressif/led_strip",
    &[
        "2.0.0", "2.1.0", "2.2.0", "2.3.0", "2.4.0", "2.5.0", "2.5.2", "2.5.3", "2.5.4", "2.5.5",
        "3.0.0", "3.0.1", "3.0.3",
    ],
)];

/// The host's copy of registry component `name` (`led_strip` is `espressif/led_strip`, as the
/// IDF Component Manager reads a name without a namespace).
fn hosted(name: &str) -> Option<(&'static str, &'static [&'static str])> {
    let full = if name.contains('/') {
        name.to_string()
    } else {
        format!("espressif/{name}")
    };
    HOSTED
        .iter()
        .find(|(n, _, _)| *n == full)
        .map(|(_, path, versions)| (*path, *versions))
}

/// The directories of the local dependencies of `components` (and of those dependencies'
/// own), in the order first named; `idf_path` stands for `${IDF_PATH}`, `version` is the build's.
pub fn dependencies(
    app_dir: &Path,
    components: &[PathBuf],
    idf_path: &Path,
    version: &IdfVersion,
) -> Result<Vec<PathBuf>, IdfError> {
    let mut found: Vec<PathBuf> = Vec::new();
    let mut queue: Vec<PathBuf> = components.to_vec();
    let mut read: Vec<PathBuf> = Vec::new();
    while let Some(dir) = queue.first().cloned() {
        queue.remove(0);
        if read.contains(&dir) {
            continue;
        }
        read.push(dir.clone());
        let path = dir.join(MANIFEST);
        if !path.is_file() {
            continue;
        }
        let text = fs::read_to_string(&path).map_err(io_error(&path))?;
        let shown = path.strip_prefix(app_dir).unwrap_or(&path).to_path_buf();
        let error = |message: String| IdfError::Manifest {
            path: shown.clone(),
            message,
        };
        for dep in local_dependencies(&text, &dir, idf_path, version).map_err(error)? {
            if !found.contains(&dep) {
                found.push(dep.clone());
                queue.push(dep);
            }
        }
    }
    Ok(found)
}

/// The local dependency directories one manifest (in `dir`) names, or why it cannot be used.
/// A manifest's first YAML document (`None` for an empty file); the error names the line.
pub(crate) fn load(text: &str) -> Result<Option<Yaml>, String> {
    let docs = YamlLoader::load_from_str(text).map_err(|e| {
        format!(
            "line {}: {}",
            e.marker().line(),
            e.to_string().split(" at ").next().unwrap_or_default()
        )
    })?;
    Ok(docs.into_iter().next())
}

fn local_dependencies(
    text: &str,
    dir: &Path,
    idf_path: &Path,
    version: &IdfVersion,
) -> Result<Vec<PathBuf>, String> {
    let Some(doc) = load(text)? else {
        return Ok(Vec::new());
    };
    let doc = &doc;
    let deps = match &doc["dependencies"] {
        Yaml::BadValue | Yaml::Null => return Ok(Vec::new()),
        Yaml::Hash(h) => h,
        _ => return Err("`dependencies` is not a mapping".into()),
    };
    let mut out = Vec::new();
    for (key, spec) in deps {
        let name = key
            .as_str()
            .ok_or_else(|| "a dependency name is not a string".to_string())?;
        if name == "idf" {
            let wanted = version_constraint(spec);
            if !satisfies(version, wanted)? {
                return Err(format!(
                    "`idf: {wanted}`: the build follows ESP-IDF {version} ({})",
                    crate::version::OPTION
                ));
            }
            continue;
        }
        if !rules_hold(name, spec, version)? {
            continue;
        }
        let local = ["override_path", "path"]
            .iter()
            .find_map(|k| spec[*k].as_str().map(|p| (*k, p)));
        match local {
            Some((kind, path)) => {
                let expanded = path
                    .replace("${IDF_PATH}", &idf_path.to_string_lossy())
                    .replace("$IDF_PATH", &idf_path.to_string_lossy());
                let target = dir.join(expanded);
                if !target.is_dir() {
                    return Err(format!(
                        "dependency `{name}`: {kind} `{path}` is not a directory"
                    ));
                }
                out.push(std::path::absolute(&target).unwrap_or(target));
            }
            None => out.push(registry_dependency(name, spec, idf_path)?),
        }
    }
    Ok(out)
}

/// A dependency's version constraint: the string itself, or its `version:` (`*` without one).
fn version_constraint(spec: &Yaml) -> &str {
    match spec {
        Yaml::Hash(_) => spec["version"].as_str().unwrap_or("*"),
        _ => spec.as_str().unwrap_or("*"),
    }
}

/// The directory of a dependency from the registry (or git): the host tree's copy when it has
/// one ([`HOSTED`]) and a release it follows meets the constraint, else why it cannot be used.
fn registry_dependency(name: &str, spec: &Yaml, idf_path: &Path) -> Result<PathBuf, String> {
    let git = spec["git"].as_str().is_some();
    if let (false, Some((path, versions))) = (git, hosted(name)) {
        let wanted = version_constraint(spec);
        let req = semver::VersionReq::parse(&wanted.trim().replace("==", "=")).map_err(|e| {
            format!("dependency `{name}`: `{wanted}` is not a version constraint ({e})")
        })?;
        let met = versions
            .iter()
            .any(|v| req.matches(&semver::Version::parse(v).expect("a hosted release")));
        if !met {
            return Err(format!(
                "dependency `{name}: {wanted}`: the host tree's copy follows {} ({}), none of \
                 which satisfies it",
                versions.join(", "),
                idf_path.join(path).display()
            ));
        }
        return Ok(idf_path.join(path));
    }
    let what = if git {
        "a git repository"
    } else {
        "the ESP Component Registry"
    };
    let short = name.rsplit('/').next().unwrap_or(name);
    let provided: Vec<String> = HOSTED.iter().map(|(n, _, _)| format!("`{n}`")).collect();
    Err(format!(
        "dependency `{name}` comes from {what}, which the host build cannot fetch: download a \
         copy (e.g. into components/{short}) and point at it with `override_path: \
         \"../components/{short}\"` (relative to this manifest's directory), or drop the \
         dependency (the host tree provides {})",
        provided.join(", ")
    ))
}

/// Whether every `rules:` entry of a dependency holds (`if:` conditions on `target` and
/// `idf_version`).
fn rules_hold(name: &str, spec: &Yaml, version: &IdfVersion) -> Result<bool, String> {
    let Some(rules) = spec["rules"].as_vec() else {
        return Ok(true);
    };
    for rule in rules {
        let Some(cond) = rule["if"].as_str() else {
            return Err(format!("dependency `{name}`: a rule without `if:`"));
        };
        if !condition(cond, version)
            .map_err(|e| format!("dependency `{name}`: rule `{cond}`: {e}"))?
        {
            return Ok(false);
        }
    }
    Ok(true)
}

/// `target in [a, b]`, `target not in […]`, `target == x`, `target != x`, `idf_version <spec>`.
fn condition(cond: &str, version: &IdfVersion) -> Result<bool, String> {
    let cond = cond.trim();
    if let Some(rest) = cond.strip_prefix("idf_version") {
        return satisfies(version, rest.trim());
    }
    let Some(rest) = cond.strip_prefix("target") else {
        return Err("only `target` and `idf_version` conditions are understood".into());
    };
    let rest = rest.trim();
    let list = |s: &str| -> Vec<String> {
        s.trim()
            .trim_start_matches('[')
            .trim_end_matches(']')
            .split(',')
            .map(|t| t.trim().trim_matches(['"', '\'']).to_string())
            .filter(|t| !t.is_empty())
            .collect()
    };
    let (negated, targets) = if let Some(r) = rest.strip_prefix("not in") {
        (true, list(r))
    } else if let Some(r) = rest.strip_prefix("in") {
        (false, list(r))
    } else if let Some(r) = rest.strip_prefix("==") {
        (false, list(r))
    } else if let Some(r) = rest.strip_prefix("!=") {
        (true, list(r))
    } else {
        return Err("expected `in`, `not in`, `==` or `!=` after `target`".into());
    };
    Ok(targets.iter().any(|t| t == "esp32") != negated)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rules_are_evaluated_for_an_esp32_on_the_builds_version() {
        let v5_2 = IdfVersion::default_version();
        let condition = |c: &str| condition(c, &v5_2);
        let version_matches = |s: &str| satisfies(&v5_2, s);
        assert_eq!(condition("target in [esp32, esp32s3]"), Ok(true));
        assert_eq!(condition("target in [\"esp32c3\"]"), Ok(false));
        assert_eq!(condition("target not in [esp32c3, esp32h2]"), Ok(true));
        assert_eq!(condition("target != esp32"), Ok(false));
        assert_eq!(condition("idf_version >=5.0"), Ok(true));
        assert_eq!(condition("idf_version <5.1"), Ok(false));
        assert!(condition("$CONFIG{FOO} == 1").is_err());
        assert_eq!(version_matches(">=4.1,<6"), Ok(true));
        assert_eq!(version_matches("^5.3"), Ok(false));
        let v6_1 = IdfVersion::parse("6.1").unwrap();
        assert_eq!(super::condition("idf_version >=6.0", &v6_1), Ok(true));
    }
}
