//! One high-to-low transfer job: its flags and scene keys (`spec.rs`: [`TransferSpec`]), the plan
//! its flags resolve to and the pass on the device (`plan.rs`: [`resolve_transfer`] →
//! [`TransferPlan`]), the run that reads the meshes and writes each file (`run.rs`), and the
//! same for a program, meshes and maps in memory (`memory.rs`).

internal! {
    mod carried;
    mod memory;
    mod plan;
    mod run;
    mod spec;
}

pub use memory::{transfer_file, transfer_memory};
pub use plan::{resolve_transfer, TransferPlan, TransferRun};
use plan::{append, transfer_loaded};
pub use run::run_transfer;
pub use spec::TransferSpec;
