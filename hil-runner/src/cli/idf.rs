//! `hil-runner idf build DIR`: an ESP-IDF app built for the host.

use std::path::PathBuf;

use clap::Subcommand;

use super::say;

#[derive(Subcommand)]
pub(super) enum IdfCommand {
    /// Builds the app in DIR for the host and prints the executable's path.
    Build {
        dir: PathBuf,
        /// CONFIG_NAME=VALUE applied after the app's sdkconfig (repeatable), as menuconfig would
        #[arg(long = "set-config", value_name = "CONFIG_X=VALUE", value_parser = idf_host::BuildOptions::parse_config)]
        set_config: Vec<(String, String)>,
    },
}

pub(super) fn idf_build(dir: PathBuf, config: Vec<(String, String)>) -> Result<i32, String> {
    let options = idf_host::BuildOptions { config };
    let exe = idf_host::build_with(&dir, &options).map_err(|e| e.to_string())?;
    say(format!("{}", exe.display()));
    Ok(0)
}
