//! The `fipm` command line with the built-in controllers: [`fipm::cli::main`]. A program of
//! one's own calls it with its controllers added (`examples/my_fipm.rs`).

use std::process::ExitCode;

use fipm::experiment::registry::Registry;

fn main() -> ExitCode {
    fipm::cli::main(Registry::builtin())
}
