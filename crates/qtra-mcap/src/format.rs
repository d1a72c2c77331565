//! The MCAP records the writer emits, serialized by hand (MCAP spec,
//! <https://mcap.dev/spec>): opcode `u8`, body length `u64`, body; integers
//! little-endian; a string is `u32` length + UTF-8 bytes; a map or an array
//! is its `u32` byte length + entries.
//!
//! Why not the `mcap` crate's writer: it serializes every record field by
//! field through three nested `Write` layers into a streaming zstd encoder,
//! and that path alone cost more than the simulation being logged
//! (`BENCHMARKS.md` §7). Here a chunk's records are appended to one `Vec`
//! and compressed in one call. The crate still reads every file in the
//! tests, and the Python `mcap` reader reads them as Foxglove does.

use std::collections::BTreeMap;

/// Record opcodes used here.
pub(crate) mod op {
    pub const HEADER: u8 = 0x01;
    pub const FOOTER: u8 = 0x02;
    pub const SCHEMA: u8 = 0x03;
    pub const CHANNEL: u8 = 0x04;
    pub const MESSAGE: u8 = 0x05;
    pub const CHUNK: u8 = 0x06;
    pub const MESSAGE_INDEX: u8 = 0x07;
    pub const CHUNK_INDEX: u8 = 0x08;
    pub const STATISTICS: u8 = 0x0B;
    pub const METADATA: u8 = 0x0C;
    pub const METADATA_INDEX: u8 = 0x0D;
    pub const SUMMARY_OFFSET: u8 = 0x0E;
    pub const DATA_END: u8 = 0x0F;
}

/// Appends little-endian fields to a buffer.
pub(crate) trait Put {
    fn u16(&mut self, v: u16);
    fn u32(&mut self, v: u32);
    fn u64(&mut self, v: u64);
    fn str(&mut self, s: &str);
    /// A `u32`-prefixed byte string.
    fn bytes32(&mut self, b: &[u8]);
    /// A record: opcode, then `body`, whose length is patched in after.
    fn record(&mut self, op: u8, body: impl FnOnce(&mut Vec<u8>));
    /// A map or array: its entries written by `entries`, prefixed by their byte length.
    fn prefixed(&mut self, entries: impl FnOnce(&mut Vec<u8>));
}

impl Put for Vec<u8> {
    fn u16(&mut self, v: u16) {
        self.extend_from_slice(&v.to_le_bytes());
    }
    fn u32(&mut self, v: u32) {
        self.extend_from_slice(&v.to_le_bytes());
    }
    fn u64(&mut self, v: u64) {
        self.extend_from_slice(&v.to_le_bytes());
    }
    fn str(&mut self, s: &str) {
        self.bytes32(s.as_bytes());
    }
    fn bytes32(&mut self, b: &[u8]) {
        // Every string and schema qtra writes is far below 4 GiB.
        self.u32(b.len() as u32);
        self.extend_from_slice(b);
    }
    fn record(&mut self, op: u8, body: impl FnOnce(&mut Vec<u8>)) {
        self.push(op);
        let at = self.len();
        self.u64(0);
        body(self);
        let len = (self.len() - at - 8) as u64;
        self[at..at + 8].copy_from_slice(&len.to_le_bytes());
    }
    fn prefixed(&mut self, entries: impl FnOnce(&mut Vec<u8>)) {
        let at = self.len();
        self.u32(0);
        entries(self);
        let len = (self.len() - at - 4) as u32;
        self[at..at + 4].copy_from_slice(&len.to_le_bytes());
    }
}

pub(crate) fn header(out: &mut Vec<u8>, profile: &str, library: &str) {
    out.record(op::HEADER, |b| {
        b.str(profile);
        b.str(library);
    });
}

pub(crate) fn string_map(b: &mut Vec<u8>, map: &BTreeMap<String, String>) {
    b.prefixed(|b| {
        for (k, v) in map {
            b.str(k);
            b.str(v);
        }
    });
}

pub(crate) fn metadata(out: &mut Vec<u8>, name: &str, map: &BTreeMap<String, String>) {
    out.record(op::METADATA, |b| {
        b.str(name);
        string_map(b, map);
    });
}

/// A schema as the writer keeps it (repeated in the summary).
#[derive(Debug, Clone)]
pub(crate) struct Schema {
    pub id: u16,
    pub name: String,
    pub encoding: &'static str,
    pub data: Vec<u8>,
}

pub(crate) fn schema(out: &mut Vec<u8>, s: &Schema) {
    out.record(op::SCHEMA, |b| {
        b.u16(s.id);
        b.str(&s.name);
        b.str(s.encoding);
        b.bytes32(&s.data);
    });
}

/// A channel as the writer keeps it.
#[derive(Debug, Clone)]
pub(crate) struct Channel {
    pub id: u16,
    pub schema_id: u16,
    pub topic: &'static str,
    pub encoding: &'static str,
}

pub(crate) fn channel(out: &mut Vec<u8>, c: &Channel) {
    out.record(op::CHANNEL, |b| {
        b.u16(c.id);
        b.u16(c.schema_id);
        b.str(c.topic);
        b.str(c.encoding);
        b.u32(0); // no channel metadata
    });
}

/// Starts a message record at the end of `out` (publish time = log time);
/// the caller appends the data, then [`end_message`] sets the length. Returns
/// the record's offset. The data is encoded in place: no copy per message.
pub(crate) fn begin_message(out: &mut Vec<u8>, channel_id: u16, sequence: u32, log_time: u64) -> usize {
    let at = out.len();
    out.push(op::MESSAGE);
    out.u64(0);
    out.u16(channel_id);
    out.u32(sequence);
    out.u64(log_time);
    out.u64(log_time);
    at
}

/// Ends the message record begun at `at`.
pub(crate) fn end_message(out: &mut [u8], at: usize) {
    let len = (out.len() - at - 9) as u64;
    out[at + 1..at + 9].copy_from_slice(&len.to_le_bytes());
}

/// What the summary says about one chunk.
#[derive(Debug, Clone)]
pub(crate) struct ChunkIndex {
    pub start_time: u64,
    pub end_time: u64,
    pub offset: u64,
    pub length: u64,
    /// Channel id → file offset of its message index record.
    pub message_index_offsets: Vec<(u16, u64)>,
    pub message_index_length: u64,
    pub compression: &'static str,
    pub compressed_size: u64,
    pub uncompressed_size: u64,
}

/// A chunk record around already compressed `records`.
pub(crate) struct Chunk<'a> {
    pub start_time: u64,
    pub end_time: u64,
    pub uncompressed_size: u64,
    pub uncompressed_crc: u32,
    pub compression: &'static str,
    pub records: &'a [u8],
}

pub(crate) fn chunk(out: &mut Vec<u8>, c: &Chunk<'_>) {
    out.record(op::CHUNK, |b| {
        b.u64(c.start_time);
        b.u64(c.end_time);
        b.u64(c.uncompressed_size);
        b.u32(c.uncompressed_crc);
        b.str(c.compression);
        b.u64(c.records.len() as u64);
        b.extend_from_slice(c.records);
    });
}

/// A message index: (log time, offset of the message in the uncompressed chunk).
pub(crate) fn message_index(out: &mut Vec<u8>, channel_id: u16, entries: &[(u64, u64)]) {
    out.record(op::MESSAGE_INDEX, |b| {
        b.u16(channel_id);
        b.prefixed(|b| {
            for &(t, off) in entries {
                b.u64(t);
                b.u64(off);
            }
        });
    });
}

pub(crate) fn chunk_index(out: &mut Vec<u8>, c: &ChunkIndex) {
    out.record(op::CHUNK_INDEX, |b| {
        b.u64(c.start_time);
        b.u64(c.end_time);
        b.u64(c.offset);
        b.u64(c.length);
        b.prefixed(|b| {
            for &(id, off) in &c.message_index_offsets {
                b.u16(id);
                b.u64(off);
            }
        });
        b.u64(c.message_index_length);
        b.str(c.compression);
        b.u64(c.compressed_size);
        b.u64(c.uncompressed_size);
    });
}

/// The Statistics record.
pub(crate) struct Statistics<'a> {
    pub schemas: u16,
    pub channels: u32,
    pub chunks: u32,
    pub start_time: u64,
    pub end_time: u64,
    /// (channel id, messages) for every channel that has messages.
    pub counts: &'a [(u16, u64)],
}

pub(crate) fn statistics(out: &mut Vec<u8>, s: &Statistics<'_>) {
    out.record(op::STATISTICS, |b| {
        b.u64(s.counts.iter().map(|(_, n)| n).sum());
        b.u16(s.schemas);
        b.u32(s.channels);
        b.u32(0); // attachments
        b.u32(1); // metadata: the qtra.run record
        b.u32(s.chunks);
        b.u64(s.start_time);
        b.u64(s.end_time);
        b.prefixed(|b| {
            for &(id, n) in s.counts {
                b.u16(id);
                b.u64(n);
            }
        });
    });
}

pub(crate) fn metadata_index(out: &mut Vec<u8>, offset: u64, length: u64, name: &str) {
    out.record(op::METADATA_INDEX, |b| {
        b.u64(offset);
        b.u64(length);
        b.str(name);
    });
}

pub(crate) fn summary_offset(out: &mut Vec<u8>, group_opcode: u8, start: u64, length: u64) {
    out.record(op::SUMMARY_OFFSET, |b| {
        b.push(group_opcode);
        b.u64(start);
        b.u64(length);
    });
}

pub(crate) fn data_end(out: &mut Vec<u8>, data_section_crc: u32) {
    out.record(op::DATA_END, |b| b.u32(data_section_crc));
}
