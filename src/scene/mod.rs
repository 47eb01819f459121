//! Scenes on the CPU: built-in procedural ones and OBJ files, as one
//! triangle mesh with unit normals, the analytic shapes it was built from and
//! a default camera. Never touches Vulkan: the G-buffer pass uploads
//! [`Scene::mesh`], a CPU ray tracer can use [`Scene::parts`].
//!
//! ```
//! # fn main() -> vkao::Result<()> {
//! use vkao::scene::{self, ObjOptions};
//! let room = scene::load("room", ObjOptions::default())?;
//! room.mesh.validate()?;
//! assert!(room.mesh.triangle_count() > 0);
//! # Ok(()) }
//! ```

pub mod gbuffer;
mod mesh;
mod obj;
pub mod procedural;

pub use mesh::{Mesh, Part, Scene, SceneCamera, Shape};
pub use obj::{load_obj, ObjOptions, UpAxis};
pub use procedural::{builtin, BUILTIN};

use crate::error::Result;

/// A scene from a command-line style spec: a path ending in `.obj` (any
/// case) is loaded with `options`, anything else is a built-in name.
pub fn load(spec: &str, options: ObjOptions) -> Result<Scene> {
    if spec.to_ascii_lowercase().ends_with(".obj") {
        load_obj(std::path::Path::new(spec), options)
    } else {
        builtin(spec)
    }
}
