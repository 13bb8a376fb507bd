fn main() -> std::process::ExitCode {
    rdaa::cli::main()
}
