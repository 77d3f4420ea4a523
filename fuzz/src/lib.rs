//! misc3d-view's file readers compiled on their own (the same source files, without the
//! viewer's GUI stack, so that the fuzz build stays small): `.npy` volumes and the PLY, OBJ,
//! OFF and glTF mesh loaders.
#![allow(missing_docs)]

#[path = "../../crates/misc3d-view/src/scene.rs"]
pub mod scene;

#[path = "../../crates/misc3d-view/src/loaders.rs"]
pub mod loaders;

#[path = "../../crates/misc3d-view/src/npy.rs"]
pub mod npy;
