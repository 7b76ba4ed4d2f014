//! The photon file: one format for the tracer's stream and the balanced map.
//!
//! ```text
//! offset  size  field
//! 0       8     magic b"PHOTMAP\0"
//! 8       4     format version, u32 LE (this code writes and reads 1)
//! 12      4     H = header length, u32 LE (at most MAX_HEADER_BYTES)
//! 16      H     header: MessagePack (rmp-serde, named fields) of `Header`
//! 16+H    0..3  zero padding, so the records start 4-byte aligned
//! body, by header.layout:
//!   stream:     chunks of [u32 LE count c, 1 <= c <= MAX_CHUNK_RECORDS][c x 20-byte photons],
//!               a chunk count of 0, then [u32 LE T][T bytes MessagePack `Trailer`]
//!               (the writer learns the counts only at the end: nothing is buffered)
//!   balanced:   header.photons_stored x 20-byte photons in heap order (node i at index i-1,
//!               children 2i and 2i+1)
//!   bucketed:   n x 20-byte photons, the same tree in in-order layout with leaf buckets of
//!               header.bucket photons (see `Contents::Map(TreeLayout::Bucketed)`)
//!   unbalanced: n x 20-byte photons in arrival order, then n x [u32 LE left, u32 LE right]
//!               child links (u32::MAX = none; the root is photon 0)
//! end     8     end magic b"PMAPEND\0"
//! ```
//!
//! A photon record is `position: 3 x f32 LE, energy: 4 x u8 (RGBE), theta: u8, phi: u8,
//! flags: u16 LE`. A map file's size is exactly determined by its header, so it can be
//! memory-mapped and checked before any record is touched.

use std::io::{self, Read, Write};

use serde::{Deserialize, Serialize};

use crate::error::MapError;
use crate::photon::Photon;

pub const MAGIC: [u8; 8] = *b"PHOTMAP\0";
pub const END_MAGIC: [u8; 8] = *b"PMAPEND\0";
pub const FORMAT_VERSION: u32 = 1;
/// Largest accepted header or trailer (they hold a few counts and a tool string).
pub const MAX_HEADER_BYTES: u32 = 1 << 16;
/// Records per stream chunk (and the most a reader allocates at once): 80 KiB.
pub const MAX_CHUNK_RECORDS: u32 = 4096;
/// Largest map: node indices must fit a u32 (and u32::MAX means "no child").
pub const MAX_PHOTONS: u64 = u32::MAX as u64 - 1;

/// The tree a map's records form. Every layout keeps 20 bytes a photon and no pointers in
/// the records.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TreeLayout {
    /// The paper's left-balanced kd-tree in heap order: node i's children at 2i and 2i+1.
    Heap,
    /// The same balanced kd-tree in in-order layout, every subtree a contiguous range,
    /// subtrees of at most `Header::bucket` photons scanned as leaf buckets (the median of
    /// a range `[lo, hi)` is at `lo + (hi - lo) / 2`). Faster to search than the heap
    /// (contiguous leaves): the default.
    Bucketed,
    /// The paper's comparison: the tree photons form when inserted in arrival order, with
    /// 8 bytes of child links a photon after the records.
    ArrivalOrder,
}

/// What a photon file holds: the tracer's stream, or a map in one of the tree layouts.
/// On disk (the header's `layout` field): "stream", "balanced" (heap), "bucketed",
/// "unbalanced" (arrival order).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(into = "&'static str", try_from = "String")]
pub enum Contents {
    /// The tracer's output: arrival order, chunked, counts in the trailer.
    Stream,
    Map(TreeLayout),
}

impl From<Contents> for &'static str {
    fn from(c: Contents) -> &'static str {
        match c {
            Contents::Stream => "stream",
            Contents::Map(TreeLayout::Heap) => "balanced",
            Contents::Map(TreeLayout::Bucketed) => "bucketed",
            Contents::Map(TreeLayout::ArrivalOrder) => "unbalanced",
        }
    }
}

impl TryFrom<String> for Contents {
    type Error = String;
    fn try_from(s: String) -> Result<Contents, String> {
        Ok(match s.as_str() {
            "stream" => Contents::Stream,
            "balanced" => Contents::Map(TreeLayout::Heap),
            "bucketed" => Contents::Map(TreeLayout::Bucketed),
            "unbalanced" => Contents::Map(TreeLayout::ArrivalOrder),
            _ => return Err(format!("unknown layout {s:?}")),
        })
    }
}

/// Largest accepted leaf bucket.
pub const MAX_BUCKET: u32 = 1 << 12;
/// The default leaf bucket of [`TreeLayout::Bucketed`].
pub const DEFAULT_BUCKET: u32 = 32;

/// What the tracer tells the writer at the start of a stream.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct StreamInfo {
    /// [`crate::scene_hash`] of the scene the photons were traced in.
    pub scene_hash: u64,
    pub seed: u64,
    /// (index, count) of this shard; (0, 1) for an unsharded run.
    pub shard: (u32, u32),
    /// Name and version of the writing tool, e.g. "photon-trace 0.1.0".
    pub tool: String,
}

/// The file header. For a stream, the counts and bounds are known only at the end: they are
/// 0 / None in the file's header and filled in from the trailer once read.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Header {
    #[serde(rename = "layout")]
    pub contents: Contents,
    pub scene_hash: u64,
    pub seed: u64,
    pub shard: (u32, u32),
    pub tool: String,
    /// Photons emitted from the lights (power normalisation: stored powers are per one
    /// emitted photon; the renderer multiplies by 1 / photons_emitted).
    #[serde(default)]
    pub photons_emitted: u64,
    #[serde(default)]
    pub photons_stored: u64,
    /// Axis-aligned box of the stored positions (None when empty).
    #[serde(default)]
    pub bounds: Option<[[f32; 3]; 2]>,
    /// How many streams were merged into this file (1 for a single run).
    #[serde(default = "one")]
    pub inputs: u32,
    /// Leaf bucket size of [`TreeLayout::Bucketed`] (0 for the other layouts).
    #[serde(default)]
    pub bucket: u32,
}

fn one() -> u32 {
    1
}

impl Header {
    pub fn from_info(info: &StreamInfo, contents: Contents) -> Header {
        Header {
            contents,
            scene_hash: info.scene_hash,
            seed: info.seed,
            shard: info.shard,
            tool: info.tool.clone(),
            photons_emitted: 0,
            photons_stored: 0,
            bounds: None,
            inputs: 1,
            bucket: if contents == Contents::Map(TreeLayout::Bucketed) {
                DEFAULT_BUCKET
            } else {
                0
            },
        }
    }

    /// Checks the fields that do not depend on the records.
    pub(crate) fn check(&self, what: &str) -> Result<(), MapError> {
        let bad = |p: String| Err(MapError::invalid(what, p));
        if self.photons_stored > MAX_PHOTONS {
            return bad(format!(
                "header claims {} photons, more than the {} a map can hold",
                self.photons_stored, MAX_PHOTONS
            ));
        }
        if self.photons_stored > 0 && self.photons_emitted == 0 {
            return bad(format!(
                "{} photons stored but 0 emitted (their power cannot be normalised)",
                self.photons_stored
            ));
        }
        if self.shard.1 == 0 || self.shard.0 >= self.shard.1 {
            return bad(format!("invalid shard {}/{}", self.shard.0, self.shard.1));
        }
        if let Some([lo, hi]) = self.bounds
            && !(0..3).all(|i| lo[i].is_finite() && hi[i].is_finite() && lo[i] <= hi[i])
        {
            return bad(format!("invalid bounds {lo:?} .. {hi:?}"));
        }
        if (self.contents == Contents::Map(TreeLayout::Bucketed)) != (self.bucket != 0)
            || self.bucket > MAX_BUCKET
        {
            return bad(format!(
                "invalid leaf bucket size {} for layout {:?}",
                self.bucket, self.contents
            ));
        }
        if self.contents != Contents::Stream && (self.bounds.is_some() != (self.photons_stored > 0))
        {
            return bad("bounds missing or present for an empty map".to_string());
        }
        Ok(())
    }
}

/// The end of a stream: what the writer learnt while writing.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Trailer {
    pub photons_emitted: u64,
    pub photons_stored: u64,
    pub bounds: Option<[[f32; 3]; 2]>,
}

/// Running bounding box of photon positions.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Bounds(pub Option<[[f32; 3]; 2]>);

impl Bounds {
    pub fn add(&mut self, p: [f32; 3]) {
        match &mut self.0 {
            None => self.0 = Some([p, p]),
            Some([lo, hi]) => {
                for i in 0..3 {
                    lo[i] = lo[i].min(p[i]);
                    hi[i] = hi[i].max(p[i]);
                }
            }
        }
    }

    pub fn add_box(&mut self, b: Option<[[f32; 3]; 2]>) {
        if let Some([lo, hi]) = b {
            self.add(lo);
            self.add(hi);
        }
    }
}

fn pad_len(header_len: usize) -> usize {
    (4 - (16 + header_len) % 4) % 4
}

/// Writes magic, version, header and padding.
fn write_prefix<W: Write>(w: &mut W, header: &Header, what: &str) -> Result<(), MapError> {
    let bytes = rmp_serde::to_vec_named(header)
        .map_err(|e| MapError::invalid(what, format!("cannot encode header: {e}")))?;
    let mut out = Vec::with_capacity(24 + bytes.len());
    out.extend_from_slice(&MAGIC);
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    out.extend_from_slice(&(bytes.len() as u32).to_le_bytes());
    out.extend_from_slice(&bytes);
    out.resize(out.len() + pad_len(bytes.len()), 0);
    w.write_all(&out).map_err(|e| MapError::io(what, e))
}

/// Checks magic and version of the first 16 bytes; returns the header length.
fn check_fixed_prefix(b: &[u8; 16], what: &str) -> Result<usize, MapError> {
    if b[0..8] != MAGIC {
        return Err(MapError::invalid(
            what,
            "not a photon file (wrong magic number)",
        ));
    }
    let version = u32::from_le_bytes(b[8..12].try_into().unwrap());
    if version > FORMAT_VERSION {
        return Err(MapError::invalid(
            what,
            format!(
                "format version {version} is newer than this program reads ({FORMAT_VERSION}); \
                 upgrade the tools"
            ),
        ));
    }
    if version == 0 {
        return Err(MapError::invalid(what, "invalid format version 0"));
    }
    let len = u32::from_le_bytes(b[12..16].try_into().unwrap());
    if len > MAX_HEADER_BYTES {
        return Err(MapError::invalid(
            what,
            format!("header length {len} bytes is implausible (at most {MAX_HEADER_BYTES})"),
        ));
    }
    Ok(len as usize)
}

fn decode_header(bytes: &[u8], pad: &[u8], what: &str) -> Result<Header, MapError> {
    if pad.iter().any(|&b| b != 0) {
        return Err(MapError::invalid(what, "corrupt header padding"));
    }
    let header: Header = rmp_serde::from_slice(bytes)
        .map_err(|e| MapError::invalid(what, format!("corrupt header: {e}")))?;
    header.check(what)?;
    Ok(header)
}

/// Parses the prefix of a file held in memory; returns the header and the body offset.
pub(crate) fn parse_prefix(bytes: &[u8], what: &str) -> Result<(Header, usize), MapError> {
    let fixed: &[u8; 16] = bytes
        .get(..16)
        .and_then(|b| b.try_into().ok())
        .ok_or_else(|| MapError::invalid(what, "truncated: too short for a photon file header"))?;
    let len = check_fixed_prefix(fixed, what)?;
    let pad = pad_len(len);
    let end = 16 + len + pad;
    let rest = bytes
        .get(16..end)
        .ok_or_else(|| MapError::invalid(what, "truncated inside the header"))?;
    let header = decode_header(&rest[..len], &rest[len..], what)?;
    Ok((header, end))
}

/// Streams photons into `W` in chunks; the counts go into the trailer at [`finish`].
///
/// [`finish`]: StreamWriter::finish
pub struct StreamWriter<W: Write> {
    w: W,
    buf: Vec<Photon>,
    stored: u64,
    bounds: Bounds,
}

const WRITER: &str = "writing photon stream";

impl<W: Write> StreamWriter<W> {
    /// Writes the stream header.
    pub fn new(mut w: W, info: StreamInfo) -> Result<Self, MapError> {
        let header = Header::from_info(&info, Contents::Stream);
        header.check(WRITER)?;
        write_prefix(&mut w, &header, WRITER)?;
        Ok(StreamWriter {
            w,
            buf: Vec::with_capacity(MAX_CHUNK_RECORDS as usize),
            stored: 0,
            bounds: Bounds::default(),
        })
    }

    /// Adds one photon (buffered; a full chunk is written out). A non-finite position is an
    /// error: no NaN or Inf ever reaches a file.
    pub fn push(&mut self, p: &Photon) -> Result<(), MapError> {
        if !p.position.iter().all(|v| v.is_finite()) {
            return Err(MapError::invalid(
                WRITER,
                format!("photon position {:?} is not finite", p.position),
            ));
        }
        if self.stored >= MAX_PHOTONS {
            return Err(MapError::invalid(
                WRITER,
                format!("more than {MAX_PHOTONS} photons"),
            ));
        }
        self.bounds.add(p.position);
        self.buf.push(*p);
        self.stored += 1;
        if self.buf.len() == MAX_CHUNK_RECORDS as usize {
            self.flush_chunk()?;
        }
        Ok(())
    }

    pub fn push_all(&mut self, ps: &[Photon]) -> Result<(), MapError> {
        ps.iter().try_for_each(|p| self.push(p))
    }

    /// Photons pushed so far.
    pub fn stored(&self) -> u64 {
        self.stored
    }

    fn flush_chunk(&mut self) -> Result<(), MapError> {
        if self.buf.is_empty() {
            return Ok(());
        }
        let count = self.buf.len() as u32;
        self.w
            .write_all(&count.to_le_bytes())
            .and_then(|_| write_records(&mut self.w, &self.buf))
            .map_err(|e| MapError::io(WRITER, e))?;
        self.buf.clear();
        Ok(())
    }

    /// Writes the last chunk and the trailer (with the number of photons the run emitted)
    /// and flushes; returns the inner writer.
    pub fn finish(mut self, photons_emitted: u64) -> Result<W, MapError> {
        if self.stored > 0 && photons_emitted == 0 {
            return Err(MapError::invalid(
                WRITER,
                format!("{} photons stored but 0 emitted", self.stored),
            ));
        }
        self.flush_chunk()?;
        let trailer = Trailer {
            photons_emitted,
            photons_stored: self.stored,
            bounds: self.bounds.0,
        };
        let bytes = rmp_serde::to_vec_named(&trailer)
            .map_err(|e| MapError::invalid(WRITER, format!("cannot encode trailer: {e}")))?;
        let mut out = Vec::with_capacity(bytes.len() + 16);
        out.extend_from_slice(&0u32.to_le_bytes());
        out.extend_from_slice(&(bytes.len() as u32).to_le_bytes());
        out.extend_from_slice(&bytes);
        out.extend_from_slice(&END_MAGIC);
        self.w
            .write_all(&out)
            .and_then(|_| self.w.flush())
            .map_err(|e| MapError::io(WRITER, e))?;
        Ok(self.w)
    }
}

/// Writes records little-endian (a straight byte copy on little-endian hosts).
fn write_records<W: Write>(w: &mut W, ps: &[Photon]) -> io::Result<()> {
    if cfg!(target_endian = "little") {
        w.write_all(bytemuck::cast_slice(ps))
    } else {
        for chunk in ps.chunks(1024) {
            let le: Vec<Photon> = chunk.iter().map(|p| p.to_le()).collect();
            w.write_all(bytemuck::cast_slice(&le))?;
        }
        Ok(())
    }
}

/// Writes a balanced or unbalanced map: `header.contents` says which; `links` are the child
/// links of the unbalanced tree (None for balanced). Checks the header against the data.
pub fn write_map<W: Write>(
    mut w: W,
    header: &Header,
    photons: &[Photon],
    links: Option<&[[u32; 2]]>,
) -> Result<W, MapError> {
    let what = "writing photon map";
    let bad = |p: String| Err(MapError::invalid(what, p));
    match (header.contents, links) {
        (Contents::Map(TreeLayout::Heap) | Contents::Map(TreeLayout::Bucketed), None) => {}
        (Contents::Map(TreeLayout::ArrivalOrder), Some(l)) if l.len() == photons.len() => {}
        (layout, _) => return bad(format!("layout {layout:?} does not match the links given")),
    }
    if header.photons_stored != photons.len() as u64 {
        return bad(format!(
            "header says {} photons, {} given",
            header.photons_stored,
            photons.len()
        ));
    }
    header.check(what)?;
    write_prefix(&mut w, header, what)?;
    let io = |e| MapError::io(what, e);
    write_records(&mut w, photons).map_err(io)?;
    if let Some(links) = links {
        if cfg!(target_endian = "little") {
            w.write_all(bytemuck::cast_slice(links)).map_err(io)?;
        } else {
            for l in links {
                w.write_all(&l[0].to_le_bytes()).map_err(io)?;
                w.write_all(&l[1].to_le_bytes()).map_err(io)?;
            }
        }
    }
    w.write_all(&END_MAGIC).map_err(io)?;
    w.flush().map_err(io)?;
    Ok(w)
}

/// Reads any photon file (stream or map) sequentially, chunk by chunk, with memory bounded
/// by one chunk: what `photon-balance` uses on pipes and files alike.
pub struct StreamReader<R: Read> {
    r: R,
    what: String,
    header: Header,
    /// Records still to read for a map layout.
    map_remaining: u64,
    read: u64,
    bounds: Bounds,
    done: bool,
}

impl<R: Read> StreamReader<R> {
    /// Reads and checks the header; `name` names the input in errors (a path or "stdin").
    pub fn new(mut r: R, name: &str) -> Result<Self, MapError> {
        let what = format!("reading photon file {name}");
        let mut fixed = [0u8; 16];
        read_exact(
            &mut r,
            &mut fixed,
            &what,
            "too short for a photon file header",
        )?;
        let len = check_fixed_prefix(&fixed, &what)?;
        let mut rest = vec![0u8; len + pad_len(len)];
        read_exact(&mut r, &mut rest, &what, "truncated inside the header")?;
        let header = decode_header(&rest[..len], &rest[len..], &what)?;
        let map_remaining = match header.contents {
            Contents::Stream => 0,
            _ => header.photons_stored,
        };
        Ok(StreamReader {
            r,
            what,
            header,
            map_remaining,
            read: 0,
            bounds: Bounds::default(),
            done: false,
        })
    }

    /// The header; for a stream, counts and bounds are filled in once the end was read.
    pub fn header(&self) -> &Header {
        &self.header
    }

    /// Photons read so far.
    pub fn photons_read(&self) -> u64 {
        self.read
    }

    fn bad(&self, p: String) -> MapError {
        MapError::invalid(&self.what, p)
    }

    /// Appends the next chunk (at most [`MAX_CHUNK_RECORDS`]) to `out`; returns how many
    /// were appended, 0 once the whole file was read and its end checked.
    pub fn read_chunk(&mut self, out: &mut Vec<Photon>) -> Result<usize, MapError> {
        if self.done {
            return Ok(0);
        }
        let count = if self.header.contents == Contents::Stream {
            let mut c = [0u8; 4];
            let ctx = format!("truncated after {} photons", self.read);
            read_exact(&mut self.r, &mut c, &self.what, &ctx)?;
            let c = u32::from_le_bytes(c);
            if c > MAX_CHUNK_RECORDS {
                return Err(self.bad(format!(
                    "corrupt chunk after {} photons: claims {c} records (at most {MAX_CHUNK_RECORDS})",
                    self.read
                )));
            }
            c as usize
        } else {
            self.map_remaining.min(MAX_CHUNK_RECORDS as u64) as usize
        };
        if count == 0 {
            self.finish()?;
            return Ok(0);
        }
        let start = out.len();
        out.resize(start + count, Photon::zeroed());
        let ctx = if self.header.contents == Contents::Stream {
            format!("truncated after {} photons", self.read)
        } else {
            format!(
                "truncated after {} of {} photons",
                self.read, self.header.photons_stored
            )
        };
        let res = read_exact(
            &mut self.r,
            bytemuck::cast_slice_mut(&mut out[start..]),
            &self.what,
            &ctx,
        );
        if let Err(e) = res {
            out.truncate(start);
            return Err(e);
        }
        for (k, p) in out[start..].iter_mut().enumerate() {
            *p = p.from_le();
            if !p.position.iter().all(|v| v.is_finite()) {
                let i = self.read + k as u64;
                out.truncate(start);
                return Err(self.bad(format!("photon {i} has a non-finite position")));
            }
            self.bounds.add(p.position);
        }
        self.read += count as u64;
        if self.header.contents != Contents::Stream {
            self.map_remaining -= count as u64;
        }
        Ok(count)
    }

    fn finish(&mut self) -> Result<(), MapError> {
        match self.header.contents {
            Contents::Stream => {
                let mut len = [0u8; 4];
                read_exact(
                    &mut self.r,
                    &mut len,
                    &self.what,
                    "truncated before the trailer",
                )?;
                let len = u32::from_le_bytes(len);
                if len > MAX_HEADER_BYTES {
                    return Err(self.bad(format!("corrupt trailer length {len}")));
                }
                let mut bytes = vec![0u8; len as usize];
                read_exact(
                    &mut self.r,
                    &mut bytes,
                    &self.what,
                    "truncated in the trailer",
                )?;
                let t: Trailer = rmp_serde::from_slice(&bytes)
                    .map_err(|e| self.bad(format!("corrupt trailer: {e}")))?;
                if t.photons_stored != self.read {
                    return Err(self.bad(format!(
                        "trailer says {} photons, the chunks held {}",
                        t.photons_stored, self.read
                    )));
                }
                if t.bounds != self.bounds.0 {
                    return Err(self.bad("trailer bounds do not match the photons".into()));
                }
                self.header.photons_emitted = t.photons_emitted;
                self.header.photons_stored = t.photons_stored;
                self.header.bounds = t.bounds;
                self.header.check(&self.what)?;
            }
            Contents::Map(TreeLayout::Heap) | Contents::Map(TreeLayout::Bucketed) => {
                self.check_map_bounds()?
            }
            Contents::Map(TreeLayout::ArrivalOrder) => {
                self.check_map_bounds()?;
                // The links are not needed by a sequential reader: skip them, chunk-wise.
                let mut left = self.header.photons_stored * 8;
                let mut buf = vec![0u8; 1 << 16];
                while left > 0 {
                    let k = left.min(buf.len() as u64) as usize;
                    read_exact(
                        &mut self.r,
                        &mut buf[..k],
                        &self.what,
                        "truncated in the links",
                    )?;
                    left -= k as u64;
                }
            }
        }
        let mut end = [0u8; 8];
        read_exact(
            &mut self.r,
            &mut end,
            &self.what,
            "truncated before the end marker",
        )?;
        if end != END_MAGIC {
            return Err(self.bad("corrupt end marker".into()));
        }
        let mut extra = [0u8; 1];
        loop {
            match self.r.read(&mut extra) {
                Ok(0) => break,
                Ok(_) => return Err(self.bad("trailing bytes after the end marker".into())),
                Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
                Err(e) => return Err(MapError::io(&self.what, e)),
            }
        }
        self.done = true;
        Ok(())
    }

    fn check_map_bounds(&self) -> Result<(), MapError> {
        if self.bounds.0 != self.header.bounds {
            return Err(self.bad("header bounds do not match the photons".into()));
        }
        Ok(())
    }
}

use bytemuck::Zeroable;

fn read_exact<R: Read>(r: &mut R, buf: &mut [u8], what: &str, ctx: &str) -> Result<(), MapError> {
    r.read_exact(buf).map_err(|e| {
        if e.kind() == io::ErrorKind::UnexpectedEof {
            MapError::invalid(what, ctx.to_string())
        } else {
            MapError::io(what, e)
        }
    })
}

/// Reads a whole photon file sequentially: its header (counts filled in) and photons.
pub fn read_stream<R: Read>(r: R, name: &str) -> Result<(Header, Vec<Photon>), MapError> {
    let mut reader = StreamReader::new(r, name)?;
    let mut out = Vec::new();
    while reader.read_chunk(&mut out)? > 0 {}
    Ok((reader.header.clone(), out))
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    pub(crate) fn info() -> StreamInfo {
        StreamInfo {
            scene_hash: 42,
            seed: 7,
            shard: (0, 1),
            tool: "test".into(),
        }
    }

    fn photons(n: usize) -> Vec<Photon> {
        (0..n)
            .map(|i| {
                Photon::new(
                    Vec3::new(i as f32, (i % 7) as f32, -(i as f32) * 0.5),
                    Vec3::splat(1.0),
                    Vec3::Y,
                )
            })
            .collect()
    }

    fn stream(n: usize) -> Vec<u8> {
        let mut w = StreamWriter::new(Vec::new(), info()).unwrap();
        w.push_all(&photons(n)).unwrap();
        w.finish(n as u64 * 3).unwrap()
    }

    #[test]
    fn stream_round_trip_across_chunk_sizes() {
        for n in [0, 1, 4095, 4096, 4097, 10_000] {
            let bytes = stream(n);
            let (h, ps) = read_stream(&bytes[..], "test").unwrap();
            assert_eq!(ps, photons(n));
            assert_eq!(h.photons_stored, n as u64);
            assert_eq!(h.photons_emitted, 3 * n as u64);
            assert_eq!(h.scene_hash, 42);
            assert_eq!(h.bounds.is_some(), n > 0);
        }
    }

    #[test]
    fn header_pads_records_to_four_bytes() {
        for tool in ["", "a", "ab", "abc", "abcd"] {
            let mut i = info();
            i.tool = tool.into();
            let mut h = Header::from_info(&i, Contents::Map(TreeLayout::Heap));
            h.photons_stored = 1;
            h.photons_emitted = 1;
            h.bounds = Some([[0.0; 3]; 2]);
            let p = Photon::new(Vec3::ZERO, Vec3::ONE, Vec3::Y);
            let bytes = write_map(Vec::new(), &h, &[p], None).unwrap();
            let (h2, body) = parse_prefix(&bytes, "t").unwrap();
            assert_eq!(h2, h);
            assert_eq!(body % 4, 0);
            assert_eq!(bytes.len(), body + 20 + 8);
        }
    }

    fn err(bytes: &[u8]) -> String {
        read_stream(bytes, "f.pm").unwrap_err().to_string()
    }

    #[test]
    fn errors_name_the_file_and_the_problem() {
        let good = stream(5000);
        let mut b = good.clone();
        b[0] = b'X';
        assert!(err(&b).contains("f.pm") && err(&b).contains("wrong magic"));
        let mut b = good.clone();
        b[8] = 2;
        assert!(err(&b).contains("newer"), "{}", err(&b));
        assert!(err(&good[..good.len() - 10_000]).contains("truncated after 4096 photons"));
        assert!(err(&good[..10]).contains("too short"));
        // Absurd chunk count: rejected before allocating.
        let (_, body) = parse_prefix(&good, "t").unwrap();
        let mut b = good.clone();
        b[body..body + 4].copy_from_slice(&u32::MAX.to_le_bytes());
        assert!(err(&b).contains("claims 4294967295 records"), "{}", err(&b));
        // A non-finite position.
        let mut b = good.clone();
        b[body + 4..body + 8].copy_from_slice(&f32::NAN.to_le_bytes());
        assert!(
            err(&b).contains("photon 0 has a non-finite position"),
            "{}",
            err(&b)
        );
        // Trailing garbage.
        let mut b = good.clone();
        b.push(0);
        assert!(err(&b).contains("trailing bytes"));
    }

    #[test]
    fn trailer_counts_must_add_up() {
        // Drop one record from the last chunk and fix its count: the trailer disagrees.
        let good = stream(10);
        let (_, body) = parse_prefix(&good, "t").unwrap();
        let mut b = good[..body].to_vec();
        b.extend_from_slice(&9u32.to_le_bytes());
        b.extend_from_slice(&good[body + 4..body + 4 + 9 * 20]);
        b.extend_from_slice(&good[body + 4 + 10 * 20..]);
        let e = err(&b);
        assert!(
            e.contains("trailer says 10 photons, the chunks held 9"),
            "{e}"
        );
    }

    #[test]
    fn writer_rejects_non_finite_positions() {
        let mut w = StreamWriter::new(Vec::new(), info()).unwrap();
        let p = Photon::new(Vec3::new(f32::NAN, 0.0, 0.0), Vec3::ONE, Vec3::Y);
        assert!(w.push(&p).unwrap_err().to_string().contains("not finite"));
        assert!(w.finish(0).is_ok());
    }
}
