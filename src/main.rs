//! The `hydrogas` command line: raw arguments → validated plan → the work (ripgrep's shape).
//! Exit status: 0 success, 1 the work failed, 2 bad input.

mod cli;

use clap::Parser;

fn main() {
    let args = cli::Cli::parse();
    if let Err(e) = cli::dispatch(args) {
        eprintln!("error: {e}");
        std::process::exit(e.exit_code());
    }
}
