fn main() -> std::process::ExitCode {
    // Rust ignores SIGPIPE, so a write to a closed pipe (`intruder run ... | head -2`)
    // would panic; the default action ends the process quietly, as other Unix tools do.
    #[cfg(unix)]
    // SAFETY: resetting a signal's disposition to its default before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    intruder::cli::main()
}
