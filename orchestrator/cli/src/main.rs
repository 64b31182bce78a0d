//! `cosim`: the co-simulation command line. Errors are reported once, here, as one line.

use clap::Parser;
use cosim_cli::Cli;

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    match cosim_cli::run(cli) {
        Ok(code) => code,
        Err(err) => {
            // `{:#}` prints the whole context chain on one line: "what failed: why".
            eprintln!("cosim: error: {err:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
