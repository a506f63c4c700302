//! The `tetto` binary: parse flags, set up logging, run the command, map errors to
//! exit codes (0 success, 1 failure with a one-line reason, 2 usage).

use std::process::ExitCode;

fn main() -> ExitCode {
    // Panics inside a building or a decoder are caught and reported as that building's
    // or file's error; the default hook would also print them, so it only does so when
    // RUST_BACKTRACE asks for detail. A closed stdout is no panic to print at all.
    let detail = std::env::var_os("RUST_BACKTRACE").is_some();
    let default_hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let msg = info
            .payload()
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| info.payload().downcast_ref::<&str>().copied())
            .unwrap_or("");
        if is_closed_stdout(msg) {
            return;
        }
        if detail {
            default_hook(info);
        } else {
            tracing::debug!(panic = %info, "panic (caught where it is handled)");
        }
    }));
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
            if is_closed_stdout(&msg) {
                return ExitCode::SUCCESS;
            }
            eprintln!("tetto: internal error (a bug; please report it): {msg}");
            ExitCode::from(101)
        }
    }
}

/// `println!`'s panic when the reader of stdout has gone (`tetto ... | head`).
fn is_closed_stdout(panic_message: &str) -> bool {
    panic_message.starts_with("failed printing to stdout") && panic_message.contains("Broken pipe")
}
