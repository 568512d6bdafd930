//! The `hil-runner` command line (see [`hil_runner::cli`]).

fn main() {
    std::process::exit(hil_runner::cli::main());
}
