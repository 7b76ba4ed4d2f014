//! Building a map from photon streams (what `photon-balance` does): read every input into one
//! array reserved once from the inputs' sizes, merge their headers (the emitted counts add, so
//! shards and independent runs normalise right), build the tree in the chosen layout, in place.

use std::fs::File;
use std::io::{self, BufReader, Read, Write};
use std::path::PathBuf;
use std::time::Instant;

use crate::error::MapError;
use crate::format::{Contents, Header, TreeLayout, write_map};
use crate::merge::merge_headers;
use crate::{Photon, StreamReader, balance, balance_bucketed, build_unbalanced};

/// Where a stream comes from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Input {
    Stdin,
    File(PathBuf),
}

impl Input {
    /// `-` is stdin.
    pub fn from_arg(arg: PathBuf) -> Input {
        if arg.as_os_str() == "-" {
            Input::Stdin
        } else {
            Input::File(arg)
        }
    }

    /// How it is named in messages.
    pub fn name(&self) -> String {
        match self {
            Input::Stdin => "stdin".into(),
            Input::File(p) => p.display().to_string(),
        }
    }
}

/// A built map, ready to write.
pub struct MapBuild {
    pub header: Header,
    pub photons: Vec<Photon>,
    /// The arrival-order tree's child links.
    links: Option<Vec<[u32; 2]>>,
    /// E.g. the same seed and shard merged twice (correlated photons).
    pub warnings: Vec<String>,
    pub seconds_read: f64,
    pub seconds_balance: f64,
}

/// Reads `inputs` in order and builds the map in `layout` (`bucket`: the leaf bucket size of
/// the bucketed layout).
pub fn build_map(inputs: &[Input], layout: TreeLayout, bucket: u32) -> Result<MapBuild, MapError> {
    let t = Instant::now();
    // Reserved once from the file sizes (an upper bound) so the array never doubles.
    let size_hint: u64 = inputs
        .iter()
        .filter_map(|i| match i {
            Input::File(p) => std::fs::metadata(p).ok().filter(|m| m.is_file()),
            Input::Stdin => None,
        })
        .map(|m| m.len() / 20)
        .sum();
    let mut photons: Vec<Photon> = Vec::new();
    photons.try_reserve_exact(size_hint as usize).map_err(|_| {
        MapError::invalid(
            "reading photon streams",
            format!("not enough memory for {size_hint} photons"),
        )
    })?;
    // The heap permutation's scattered reads are bound by TLB misses on 4 KiB pages.
    crate::advise_huge_pages(&mut photons);
    let mut headers = Vec::with_capacity(inputs.len());
    for input in inputs {
        let name = input.name();
        let header = match input {
            Input::Stdin => read_into(&name, io::stdin().lock(), &mut photons)?,
            Input::File(p) => {
                let what = format!("reading photon file {name}");
                let file = File::open(p).map_err(|e| MapError::io(&what, e))?;
                if file.metadata().is_ok_and(|m| m.is_dir()) {
                    return Err(MapError::invalid(&what, "is a directory"));
                }
                read_into(&name, file, &mut photons)?
            }
        };
        headers.push((name, header));
    }
    let (mut header, warnings) = merge_headers(&headers, Contents::Map(layout))?;
    header.bucket = if layout == TreeLayout::Bucketed {
        bucket
    } else {
        0
    };
    if header.photons_stored != photons.len() as u64 {
        return Err(MapError::invalid(
            "merging photon streams",
            format!(
                "the headers count {} photons, {} were read",
                header.photons_stored,
                photons.len()
            ),
        ));
    }
    let seconds_read = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let links = match layout {
        TreeLayout::ArrivalOrder => Some(build_unbalanced(&mut photons)),
        TreeLayout::Heap => {
            balance(&mut photons);
            None
        }
        TreeLayout::Bucketed => {
            balance_bucketed(&mut photons, bucket as usize);
            None
        }
    };
    Ok(MapBuild {
        header,
        photons,
        links,
        warnings,
        seconds_read,
        seconds_balance: t.elapsed().as_secs_f64(),
    })
}

fn read_into(name: &str, r: impl Read, photons: &mut Vec<Photon>) -> Result<Header, MapError> {
    let mut reader = StreamReader::new(BufReader::with_capacity(1 << 20, r), name)?;
    let mut capacity = photons.capacity();
    while reader.read_chunk(photons)? > 0 {
        // Grown (a pipe, whose size is unknown): the new part on huge pages too.
        if photons.capacity() != capacity {
            capacity = photons.capacity();
            crate::advise_huge_pages(photons);
        }
    }
    Ok(reader.header().clone())
}

impl MapBuild {
    /// Writes the map file.
    pub fn write(&self, w: impl Write) -> Result<(), MapError> {
        write_map(w, &self.header, &self.photons, self.links.as_deref())?;
        Ok(())
    }

    /// Bytes a photon takes in the file (the arrival-order tree adds its links).
    pub fn bytes_per_photon(&self) -> u32 {
        20 + if self.links.is_some() { 8 } else { 0 }
    }
}
