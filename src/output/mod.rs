//! Writing films: the multilayer EXR and 8-bit TGA/PNG images (tonemapped beauty and
//! pass previews), from a whole film or strip by strip as a render finishes its rows
//! ([`stream`]). Every file is written to a temporary name and renamed when complete.

pub mod cleanup;
mod exr;
mod ldr;
mod positions;
pub mod stream;

pub use exr::{ExrCompression, ExrSettings, ExrValue, ExrWriter, ZipLevel, write_exr};
pub use ldr::{LdrFormat, LdrWriter, PreviewMapping, write_ldr, write_preview};
