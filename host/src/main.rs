//! The `restyle` executable: see `restyle --help`.

fn main() {
    std::process::exit(restyle_host::cli::main());
}
