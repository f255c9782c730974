fn main() -> std::process::ExitCode {
    intruder::cli::main()
}
