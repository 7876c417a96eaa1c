//! Emits the link lines for glslang, SPIRV-Tools and libstdc++ (see `src/lib.rs`).
fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    if std::env::var_os("CARGO_FEATURE_SKIP").is_some() {
        return;
    }
    for dir in ["/usr/lib/x86_64-linux-gnu", "/usr/lib/aarch64-linux-gnu", "/usr/lib", "/usr/local/lib"] {
        if std::path::Path::new(dir).join("libglslang.a").exists() {
            println!("cargo:rustc-link-search=native={dir}");
        }
    }
    // Order matters for static archives: dependants before their dependencies.
    for lib in [
        "glslang",
        "MachineIndependent",
        "GenericCodeGen",
        "OSDependent",
        "OGLCompiler",
        "SPIRV",
        "SPIRV-Tools-opt",
        "SPIRV-Tools",
        "glslang-default-resource-limits",
    ] {
        println!("cargo:rustc-link-lib=static={lib}");
    }
    println!("cargo:rustc-link-lib=dylib=stdc++");
}
