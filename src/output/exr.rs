//! The multilayer EXR: one part, dotted channel names, colour passes as half and
//! geometry as float (pipeline.md), the render settings as `raytracer/…` attributes.
//! Encoding and atomic writing are `imgtool`'s ([`imgtool::ExrStream`]), shared with
//! its `convert`; the film's planes (a whole film's, or a render's strips as they are
//! finished) are handed to it as they are, without a copy.

use crate::aov::PassSet;
use crate::error::{Error, Result};
use crate::film::Film;
pub use imgtool::{ExrCompression, ExrValue, ZipLevel};
use imgtool::{ExrOptions, ExrSample, ExrStream, StreamChannel};
use std::path::{Path, PathBuf};

/// How the EXR is stored.
#[derive(Debug, Clone, PartialEq)]
pub struct ExrSettings {
    /// Every channel as 32-bit float (exact sums for the beauty invariant).
    pub float: bool,
    /// One part per pass instead of one part with dotted names (opt-in; many viewers
    /// and FLIP read only single-part files).
    pub multipart: bool,
    /// Lossless compression.
    pub compression: ExrCompression,
    /// zlib's level for ZIP and ZIPS (time against size; the pixels are the same).
    pub zip_level: ZipLevel,
}

impl Default for ExrSettings {
    fn default() -> Self {
        ExrSettings { float: false, multipart: false, compression: ExrCompression::Zip, zip_level: ZipLevel::DEFAULT }
    }
}

/// Writes every plane of `film`, with `attributes` added to the header: typed
/// values ([`ExrValue`]) or plain strings, which become text attributes.
pub fn write_exr<V: Into<ExrValue>>(
    film: &Film,
    path: &Path,
    settings: &ExrSettings,
    attributes: impl IntoIterator<Item = (String, V)>,
) -> Result<()> {
    let passes = film.planes.iter().map(|p| p.aov).collect();
    let mut exr = ExrWriter::create(path, (film.width, film.height), passes, settings, attributes)?;
    exr.push(0, film)?;
    exr.finish()
}

/// An EXR written as the render finishes its rows: the header goes out at once, each
/// strip's blocks are compressed (in parallel) and written as soon as they are whole,
/// and [`finish`](Self::finish) fills in the offset table and renames the file into
/// place. The bytes are [`write_exr`]'s for the same pixels, however the rows come.
pub struct ExrWriter {
    stream: ExrStream,
    path: PathBuf,
}

impl ExrWriter {
    /// Starts the `width × height` file of `passes` (in the order the film holds
    /// them), with `attributes` in its header.
    pub fn create<V: Into<ExrValue>>(
        path: &Path,
        (width, height): (u32, u32),
        passes: PassSet,
        settings: &ExrSettings,
        attributes: impl IntoIterator<Item = (String, V)>,
    ) -> Result<Self> {
        let mut channels = Vec::new();
        for (p, aov) in passes.iter().enumerate() {
            let float = settings.float || aov.is_float();
            // Brighter than the largest half is stored as that, rather than as Inf.
            let sample = if float { ExrSample::Float } else { ExrSample::HalfClamped };
            for (c, name) in aov.channels().iter().enumerate() {
                channels.push(StreamChannel { name: name.to_string(), sample, plane: p, component: c });
            }
        }
        let components = passes.iter().map(|a| a.channels().len()).collect();
        let options = ExrOptions {
            all_float: settings.float,
            multi_part: settings.multipart,
            attributes: attributes.into_iter().map(|(k, v)| (k, v.into())).collect(),
            compression: settings.compression,
            zip_level: settings.zip_level,
        };
        let stream = ExrStream::create(path, width as usize, height as usize, channels, components, &options)
            .map_err(|e| Error::output(path, e))?;
        Ok(ExrWriter { stream, path: path.to_path_buf() })
    }

    /// Hands in the rows of `rows` (a film of the file's passes) as image rows
    /// `first_row ..`.
    pub fn push(&mut self, first_row: u32, rows: &Film) -> Result<()> {
        let planes: Vec<&[f32]> = rows.planes.iter().map(|p| p.data.as_slice()).collect();
        self.stream.push_rows(first_row as usize, &planes).map_err(|e| Error::output(&self.path, e))
    }

    /// Gives attribute `name`, written at [`create`](Self::create) as a placeholder,
    /// its value of the same type (a render time, known once the rows are in).
    pub fn set_attribute(&mut self, name: &str, value: &ExrValue) -> Result<()> {
        self.stream.set_attribute(name, value).map_err(|e| Error::output(&self.path, e))
    }

    /// Completes the file; rows never handed in are an error (and no file appears).
    pub fn finish(self) -> Result<()> {
        let path = self.path;
        self.stream.finish().map_err(|e| Error::output(&path, e))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn film() -> Film {
        let mut film = Film::new(9, 37, PassSet::all());
        for (p, plane) in film.planes.iter_mut().enumerate() {
            plane.data.iter_mut().enumerate().for_each(|(i, v)| *v = ((i * (p + 3)) % 101) as f32 * 0.07);
        }
        film.planes[0].data[0] = 1e9; // brighter than half can hold: clamped, not Inf
        film
    }

    #[test]
    fn strips_pushed_as_they_come_give_the_bytes_of_the_whole_film() {
        let dir = tempfile::tempdir().unwrap();
        let (whole, streamed) = (dir.path().join("a.exr"), dir.path().join("b.exr"));
        let film = film();
        let attributes = vec![("raytracer/bounces".to_string(), ExrValue::Int(3))];
        write_exr(&film, &whole, &ExrSettings::default(), attributes.clone()).unwrap();
        let passes = film.planes.iter().map(|p| p.aov).collect();
        let mut exr = ExrWriter::create(&streamed, (9, 37), passes, &ExrSettings::default(), attributes).unwrap();
        for rows in [0..11, 11..30, 30..37] {
            exr.push(rows.start, &film.rows(rows)).unwrap();
        }
        exr.finish().unwrap();
        assert_eq!(std::fs::read(&whole).unwrap(), std::fs::read(&streamed).unwrap());
        let image = imgtool::load(&whole).unwrap();
        assert_eq!(image.channel("R").unwrap()[0], 65504.0);
    }

    #[test]
    fn a_file_missing_rows_is_never_renamed_into_place() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("short.exr");
        let film = film();
        let passes = film.planes.iter().map(|p| p.aov).collect();
        let mut exr =
            ExrWriter::create(&path, (9, 37), passes, &ExrSettings::default(), Vec::<(String, String)>::new()).unwrap();
        exr.push(0, &film.rows(0..20)).unwrap();
        assert!(exr.finish().is_err());
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0, "neither the file nor its temporary");
    }
}
