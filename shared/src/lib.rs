//! Shared by both backends: the scene model, settings, fixed-point formats and the host-side
//! preparation that turns a scene into kernel inputs.

// Kernels are written with index loops and explicit checks so that they read the same as
// their WGSL twins, which have neither iterators nor checked arithmetic.
#![allow(clippy::needless_range_loop, clippy::manual_checked_ops)]

pub mod bounds;
pub mod builtin;
pub mod clip;
pub mod error;
pub mod fixed;
pub mod frame;
pub mod input;
pub mod obj;
pub mod prepare;
pub mod scene;
pub mod scene_file;
pub mod settings;
pub mod shapes;

pub use builtin::{builtin_scene, BUILTIN_SCENES};
pub use error::SceneError;
pub use prepare::{prepare, Prepared};
pub use scene::{Camera, Material, Mesh, PointLight, Scene, Volume};
pub use settings::{Settings, VoxelizeMode};
