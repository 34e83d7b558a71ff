//! A job's files written while it renders: every output opened before the first row
//! (so a file that cannot be created fails the job before any tracing), fed each
//! strip as the render finishes it, and completed at the end. A [`Writer`] does this
//! on a thread of its own, so the files take their rows while the render goes on
//! and are completed while the next job renders.

use super::exr::{ExrSettings, ExrValue, ExrWriter};
use super::ldr::{LdrWriter, PreviewMapping};
use crate::aov::{Aov, PassSet};
use crate::error::Result;
use crate::film::{Film, Strip};
use std::path::PathBuf;
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use std::thread::JoinHandle;
use std::time::Instant;

/// Strips a [`Writer`] may have waiting: enough that a render rarely waits for its
/// files, few enough that the waiting rows stay a few waves' worth.
const QUEUED_STRIPS: usize = 2;

/// The multilayer EXR of a job: where, how, and its header's attributes.
#[derive(Debug, Clone)]
pub struct ExrTarget {
    /// The file.
    pub path: PathBuf,
    /// How it is stored.
    pub settings: ExrSettings,
    /// Header attributes beyond the standard ones.
    pub attributes: Vec<(String, ExrValue)>,
}

/// An 8-bit image of a job: the tonemapped beauty or a preview of one pass.
#[derive(Debug, Clone)]
pub struct LdrTarget {
    /// The file (`.tga` or `.png`).
    pub path: PathBuf,
    /// The pass shown.
    pub aov: Aov,
    /// How its values become bytes.
    pub mapping: PreviewMapping,
}

/// Every file of one image, open and taking rows top to bottom.
pub struct Outputs {
    exr: Option<ExrWriter>,
    images: Vec<LdrWriter>,
}

impl Outputs {
    /// Opens every file of a `width × height` image whose strips hold `passes`: the
    /// EXR's header is written and each file's temporary exists from now on.
    pub fn open(size: (u32, u32), passes: PassSet, exr: Option<&ExrTarget>, images: &[LdrTarget]) -> Result<Self> {
        let exr = match exr {
            Some(t) => Some(ExrWriter::create(&t.path, size, passes, &t.settings, t.attributes.iter().cloned())?),
            None => None,
        };
        let images =
            images.iter().map(|t| LdrWriter::create(&t.path, size, t.aov, t.mapping, passes)).collect::<Result<_>>()?;
        Ok(Outputs { exr, images })
    }

    /// Hands rows `first_row .. first_row + rows.height` (every pass) to every file.
    pub fn push(&mut self, first_row: u32, rows: &Film) -> Result<()> {
        if let Some(exr) = &mut self.exr {
            exr.push(first_row, rows)?;
        }
        self.images.iter_mut().try_for_each(|image| image.push(rows))
    }

    /// Completes every file, the EXR first, then the 8-bit images in order.
    pub fn finish(self) -> Result<()> {
        if let Some(exr) = self.exr {
            exr.finish()?;
        }
        self.images.into_iter().try_for_each(LdrWriter::finish)
    }
}

/// What the writer thread is handed.
enum Item {
    /// The next rows.
    Rows(Strip),
    /// A value for the EXR header known only now ([`ExrWriter::set_attribute`]).
    Attribute(String, ExrValue),
}

/// [`Outputs`] on a thread of their own: [`send`](Self::send) queues a strip (waiting
/// while `QUEUED_STRIPS` are queued), [`close`](Self::close) lets the thread complete
/// the files, [`wait`](Self::wait) waits for them.
/// Dropped without `wait`, the thread finds the queue closed, the files incomplete,
/// and removes their temporaries.
pub struct Writer {
    queue: Option<SyncSender<Item>>,
    thread: JoinHandle<Result<Instant>>,
}

impl Writer {
    /// Starts writing `outputs` as strips arrive.
    pub fn spawn(outputs: Outputs) -> Self {
        let (queue, strips) = sync_channel(QUEUED_STRIPS);
        let thread = std::thread::spawn(move || write_all(outputs, strips).map(|()| Instant::now()));
        Writer { queue: Some(queue), thread }
    }

    /// Queues the next strip. Fails only once the writer has stopped on an error,
    /// which [`wait`](Self::wait) then returns.
    pub fn send(&self, strip: Strip) -> std::result::Result<(), Stopped> {
        self.queue.as_ref().ok_or(Stopped)?.send(Item::Rows(strip)).map_err(|_| Stopped)
    }

    /// Gives the EXR's placeholder attribute `name` its value (see
    /// [`ExrWriter::set_attribute`]); nothing without an EXR.
    pub fn set_exr_attribute(&self, name: &str, value: ExrValue) -> std::result::Result<(), Stopped> {
        let item = Item::Attribute(name.to_string(), value);
        self.queue.as_ref().ok_or(Stopped)?.send(item).map_err(|_| Stopped)
    }

    /// Says that every strip and attribute has been sent: the thread completes the
    /// files as soon as it has written the queued strips, while the caller goes on (a
    /// batch renders its next job), instead of when [`wait`](Self::wait) is called.
    /// Nothing can be sent after it.
    pub fn close(&mut self) {
        drop(self.queue.take());
    }

    /// True once the thread has ended: the files complete (or failed), so that
    /// [`wait`](Self::wait) returns at once.
    pub fn is_finished(&self) -> bool {
        self.thread.is_finished()
    }

    /// Waits until every queued strip is written and the files are complete (or one
    /// failed: its error); when they were complete, which may be well before the call
    /// when a job runner rendered the next job meanwhile.
    pub fn wait(mut self) -> Result<Instant> {
        drop(self.queue.take());
        match self.thread.join() {
            Ok(result) => result,
            Err(panic) => std::panic::resume_unwind(panic),
        }
    }
}

/// The writer thread stopped before the render ended: [`Writer::wait`] says why.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Stopped;

/// The writer thread: every strip in order, then the files completed, unless the
/// queue closes early (the render failed), which leaves them incomplete.
fn write_all(mut outputs: Outputs, items: Receiver<Item>) -> Result<()> {
    for item in items {
        match item {
            Item::Rows(strip) => outputs.push(strip.first_row, &strip.film)?,
            Item::Attribute(name, value) => {
                if let Some(exr) = &mut outputs.exr {
                    exr.set_attribute(&name, &value)?;
                }
            }
        }
    }
    outputs.finish()
}
