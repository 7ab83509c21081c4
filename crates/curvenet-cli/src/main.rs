//! `curvenet`: the command line (crate `curvenet_cli`, shared with the Python package's script).

fn main() {
    std::process::exit(curvenet_cli::run(std::env::args_os()));
}
