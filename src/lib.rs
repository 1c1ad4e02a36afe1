//! caustics: caustics by hybrid CPU/GPU photon mapping on raw Vulkan.
//!
//! The pipeline, one module per stage: [`scene`] (what is rendered),
//! [`render`] (one frame: photon pass → download → [`photon`] sort → upload →
//! gather → readback), [`output`] (tone mapping, files). [`gpu`] is the only
//! module that calls Vulkan.

pub mod abi;
pub mod bench;
pub mod error;
pub mod files;
pub mod gpu;
pub mod hash;
pub mod limits;
pub mod modes;
pub mod output;
pub mod photon;
pub mod reference;
pub mod render;
pub mod sampling;
pub mod scene;
pub mod settings;
pub mod shaders;
pub mod spectrum;

pub use error::{Error, Result};
pub use render::{
    Budget, DirectLight, Emission, Estimator, Frame, GatherMode, Kernel, Output, Pass2, Renderer,
    Settings, SortMode, Splat, Stats,
};
pub use scene::{LightChoice, Scene};
