//! The conetrace kernels in WGSL (`gpu/shader/`), driven through wgpu compute pipelines.
//!
//! Every WGSL file is the twin of the Rust file with the same stem, which the GPU's output
//! is checked against byte for byte (`tests/differential.rs`):
//!
//! | WGSL (`gpu/shader/`) | Rust twin |
//! |---|---|
//! | `fixed.wgsl` | `shared/src/fixed.rs` (the integer primitives) |
//! | `types.wgsl` | `shared/src/types.rs` (kernel inputs), `frame.rs` (`GPixel`, `voxel_index`) |
//! | `bounds.wgsl` | `shared/src/bounds.rs` |
//! | `sides.wgsl` | `shared/src/sides.rs` (which way a voxel's surfaces face) |
//! | `jobs.wgsl` | `gpu/src/jobs.rs` (the job tables) |
//! | `fragments.wgsl` | `reference/src/fragments.rs` |
//! | `voxelize.wgsl` | `reference/src/voxelize.rs` (stage 1) |
//! | `light.wgsl` | `reference/src/light.rs` |
//! | `inject.wgsl` | `reference/src/inject.rs` (stage 2) |
//! | `mips.wgsl` | `reference/src/mips.rs` (stage 3) |
//! | `footprints.wgsl` | `reference/src/footprints.rs` (which cone samples can be skipped) |
//! | `empty_space.wgsl` | `reference/src/empty_space.rs` (where a narrow cone may pass without sampling) |
//! | `visibility.wgsl` | `reference/src/visibility.rs` (stage 4; `visibility_pairs.wgsl` and `visibility_packed.wgsl` are its two ways of keeping depth) |
//! | `sampler.wgsl` | `reference/src/sampler.rs` (one sample of a cone) |
//! | `cone.wgsl` | `reference/src/cone.rs` (cone marching) |
//! | `shade.wgsl` | `reference/src/shade.rs` (stage 5) |
//!
//! Where Rust passes a slice, WGSL reads the binding of the same name. Three stages also have
//! a fast CPU path beside the plain twin in the same file, held byte-equal to it by the tests
//! (`tests/twins.rs`): `mips.rs` (`build_mips_twin`; the fast path sums two channels per
//! word), `visibility.rs` (`rasterize_twin`; the fast path fuses the two depth passes into one
//! 64-bit atomic) and `sampler.rs` (`TwinGrid`; the fast path, in `traced_grid.rs`, pads the
//! grid and keeps its footprint flags as bytes).
//! `conetrace_reference::render_twin` runs the twins end to end, and the GPU is compared with
//! both. One difference of schedule, not of result: the GPU's coverage pass appends every
//! fragment to a list, and injection runs one invocation per listed fragment, where the CPU
//! voxelizes the triangles again (the sums are integer adds, in any order).

pub mod context;
pub mod error;
pub mod shaders;
pub mod layout;
pub mod jobs;
pub mod passes;
pub mod plan;
pub mod limits;
pub mod buffers;
pub mod render;
pub mod readback;
pub mod present;

pub use context::{list_adapters, AdapterSummary, GpuContext};
pub use error::GpuError;
pub use plan::Coverage;
pub use present::{FrameSource, Presenter};
pub use readback::{GpuFrame, PendingFrame, Readback, TimingSource};
pub use render::{FrameCounters, GpuRenderer};
/// The wgpu the port is built on, for callers that make surfaces of their own windows.
pub use wgpu;
