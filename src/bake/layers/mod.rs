//! Layers on the device: each layer's pass as the plan knows it and the host data it is read
//! from ([`pass`]), and its slopes made once and added to every band's (`run.rs`). The math is
//! `math::layers`; the shader `glsl/layer.comp`.

pub mod pass;
pub(crate) mod run;
