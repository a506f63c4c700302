//! The `tetto` binary: parse flags, set up logging, run the command, map errors to
//! exit codes (0 success, 1 failure with a one-line reason, 2 usage).

use std::process::ExitCode;

fn main() -> ExitCode {
    // Panics inside a building or a decoder are caught and reported as that building's
    // or file's error; the default hook would also print them, so it only does so when
    // RUST_BACKTRACE asks for detail.
    if std::env::var_os("RUST_BACKTRACE").is_none() {
        std::panic::set_hook(Box::new(|info| {
            tracing::debug!(panic = %info, "panic (caught where it is handled)");
        }));
    }
    match std::panic::catch_unwind(tetto::cli::run) {
        Ok(Ok(code)) => code,
        Ok(Err(err)) => {
            // `{:#}` prints the whole context chain on one line: "importing x.laz: ..."
            eprintln!("tetto: error: {err:#}");
            ExitCode::from(1)
        }
        Err(panic) => {
            let msg = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            // `tetto ... | head`: the reader has what it wanted and closed the pipe;
            // `println!` panics on that, where a Unix tool stops quietly.
            if msg.starts_with("failed printing to stdout") && msg.contains("Broken pipe") {
                return ExitCode::SUCCESS;
            }
            eprintln!("tetto: internal error (a bug; please report it): {msg}");
            ExitCode::from(101)
        }
    }
}
