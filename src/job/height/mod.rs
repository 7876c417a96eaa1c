//! One height-from-normals job: its flags, defaults and run (`job.rs`: [`HeightSpec`] →
//! [`resolve_height`] → [`HeightJob`] → [`run_height`]), its input read and checked once
//! (`input.rs`), and the residual of its solve, baked back band by band (`residual.rs`).

internal! {
    mod input;
    mod job;
    mod residual;
}

pub use input::HeightInput;
pub use job::{height_input, read_height_input, resolve_height, run_height, solve_height, HeightFormat, HeightJob, HeightRun, HeightSpec};
#[cfg(all(feature = "cli", feature = "internals"))]
pub use job::height_command;

