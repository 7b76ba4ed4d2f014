//! The photon map as the renderer sees it: opened from a file (a balanced map is memory-mapped
//! and used in place, zero-copy) or built in memory, searched through one `locate`.

use std::fs::File;
use std::ops::Range;
use std::path::Path;

use glam::Vec3;
use memmap2::Mmap;

use crate::balance::{balance, balance_bucketed, check_bucketed, check_heap};
use crate::error::MapError;
use crate::format::{Contents, DEFAULT_BUCKET, END_MAGIC, Header, TreeLayout, parse_prefix};
use crate::nearest::{NearestPhotons, locate_bucketed, locate_heap, locate_linked};
use crate::photon::Photon;
use crate::unbalanced::{build_unbalanced, check_linked};

enum Storage {
    /// The file, mapped; records and links are byte ranges into it.
    Mapped {
        mmap: Mmap,
        records: Range<usize>,
        links: Range<usize>,
    },
    Owned {
        photons: Vec<Photon>,
        links: Vec<[u32; 2]>,
    },
}

/// A searchable photon map, in any [`TreeLayout`].
pub struct PhotonMap {
    header: Header,
    layout: TreeLayout,
    storage: Storage,
}

impl PhotonMap {
    /// Opens a map written by `photon-balance`. Checks the whole file: magic, version,
    /// header, exact size, finite positions inside the header's bounds and the kd-tree
    /// invariant (every photon inside its ancestors' split planes), so a map that opens is
    /// searched exactly. Streams (unbalanced tracer output) are refused with a hint.
    pub fn open(path: &Path) -> Result<PhotonMap, MapError> {
        let what = format!("reading photon map {}", path.display());
        // Checked before opening: opening a FIFO waits for a writer, and only a regular file
        // can be memory-mapped.
        let meta = std::fs::metadata(path).map_err(|e| MapError::io(&what, e))?;
        if !meta.is_file() {
            use std::os::unix::fs::FileTypeExt;
            let t = meta.file_type();
            let kind = if t.is_dir() {
                "a directory"
            } else if t.is_fifo() {
                "a pipe"
            } else if t.is_char_device() || t.is_block_device() {
                "a device"
            } else {
                "not a regular file"
            };
            return Err(MapError::invalid(
                &what,
                format!(
                    "is {kind}, not a photon map file (a map is memory-mapped, so it must be a \
                     regular file: write it with photon-balance -o FILE)"
                ),
            ));
        }
        let file = File::open(path).map_err(|e| MapError::io(&what, e))?;
        // SAFETY: the map is read-only; as with any mmap, a concurrent truncation of the file
        // by another process is outside what we can defend against (photon-balance replaces
        // maps by rename, never in place).
        let mmap = unsafe { Mmap::map(&file) }.map_err(|e| MapError::io(&what, e))?;
        Self::from_mmap(mmap, &what)
    }

    /// Opens a map held in memory (copied into an aligned anonymous mapping); `name` names
    /// it in errors. The same checks as [`PhotonMap::open`].
    pub fn from_bytes(bytes: &[u8], name: &str) -> Result<PhotonMap, MapError> {
        let what = format!("reading photon map {name}");
        let mut anon =
            memmap2::MmapMut::map_anon(bytes.len().max(1)).map_err(|e| MapError::io(&what, e))?;
        anon[..bytes.len()].copy_from_slice(bytes);
        let mmap = anon.make_read_only().map_err(|e| MapError::io(&what, e))?;
        // An empty input was given one page of zeros: cut it back through the header check.
        if bytes.is_empty() {
            return Err(MapError::invalid(&what, "truncated: empty file"));
        }
        Self::from_mmap(mmap, &what)
    }

    fn from_mmap(mmap: Mmap, what: &str) -> Result<PhotonMap, MapError> {
        let (header, body) = parse_prefix(&mmap, what)?;
        let bad = |p: String| Err(MapError::invalid(what, p));
        let layout = match header.contents {
            Contents::Stream => {
                return bad(
                    "is a photon stream, not a map: balance it first (photon-balance)".into(),
                );
            }
            Contents::Map(layout) => layout,
        };
        let link_size = match layout {
            TreeLayout::Heap | TreeLayout::Bucketed => 0u64,
            TreeLayout::ArrivalOrder => 8,
        };
        let n = header.photons_stored;
        let available = (mmap.len() - body) as u64;
        let expected = n
            .checked_mul(20 + link_size)
            .and_then(|b| b.checked_add(8))
            .unwrap_or(u64::MAX);
        if expected > available {
            return bad(format!(
                "truncated: header says {n} photons ({expected} bytes), the file has {available}"
            ));
        }
        if expected < available {
            return bad(format!(
                "{} unexpected bytes after the {n} photons the header announces",
                available - expected
            ));
        }
        let n = n as usize;
        let records = body..body + 20 * n;
        let links = records.end..records.end + link_size as usize * n;
        if mmap[links.end..] != END_MAGIC {
            return bad("corrupt end marker".into());
        }
        let storage = if cfg!(target_endian = "little") {
            Storage::Mapped {
                mmap,
                records,
                links,
            }
        } else {
            let photons: Vec<Photon> = mmap[records]
                .chunks_exact(20)
                .map(|b| bytemuck::pod_read_unaligned::<Photon>(b).from_le())
                .collect();
            let links = mmap[links]
                .chunks_exact(8)
                .map(|b| {
                    [
                        u32::from_le_bytes(b[0..4].try_into().unwrap()),
                        u32::from_le_bytes(b[4..8].try_into().unwrap()),
                    ]
                })
                .collect();
            Storage::Owned { photons, links }
        };
        let map = PhotonMap {
            header,
            layout,
            storage,
        };
        map.validate(what)?;
        Ok(map)
    }

    fn validate(&self, what: &str) -> Result<(), MapError> {
        let bad = |p: String| Err(MapError::invalid(what, p));
        let photons = self.photons();
        let mut bounds = crate::format::Bounds::default();
        for (i, p) in photons.iter().enumerate() {
            if !p.position.iter().all(|v| v.is_finite()) {
                return bad(format!("photon {i} has a non-finite position"));
            }
            bounds.add(p.position);
        }
        if bounds.0 != self.header.bounds {
            return bad("header bounds do not match the photons".into());
        }
        let tree = match self.layout {
            TreeLayout::Heap => check_heap(photons),
            TreeLayout::Bucketed => check_bucketed(photons, self.header.bucket as usize),
            TreeLayout::ArrivalOrder => check_linked(photons, self.links()),
        };
        if let Err((i, problem)) = tree {
            return bad(format!("corrupt kd-tree: photon {i} {problem}"));
        }
        Ok(())
    }

    /// A balanced map built in memory (balances `photons` in place; for tests and tools).
    pub fn balanced_in_memory(mut photons: Vec<Photon>, photons_emitted: u64) -> PhotonMap {
        balance(&mut photons);
        Self::in_memory(photons, Vec::new(), TreeLayout::Heap, photons_emitted)
    }

    /// A bucketed balanced map built in memory (the fast default layout of photon-balance).
    pub fn bucketed_in_memory(photons: Vec<Photon>, photons_emitted: u64) -> PhotonMap {
        Self::bucketed_in_memory_with(photons, photons_emitted, DEFAULT_BUCKET)
    }

    /// [`PhotonMap::bucketed_in_memory`] with a given leaf bucket size (1 ..= 4096).
    pub fn bucketed_in_memory_with(
        mut photons: Vec<Photon>,
        photons_emitted: u64,
        bucket: u32,
    ) -> PhotonMap {
        let bucket = bucket.clamp(1, crate::format::MAX_BUCKET);
        balance_bucketed(&mut photons, bucket as usize);
        let mut map = Self::in_memory(photons, Vec::new(), TreeLayout::Bucketed, photons_emitted);
        map.header.bucket = bucket;
        map
    }

    /// The arrival-order tree built in memory over `photons` as given.
    pub fn unbalanced_in_memory(mut photons: Vec<Photon>, photons_emitted: u64) -> PhotonMap {
        let links = build_unbalanced(&mut photons);
        Self::in_memory(photons, links, TreeLayout::ArrivalOrder, photons_emitted)
    }

    fn in_memory(
        photons: Vec<Photon>,
        links: Vec<[u32; 2]>,
        layout: TreeLayout,
        emitted: u64,
    ) -> Self {
        let mut bounds = crate::format::Bounds::default();
        photons.iter().for_each(|p| bounds.add(p.position));
        let header = Header {
            bucket: if layout == TreeLayout::Bucketed {
                DEFAULT_BUCKET
            } else {
                0
            },
            contents: Contents::Map(layout),
            scene_hash: 0,
            seed: 0,
            shard: (0, 1),
            tool: concat!("photon-map ", env!("CARGO_PKG_VERSION")).into(),
            photons_emitted: emitted,
            photons_stored: photons.len() as u64,
            bounds: bounds.0,
            inputs: 1,
        };
        PhotonMap {
            header,
            layout,
            storage: Storage::Owned { photons, links },
        }
    }

    pub fn header(&self) -> &Header {
        &self.header
    }

    pub fn len(&self) -> usize {
        self.photons().len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The tree the records form.
    pub fn layout(&self) -> TreeLayout {
        self.layout
    }

    /// The box of the stored positions (None when empty).
    pub fn bounds(&self) -> Option<(Vec3, Vec3)> {
        self.header
            .bounds
            .map(|[lo, hi]| (Vec3::from_array(lo), Vec3::from_array(hi)))
    }

    /// Multiply decoded photon powers by this: 1 / photons emitted (0 when none emitted).
    pub fn power_scale(&self) -> f32 {
        if self.header.photons_emitted == 0 {
            0.0
        } else {
            (1.0 / self.header.photons_emitted as f64) as f32
        }
    }

    /// The records, in the map's order (heap order for a balanced map).
    pub fn photons(&self) -> &[Photon] {
        match &self.storage {
            // The body offset is a multiple of 4 and the mapping page-aligned: the cast
            // cannot fail for a map that passed `from_mmap`.
            Storage::Mapped { mmap, records, .. } => bytemuck::cast_slice(&mmap[records.clone()]),
            Storage::Owned { photons, .. } => photons,
        }
    }

    pub(crate) fn links(&self) -> &[[u32; 2]] {
        match &self.storage {
            Storage::Mapped { mmap, links, .. } => bytemuck::cast_slice(&mmap[links.clone()]),
            Storage::Owned { links, .. } => links,
        }
    }

    /// Finds the `nearest.capacity()` photons nearest to `x` with squared distance below
    /// `max_dist2`, into `nearest` (replacing its previous content). No allocation.
    pub fn locate(&self, x: Vec3, max_dist2: f32, nearest: &mut NearestPhotons) {
        nearest.start(max_dist2);
        let photons = self.photons();
        match self.layout {
            TreeLayout::ArrivalOrder => locate_linked(photons, self.links(), x.to_array(), nearest),
            TreeLayout::Bucketed => {
                locate_bucketed(photons, self.header.bucket as usize, x.to_array(), nearest)
            }
            TreeLayout::Heap => locate_heap(photons, x.to_array(), nearest),
        }
        nearest.gather(photons);
    }
}
