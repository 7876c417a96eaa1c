//! The `bumpbake` binary: a thin shell over the library's command line (`src/cli`, behind the
//! default `cli` feature).

fn main() -> std::process::ExitCode {
    bumpbake::cli::main()
}
