//! Finds Debian's SUNDIALS, compiles the C shim in `sundials-wrapper/` and generates its bindings.
//! The SUNDIALS bindings themselves come from `sundials-sys`, linked to the same system libraries.

use std::env;
use std::path::{Path, PathBuf};

const INSTALL_HINT: &str = "apt-get install libsundials-dev libclang-dev";

fn fail(what: &str) -> ! {
    // One line, naming the packages: the build script's panic output would bury it.
    eprintln!("error: {what}; install SUNDIALS 6.4 and libclang with: {INSTALL_HINT}");
    println!("cargo::error={what}; install SUNDIALS 6.4 and libclang with: {INSTALL_HINT}");
    std::process::exit(1);
}

fn main() {
    println!("cargo:rerun-if-changed=sundials-wrapper/shim.c");
    println!("cargo:rerun-if-changed=sundials-wrapper/shim.h");
    println!("cargo:rerun-if-env-changed=SUNDIALS_INCLUDE_DIR");

    let include = env::var("SUNDIALS_INCLUDE_DIR").unwrap_or_else(|_| "/usr/include".into());
    let include = PathBuf::from(include);
    for header in ["idas/idas.h", "cvodes/cvodes.h", "sundials/sundials_config.h", "sunmatrix/sunmatrix_band.h"] {
        if !include.join(header).exists() {
            fail(&format!("SUNDIALS header {} not found", include.join(header).display()));
        }
    }

    cc::Build::new()
        .file("sundials-wrapper/shim.c")
        .include(&include)
        .include("sundials-wrapper")
        .opt_level(2)
        .warnings(true)
        .compile("tendon_shim");

    let bindings = bindgen::Builder::default()
        .header("sundials-wrapper/shim.h")
        .clang_arg(format!("-I{}", include.display()))
        .allowlist_function("tendon_.*")
        .allowlist_var("TENDON_.*")
        .allowlist_recursively(false)
        .raw_line("use sundials_sys::SUNContext;")
        .generate()
        .unwrap_or_else(|e| fail(&format!("bindgen could not read sundials-wrapper/shim.h ({e})")));
    let out = PathBuf::from(env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    bindings
        .write_to_file(out.join("shim.rs"))
        .unwrap_or_else(|e| fail(&format!("cannot write {}: {e}", out.join("shim.rs").display())));

    let version = sundials_version(&include.join("sundials/sundials_config.h"));
    println!("cargo:rustc-env=TENDON_SUNDIALS_HEADERS_VERSION={version}");
}

/// The version string of the headers compiled against, recorded in run.json beside the run-time one.
fn sundials_version(config: &Path) -> String {
    let text = std::fs::read_to_string(config).unwrap_or_default();
    text.lines()
        .find_map(|l| l.strip_prefix("#define SUNDIALS_VERSION \""))
        .and_then(|rest| rest.split('"').next())
        .unwrap_or("unknown")
        .to_string()
}
