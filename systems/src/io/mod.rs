//! Reading scenes made elsewhere: glTF 2.0.

pub mod gltf;
