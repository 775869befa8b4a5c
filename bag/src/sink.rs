//! A file that is a complete, readable MCAP after every flush, so that a SIGKILL loses only what
//! arrived since the last flush.
//!
//! The mcap writer writes into [`TailSink`], which keeps everything after the last flush in
//! memory (the writer seeks back into an unfinished chunk to patch its header, which must never
//! reach the disk half done). [`SinkFile::persist`] writes those bytes to the file and, unless the
//! bag is being closed, a provisional end after them: a DataEnd record and a Footer without a
//! summary section (allowed by the MCAP spec; readers then scan the data section). The next
//! persist overwrites the provisional end with the new data and writes a new one, in one write.

use std::cell::RefCell;
use std::fs::File;
use std::io::{self, Seek, SeekFrom, Write};
use std::os::unix::fs::FileExt;
use std::rc::Rc;

/// MCAP magic bytes.
const MAGIC: &[u8; 8] = b"\x89MCAP0\r\n";
/// MCAP opcode of the DataEnd record.
const OP_DATA_END: u8 = 0x0F;
/// MCAP opcode of the Footer record.
const OP_FOOTER: u8 = 0x02;

/// The provisional end: DataEnd (no CRC), Footer (no summary), magic.
fn provisional_end() -> Vec<u8> {
    let mut end = Vec::with_capacity(50);
    end.push(OP_DATA_END);
    end.extend_from_slice(&4u64.to_le_bytes());
    end.extend_from_slice(&0u32.to_le_bytes()); // data_section_crc: 0 = not computed
    end.push(OP_FOOTER);
    end.extend_from_slice(&20u64.to_le_bytes());
    end.extend_from_slice(&0u64.to_le_bytes()); // summary_start: 0 = no summary section
    end.extend_from_slice(&0u64.to_le_bytes()); // summary_offset_start
    end.extend_from_slice(&0u32.to_le_bytes()); // summary_crc
    end.extend_from_slice(MAGIC);
    end
}

struct State {
    file: File,
    /// Bytes of the MCAP stream already on disk.
    persisted: u64,
    /// Stream bytes from `persisted` on, not yet on disk.
    pending: Vec<u8>,
    /// The writer's position in the stream.
    position: u64,
}

/// The file side: persist what the writer produced.
#[derive(Clone)]
pub struct SinkFile(Rc<RefCell<State>>);

/// The writer side, handed to `mcap::Writer`.
pub struct TailSink(Rc<RefCell<State>>);

/// A new sink on an empty file.
pub fn create(file: File) -> (TailSink, SinkFile) {
    let state = Rc::new(RefCell::new(State { file, persisted: 0, pending: Vec::new(), position: 0 }));
    (TailSink(state.clone()), SinkFile(state))
}

impl SinkFile {
    /// Write the pending bytes, followed by a provisional end unless `closing`.
    pub fn persist(&self, closing: bool) -> io::Result<()> {
        let mut s = self.0.borrow_mut();
        let mut block = std::mem::take(&mut s.pending);
        let stream_len = s.persisted + block.len() as u64;
        if !closing {
            block.extend_from_slice(&provisional_end());
        }
        // One write: the new data over the old provisional end, then the new end.
        s.file.write_all_at(&block, s.persisted)?;
        s.file.set_len(s.persisted + block.len() as u64)?;
        s.persisted = stream_len;
        if closing {
            s.file.sync_all()?;
        }
        Ok(())
    }

    /// Bytes of the MCAP stream on disk.
    pub fn persisted_len(&self) -> u64 {
        self.0.borrow().persisted
    }
}

impl Write for TailSink {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let mut s = self.0.borrow_mut();
        let mut rest = buf;
        if s.position < s.persisted {
            // Patching bytes already on disk (the writer does not do this today; kept correct).
            let n = rest.len().min((s.persisted - s.position) as usize);
            s.file.write_all_at(&rest[..n], s.position)?;
            s.position += n as u64;
            rest = &rest[n..];
        }
        if !rest.is_empty() {
            let offset = (s.position - s.persisted) as usize;
            if s.pending.len() < offset + rest.len() {
                s.pending.resize(offset + rest.len(), 0);
            }
            s.pending[offset..offset + rest.len()].copy_from_slice(rest);
            s.position += rest.len() as u64;
        }
        Ok(buf.len())
    }

    fn flush(&mut self) -> io::Result<()> {
        // Persisting is decided by the bag writer (SinkFile::persist), never by the mcap writer.
        Ok(())
    }
}

impl Seek for TailSink {
    fn seek(&mut self, to: SeekFrom) -> io::Result<u64> {
        let mut s = self.0.borrow_mut();
        let end = s.persisted + s.pending.len() as u64;
        let target = match to {
            SeekFrom::Start(n) => n as i128,
            SeekFrom::End(d) => end as i128 + d as i128,
            SeekFrom::Current(d) => s.position as i128 + d as i128,
        };
        if target < 0 {
            return Err(io::Error::new(io::ErrorKind::InvalidInput, "seek before the start of the file"));
        }
        s.position = target as u64;
        Ok(s.position)
    }
}
