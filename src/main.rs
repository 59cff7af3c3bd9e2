//! The `skylut` command line. Everything it does lives in the library; see `skylut --help`.

fn main() -> std::process::ExitCode {
    restore_default_sigpipe();
    skylut::cli::main()
}

/// Rust ignores SIGPIPE, so writing to a closed pipe (`skylut explain | head -1`) makes
/// `println!` panic; with the default action the process ends quietly, as Unix tools do.
#[cfg(unix)]
fn restore_default_sigpipe() {
    // SAFETY: called first in `main`, before any other thread exists; SIG_DFL is a valid action.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

#[cfg(not(unix))]
fn restore_default_sigpipe() {}
