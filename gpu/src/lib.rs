//! The conetrace kernels in WGSL, driven through wgpu compute pipelines.
//!
//! Every WGSL file in `src/wgsl/` is the twin of a Rust module of the CPU reference, with the
//! same function names and the same integer operations in the same order:
//!
//! | WGSL | Rust twin |
//! |---|---|
//! | `fixed.wgsl` | `shared/src/fixed.rs` (`normalize3`, `length3` for `normalize`, `length`) |
//! | `types.wgsl` | `shared/src/prepare.rs` (kernel input structs), `frame.rs` |
//! | `bounds.wgsl` | `shared/src/bounds.rs` |
//! | `jobs.wgsl` | `gpu/src/jobs.rs` (the job tables) |
//! | `voxelize.wgsl` | `reference/src/voxelize.rs` |
//! | `coverage.wgsl`, `inject.wgsl` | `reference/src/inject.rs` |
//! | `light.wgsl` | `reference/src/light.rs` |
//! | `mips.wgsl` | `reference/src/mips.rs` |
//! | `raster.wgsl` | `reference/src/raster.rs` |
//! | `cone.wgsl` | `reference/src/cone.rs` |
//! | `shade.wgsl` | `reference/src/shade.rs` |
//!
//! Where Rust passes a slice, WGSL reads the module's binding of the same name.

pub mod context;
pub mod error;
pub mod jobs;
pub mod layout;
pub mod render;
pub mod shaders;

pub use context::{list_adapters, AdapterSummary, GpuContext};
pub use error::GpuError;
pub use render::{GpuFrame, GpuRenderer, Readback, TimingSource};
