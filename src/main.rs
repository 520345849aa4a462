//! The `glint` binary: see `glint --help` and the README.

fn main() {
    std::process::exit(glint::cli::main());
}
