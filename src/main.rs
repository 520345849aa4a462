//! The `glint` binary: see `glint --help` and the README. Only the binary
//! (and test set-up) acquires a GPU device; everything it calls is library
//! code that takes the device in.

mod cli;

fn main() {
    // Mesa's Vulkan loader complains on stderr when XDG_RUNTIME_DIR is
    // unset (common in containers and CI); point it at the temp folder
    // before any thread exists, so output stays clean.
    if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
        std::env::set_var("XDG_RUNTIME_DIR", std::env::temp_dir());
    }
    std::process::exit(cli::main());
}
