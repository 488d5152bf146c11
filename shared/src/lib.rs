//! Shared by both backends: the scene model, settings, fixed-point formats and the host-side
//! preparation that turns a scene into kernel inputs.

// Kernels are written with index loops and explicit checks so that they read the same as
// their WGSL twins, which have neither iterators nor checked arithmetic.
#![allow(clippy::needless_range_loop, clippy::manual_checked_ops)]

// The scene model and its inputs.
pub mod error;
pub mod input;
pub mod scene;
pub mod shapes;
pub mod builtin;
pub mod obj;
pub mod placement;
pub mod animation;
pub mod scene_file;
pub mod settings;
pub mod stage;

// Fixed-point formats and the kernel inputs.
pub mod fixed;
pub mod log2;
pub mod types;
pub mod frame;
pub mod sides;
// Kernel geometry both backends compute alike.
pub mod curved_exit;

// Host preparation, in the order `prepare` runs it.
pub mod prepare;
pub mod facing;
pub mod camera;
pub mod clip;
pub mod snap;
pub mod samples;
pub mod bounds;
pub mod material;
pub mod cones;
pub mod gamma;
pub mod blend_normals;
pub mod emitter_scales;
pub mod shadow_bvh;
pub mod scene_triangles;
pub mod rays;
pub mod optics;
pub mod caustics;

pub use builtin::{builtin_scene, BUILTIN_SCENES};
pub use error::SceneError;
pub use prepare::{prepare, Prepared};
pub use scene::{Camera, Material, Mesh, PointLight, Scene, Volume};
pub use settings::{DirectShadows, FaceBlend, LightFalloff, Named, Settings, Toggle, VoxelizeMode};
pub use stage::{Stage, StageTimes};
