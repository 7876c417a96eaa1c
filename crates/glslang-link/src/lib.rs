//! Link-time glue for the `shaderc` crate on Debian 12.
//!
//! Debian's `libshaderc-dev` (2023.2) ships `libshaderc.so.1` and `libshaderc_combined.a`,
//! both of which leave glslang's and SPIRV-Tools' symbols undefined. A build script cannot add
//! libraries to its own link line, so this crate's build script names them, and bumpbake's
//! `build.rs` pulls this crate in with `extern crate glslang_link;`.
