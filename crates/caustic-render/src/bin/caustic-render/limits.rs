//! The limits of the flags that decide how much memory a render takes, checked before the work
//! they would size, each refusal one line naming the limit (README, "Reliability"). A search
//! for more photons than the map holds is cut to what it can find, without changing the
//! estimate, by `CausticMap::new`.

use anyhow::{Result, bail};
use scene::Scene;

use crate::run::{Options, select_cameras};

/// Photons per estimate (`--nearest`, `--min-photons`): each thread holds 36 bytes a photon
/// asked for (the paper uses 50 to 500).
pub const MAX_NEAREST: usize = 100_000;
/// Samples per pixel in one pass (`--spp`, `--adaptive-spp`): each thread holds 16 bytes a
/// sample while it jitters them.
pub const MAX_SPP: usize = 65_536;
/// Pixels of one view (8192 x 8192).
pub const MAX_PIXELS: u64 = 1 << 26;
/// Specular bounces of one eye path (`--max-depth`): each thread keeps at most one pending
/// branch per bounce.
pub const MAX_DEPTH: u32 = 100_000;
/// Worker threads (`--threads`).
pub const MAX_THREADS: usize = 1024;
/// Memory a pixel takes while a view is rendered and written (measured: about 160 bytes, 250
/// with adaptive sampling's second pass), with a margin.
const BYTES_PER_PIXEL: u64 = 256;
const BYTES_PER_PIXEL_ADAPTIVE: u64 = 384;

/// The limits that need nothing loaded.
pub fn check_flags(opts: &Options) -> Result<()> {
    for (flag, n) in [
        ("--nearest", opts.nearest),
        ("--min-photons", opts.min_photons),
    ] {
        if n > MAX_NEAREST {
            bail!("{flag} {n} is more than the limit of {MAX_NEAREST} photons per estimate");
        }
    }
    if opts.spp > MAX_SPP {
        bail!(
            "--spp {} is more than the limit of {MAX_SPP} samples per pixel",
            opts.spp
        );
    }
    if opts.trace.max_depth > MAX_DEPTH {
        bail!(
            "--max-depth {} is more than the limit of {MAX_DEPTH} bounces",
            opts.trace.max_depth
        );
    }
    if let Some(a) = &opts.adaptive {
        if a.extra_spp > MAX_SPP {
            bail!(
                "--adaptive-spp {} is more than the limit of {MAX_SPP} samples per pixel",
                a.extra_spp
            );
        }
        if !(0.0..=1.0).contains(&a.threshold) {
            bail!(
                "--adaptive-threshold must be a contrast between 0 and 1, not {}",
                a.threshold
            );
        }
    }
    if let Some((w, h)) = opts.resolution {
        check_image("--resolution", w, h, opts.adaptive.is_some())?;
    }
    Ok(())
}

/// The image size of every view asked for (the cameras' own when `--resolution` is absent).
pub fn check_views(opts: &Options, scene: &Scene) -> Result<()> {
    for (_, camera) in select_cameras(scene, &opts.camera)? {
        let (w, h) = opts.resolution.unwrap_or((camera.width, camera.height));
        let what = format!("camera {}'s image", camera.name);
        check_image(&what, w, h, opts.adaptive.is_some())?;
    }
    Ok(())
}

/// `--threads`.
pub fn check_threads(n: usize) -> Result<()> {
    if n == 0 || n > MAX_THREADS {
        bail!("--threads must be between 1 and {MAX_THREADS}, not {n}");
    }
    Ok(())
}

/// One view's size: within [`MAX_PIXELS`], and within the memory available now.
fn check_image(what: &str, w: u32, h: u32, adaptive: bool) -> Result<()> {
    let pixels = w as u64 * h as u64;
    if pixels > MAX_PIXELS {
        bail!("{what} {w}x{h} is {pixels} pixels, more than the limit of {MAX_PIXELS} (8192x8192)");
    }
    let per_pixel = if adaptive {
        BYTES_PER_PIXEL_ADAPTIVE
    } else {
        BYTES_PER_PIXEL
    };
    let need = pixels * per_pixel;
    if let Some(free) = tool_support::available_memory_bytes()
        && need > free
    {
        let gib = |b: u64| b as f64 / (1u64 << 30) as f64;
        bail!(
            "{what} {w}x{h} needs about {:.1} GiB ({per_pixel} bytes a pixel), more than the \
             {:.1} GiB of memory available",
            gib(need),
            gib(free)
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    fn opts() -> Options {
        Options::new(PathBuf::from("s.gltf"), vec![PathBuf::from("m.pm")])
    }

    #[test]
    fn the_defaults_pass_and_each_limit_is_named() {
        assert!(check_flags(&opts()).is_ok());
        type Change = fn(&mut Options);
        let cases: [(Change, &str); 6] = [
            (|o| o.nearest = 1_000_000_000, "limit of 100000 photons"),
            (|o| o.min_photons = usize::MAX, "--min-photons"),
            (|o| o.spp = 4_294_967_295, "limit of 65536 samples"),
            (|o| o.trace.max_depth = u32::MAX, "limit of 100000 bounces"),
            (
                |o| o.resolution = Some((65_536, 65_536)),
                "limit of 67108864",
            ),
            (
                |o| {
                    o.adaptive = Some(caustic_render::view::Adaptive {
                        threshold: f32::NAN,
                        extra_spp: 4,
                    })
                },
                "not NaN",
            ),
        ];
        for (change, says) in cases {
            let mut o = opts();
            change(&mut o);
            let e = check_flags(&o).unwrap_err().to_string();
            assert!(e.contains(says), "{e}");
        }
        let mut o = opts();
        o.nearest = MAX_NEAREST;
        o.spp = MAX_SPP;
        o.resolution = Some((8192, 8192));
        o.trace.max_depth = MAX_DEPTH;
        // The largest image passes its own limit (memory permitting).
        if check_flags(&o).is_err() {
            let e = check_flags(&o).unwrap_err().to_string();
            assert!(e.contains("memory available"), "{e}");
        }
        assert!(check_threads(0).is_err() && check_threads(100_000).is_err());
        assert!(check_threads(MAX_THREADS).is_ok());
    }
}
