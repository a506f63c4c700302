//! The `tetto` binary: parse flags, set up logging, run the command, map errors to
//! exit codes (0 success, 1 failure with a one-line reason, 2 usage).

use std::process::ExitCode;

fn main() -> ExitCode {
    match tetto::cli::run() {
        Ok(code) => code,
        Err(err) => {
            // `{:#}` prints the whole context chain on one line: "importing x.laz: ..."
            eprintln!("tetto: error: {err:#}");
            ExitCode::from(1)
        }
    }
}
