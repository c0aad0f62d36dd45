//! Export of motions to other tools: [`gltf`] writes a `.glb` (glTF 2.0 binary) animation.

pub mod gltf;

pub use gltf::{GltfOptions, glb_bytes, write_glb};
