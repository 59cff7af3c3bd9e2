//! The `skylut` command line. Everything it does lives in the library; see `skylut --help`.

fn main() -> std::process::ExitCode {
    skylut::cli::main()
}
