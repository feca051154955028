//! The `artuga` binary: parse the command line, run the command, turn its error into one line
//! and an exit code. Every command lives in [`cli`].

mod cli;

use clap::Parser;
use std::process::ExitCode;

/// The program's allocator: mimalloc keeps the pages it frees for the next allocation, where
/// glibc's returns a frame's large buffers (threshold, labels, runs) to the kernel and faults
/// fresh zeroed pages in for the next frame. Measured with `artuga detect` on the bench's 210
/// frames of 640 × 512 (median of 5 interleaved runs per frame): 1.63 → 1.37 ms.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() -> ExitCode {
    // A closed pipe (`artuga detect … --json | head`) ends the program quietly, as for other
    // command-line tools, instead of a panic in `println!`: restore SIGPIPE's default action,
    // which Rust's runtime sets to "ignore".
    #[cfg(unix)]
    // SAFETY: called first, before any thread exists; SIG_DFL is a valid disposition.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = match cli::Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion)
                || matches!(
                    e.kind(),
                    ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
                )
            {
                let _ = e.print();
                return if e.use_stderr() {
                    ExitCode::from(2)
                } else {
                    ExitCode::SUCCESS
                };
            }
            // One line: clap's first line names the flag and the problem; its "did you mean"
            // tip, when it has one, follows on the same line.
            let text = e.to_string();
            let mut line = text
                .lines()
                .next()
                .unwrap_or("error: bad arguments")
                .to_string();
            for tip in text
                .lines()
                .map(str::trim)
                .filter(|l| l.starts_with("tip: a similar"))
            {
                line.push_str(&format!(" ({tip})"));
            }
            eprintln!("{line}");
            return ExitCode::from(2);
        }
    };
    match cli::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code() as u8)
        }
    }
}
